//! The five-bar's plant: integrates its two actuated joints from velocity
//! commands at a fixed step (zero-order hold), applies the actuators' speed
//! limits and an optional first-order actuator lag, keeps the assembly mode
//! it started in, and holds its own *true* geometry, separate from the
//! controller's model (so a scenario can set a calibration error).

use crate::fivebar::model::FiveBar;
use crate::stage::{JointCommand, JointState};
use kinematics::GeometryError;
use nalgebra::Vector2;

/// Why the plant refused a step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("command contains a non-finite joint velocity ({qdot1}, {qdot2}) rad/s")]
    NonFiniteCommand { qdot1: f64, qdot2: f64 },
    #[error(
        "the step would take the robot where it cannot be assembled; stopped at q = ({q1:.6}, {q2:.6}) rad: {source}"
    )]
    NotAssemblable { q1: f64, q2: f64, source: GeometryError },
    #[error("invalid plant configuration: {what} = {value}")]
    Config { what: &'static str, value: f64 },
}

/// Static parameters of the simulated plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantConfig {
    /// The true robot (geometry and assembly mode).
    pub robot: FiveBar,
    /// Actuator speed limit per joint (rad/s); commands are clamped to it.
    pub max_joint_speed_rad_s: f64,
    /// First-order actuator lag time constant (s); 0 for none.
    pub actuator_lag_s: f64,
    /// Integration substeps per `step` call.
    pub substeps: u32,
}

impl PlantConfig {
    /// Its actuators.
    pub fn actuators(&self) -> plant::Actuators {
        plant::Actuators {
            max_joint_speed_rad_s: self.max_joint_speed_rad_s,
            actuator_lag_s: self.actuator_lag_s,
            substeps: self.substeps,
        }
    }

    pub fn validate(&self) -> Result<(), PlantError> {
        self.actuators().check().map_err(|(what, value)| PlantError::Config { what, value })
    }
}

/// The simulated five-bar.
#[derive(Debug, Clone)]
pub struct Plant {
    config: PlantConfig,
    q: Vector2<f64>,
    qdot: Vector2<f64>,
    stamp_ns: u64,
}

impl Plant {
    /// A plant at joint positions `q0`, which must be assemblable.
    pub fn new(config: PlantConfig, q0: Vector2<f64>) -> Result<Self, PlantError> {
        config.validate()?;
        config.robot.fk(&q0).map_err(|source| PlantError::NotAssemblable { q1: q0[0], q2: q0[1], source })?;
        Ok(Self { config, q: q0, qdot: Vector2::zeros(), stamp_ns: 0 })
    }

    /// The state to publish.
    pub fn state(&self) -> JointState<2> {
        JointState::new(self.stamp_ns, self.q, self.qdot)
    }

    /// Ground truth: the end-effector position in the plant's assembly mode.
    pub fn end_effector(&self) -> Vector2<f64> {
        // `new` and `step` only ever keep assemblable joint positions.
        self.config.robot.fk(&self.q).unwrap_or(Vector2::new(f64::NAN, f64::NAN))
    }

    pub fn robot(&self) -> &FiveBar {
        &self.config.robot
    }

    /// Advance by `dt_s` holding `command` (zero-order hold). A step that would
    /// leave the assemblable set is refused: the joints stay where they were
    /// and their velocity is zero.
    pub fn step(&mut self, command: &JointCommand<2>, dt_s: f64, stamp_ns: u64) -> Result<(), PlantError> {
        let cmd = command.qdot;
        if !cmd.iter().all(|v| v.is_finite()) {
            self.qdot = Vector2::zeros();
            self.stamp_ns = stamp_ns;
            return Err(PlantError::NonFiniteCommand { qdot1: cmd[0], qdot2: cmd[1] });
        }
        let (q, qdot) = self.config.actuators().integrate((self.q, self.qdot), &cmd, dt_s);
        self.stamp_ns = stamp_ns;
        if let Err(source) = self.config.robot.fk(&q) {
            self.qdot = Vector2::zeros();
            return Err(PlantError::NotAssemblable { q1: self.q[0], q2: self.q[1], source });
        }
        self.q = q;
        self.qdot = qdot;
        Ok(())
    }
}

impl plant::PlantStage for Plant {
    type State = JointState<2>;
    type Command = JointCommand<2>;
    type Error = PlantError;

    fn state(&self) -> JointState<2> {
        Plant::state(self)
    }

    fn step(&mut self, command: &JointCommand<2>, dt_s: f64, stamp_ns: u64) -> Result<(), PlantError> {
        Plant::step(self, command, dt_s, stamp_ns)
    }

    fn resume(&mut self, state: &JointState<2>) -> Result<(), PlantError> {
        let q = state.q;
        self.config.robot.fk(&q).map_err(|source| PlantError::NotAssemblable { q1: q[0], q2: q[1], source })?;
        (self.q, self.qdot, self.stamp_ns) = (q, Vector2::zeros(), state.stamp_ns);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> PlantConfig {
        PlantConfig { robot: FiveBar::thesis(), max_joint_speed_rad_s: 2.0, actuator_lag_s: 0.0, substeps: 1 }
    }

    fn c0_q() -> Vector2<f64> {
        FiveBar::thesis().ik(&Vector2::new(0.0, 0.196)).unwrap()
    }

    #[test]
    fn resume_takes_a_published_state_at_rest_and_refuses_an_unassemblable_one() {
        let mut moved = Plant::new(config(), c0_q()).unwrap();
        let cmd = JointCommand { state_stamp_ns: 0, qdot: Vector2::new(0.3, -0.2) };
        for k in 1..=50 {
            moved.step(&cmd, 0.001, k * 1_000_000).unwrap();
        }
        let mut fresh = Plant::new(config(), c0_q()).unwrap();
        plant::PlantStage::resume(&mut fresh, &moved.state()).unwrap();
        assert_eq!((fresh.state().q, fresh.state().stamp_ns), (moved.state().q, moved.state().stamp_ns));
        assert_eq!(fresh.state().qdot, Vector2::zeros());
        assert_eq!(fresh.end_effector(), moved.end_effector());
        // B1 straight up, B2 straight down: 0.81 m apart, the distal legs reach 0.70
        let apart =
            JointState { q: Vector2::new(std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2), ..moved.state() };
        assert!(matches!(plant::PlantStage::resume(&mut fresh, &apart), Err(PlantError::NotAssemblable { .. })));
        assert_eq!(fresh.state().q, moved.state().q, "a refused state changes nothing");
    }

    #[test]
    fn integrates_a_constant_velocity_exactly() {
        let mut p = Plant::new(config(), c0_q()).unwrap();
        let cmd = JointCommand { state_stamp_ns: 0, qdot: Vector2::new(0.1, -0.2) };
        for k in 1..=100 {
            p.step(&cmd, 0.001, k * 1_000_000).unwrap();
        }
        assert!((p.state().q - (c0_q() + Vector2::new(0.01, -0.02))).norm() < 1e-14);
        assert_eq!(p.state().stamp_ns, 100_000_000);
    }

    #[test]
    fn speed_limit_clamps_each_joint() {
        let mut p = Plant::new(config(), c0_q()).unwrap();
        p.step(&JointCommand { state_stamp_ns: 0, qdot: Vector2::new(5.0, -0.5) }, 0.01, 1).unwrap();
        assert_eq!(p.state().qdot, Vector2::new(2.0, -0.5));
    }

    #[test]
    fn actuator_lag_approaches_the_command_and_substeps_agree() {
        let mut cfg = config();
        cfg.actuator_lag_s = 0.02;
        let mut a = Plant::new(cfg, c0_q()).unwrap();
        cfg.substeps = 10;
        let mut b = Plant::new(cfg, c0_q()).unwrap();
        let cmd = JointCommand { state_stamp_ns: 0, qdot: Vector2::new(1.0, 0.0) };
        for k in 0..20 {
            a.step(&cmd, 0.001, k).unwrap();
            b.step(&cmd, 0.001, k).unwrap();
        }
        // after one time constant: 1 − e^{-1} of the command
        assert!((a.state().qdot[0] - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
        assert!((a.state().q - b.state().q).norm() < 1e-14);
    }

    #[test]
    fn keeps_its_assembly_mode_and_refuses_to_disassemble() {
        let mut p = Plant::new(config(), c0_q()).unwrap();
        assert_eq!(
            p.robot().assembly_mode_of(&p.state().q, &p.end_effector()),
            crate::fivebar::model::AssemblyMode::Below
        );
        // open the elbows until the distal links cannot close
        let cmd = JointCommand { state_stamp_ns: 0, qdot: Vector2::new(2.0, -2.0) };
        let mut refused = false;
        for k in 0..2000 {
            if p.step(&cmd, 0.001, k).is_err() {
                refused = true;
                break;
            }
        }
        assert!(refused);
        assert!(p.robot().fk(&p.state().q).is_ok());
        assert_eq!(p.state().qdot, Vector2::zeros());
    }

    #[test]
    fn non_finite_command_is_refused_and_zeroes_velocity() {
        let mut p = Plant::new(config(), c0_q()).unwrap();
        let err = p.step(&JointCommand { state_stamp_ns: 0, qdot: Vector2::new(f64::NAN, 0.0) }, 0.001, 1);
        assert!(matches!(err, Err(PlantError::NonFiniteCommand { .. })));
        assert_eq!(p.state().q, c0_q());
    }
}
