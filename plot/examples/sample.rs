//! Renders a sample figure and a 2x2 grid to check readability by eye.
//!
//! `cargo run -p plot --release --example sample -- [OUT.png] [GRID.png]`
//! (defaults: `plot_sample.png` and `plot_sample_grid.png` in the temp dir).

use plot::{save_grid_png, Annotation, Figure, Scale, Series, Style, PALETTE};
use std::path::PathBuf;

fn tracking() -> Figure {
    let t: Vec<f64> = (0..3000).map(|i| f64::from(i) * 0.002).collect();
    let target: Vec<(f64, f64)> = t.iter().map(|&t| (t, 0.2 * (t * 1.3).sin())).collect();
    let actual: Vec<(f64, f64)> =
        t.iter().map(|&t| (t, 0.2 * (t * 1.3).sin() + 0.05 * (-t * 2.0).exp() * (t * 9.0).cos())).collect();
    let noisy: Vec<(f64, f64)> = (0..300)
        .map(|i| {
            let t = f64::from(i) * 0.02;
            (t, 0.2 * (t * 1.3).sin() + 0.02 * (f64::from(i) * 12.9898).sin())
        })
        .collect();
    Figure::new("Leg 1 joint tracking", "time [s]", "joint angle [rad]")
        .with_series(Series::dashed("reference", target, PALETTE[1]))
        .with_series(Series::line("measured", actual, PALETTE[0]))
        .with_series(Series::points("camera samples", noisy, PALETTE[2]))
        .with_series(Series::markers("events", vec![(1.0, 0.2 * 1.3f64.sin()), (4.5, 0.2 * 5.85f64.sin())], PALETTE[3]))
        .with_annotation(Annotation::new(1.0, 0.2 * 1.3f64.sin(), "contact", PALETTE[3]))
        .with_annotation(Annotation::new(4.5, 0.2 * 5.85f64.sin(), "release", PALETTE[3]))
}

fn convergence() -> Figure {
    let err: Vec<(f64, f64)> = (0..200).map(|i| (f64::from(i), 0.5 * (-f64::from(i) * 0.06).exp() + 1e-6)).collect();
    let bound: Vec<(f64, f64)> = (0..200).map(|i| (f64::from(i), (-f64::from(i) * 0.05).exp())).collect();
    Figure::new("Pose error convergence", "iteration", "error [m]")
        .with_y_scale(Scale::Log10)
        .with_series(Series::line("error", err, PALETTE[0]))
        .with_series(Series::new("bound", bound, PALETTE[3], Style::Dashed { width_px: 1 }))
}

fn workspace() -> Figure {
    let ring: Vec<(f64, f64)> = (0..=360)
        .map(|d| {
            let a = f64::from(d).to_radians();
            (0.3 * a.cos(), 0.3 * a.sin())
        })
        .collect();
    let path: Vec<(f64, f64)> = (0..=100)
        .map(|i| {
            let s = f64::from(i) / 100.0;
            (-0.2 + 0.4 * s, 0.1 * (s * 6.0).sin())
        })
        .collect();
    Figure::new("Workspace map", "x [m]", "y [m]")
        .with_equal_aspect(true)
        .with_series(Series::line("reachable", ring, PALETTE[7]))
        .with_series(Series::line("path", path, PALETTE[0]))
        .with_series(Series::markers("legs", vec![(0.3, 0.0), (-0.15, 0.26), (-0.15, -0.26)], PALETTE[3]))
}

fn main() {
    let dir = std::env::temp_dir();
    let mut args = std::env::args().skip(1);
    let out = args.next().map(PathBuf::from).unwrap_or_else(|| dir.join("plot_sample.png"));
    let grid = args.next().map(PathBuf::from).unwrap_or_else(|| dir.join("plot_sample_grid.png"));
    let figs = [tracking(), convergence(), workspace(), tracking().with_size(900, 600)];
    if let Err(e) = figs[0].save_png(&out) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    if let Err(e) = save_grid_png(&figs, 2, &grid) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    for (fig, name) in figs[1..3].iter().zip(["plot_sample_log.png", "plot_sample_map.png"]) {
        let path = dir.join(name);
        if let Err(e) = fig.save_png(&path) {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
    let small = convergence().with_size(400, 300);
    if let Err(e) = small.save_png(&dir.join("plot_sample_small.png")) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    println!("wrote {} and {}", out.display(), grid.display());
}
