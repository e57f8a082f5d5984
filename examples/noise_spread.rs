//! Where a robot's rendered-noise jitter comes from: the robot held at its
//! target, the same frame rendered with fresh Gaussian pixel noise, and a
//! fresh estimator (its prediction at the truth) on each, so that only the
//! noise differs. Prints the spread (standard deviation over the frames) of
//! each edge's offset and angle, each leg's width and lateral shift, its
//! line's direction and moment (the moment's change along the line's own
//! `ĥ` = the distance from the camera, and the rest), the axis's shift in
//! depth and sideways where the leg meets the end point, and the end point
//! itself (camera frame) from all of the edges' noise, from the width part
//! alone (both edges of a leg moved outwards alike) and from the lateral
//! part alone (both moved the same way), rebuilt as edges through the
//! estimator's exact-edge path.
//!
//! What moves the robot: the law's command on each frame's lines, one
//! control period of the plant from the target, gives the step `δp` that
//! frame's noise makes. A first-order loop `p ← p − a (p − p_d) + δp`,
//! `a = λ dt`, white from frame to frame, jitters by
//! `std(δp) / √(a (2 − a))`, what the noise study's closed loop measures.
//!
//! `cargo run --release --example noise_spread [SCENARIO] [frames] [sigma] [law]`
//! (default: `scenarios/delta.toml`, 100 frames, σ = 4 grey levels,
//! `line-joint`, the noise study's law; any
//! scene whose `plant.start_m` and `run.target_m` are the same coordinates:
//! the five-bar, the Delta).
use std::path::Path;

use camera::CameraStage;
use controller::ControllerStage;
use estimator::{EstimatorStage, GreyImage};
use kinematics::stage::LegEdges;
use kinematics::Line;
use nalgebra::{Point3, Vector2, Vector3};
use plant::PlantStage;
use robots::stage::{Edges, Lines};
use robots::{Robot, Sizes};
use scenario::Noise;

type Fail = Box<dyn std::error::Error>;

fn main() -> Result<(), Fail> {
    camera::set_mesa_runtime_dir();
    let arg = |i: usize| std::env::args().nth(i);
    let path = arg(1).unwrap_or_else(|| "scenarios/delta.toml".into());
    let frames: usize = arg(2).map_or(Ok(100), |s| s.parse())?;
    let sigma: f64 = arg(3).map_or(Ok(4.0), |s| s.parse())?;
    let law = arg(4).unwrap_or_else(|| "line-joint".into());
    let mut table: toml::Table = std::fs::read_to_string(&path)?.parse()?;
    let target = table["run"]["target_m"].clone();
    table.get_mut("plant").and_then(|p| p.as_table_mut()).ok_or("no [plant]")?.insert("start_m".into(), target);
    let text = toml::to_string(&table)?;
    match table["robot"].as_str() {
        Some("delta") => study::<robots::delta::Delta, 3, 3>(&text, &path, frames, sigma, &law),
        Some("fivebar") => study::<robots::fivebar::Fivebar, 2, 2>(&text, &path, frames, sigma, &law),
        other => Err(format!("robot {other:?}: only the five-bar and the Delta").into()),
    }
}

/// One leg's exact edges seen along its image: the direction `t` along it,
/// each edge's unit normal pointing out of the leg, and how to find a point
/// of an edge at a given `t`.
struct Leg {
    t: Vector2<f64>,
    edges: [Vector3<f64>; 2],
    outward: [f64; 2],
}

impl Leg {
    fn new(edges: [Vector3<f64>; 2]) -> Self {
        let n0 = Vector2::new(edges[0].x, edges[0].y);
        let t = Vector2::new(-n0.y, n0.x);
        // the leg's axis lies between the edges: each normal's side away from it is out
        let mid = (Self::foot(&edges[0]) + Self::foot(&edges[1])) / 2.0;
        let outward = edges.map(|e| if e.dot(&mid.push(1.0)) < 0.0 { 1.0 } else { -1.0 });
        Self { t, edges, outward }
    }

    fn foot(e: &Vector3<f64>) -> Vector2<f64> {
        -Vector2::new(e.x, e.y) * e.z
    }

    /// The point of edge `j` where `t · x = s`.
    fn at(&self, j: usize, s: f64) -> Vector2<f64> {
        let e = &self.edges[j];
        let d = Vector2::new(-e.y, e.x);
        let d = if d.dot(&self.t) < 0.0 { -d } else { d };
        let f = Self::foot(e);
        f + d * ((s - self.t.dot(&f)) / self.t.dot(&d))
    }

    /// How far out of the leg a fitted edge lies from edge `j` at `t · x = s` (px).
    fn outward_offset(&self, j: usize, fit: &Vector3<f64>, s: f64) -> f64 {
        let fit = fit / fit.x.hypot(fit.y);
        let fit = if fit.xy().dot(&self.edges[j].xy()) < 0.0 { -fit } else { fit };
        -fit.dot(&self.at(j, s).push(1.0)) * self.outward[j]
    }

    /// Edge `j` moved out by `o[k]` px at `t · x = s[k]`, oriented like it.
    fn moved(&self, j: usize, s: [f64; 2], o: [f64; 2]) -> Vector3<f64> {
        let n = self.edges[j].xy() * self.outward[j];
        let [a, b] = [0, 1].map(|k| (self.at(j, s[k]) + n * o[k]).push(1.0));
        let l = a.cross(&b);
        let l = l / l.x.hypot(l.y);
        if l.xy().dot(&self.edges[j].xy()) < 0.0 {
            -l
        } else {
            l
        }
    }
}

/// Standard deviation of the values.
fn std(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1).max(1) as f64).sqrt()
}

fn std3(v: &[Vector3<f64>]) -> [f64; 4] {
    let c = |k: usize| std(&v.iter().map(|p| p[k]).collect::<Vec<_>>());
    let (x, y, z) = (c(0), c(1), c(2));
    [x, y, z, (x * x + y * y + z * z).sqrt()]
}

fn study<R, const J: usize, const L: usize>(
    text: &str,
    path: &str,
    frames: usize,
    sigma: f64,
    law: &str,
) -> Result<(), Fail>
where
    R: Robot<Sizes = Sizes<J, L>>,
{
    let mut s = R::parse(text, Path::new(path))?;
    R::validate(&s)?;
    R::set_law(&mut s, law)?;
    R::set_noise(&mut s, Noise::Rendered);
    R::camera_mut(&mut s).render.noise_sigma_grey = sigma;
    let mut ideal = s.clone();
    R::set_noise(&mut ideal, Noise::Ideal);
    let cam_model = R::camera_mut(&mut s).calibrated()?;
    let samples = R::camera_mut(&mut s).render.samples_per_axis;
    let state = R::plant(&s)?.state();
    let stamp = R::state_stamp_ns(&state);
    // the truth: exact edges and the lines and point the estimator makes of them
    let exact: Edges<L> = R::camera(&ideal)?.observe(&state)?;
    let truth: Lines<L> = R::estimator(&ideal)?.update(&exact);
    let truth_c = |l: &Lines<L>| l.point_b.map(|p| cam_model.c_from_b.transform_point(&Point3::from(p)).coords);
    let p_true = truth_c(&truth).ok_or("no point from the exact edges")?;
    let legs: Vec<Leg> = exact
        .legs
        .iter()
        .map(|e| Ok(Leg::new(e.ok_or("a leg without exact edges")?.edges_px)))
        .collect::<Result<_, Fail>>()?;
    let controller = R::controller(&s)?;
    let (dt, lambda) = (R::settings(&s).period_s, R::settings(&s).lambda_per_s);
    let position = |state: &robots::State<R>| {
        let pose = R::truth(&s, state).pose;
        Vector3::from_fn(|k, _| if R::POSE.get(k).is_some_and(|c| c.1 == "m") { pose[k] } else { 0.0 })
    };
    let mut steps = vec![];
    let mut camera = R::camera(&s)?;
    let (w, h) = camera.frame_size().ok_or("not a rendering camera")?;
    let mut frame = vec![0u8; w as usize * h as usize];
    // per leg: [edge 0 offset, edge 1 offset, width, lateral] at mid, their slopes per 100 px
    let mut edge_mid = vec![[const { Vec::new() }; 4]; L];
    let mut edge_slope = vec![[const { Vec::new() }; 4]; L];
    // per leg: direction (mrad), δ|h| and the rest of δh (mm), depth and sideways at the end (mm)
    let mut line_err = vec![[const { Vec::new() }; 5]; L];
    let (mut all, mut width_only, mut lateral_only, mut through_edges) = (vec![], vec![], vec![], vec![]);
    let mut stretch = vec![(0.0f64, 0.0f64); L];
    let t0 = std::time::Instant::now();
    for _ in 0..frames {
        camera.capture(&state, &mut frame)?;
        let mut est = R::estimator(&s)?;
        est.keep_edge_points(true);
        let lines: Lines<L> = est.update_from_image(&GreyImage::new(&frame, w, h).ok_or("frame size")?, stamp);
        let Some(p) = truth_c(&lines) else { continue };
        all.push(p - p_true);
        if let Some(step) = controller.step(&state, &lines) {
            let mut plant = R::plant(&s)?;
            plant.step(&step.command, dt, stamp + (dt * 1e9) as u64).map_err(|e| e.to_string())?;
            steps.push(position(&plant.state()) - position(&state));
        }
        let mut parts = [exact.legs, exact.legs, exact.legs];
        for (i, leg) in legs.iter().enumerate() {
            let (fits, points) = (&est.fitted_edges()[i], &est.edge_points()[i]);
            let ts: Vec<f64> = points.iter().flatten().filter(|q| q.1).map(|q| leg.t.dot(&q.0)).collect();
            let (a, b) = ts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| (a.min(*t), b.max(*t)));
            stretch[i] = (b - a, leg.at(0, (a + b) / 2.0).push(1.0).dot(&leg.edges[1]).abs());
            let (Some(f0), Some(f1)) = (fits[0], fits[1]) else { continue };
            let st = [a, b];
            let o = [0, 1].map(|j| st.map(|s| leg.outward_offset(j, [&f0, &f1][j], s)));
            let wid = [0, 1].map(|k| o[0][k] + o[1][k]);
            let lat = [0, 1].map(|k| (o[0][k] - o[1][k]) / 2.0);
            for (q, v) in [o[0], o[1], wid, lat].iter().enumerate() {
                edge_mid[i][q].push((v[0] + v[1]) / 2.0);
                edge_slope[i][q].push((v[1] - v[0]) / (b - a) * 100.0);
            }
            // the same noise split in two, as edges for the estimator's exact-edge path
            for (k, split) in [[o[0], o[1]], [wid.map(|x| x / 2.0); 2], [lat, lat.map(|x| -x)]].iter().enumerate() {
                let edges_px = [0, 1].map(|j| leg.moved(j, st, split[j]));
                parts[k][i] = Some(LegEdges { edges_px, residual_px: 0.0, points: 0 });
            }
            let (lt, le) = (truth.legs[i].line_c, lines.legs[i].line_c);
            let hat = lt.h.normalize();
            let dh = le.h - lt.h;
            // the axis where it passes the end point: its shift in depth and sideways
            let x = nearest_on(&lt, &p_true);
            let x_est = nearest_on(&le, &x);
            let depth = (x.normalize() - lt.u * lt.u.dot(&x.normalize())).normalize();
            line_err[i][0].push((le.u - lt.u).norm() * 1e3);
            line_err[i][1].push(dh.dot(&hat) * 1e3);
            line_err[i][2].push((dh - hat * dh.dot(&hat)).norm() * 1e3);
            line_err[i][3].push((x_est - x).dot(&depth) * 1e3);
            line_err[i][4].push((x_est - x).dot(&hat) * 1e3);
        }
        let rebuilt = |legs| {
            let e = Edges { state_stamp_ns: stamp, legs };
            truth_c(&R::estimator(&ideal).ok()?.update(&e)).map(|q| q - p_true)
        };
        for (k, out) in [&mut through_edges, &mut width_only, &mut lateral_only].into_iter().enumerate() {
            out.extend(rebuilt(parts[k]));
        }
    }
    let spent = t0.elapsed().as_secs_f64();
    println!("{path}: {} of {frames} frames with an end point, σ = {sigma} grey levels, {samples}×{samples} supersamples ({spent:.1} s)", all.len());
    println!("leg | distance (m) | stretch (px) | width (px) | std at mid (px): edge 0, edge 1, width, lateral | std slope (px/100 px): same");
    for (i, (mid, slope)) in edge_mid.iter().zip(&edge_slope).enumerate() {
        let m: Vec<String> = mid.iter().map(|v| format!("{:.4}", std(v))).collect();
        let sl: Vec<String> = slope.iter().map(|v| format!("{:.4}", std(v))).collect();
        println!(
            "{} | {:.3} | {:.0} | {:.2} | {} | {}",
            i + 1,
            truth.legs[i].line_c.h.norm(),
            stretch[i].0,
            stretch[i].1,
            m.join(" "),
            sl.join(" ")
        );
    }
    println!("leg | std: direction (mrad), moment along ĥ (mm), moment rest (mm), axis at the end point: depth (mm), sideways (mm)");
    for (i, e) in line_err.iter().enumerate() {
        let v: Vec<String> = e.iter().map(|v| format!("{:.4}", std(v))).collect();
        println!("{} | {}", i + 1, v.join(" "));
    }
    println!("end point std (mm), camera frame x, y, z (depth), total");
    for (what, v) in
        [("image", &all), ("edges", &through_edges), ("width part", &width_only), ("lateral part", &lateral_only)]
    {
        let [x, y, z, t] = std3(v).map(|s| s * 1e3);
        println!("{what:>12}: {x:.4} {y:.4} {z:.4} | {t:.4}");
    }
    let a = lambda * dt;
    let [x, y, z, t] = std3(&steps).map(|s| s * 1e6);
    println!(
        "{law}: one period's step std (µm, base frame) x {x:.4} y {y:.4} z {z:.4} | {t:.4} over {} frames",
        steps.len()
    );
    println!(
        "  as an equilibrium shift δp / a: {:.4} mm; closed-loop jitter std(δp)/√(a(2−a)) = {:.2} µm",
        t / a * 1e-3,
        t / (a * (2.0 - a)).sqrt()
    );
    Ok(())
}

/// The point of `line` nearest `x`.
fn nearest_on(line: &Line, x: &Vector3<f64>) -> Vector3<f64> {
    let foot = line.closest_point_to_origin();
    foot + line.u * line.u.dot(&(x - foot))
}
