//! The render settings a scenario's `[camera.render]` gives, for any robot.

use camera::{Backend, RenderConfig, Shading};
use scenario::{RenderSection, RendererName};

/// The renderer, supersampling and pixel noise of `[camera.render]`, seeded
/// with the run's seed, lit by the robot's `shading`.
pub fn render_config(r: &RenderSection, seed: u64, shading: Shading) -> RenderConfig {
    RenderConfig {
        backend: match r.renderer {
            RendererName::Gpu => Backend::Gpu,
            RendererName::Cpu => Backend::Cpu,
        },
        samples_per_axis: r.samples_per_axis,
        noise_sigma_grey: r.noise_sigma_grey,
        seed,
        shading,
    }
}
