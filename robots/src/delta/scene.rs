//! What the camera draws of the Delta, as capped cylinders in a fixed order:
//! the three forearms first (the observed legs, one cylinder each from the
//! elbow `B_i` to the platform attachment `C_i`), then the three upper arms
//! `A_i → B_i`, the base disc and the platform disc. And the forearms'
//! exact edges, for the exact-edge noise models.
//!
//! A real forearm is a parallelogram of two rods; drawing and observing one
//! cylinder on the line `B_i C_i` keeps the model's line and the drawn leg
//! the same (the estimator observes exactly what the law uses).

use camera::scene::{Cylinder, Scene, Shading};
use camera::CameraError;
use kinematics::stage::LegEdges;
use kinematics::{edges_of_cylinder, CameraModel, NoiseModel};
use nalgebra::{Point3, Vector3};

use super::model::{Delta, DeltaError, ARMS};

/// What of the Delta is drawn besides the forearms, and how bright.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaLook {
    /// Radius of the upper arms (m).
    pub upper_arm_radius_m: f64,
    /// The base disc: radius and thickness (m), its lower face at `z = 0`.
    /// Inside the joints' circle: the upper arms rise above `z = 0` near the
    /// top of the working box (elbows up to `z ≈ +0.25 m`).
    pub base_radius_m: f64,
    pub base_thickness_m: f64,
    /// The platform disc: radius and thickness (m), centred on `p`.
    pub platform_radius_m: f64,
    pub platform_thickness_m: f64,
    /// Diffuse reflectance of the forearms and of everything else: the
    /// forearms are the brightest parts, so where another part shows behind
    /// a forearm's edge the step is still a clear one.
    pub forearm_albedo: f64,
    pub other_albedo: f64,
}

impl Default for DeltaLook {
    fn default() -> Self {
        Self {
            upper_arm_radius_m: 0.015,
            base_radius_m: 0.18,
            base_thickness_m: 0.03,
            platform_radius_m: 0.07,
            platform_thickness_m: 0.015,
            // grey levels 218 and 126 exactly under the dome (module docs)
            forearm_albedo: 218.0 / (255.0 * DOME_AMBIENT),
            other_albedo: 126.0 / (255.0 * DOME_AMBIENT),
        }
    }
}

/// The Delta at joint angles `theta` with its platform at `p_b` (true robot),
/// seen by `camera` (order in the module docs).
pub fn delta_scene(
    robot: &Delta,
    p_b: &Vector3<f64>,
    theta: &Vector3<f64>,
    camera: &CameraModel,
    look: &DeltaLook,
    shading: Shading,
) -> Result<Scene, DeltaError> {
    let segments = robot.segments_b(p_b, theta)?;
    let to_c = |p: &Vector3<f64>| camera.c_from_b.transform_point(&Point3::from(*p)).coords;
    let mut scene = Scene::new(shading);
    let mut push = |p0: Vector3<f64>, p1: Vector3<f64>, radius_m: f64, albedo: f64| {
        // 8 cylinders: the scene has room for them (MAX_CYLINDERS = 16)
        let _ = scene.push(Cylinder { p0: to_c(&p0), p1: to_c(&p1), radius_m, albedo });
    };
    for [_, (b, c)] in segments {
        push(b, c, robot.geometry.forearm_radius_m, look.forearm_albedo);
    }
    for [(a, b), _] in segments {
        push(a, b, look.upper_arm_radius_m, look.other_albedo);
    }
    push(Vector3::zeros(), Vector3::new(0.0, 0.0, look.base_thickness_m), look.base_radius_m, look.other_albedo);
    let half = Vector3::new(0.0, 0.0, look.platform_thickness_m / 2.0);
    push(p_b - half, p_b + half, look.platform_radius_m, look.other_albedo);
    Ok(scene)
}

/// The dome light's level (ambient only).
pub const DOME_AMBIENT: f64 = 0.9;

/// The Delta's light: a uniform dome (ambient only), a dark background.
/// The forearms are seen obliquely from every side, where a directional
/// light would shade one limb of a forearm differently from the other and
/// bias the edge locator; under a dome a matte cylinder is evenly bright.
///
/// The background and the forearms' brightness are whole 8-bit grey levels
/// (20 and 218). A level between two (the five-bar's background, 0.08, is
/// 20.4) is rounded on the pixels wholly inside a side, not on the mixed
/// pixels along an edge, so the edge locator, which reads each side's level
/// from the whole pixels, sees every edge pixel 0.4 levels brighter: each
/// edge moves outwards by `0.4 / 198 ≈ 0.002` px, the forearm looks
/// `0.004` px wider and, at 1.2 m through a 12 px wide forearm, the
/// platform 0.3 mm nearer the camera (measured with `supervisor render`).
pub fn delta_dome_shading() -> Shading {
    Shading { background: 20.0 / 255.0, ambient: DOME_AMBIENT, diffuse: 0.0, ..Shading::default() }
}

/// The exact edges of the three forearms (true robot, true camera) through
/// an exact-edge noise model; a forearm whose edge misses the image is
/// `None`. Occlusion is not modelled here (the rendered frames have it).
pub fn forearm_edges(
    robot: &Delta,
    p_b: &Vector3<f64>,
    theta: &Vector3<f64>,
    camera: &CameraModel,
    noise: NoiseModel,
) -> Result<[Option<LegEdges>; ARMS], CameraError> {
    if noise == NoiseModel::Rendered {
        return Err(CameraError::NeedsRenderer(noise.name()));
    }
    let lines_b = robot.forearm_lines_b(p_b, theta).map_err(|e| CameraError::Robot(e.into()))?;
    let mut out = [None; ARMS];
    for (i, line_b) in lines_b.iter().enumerate() {
        let leg_error = |source| CameraError::Leg { leg: i + 1, source };
        let line_c = line_b.transformed(&camera.c_from_b);
        let [n1, n2] = edges_of_cylinder(&line_c, robot.geometry.forearm_radius_m).map_err(leg_error)?;
        let measure = |n| kinematics::measurement::measure_edge(n, &camera.intrinsics, noise).map_err(leg_error);
        out[i] = match (measure(&n1)?, measure(&n2)?) {
            (Some(a), Some(b)) => Some(LegEdges { edges_px: [a, b], residual_px: 0.0, points: 0 }),
            _ => None,
        };
    }
    Ok(out)
}
