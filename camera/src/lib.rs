//! The camera stage: what the fixed camera sees of the robot's legs.
//!
//! - [`EdgeCamera`]: for the `ideal` and `thesis-rounding` noise models, the
//!   exact projection of the true leg cylinders through a noise model on the
//!   edges (no image).
//! - [`RenderingCamera`]: for `rendered`, an 8-bit grey image of the whole
//!   robot (all links and the base joints), rendered with analytic
//!   ray–cylinder shading: on the GPU through headless wgpu ([`gpu`]), or by
//!   the CPU reference renderer ([`cpu`]) that is the GPU's test oracle.
//! - MEPaM ([`mepam_scene`], [`mepam_rendering`]): the rods' exact edges
//!   through a noise model, and [`MepamRenderingCamera`], the same renderers
//!   drawing its rods, arm links and platform under a dome light.
//!
//! The camera holds the *true* geometry of the robot and the *true* camera
//! pose (which may differ from what the estimator and the controller
//! believe). It deliberately knows nothing of the estimator's or the
//! controller's models, nor of processes and transport. It is the only crate
//! that knows wgpu.

pub mod atlas;
pub mod cpu;
mod edge;
pub mod error;
pub mod gpu;
pub mod mepam_rendering;
pub mod mepam_scene;
mod noise;
pub mod pieces;
mod rendering;
pub mod rule;
pub mod scene;
pub mod stage;

pub use edge::EdgeCamera;
pub use error::{CameraError, RenderError};
pub use gpu::{set_mesa_runtime_dir, AdapterDescription, FrameTiming, GpuRenderer};
pub use mepam_rendering::{mepam_dome_shading, MepamRenderConfig, MepamRenderingCamera};
pub use noise::add_gaussian_noise;
pub use rendering::{Backend, RenderConfig, Renderer, RenderingCamera};
pub use scene::{Cylinder, FivebarLook, Scene, Shading};
pub use stage::CameraStage;
