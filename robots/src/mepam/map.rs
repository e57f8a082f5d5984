//! MEPaM's convergence map: position slices at the start's orientation, a
//! horizontal one at the start's height and a vertical `x–z` one through the
//! start, each over the bounding box of the model's reachable positions
//! (every arm reaches, every vertex on its rod), and its aspects (the signs of the three arms' serial measures and of the
//! parallel one, which depends on the orientation only).

use crate::maps::{aspect_id, bounding_box, MapSlice};
use crate::mepam::model::Pose;
use crate::mepam::schema::MepamScenario;
use crate::run::{padded, MAX_COORDS};

/// The map's default grid: MEPaM's runs estimate a pose per tick.
pub const GRID: usize = 15;

/// How far from the start a slice looks (m).
const SPAN_M: f64 = 0.4;

pub fn start_pose(s: &MepamScenario) -> [f64; MAX_COORDS] {
    padded(s.start().to_vector().as_slice())
}

pub fn slices(s: &MepamScenario) -> Vec<MapSlice> {
    let start = start_pose(s);
    let at = |axis: usize, v: f64, w: f64, other: usize| {
        let mut t = start;
        t[axis] = v;
        t[other] = w;
        aspect(s, &t).is_some()
    };
    let (x, y, z) = (start[0], start[1], start[2]);
    let horizontal = bounding_box((x - SPAN_M, y - SPAN_M), (x + SPAN_M, y + SPAN_M), 201, |a, b| at(0, a, b, 1))
        .map(|ranges| MapSlice { name: "horizontal".into(), axes: [0, 1], ranges, base: start });
    let vertical =
        bounding_box((x - SPAN_M, (z - SPAN_M).max(0.0)), (x + SPAN_M, z + SPAN_M), 201, |a, b| at(0, a, b, 2))
            .map(|ranges| MapSlice { name: "vertical".into(), axes: [0, 2], ranges, base: start });
    horizontal.into_iter().chain(vertical).collect()
}

pub fn aspect(s: &MepamScenario, t: &[f64; MAX_COORDS]) -> Option<u32> {
    let m = s.model_robot();
    let pose = Pose::new(t[0], t[1], t[2], t[3], t[4], t[5]);
    let ik = m.ik_full(&pose).ok()?;
    m.check_slides(&ik.slides_m).ok()?;
    let q = m.ik(&pose).ok()?;
    let sg = m.singularities(&pose, &q);
    let [a, b, c] = sg.serial;
    Some(aspect_id(&[a, b, c, sg.parallel]))
}
