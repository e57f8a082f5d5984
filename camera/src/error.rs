//! Why a frame could not be produced.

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
    #[error("supersamples per axis must be in [1, 16] (32 for the CPU reference), got {0}")]
    Samples(u32),
    #[error("reading the frame back failed: {0}")]
    Readback(String),
}
