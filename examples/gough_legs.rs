//! Which legs of the Gough–Stewart platform to observe: for every set of
//! three (the 20 triplets), four (15) and all six legs of the default scene,
//!
//! - the conditioning of the leg-direction law's interaction matrix `L`
//!   (`σ_min / σ_max`, the twist of the camera centre, lengths in m) over
//!   poses across the working box: its median and its worst;
//! - from home, the leg-direction and the line-based law run in lockstep to
//!   targets spread over the working box: the fraction that reach the
//!   target (≤ 1 µm, ≤ 10 µrad), that settle at *another* pose whose
//!   observed legs have the desired lines (feature error ≤ 1e-6, the
//!   hidden robot's other assembly modes), and that do neither.
//!
//! Writes `results.json`, `table.md` and `legs.png` to the output folder.
//! `cargo run --release --example gough_legs [--targets N] [--noise ideal|rendered] [--sets all|triplets|K,..] [--laws direction|line] [--seconds S] [--out DIR]`
//! (default: 20 targets, ideal edges, every set, both laws,
//! `out/gough-legs`). Each rendered run renders 3,000 frames: `--sets`
//! picks a few by their rows in the table, 0-based (`--sets 5,17,35`: legs
//! 1,3,5, legs 2,5,6 and all six), for `--noise rendered`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use legservo::{lockstep, parallel};
use nalgebra::Vector3;
use plot::{Figure, Series};
use robots::gough::law::{direction_interaction, stacked, ObservedLeg};
use robots::gough::model::Pose;
use robots::gough::{Gough, GoughScenario};
use robots::Robot;
use scenario::{LawName, Noise};

/// Pseudo-random poses in the working box whose legs are in their stroke.
fn box_poses(s: &GoughScenario, n: usize, seed: u64) -> Vec<Pose> {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let model = s.model_robot();
    let mut out = Vec::new();
    while out.len() < n {
        let axis = Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5);
        let w = axis.normalize() * 0.25 * next();
        let x = [-0.06 + 0.12 * next(), -0.06 + 0.12 * next(), 0.40 + 0.16 * next(), w.x, w.y, w.z];
        let pose = Pose::from_array(x);
        if model.joints_in_stroke(&pose).is_ok() {
            out.push(pose);
        }
    }
    out
}

/// The leg-direction law's (`moments`: the line law's, unweighted)
/// `σ_min / σ_max` at `pose` on the legs `set` (0-based).
fn conditioning_of(s: &GoughScenario, pose: &Pose, set: &[usize], moments: bool) -> f64 {
    let (m, c) = (s.model_robot(), s.camera_model().expect("the camera"));
    let lines = m.leg_lines(pose, &c.c_from_b).expect("legs");
    let (a_c, legs) = (m.base_joints_in(&c.c_from_b), m.ik(pose).expect("legs"));
    let observed: Vec<ObservedLeg> = set
        .iter()
        .map(|&i| {
            let b_c = a_c[i] + legs.lengths_m[i] * lines[i].u;
            let l_u = direction_interaction(&lines[i].u, &b_c, legs.lengths_m[i]);
            ObservedLeg { measured: lines[i], desired: lines[i], l_u, a_c: a_c[i] }
        })
        .collect();
    let sv = stacked(&observed, moments, false).0.singular_values();
    sv.min() / sv.max()
}

fn conditioning(s: &GoughScenario, pose: &Pose, set: &[usize]) -> f64 {
    conditioning_of(s, pose, set, false)
}

/// Both laws' conditioning along the straight path (position and rotation
/// vector) from home to `to`, on the legs `set`: where one loses rank, so does
/// the other.
fn path_figure(s: &GoughScenario, set: &[usize], to: &Pose) -> Figure {
    let (a, b) = (s.start().to_array(), to.to_array());
    let at = |t: f64| Pose::from_array(std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t));
    let curve = |moments: bool| {
        (0..=400).map(|k| f64::from(k) / 400.0).map(|t| (t, conditioning_of(s, &at(t), set, moments))).collect()
    };
    let legs = set.iter().map(|i| (i + 1).to_string()).collect::<Vec<_>>().join(",");
    Figure::new(&format!("legs {legs}: from home (0) to x_d = {:.3?} (1)", b), "fraction of the path", "σmin / σmax")
        .with_series(Series::line("leg-direction L", curve(false), [200, 40, 40]))
        .with_series(Series::dashed("line-based L", curve(true), [40, 40, 200]))
}

fn subsets(k: usize) -> Vec<Vec<usize>> {
    (0..1u32 << 6)
        .filter(|m| m.count_ones() as usize == k)
        .map(|m| (0..6).filter(|i| m >> i & 1 == 1).collect())
        .collect()
}

#[derive(serde::Serialize, Default, Clone)]
struct Outcome {
    reached: usize,
    other_pose: usize,
    neither: usize,
}

#[derive(serde::Serialize)]
struct SetResult {
    legs: Vec<usize>,
    conditioning_median: f64,
    conditioning_worst: f64,
    direction: Outcome,
    line: Outcome,
}

fn main() -> anyhow::Result<()> {
    camera::set_mesa_runtime_dir();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let targets: usize = flag("--targets").map_or(Ok(20), |v| v.parse())?;
    let seconds: Option<f64> = flag("--seconds").map(|v| v.parse()).transpose()?;
    let noise = match flag("--noise").as_deref() {
        None | Some("ideal") => Noise::Ideal,
        Some("rendered") => Noise::Rendered,
        Some(other) => anyhow::bail!("--noise is ideal or rendered, not {other}"),
    };
    let out = PathBuf::from(flag("--out").unwrap_or_else(|| "out/gough-legs".into()));
    let laws: Vec<LawName> = match flag("--laws").as_deref() {
        None => vec![LawName::Direction, LawName::Line],
        Some("direction") => vec![LawName::Direction],
        Some("line") => vec![LawName::Line],
        Some(other) => anyhow::bail!("--laws is direction or line (both when left out), not {other}"),
    };
    let mut sets: Vec<Vec<usize>> = [subsets(3), subsets(4), subsets(6)].concat();
    match flag("--sets").as_deref() {
        None | Some("all") => {}
        Some("triplets") => sets = subsets(3),
        Some(list) => {
            let picks: Vec<usize> = list.split(',').map(str::parse).collect::<Result<_, _>>()?;
            sets = picks
                .iter()
                .map(|&k| sets.get(k).cloned().ok_or_else(|| anyhow::anyhow!("no set {k}")))
                .collect::<anyhow::Result<_>>()?;
        }
    }
    std::fs::create_dir_all(&out)?;
    let base = Gough::parse(Gough::DEFAULT_SCENARIO, Path::new("gough.toml"))?;
    let poses = box_poses(&base, 200, 1);
    let goals = box_poses(&base, targets, 2);

    let mut jobs = Vec::new();
    for (si, set) in sets.iter().enumerate() {
        for goal in &goals {
            for &law in &laws {
                let mut s = base.clone();
                s.controller.law = law;
                s.controller.observed_legs = set.iter().map(|&i| i as u32 + 1).collect();
                s.measurement.noise = noise;
                s.set_target(goal.to_array());
                if let Some(t) = seconds {
                    s.run.duration_s = t;
                }
                s.validate()?;
                jobs.push((si, law, s));
            }
        }
    }
    let started = std::time::Instant::now();
    let workers = parallel::workers(None, jobs.len());
    let total = jobs.len();
    let runs = parallel::run_all(
        &jobs,
        workers,
        |(_, _, s)| Ok(lockstep::run::<Gough>(s)?.summary),
        |i, _| {
            if (i + 1) % 50 == 0 {
                eprintln!("{}", parallel::timing(started.elapsed().as_secs_f64(), i + 1, total));
            }
        },
    )?;

    let mut results = Vec::new();
    for (si, set) in sets.iter().enumerate() {
        let mut c: Vec<f64> = poses.iter().map(|p| conditioning(&base, p, set)).collect();
        c.sort_by(f64::total_cmp);
        let mut outcomes = [Outcome::default(), Outcome::default()];
        for ((sj, law, _), summary) in jobs.iter().zip(&runs) {
            if *sj != si {
                continue;
            }
            let o = &mut outcomes[usize::from(*law == LawName::Line)];
            let (e, a) = (summary.final_error_m, summary.final_orientation_error_rad.unwrap_or(f64::NAN));
            if e <= 1e-6 && a <= 1e-5 || noise == Noise::Rendered && e <= 1e-4 && a <= 1e-3 {
                o.reached += 1;
            } else if summary.feature_error_final <= 1e-6
                || noise == Noise::Rendered && summary.feature_error_final <= 1e-3
            {
                o.other_pose += 1;
            } else {
                o.neither += 1;
            }
        }
        let [direction, line] = outcomes;
        results.push(SetResult {
            legs: set.iter().map(|i| i + 1).collect(),
            conditioning_median: c[c.len() / 2],
            conditioning_worst: c[0],
            direction,
            line,
        });
    }
    std::fs::write(out.join("results.json"), serde_json::to_string_pretty(&results)?)?;

    let mut t = format!(
        "# Observed legs of the Gough–Stewart platform ({} noise)\n\n{} targets over the working box from home, \
         {} s each; conditioning of the leg-direction law's L over {} poses in the box.\n\n\
         | legs | L median σmin/σmax | L worst | direction: reached / other pose / neither | line: reached / other pose / neither |\n|---|---:|---:|---|---|\n",
        kinematics::NoiseModel::from(noise).name(),
        goals.len(),
        seconds.unwrap_or(base.run.duration_s),
        poses.len()
    );
    for r in &results {
        let o = |o: &Outcome| format!("{} / {} / {}", o.reached, o.other_pose, o.neither);
        let legs = r.legs.iter().map(ToString::to_string).collect::<Vec<_>>().join(",");
        let _ = writeln!(
            t,
            "| {legs} | {:.4} | {:.4} | {} | {} |",
            r.conditioning_median,
            r.conditioning_worst,
            o(&r.direction),
            o(&r.line)
        );
    }
    std::fs::write(out.join("table.md"), &t)?;
    print!("{t}");

    let n = goals.len().max(1) as f64;
    let series = |f: &dyn Fn(&SetResult) -> f64| {
        results.iter().enumerate().map(|(k, r)| (k as f64 + 1.0, f(r))).collect::<Vec<_>>()
    };
    let fractions = Figure::new(
        "targets where the law settles at another pose",
        "leg set (1-20: triplets, 21-35: four legs, 36: six)",
        "fraction of targets",
    )
    .with_series(Series::markers("leg-direction", series(&|r| r.direction.other_pose as f64 / n), [200, 40, 40]))
    .with_series(Series::points("line-based", series(&|r| r.line.other_pose as f64 / n), [40, 40, 200]));
    let conditioning = Figure::new("conditioning of the leg-direction law's L over the box", "leg set", "σmin / σmax")
        .with_series(Series::markers("median", series(&|r| r.conditioning_median), [40, 140, 40]))
        .with_series(Series::points("worst", series(&|r| r.conditioning_worst), [120, 120, 120]));
    let mut figures = vec![fractions, conditioning];
    // the path to the first target that the worst triplet misses, through
    // its hidden robot's singularity
    let worst = results.iter().filter(|r| r.legs.len() == 3).max_by_key(|r| r.direction.other_pose);
    if let Some(r) = worst {
        let set: Vec<usize> = r.legs.iter().map(|l| l - 1).collect();
        let si = sets.iter().position(|x| *x == set).unwrap_or(0);
        let missed = jobs.iter().zip(&runs).find(|((sj, law, _), m)| {
            *sj == si && *law == LawName::Direction && m.final_error_m > 1e-3 && m.feature_error_final <= 1e-6
        });
        if let Some(((_, _, sc), _)) = missed {
            figures.push(path_figure(&base, &set, &sc.target()));
        }
    }
    plot::save_grid_png(&figures, 1, &out.join("legs.png"))?;
    eprintln!("wrote {}/results.json, table.md, legs.png ({:.0} s)", out.display(), started.elapsed().as_secs_f64());
    Ok(())
}
