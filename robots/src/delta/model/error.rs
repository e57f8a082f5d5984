//! Errors of the Delta model: one enum for the whole family (geometry,
//! kinematics, the laws' matrices), each variant naming the quantity that
//! made the problem ill-posed and its value.

use kinematics::GeometryError;

/// What can go wrong in the Delta model. `arm` fields are 1-based (the
/// the arm numbers 1, 2, 3 of `docs/delta.md`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeltaError {
    /// A geometric parameter is out of range.
    #[error("invalid Delta geometry: {field} = {value} ({reason})")]
    InvalidGeometry {
        /// The field of [`super::DeltaGeometry`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// An arm index outside `0..3`.
    #[error("no arm with index {index} (0, 1 or 2)")]
    ArmIndex {
        /// The 0-based index given.
        index: usize,
    },
    /// A NaN or infinite input.
    #[error("non-finite value in {what}")]
    NotFinite {
        /// Which input.
        what: &'static str,
    },
    /// `|G| > √(E² + F²)`: no angle `θ` puts the elbow at `l_b` from `C_i`.
    #[error(
        "platform point ({x_m:.6}, {y_m:.6}, {z_m:.6}) m is out of reach of arm {arm}: \
         |G| = {g_m2:.6e} m² > √(E² + F²) = {ef_m2:.6e} m²"
    )]
    Unreachable {
        /// 1-based arm number.
        arm: usize,
        /// Platform point, base frame (m).
        x_m: f64,
        /// Platform point, base frame (m).
        y_m: f64,
        /// Platform point, base frame (m).
        z_m: f64,
        /// `G = l_b² − l_a² − |q|²` (m²).
        g_m2: f64,
        /// `√(E² + F²)` (m²).
        ef_m2: f64,
    },
    /// The three spheres of the forward kinematics have no common point.
    #[error(
        "the forearm spheres do not meet for θ = ({theta0:.6}, {theta1:.6}, {theta2:.6}) rad: \
         their centres' circumradius {circumradius_m:.6} m exceeds l_b = {forearm_m:.6} m \
         (residual l_b² − ρ² = {residual_m2:.3e} m²)"
    )]
    NotAssemblable {
        /// Joint angle of arm 1 (rad).
        theta0: f64,
        /// Joint angle of arm 2 (rad).
        theta1: f64,
        /// Joint angle of arm 3 (rad).
        theta2: f64,
        /// Circumradius `ρ` of the three sphere centres (m).
        circumradius_m: f64,
        /// Forearm length `l_b` (m).
        forearm_m: f64,
        /// `l_b² − ρ²` (m², negative).
        residual_m2: f64,
    },
    /// The three sphere centres are (nearly) collinear: the forward
    /// kinematics is not a pair of points.
    #[error("the forearm sphere centres are collinear: |a × b| / (|a| |b|) = {sine:.3e}")]
    CollinearCentres {
        /// Sine of the angle between two sides of the centres' triangle.
        sine: f64,
    },
    /// Type 1 (serial) singularity: `u_iᵀ ∂B_i/∂θ_i` is (nearly) zero.
    #[error("arm {arm} is at a Type 1 singularity: u_iᵀ ∂B_i/∂θ_i = {value_m:.3e} m (tolerance {tol_m:.3e} m)")]
    Type1Singular {
        /// 1-based arm number.
        arm: usize,
        /// `u_iᵀ ∂B_i/∂θ_i` (m).
        value_m: f64,
        /// The tolerance it fell under (m).
        tol_m: f64,
    },
    /// Type 2 (parallel) singularity: the forearm directions are (nearly)
    /// coplanar.
    #[error("Type 2 singularity: det[u_1 u_2 u_3] = {det:.3e} (tolerance {tol:.3e})")]
    Type2Singular {
        /// `det[u_1 u_2 u_3]`.
        det: f64,
        /// The tolerance it fell under.
        tol: f64,
    },
    /// A pseudo-inverse could not be computed.
    #[error("pseudo-inverse failed: {0}")]
    PseudoInverse(&'static str),
    /// An error of the `kinematics` crate (lines, closest points).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
}

/// The closest [`GeometryError`] of each variant, so the model's errors can
/// travel where the stage crates expect a `GeometryError` (the controller's
/// `ControlError::Model`). The quantity that failed and its value are kept;
/// what has no field there (the tolerance, the point of an unreachable
/// target, the joint angles) is dropped.
impl From<DeltaError> for GeometryError {
    fn from(e: DeltaError) -> Self {
        match e {
            DeltaError::InvalidGeometry { field, value, .. } => Self::Invalid { what: field, value },
            DeltaError::ArmIndex { index } => {
                Self::Invalid { what: "Delta arm index (0, 1 or 2)", value: index as f64 }
            }
            DeltaError::NotFinite { what } => Self::NotFinite { what },
            DeltaError::Unreachable { g_m2, ef_m2, .. } => Self::Invalid {
                what: "Delta platform point out of reach (|G| − √(E²+F²), m²)",
                value: g_m2.abs() - ef_m2,
            },
            DeltaError::NotAssemblable { residual_m2, .. } => Self::Invalid {
                what: "Delta forward kinematics: spheres do not meet (l_b² − ρ², m²)",
                value: residual_m2,
            },
            DeltaError::CollinearCentres { sine } => {
                Self::Singular { what: "Delta sphere centres collinear (|a × b| / (|a| |b|))", value: sine }
            }
            DeltaError::Type1Singular { arm, value_m, .. } => Self::Singular {
                what: match arm {
                    1 => "Delta Type 1, arm 1 (u_1ᵀ ∂B_1/∂θ_1, m)",
                    2 => "Delta Type 1, arm 2 (u_2ᵀ ∂B_2/∂θ_2, m)",
                    3 => "Delta Type 1, arm 3 (u_3ᵀ ∂B_3/∂θ_3, m)",
                    _ => "Delta Type 1 (u_iᵀ ∂B_i/∂θ_i, m)",
                },
                value: value_m,
            },
            DeltaError::Type2Singular { det, .. } => {
                Self::Singular { what: "Delta Type 2 (det[u_1 u_2 u_3])", value: det }
            }
            // No number measures a failed pseudo-inverse: NaN stands for none.
            DeltaError::PseudoInverse(what) => Self::Singular { what, value: f64::NAN },
            DeltaError::Geometry(g) => g,
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::super::Delta;
    use super::*;

    #[test]
    fn delta_errors_become_the_closest_geometry_errors() {
        let m = Delta::default_delta();
        let g = |e: DeltaError| GeometryError::from(e);
        // out of reach: the excess |G| − √(E² + F²) > 0 is kept
        let far = m.ik(&Vector3::new(0.0, 0.0, -2.0)).unwrap_err();
        let DeltaError::Unreachable { g_m2, ef_m2, .. } = far else { panic!("{far:?}") };
        assert_eq!(
            g(far),
            GeometryError::Invalid {
                what: "Delta platform point out of reach (|G| − √(E²+F²), m²)",
                value: g_m2.abs() - ef_m2
            }
        );
        assert!(g_m2.abs() - ef_m2 > 0.0);
        let nan = m.ik(&Vector3::new(f64::NAN, 0.0, -0.6)).unwrap_err();
        assert_eq!(g(nan), GeometryError::NotFinite { what: "platform point p" });
        let t1 = DeltaError::Type1Singular { arm: 2, value_m: 1e-12, tol_m: 3e-10 };
        assert_eq!(g(t1), GeometryError::Singular { what: "Delta Type 1, arm 2 (u_2ᵀ ∂B_2/∂θ_2, m)", value: 1e-12 });
        let t2 = DeltaError::Type2Singular { det: -2e-10, tol: 1e-9 };
        assert_eq!(g(t2), GeometryError::Singular { what: "Delta Type 2 (det[u_1 u_2 u_3])", value: -2e-10 });
        let geo = DeltaError::InvalidGeometry { field: "forearm_m", value: -0.7, reason: "must be finite and > 0" };
        assert_eq!(g(geo), GeometryError::Invalid { what: "forearm_m", value: -0.7 });
        assert_eq!(
            g(DeltaError::ArmIndex { index: 3 }),
            GeometryError::Invalid { what: "Delta arm index (0, 1 or 2)", value: 3.0 }
        );
        let centres = DeltaError::CollinearCentres { sine: 1e-12 };
        assert!(matches!(g(centres), GeometryError::Singular { value, .. } if value == 1e-12));
        let apart = DeltaError::NotAssemblable {
            theta0: 1.5,
            theta1: 1.5,
            theta2: 1.5,
            circumradius_m: 0.8,
            forearm_m: 0.7,
            residual_m2: -0.15,
        };
        assert!(matches!(g(apart), GeometryError::Invalid { value, .. } if value == -0.15));
        let pinv = g(DeltaError::PseudoInverse("zero matrix"));
        assert!(matches!(pinv, GeometryError::Singular { what: "zero matrix", value } if value.is_nan()));
        let inner = GeometryError::ParallelLines { condition: 1e13 };
        assert_eq!(g(DeltaError::Geometry(inner.clone())), inner);
    }
}
