//! The renderers (headless wgpu or the CPU reference) and how frames are
//! made: scene → 8-bit image, then the seeded pixel noise.

use kinematics::RowSpans;

use crate::error::{CameraError, RenderError};
use crate::gpu::GpuRenderer;
use crate::noise::PixelNoise;
use crate::rule::Coverage;
use crate::scene::{Scene, Shading};

/// Which renderer draws the frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Headless wgpu (GL or Vulkan, `WGPU_BACKEND` selects).
    Gpu,
    /// The CPU reference renderer (slow; the GPU's test oracle).
    Cpu,
}

/// How frames are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderConfig {
    pub backend: Backend,
    /// Supersamples per pixel axis (N×N per pixel; 1 = point sampling).
    pub samples_per_axis: u32,
    /// How mixed pixels are integrated (N > 1).
    pub coverage: Coverage,
    /// Standard deviation of additive Gaussian pixel noise (grey levels); 0 = none.
    pub noise_sigma_grey: f64,
    pub seed: u64,
    /// The light and the background (a robot may bring its own).
    pub shading: Shading,
}

impl Default for RenderConfig {
    fn default() -> Self {
        Self {
            backend: Backend::Gpu,
            samples_per_axis: 4,
            coverage: Coverage::default(),
            noise_sigma_grey: 0.0,
            seed: 0,
            shading: Shading::default(),
        }
    }
}

/// Which pixels of a frame a capture draws.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Readout<'a> {
    /// Every pixel.
    Full,
    /// Every pixel, into a buffer that holds the background already.
    OverBackground,
    /// The pixels these windows hold (the rest left as it was).
    Windows(&'a RowSpans),
}

/// A renderer, chosen at start-up.
pub enum Renderer {
    Gpu(Box<GpuRenderer>),
    Cpu { intrinsics: kinematics::Intrinsics, samples_per_axis: u32, coverage: Coverage },
}

impl Renderer {
    pub fn new(
        intrinsics: kinematics::Intrinsics,
        backend: Backend,
        samples_per_axis: u32,
        coverage: Coverage,
    ) -> Result<Self, RenderError> {
        Ok(match backend {
            Backend::Gpu => {
                let mut g = GpuRenderer::new(intrinsics, samples_per_axis)?;
                g.set_coverage(coverage);
                Self::Gpu(Box::new(g))
            }
            Backend::Cpu => {
                if samples_per_axis == 0 || samples_per_axis > crate::cpu::MAX_SAMPLES_PER_AXIS {
                    return Err(RenderError::Samples(samples_per_axis));
                }
                Self::Cpu { intrinsics, samples_per_axis, coverage }
            }
        })
    }

    pub fn render_into(&mut self, scene: &Scene, out: &mut [u8]) -> Result<(), RenderError> {
        match self {
            Self::Gpu(g) => g.render_into(scene, out),
            Self::Cpu { intrinsics, samples_per_axis, coverage } => {
                crate::cpu::render_with(scene, intrinsics, *samples_per_axis, *coverage, out)
            }
        }
    }

    /// [`Renderer::render_into`] for a buffer that already holds the
    /// scene's background grey at every pixel
    /// ([`GpuRenderer::render_over_background`]; the CPU reference renderer
    /// writes every pixel regardless).
    pub fn render_over_background(&mut self, scene: &Scene, out: &mut [u8]) -> Result<(), RenderError> {
        match self {
            Self::Gpu(g) => g.render_over_background(scene, out),
            Self::Cpu { .. } => self.render_into(scene, out),
        }
    }

    /// Renders the pixels `windows` holds only, each with its value in the
    /// whole frame; every other pixel of `out` is left as it was.
    pub fn render_windows(&mut self, scene: &Scene, out: &mut [u8], windows: &RowSpans) -> Result<(), RenderError> {
        match self {
            Self::Gpu(g) => g.render_windows(scene, out, windows),
            Self::Cpu { intrinsics, samples_per_axis, coverage } => {
                crate::cpu::render_windows(scene, intrinsics, *samples_per_axis, *coverage, out, windows)
            }
        }
    }

    /// Where the last frame's time went (the GPU renderer; the CPU
    /// reference renderer does not split its time).
    pub fn last_timing(&self) -> Option<crate::gpu::FrameTiming> {
        match self {
            Self::Gpu(g) => Some(g.last_timing()),
            Self::Cpu { .. } => None,
        }
    }

    /// What both rendering cameras' captures do: draw `scene` into `out`
    /// (over a buffer that holds the background already when
    /// `over_background`), then add the seeded pixel noise.
    pub(crate) fn capture(
        &mut self,
        scene: &Scene,
        out: &mut [u8],
        readout: Readout<'_>,
        noise: &mut PixelNoise,
    ) -> Result<(), CameraError> {
        match readout {
            Readout::Full => self.render_into(scene, out)?,
            Readout::OverBackground => self.render_over_background(scene, out)?,
            Readout::Windows(w) if w.is_full() => self.render_into(scene, out)?,
            Readout::Windows(w) => {
                self.render_windows(scene, out, w)?;
                noise.apply_windows(out, w);
                return Ok(());
            }
        }
        noise.apply(out);
        Ok(())
    }

    /// A line naming the renderer (adapter and backend for the GPU).
    pub fn describe(&self) -> String {
        match self {
            Self::Gpu(g) => {
                let a = g.adapter();
                let exact = if g.coverage() == Coverage::Exact { ", exact coverage of single-limb pixels" } else { "" };
                format!("wgpu {} on {} ({}){exact}", a.backend, a.name, a.driver)
            }
            Self::Cpu { samples_per_axis, coverage, .. } => {
                let exact = if *coverage == Coverage::Exact { ", exact coverage of single-limb pixels" } else { "" };
                format!("CPU reference renderer, {samples_per_axis}×{samples_per_axis} supersamples{exact}")
            }
        }
    }
}
