//! What the camera sees of MEPaM (thesis chapter 5, `docs/mepam.md`): the scene
//! both renderers draw, the exact edges of the three rods for the `ideal`
//! and `thesis-rounding` noise models, and the default camera placement.
//!
//! The scene holds, in this order (so a caller can tell them apart):
//! - cylinders 0–2: the rods, radius `rod_radius_m` (0.006 m), along their
//!   full length from the arm point `A_i` along `y_i`
//!   ([`Mepam::rod_segments_b`]);
//! - cylinders 3–8: the arm links, `[sun → elbow, elbow → A_i]` of arm 1, 2, 3
//!   ([`Mepam::arm_link_segments_b`]);
//! - cylinders 9–11: the platform as three thin cylinders along its edges
//!   `B_1B_2`, `B_2B_3`, `B_3B_1`.
//!
//! 12 of [`MAX_CYLINDERS`]. Like the rest of this crate, it is given the
//! *true* robot and the *true* camera; it knows nothing of the estimator's
//! or the controller's models.

use std::f64::consts::PI;

use crate::mepam::model::{Mepam, Pose, ARMS};
use kinematics::stage::LegEdges;
use kinematics::{edges_of_cylinder, CameraModel, GeometryError, Intrinsics, NoiseModel};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use camera::scene::{Cylinder, Scene, Shading, MAX_CYLINDERS};
use camera::CameraError;

/// Cylinders in a MEPaM scene: 3 rods, 6 arm links, 3 platform edges.
pub const MEPAM_CYLINDERS: usize = 12;
const _: () = assert!(MEPAM_CYLINDERS <= MAX_CYLINDERS);

/// Index of the first arm link and of the first platform edge in the scene.
pub const MEPAM_FIRST_LINK: usize = ARMS;
pub const MEPAM_FIRST_PLATFORM_EDGE: usize = 3 * ARMS;

/// Height of the default camera's centre above the base origin (m).
pub const MEPAM_CAMERA_HEIGHT_M: f64 = 0.8;

/// Turn of the default camera about its (vertical) optical axis (deg): its
/// image x axis is base x turned by this much about base z.
pub const MEPAM_CAMERA_YAW_DEG: f64 = 22.5;

/// The default MEPaM camera: 1280 × 1024 px, `fx = fy = 1000` px, principal
/// point at the image centre `(639.5, 511.5)`, centre at `(0, 0, 0.8)` m
/// (0.8 m above the centre of the device), optical axis straight down
/// (`z_c = −z_b`), image x along base x turned by
/// [`MEPAM_CAMERA_YAW_DEG`] = 22.5° about z (`b_from_c` is a half-turn about
/// x, then that turn about z, then the height).
///
/// Why the turn: seen from above a rod keeps its image direction wherever it
/// is (it stays horizontal, so parallel to the image plane), and the three
/// lie at 0°, 60° and 120°. Without the turn rod 1 lies along the pixel rows:
/// every edge sample then has the same sub-pixel phase, and what an edge
/// locator gets wrong at that phase (up to 0.1 px for a mid-level crossing;
/// the renderer's supersampling pattern at a few hundredths) no longer
/// averages out along the edge; at 0.001 px of rod width per 0.025 mm of
/// depth that is millimetres. With 22.5° every rod is 7.5° or more from the
/// rows, the columns and both diagonals ([`super::detect`]).
///
/// Why: the rods are horizontal (along the plane normals `y_i`), so seen from
/// above each is at 70–90° to every viewing ray, never end-on, and the three
/// are seen alike. Along the thesis paths X0 → X_di the rods lie at heights
/// 0.16–0.34 m, so 0.46–0.64 m from the camera, and within 0.19 m of the
/// vertical axis: they project 438–602 px long and stay at least 146 px
/// inside the image (tested). The camera is as close as that margin allows
/// because depth comes from a rod's apparent width (20–26 px here) and its
/// error grows with the square of the distance ([`super::estimate`]). From
/// above, the arms (in the vertical driving planes, outside the rods' middle
/// parts) hide almost nothing; what hides a rod's edges is the other rods
/// where they cross it (their axes even meet at X0, where all three are at
/// the same height) and the platform edges where they meet it at `B_i`
/// (tested: every edge is clean on at least 57 % of the rod's middle 80 %,
/// and the clean samples span at least 93 % of it).
pub fn mepam_default_camera() -> CameraModel {
    let b_from_c = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, MEPAM_CAMERA_HEIGHT_M),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), MEPAM_CAMERA_YAW_DEG.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    );
    CameraModel { intrinsics: Intrinsics::centred(1280, 1024, 1000.0, 1000.0), c_from_b: b_from_c.inverse() }
}

/// What of MEPaM is drawn besides the rods, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamLook {
    pub rod_albedo: f64,
    /// Radius of the arm links (m).
    pub link_radius_m: f64,
    pub link_albedo: f64,
    /// Radius of the thin cylinders along the platform edges (m).
    pub platform_radius_m: f64,
    pub platform_albedo: f64,
}

impl Default for MepamLook {
    fn default() -> Self {
        Self { rod_albedo: 0.9, link_radius_m: 0.008, link_albedo: 0.6, platform_radius_m: 0.003, platform_albedo: 0.6 }
    }
}

/// MEPaM at `pose` (true robot; joints from its inverse kinematics in the
/// robot's elbow branches), seen by `camera`: rods, arm links, platform
/// edges (module docs for the order). Errors when the pose is not finite or
/// an arm cannot reach it.
pub fn mepam_scene(
    robot: &Mepam,
    pose: &Pose,
    camera: &CameraModel,
    look: &MepamLook,
    shading: Shading,
) -> Result<Scene, GeometryError> {
    let ik = robot.ik_full(pose)?;
    let to_c = |p: &Vector3<f64>| camera.c_from_b.transform_point(&Point3::from(*p)).coords;
    let mut scene = Scene::new(shading);
    let mut push = |p0: &Vector3<f64>, p1: &Vector3<f64>, radius_m: f64, albedo: f64| {
        // the scene has room for all of them (MEPAM_CYLINDERS ≤ MAX_CYLINDERS)
        let _ = scene.push(Cylinder { p0: to_c(p0), p1: to_c(p1), radius_m, albedo });
    };
    let rod_r = robot.geometry.rod_radius_m;
    for (start, end) in robot.rod_segments_b(&ik.arm_points_m) {
        push(&start, &end, rod_r, look.rod_albedo);
    }
    for links in robot.arm_link_segments_b(&ik.q)? {
        for (start, end) in links {
            push(&start, &end, look.link_radius_m, look.link_albedo);
        }
    }
    let v = &ik.vertices_b;
    for k in 0..ARMS {
        push(&v[k], &v[(k + 1) % ARMS], look.platform_radius_m, look.platform_albedo);
    }
    Ok(scene)
}

/// The exact edges of the three rods at `pose` (true robot, true camera)
/// through an exact-edge noise model (`ideal` or `thesis-rounding`); a rod
/// whose edge misses the image is `None`. The MEPaM counterpart of
/// [`crate::EdgeCamera::observe`]; occlusion is not modelled (use the
/// rendering camera for that).
pub fn mepam_rod_edges(
    robot: &Mepam,
    pose: &Pose,
    camera: &CameraModel,
    noise: NoiseModel,
) -> Result<[Option<LegEdges>; ARMS], CameraError> {
    if noise == NoiseModel::Rendered {
        return Err(CameraError::NeedsRenderer(noise.name()));
    }
    if !pose.is_finite() {
        return Err(CameraError::Robot(GeometryError::NotFinite { what: "pose" }));
    }
    let k = &camera.intrinsics;
    let mut out = [None; ARMS];
    for (i, line_b) in robot.leg_lines_of_pose(pose).iter().enumerate() {
        let leg_error = |source| CameraError::Leg { leg: i + 1, source };
        let line_c = line_b.transformed(&camera.c_from_b);
        let [n1, n2] = edges_of_cylinder(&line_c, robot.geometry.rod_radius_m).map_err(leg_error)?;
        let e1 = kinematics::measurement::measure_edge(&n1, k, noise).map_err(leg_error)?;
        let e2 = kinematics::measurement::measure_edge(&n2, k, noise).map_err(leg_error)?;
        out[i] = match (e1, e2) {
            (Some(a), Some(b)) => Some(LegEdges { edges_px: [a, b], residual_px: 0.0, points: 0 }),
            _ => None,
        };
    }
    Ok(out)
}

/// MEPaM's light: a uniform dome (ambient only, `0.9`), the five-bar's dark
/// background. Under a uniform dome a convex matte part is evenly bright, so
/// each rod edge is a plain step. The five-bar's light from the side of the
/// image plane is perpendicular to the viewing rays only near the optical
/// axis; MEPaM's rods lie up to 20° off it, where the lit limb's intensity
/// rises like a square root towards the edge and pulls an edge locator
/// inwards by ~0.003 px: 1–10 mrad of platform orientation through the rods'
/// widths (measured with `examples/mepam_accuracy.rs`).
pub fn mepam_dome_shading() -> Shading {
    Shading { ambient: 0.9, diffuse: 0.0, ..Shading::default() }
}

#[cfg(test)]
mod tests;
