//! The actuators every robot's plant has: velocity-commanded joints with a
//! speed limit, an optional first-order lag, integrated in substeps of the
//! control period (zero-order hold).

use nalgebra::SVector;

/// A plant's actuators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuators {
    /// Speed limit per joint (rad/s); commands are clamped to it.
    pub max_joint_speed_rad_s: f64,
    /// First-order lag time constant (s); 0 for ideal velocity actuators.
    pub actuator_lag_s: f64,
    /// Integration substeps per control period.
    pub substeps: u32,
}

impl Actuators {
    /// `Err((key, value))` naming the first bad parameter: the limit finite
    /// and positive, the lag finite and not negative, at least one substep.
    pub fn check(&self) -> Result<(), (&'static str, f64)> {
        if !(self.max_joint_speed_rad_s > 0.0) || !self.max_joint_speed_rad_s.is_finite() {
            return Err(("max_joint_speed_rad_s", self.max_joint_speed_rad_s));
        }
        if !(self.actuator_lag_s >= 0.0) || !self.actuator_lag_s.is_finite() {
            return Err(("actuator_lag_s", self.actuator_lag_s));
        }
        if self.substeps == 0 {
            return Err(("substeps", 0.0));
        }
        Ok(())
    }

    /// The command each joint follows: `qdot` clamped to the speed limit.
    pub fn target<const N: usize>(&self, qdot: &SVector<f64, N>) -> SVector<f64, N> {
        let limit = self.max_joint_speed_rad_s;
        qdot.map(|v| v.clamp(-limit, limit))
    }

    /// The length of one substep of a `dt_s` period.
    pub fn substep_s(&self, dt_s: f64) -> f64 {
        dt_s / f64::from(self.substeps)
    }

    /// Joints and velocities after one substep of `h` seconds following
    /// `target`: with a lag `τ`, the exact discretisation of
    /// `q̈ = (target − q̇)/τ` and the exact integral of the velocity over the
    /// substep; without, `q̇ = target`.
    pub fn substep<const N: usize>(
        &self,
        (q, qdot): (SVector<f64, N>, SVector<f64, N>),
        target: &SVector<f64, N>,
        h: f64,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let tau = self.actuator_lag_s;
        if tau > 0.0 {
            let a = (-h / tau).exp();
            (q + (target * h + (qdot - target) * tau * (1.0 - a)), target + (qdot - target) * a)
        } else {
            (q + target * h, *target)
        }
    }

    /// Joints and velocities after a whole period `dt_s` holding `qdot_cmd`.
    pub fn integrate<const N: usize>(
        &self,
        state: (SVector<f64, N>, SVector<f64, N>),
        qdot_cmd: &SVector<f64, N>,
        dt_s: f64,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let (target, h) = (self.target(qdot_cmd), self.substep_s(dt_s));
        (0..self.substeps).fold(state, |s, _| self.substep(s, &target, h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    const IDEAL: Actuators = Actuators { max_joint_speed_rad_s: 2.0, actuator_lag_s: 0.0, substeps: 4 };

    #[test]
    fn ideal_actuators_follow_the_clamped_command_at_once() {
        let (q, qdot) = IDEAL.integrate((Vector2::new(0.1, 0.2), Vector2::zeros()), &Vector2::new(1.0, -5.0), 0.01);
        assert_eq!(qdot, Vector2::new(1.0, -2.0));
        assert!((q - Vector2::new(0.11, 0.18)).norm() < 1e-15);
    }

    #[test]
    fn a_lag_is_integrated_exactly_whatever_the_substeps() {
        let lagged = |substeps| Actuators { actuator_lag_s: 0.05, substeps, ..IDEAL };
        let start = (Vector2::zeros(), Vector2::zeros());
        let cmd = Vector2::new(1.0, 0.5);
        let (q1, v1) = lagged(1).integrate(start, &cmd, 0.1);
        let (q8, v8) = lagged(8).integrate(start, &cmd, 0.1);
        // q̇(t) = c (1 − e^{−t/τ}), q(t) = c (t − τ (1 − e^{−t/τ}))
        let e = (-0.1f64 / 0.05).exp();
        assert!((v1 - cmd * (1.0 - e)).norm() < 1e-15 && (v8 - v1).norm() < 1e-14);
        assert!((q1 - cmd * (0.1 - 0.05 * (1.0 - e))).norm() < 1e-15 && (q8 - q1).norm() < 1e-14);
    }

    #[test]
    fn bad_parameters_are_named() {
        assert_eq!(IDEAL.check(), Ok(()));
        assert_eq!(
            Actuators { max_joint_speed_rad_s: f64::NAN, ..IDEAL }.check().unwrap_err().0,
            "max_joint_speed_rad_s"
        );
        assert_eq!(Actuators { actuator_lag_s: -1.0, ..IDEAL }.check(), Err(("actuator_lag_s", -1.0)));
        assert_eq!(Actuators { substeps: 0, ..IDEAL }.check(), Err(("substeps", 0.0)));
    }
}
