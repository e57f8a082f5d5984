//! Property tests of the edge detector (proptest, seeded, 10 000 cases
//! each) on random and adversarial frames: blank, saturated, pure noise, a
//! leg pushed to or over the image border, a bar crossing the legs, a patch
//! blotted out, a frame of the wrong size. Nothing may panic; what comes
//! out is finite (a fit's line a unit normal, a valid leg's line finite).

use std::cell::{Cell, RefCell};
use std::path::Path;

use camera::CameraStage;
use estimator::{DetectorConfig, EdgeDetector, EstimatorStage, GreyImage};
use nalgebra::{Vector2, Vector3};
use plant::PlantStage;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use robots::Robot;
use robots::{with_robot, Kind};

const CASES: u32 = 10_000;

fn runner(seed: u8, cases: u32) -> TestRunner {
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

/// Pixels from a seed, fast (xorshift64*).
fn noise(seed: u64, out: &mut [u8]) {
    let mut x = seed | 1;
    for chunk in out.chunks_mut(8) {
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        let v = x.wrapping_mul(0x2545_f491_4f6c_dd1d).to_le_bytes();
        chunk.copy_from_slice(&v[..chunk.len()]);
    }
}

/// How a test frame is made.
#[derive(Debug, Clone)]
enum Frame {
    /// Every pixel the same (0: blank, 255: saturated).
    Flat(u8),
    Noise(u64),
    /// The reference frame with a rectangle (x, y, w, h, as fractions) set to a grey.
    Blot([f64; 4], u8),
    /// The reference frame moved by (dx, dy) px: legs at and over the border.
    Shifted(i32, i32),
    /// The reference frame with a bar (through two points, fractions) of a grey.
    Bar([f64; 4], u8),
    /// A frame of another size than the camera's.
    WrongSize(u32, u32, u8),
}

fn frames() -> impl Strategy<Value = Frame> {
    let frac = || 0.0..1.0f64;
    prop_oneof![
        prop_oneof![Just(0u8), Just(255u8), any::<u8>()].prop_map(Frame::Flat),
        any::<u64>().prop_map(Frame::Noise),
        ([frac(), frac(), frac(), frac()], any::<u8>()).prop_map(|(r, v)| Frame::Blot(r, v)),
        (-1400..1400i32, -1100..1100i32).prop_map(|(x, y)| Frame::Shifted(x, y)),
        ([frac(), frac(), frac(), frac()], any::<u8>()).prop_map(|(r, v)| Frame::Bar(r, v)),
        (2..400u32, 2..400u32, any::<u8>()).prop_map(|(w, h, v)| Frame::WrongSize(w, h, v)),
    ]
}

/// Draws `frame` into `out` (`w × h`) from the reference `base`; returns the
/// frame's size.
fn draw(frame: &Frame, base: &[u8], w: u32, h: u32, out: &mut Vec<u8>) -> (u32, u32) {
    let (wu, hu) = (w as usize, h as usize);
    out.resize(wu * hu, 0);
    match frame {
        Frame::Flat(v) => out.fill(*v),
        Frame::Noise(seed) => noise(*seed, out),
        Frame::Blot([x, y, bw, bh], v) => {
            out.copy_from_slice(base);
            let (x0, y0) = ((x * w as f64) as usize, (y * h as f64) as usize);
            let (x1, y1) = ((x0 + (bw * w as f64) as usize).min(wu), (y0 + (bh * h as f64) as usize).min(hu));
            for row in y0..y1 {
                out[row * wu + x0..row * wu + x1].fill(*v);
            }
        }
        Frame::Shifted(dx, dy) => {
            out.fill(base[0]);
            for row in 0..hu {
                let src = row as i64 - *dy as i64;
                if !(0..hu as i64).contains(&src) {
                    continue;
                }
                for col in 0..wu {
                    let sc = col as i64 - *dx as i64;
                    if (0..wu as i64).contains(&sc) {
                        out[row * wu + col] = base[src as usize * wu + sc as usize];
                    }
                }
            }
        }
        Frame::Bar([ax, ay, bx, by], v) => {
            out.copy_from_slice(base);
            let (a, b) = (Vector2::new(ax * w as f64, ay * h as f64), Vector2::new(bx * w as f64, by * h as f64));
            let steps = ((b - a).norm() as usize).max(1);
            for k in 0..=steps {
                let p = a + (b - a) * (k as f64 / steps as f64);
                for (ox, oy) in [(0, 0), (1, 0), (0, 1), (-1, 0), (0, -1), (2, 0), (-2, 0), (0, 2), (0, -2)] {
                    let (x, y) = (p.x as i64 + ox, p.y as i64 + oy);
                    if (0..w as i64).contains(&x) && (0..h as i64).contains(&y) {
                        out[y as usize * wu + x as usize] = *v;
                    }
                }
            }
        }
        Frame::WrongSize(fw, fh, v) => {
            out.resize((*fw * *fh) as usize, *v);
            out.fill(*v);
            return (*fw, *fh);
        }
    }
    (w, h)
}

#[test]
fn the_edge_detector_takes_any_frame_and_any_predicted_line() {
    let value = || prop_oneof![9 => -2000.0..2000.0f64, 1 => Just(f64::NAN), 1 => Just(f64::INFINITY)];
    let case = (
        24..160u32,
        16..120u32,
        frames(),
        (value(), value(), value()),
        (value(), value(), value(), value()),
        any::<bool>(),
        proptest::option::of(-3.0..3.0f64),
    );
    // the runner takes a `Fn`: the detector, the buffer and the count live in cells
    let detector = RefCell::new(EdgeDetector::new(DetectorConfig::default()));
    let pixels = RefCell::new(Vec::new());
    let fits = Cell::new(0usize);
    runner(21, CASES)
        .run(&case, |(w, h, frame, (a, b, c), (fx, fy, tx, ty), recovery, near)| {
            let (mut detector, mut pixels) = (detector.borrow_mut(), pixels.borrow_mut());
            // small frames: the reference is a vertical dark bar on grey
            let base: Vec<u8> = (0..w * h).map(|i| if (i % w) > w / 3 && (i % w) < w / 2 { 30 } else { 200 }).collect();
            let (fw, fh) = draw(&frame, &base, w, h, &mut pixels);
            let image = GreyImage::new(&pixels, fw, fh).expect("a frame of its own size");
            // half the cases predict the bar's left edge, a few pixels off
            let (predicted, from, to) = match near {
                Some(off) => {
                    let x = f64::from(w / 3) + 0.5 + off;
                    (Vector3::new(-1.0, 0.0, x), Vector2::new(x, 0.0), Vector2::new(x, f64::from(h - 1)))
                }
                None => (Vector3::new(a, b, c), Vector2::new(fx, fy), Vector2::new(tx, ty)),
            };
            if let Some(fit) = detector.detect(&image, &predicted, &from, &to, recovery) {
                fits.set(fits.get() + 1);
                let l = fit.line_px;
                prop_assert!(l.iter().all(|v| v.is_finite()), "{frame:?}: line {l:?}");
                prop_assert!((l.x.hypot(l.y) - 1.0).abs() < 1e-9, "{frame:?}: normal {l:?} not unit");
                prop_assert!(fit.residual_px.is_finite() && fit.residual_px >= 0.0, "{frame:?}: {fit:?}");
            }
            Ok(())
        })
        .unwrap();
    // the reference bar is found often enough for the checks to bite
    assert!(fits.get() > 200, "only {} fits", fits.get());
    // a buffer that does not match its size, or a frame thinner than two
    // pixels, is no image
    assert!(GreyImage::new(&[0u8; 10], 4, 4).is_none());
    assert!(GreyImage::new(&[0u8; 4], 1, 4).is_none());
}

/// Every robot's estimator on adversarial frames of its camera's size (one
/// estimator through all of them: each frame follows garbage).
fn estimators<R: Robot>() -> usize {
    let mut s = R::parse(R::DEFAULT_SCENARIO, Path::new(&R::default_scenario_path())).expect("the default scene");
    R::set_noise(&mut s, scenario::Noise::Rendered);
    let state = R::plant(&s).expect("the plant").state();
    let mut camera = R::camera(&s).expect("the camera");
    let (w, h) = camera.frame_size().expect("a rendering camera");
    let mut base = vec![0u8; (w * h) as usize];
    camera.capture(&state, &mut base).expect("a reference frame");
    let estimator = RefCell::new(R::estimator(&s).expect("the estimator"));
    let pixels = RefCell::new(Vec::new());
    let valid = Cell::new(0usize);
    let cases = CASES / Kind::ALL.len() as u32 + 1;
    runner(22, cases)
        .run(&frames(), |frame| {
            let (mut estimator, mut pixels) = (estimator.borrow_mut(), pixels.borrow_mut());
            let (fw, fh) = draw(&frame, &base, w, h, &mut pixels);
            let image = GreyImage::new(&pixels, fw, fh).expect("a frame of its own size");
            let lines = estimator.update_from_image(&image, 7);
            let wire = R::encode_lines(&lines, 1, 0, 0);
            for leg in &wire.legs[..wire.leg_count as usize] {
                if leg.valid == 1 {
                    valid.set(valid.get() + 1);
                    let finite = leg.u.iter().chain(&leg.h).all(|v| v.is_finite());
                    prop_assert!(finite, "{} on {frame:?}: {leg:?}", R::NAME);
                }
            }
            prop_assert!(R::decode_lines(&wire).is_ok(), "{}: its own lines refused", R::NAME);
            Ok(())
        })
        .unwrap();
    valid.get()
}

#[test]
fn every_estimator_takes_adversarial_frames() {
    for kind in Kind::ALL {
        let (robot, valid) = with_robot!(kind, R => (R::NAME, estimators::<R>()));
        // blots and bars leave most frames readable: the checks see lines
        assert!(valid > 100, "{robot}: only {valid} valid legs");
    }
}
