//! `supervisor bench coverage`, for any robot: how near each way of
//! integrating a pixel comes to the f64 CPU reference at 32 × 32
//! supersamples, on frames of the robot at its start, half-way and at its
//! target: the rim pixels' grey-level error (p50, p99, max), and on the
//! same frames the detector's edge offset from the exact edges, the
//! point's error and, for a robot with one, the orientation's. The modes are the GPU renderer's 4 × 4 and 8 × 8
//! supersamples, each with and without exact coverage of the single-limb
//! pixels. Never asserted in a test.

use std::fmt::Write as _;

use camera::rule::PixelRule;
use camera::{CameraStage, Coverage};
use estimator::EstimatorStage;
use plant::PlantStage;
use scenario::{CoverageName, RendererName};
use serde::Serialize;

use crate::bench::{machine, Accuracy, Percentiles, Samples};
use crate::frame::{rendering, Frames, Scenes};
use crate::robot::BuildError;
use crate::run::MAX_COORDS;

/// The reference's supersamples per axis.
pub const REFERENCE_SAMPLES: u32 = 32;

/// One way of rendering, against the reference.
#[derive(Debug, Clone, Serialize)]
pub struct CoverageRow {
    pub mode: String,
    pub samples_per_axis: u32,
    pub exact: bool,
    /// |grey − reference grey| over the rim pixels (grey levels).
    pub rim_error_grey: Percentiles,
    pub rim_error_mean_grey: f64,
    pub rim_pixels: usize,
    /// The estimator on the same frames.
    pub accuracy: Option<Accuracy>,
    /// The estimated pose's orientation error, for a robot with one (mrad).
    pub orientation_error_mrad: Option<Percentiles>,
}

#[derive(Debug, Clone, Serialize)]
pub struct CoverageBench {
    pub machine: String,
    pub scenario: String,
    pub poses: Vec<Vec<f64>>,
    /// The estimator on the reference frames themselves.
    pub reference_accuracy: Option<Accuracy>,
    pub reference_orientation_error_mrad: Option<Percentiles>,
    pub rows: Vec<CoverageRow>,
}

const MODES: [(u32, Coverage); 4] =
    [(4, Coverage::Supersampled), (8, Coverage::Supersampled), (4, Coverage::Exact), (8, Coverage::Exact)];

fn with_render<R: Frames>(s: &R::Scenario, renderer: RendererName, samples: u32, coverage: Coverage) -> R::Scenario {
    let mut s = rendering::<R>(s, Some(renderer));
    let r = &mut R::camera_mut(&mut s).render;
    r.samples_per_axis = samples;
    r.noise_sigma_grey = 0.0;
    r.coverage = match coverage {
        Coverage::Exact => CoverageName::Exact,
        Coverage::Supersampled => CoverageName::Supersampled,
    };
    s
}

/// The benchmark on `s` at its start, half-way and its target.
pub fn coverage_bench<R: Frames>(s: &R::Scenario, progress: &mut dyn FnMut(&str)) -> Result<CoverageBench, BuildError> {
    let all = R::bench_poses(s);
    let poses: Vec<[f64; MAX_COORDS]> = [0, all.len() / 2, all.len() - 1].iter().map(|&i| all[i]).collect();
    let k = R::settings(s).intrinsics;
    let (w, h) = (k.width_px, k.height_px);
    let k_inv = k.k_inv();
    let len = w as usize * h as usize;
    let mut reference = R::camera(&with_render::<R>(s, RendererName::Cpu, REFERENCE_SAMPLES, Coverage::Supersampled))?;
    let mut cameras = Vec::new();
    for (samples, coverage) in MODES {
        cameras.push(R::camera(&with_render::<R>(s, RendererName::Gpu, samples, coverage))?);
    }
    let exact_camera = R::camera(&{
        let mut ideal = s.clone();
        R::set_noise(&mut ideal, scenario::Noise::Ideal);
        ideal
    })?;
    let mut errors: Vec<Vec<f64>> = vec![Vec::new(); MODES.len()];
    let mut acc: Vec<Samples> = (0..MODES.len()).map(|_| Samples::default()).collect();
    let mut reference_acc = Samples::default();
    let mut angles: Vec<Vec<f64>> = vec![Vec::new(); MODES.len() + 1];
    let (mut ref_frame, mut frame) = (vec![0u8; len], vec![0u8; len]);
    for (n, pose) in poses.iter().enumerate() {
        let placed = R::start_at(s, pose);
        let state = R::plant(&placed)?.state();
        let scene = reference.scene_at(&state).map_err(|e| BuildError::stage("camera")(&e))?;
        progress(&format!("pose {} of {}: the reference, {REFERENCE_SAMPLES}×{REFERENCE_SAMPLES}", n + 1, poses.len()));
        reference.capture(&state, &mut ref_frame).map_err(|e| BuildError::stage("camera")(&e))?;
        // the rim: the pixels that 4 × 4 supersampling would take in full
        let rule = PixelRule::new(&scene, &k, 4);
        let mut rim = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let p = nalgebra::Vector2::new(f64::from(x), f64::from(y));
                let centre = k_inv * nalgebra::Vector3::new(p.x, p.y, 1.0);
                if rule.classify(&p, &centre, u32::MAX).1 == rule.m {
                    rim.push((y * w + x) as usize);
                }
            }
        }
        let Ok(exact) = exact_camera.observe(&state) else { continue };
        let mut truth_estimator = R::estimator(&placed)?;
        let truth = truth_estimator.update(&exact);
        let read = |frame: &[u8], into: &mut Samples, angles: &mut Vec<f64>| -> Result<(), BuildError> {
            let mut est = R::estimator(&placed)?;
            est.keep_edge_points(true);
            if let Some(image) = estimator::GreyImage::new(frame, w, h) {
                let lines = est.update_from_image(&image, 0);
                into.add::<R>(&exact, &truth, &lines, est.edge_points(), est.fitted_edges(), pose);
                if let Some(a) = orientation_error_rad::<R>(&placed, &state, &lines) {
                    angles.push(a * 1e3);
                }
            }
            Ok(())
        };
        let (reference_angles, mode_angles) = angles.split_first_mut().expect("one list a mode and the reference");
        read(&ref_frame, &mut reference_acc, reference_angles)?;
        for (i, camera) in cameras.iter_mut().enumerate() {
            camera.capture(&state, &mut frame).map_err(|e| BuildError::stage("camera")(&e))?;
            errors[i].extend(rim.iter().map(|&p| (f64::from(frame[p]) - f64::from(ref_frame[p])).abs()));
            read(&frame, &mut acc[i], &mut mode_angles[i])?;
        }
    }
    let nan = f64::NAN;
    let rows = MODES
        .iter()
        .zip(errors.iter().zip(&acc).zip(&angles[1..]))
        .map(|(&(samples, coverage), ((e, a), angle))| CoverageRow {
            mode: format!(
                "{samples}×{samples}{}",
                if coverage == Coverage::Exact { ", exact single-limb pixels" } else { "" }
            ),
            samples_per_axis: samples,
            exact: coverage == Coverage::Exact,
            rim_error_grey: Percentiles::of(e).unwrap_or(Percentiles {
                n: 0,
                p50: nan,
                p90: nan,
                p99: nan,
                p999: nan,
                max: nan,
            }),
            rim_error_mean_grey: e.iter().sum::<f64>() / e.len().max(1) as f64,
            rim_pixels: e.len(),
            accuracy: a.accuracy(poses.len()),
            orientation_error_mrad: Percentiles::of(angle),
        })
        .collect();
    Ok(CoverageBench {
        machine: machine(),
        scenario: R::settings(s).name.to_string(),
        poses: poses.iter().map(|p| p[..R::POSE.len()].to_vec()).collect(),
        reference_accuracy: reference_acc.accuracy(poses.len()),
        reference_orientation_error_mrad: Percentiles::of(&angles[0]),
        rows,
    })
}

/// The angle between the true orientation at `state` and the one `lines`
/// give, for a robot with an orientation: the robot's own orientation error
/// with the estimated pose as its target.
fn orientation_error_rad<R: Frames>(
    s: &R::Scenario,
    state: &crate::robot::State<R>,
    lines: &crate::robot::Lines<R>,
) -> Option<f64> {
    if !R::HAS_ORIENTATION {
        return None;
    }
    let pose = <R::Sizes as crate::stage::Vocabulary>::pose(lines)?;
    let mut at = s.clone();
    R::set_target(&mut at, &pose[..R::POSE.len()]).ok()?;
    R::truth(&at, state).orientation_error_rad.filter(|a| a.is_finite())
}

/// The report as a table.
pub fn coverage_table(b: &CoverageBench) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "coverage against the f64 CPU reference at {REFERENCE_SAMPLES}×{REFERENCE_SAMPLES}, {} at {} poses, {}\n",
        b.scenario,
        b.poses.len(),
        b.machine
    );
    let angle = |a: &Option<Percentiles>| match a {
        Some(a) if b.reference_orientation_error_mrad.is_some() => format!(" {:.3} / {:.3} |", a.p50, a.max),
        _ if b.reference_orientation_error_mrad.is_some() => " - |".into(),
        _ => String::new(),
    };
    let (angle_head, angle_rule) = if b.reference_orientation_error_mrad.is_some() {
        (" orientation error p50 / max (mrad) |", "---:|")
    } else {
        ("", "")
    };
    let _ = writeln!(
        t,
        "| mode | rim error mean, p50 / p99 / max (grey) | edge offset p50 / max (px) | point error p50 / max (mm) |{angle_head}"
    );
    let _ = writeln!(t, "|---|---:|---:|---:|{angle_rule}");
    let accuracy = |a: &Option<Accuracy>| match a {
        Some(a) => format!(
            "{:.4} / {:.4} | {:.4} / {:.4}",
            a.edge_offset_px.p50, a.edge_offset_px.max, a.end_effector_error_mm.p50, a.end_effector_error_mm.max
        ),
        None => "- | -".into(),
    };
    let _ = writeln!(
        t,
        "| reference ({REFERENCE_SAMPLES}×{REFERENCE_SAMPLES}, f64) | 0 | {} |{}",
        accuracy(&b.reference_accuracy),
        angle(&b.reference_orientation_error_mrad)
    );
    for r in &b.rows {
        let e = r.rim_error_grey;
        let _ = writeln!(
            t,
            "| {} | {:.3}, {:.0} / {:.0} / {:.0} | {} |{}",
            r.mode,
            r.rim_error_mean_grey,
            e.p50,
            e.p99,
            e.max,
            accuracy(&r.accuracy),
            angle(&r.orientation_error_mrad)
        );
    }
    t
}
