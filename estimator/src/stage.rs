//! What every robot's estimator offers the loop: the trait the lockstep
//! runner and the estimator process drive, whatever the robot.

use kinematics::Windows;

use crate::GreyImage;

/// A robot's estimator: leg lines (and the pose they give) from the
/// camera's exact edges or from a rendered frame.
pub trait EstimatorStage: Send {
    type Edges;
    /// What it publishes: the legs' lines, which are valid, and the pose
    /// (`None` when it could not be estimated; the controller then commands zero).
    type Lines: Copy + Send + 'static;

    /// Lines from exact edges.
    fn update(&mut self, edges: &Self::Edges) -> Self::Lines;

    /// Lines from a frame of the state stamped `state_stamp_ns`.
    fn update_from_image(&mut self, image: &GreyImage<'_>, state_stamp_ns: u64) -> Self::Lines;

    /// Takes up tracking from `lines`, an estimate this robot's estimator
    /// published: its valid lines (and pose) become the predictions the
    /// next frame is searched around. This is how a restarted estimator
    /// process finds the legs where they are, not where the run started.
    fn resume(&mut self, lines: &Self::Lines);

    /// Fills `out` (cleared by the caller) with the windows the next frame
    /// should hold: every pixel this frame's searches may read around
    /// their next predictions (`out.full` when a whole frame is needed: the
    /// first frame, a read refused, a search that does not track). By
    /// default a whole frame.
    fn next_windows(&self, out: &mut Windows) {
        out.full = true;
    }

    /// Reads the last frame refused because its windows did not hold them
    /// (0 for a whole frame): a result got from a frame with any is not
    /// what the whole frame gives.
    fn missed_reads(&self) -> u32 {
        0
    }

    /// Keeps (or stops keeping) the edge points of each frame's fits, for a
    /// recording; off by default, when it costs nothing. The lines do not
    /// depend on it.
    fn keep_edge_points(&mut self, _on: bool) {}

    /// The last frame's edge points, per observed leg and edge: each point
    /// with whether the robust fit kept it. Empty unless kept.
    fn edge_points(&self) -> &[[crate::EdgePoints; 2]] {
        &[]
    }

    /// The last frame's fitted edges (pixel lines `ℓ`, `ℓᵀ (u, v, 1) = 0`),
    /// per observed leg and edge (`None`: no fit). Empty unless kept.
    fn fitted_edges(&self) -> &[[crate::FittedEdge; 2]] {
        &[]
    }
}
