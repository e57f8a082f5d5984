//! Mismatches between the controller's model of a robot and the true robot
//! (`plant.true_geometry`), one kind at a time, for `experiment
//! calibration`. Each robot says in [`crate::Robot::mismatched`] what a kind
//! means for its own parameters.

/// One kind of geometric calibration error, with its size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GeometryMismatch {
    /// Every link of the legs is longer than modelled by this many metres.
    LinkLengths(f64),
    /// Every base point (an actuated joint's position) is off by this many
    /// metres, each along a fixed direction of its own.
    BasePoints(f64),
    /// The observed legs' radius is larger than modelled by this fraction.
    LegRadius(f64),
}

impl GeometryMismatch {
    /// The study's name for the kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::LinkLengths(_) => "link lengths",
            Self::BasePoints(_) => "base points",
            Self::LegRadius(_) => "leg radius",
        }
    }
}

/// The fixed direction base point `i` of `n` is moved along, in its
/// robot's base plane coordinates: a unit vector at `45° + 360° i / n`, so
/// the points move apart and turn, not only shift together.
pub fn base_point_direction(i: usize, n: usize) -> [f64; 2] {
    let a = (45.0 + 360.0 * i as f64 / n as f64).to_radians();
    [a.cos(), a.sin()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_point_directions_are_unit_and_distinct() {
        let d: Vec<[f64; 2]> = (0..3).map(|i| base_point_direction(i, 3)).collect();
        for v in &d {
            assert!((v[0].hypot(v[1]) - 1.0).abs() < 1e-15);
        }
        assert!((d[0][0] - d[1][0]).abs() > 0.5 || (d[0][1] - d[1][1]).abs() > 0.5);
    }
}
