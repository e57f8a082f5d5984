//! The Moore–Penrose pseudo-inverse every law takes of its interaction
//! matrix, for nalgebra's fixed sizes (its SVD needs concrete dimensions).

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, DimDiff, DimMin, DimMinimum, DimSub, SMatrix, U1};

use crate::ControlError;

/// Singular values below this (relative to the largest) are dropped by the
/// pseudo-inverses.
pub const PINV_RELATIVE_EPS: f64 = 1e-12;

/// A fixed-size matrix with a pseudo-inverse through its SVD.
pub trait Pinv {
    /// The pseudo-inverse's type (the transposed size).
    type Output;

    /// The pseudo-inverse, singular values below [`PINV_RELATIVE_EPS`] × the
    /// largest dropped. Errors for a matrix with a non-finite entry or no
    /// non-zero singular value.
    fn pinv(&self) -> Result<Self::Output, ControlError>;
}

impl<const R: usize, const C: usize> Pinv for SMatrix<f64, R, C>
where
    Const<R>: DimMin<Const<C>>,
    DimMinimum<Const<R>, Const<C>>: DimSub<U1>,
    DefaultAllocator: Allocator<DimMinimum<Const<R>, Const<C>>>
        + Allocator<Const<R>, DimMinimum<Const<R>, Const<C>>>
        + Allocator<DimMinimum<Const<R>, Const<C>>, Const<C>>
        + Allocator<DimDiff<DimMinimum<Const<R>, Const<C>>, U1>>,
{
    type Output = SMatrix<f64, C, R>;

    fn pinv(&self) -> Result<SMatrix<f64, C, R>, ControlError> {
        if !self.iter().all(|v| v.is_finite()) {
            return Err(ControlError::PseudoInverse("non-finite matrix"));
        }
        let svd = self.svd(true, true);
        let max = svd.singular_values.max();
        if !(max > 0.0) {
            return Err(ControlError::PseudoInverse("zero matrix"));
        }
        svd.pseudo_inverse(max * PINV_RELATIVE_EPS).map_err(ControlError::PseudoInverse)
    }
}

/// [`Pinv::pinv`] of `m`.
pub fn pinv<M: Pinv>(m: &M) -> Result<M::Output, ControlError> {
    m.pinv()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2x3, Matrix3x2, SMatrix};

    #[test]
    fn pinv_inverts_on_the_range_and_drops_tiny_singular_values() {
        let m = Matrix3x2::new(1.0, 2.0, 0.0, 1.0, 3.0, -1.0);
        let p = pinv(&m).unwrap();
        assert!((p * m - nalgebra::Matrix2::identity()).norm() < 1e-14);
        assert!((m * p * m - m).norm() < 1e-14);
        // rank one: the second direction (1e-14 of the first) is dropped
        let r1 = Matrix2x3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0 + 1e-13);
        let p1 = pinv(&r1).unwrap();
        let exact = r1.svd(true, true).pseudo_inverse(1e-10).unwrap();
        assert!((p1 - exact).norm() < 1e-12 * exact.norm());
    }

    #[test]
    fn zero_and_non_finite_matrices_have_none() {
        assert_eq!(pinv(&SMatrix::<f64, 4, 2>::zeros()), Err(ControlError::PseudoInverse("zero matrix")));
        let mut m = SMatrix::<f64, 4, 2>::identity();
        m[(3, 1)] = f64::NAN;
        assert_eq!(pinv(&m), Err(ControlError::PseudoInverse("non-finite matrix")));
    }
}
