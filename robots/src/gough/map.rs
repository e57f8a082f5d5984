//! The Gough–Stewart platform's convergence map: a horizontal `x–y` slice
//! and a vertical `x–z` slice of the working box through the start (the
//! orientation the start's), and its aspects: the sign of `det J_inv`
//! (Type 2) and whether the model's forward kinematics from the start gives
//! the target back (its assembly mode).

use super::model::Pose;
use super::schema::GoughScenario;
use crate::maps::{aspect_id, MapSlice};
use crate::run::MAX_COORDS;

/// The map's default grid.
pub const GRID: usize = 21;

/// The working box: `|x|, |y| ≤ 6 cm`, `0.40 ≤ z ≤ 0.56 m`.
pub const BOX_XY_M: f64 = 0.06;
pub const BOX_Z_M: (f64, f64) = (0.40, 0.56);

pub fn slices(s: &GoughScenario) -> Vec<MapSlice> {
    let base = crate::run::padded(&s.start().to_array());
    let xy = (-BOX_XY_M, BOX_XY_M);
    vec![
        MapSlice { name: "horizontal".into(), axes: [0, 1], ranges: [xy, xy], base },
        MapSlice { name: "vertical".into(), axes: [0, 2], ranges: [xy, BOX_Z_M], base },
    ]
}

pub fn aspect(s: &GoughScenario, t: &[f64; MAX_COORDS]) -> Option<u32> {
    let m = s.model_robot();
    let pose = Pose::from_array(std::array::from_fn(|i| t[i]));
    let q = m.joints_in_stroke(&pose).ok()?;
    let det = m.inverse_jacobian(&pose, &pose.p).ok()?.determinant();
    let same = m.fk(&q).is_ok_and(|back| (back.p - pose.p).norm() < 1e-9 && back.orientation_error_rad(&pose) < 1e-9);
    Some(aspect_id(&[det, if same { 1.0 } else { -1.0 }]))
}
