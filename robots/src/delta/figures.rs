//! The Delta's singularity map: on a horizontal and a vertical slice
//! through the working box, where its Type 1 and Type 2 singularities lie
//! and where the leg-direction law's hidden robot loses rank (`Nᵀ`, the
//! model's `hidden_robot_measure`), with the start and the targets (PNG, no
//! system fonts needed).
//!
//! Type 1 and Type 2 are drawn as the sign changes of their measures over
//! the slice grid (`u_iᵀ ∂B_i/∂θ_i`, `det[u_1 u_2 u_3]`), the edge of the
//! reachable set as Type 1 too (an arm stretched or folded). The hidden
//! robot's measure `l_b σ_min(Nᵀ)` is not signed: its singular set is where
//! it vanishes, drawn as the points below two levels.

use std::path::Path;

use nalgebra::Vector3;
use plot::{Figure, Series, PALETTE};

use super::model::{working_box_m, Delta};
use crate::experiments::{dots_figure, save_grid, sign_changes, with_marks, Grid};
use crate::output::OutputError;

/// Levels of the hidden robot's measure `l_b σ_min(Nᵀ)` drawn on the map.
pub const HIDDEN_LEVELS: [f64; 2] = [0.02, 0.08];

/// What a slice scan found, as points in the slice's two coordinates.
#[derive(Debug, Default)]
pub struct SliceLoci {
    pub reachable: Vec<(f64, f64)>,
    pub type1: Vec<(f64, f64)>,
    pub type2: Vec<(f64, f64)>,
    /// Below `HIDDEN_LEVELS[0]` and below `HIDDEN_LEVELS[1]`.
    pub hidden: [Vec<(f64, f64)>; 2],
    /// The smallest hidden-robot measure on the slice and where.
    pub hidden_min: (f64, (f64, f64)),
}

/// Type 1 per arm, Type 2 and the hidden measure at `p`, `None` where the
/// model cannot reach it.
fn measures(robot: &Delta, p: &Vector3<f64>) -> Option<([f64; 3], f64, f64)> {
    let theta = robot.ik(p).ok()?;
    let s = robot.singularities(p, &theta).ok()?;
    let hidden = robot.hidden_robot_measure(p, &theta).map_or(0.0, |m| m.normalised);
    Some((s.type1_m, s.type2, hidden))
}

/// Scans an `n × n` grid of the slice `point(a, b)`, `a ∈ a_range`, `b ∈ b_range`.
pub fn slice_loci(
    robot: &Delta,
    a_range: (f64, f64),
    b_range: (f64, f64),
    n: usize,
    point: impl Fn(f64, f64) -> Vector3<f64>,
) -> SliceLoci {
    let grid = Grid::scan(a_range, b_range, n, |a, b| measures(robot, &point(a, b)));
    let mut out = SliceLoci { hidden_min: (f64::INFINITY, (0.0, 0.0)), ..SliceLoci::default() };
    grid.for_each(|ij, ab, &(t1, t2, hidden), neighbours| {
        if ij % 4 == 0 {
            out.reachable.push(ab);
        }
        for (level, points) in HIDDEN_LEVELS.iter().zip(out.hidden.iter_mut()) {
            if hidden < *level {
                points.push(ab);
            }
        }
        if hidden < out.hidden_min.0 {
            out.hidden_min = (hidden, ab);
        }
        for nb in neighbours {
            match nb {
                None => out.type1.push(ab),
                Some((u1, u2, _)) => {
                    if (0..3).any(|k| sign_changes(t1[k], u1[k])) {
                        out.type1.push(ab);
                    }
                    if sign_changes(t2, *u2) {
                        out.type2.push(ab);
                    }
                }
            }
        }
    });
    out
}

/// A named point of the map (start, targets) in base coordinates.
pub type Mark = (String, [f64; 3]);

fn slice_figure(
    title: &str,
    axes: (&str, &str),
    loci: &SliceLoci,
    outline: Vec<(f64, f64)>,
    marks: &[(String, (f64, f64))],
) -> Figure {
    let fig = dots_figure(
        title,
        axes,
        900,
        &[
            ("reachable (elbows out)", &loci.reachable, [225, 225, 225]),
            ("Type 1 (an arm stretched/folded)", &loci.type1, PALETTE[0]),
            ("Type 2 (forearms coplanar)", &loci.type2, PALETTE[1]),
            (&format!("hidden robot l_b s_min(N^T) < {}", HIDDEN_LEVELS[1]), &loci.hidden[1], [250, 190, 120]),
            (&format!("hidden robot l_b s_min(N^T) < {}", HIDDEN_LEVELS[0]), &loci.hidden[0], PALETTE[3]),
        ],
    )
    .with_series(Series::dashed("working box", outline, [90, 90, 90]));
    with_marks(fig, "start and targets", marks)
}

/// The map: a horizontal slice at `z = z_slice` and the vertical slice
/// `y = 0`, each wider than the working box (outlined) so the Type 1 and
/// Type 2 loci outside it show; every mark drawn on both (projected).
pub fn write_singularity_map(
    path: &Path,
    robot: &Delta,
    z_slice: f64,
    marks: &[Mark],
) -> Result<[SliceLoci; 2], OutputError> {
    let (lo, hi) = working_box_m();
    let n = 241;
    let horizontal = slice_loci(robot, (-0.6, 0.6), (-0.6, 0.6), n, |x, y| Vector3::new(x, y, z_slice));
    let vertical = slice_loci(robot, (-0.6, 0.6), (-1.05, -0.25), n, |x, z| Vector3::new(x, 0.0, z));
    let rect = |a: (f64, f64), b: (f64, f64)| vec![(a.0, b.0), (a.1, b.0), (a.1, b.1), (a.0, b.1), (a.0, b.0)];
    let on = |f: fn(&[f64; 3]) -> (f64, f64)| marks.iter().map(|(n, p)| (n.clone(), f(p))).collect::<Vec<_>>();
    let figs = [
        slice_figure(
            &format!("Delta singularities, horizontal slice z = {z_slice} m"),
            ("x (m)", "y (m)"),
            &horizontal,
            rect((lo.x, hi.x), (lo.y, hi.y)),
            &on(|p| (p[0], p[1])),
        ),
        slice_figure(
            "Delta singularities, vertical slice y = 0",
            ("x (m)", "z (m)"),
            &vertical,
            rect((lo.x, hi.x), (lo.z, hi.z)),
            &on(|p| (p[0], p[2])),
        ),
    ];
    save_grid(&figs, 2, path)?;
    Ok([horizontal, vertical])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hidden_singular_point_shows_on_the_vertical_slice_and_type_1_2_lie_outside_the_box() {
        let robot = Delta::default_delta();
        let v = slice_loci(&robot, (-0.2, 0.2), (-0.85, -0.45), 81, |x, z| Vector3::new(x, 0.0, z));
        // the hidden robot's only singular point in the box: every upper arm horizontal
        let (min, (x, z)) = v.hidden_min;
        assert!(min < 0.02 && x.abs() < 0.006 && (z + 0.5362).abs() < 0.006, "{min} at ({x}, {z})");
        assert!(v.type1.is_empty() && v.type2.is_empty(), "no Type 1 or 2 inside the box");
        let wide = slice_loci(&robot, (-0.6, 0.6), (-1.05, -0.25), 121, |x, z| Vector3::new(x, 0.0, z));
        assert!(!wide.type1.is_empty(), "the reachable set has an edge");
    }
}
