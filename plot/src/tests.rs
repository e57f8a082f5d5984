//! Crate-level tests: layout mapping, ticks, rendering, saving, errors.

use crate::*;
use std::path::PathBuf;

fn is_white(img: &image::RgbImage, p: (f64, f64)) -> bool {
    img.get_pixel(p.0.round() as u32, p.1.round() as u32).0 == [255, 255, 255]
}

fn diagonal() -> Figure {
    Figure::new("Diagonal", "x [m]", "y [m]").with_x_range(0.0, 10.0).with_y_range(0.0, 10.0).with_series(Series::line(
        "diag",
        vec![(0.0, 0.0), (10.0, 10.0)],
        PALETTE[0],
    ))
}

fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("plot_test_{}_{name}.png", std::process::id()))
}

#[test]
fn line_pixels_are_coloured_and_elsewhere_white() {
    let fig = diagonal();
    let img = fig.render().expect("render");
    assert_eq!((img.width(), img.height()), (900, 600));
    let l = fig.layout().expect("layout");
    let on = l.data_to_pixel(5.0, 5.0).expect("mappable");
    assert!(l.plot.contains(on.0 as i32, on.1 as i32));
    assert_eq!(img.get_pixel(on.0.round() as u32, on.1.round() as u32).0, PALETTE[0]);
    let off = l.data_to_pixel(7.3, 2.7).expect("mappable");
    assert!(is_white(&img, off));
    // Corners of the range sit on the axes box.
    let (x0, y0) = l.data_to_pixel(0.0, 0.0).expect("mappable");
    assert_eq!((x0 as i32, y0 as i32), (l.plot.left, l.plot.bottom));
    assert_eq!(img.get_pixel(l.plot.left as u32, 300).0, [0, 0, 0]);
}

#[test]
fn log_axis_gives_equal_spacing_per_decade() {
    let fig = Figure::new("log", "t", "err")
        .with_y_scale(Scale::Log10)
        .with_y_range(1e-3, 1e0)
        .with_series(Series::line("e", vec![(0.0, 1e-3), (1.0, 1.0)], PALETTE[1]));
    let l = fig.layout().expect("layout");
    let ys: Vec<f64> = [1e-3, 1e-2, 1e-1, 1e0].iter().map(|&v| l.y_to_px(v).expect("positive")).collect();
    let d: Vec<f64> = ys.windows(2).map(|w| w[0] - w[1]).collect();
    assert!(d[0] > 0.0);
    assert!(d.iter().all(|x| (x - d[0]).abs() < 1e-6), "{d:?}");
    assert!((ys[0] - f64::from(l.plot.bottom)).abs() < 1e-9);
    assert_eq!(l.y.ticks.labels, vec!["1e-3", "1e-2", "1e-1", "1e0"]);
    assert!(!l.y.ticks.minor.is_empty());
    assert!(l.y_to_px(0.0).is_none() && l.y_to_px(-1.0).is_none());
}

#[test]
fn nice_ticks_for_typical_ranges() {
    let t = linear_ticks(0.0, 10.0, 8);
    assert_eq!(t.major, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
    assert_eq!(t.labels, vec!["0", "2", "4", "6", "8", "10"]);
    let t = linear_ticks(-0.23, 0.21, 8);
    assert_eq!(t.labels, vec!["-0.2", "-0.1", "0", "0.1", "0.2"]);
    let t = linear_ticks(0.0, 0.26, 8);
    assert_eq!(t.labels, vec!["0", "0.05", "0.1", "0.15", "0.2", "0.25"]);
    let t = linear_ticks(0.0, 0.0005, 8);
    assert_eq!(t.labels[1], "1e-4");
    let t = linear_ticks(0.0, 3.0e6, 8);
    assert_eq!(t.labels[1], "5e5");
    let t = linear_ticks(1.0, 1.001, 8);
    assert!(t.labels.contains(&"1.0002".to_string()), "{:?}", t.labels);
    for (lo, hi) in [(0.0, 1.0), (-3.7, 12.9), (1e-9, 3e-9), (17.0, 17.5), (-1e12, 1e12)] {
        let n = linear_ticks(lo, hi, 8).major.len();
        assert!((4..=8).contains(&n), "{lo}..{hi}: {n} ticks");
    }
    assert!(linear_ticks(1.0, 1.0, 8).major.is_empty());
    assert!(linear_ticks(f64::NAN, 1.0, 8).major.is_empty());
    let t = log_ticks(-6.2, 0.3, 8);
    assert_eq!(t.labels.first().map(String::as_str), Some("1e-6"));
    assert_eq!(t.labels.last().map(String::as_str), Some("1e0"));
    assert!(log_ticks(-30.0, 30.0, 8).major.len() <= 8);
}

#[test]
fn nan_points_are_skipped_and_break_the_line() {
    let pts = vec![(0.0, 0.0), (4.0, 4.0), (f64::NAN, 5.0), (6.0, 6.0), (10.0, 10.0)];
    let fig = Figure::new("gap", "x", "y")
        .with_x_range(0.0, 10.0)
        .with_y_range(0.0, 10.0)
        .with_series(Series::line("", pts, PALETTE[2]));
    let img = fig.render().expect("render");
    let l = fig.layout().expect("layout");
    assert!(!is_white(&img, l.data_to_pixel(2.0, 2.0).expect("map")));
    assert!(!is_white(&img, l.data_to_pixel(8.0, 8.0).expect("map")));
    assert!(is_white(&img, l.data_to_pixel(5.0, 5.0).expect("map")));
}

#[test]
fn rendering_is_deterministic() {
    let fig = diagonal()
        .with_series(Series::points("pts", vec![(1.0, 2.0), (3.0, 4.0)], PALETTE[3]))
        .with_annotation(Annotation::new(3.0, 4.0, "here", PALETTE[3]));
    let a = fig.render().expect("render");
    let b = fig.render().expect("render");
    assert_eq!(a.as_raw(), b.as_raw());
    let (pa, pb) = (temp_path("det_a"), temp_path("det_b"));
    fig.save_png(&pa).expect("save");
    fig.save_png(&pb).expect("save");
    let (ba, bb) = (std::fs::read(&pa).expect("read"), std::fs::read(&pb).expect("read"));
    let _ = (std::fs::remove_file(&pa), std::fs::remove_file(&pb));
    assert_eq!(ba, bb);
}

#[test]
fn save_png_writes_a_readable_png() {
    let path = temp_path("readable");
    let fig = diagonal().with_size(640, 480);
    fig.save_png(&path).expect("save");
    let back = image::open(&path).expect("decode").to_rgb8();
    let _ = std::fs::remove_file(&path);
    assert_eq!((back.width(), back.height()), (640, 480));
    assert_eq!(back.as_raw(), fig.render().expect("render").as_raw());
}

#[test]
fn unwritable_path_gives_io_error_naming_it() {
    let path = std::env::temp_dir().join("plot_no_such_dir_7f3a/sub/out.png");
    match diagonal().save_png(&path) {
        Err(e @ PlotError::Io { .. }) => {
            assert!(e.to_string().contains("plot_no_such_dir_7f3a"), "{e}");
        }
        other => panic!("expected Io error, got {other:?}"),
    }
}

#[test]
fn figures_without_drawable_data_give_no_data() {
    let empty = Figure::new("Empty one", "x", "y");
    match empty.render() {
        Err(e @ PlotError::NoData { .. }) => assert!(e.to_string().contains("Empty one")),
        other => panic!("expected NoData, got {other:?}"),
    }
    let odd = Figure::new("odd", "x", "y")
        .with_y_scale(Scale::Log10)
        .with_series(Series::line("neg", vec![(0.0, -1.0), (1.0, 0.0)], PALETTE[0]))
        .with_series(Series::points("nan", vec![(f64::NAN, 1.0), (f64::INFINITY, 2.0)], PALETTE[1]))
        .with_series(Series::line("none", vec![], PALETTE[2]));
    assert!(matches!(odd.render(), Err(PlotError::NoData { .. })));
    // One drawable series is enough; the undrawable ones are just skipped.
    let ok = odd.with_series(Series::line("pos", vec![(0.0, 1.0), (1.0, 10.0)], PALETTE[3]));
    assert!(ok.render().is_ok());
}

#[test]
fn odd_data_and_ranges_do_not_panic() {
    let huge = Figure::new("huge", "x", "y")
        .with_series(Series::line("h", vec![(0.0, 1e299), (1.0, -1e299), (2.0, 1e308)], PALETTE[0]))
        .with_series(Series::points("same", vec![(5.0, 5.0); 3], PALETTE[1]))
        .with_annotation(Annotation::new(f64::NAN, 0.0, "nan", PALETTE[0]));
    assert!(huge.render().is_ok());
    let flat = Figure::new("flat", "x", "y").with_series(Series::line("c", vec![(0.0, 0.0); 2], PALETTE[0]));
    assert!(flat.render().is_ok());
    let zoom = diagonal().with_x_range(4.999999, 5.000001);
    assert!(zoom.render().is_ok());
    let bad = diagonal().with_x_range(1.0, 1.0);
    assert!(matches!(bad.render(), Err(PlotError::InvalidRange { axis: "x", .. })));
    let bad_log = diagonal().with_y_scale(Scale::Log10).with_y_range(0.0, 1.0);
    assert!(matches!(bad_log.render(), Err(PlotError::InvalidRange { axis: "y", .. })));
    assert!(matches!(diagonal().with_size(10, 10).render(), Err(PlotError::InvalidSize { .. })));
    let small = diagonal().with_size(200, 150);
    assert!(small.render().is_ok());
}

#[test]
fn equal_aspect_gives_same_pixels_per_unit() {
    let fig = Figure::new("map", "x [m]", "y [m]").with_equal_aspect(true).with_series(Series::line(
        "path",
        vec![(0.0, 0.0), (2.0, 0.5)],
        PALETTE[0],
    ));
    let l = fig.layout().expect("layout");
    let sx = f64::from(l.plot.width()) / (l.x.hi - l.x.lo);
    let sy = f64::from(l.plot.height()) / (l.y.hi - l.y.lo);
    assert!((sx - sy).abs() < 1e-9 * sx, "{sx} vs {sy}");
    assert!(l.x.lo <= 0.0 && l.x.hi >= 2.0 && l.y.lo <= 0.0 && l.y.hi >= 0.5);
}

#[test]
fn many_points_render_without_error() {
    let line: Vec<(f64, f64)> = (0..3000).map(|i| (f64::from(i), (f64::from(i) * 0.01).sin())).collect();
    let cloud: Vec<(f64, f64)> = (0..50_000)
        .map(|i| {
            let t = f64::from(i);
            (t * 0.06 % 3000.0, (t * 0.37).sin() * (t * 0.011).cos())
        })
        .collect();
    let fig = Figure::new("speed", "i", "v")
        .with_series(Series::line("line", line, PALETTE[0]))
        .with_series(Series::dashed("dash", vec![(0.0, 0.5), (3000.0, -0.5)], PALETTE[2]))
        .with_series(Series::points("cloud", cloud, PALETTE[1]));
    // Speed is not asserted here (no wall-clock limits in tests).
    let img = fig.render().expect("render");
    assert_eq!(img.width(), 900);
}

#[test]
fn grid_tiles_figures() {
    let figs = vec![diagonal(), diagonal().with_size(600, 400), diagonal()];
    let img = render_grid(&figs, 2).expect("grid");
    assert_eq!((img.width(), img.height()), (1800, 1200));
    let path = temp_path("grid");
    save_grid_png(&figs, 2, &path).expect("save grid");
    let back = image::open(&path).expect("decode");
    let _ = std::fs::remove_file(&path);
    assert_eq!(back.width(), 1800);
    assert!(matches!(save_grid_png(&[], 2, &path), Err(PlotError::EmptyGrid { .. })));
}

#[test]
fn dense_dashed_line_keeps_its_gaps() {
    let pts: Vec<(f64, f64)> = (0..=1000).map(|i| (f64::from(i) * 0.01, 5.0)).collect();
    let fig = Figure::new("dash", "x", "y")
        .with_x_range(0.0, 10.0)
        .with_y_range(0.0, 10.0)
        .with_series(Series::dashed("", pts, PALETTE[0]));
    let img = fig.render().expect("render");
    let l = fig.layout().expect("layout");
    let y = l.y_to_px(5.0).expect("map").round() as u32;
    let row: Vec<bool> =
        ((l.plot.left + 2)..(l.plot.right - 2)).map(|x| img.get_pixel(x as u32, y).0 == PALETTE[0]).collect();
    let on = row.iter().filter(|&&b| b).count();
    assert!(on > row.len() / 3 && on < row.len() * 9 / 10, "{on} of {}", row.len());
}
