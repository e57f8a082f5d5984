//! What the camera draws of the Gough–Stewart platform, as capped cylinders
//! in a fixed order: the six legs first (each on its line `A_i B_i`, less a
//! short cap at each end where the joints are), then the base ring (six
//! tubes on a hexagon whose sides touch the joints' circle) and the
//! platform (a thin disc just above its joints). And the legs' exact edges.

use camera::scene::{Cylinder, Scene, Shading};
use camera::CameraError;
use kinematics::stage::LegEdges;
use kinematics::{edges_of_cylinder, CameraModel, GeometryError, NoiseModel};
use nalgebra::{Point3, Vector3};

use super::model::{Gough, Pose, LEGS};

/// What is drawn besides the legs, and how bright.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoughLook {
    /// Length (m) left out of each leg at each end, for its joint.
    pub cap_m: f64,
    /// The ring's tubes: their radius (m); their axes touch the base joints' circle.
    pub ring_tube_radius_m: f64,
    /// The platform disc: radius and thickness (m), its lower face in the
    /// joints' plane.
    pub platform_radius_m: f64,
    pub platform_thickness_m: f64,
    pub leg_albedo: f64,
    pub other_albedo: f64,
}

/// The dome light's level (ambient only).
pub const DOME_AMBIENT: f64 = 0.9;

impl Default for GoughLook {
    fn default() -> Self {
        Self {
            cap_m: 0.02,
            ring_tube_radius_m: 0.03,
            platform_radius_m: 0.17,
            platform_thickness_m: 0.01,
            // whole grey levels under the dome (as the Delta's)
            leg_albedo: 218.0 / (255.0 * DOME_AMBIENT),
            other_albedo: 126.0 / (255.0 * DOME_AMBIENT),
        }
    }
}

/// A uniform dome (ambient only) over a dark background: a matte leg is
/// evenly bright from every side, so neither edge is shaded differently.
pub fn dome_shading() -> Shading {
    Shading { background: 20.0 / 255.0, ambient: DOME_AMBIENT, diffuse: 0.0, ..Shading::default() }
}

/// The robot at `pose`, seen by `camera`.
pub fn scene(
    robot: &Gough,
    pose: &Pose,
    camera: &CameraModel,
    look: &GoughLook,
    shading: Shading,
) -> Result<Scene, GeometryError> {
    let legs = robot.ik(pose)?;
    let to_c = |p: Vector3<f64>| camera.c_from_b.transform_point(&Point3::from(p)).coords;
    let mut scene = Scene::new(shading);
    let mut push = |p0: Vector3<f64>, p1: Vector3<f64>, radius_m: f64, albedo: f64| {
        // 13 cylinders: the scene has room for them (MAX_CYLINDERS = 16)
        let _ = scene.push(Cylinder { p0: to_c(p0), p1: to_c(p1), radius_m, albedo });
    };
    for i in 0..LEGS {
        let (a, b, u) = (robot.geometry.base_m[i], legs.platform_b[i], legs.u[i]);
        push(a + look.cap_m * u, b - look.cap_m * u, robot.geometry.leg_radius_m, look.leg_albedo);
    }
    // the hexagon's sides touch the circle through the base joints at the
    // middle of each joint pair (and between pairs)
    let radius = robot.geometry.base_m.iter().map(|a| a.xy().norm()).sum::<f64>() / LEGS as f64;
    let mid = {
        let m = (robot.geometry.base_m[0] + robot.geometry.base_m[1]).xy();
        m.y.atan2(m.x)
    };
    let corner = radius / (std::f64::consts::PI / 6.0).cos();
    let at = |k: f64| {
        let a = mid + (k + 0.5) * std::f64::consts::PI / 3.0;
        Vector3::new(corner * a.cos(), corner * a.sin(), 0.0)
    };
    for k in 0..6 {
        push(at(k as f64 - 1.0), at(k as f64), look.ring_tube_radius_m, look.other_albedo);
    }
    let up = pose.r * Vector3::z();
    push(pose.p, pose.p + look.platform_thickness_m * up, look.platform_radius_m, look.other_albedo);
    Ok(scene)
}

/// The six legs' exact edges (true robot, true camera) through an
/// exact-edge noise model; a leg whose edge misses the image is `None`.
pub fn leg_edges(
    robot: &Gough,
    pose: &Pose,
    camera: &CameraModel,
    noise: NoiseModel,
) -> Result<[Option<LegEdges>; LEGS], CameraError> {
    if noise == NoiseModel::Rendered {
        return Err(CameraError::NeedsRenderer(noise.name()));
    }
    let lines_c = robot.leg_lines(pose, &camera.c_from_b).map_err(CameraError::Robot)?;
    let mut out = [None; LEGS];
    for (i, line_c) in lines_c.iter().enumerate() {
        let leg_error = |source| CameraError::Leg { leg: i + 1, source };
        let [n1, n2] = edges_of_cylinder(line_c, robot.geometry.leg_radius_m).map_err(leg_error)?;
        let measure = |n| kinematics::measurement::measure_edge(n, &camera.intrinsics, noise).map_err(leg_error);
        out[i] = match (measure(&n1)?, measure(&n2)?) {
            (Some(a), Some(b)) => Some(LegEdges { edges_px: [a, b], residual_px: 0.0, points: 0 }),
            _ => None,
        };
    }
    Ok(out)
}
