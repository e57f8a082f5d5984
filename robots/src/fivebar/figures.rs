//! The five-bar's singularity map (thesis Fig. 4.6): the loci of its Type 1
//! and Type 2 singularities and of the leg-direction law's hidden robot,
//! with the targets (PNG, no system fonts needed).

use std::path::Path;

use crate::fivebar::model::FiveBar;
use nalgebra::Vector2;
use plot::{Series, PALETTE};

use crate::experiments::{dots_figure, save_figure, sign_changes, with_marks, Grid};
use crate::output::OutputError;

/// Sign changes of the singularity measures over a grid of the workspace
/// (thesis Fig. 4.6), in the model's working mode.
pub struct SingularityLoci {
    pub type1: Vec<(f64, f64)>,
    pub type2: Vec<(f64, f64)>,
    pub hidden_type2: Vec<(f64, f64)>,
    pub workspace: Vec<(f64, f64)>,
}

/// Grid scan of `[x0, x1] × [y0, y1]` with `n × n` points.
pub fn singularity_loci(robot: &FiveBar, x: (f64, f64), y: (f64, f64), n: usize) -> SingularityLoci {
    let grid = Grid::scan(x, y, n, |x, y| {
        let c = Vector2::new(x, y);
        robot.ik(&c).ok().map(|q| robot.singularities(&q, &c))
    });
    let mut out = SingularityLoci { type1: vec![], type2: vec![], hidden_type2: vec![], workspace: vec![] };
    grid.for_each(|ij, p, s, neighbours| {
        if ij % 6 == 0 {
            out.workspace.push(p);
        }
        for nb in neighbours {
            match nb {
                // the edge of the workspace is where a leg stretches or folds (Type 1)
                None => out.type1.push(p),
                Some(t) => {
                    if sign_changes(s.type1[0], t.type1[0]) || sign_changes(s.type1[1], t.type1[1]) {
                        out.type1.push(p);
                    }
                    if sign_changes(s.type2, t.type2) {
                        out.type2.push(p);
                    }
                    // q1 − q2 crosses 0 (mod π), not the ±π wrap of sin
                    if sign_changes(s.hidden_type2, t.hidden_type2) {
                        out.hidden_type2.push(p);
                    }
                }
            }
        }
    });
    out
}

/// The E3 figure: singularity loci with the start and the targets.
pub fn write_singularity_figure(
    path: &Path,
    robot: &FiveBar,
    start: (f64, f64),
    targets: &[(String, (f64, f64))],
) -> Result<SingularityLoci, OutputError> {
    let loci = singularity_loci(robot, (-0.65, 0.65), (-0.70, 0.70), 560);
    let fig = dots_figure(
        "Singularity loci (thesis Fig. 4.6)",
        ("x (m)", "y (m)"),
        1000,
        &[
            ("workspace (working mode + -)", &loci.workspace, [225, 225, 225]),
            ("Type 1 (leg stretched/folded)", &loci.type1, PALETTE[0]),
            ("Type 2 (B1, B2, C aligned)", &loci.type2, PALETTE[1]),
            ("hidden robot Type 2 (q1 = q2 mod pi)", &loci.hidden_type2, PALETTE[3]),
        ],
    )
    .with_series(Series::markers("start C0", vec![start], [0, 0, 0]));
    save_figure(&with_marks(fig, "targets", targets), path)?;
    Ok(loci)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hidden_singular_curve_passes_near_the_thesis_targets() {
        let loci = singularity_loci(&FiveBar::thesis(), (-0.3, 0.3), (-0.05, 0.25), 301);
        for (x, y) in [(-0.172, 0.030), (-0.050, 0.080), (0.036, 0.082), (0.092, 0.070), (0.193, 0.013)] {
            let d = loci.hidden_type2.iter().map(|p| (p.0 - x).hypot(p.1 - y)).fold(f64::INFINITY, f64::min);
            assert!(d < 0.01, "nearest hidden-singular point {d} m from ({x}, {y})");
        }
        assert!(!loci.type1.is_empty() && !loci.type2.is_empty());
    }
}
