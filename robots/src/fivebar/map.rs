//! The five-bar's convergence map: its plane, over the bounding box of the
//! model's workspace in its working mode, and its aspects (the signs of
//! `b_11`, `b_22` (Type 1) and `det A` (Type 2), and whether the model's
//! assembly mode gives the target back from its joints).

use nalgebra::Vector2;

use crate::fivebar::schema::Scenario;
use crate::maps::{aspect_id, bounding_box, MapSlice};
use crate::run::{padded, MAX_COORDS};

/// The map's default grid.
pub const GRID: usize = 41;

pub fn start_pose(s: &Scenario) -> [f64; MAX_COORDS] {
    padded(&s.plant.start_m)
}

pub fn slices(s: &Scenario) -> Vec<MapSlice> {
    let m = s.model_robot();
    let g = &m.geometry;
    let reach = (0..2).map(|i| g.proximal_m[i] + g.distal_m[i] + g.base_m[i].norm()).fold(0.0, f64::max);
    let bb = bounding_box((-reach, -reach), (reach, reach), 801, |x, y| m.ik(&Vector2::new(x, y)).is_ok());
    bb.map(|ranges| MapSlice { name: "plane".into(), axes: [0, 1], ranges, base: start_pose(s) }).into_iter().collect()
}

pub fn aspect(s: &Scenario, t: &[f64; MAX_COORDS]) -> Option<u32> {
    let m = s.model_robot();
    let c = Vector2::new(t[0], t[1]);
    let q = m.ik(&c).ok()?;
    let sg = m.singularities(&q, &c);
    let same_assembly = m.fk(&q).is_ok_and(|back| (back - c).norm() < 1e-9);
    Some(aspect_id(&[sg.type1[0], sg.type1[1], sg.type2, if same_assembly { 1.0 } else { -1.0 }]))
}
