//! Errors of the geometric computations.

/// What can go wrong in a geometric computation. Each variant names the
/// quantity that made the problem ill-posed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    #[error("line direction has zero length")]
    ZeroDirection,
    #[error("the lines are (nearly) parallel: their closest point is not defined (conditioning {condition:.3e})")]
    ParallelLines { condition: f64 },
    #[error("need at least two lines for a closest point, got {count}")]
    TooFewLines { count: usize },
    #[error("line is (nearly) parallel to the plane: n·u = {n_dot_u:.3e}")]
    LineParallelToPlane { n_dot_u: f64 },
    #[error(
        "camera centre is inside or on the cylinder: distance of the axis {distance_m:.6} m ≤ radius {radius_m:.6} m"
    )]
    CameraInsideCylinder { distance_m: f64, radius_m: f64 },
    #[error("the two edge normals are (nearly) parallel: no cylinder axis can be recovered")]
    DegenerateEdges,
    #[error("image line is degenerate (zero normal)")]
    DegenerateImageLine,
    #[error("point is behind the camera (depth {depth_m:.6} m)")]
    BehindCamera { depth_m: f64 },
    #[error("target ({x:.4}, {y:.4}) m is out of reach of leg {leg} (discriminant {discriminant:.3e} < 0)")]
    Unreachable { x: f64, y: f64, leg: usize, discriminant: f64 },
    #[error("distal circles do not meet for q = ({q1:.6}, {q2:.6}) rad: |B1B2| = {distance_m:.6} m")]
    NotAssemblable { q1: f64, q2: f64, distance_m: f64 },
    #[error("Jacobian is singular: {what} = {value:.3e}")]
    Singular { what: &'static str, value: f64 },
    #[error("non-finite value in {what}")]
    NotFinite { what: &'static str },
    #[error("invalid {what}: {value}")]
    Invalid { what: &'static str, value: f64 },
    #[error(
        "arm {arm} cannot reach its point: {reach_m:.6} m from the sun centre, outside [{min_m:.6}, {max_m:.6}] m"
    )]
    ArmOutOfReach { arm: usize, reach_m: f64, min_m: f64, max_m: f64 },
    #[error("slide of leg {leg} is off its rod: {slide_m:.6} m outside [0, {length_m:.6}] m")]
    SlideOffRod { leg: usize, slide_m: f64, length_m: f64 },
    #[error("the platform cannot be assembled on arm points (x_i, z_i) = {arm_points_m:?} m: the constraints |B_i − B_j| = d3 have no real solution")]
    NoAssemblyMode { arm_points_m: [[f64; 2]; 3] },
    #[error("forward-kinematics Newton did not converge in {iterations} iterations (constraint residual {residual_m2:.3e} m²)")]
    NewtonDiverged { iterations: usize, residual_m2: f64 },
}
