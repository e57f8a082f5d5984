//! What a run produces, whatever the robot: one [`Sample`] per tick, the
//! counts, and the robot's summary; `trajectory.csv` and `error.png`.

use std::io::Write;
use std::path::Path;

use plot::{Figure, Scale, Series, PALETTE};

use crate::output::OutputError;

/// Capacity of a sample's joint and pose arrays: the most any robot has
/// (MEPaM's six joints and six pose coordinates).
pub const MAX_COORDS: usize = 6;

/// `coords` (a robot's joints or pose coordinates) first, zeros after.
pub fn padded(coords: &[f64]) -> [f64; MAX_COORDS] {
    let mut p = [0.0; MAX_COORDS];
    p[..coords.len()].copy_from_slice(coords);
    p
}

/// One tick of a run. Arrays hold the robot's joints ([`Robot::JOINTS`])
/// and pose coordinates ([`Robot::POSE`]) first, zeros after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    pub q: [f64; MAX_COORDS],
    pub qdot_cmd: [f64; MAX_COORDS],
    /// The true pose.
    pub pose: [f64; MAX_COORDS],
    /// The estimator's pose (from the leg lines), when it had one.
    pub estimate: Option<[f64; MAX_COORDS]>,
    pub error_m: f64,
    /// NaN for a robot without an orientation.
    pub orientation_error_rad: f64,
    pub feature_error: f64,
    pub saturated: bool,
    pub valid: bool,
}

/// Tick counts of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub ticks: u64,
    pub saturated: u64,
    /// Ticks without a command from the law (no lines, no pose, singular): zero commanded.
    pub invalid: u64,
}

/// A finished run as a robot's summary is made from it.
#[derive(Debug, Clone, Copy)]
pub struct RunRecord<'a> {
    /// `lockstep` or `realtime`.
    pub mode: &'a str,
    /// The control law's name.
    pub law: &'a str,
    pub trajectory: &'a [Sample],
    pub counts: Counts,
    /// The feature error to report at the end.
    pub feature_error_final: f64,
    pub stop_reason: Option<&'a str>,
}

/// A finished run: its summary (a robot's `Summary`) and its trajectory
/// (one sample per tick, plus the final state).
#[derive(Debug, Clone)]
pub struct RunOutput<S> {
    pub summary: S,
    pub trajectory: Vec<Sample>,
    /// What the summary was made from besides the scenario and the
    /// trajectory (a stored run is summarised again from them).
    pub facts: RunFacts,
    /// How its rendered frames were read out (lockstep; `None` without frames).
    pub readout: Option<crate::readout::ReadoutCounts>,
}

/// The owned parts of a [`RunRecord`] other than its trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFacts {
    pub mode: String,
    pub law: String,
    pub counts: Counts,
    pub feature_error_final: f64,
    pub stop_reason: Option<String>,
}

impl RunFacts {
    pub fn of(record: &RunRecord<'_>) -> Self {
        Self {
            mode: record.mode.into(),
            law: record.law.into(),
            counts: record.counts,
            feature_error_final: record.feature_error_final,
            stop_reason: record.stop_reason.map(String::from),
        }
    }

    /// The record of these facts and `trajectory`.
    pub fn record<'a>(&'a self, trajectory: &'a [Sample]) -> RunRecord<'a> {
        RunRecord {
            mode: &self.mode,
            law: &self.law,
            trajectory,
            counts: self.counts,
            feature_error_final: self.feature_error_final,
            stop_reason: self.stop_reason.as_deref(),
        }
    }
}

/// What a robot's trajectory columns are called.
#[derive(Debug, Clone, Copy)]
pub struct Columns {
    /// Joint names (`q<name>_<unit>`) and their unit.
    pub joints: &'static [&'static str],
    pub joint_unit: &'static str,
    /// Pose coordinates and their units (`x`, `m`).
    pub pose: &'static [(&'static str, &'static str)],
    /// Whether an orientation error is reported.
    pub orientation: bool,
}

/// How an experiment has its cases run: labelled scenarios in, their runs
/// out in the same order (the supervisor's lockstep runner, in parallel).
pub type RunAll<'a, Sc, Su, E> = dyn FnMut(Vec<(String, Sc)>) -> Result<Vec<RunOutput<Su>>, E> + 'a;

/// Writes `trajectory.csv`: one row per tick, the robot's joints and pose
/// coordinates by name.
pub fn write_trajectory(path: &Path, columns: &Columns, trajectory: &[Sample]) -> Result<(), OutputError> {
    let io = OutputError::io(path);
    let file = std::fs::File::create(path).map_err(&io)?;
    let mut w = std::io::BufWriter::new(file);
    write_trajectory_header(&mut w, columns).map_err(&io)?;
    for s in trajectory {
        write_trajectory_row(&mut w, columns, s).map_err(&io)?;
    }
    w.flush().map_err(&io)
}

/// The header line of `trajectory.csv`.
pub fn write_trajectory_header(w: &mut impl Write, columns: &Columns) -> std::io::Result<()> {
    let mut header = vec!["t_s".to_string()];
    let unit = columns.joint_unit;
    header.extend(columns.joints.iter().map(|j| format!("q{j}_{unit}")));
    header.extend(columns.joints.iter().map(|j| format!("qdot{j}_cmd_{unit}_s")));
    header.extend(columns.pose.iter().map(|(c, unit)| format!("{c}_{unit}")));
    header.extend(columns.pose.iter().map(|(c, unit)| format!("{c}_est_{unit}")));
    header.push("error_m".into());
    if columns.orientation {
        header.push("orientation_error_rad".into());
    }
    header.extend(["feature_error", "saturated", "valid"].map(String::from));
    writeln!(w, "{}", header.join(","))
}

/// One row of `trajectory.csv`.
pub fn write_trajectory_row(w: &mut impl Write, columns: &Columns, s: &Sample) -> std::io::Result<()> {
    let (nj, np) = (columns.joints.len(), columns.pose.len());
    let est = s.estimate.unwrap_or([f64::NAN; MAX_COORDS]);
    write!(w, "{:.6}", s.t_s)?;
    for v in &s.q[..nj] {
        write!(w, ",{v:.12}")?;
    }
    for v in &s.qdot_cmd[..nj] {
        write!(w, ",{v:.9}")?;
    }
    for v in s.pose[..np].iter().chain(&est[..np]) {
        write!(w, ",{v:.12}")?;
    }
    write!(w, ",{:.6e}", s.error_m)?;
    if columns.orientation {
        write!(w, ",{:.6e}", s.orientation_error_rad)?;
    }
    writeln!(w, ",{:.6e},{},{}", s.feature_error, u8::from(s.saturated), u8::from(s.valid))
}

/// One quantity (log scale) against time, one series per run (`dashed`: as
/// a feature error is drawn next to a position error).
pub fn time_figure(
    title: &str,
    y_label: &str,
    runs: &[(&str, &[Sample])],
    dashed: bool,
    value: impl Fn(&Sample) -> f64,
) -> Figure {
    let mut fig = Figure::new(title, "time (s)", y_label).with_y_scale(Scale::Log10);
    for (i, (name, traj)) in runs.iter().enumerate() {
        let pts = traj.iter().map(|s| (s.t_s, value(s))).collect();
        let colour = PALETTE[i % PALETTE.len()];
        fig = fig.with_series(if dashed { Series::dashed(name, pts, colour) } else { Series::line(name, pts, colour) });
    }
    fig
}

/// Position error (log scale) against time, one series per run.
pub fn error_figure(title: &str, runs: &[(&str, &[Sample])]) -> Figure {
    time_figure(title, "position error (m)", runs, false, |s| s.error_m)
}

/// Feature error norm (log scale) against time, one series per run.
pub fn feature_figure(title: &str, runs: &[(&str, &[Sample])]) -> Figure {
    time_figure(title, "feature error |e|", runs, true, |s| s.feature_error)
}

/// `error.png` of one run: position error, feature error and, for a robot
/// with an orientation, orientation error against time.
pub fn write_run_figure(path: &Path, columns: &Columns, title: &str, traj: &[Sample]) -> Result<(), OutputError> {
    let mut figs = vec![
        error_figure(&format!("{title}: position error"), &[("position error", traj)]),
        feature_figure(&format!("{title}: feature error"), &[("feature error", traj)]),
    ];
    if columns.orientation {
        let run = [("orientation error", traj)];
        figs.push(time_figure(&format!("{title}: orientation error"), "orientation error (rad)", &run, false, |s| {
            s.orientation_error_rad
        }));
    }
    plot::save_grid_png(&figs, 1, path).map_err(OutputError::plot(path))
}

/// One measurement of `state` (stamped `state_stamp_ns`) turned into lines:
/// the camera's exact edges, or a frame rendered into `frame` (resized as
/// needed, allocated once) and read by the estimator. A failure is the
/// camera's.
pub fn measure<C, E>(
    camera: &mut C,
    state: &C::State,
    state_stamp_ns: u64,
    estimator: &mut E,
    frame: &mut Vec<u8>,
) -> Result<E::Lines, camera::CameraError>
where
    C: camera::CameraStage,
    E: estimator::EstimatorStage<Edges = C::Edges>,
{
    match camera.frame_size() {
        None => Ok(estimator.update(&camera.observe(state)?)),
        Some((w, h)) => {
            frame.resize(w as usize * h as usize, 0);
            camera.capture(state, frame)?;
            let image = estimator::GreyImage::new(frame, w, h)
                .ok_or(camera::RenderError::BufferSize { expected: w as usize * h as usize, actual: frame.len() })?;
            Ok(estimator.update_from_image(&image, state_stamp_ns))
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn coordinates_are_padded_with_zeros() {
        assert_eq!(super::padded(&[1.0, 2.0]), [1.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(super::padded(&[1.0; 6]), [1.0; 6]);
    }
}
