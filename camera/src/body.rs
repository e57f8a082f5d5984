//! The camera stage written once for every robot: a robot says what it
//! shows the camera (its [`Body`]: the capped cylinders of the whole robot,
//! and the exact edges of its observed legs) and [`Camera`] does the rest,
//! exact edges through a noise model or frames from a renderer with seeded
//! pixel noise.
//!
//! The camera holds the *true* robot and the *true* camera pose; it knows
//! nothing of the estimator's or the controller's models.

use kinematics::{CameraModel, NoiseModel, RowSpans};

use crate::error::CameraError;
use crate::gpu::FrameTiming;
use crate::noise::PixelNoise;
use crate::rendering::{Readout, RenderConfig, Renderer};
use crate::scene::{Scene, Shading};
use crate::stage::CameraStage;

/// What a robot shows the camera, at a plant state (true geometry).
pub trait Body: Send {
    type State;
    /// The observed legs' edges.
    type Edges: Copy + Send + 'static;

    /// The whole robot as capped cylinders in `camera`'s frame, lit by `shading`.
    fn scene(&self, state: &Self::State, camera: &CameraModel, shading: Shading) -> Result<Scene, CameraError>;

    /// The observed legs' exact edges in `camera`'s image through an
    /// exact-edge noise model (`ideal` or `thesis-rounding`).
    fn edges(&self, state: &Self::State, camera: &CameraModel, noise: NoiseModel) -> Result<Self::Edges, CameraError>;
}

/// How a [`Camera`] measures.
enum View {
    Edges(NoiseModel),
    Rendered { renderer: Box<Renderer>, shading: Shading, noise: PixelNoise },
}

/// A robot's camera: its body seen from the true camera pose.
pub struct Camera<B> {
    body: B,
    camera: CameraModel,
    view: View,
}

impl<B: Body> Camera<B> {
    /// Exact edges through `noise` (`ideal` or `thesis-rounding`).
    pub fn edges(body: B, camera: CameraModel, noise: NoiseModel) -> Result<Self, CameraError> {
        if noise == NoiseModel::Rendered {
            return Err(CameraError::NeedsRenderer(noise.name()));
        }
        Ok(Self { body, camera, view: View::Edges(noise) })
    }

    /// Rendered frames (the device is set up here, once).
    pub fn rendered(body: B, camera: CameraModel, config: RenderConfig) -> Result<Self, CameraError> {
        let renderer =
            Box::new(Renderer::new(camera.intrinsics, config.backend, config.samples_per_axis, config.coverage)?);
        let view = View::Rendered {
            renderer,
            shading: config.shading,
            noise: PixelNoise::new(config.noise_sigma_grey, config.seed),
        };
        Ok(Self { body, camera, view })
    }

    pub fn body(&self) -> &B {
        &self.body
    }

    /// The true camera.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The renderer, for a rendering camera.
    pub fn renderer(&self) -> Option<&Renderer> {
        match &self.view {
            View::Rendered { renderer, .. } => Some(renderer),
            View::Edges(_) => None,
        }
    }

    /// The scene at `state`, as a rendering camera draws it.
    pub fn scene(&self, state: &B::State) -> Result<Scene, CameraError> {
        let shading = match &self.view {
            View::Rendered { shading, .. } => *shading,
            View::Edges(_) => Shading::default(),
        };
        self.body.scene(state, &self.camera, shading)
    }

    fn capture_with(&mut self, state: &B::State, out: &mut [u8], readout: Readout<'_>) -> Result<(), CameraError> {
        let View::Rendered { renderer, shading, noise } = &mut self.view else {
            return Err(CameraError::NeedsRenderer("an exact-edge camera"));
        };
        let scene = self.body.scene(state, &self.camera, *shading)?;
        renderer.capture(&scene, out, readout, noise)
    }
}

impl<B: Body> CameraStage for Camera<B> {
    type State = B::State;
    type Edges = B::Edges;

    fn describe(&self) -> String {
        match &self.view {
            View::Edges(noise) => format!("exact edges, {} noise", noise.name()),
            View::Rendered { renderer, .. } => renderer.describe(),
        }
    }

    fn frame_size(&self) -> Option<(u32, u32)> {
        let k = &self.camera.intrinsics;
        matches!(self.view, View::Rendered { .. }).then_some((k.width_px, k.height_px))
    }

    fn observe(&self, state: &B::State) -> Result<B::Edges, CameraError> {
        match self.view {
            View::Edges(noise) => self.body.edges(state, &self.camera, noise),
            View::Rendered { .. } => Err(CameraError::NeedsRenderer("rendered")),
        }
    }

    fn capture(&mut self, state: &B::State, out: &mut [u8]) -> Result<(), CameraError> {
        self.capture_with(state, out, Readout::Full)
    }

    fn capture_over_background(&mut self, state: &B::State, out: &mut [u8]) -> Result<(), CameraError> {
        self.capture_with(state, out, Readout::OverBackground)
    }

    fn capture_windows(&mut self, state: &B::State, windows: &RowSpans, out: &mut [u8]) -> Result<(), CameraError> {
        self.capture_with(state, out, Readout::Windows(windows))
    }

    fn background_grey(&self) -> u8 {
        match &self.view {
            View::Rendered { shading, .. } => shading.background_grey(),
            View::Edges(_) => 0,
        }
    }

    fn last_timing(&self) -> Option<FrameTiming> {
        self.renderer().and_then(Renderer::last_timing)
    }
}
