use super::*;
use crate::DetectorConfig;

const W: u32 = 640;
const H: u32 = 480;

fn k() -> Intrinsics {
    Intrinsics::centred(W, H, 500.0, 500.0)
}

/// A leg of radius 2 cm, 1 m in front of the camera, nearly vertical in the
/// image (about 20 px wide).
fn leg() -> Line {
    Line::from_point_direction(&Vector3::new(0.01, 0.0, 1.0), &Vector3::new(0.15, 1.0, 0.05)).unwrap()
}

/// The leg drawn bright (200) on a dark (40) background, each pixel the
/// fraction of its 4×4 sub-samples inside both edges.
fn image_of(line: &Line) -> Vec<u8> {
    let [n1, n2] = edges_of_cylinder(line, 0.02).unwrap();
    let (l1, l2) = (k().image_line_from_normal(&n1).unwrap(), k().image_line_from_normal(&n2).unwrap());
    let mut data = vec![0u8; (W * H) as usize];
    for v in 0..H {
        for u in 0..W {
            let mut inside = 0;
            for s in 0..16 {
                let p = Vector3::new(
                    f64::from(u) + (f64::from(s % 4) + 0.5) / 4.0 - 0.5,
                    f64::from(v) + (f64::from(s / 4) + 0.5) / 4.0 - 0.5,
                    1.0,
                );
                inside += usize::from(l1.dot(&p) < 0.0 && l2.dot(&p) < 0.0);
            }
            data[(v * W + u) as usize] = (40.0 + 160.0 * inside as f64 / 16.0).round() as u8;
        }
    }
    data
}

fn search() -> LegSearch {
    let line = leg();
    let foot = line.closest_point_to_origin();
    let (a, b) = (k().project(&(foot - line.u * 0.3)).unwrap(), k().project(&(foot + line.u * 0.3)).unwrap());
    LegSearch { line_c: line, radius_m: 0.02, from_px: a, to_px: b }
}

#[test]
fn both_edges_are_found_and_give_the_legs_line_back() {
    let data = image_of(&leg());
    let image = GreyImage::new(&data, W, H).unwrap();
    let mut detector = EdgeDetector::new(DetectorConfig::default());
    let (mut points, mut lines) = (<[EdgePoints; 2]>::default(), [None; 2]);
    let found = detector.leg_edges(&image, &k(), &search(), |_, _, _| true, Some((&mut points, &mut lines)));
    let edges = found.expect("both edges");
    assert!(edges.points > 100 && edges.residual_px < 0.05, "{edges:?}");
    for j in 0..2 {
        assert_eq!(lines[j], Some(edges.edges_px[j]));
        assert!(points[j].len() > 50);
    }
    // the line from the edges, oriented like the prediction either way round
    let line = leg_line(&k(), &edges.edges_px, 0.02, &leg()).unwrap();
    assert!((line.u - leg().u).norm() < 1e-2 && (line.h - leg().h).norm() < 1e-2, "{line:?}");
    let reversed = leg_line(&k(), &edges.edges_px, 0.02, &leg().reversed()).unwrap();
    assert_eq!(reversed, line.reversed());
}

#[test]
fn a_leg_whose_samples_are_all_left_out_is_not_found() {
    let data = image_of(&leg());
    let image = GreyImage::new(&data, W, H).unwrap();
    let mut detector = EdgeDetector::new(DetectorConfig::default());
    let (mut points, mut lines) = (<[EdgePoints; 2]>::default(), [Some(Vector3::x()); 2]);
    let found = detector.leg_edges(&image, &k(), &search(), |_, _, _| false, Some((&mut points, &mut lines)));
    assert!(found.is_none());
    assert_eq!(lines, [None; 2], "the trace says no edge was fitted");
    assert!(points.iter().all(|p| p.is_empty()));
    // and a leg searched for with no radius has no predicted edges
    let no_radius = LegSearch { radius_m: 0.0, ..search() };
    assert!(detector.leg_edges(&image, &k(), &no_radius, |_, _, _| true, None).is_none());
}
