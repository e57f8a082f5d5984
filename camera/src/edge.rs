//! The exact-edge camera for the `ideal` and `thesis-rounding` noise models.

use kinematics::stage::{EdgeObservation, LegEdges, PlantState};
use kinematics::{edges_of_cylinder, CameraModel, FiveBar, NoiseModel};

use crate::error::CameraError;

/// A camera that measures the exact edges of the observed legs through a
/// [`NoiseModel`] (`ideal` or `thesis-rounding`).
#[derive(Debug, Clone)]
pub struct EdgeCamera {
    robot: FiveBar,
    camera: CameraModel,
    noise: NoiseModel,
}

impl EdgeCamera {
    /// `robot` and `camera` are the true ones (the world), not the models.
    pub fn new(robot: FiveBar, camera: CameraModel, noise: NoiseModel) -> Result<Self, CameraError> {
        if noise == NoiseModel::Rendered {
            return Err(CameraError::NeedsRenderer(noise.name()));
        }
        Ok(Self { robot, camera, noise })
    }

    /// The edges of both distal legs at the given plant state.
    pub fn observe(&self, state: &PlantState) -> Result<EdgeObservation, CameraError> {
        let c = self.robot.fk(&state.q).map_err(CameraError::Robot)?;
        let lines_b = self.robot.distal_lines_b(&state.q, &c).map_err(CameraError::Robot)?;
        let mut legs = [None; 2];
        for (i, line_b) in lines_b.iter().enumerate() {
            let line_c = line_b.transformed(&self.camera.c_from_b);
            let [n1, n2] = edges_of_cylinder(&line_c, self.robot.geometry.leg_radius_m)
                .map_err(|source| CameraError::Leg { leg: i + 1, source })?;
            let k = &self.camera.intrinsics;
            let measure = |n| kinematics::measurement::measure_edge(n, k, self.noise);
            let e1 = measure(&n1).map_err(|source| CameraError::Leg { leg: i + 1, source })?;
            let e2 = measure(&n2).map_err(|source| CameraError::Leg { leg: i + 1, source })?;
            legs[i] = match (e1, e2) {
                (Some(a), Some(b)) => Some(LegEdges { edges_px: [a, b], residual_px: 0.0, points: 0 }),
                _ => None,
            };
        }
        Ok(EdgeObservation { state_stamp_ns: state.stamp_ns, legs })
    }

    pub fn noise(&self) -> NoiseModel {
        self.noise
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::Intrinsics;
    use nalgebra::{Vector2, Vector3};

    fn default_camera() -> CameraModel {
        CameraModel::from_axes(
            Intrinsics::centred(1280, 1024, 1000.0, 1000.0),
            &Vector3::new(0.0, 0.15, 1.0),
            &Vector3::x(),
            &Vector3::new(0.0, 0.0, -1.0),
        )
        .unwrap()
    }

    #[test]
    fn both_legs_are_seen_at_c0_and_edges_bracket_the_leg() {
        let robot = FiveBar::thesis();
        let cam = EdgeCamera::new(robot, default_camera(), NoiseModel::Ideal).unwrap();
        let c = Vector2::new(0.0, 0.196);
        let q = robot.ik(&c).unwrap();
        let obs = cam.observe(&PlantState { stamp_ns: 7, q, qdot: Vector2::zeros() }).unwrap();
        assert_eq!(obs.state_stamp_ns, 7);
        let [b1, _] = robot.elbows(&q);
        let mid = (b1 + c) / 2.0;
        let px = default_camera().project_b(&Vector3::new(mid.x, mid.y, 0.0)).unwrap();
        let edges = obs.legs[0].unwrap().edges_px;
        for e in edges {
            // the leg's axis is on the negative side of each edge, about R·f/Z = 10 px inside
            let d = e.dot(&Vector3::new(px.x, px.y, 1.0));
            assert!(d < -9.0 && d > -11.0, "signed distance {d}");
        }
    }

    #[test]
    fn rendered_noise_is_refused_until_the_renderer_exists() {
        assert!(matches!(
            EdgeCamera::new(FiveBar::thesis(), default_camera(), NoiseModel::Rendered),
            Err(CameraError::NeedsRenderer("rendered"))
        ));
    }
}
