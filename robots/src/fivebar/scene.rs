//! What the camera draws of the five-bar: its four links (the distal legs
//! first) and its two base joints, as capped cylinders.

use crate::fivebar::model::FiveBar;
use camera::{Cylinder, Scene, Shading};
use kinematics::CameraModel;
use nalgebra::{Point3, Vector2, Vector3};

/// What of the five-bar is drawn and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FivebarLook {
    /// Radius of the proximal links (the distal legs use the robot's leg radius).
    pub proximal_radius_m: f64,
    /// Base joint housings: cylinders along the base z axis at `A_i`.
    pub base_joint_radius_m: f64,
    pub base_joint_height_m: f64,
    pub link_albedo: f64,
    pub joint_albedo: f64,
}

impl Default for FivebarLook {
    fn default() -> Self {
        Self {
            proximal_radius_m: 0.01,
            base_joint_radius_m: 0.025,
            base_joint_height_m: 0.02,
            link_albedo: 0.9,
            joint_albedo: 0.6,
        }
    }
}

/// The five-bar at joint positions `q` (true robot), seen by `camera`: four
/// links (distal legs first, then proximal links) and the two base joints.
pub fn fivebar_scene(
    robot: &FiveBar,
    q: &Vector2<f64>,
    c: &Vector2<f64>,
    camera: &CameraModel,
    look: &FivebarLook,
    shading: Shading,
) -> Scene {
    let to_c = |p: &Vector3<f64>| camera.c_from_b.transform_point(&Point3::from(*p)).coords;
    let [a1b1, a2b2, b1c, b2c] = robot.link_segments_b(q, c);
    let mut scene = Scene::new(shading);
    let leg_r = robot.geometry.leg_radius_m;
    for (seg, r) in [(b1c, leg_r), (b2c, leg_r), (a1b1, look.proximal_radius_m), (a2b2, look.proximal_radius_m)] {
        scene.push(Cylinder { p0: to_c(&seg.0), p1: to_c(&seg.1), radius_m: r, albedo: look.link_albedo });
    }
    for a in robot.geometry.base_m {
        let base = Vector3::new(a.x, a.y, 0.0);
        let top = Vector3::new(a.x, a.y, look.base_joint_height_m);
        scene.push(Cylinder {
            p0: to_c(&base),
            p1: to_c(&top),
            radius_m: look.base_joint_radius_m,
            albedo: look.joint_albedo,
        });
    }
    scene
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::Intrinsics;

    #[test]
    fn the_default_fivebar_scene_has_four_links_and_two_joints() {
        let robot = FiveBar::thesis();
        let c = Vector2::new(0.0, 0.196);
        let q = robot.ik(&c).unwrap();
        let cam = CameraModel::from_axes(
            Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
            &Vector3::new(0.0, 0.15, 1.0),
            &Vector3::x(),
            &Vector3::new(0.0, 0.0, -1.0),
        )
        .unwrap();
        let s = fivebar_scene(&robot, &q, &c, &cam, &FivebarLook::default(), Shading::default());
        assert_eq!(s.cylinders().len(), 6);
        assert!(s.cylinders().iter().all(|c| (c.p0.z - 1.0).abs() < 0.03));
    }
}
