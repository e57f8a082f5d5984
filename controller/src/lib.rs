//! The controller stage, for every robot: the trait a robot's control law
//! implements ([`ControllerStage`]: a command, or none and the caller
//! commands zero), why a law has no answer ([`ControlError`]), and what the
//! laws share: the joint-speed saturation, `line-joint`'s sub-goal distance,
//! the fixed-size pseudo-inverse ([`pinv`]), the line features and the
//! joint-space line law ([`lines`]) and the line-feature metric
//! ([`metric`]). Each robot's laws (its interaction matrices and their
//! formulas) live in its `robots` module.

pub mod lines;
pub mod metric;
pub mod pinv;
pub mod stage;

pub use lines::{line_features, line_is_finite, JointLineLaw};
pub use metric::{shrink_along, weight_moments, MOMENT_DEPTH_WEIGHT};
pub use pinv::{pinv, Pinv, PINV_RELATIVE_EPS};
pub use stage::{ControlStep, ControllerStage};

use kinematics::GeometryError;
use nalgebra::SVector;

/// Why a law could not produce a command (the command is then zero).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("leg {leg} has no valid line estimate")]
    LegInvalid { leg: usize },
    #[error("model: {0}")]
    Model(#[from] GeometryError),
    #[error("interaction matrix has no pseudo-inverse: {0}")]
    PseudoInverse(&'static str),
    #[error("invalid controller configuration: {what} = {value}")]
    Config { what: &'static str, value: f64 },
}

/// Checks a law's gain `λ` (1/s) and its joint-speed limit (rad/s): both
/// finite and positive.
pub fn check_gains(lambda_per_s: f64, max_joint_speed_rad_s: f64) -> Result<(), ControlError> {
    if !(lambda_per_s > 0.0) || !lambda_per_s.is_finite() {
        return Err(ControlError::Config { what: "lambda_per_s", value: lambda_per_s });
    }
    if !(max_joint_speed_rad_s > 0.0) || !max_joint_speed_rad_s.is_finite() {
        return Err(ControlError::Config { what: "max_joint_speed_rad_s", value: max_joint_speed_rad_s });
    }
    Ok(())
}

/// `line-joint`'s sub-goal: with `to_target` the joint-space step to the
/// target's joints, the fraction of it to aim at, `δ / max_i |Δq_i|` with
/// `δ = q̇_max / λ`, while some joint is further than `δ` (the distance from
/// which the saturation binds anyway); `None` within `δ`, where the law
/// servoes on the target's own features. Aiming a saturation distance ahead
/// keeps the linearisation valid over the step, so far targets are reached
/// along the segment rather than left in a local minimum of the feature
/// error.
pub fn sub_goal_fraction<const N: usize>(
    to_target: &SVector<f64, N>,
    lambda_per_s: f64,
    max_joint_speed_rad_s: f64,
) -> Option<f64> {
    let delta = max_joint_speed_rad_s / lambda_per_s;
    let far = to_target.amax();
    (far > delta).then(|| delta / far)
}

/// `line-joint`'s sub-goal for revolute joints at `q` and a target's joints
/// `target`: the point [`sub_goal_fraction`] along the segment between them
/// (each joint's difference wrapped to (−π, π]); `None` within the
/// saturation distance.
pub fn sub_goal_joints<const N: usize>(
    q: &SVector<f64, N>,
    target: &SVector<f64, N>,
    lambda_per_s: f64,
    max_joint_speed_rad_s: f64,
) -> Option<SVector<f64, N>> {
    let dq = (target - q).map(kinematics::wrap_angle);
    Some(q + dq * sub_goal_fraction(&dq, lambda_per_s, max_joint_speed_rad_s)?)
}

/// Scale `q̇` so no joint exceeds `max`; the direction of `q̇` is kept.
pub fn saturate<const N: usize>(qdot: SVector<f64, N>, max: f64) -> (SVector<f64, N>, bool) {
    let peak = qdot.amax();
    if peak > max {
        (qdot * (max / peak), true)
    } else {
        (qdot, false)
    }
}

/// [`saturate`], then the command checked: errors unless every joint
/// velocity is finite.
pub fn saturate_finite<const N: usize>(
    qdot: SVector<f64, N>,
    max: f64,
) -> Result<(SVector<f64, N>, bool), ControlError> {
    let (qdot, saturated) = saturate(qdot, max);
    if !qdot.iter().all(|v| v.is_finite()) {
        return Err(ControlError::PseudoInverse("non-finite joint velocity"));
    }
    Ok((qdot, saturated))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector6};

    #[test]
    fn sub_goals_lie_a_saturation_distance_ahead() {
        // δ = 2 / 5 = 0.4 rad
        let f = sub_goal_fraction(&Vector2::new(1.6, -0.8), 5.0, 2.0).unwrap();
        assert!((f - 0.25).abs() < 1e-15);
        assert!(((Vector2::new(1.6, -0.8) * f).amax() - 0.4).abs() < 1e-15);
        assert_eq!(sub_goal_fraction(&Vector2::new(0.4, -0.39), 5.0, 2.0), None);
        assert_eq!(sub_goal_fraction(&Vector2::new(f64::NAN, 0.0), 5.0, 2.0), None);
    }

    #[test]
    fn saturation_scales_the_whole_command_and_keeps_its_direction() {
        assert_eq!(saturate(Vector2::new(1.0, -0.5), 2.0), (Vector2::new(1.0, -0.5), false));
        let (q, hit) = saturate(Vector6::new(4.0, -1.0, 0.0, 2.0, -8.0, 1.0), 2.0);
        assert!(hit);
        assert_eq!(q, Vector6::new(1.0, -0.25, 0.0, 0.5, -2.0, 0.25));
        assert!(!saturate(Vector2::new(2.0, -2.0), 2.0).1, "at the limit is not over it");
        assert_eq!(saturate_finite(Vector2::new(4.0, -1.0), 2.0), Ok((Vector2::new(2.0, -0.5), true)));
        let nan = saturate_finite(Vector2::new(f64::NAN, 0.0), 2.0);
        assert_eq!(nan, Err(ControlError::PseudoInverse("non-finite joint velocity")));
    }
}
