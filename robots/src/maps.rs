//! What a robot tells a convergence map (`supervisor experiment
//! convergence-map`): the slices of target space it covers and, at each
//! target, the model's aspect — the signs of its singularity measures, or
//! nothing where the model cannot reach the target. The study itself (runs,
//! classes, outputs, shards) is the supervisor's and is written once for
//! every robot.

use crate::run::MAX_COORDS;

/// A plane of targets: two of the robot's pose coordinates vary over a
/// range, the others keep `base`'s values (the start's).
#[derive(Debug, Clone, PartialEq)]
pub struct MapSlice {
    /// A short name (`plane`, `horizontal`, `vertical`, …).
    pub name: String,
    /// Which two pose coordinates vary ([`crate::Robot::POSE`] indices).
    pub axes: [usize; 2],
    /// Their ranges, in the coordinates' units.
    pub ranges: [(f64, f64); 2],
    /// Every coordinate's value where it does not vary.
    pub base: [f64; MAX_COORDS],
}

impl MapSlice {
    /// The target at cell `(i, j)` of an `n × n` grid spanning both ranges
    /// edge to edge (`i` along the first axis).
    pub fn target(&self, i: usize, j: usize, n: usize) -> [f64; MAX_COORDS] {
        let at = |(lo, hi): (f64, f64), k: usize| {
            if n < 2 {
                0.5 * (lo + hi)
            } else {
                lo + (hi - lo) * k as f64 / (n - 1) as f64
            }
        };
        let mut t = self.base;
        t[self.axes[0]] = at(self.ranges[0], i);
        t[self.axes[1]] = at(self.ranges[1], j);
        t
    }
}

/// An aspect id from singularity measures: bit `k` set where measure `k` is
/// positive. Two configurations with different ids lie on opposite sides of
/// at least one singularity.
pub fn aspect_id(measures: &[f64]) -> u32 {
    measures.iter().enumerate().fold(0, |id, (k, v)| id | (u32::from(*v > 0.0) << k))
}

/// The bounding box of the targets a predicate accepts, from an `n × n`
/// scan of a box: `None` when it accepts none. A robot's map slices use it
/// to span the reachable workspace.
pub fn bounding_box(
    lo: (f64, f64),
    hi: (f64, f64),
    n: usize,
    reachable: impl Fn(f64, f64) -> bool,
) -> Option<[(f64, f64); 2]> {
    let mut bb: Option<[(f64, f64); 2]> = None;
    for j in 0..n {
        for i in 0..n {
            let x = lo.0 + (hi.0 - lo.0) * i as f64 / (n - 1).max(1) as f64;
            let y = lo.1 + (hi.1 - lo.1) * j as f64 / (n - 1).max(1) as f64;
            if reachable(x, y) {
                let b = bb.get_or_insert([(x, x), (y, y)]);
                b[0] = (b[0].0.min(x), b[0].1.max(x));
                b[1] = (b[1].0.min(y), b[1].1.max(y));
            }
        }
    }
    bb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slice_spans_its_ranges_edge_to_edge_and_keeps_the_rest() {
        let mut base = [0.0; MAX_COORDS];
        base[2] = 0.7;
        let s = MapSlice { name: "xz".into(), axes: [0, 2], ranges: [(-1.0, 1.0), (0.0, 0.5)], base };
        assert_eq!(s.target(0, 0, 5)[..3], [-1.0, 0.0, 0.0]);
        assert_eq!(s.target(4, 4, 5)[..3], [1.0, 0.0, 0.5]);
        assert_eq!(s.target(2, 1, 5)[..3], [0.0, 0.0, 0.125]);
    }

    #[test]
    fn aspect_ids_and_bounding_boxes() {
        assert_eq!(aspect_id(&[1.0, -2.0, 3.0]), 0b101);
        assert_ne!(aspect_id(&[1.0, -2.0]), aspect_id(&[1.0, 2.0]));
        let bb = bounding_box((-2.0, -2.0), (2.0, 2.0), 81, |x, y| x * x + y * y <= 1.0).unwrap();
        assert_eq!(bb, [(-1.0, 1.0), (-1.0, 1.0)]);
        assert!(bounding_box((0.0, 0.0), (1.0, 1.0), 5, |_, _| false).is_none());
    }
}
