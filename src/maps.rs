//! Convergence maps, for any robot: a grid of targets over each of the
//! robot's map slices ([`Robot::map_slices`]), one lockstep run from the
//! scenario's start per target and law, each run reduced at once to a class
//! (no trajectory is kept). Unreachable targets are not run. A target is *in
//! the start's aspect* when the grid connects it to the start through cells
//! of the start's aspect ([`Robot::aspect`]): reaching any other one means
//! crossing a singularity.
//!
//! `--shard I/N` runs only the jobs whose index is `I − 1` modulo `N` (jobs
//! are numbered slice by slice, law by law, row by row); `merge` assembles
//! the shards' `map.json` into the same bytes an unsharded run writes
//! ([`crate::maps_out`]).

use std::str::FromStr;

use robots::{MapSlice, Robot, RunOutput, MAX_COORDS};
use scenario::Noise;
use serde::{Deserialize, Serialize};

use crate::error::RunError;
use crate::{lockstep, parallel};

/// Below this final feature error a run that missed the target was misled:
/// it sees the target's lines at another pose.
pub const MISLED_FEATURE_ERROR: f64 = 1e-6;
/// A run that ends with a command below this fraction of its largest one,
/// away from the target, has stalled.
pub const STALLED_COMMAND_RATIO: f64 = 1e-3;

/// What became of one run (or one target).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Class {
    /// The run ended within the scenario's tolerances.
    Converged,
    /// The command died out (below [`STALLED_COMMAND_RATIO`] of its peak)
    /// with the error above tolerance: a spurious equilibrium.
    Stalled,
    /// The feature error vanished (below [`MISLED_FEATURE_ERROR`]) but the
    /// pose did not reach the target.
    Misled,
    /// Still commanding at the end of the run, not yet within tolerance.
    Moving,
    /// A singularity, an unassemblable configuration, no command from the
    /// law at the end, or any other error.
    Stopped,
    /// The model cannot reach the target (not run).
    Unreachable,
}

impl Class {
    pub const ALL: [Class; 6] =
        [Class::Converged, Class::Stalled, Class::Misled, Class::Moving, Class::Stopped, Class::Unreachable];

    pub fn name(self) -> &'static str {
        match self {
            Class::Converged => "converged",
            Class::Stalled => "stalled",
            Class::Misled => "misled",
            Class::Moving => "moving",
            Class::Stopped => "stopped",
            Class::Unreachable => "unreachable",
        }
    }
}

/// `--shard I/N`: the `I`-th of `N` shares (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Whether job `k` is this shard's.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index - 1
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("a shard is I/N with 1 <= I <= N (e.g. 2/4), not \"{s}\"");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if !(1..=count).contains(&index) {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// One target and law of a map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub slice: String,
    /// Grid cell `(i, j)`: `i` along the slice's first axis.
    pub cell: [usize; 2],
    /// The target in the robot's pose coordinates.
    pub target: Vec<f64>,
    pub law: String,
    pub class: Class,
    pub in_start_aspect: bool,
    pub final_error_m: Option<f64>,
    pub feature_error_final: Option<f64>,
}

/// A slice as `map.json` describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SliceInfo {
    pub name: String,
    /// The two pose coordinates that vary, with their units (`x_m`).
    pub axes: [String; 2],
    pub ranges: [[f64; 2]; 2],
    /// Every pose coordinate where it does not vary (the start's).
    pub base: Vec<f64>,
}

/// `map.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Map {
    pub experiment: String,
    pub robot: String,
    pub noise: String,
    pub grid: usize,
    pub duration_s: f64,
    pub laws: Vec<String>,
    pub start: Vec<f64>,
    pub misled_feature_error: f64,
    pub stalled_command_ratio: f64,
    pub slices: Vec<SliceInfo>,
    /// `[I, N]` in a shard's file; absent in a whole map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<[usize; 2]>,
    pub points: Vec<Point>,
}

/// What `convergence-map` was asked for.
#[derive(Debug, Clone)]
pub struct MapOptions {
    /// Laws by name (default: all of the robot's).
    pub laws: Option<Vec<String>>,
    /// Grid cells per axis (default: the robot's).
    pub grid: Option<usize>,
    pub noise: Noise,
    pub shard: Option<Shard>,
    pub jobs: Option<usize>,
}

/// One run to make.
struct Job<Sc> {
    point: Point,
    scenario: Sc,
}

/// How much finer than the map's grid the start's aspect is traced, so that
/// a thin gap between singularity curves does not join two aspects.
const ASPECT_REFINEMENT: usize = 4;

/// The grid's aspects of a slice (`[j][i]`) and which cells the start's
/// aspect connects to the start: a 4-neighbour flood fill, on a grid
/// [`ASPECT_REFINEMENT`] times finer, from the cell nearest the start that
/// has its aspect.
pub fn aspects<R: Robot>(s: &R::Scenario, slice: &MapSlice, n: usize) -> (Vec<Vec<Option<u32>>>, Vec<Vec<bool>>) {
    let fine_n = ASPECT_REFINEMENT * (n.max(2) - 1) + 1;
    let fine = aspect_grid::<R>(s, slice, fine_n);
    let inside_fine = start_component::<R>(s, slice, &fine);
    let r = (fine_n - 1) / (n.max(2) - 1);
    let grid = (0..n).map(|j| (0..n).map(|i| fine[j * r][i * r]).collect()).collect();
    let inside = (0..n).map(|j| (0..n).map(|i| inside_fine[j * r][i * r]).collect()).collect();
    (grid, inside)
}

/// The model's aspects on an `n × n` grid of a slice (`[j][i]`).
pub fn aspect_grid<R: Robot>(s: &R::Scenario, slice: &MapSlice, n: usize) -> Vec<Vec<Option<u32>>> {
    (0..n).map(|j| (0..n).map(|i| R::aspect(s, &slice.target(i, j, n))).collect()).collect()
}

/// The cells of a grid of aspects connected to the start through the
/// start's aspect.
fn start_component<R: Robot>(s: &R::Scenario, slice: &MapSlice, grid: &[Vec<Option<u32>>]) -> Vec<Vec<bool>> {
    let n = grid.len();
    let mut inside = vec![vec![false; n]; n];
    let start = R::start_pose(s);
    let Some(start_aspect) = R::aspect(s, &start) else { return inside };
    let distance = |i: usize, j: usize| {
        let t = slice.target(i, j, n);
        slice.axes.iter().map(|&a| (t[a] - start[a]).powi(2)).sum::<f64>()
    };
    let seed = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .filter(|&(i, j)| grid[j][i] == Some(start_aspect))
        .min_by(|a, b| distance(a.0, a.1).total_cmp(&distance(b.0, b.1)));
    let mut stack: Vec<(usize, usize)> = seed.into_iter().collect();
    while let Some((i, j)) = stack.pop() {
        if inside[j][i] || grid[j][i] != Some(start_aspect) {
            continue;
        }
        inside[j][i] = true;
        let neighbours = [(i.wrapping_sub(1), j), (i + 1, j), (i, j.wrapping_sub(1)), (i, j + 1)];
        stack.extend(neighbours.into_iter().filter(|&(a, b)| a < n && b < n));
    }
    inside
}

fn coordinate_name<R: Robot>(axis: usize) -> String {
    R::POSE.get(axis).map_or_else(|| format!("coordinate {axis}"), |(c, unit)| format!("{c}_{unit}"))
}

/// Runs the map of robot `R` from `base` (or this shard's share of it);
/// returns the map, its points sorted.
pub fn run<R: Robot>(
    base: &R::Scenario,
    opts: &MapOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Map, RunError> {
    let bad = |key: &str, value: String, reason: String| {
        RunError::Scenario(scenario::ScenarioError::Invalid {
            path: "(command line)".into(),
            key: key.into(),
            value,
            reason,
        })
    };
    let laws: Vec<String> = opts.laws.clone().unwrap_or_else(|| R::LAWS.iter().map(|l| l.to_string()).collect());
    for law in &laws {
        R::set_law(&mut base.clone(), law).map_err(|reason| bad("--laws", format!("\"{law}\""), reason))?;
    }
    let (slices, default_grid) = R::map_slices(base);
    if slices.is_empty() {
        return Err(bad("experiment", "\"convergence-map\"".into(), format!("{} has no map slices", R::TITLE)));
    }
    let n = opts.grid.unwrap_or(default_grid);
    if !(2..=501).contains(&n) {
        return Err(bad("--grid", n.to_string(), "a grid has 2 to 501 cells per axis".into()));
    }
    let mut base = base.clone();
    R::set_noise(&mut base, opts.noise);
    let settings = R::settings(&base);
    let dims = R::POSE.len();

    let mut points = Vec::new();
    let mut jobs: Vec<Job<R::Scenario>> = Vec::new();
    let mut k = 0;
    for slice in &slices {
        let (grid, inside) = aspects::<R>(&base, slice, n);
        for law in &laws {
            for j in 0..n {
                for i in 0..n {
                    let mine = opts.shard.is_none_or(|s| s.owns(k));
                    k += 1;
                    if !mine {
                        continue;
                    }
                    let target = slice.target(i, j, n);
                    let point = Point {
                        slice: slice.name.clone(),
                        cell: [i, j],
                        target: target[..dims].to_vec(),
                        law: law.clone(),
                        class: Class::Unreachable,
                        in_start_aspect: inside[j][i],
                        final_error_m: None,
                        feature_error_final: None,
                    };
                    if grid[j][i].is_none() {
                        points.push(point);
                        continue;
                    }
                    let mut s = base.clone();
                    R::set_law(&mut s, law).map_err(|reason| bad("--laws", format!("\"{law}\""), reason))?;
                    R::set_target(&mut s, &target[..dims])
                        .map_err(|reason| bad("target", format!("{target:?}"), reason))?;
                    jobs.push(Job { point, scenario: s });
                }
            }
        }
    }
    let total = jobs.len();
    let mut done = 0;
    let run_one = |job: &Job<R::Scenario>| -> Result<Point, RunError> {
        let outcome = R::validate(&job.scenario)
            .map_err(RunError::from)
            .and_then(|_| lockstep::run::<R>(&job.scenario).map_err(RunError::from));
        let mut point = job.point.clone();
        (point.class, point.final_error_m, point.feature_error_final) = classify::<R>(&outcome);
        Ok(point)
    };
    let ran = parallel::run_all(&jobs, parallel::workers(opts.jobs, total), run_one, |_, _| {
        done += 1;
        progress(done, total);
    })?;
    points.extend(ran);
    let mut map = Map {
        experiment: "convergence-map".into(),
        robot: R::NAME.into(),
        noise: kinematics::NoiseModel::from(opts.noise).name().into(),
        grid: n,
        duration_s: settings.duration_s,
        laws,
        start: R::start_pose(&base)[..dims].to_vec(),
        misled_feature_error: MISLED_FEATURE_ERROR,
        stalled_command_ratio: STALLED_COMMAND_RATIO,
        slices: slices
            .iter()
            .map(|s| SliceInfo {
                name: s.name.clone(),
                axes: s.axes.map(coordinate_name::<R>),
                ranges: s.ranges.map(|(lo, hi)| [lo, hi]),
                base: s.base[..dims].to_vec(),
            })
            .collect(),
        shard: opts.shard.map(|s| [s.index, s.count]),
        points,
    };
    sort_points(&mut map);
    Ok(map)
}

/// Points in job order: slice, law, row, column (as the map lists them).
pub fn sort_points(map: &mut Map) {
    let slice_rank = |name: &str| map.slices.iter().position(|s| s.name == name).unwrap_or(usize::MAX);
    let law_rank = |name: &str| map.laws.iter().position(|l| l == name).unwrap_or(usize::MAX);
    let mut keyed: Vec<((usize, usize, usize, usize), Point)> = std::mem::take(&mut map.points)
        .into_iter()
        .map(|p| ((slice_rank(&p.slice), law_rank(&p.law), p.cell[1], p.cell[0]), p))
        .collect();
    keyed.sort_by_key(|(k, _)| *k);
    map.points = keyed.into_iter().map(|(_, p)| p).collect();
}

/// A run's class, final position error and final feature error.
fn classify<R: Robot>(outcome: &Result<RunOutput<robots::Summary>, RunError>) -> (Class, Option<f64>, Option<f64>) {
    let Ok(o) = outcome else { return (Class::Stopped, None, None) };
    let error = R::final_error_m(&o.summary);
    let feature = o.trajectory.last().map(|s| s.feature_error);
    let norm = |c: &[f64; MAX_COORDS]| c.iter().map(|v| v * v).sum::<f64>().sqrt();
    // the last tick's command (the trajectory ends with the final state)
    let last_command = o.trajectory.len().checked_sub(2).map(|k| &o.trajectory[k].qdot_cmd);
    let peak = o.trajectory.iter().map(|s| norm(&s.qdot_cmd)).fold(0.0, f64::max);
    let class = if R::stop_reason(&o.summary).is_some() {
        Class::Stopped
    } else if R::converged(&o.summary) {
        Class::Converged
    } else if last_command.is_none_or(|c| c.iter().all(|v| *v == 0.0)) {
        // the law had no answer (a singularity, no lines): zero commanded
        Class::Stopped
    } else if feature.is_some_and(|f| f <= MISLED_FEATURE_ERROR) {
        Class::Misled
    } else if last_command.is_some_and(|c| norm(c) <= STALLED_COMMAND_RATIO * peak) {
        Class::Stalled
    } else {
        Class::Moving
    };
    (class, Some(error), feature)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_jobs_and_parse_strictly() {
        let shards: Vec<Shard> = (1..=4).map(|i| format!("{i}/4").parse().unwrap()).collect();
        for k in 0..50 {
            assert_eq!(shards.iter().filter(|s| s.owns(k)).count(), 1, "job {k}");
        }
        for bad in ["0/4", "5/4", "1", "a/b", "1/0", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
