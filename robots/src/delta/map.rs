//! The Delta's convergence map: a horizontal slice at the start's height and
//! a vertical `x–z` slice through the start, each over the bounding box of
//! the model's reachable points, and its aspects (the signs of the three
//! `d_i` (Type 1) and of `det[u_1 u_2 u_3]` (Type 2), and whether the
//! controller's forward kinematics, [`AssemblyMode::Below`], gives the target
//! back from its joints).

use nalgebra::Vector3;

use crate::delta::model::AssemblyMode;
use crate::delta::schema::DeltaScenario;
use crate::maps::{aspect_id, bounding_box, MapSlice};
use crate::run::{padded, MAX_COORDS};

/// The map's default grid.
pub const GRID: usize = 25;

pub fn start_pose(s: &DeltaScenario) -> [f64; MAX_COORDS] {
    padded(&s.plant.start_m)
}

pub fn slices(s: &DeltaScenario) -> Vec<MapSlice> {
    let m = s.model_robot();
    let g = &m.geometry;
    let reach = g.base_radius_m + g.upper_arm_m + g.forearm_m;
    let start = start_pose(s);
    let ok = |p: Vector3<f64>| aspect(s, &[p.x, p.y, p.z, 0.0, 0.0, 0.0]).is_some();
    let horizontal = bounding_box((-reach, -reach), (reach, reach), 401, |x, y| ok(Vector3::new(x, y, start[2])))
        .map(|ranges| MapSlice { name: "horizontal".into(), axes: [0, 1], ranges, base: start });
    let vertical = bounding_box((-reach, -reach), (reach, 0.0), 401, |x, z| ok(Vector3::new(x, start[1], z)))
        .map(|ranges| MapSlice { name: "vertical".into(), axes: [0, 2], ranges, base: start });
    horizontal.into_iter().chain(vertical).collect()
}

pub fn aspect(s: &DeltaScenario, t: &[f64; MAX_COORDS]) -> Option<u32> {
    let m = s.model_robot();
    let p = Vector3::new(t[0], t[1], t[2]);
    let theta = m.ik(&p).ok()?;
    let sg = m.singularities(&p, &theta).ok()?;
    let same_assembly = m.fk(&theta, AssemblyMode::Below).is_ok_and(|back| (back - p).norm() < 1e-9);
    let [d1, d2, d3] = sg.type1_m;
    Some(aspect_id(&[d1, d2, d3, sg.type2, if same_assembly { 1.0 } else { -1.0 }]))
}
