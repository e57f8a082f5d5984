//! What every robot's plant offers the loop: the trait the lockstep runner
//! and the plant process drive, whatever the robot.

/// A robot's simulated plant: publishes its state, integrates a command.
pub trait PlantStage: Send {
    /// What the plant publishes each tick: the joints (encoders), with the
    /// simulation's true pose where the joints alone do not fix it.
    type State: Copy + Send + 'static;
    /// Joint velocities to hold until the next command.
    type Command: Copy + Send + 'static;
    type Error: std::fmt::Display;

    fn state(&self) -> Self::State;

    /// Advances by `dt_s` holding `command`; the new state is stamped
    /// `stamp_ns`. On an error the plant holds still where it was.
    fn step(&mut self, command: &Self::Command, dt_s: f64, stamp_ns: u64) -> Result<(), Self::Error>;

    /// Puts the plant where `state` says (a state it published: the joints,
    /// and the true pose where the state carries one), at rest. This is how
    /// a restarted plant process takes the robot over where the one before
    /// it left it, as a real robot's driver reads its encoders. A state that
    /// cannot be assembled is refused and the plant stays as it was.
    fn resume(&mut self, state: &Self::State) -> Result<(), Self::Error>;
}
