//! What a frame's detection found, kept for a recording: the edge points of
//! each fit (and whether the robust fit kept them) and the fitted edges, per
//! observed leg and edge.

use nalgebra::Vector3;

use crate::EdgePoints;

/// A fitted edge: the pixel line `ℓ` with `ℓᵀ (u, v, 1) = 0`, `None` when
/// the edge was not fitted.
pub type FittedEdge = Option<Vector3<f64>>;

/// One frame's detection of `N` legs.
#[derive(Debug, Clone)]
pub struct DetectionTrace<const N: usize> {
    /// Per leg and edge: (point, kept by the robust fit).
    pub points: [[EdgePoints; 2]; N],
    /// Per leg and edge: the fitted pixel line.
    pub lines: [[FittedEdge; 2]; N],
}

impl<const N: usize> Default for DetectionTrace<N> {
    fn default() -> Self {
        Self { points: std::array::from_fn(|_| Default::default()), lines: [[None; 2]; N] }
    }
}

impl<const N: usize> DetectionTrace<N> {
    /// Where leg `leg`'s detection goes.
    pub fn leg(&mut self, leg: usize) -> crate::leg::LegTrace<'_> {
        (&mut self.points[leg], &mut self.lines[leg])
    }
}

/// An estimator's last detection, held only while a recording asks for it
/// (none by default: no work, no memory).
#[derive(Debug, Clone, Default)]
pub struct KeptTrace<const N: usize>(Option<Box<DetectionTrace<N>>>);

impl<const N: usize> KeptTrace<N> {
    /// Starts (with an empty trace) or stops keeping.
    pub fn keep(&mut self, on: bool) {
        self.0 = on.then(Box::default);
    }

    /// The trace to fill, while kept.
    pub fn get_mut(&mut self) -> Option<&mut DetectionTrace<N>> {
        self.0.as_deref_mut()
    }

    /// The last frame's edge points, empty unless kept.
    pub fn points(&self) -> &[[EdgePoints; 2]] {
        self.0.as_ref().map_or(&[], |t| &t.points[..])
    }

    /// The last frame's fitted edges, empty unless kept.
    pub fn lines(&self) -> &[[FittedEdge; 2]] {
        self.0.as_ref().map_or(&[], |t| &t.lines[..])
    }
}

/// The [`crate::EstimatorStage`] methods of a stage that holds its kept
/// detection in the field `$field` (a [`KeptTrace`]).
#[macro_export]
macro_rules! kept_trace_methods {
    ($field:ident) => {
        fn keep_edge_points(&mut self, on: bool) {
            self.$field.keep(on);
        }

        fn edge_points(&self) -> &[[$crate::EdgePoints; 2]] {
            self.$field.points()
        }

        fn fitted_edges(&self) -> &[[$crate::FittedEdge; 2]] {
            self.$field.lines()
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trace_is_held_only_while_kept() {
        let mut kept = KeptTrace::<3>::default();
        assert!(kept.points().is_empty() && kept.lines().is_empty() && kept.get_mut().is_none());
        kept.keep(true);
        let t = kept.get_mut().expect("kept");
        t.points[2][1].push((nalgebra::Vector2::new(1.0, 2.0), true));
        t.lines[0][0] = Some(Vector3::x());
        assert_eq!(kept.points().len(), 3);
        assert_eq!(kept.points()[2][1].len(), 1);
        assert_eq!(kept.lines()[0][0], Some(Vector3::x()));
        kept.keep(false);
        assert!(kept.points().is_empty());
    }
}
