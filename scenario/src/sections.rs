//! The `[plant]`, `[controller]` and `[run]` tables of a robot whose start
//! and target are one point each (`start_m`, `target_m`), and the words its
//! modes and laws are written with. Field names carry their units.

use serde::{Deserialize, Serialize};

/// `[plant]`: the start point `S` (`[f64; N]`), the actuators, and the true
/// geometry `G` where it differs from the model (a calibration error).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlantSection<S, G> {
    /// Initial end-effector point (the plant starts at its true robot's IK of it).
    pub start_m: S,
    pub max_joint_speed_rad_s: f64,
    /// First-order actuator lag (s); 0 for none.
    pub actuator_lag_s: f64,
    /// Integration substeps per control period.
    pub substeps: u32,
    /// The plant's true geometry, if it differs from the model.
    pub true_geometry: Option<G>,
}

/// The control laws by the names a scenario and `--controller` use.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LawName {
    Direction,
    Line,
    /// The line features servoed through the joints.
    #[serde(rename = "line-joint")]
    LineJoint,
}

impl LawName {
    /// The name as a scenario writes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Direction => "direction",
            Self::Line => "line",
            Self::LineJoint => "line-joint",
        }
    }
}

/// Where the desired features come from.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum DesiredSource {
    /// The model's leg lines at the target.
    Model,
    /// The lines measured in an image taken at the target ("teach by showing").
    Image,
}

/// Which of a robot's two assembly modes, `"below"` or `"above"` (what
/// each means is the robot's; `Below` by default).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Hash, Default)]
#[serde(rename_all = "lowercase")]
pub enum Assembly {
    #[default]
    Below,
    Above,
}

impl Assembly {
    /// The word used in scenarios and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::Below => "below",
            Self::Above => "above",
        }
    }
}

/// `[controller]`: the law, its gain, period and speed limit, where its
/// desired features come from.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    pub law: LawName,
    pub lambda_per_s: f64,
    pub period_s: f64,
    pub max_joint_speed_rad_s: f64,
    pub desired: DesiredSource,
    /// Optional, `line-joint` only (default `true`): aim at sub-goals along
    /// the joint-space segment while far from the target's joints; `false`
    /// servoes on the target's lines from the first tick (the law as
    /// written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sub_goals: Option<bool>,
}

/// `[run]`: the target point `T` (`[f64; N]`), how long, when it has
/// converged, the seed.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSection<T> {
    /// The end-effector point to reach.
    pub target_m: T,
    pub duration_s: f64,
    /// Final position error under which the run counts as converged.
    pub tolerance_m: f64,
    /// Seed of every random choice (image noise).
    pub seed: u64,
}
