//! What every robot's estimator offers the loop: the trait the lockstep
//! runner and the estimator process drive, whatever the robot.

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
