//! The five-bar's singularity map (thesis Fig. 4.6): the loci of its Type 1
//! and Type 2 singularities and of the leg-direction law's hidden robot,
//! with the targets (PNG, no system fonts needed).

use std::path::Path;

use crate::fivebar::model::FiveBar;
use nalgebra::Vector2;
use plot::{Annotation, Figure, Series, PALETTE};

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
    let at = |i: usize, j: usize| {
        let c =
            Vector2::new(x.0 + (x.1 - x.0) * i as f64 / (n - 1) as f64, y.0 + (y.1 - y.0) * j as f64 / (n - 1) as f64);
        robot.ik(&c).ok().map(|q| (c, robot.singularities(&q, &c)))
    };
    let grid: Vec<Vec<_>> = (0..n).map(|i| (0..n).map(|j| at(i, j)).collect()).collect();
    let mut out = SingularityLoci { type1: vec![], type2: vec![], hidden_type2: vec![], workspace: vec![] };
    for i in 0..n {
        for j in 0..n {
            let Some((c, s)) = grid[i][j] else { continue };
            let p = (c.x, c.y);
            if (i + j) % 6 == 0 {
                out.workspace.push(p);
            }
            let neighbours = [(i + 1 < n).then(|| grid[i + 1][j]), (j + 1 < n).then(|| grid[i][j + 1])];
            for nb in neighbours.into_iter().flatten() {
                match nb {
                    // the edge of the workspace is where a leg stretches or folds (Type 1)
                    None => out.type1.push(p),
                    Some((_, t)) => {
                        if s.type1[0].signum() != t.type1[0].signum() || s.type1[1].signum() != t.type1[1].signum() {
                            out.type1.push(p);
                        }
                        if s.type2.signum() != t.type2.signum() {
                            out.type2.push(p);
                        }
                        // q1 − q2 crosses 0 (mod π), not the ±π wrap of sin
                        if s.hidden_type2.signum() != t.hidden_type2.signum() {
                            out.hidden_type2.push(p);
                        }
                    }
                }
            }
        }
    }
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
    let mut fig = Figure::new("Singularity loci (thesis Fig. 4.6)", "x (m)", "y (m)")
        .with_size(1000, 1000)
        .with_equal_aspect(true)
        .with_series(
            Series::points("workspace (working mode + -)", loci.workspace.clone(), [225, 225, 225])
                .with_style(plot::Style::Points { radius_px: 1 }),
        )
        .with_series(
            Series::points("Type 1 (leg stretched/folded)", loci.type1.clone(), PALETTE[0])
                .with_style(plot::Style::Points { radius_px: 1 }),
        )
        .with_series(
            Series::points("Type 2 (B1, B2, C aligned)", loci.type2.clone(), PALETTE[1])
                .with_style(plot::Style::Points { radius_px: 1 }),
        )
        .with_series(
            Series::points("hidden robot Type 2 (q1 = q2 mod pi)", loci.hidden_type2.clone(), PALETTE[3])
                .with_style(plot::Style::Points { radius_px: 1 }),
        )
        .with_series(Series::markers("start C0", vec![start], [0, 0, 0]));
    let pts: Vec<(f64, f64)> = targets.iter().map(|(_, p)| *p).collect();
    fig = fig.with_series(Series::markers("targets", pts, PALETTE[2]));
    for (name, p) in targets {
        fig = fig.with_annotation(Annotation::new(p.0, p.1, name, [0, 0, 0]));
    }
    fig.save_png(path).map_err(OutputError::plot(path))?;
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
