//! The camera stage: what the fixed camera sees of the robot's legs.
//!
//! - [`Camera`], written once for every robot: given a robot's [`Body`]
//!   (its capped cylinders and its observed legs' exact edges), either the
//!   exact edges through a noise model (`ideal`, `thesis-rounding`; no
//!   image) or, for `rendered`, an 8-bit grey image of the whole robot,
//!   rendered with analytic ray–cylinder shading: on the GPU through
//!   headless wgpu ([`gpu`]), or by the CPU reference renderer ([`cpu`])
//!   that is the GPU's test oracle; it implements [`CameraStage`].
//! - The robots' scenes are in their `robots` modules.
//!
//! The camera holds the *true* geometry of the robot and the *true* camera
//! pose (which may differ from what the estimator and the controller
//! believe). It deliberately knows nothing of the estimator's or the
//! controller's models, nor of processes and transport. It is the only crate
//! that knows wgpu.

pub mod atlas;
pub mod body;
pub mod coverage;
pub mod cpu;
pub mod error;
pub mod gpu;
mod noise;
pub mod pieces;
mod rendering;
pub mod rule;
pub mod scan;
pub mod scene;
pub mod stage;

pub use body::{Body, Camera};
pub use error::{CameraError, RenderError};
pub use gpu::{set_mesa_runtime_dir, AdapterDescription, FrameTiming, GpuRenderer};
pub use noise::add_gaussian_noise;
pub use rendering::{Backend, RenderConfig, Renderer};
pub use rule::Coverage;
pub use scene::{Cylinder, Scene, Shading};
pub use stage::CameraStage;
