//! What every robot's controller offers the loop: the trait the lockstep
//! runner and the controller process drive, whatever the robot.

/// One control tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlStep<C> {
    pub command: C,
    /// Norm of the law's own feature error.
    pub feature_error: f64,
    /// Whether the command was scaled down by the saturation.
    pub saturated: bool,
}

/// A robot's control law on the newest lines and plant state.
pub trait ControllerStage: Send + Sync {
    type State;
    type Lines;
    type Command;

    /// The law's name as a scenario and `--controller` write it.
    fn law(&self) -> &'static str;

    /// The command for the newest lines and state, or `None` when the law
    /// has no answer (a leg not seen, no pose, a singular matrix): the
    /// caller then commands zero velocity.
    fn step(&self, state: &Self::State, lines: &Self::Lines) -> Option<ControlStep<Self::Command>>;
}
