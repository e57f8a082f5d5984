//! What every robot's camera offers the loop: the trait the lockstep runner
//! and the camera process drive, whatever the robot.

use kinematics::RowSpans;

use crate::error::CameraError;
use crate::gpu::FrameTiming;

/// A robot's camera: the exact edges of its observed legs through a noise
/// model, or rendered frames of the whole robot.
pub trait CameraStage: Send {
    /// The plant state it is shown (with the true pose where needed).
    type State;
    /// The observed legs' edges (exact-edge cameras).
    type Edges: Copy + Send + 'static;

    /// A line naming what makes the measurements.
    fn describe(&self) -> String;

    /// The image size (width, height) when this camera renders frames;
    /// `None` when it measures exact edges.
    fn frame_size(&self) -> Option<(u32, u32)>;

    /// The legs' edges at `state` (exact-edge cameras only).
    fn observe(&self, state: &Self::State) -> Result<Self::Edges, CameraError>;

    /// Renders `state` into `out` (rendering cameras only).
    fn capture(&mut self, state: &Self::State, out: &mut [u8]) -> Result<(), CameraError>;

    /// As [`CameraStage::capture`], into a buffer that holds
    /// [`CameraStage::background_grey`] at every pixel already.
    fn capture_over_background(&mut self, state: &Self::State, out: &mut [u8]) -> Result<(), CameraError>;

    /// Renders `state` into `out` reading out only the pixels `windows`
    /// holds (every pixel for a full [`RowSpans`]), each with the value
    /// (noise included) it has in the whole frame; every other pixel of
    /// `out` is left as it was (rendering cameras only).
    fn capture_windows(&mut self, state: &Self::State, windows: &RowSpans, out: &mut [u8]) -> Result<(), CameraError>;

    /// The frame's background grey level (rendering cameras; 0 otherwise).
    fn background_grey(&self) -> u8;

    /// Where the last frame's render time went, where the renderer splits it.
    fn last_timing(&self) -> Option<FrameTiming>;

    /// The size of one frame in bytes (8-bit grey), when it renders.
    fn frame_len(&self) -> Option<usize> {
        self.frame_size().map(|(w, h)| w as usize * h as usize)
    }
}
