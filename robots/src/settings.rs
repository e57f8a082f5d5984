//! The settings every robot's scenario has, whatever its schema, and the
//! real-time loop's age bounds.

use std::path::Path;

use kinematics::{Intrinsics, NoiseModel};
use scenario::{CameraSection, MeasurementSection, SupervisionSection};

use crate::run::MAX_COORDS;

/// The settings every robot's scenario has, whatever its schema.
#[derive(Debug, Clone, Copy)]
pub struct Settings<'a> {
    /// The scenario's `name` (output folders, titles).
    pub name: &'a str,
    /// The file it came from, for messages.
    pub origin: &'a Path,
    pub noise: NoiseModel,
    /// The control law's name.
    pub law: &'static str,
    /// The control period (s), also the lockstep tick.
    pub period_s: f64,
    pub duration_s: f64,
    /// The controller's joint-speed limit (rad/s): a command at it is saturated.
    pub max_joint_speed_rad_s: f64,
    /// The camera's image (rendered frames are this size).
    pub intrinsics: Intrinsics,
    /// The calibrated camera's pose, base → camera (`None` where the
    /// scenario's axes make none; validation refuses such a file).
    pub c_from_b: Option<nalgebra::Isometry3<f64>>,
    /// The real-time loop's age bounds.
    pub supervision: Supervision,
    /// The camera's frame rate in real time (frames/s; `None`: as fast as it renders).
    pub frame_rate_hz: Option<f64>,
    /// How rendered frames are read out (`[camera.render] readout`).
    pub readout: crate::readout::Readout,
    /// The law's gain λ (1/s).
    pub lambda_per_s: f64,
    /// The final position error under which a run has converged (m).
    pub tolerance_m: f64,
    /// The final orientation error under which it has (rad), for a robot
    /// with an orientation.
    pub tolerance_rad: Option<f64>,
    /// The start and the target in the robot's pose coordinates
    /// (`Robot::POSE` order, zeros after).
    pub start: [f64; MAX_COORDS],
    pub target: [f64; MAX_COORDS],
}

/// How old the real-time loop's inputs may be before it holds the robot
/// still: the scenario's `[supervision]`, each key left out from the
/// robot's `Robot::SUPERVISION`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervision {
    /// The controller's newest lines (s since they were finished).
    pub max_lines_age_s: f64,
    /// The controller's newest plant state (s since its stamp).
    pub max_state_age_s: f64,
    /// The plant's newest command (s since it was issued).
    pub command_timeout_s: f64,
    /// A stage silent (no output, no heartbeat) this long has hung (s).
    pub hang_timeout_s: f64,
    /// Restarts of failed stages allowed in one run.
    pub restarts: u32,
}

/// `supervision.hang_timeout_ms`'s default (s): well above the longest
/// frame of a rendered scene on a loaded llvmpipe machine.
pub const DEFAULT_HANG_TIMEOUT_S: f64 = 1.0;

impl Supervision {
    /// Bounds for a scene whose frames come within a few tens of ms.
    pub const DEFAULT: Self = Self {
        max_lines_age_s: 0.100,
        max_state_age_s: 0.020,
        command_timeout_s: 0.005,
        hang_timeout_s: DEFAULT_HANG_TIMEOUT_S,
        restarts: 0,
    };

    /// `section`'s bounds, the missing ones from `defaults`.
    pub fn resolve(section: &Option<SupervisionSection>, defaults: Self) -> Self {
        let s = section.unwrap_or_default();
        let ms = |v: Option<f64>, default_s: f64| v.map_or(default_s, |v| v * 1e-3);
        Self {
            max_lines_age_s: ms(s.max_lines_age_ms, defaults.max_lines_age_s),
            max_state_age_s: ms(s.max_state_age_ms, defaults.max_state_age_s),
            command_timeout_s: ms(s.command_timeout_ms, defaults.command_timeout_s),
            hang_timeout_s: ms(s.hang_timeout_ms, defaults.hang_timeout_s),
            restarts: s.restarts.unwrap_or(defaults.restarts),
        }
    }

    pub fn max_lines_age_ns(&self) -> u64 {
        (self.max_lines_age_s * 1e9).round() as u64
    }

    pub fn max_state_age_ns(&self) -> u64 {
        (self.max_state_age_s * 1e9).round() as u64
    }

    pub fn command_timeout_ns(&self) -> u64 {
        (self.command_timeout_s * 1e9).round() as u64
    }

    pub fn hang_timeout_ns(&self) -> u64 {
        (self.hang_timeout_s * 1e9).round() as u64
    }
}

impl Settings<'_> {
    /// Lockstep ticks in the run (`duration / period`, rounded).
    pub fn ticks(&self) -> u64 {
        (self.duration_s / self.period_s).round() as u64
    }

    /// The period in nanoseconds.
    pub fn period_ns(&self) -> u64 {
        (self.period_s * 1e9).round() as u64
    }
}

/// The sections every robot's scenario has, whatever its schema, for the
/// generic overrides (`--noise`, `--duration`, the studies' cameras).
pub struct Common<'a> {
    pub origin: &'a mut std::path::PathBuf,
    pub camera: &'a mut CameraSection,
    pub measurement: &'a mut MeasurementSection,
    /// The run's duration (s).
    pub duration_s: &'a mut f64,
}
