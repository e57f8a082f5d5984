//! The Delta's plant: integrates its three actuated joints from velocity
//! commands at a fixed step (zero-order hold), applies the actuators' speed
//! limits and an optional first-order actuator lag, keeps the assembly mode
//! it started in, and holds its own *true* geometry, separate from the
//! controller's model (so a scenario can set a calibration error).

use kinematics::GeometryError;
use nalgebra::Vector3;

use super::model::{AssemblyMode, Delta};
use crate::stage::{JointCommand, JointState};

/// Why the plant refused a step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("command contains a non-finite joint velocity {qdot:?} rad/s")]
    NonFiniteCommand { qdot: [f64; 3] },
    #[error("the step would take the robot where it cannot be assembled; stopped at θ = {q:.6?} rad: {source}")]
    NotAssemblable { q: [f64; 3], source: GeometryError },
    #[error("invalid plant configuration: {what} = {value}")]
    Config { what: &'static str, value: f64 },
}

/// Static parameters of the simulated plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantConfig {
    /// The true robot.
    pub robot: Delta,
    /// The assembly mode it is built in (kept for the whole run).
    pub assembly: AssemblyMode,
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

/// The simulated Delta.
#[derive(Debug, Clone)]
pub struct Plant {
    config: PlantConfig,
    q: Vector3<f64>,
    qdot: Vector3<f64>,
    stamp_ns: u64,
}

impl Plant {
    /// A plant at joint positions `q0`, which must be assemblable.
    pub fn new(config: PlantConfig, q0: Vector3<f64>) -> Result<Self, PlantError> {
        config.validate()?;
        config
            .robot
            .fk(&q0, config.assembly)
            .map_err(|e| PlantError::NotAssemblable { q: q0.into(), source: e.into() })?;
        Ok(Self { config, q: q0, qdot: Vector3::zeros(), stamp_ns: 0 })
    }

    /// The state to publish.
    pub fn state(&self) -> JointState<3> {
        JointState::new(self.stamp_ns, self.q, self.qdot)
    }

    /// Ground truth: the platform point in the plant's assembly mode.
    pub fn platform(&self) -> Vector3<f64> {
        // `new` and `step` only ever keep assemblable joint positions.
        self.config.robot.fk(&self.q, self.config.assembly).unwrap_or(Vector3::repeat(f64::NAN))
    }

    pub fn robot(&self) -> &Delta {
        &self.config.robot
    }

    /// Advance by `dt_s` holding `command` (zero-order hold). A step that would
    /// leave the assemblable set is refused: the joints stay where they were
    /// and their velocity is zero.
    pub fn step(&mut self, command: &JointCommand<3>, dt_s: f64, stamp_ns: u64) -> Result<(), PlantError> {
        let cmd = command.qdot;
        if !cmd.iter().all(|v| v.is_finite()) {
            self.qdot = Vector3::zeros();
            self.stamp_ns = stamp_ns;
            return Err(PlantError::NonFiniteCommand { qdot: cmd.into() });
        }
        let (q, qdot) = self.config.actuators().integrate((self.q, self.qdot), &cmd, dt_s);
        self.stamp_ns = stamp_ns;
        if let Err(e) = self.config.robot.fk(&q, self.config.assembly) {
            self.qdot = Vector3::zeros();
            return Err(PlantError::NotAssemblable { q: self.q.into(), source: e.into() });
        }
        self.q = q;
        self.qdot = qdot;
        Ok(())
    }
}

impl plant::PlantStage for Plant {
    type State = JointState<3>;
    type Command = JointCommand<3>;
    type Error = PlantError;

    fn state(&self) -> JointState<3> {
        Plant::state(self)
    }

    fn step(&mut self, command: &JointCommand<3>, dt_s: f64, stamp_ns: u64) -> Result<(), PlantError> {
        Plant::step(self, command, dt_s, stamp_ns)
    }

    fn resume(&mut self, state: &JointState<3>) -> Result<(), PlantError> {
        let q = state.q;
        self.config
            .robot
            .fk(&q, self.config.assembly)
            .map_err(|e| PlantError::NotAssemblable { q: q.into(), source: e.into() })?;
        (self.q, self.qdot, self.stamp_ns) = (q, Vector3::zeros(), state.stamp_ns);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> Plant {
        let robot = Delta::default_delta();
        let q0 = robot.ik(&Vector3::new(0.0, 0.0, -0.6)).unwrap();
        let config = PlantConfig {
            robot,
            assembly: AssemblyMode::Below,
            max_joint_speed_rad_s: 2.0,
            actuator_lag_s: 0.0,
            substeps: 1,
        };
        Plant::new(config, q0).unwrap()
    }

    #[test]
    fn resume_takes_a_published_state_at_rest_and_refuses_an_unassemblable_one() {
        let mut moved = plant();
        let c = JointCommand { state_stamp_ns: 0, qdot: Vector3::new(0.3, -0.1, 0.2) };
        for k in 1..=50 {
            moved.step(&c, 1e-3, k * 1_000_000).unwrap();
        }
        let mut fresh = plant();
        plant::PlantStage::resume(&mut fresh, &moved.state()).unwrap();
        assert_eq!((fresh.state().q, fresh.state().stamp_ns), (moved.state().q, moved.state().stamp_ns));
        assert_eq!(fresh.state().qdot, Vector3::zeros());
        assert_eq!(fresh.platform(), moved.platform());
        let bad = JointState { q: Vector3::new(f64::NAN, 0.0, 0.0), ..moved.state() };
        assert!(plant::PlantStage::resume(&mut fresh, &bad).is_err());
        assert_eq!(fresh.state().q, moved.state().q, "a refused state changes nothing");
    }

    #[test]
    fn a_held_command_moves_the_joints_and_the_platform_follows() {
        let mut p = plant();
        let start = p.platform();
        assert!((start - Vector3::new(0.0, 0.0, -0.6)).norm() < 1e-12);
        let c = JointCommand { state_stamp_ns: 0, qdot: Vector3::new(0.1, 0.1, 0.1) };
        for k in 1..=100 {
            p.step(&c, 1e-3, k * 1_000_000).unwrap();
        }
        let s = p.state();
        assert_eq!(s.stamp_ns, 100_000_000);
        assert!((s.q - (plant().state().q + Vector3::repeat(0.01))).norm() < 1e-12);
        // every upper arm lowered equally: the platform moves straight down
        let moved = p.platform() - start;
        assert!(moved.z < -1e-3 && moved.xy().norm() < 1e-12, "{moved:?}");
    }

    #[test]
    fn commands_are_clamped_and_garbage_is_refused_without_moving() {
        let mut p = plant();
        let q0 = p.state().q;
        p.step(&JointCommand { state_stamp_ns: 0, qdot: Vector3::new(50.0, 0.0, -50.0) }, 1e-3, 1).unwrap();
        assert_eq!(p.state().qdot, Vector3::new(2.0, 0.0, -2.0));
        let q1 = p.state().q;
        let e = p.step(&JointCommand { state_stamp_ns: 0, qdot: Vector3::new(f64::NAN, 0.0, 0.0) }, 1e-3, 2);
        assert!(matches!(e, Err(PlantError::NonFiniteCommand { .. })));
        assert_eq!((p.state().q, p.state().qdot), (q1, Vector3::zeros()));
        assert!((q1 - q0).norm() > 0.0);
    }

    #[test]
    fn a_step_out_of_the_assemblable_set_is_refused() {
        let mut p = plant();
        let q = p.state().q;
        // θ + (−3, −1, 0) rad: the forearms' sphere centres spread wider than l_b
        let e = p.step(&JointCommand { state_stamp_ns: 0, qdot: Vector3::new(-2.0, -2.0 / 3.0, 0.0) }, 1.5, 1);
        assert!(matches!(e, Err(PlantError::NotAssemblable { .. })), "{e:?}");
        assert_eq!(p.state().q, q);
    }
}
