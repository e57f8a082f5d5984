//! The render settings a scenario's `[camera.render]` gives, and the camera
//! stage a scenario's noise model asks for, for any robot.

use std::fmt::Display;

use camera::{Backend, Body, Camera, RenderConfig, Shading};
use kinematics::{CameraModel, NoiseModel};
use scenario::{RenderSection, RendererName};

use crate::build::stage_err;
use crate::robot::BuildError;

/// The renderer, supersampling and pixel noise of `[camera.render]`, seeded
/// with the run's seed, lit by the robot's `shading`.
pub fn render_config(r: &RenderSection, seed: u64, shading: Shading) -> RenderConfig {
    RenderConfig {
        backend: match r.renderer {
            RendererName::Gpu => Backend::Gpu,
            RendererName::Cpu => Backend::Cpu,
        },
        samples_per_axis: r.samples_per_axis,
        coverage: match r.coverage {
            scenario::CoverageName::Exact => camera::Coverage::Exact,
            scenario::CoverageName::Supersampled => camera::Coverage::Supersampled,
        },
        noise_sigma_grey: r.noise_sigma_grey,
        seed,
        shading,
    }
}

/// The camera that sees `body` from `true_camera` (the scenario's true
/// camera pose): rendered frames under `render` where `noise` is
/// `rendered`, exact edges through `noise` otherwise.
pub fn camera<B: Body, E: Display>(
    body: B,
    true_camera: Result<CameraModel, E>,
    noise: NoiseModel,
    render: RenderConfig,
) -> Result<Camera<B>, BuildError> {
    let true_camera = true_camera.map_err(stage_err("camera.true_pose"))?;
    match noise {
        NoiseModel::Rendered => Camera::rendered(body, true_camera, render),
        noise => Camera::edges(body, true_camera, noise),
    }
    .map_err(stage_err("camera"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use camera::{CameraError, CameraStage, Scene};
    use kinematics::{GeometryError, Intrinsics};
    use nalgebra::Isometry3;

    /// A body with nothing to draw that measures its state as its edges.
    struct Point;

    impl Body for Point {
        type State = u8;
        type Edges = u8;

        fn scene(&self, _: &u8, _: &CameraModel, _: Shading) -> Result<Scene, CameraError> {
            Err(CameraError::Robot(GeometryError::NotFinite { what: "the point's scene" }))
        }

        fn edges(&self, state: &u8, _: &CameraModel, _: NoiseModel) -> Result<u8, CameraError> {
            Ok(*state)
        }
    }

    fn pose() -> Result<CameraModel, GeometryError> {
        Ok(CameraModel { intrinsics: Intrinsics::centred(64, 48, 50.0, 50.0), c_from_b: Isometry3::identity() })
    }

    fn config(samples_per_axis: u32) -> RenderConfig {
        RenderConfig {
            backend: Backend::Cpu,
            samples_per_axis,
            coverage: camera::Coverage::Supersampled,
            noise_sigma_grey: 0.0,
            seed: 1,
            shading: Shading::default(),
        }
    }

    #[test]
    fn the_noise_model_picks_exact_edges_or_rendered_frames() {
        let edges = camera(Point, pose(), NoiseModel::ThesisRounding, config(0)).unwrap();
        assert_eq!(edges.describe(), "exact edges, thesis-rounding noise");
        assert_eq!((edges.observe(&7).unwrap(), edges.frame_size()), (7, None));
        let rendered = camera(Point, pose(), NoiseModel::Rendered, config(2)).unwrap();
        assert_eq!(rendered.frame_size(), Some((64, 48)));
    }

    #[test]
    fn a_camera_that_cannot_be_built_names_what_failed() {
        let e = camera(Point, pose(), NoiseModel::Rendered, config(0)).err().unwrap();
        assert!(matches!(e, BuildError::Stage { what: "camera", .. }), "{e:?}");
        let behind = Err::<CameraModel, _>(GeometryError::ZeroDirection);
        let e = camera(Point, behind, NoiseModel::Ideal, config(2)).err().unwrap();
        assert_eq!(e.to_string(), "camera.true_pose: line direction has zero length");
    }
}
