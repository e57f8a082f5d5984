//! The sections every robot's scenario shares: the camera (intrinsics,
//! calibrated and true pose, rendering), the measurement noise, and the
//! `"+"`/`"-"` sign a robot's branch choices are written with. Field names
//! carry their units.

use kinematics::{CameraModel, GeometryError, Intrinsics, NoiseModel};
use nalgebra::Vector3;
use serde::Deserialize;

/// A branch choice written `"+"` or `"-"` (an IK root, an elbow).
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
pub enum Sign {
    #[serde(rename = "+")]
    Plus,
    #[serde(rename = "-")]
    Minus,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PoseSection {
    /// Camera centre in the base frame.
    pub position_b_m: [f64; 3],
    /// Image x axis in the base frame.
    pub x_axis_b: [f64; 3],
    /// Optical axis in the base frame.
    pub z_axis_b: [f64; 3],
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    pub width_px: u32,
    pub height_px: u32,
    pub fx_px: f64,
    pub fy_px: f64,
    pub skew_px: f64,
    /// `[u0, v0]` in the pixel-centre convention (the centre is `[(W−1)/2, (H−1)/2]`).
    pub principal_point_px: [f64; 2],
    /// The calibrated pose.
    pub pose: PoseSection,
    /// The true pose, if it differs from the calibrated one.
    pub true_pose: Option<PoseSection>,
    /// The true intrinsics, if they differ from the calibrated ones above
    /// (the image size is the same).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_intrinsics: Option<IntrinsicsSection>,
    /// How frames are rendered (`rendered` noise).
    pub render: RenderSection,
    /// The camera's frame rate in real time (frames/s), e.g. an industrial
    /// camera's 50; left out, it draws each fresh plant state as fast as it
    /// can, at most one frame per control period. Lockstep measures at every
    /// control tick whatever this says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_rate_hz: Option<f64>,
}

/// `[camera.true_intrinsics]`: the camera's true focal lengths, skew and
/// principal point, where a study makes them differ from the calibrated
/// ones.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IntrinsicsSection {
    pub fx_px: f64,
    pub fy_px: f64,
    pub skew_px: f64,
    pub principal_point_px: [f64; 2],
}

/// Rendering of the camera's frames.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RenderSection {
    /// `"gpu"` (headless wgpu; `WGPU_BACKEND` picks GL or Vulkan) or `"cpu"`
    /// (the reference renderer, slow).
    pub renderer: RendererName,
    /// Supersamples per pixel axis (N² per pixel; 1 = point sampling).
    pub samples_per_axis: u32,
    /// Additive Gaussian pixel noise (grey levels, seeded by `run.seed`); 0 = none.
    pub noise_sigma_grey: f64,
    /// Optional: `"windows"` (the default: each frame reads out only the
    /// windows the estimator asked for, whole frames where it needs them)
    /// or `"full"` (every frame whole).
    #[serde(default)]
    pub readout: ReadoutName,
    /// Optional: `"exact"` (a pixel crossed by one limb line of its only
    /// cylinder, away from its ends, takes its exact coverage; every other
    /// mixed pixel its supersamples) or `"supersampled"` (every mixed pixel
    /// its N² supersamples).
    #[serde(default)]
    pub coverage: CoverageName,
}

/// How a mixed pixel's value is integrated.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum CoverageName {
    Exact,
    #[default]
    Supersampled,
}

/// How a rendering camera reads its frames out.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum ReadoutName {
    /// The windows the estimator asks for.
    #[default]
    Windows,
    /// Every pixel of every frame.
    Full,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum RendererName {
    Gpu,
    Cpu,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeasurementSection {
    /// `"ideal"`, `"thesis-rounding"` or `"rendered"`.
    pub noise: Noise,
}

#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Noise {
    Ideal,
    ThesisRounding,
    Rendered,
}

impl From<Noise> for NoiseModel {
    fn from(n: Noise) -> Self {
        match n {
            Noise::Ideal => Self::Ideal,
            Noise::ThesisRounding => Self::ThesisRounding,
            Noise::Rendered => Self::Rendered,
        }
    }
}

impl PoseSection {
    pub fn camera(&self, intrinsics: Intrinsics) -> Result<CameraModel, GeometryError> {
        CameraModel::from_axes(
            intrinsics,
            &Vector3::from(self.position_b_m),
            &Vector3::from(self.x_axis_b),
            &Vector3::from(self.z_axis_b),
        )
    }
}

impl CameraSection {
    /// The calibrated camera (what the estimator and the controller believe).
    pub fn calibrated(&self) -> Result<CameraModel, GeometryError> {
        self.pose.camera(self.intrinsics())
    }

    /// The true camera (what renders the frames): the calibrated one unless
    /// `true_pose` or `true_intrinsics` is set.
    pub fn actual(&self) -> Result<CameraModel, GeometryError> {
        self.true_pose.as_ref().unwrap_or(&self.pose).camera(self.true_intrinsics())
    }

    /// The calibrated intrinsics.
    pub fn intrinsics(&self) -> Intrinsics {
        self.section_intrinsics().intrinsics(self.width_px, self.height_px)
    }

    /// The true intrinsics: `true_intrinsics`, or the calibrated ones.
    pub fn true_intrinsics(&self) -> Intrinsics {
        self.true_intrinsics.unwrap_or_else(|| self.section_intrinsics()).intrinsics(self.width_px, self.height_px)
    }

    /// The calibrated intrinsics as a section (to edit into `true_intrinsics`).
    pub fn section_intrinsics(&self) -> IntrinsicsSection {
        IntrinsicsSection {
            fx_px: self.fx_px,
            fy_px: self.fy_px,
            skew_px: self.skew_px,
            principal_point_px: self.principal_point_px,
        }
    }
}

impl IntrinsicsSection {
    pub fn intrinsics(&self, width_px: u32, height_px: u32) -> Intrinsics {
        Intrinsics {
            fx: self.fx_px,
            fy: self.fy_px,
            skew: self.skew_px,
            u0: self.principal_point_px[0],
            v0: self.principal_point_px[1],
            width_px,
            height_px,
        }
    }
}

/// `[supervision]` (optional, every key optional): how old the real-time
/// loop's inputs may be before it holds the robot still. A key left out
/// takes the robot's default, a few of its frame periods (its
/// `Supervision` defaults in `robots`).
#[derive(Debug, Clone, Copy, Default, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SupervisionSection {
    /// The controller commands zero velocity while its newest lines were
    /// finished longer ago than this (ms), and resumes with fresh ones.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_lines_age_ms: Option<f64>,
    /// The same for the newest plant state (ms).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_state_age_ms: Option<f64>,
    /// The plant's watchdog: a command issued longer ago than this (ms)
    /// means zero velocity.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub command_timeout_ms: Option<f64>,
    /// A stage that has sent neither output nor heartbeat for this long
    /// (ms) has hung (default 1000). A dead stage (its process exited) and
    /// a stopped one (SIGSTOP) are seen at once, whatever this says.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hang_timeout_ms: Option<f64>,
    /// How many times a dead, stopped or hung stage is restarted in one
    /// run before the run fails (default 0: the first fault ends the run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub restarts: Option<u32>,
}
