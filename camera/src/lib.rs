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
pub mod gpu;
pub mod mepam_rendering;
pub mod mepam_scene;
mod noise;
pub mod pieces;
mod rendering;
pub mod rule;
pub mod scene;

pub use edge::EdgeCamera;
pub use gpu::{set_mesa_runtime_dir, AdapterDescription, FrameTiming, GpuRenderer};
pub use mepam_rendering::{mepam_dome_shading, MepamRenderConfig, MepamRenderingCamera};
pub use noise::add_gaussian_noise;
pub use rendering::{Backend, RenderConfig, Renderer, RenderingCamera};
pub use scene::{Cylinder, FivebarLook, Scene, Shading};

use kinematics::GeometryError;

/// Why a frame could not be produced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    #[error("the robot cannot be assembled at the published state: {0}")]
    Robot(#[source] GeometryError),
    #[error("leg {leg}: {source}")]
    Leg { leg: usize, source: GeometryError },
    #[error("noise model `{0}` needs an image: use the rendering camera")]
    NeedsRenderer(&'static str),
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// Why rendering failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter found (backends tried: {backends}; {message}). The renderer needs Mesa: \
         GL through EGL (libegl1, libgl1-mesa-dri) or Vulkan (apt-get install mesa-vulkan-drivers libvulkan1); \
         select one with WGPU_BACKEND=gl or WGPU_BACKEND=vulkan, or use the CPU renderer"
    )]
    NoAdapter { backends: String, message: String },
    #[error("cannot create the graphics device: {0}")]
    Device(String),
    #[error("image {width}×{height} exceeds the adapter's limit of {max} px")]
    ImageTooLarge { width: u32, height: u32, max: u32 },
    #[error("frame buffer has {actual} bytes, the image needs {expected}")]
    BufferSize { expected: usize, actual: usize },
    #[error("supersamples per axis must be in [1, 16], got {0}")]
    Samples(u32),
    #[error("reading the frame back failed: {0}")]
    Readback(String),
}
