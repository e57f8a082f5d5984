//! The rendering camera stage of MEPaM: the true platform pose → the MEPaM
//! scene ([`mepam_scene`]: three rods, six arm links, three platform edges) →
//! an 8-bit grey frame in a caller-provided buffer, with the optional seeded
//! Gaussian pixel noise of the five-bar's [`crate::RenderingCamera`].
//!
//! It is given the pose rather than the joints: the joints do not fix the
//! platform (up to four assembly modes, `kinematics::mepam::fk`), and the
//! plant, which integrates the joints, is the one that keeps track of the
//! mode it is in. The arm links are drawn at the inverse kinematics of that
//! pose in the true robot's elbow branches, which are the plant's joints.
//!
//! Holds the *true* robot and the *true* camera pose; knows nothing of the
//! estimator's or the controller's models.

use kinematics::mepam::{Mepam, Pose};
use kinematics::CameraModel;

use crate::error::CameraError;
use crate::mepam_scene::{mepam_scene, MepamLook};
use crate::noise::SplitMix64;
use crate::rendering::{Backend, RenderConfig, Renderer};
use crate::scene::{Scene, Shading};

/// How MEPaM frames are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MepamRenderConfig {
    pub backend: Backend,
    /// Supersamples per pixel axis (N² per pixel on a rank-1 lattice; 1 = point sampling).
    pub samples_per_axis: u32,
    /// Standard deviation of the additive Gaussian pixel noise (grey levels); 0 = none.
    pub noise_sigma_grey: f64,
    /// Seed of the pixel noise.
    pub seed: u64,
    pub look: MepamLook,
    pub shading: Shading,
}

impl Default for MepamRenderConfig {
    fn default() -> Self {
        Self::from(RenderConfig::default())
    }
}

impl From<RenderConfig> for MepamRenderConfig {
    /// The renderer, supersampling, noise and seed of a render
    /// configuration, with MEPaM's look and its dome light
    /// ([`mepam_dome_shading`]); the five-bar's look and light are not used.
    fn from(c: RenderConfig) -> Self {
        Self {
            backend: c.backend,
            samples_per_axis: c.samples_per_axis,
            noise_sigma_grey: c.noise_sigma_grey,
            seed: c.seed,
            look: MepamLook::default(),
            shading: mepam_dome_shading(),
        }
    }
}

/// MEPaM's light: a uniform dome (ambient only, `0.9`), the five-bar's dark
/// background. Under a uniform dome a convex matte part is evenly bright, so
/// each rod edge is a plain step. The five-bar's light from the side of the
/// image plane is perpendicular to the viewing rays only near the optical
/// axis; MEPaM's rods lie up to 20° off it, where the lit limb's intensity
/// rises like a square root towards the edge and pulls an edge locator
/// inwards by ~0.003 px: 1–10 mrad of platform orientation through the rods'
/// widths (measured with `examples/mepam_accuracy.rs`).
pub fn mepam_dome_shading() -> Shading {
    Shading { ambient: 0.9, diffuse: 0.0, ..Shading::default() }
}

/// The camera stage for MEPaM with `rendered` noise.
pub struct MepamRenderingCamera {
    robot: Mepam,
    camera: CameraModel,
    config: MepamRenderConfig,
    renderer: Renderer,
    rng: SplitMix64,
}

impl MepamRenderingCamera {
    /// Creates the renderer (device set-up happens here, once).
    pub fn new(robot: Mepam, camera: CameraModel, config: MepamRenderConfig) -> Result<Self, CameraError> {
        let renderer = Renderer::new(camera.intrinsics, config.backend, config.samples_per_axis)?;
        Ok(Self { robot, camera, config, renderer, rng: SplitMix64::new(config.seed) })
    }

    /// The scene with the platform at the true pose `pose`.
    pub fn scene(&self, pose: &Pose) -> Result<Scene, CameraError> {
        mepam_scene(&self.robot, pose, &self.camera, &self.config.look, self.config.shading).map_err(CameraError::Robot)
    }

    /// Render the frame of the true pose `pose` into `out` (`W × H` bytes),
    /// then add the seeded pixel noise.
    pub fn capture(&mut self, pose: &Pose, out: &mut [u8]) -> Result<(), CameraError> {
        let scene = self.scene(pose)?;
        self.renderer.capture(&scene, out, false, self.config.noise_sigma_grey, &mut self.rng)
    }

    /// [`MepamRenderingCamera::capture`] into a buffer that holds
    /// [`MepamRenderingCamera::background_grey`] at every pixel already.
    pub fn capture_over_background(&mut self, pose: &Pose, out: &mut [u8]) -> Result<(), CameraError> {
        let scene = self.scene(pose)?;
        self.renderer.capture(&scene, out, true, self.config.noise_sigma_grey, &mut self.rng)
    }

    /// The grey level of the frame's background (before noise).
    pub fn background_grey(&self) -> u8 {
        self.config.shading.background_grey()
    }

    /// Where the last frame's render time went (`None` for the CPU reference renderer).
    pub fn last_timing(&self) -> Option<crate::gpu::FrameTiming> {
        self.renderer.last_timing()
    }

    /// The true camera.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    pub fn robot(&self) -> &Mepam {
        &self.robot
    }

    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// Bytes of one frame.
    pub fn frame_len(&self) -> usize {
        self.camera.intrinsics.width_px as usize * self.camera.intrinsics.height_px as usize
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_4;

    use super::*;
    use crate::error::RenderError;
    use crate::mepam_scene::mepam_default_camera;
    use kinematics::Intrinsics;
    use nalgebra::Vector3;

    fn small_camera() -> CameraModel {
        // the default placement at a quarter of the resolution (fast on the CPU)
        let mut c = mepam_default_camera();
        c.intrinsics = Intrinsics::centred(320, 256, 250.0, 250.0);
        c
    }

    fn cpu(samples_per_axis: u32, noise_sigma_grey: f64) -> MepamRenderConfig {
        MepamRenderConfig { backend: Backend::Cpu, samples_per_axis, noise_sigma_grey, ..Default::default() }
    }

    #[test]
    fn frames_show_the_rods_and_noise_is_seeded() {
        let x0 = Pose::new(0.0, 0.0, 0.18, -FRAC_PI_4, 0.0, 0.0);
        let robot = Mepam::thesis();
        let mut a = MepamRenderingCamera::new(robot, small_camera(), cpu(2, 0.0)).unwrap();
        let mut frame = vec![0u8; a.frame_len()];
        a.capture(&x0, &mut frame).unwrap();
        // a point on each rod's axis, a third of the way along, is bright;
        // the image corner is background
        let k = a.camera().intrinsics;
        for c in &a.scene(&x0).unwrap().cylinders()[..3] {
            let p = k.project(&(c.p0 + (c.p1 - c.p0) / 3.0)).unwrap();
            let v = frame[p.y.round() as usize * k.width_px as usize + p.x.round() as usize];
            assert!(v > 100, "rod pixel {v}");
        }
        assert!(frame[0] < 40, "background {}", frame[0]);
        // the same seed gives the same noisy frame, another seed another one
        let noisy = |seed: u64| {
            let mut cfg = cpu(1, 4.0);
            cfg.seed = seed;
            let mut cam = MepamRenderingCamera::new(robot, small_camera(), cfg).unwrap();
            let mut f = vec![0u8; cam.frame_len()];
            cam.capture(&x0, &mut f).unwrap();
            f
        };
        assert_eq!(noisy(3), noisy(3));
        assert_ne!(noisy(3), noisy(4));
    }

    #[test]
    fn unreachable_pose_and_wrong_buffer_are_errors() {
        let mut cam = MepamRenderingCamera::new(Mepam::thesis(), small_camera(), cpu(1, 0.0)).unwrap();
        let mut frame = vec![0u8; cam.frame_len()];
        let far = Pose { position_m: Vector3::new(0.0, 0.0, 0.9), rpy_rad: Vector3::zeros() };
        assert!(matches!(cam.capture(&far, &mut frame), Err(CameraError::Robot(_))));
        let x0 = Pose::new(0.0, 0.0, 0.18, -FRAC_PI_4, 0.0, 0.0);
        let mut short = vec![0u8; 10];
        assert!(matches!(cam.capture(&x0, &mut short), Err(CameraError::Render(RenderError::BufferSize { .. }))));
    }
}
