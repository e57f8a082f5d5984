//! `supervisor replay FILE.mcap`: the estimator and the controller re-run
//! on a recording's raw frames (or exact edges) and states, in recorded
//! order, for any robot. With the recorded settings a lockstep recording
//! must come out bit for bit (lines and commands); with other settings
//! (`--set key=value`, `--scenario FILE`) the report says how the lines,
//! the pose estimate and the commands change, frame by frame.
//!
//! A recording is untrusted input: every sample is length-checked and
//! decoded by the robot's own checked decoders.

use std::path::{Path, PathBuf};

use controller::ControllerStage;
use estimator::{EstimatorStage, GreyImage};
use messages::wire::from_bytes;
use messages::{CommandSample, DecodeError, FrameHeader, LinesSample, StateSample, Wire};
use nalgebra::Vector3;
use recording::{MessageRef, Recording};
use robots::{Robot, MAX_COORDS};

use crate::lockstep::SetupError;
use crate::record::topic;

/// Why a replay could not be done, or did not match.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {reason}")]
    NotRecording { path: PathBuf, reason: String },
    #[error("{path}: --set {setting:?}: {reason}")]
    Set { path: PathBuf, setting: String, reason: String },
    #[error("{path}: recorded with robot {recorded:?}, the scenario names {scenario:?}")]
    WrongRobot { path: PathBuf, recorded: String, scenario: String },
    #[error("{path}: the recording is damaged (not cut off): {reason}")]
    Damaged { path: PathBuf, reason: String },
    #[error("{path}: message {index} on {topic}: {error}")]
    Decode { path: PathBuf, topic: String, index: usize, error: DecodeError },
    #[error("{path}: message {index} on {topic} comes before the {needs} it needs")]
    OutOfOrder { path: PathBuf, topic: String, index: usize, needs: &'static str },
    #[error("cannot set up the replay: {0}")]
    Setup(#[from] SetupError),
    #[error("{path}: the replay differs from the recording: {lines_differ} of {lines} lines, {commands_differ} of {commands} commands (see {csv})")]
    Mismatch { path: PathBuf, lines: usize, lines_differ: usize, commands: usize, commands_differ: usize, csv: PathBuf },
}

impl ReplayError {
    /// 2: not a recording, or a bad setting; 3: a damaged recording (a
    /// chunk or a message that does not decode); 4: messages out of order;
    /// 5: the replay differs from the recording; 1: anything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Read { .. } | Self::NotRecording { .. } | Self::Set { .. } | Self::WrongRobot { .. } => 2,
            Self::Damaged { .. } | Self::Decode { .. } => 3,
            Self::OutOfOrder { .. } => 4,
            Self::Mismatch { .. } => 5,
            Self::Setup(_) => 1,
        }
    }
}

/// One recorded estimate and what the replay made of it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Row {
    pub sequence: u64,
    pub t_s: f64,
    pub lines_identical: bool,
    /// Largest angle between a recorded and a replayed leg direction (rad).
    pub direction_change_rad: f64,
    /// Largest change of a leg's moment `h` (m).
    pub moment_change_m: f64,
    /// Largest change of a pose coordinate the lines give (m or rad; NaN
    /// when either has none).
    pub pose_change: f64,
    /// The command computed from these lines, where one was recorded.
    pub command_identical: Option<bool>,
    /// Largest change of a commanded joint velocity (rad/s).
    pub qdot_change_rad_s: f64,
}

/// What a replay found.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub mode: String,
    pub frames: usize,
    /// Reads the replayed estimator wanted outside the windows its frames
    /// hold (a frame read out in windows keeps only those pixels).
    pub missed_reads: u64,
    pub rows: Vec<Row>,
}

impl Report {
    pub fn lines_differ(&self) -> usize {
        self.rows.iter().filter(|r| !r.lines_identical).count()
    }
    pub fn commands(&self) -> usize {
        self.rows.iter().filter(|r| r.command_identical.is_some()).count()
    }
    pub fn commands_differ(&self) -> usize {
        self.rows.iter().filter(|r| r.command_identical == Some(false)).count()
    }
    pub fn bit_exact(&self) -> bool {
        self.lines_differ() == 0 && self.commands_differ() == 0
    }

    /// `replay.csv`: one row per recorded estimate.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "sequence,t_s,lines_identical,direction_change_rad,moment_change_m,pose_change,command_identical,qdot_change_rad_s\n",
        );
        for r in &self.rows {
            let cmd = r.command_identical.map_or(String::new(), |c| u8::from(c).to_string());
            out.push_str(&format!(
                "{},{:.6},{},{:e},{:e},{:e},{},{:e}\n",
                r.sequence,
                r.t_s,
                u8::from(r.lines_identical),
                r.direction_change_rad,
                r.moment_change_m,
                r.pose_change,
                cmd,
                r.qdot_change_rad_s
            ));
        }
        out
    }
}

fn max_of(rows: &[Row], f: impl Fn(&Row) -> f64) -> (f64, u64) {
    rows.iter()
        .filter(|r| f(r).is_finite())
        .fold((0.0, 0), |(m, at), r| if f(r) > m { (f(r), r.sequence) } else { (m, at) })
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.rows.len();
        writeln!(f, "  lines:    {} of {n} identical bit for bit", n - self.lines_differ())?;
        if self.mode == "lockstep" {
            let (c, d) = (self.commands(), self.commands_differ());
            writeln!(f, "  commands: {} of {c} identical bit for bit", c - d)?;
        } else {
            writeln!(f, "  commands: not re-computed (a real-time controller ticks on its own clock)")?;
        }
        if !self.bit_exact() {
            let (d, at_d) = max_of(&self.rows, |r| r.direction_change_rad);
            let (h, at_h) = max_of(&self.rows, |r| r.moment_change_m);
            let (p, at_p) = max_of(&self.rows, |r| r.pose_change);
            let (q, at_q) = max_of(&self.rows, |r| r.qdot_change_rad_s);
            writeln!(f, "  largest changes: leg direction {d:.3e} rad (sample {at_d}), moment {h:.3e} m ({at_h}),")?;
            writeln!(
                f,
                "                   pose estimate {p:.3e} ({at_p}), commanded joint velocity {q:.3e} rad/s ({at_q})"
            )?;
        }
        Ok(())
    }
}

/// The raw sample of type `T` that starts `data` (`rest`: what follows it).
fn sample<T: Wire>(data: &[u8], exact: bool) -> Result<(T, &[u8]), DecodeError> {
    let n = std::mem::size_of::<T>();
    let (head, rest) = data.split_at(n.min(data.len()));
    let value = from_bytes::<T>(if exact { data } else { head })?;
    Ok((value, rest))
}

/// Replays the recording `bytes` (read from `path`, whose metadata and
/// attachments are `meta`) with scenario `s` of robot `R`, streaming its
/// messages.
pub fn replay<R: Robot>(path: &Path, bytes: &[u8], meta: &Recording, s: &R::Scenario) -> Result<Report, ReplayError> {
    let recorded_robot = meta.metadata.get("run").and_then(|m| m.get("robot")).cloned().unwrap_or_default();
    if recorded_robot != R::NAME {
        return Err(ReplayError::WrongRobot {
            path: path.to_path_buf(),
            recorded: recorded_robot,
            scenario: R::NAME.into(),
        });
    }
    let mode = meta.metadata.get("run").and_then(|m| m.get("mode")).cloned().unwrap_or_default();
    let mut replayer = Replayer::<R> {
        path,
        estimator: R::estimator(s).map_err(SetupError::from)?,
        controller: R::controller(s).map_err(SetupError::from)?,
        strict: mode == "lockstep",
        report: Report { mode, ..Report::default() },
        state: None,
        lines: None,
        frame_stamp_ns: None,
        windows: kinematics::Windows::full(),
        spans: kinematics::RowSpans::default(),
    };
    let mut failure = None;
    let mut index = 0;
    recording::visit(bytes, |m| {
        let step = replayer.on(index, &m);
        index += 1;
        match step {
            Ok(()) => true,
            Err(e) => {
                failure = Some(e);
                false
            }
        }
    })
    .map_err(|reason| ReplayError::NotRecording { path: path.to_path_buf(), reason })?;
    match failure {
        Some(e) => Err(e),
        None => Ok(replayer.report),
    }
}

struct Replayer<'a, R: Robot> {
    path: &'a Path,
    estimator: R::Estimator,
    controller: R::Controller,
    /// A lockstep recording: every sample in order, each estimate from the
    /// frame just before it. A real-time one holds what the supervisor
    /// received (it may miss samples): an estimate is compared only where
    /// its frame was recorded, and commands are not re-computed.
    strict: bool,
    report: Report,
    state: Option<robots::State<R>>,
    lines: Option<robots::Lines<R>>,
    /// The state stamp of the last frame (or edge set) re-estimated.
    frame_stamp_ns: Option<u64>,
    /// The windows the last frame holds, and their pixels.
    windows: kinematics::Windows,
    spans: kinematics::RowSpans,
}

impl<R: Robot> Replayer<'_, R> {
    fn on(&mut self, index: usize, m: &MessageRef<'_>) -> Result<(), ReplayError> {
        let path = self.path;
        let bad = |error| ReplayError::Decode { path: path.to_path_buf(), topic: m.topic.into(), index, error };
        let early = |needs| ReplayError::OutOfOrder { path: path.to_path_buf(), topic: m.topic.into(), index, needs };
        match m.topic {
            topic::STATE => {
                let (w, _) = sample::<StateSample>(m.data, true).map_err(bad)?;
                self.state = Some(R::decode_state(&w).map_err(bad)?);
            }
            topic::FRAME => {
                let (header, pixels) = sample::<FrameHeader>(m.data, false).map_err(bad)?;
                header.windows.decode_into(&mut self.windows).map_err(bad)?;
                self.spans.build(&self.windows, header.width, header.height);
                let image = GreyImage::new(pixels, header.width, header.height)
                    .and_then(|i| i.windowed(&self.spans))
                    .ok_or_else(|| {
                    bad(DecodeError::ImageSize {
                        width: header.width,
                        height: header.height,
                        payload_len: pixels.len(),
                        max_side: messages::MAX_IMAGE_SIDE,
                    })
                })?;
                self.lines = Some(self.estimator.update_from_image(&image, header.state_stamp_ns));
                self.report.missed_reads += u64::from(self.estimator.missed_reads());
                self.frame_stamp_ns = Some(header.state_stamp_ns);
                self.report.frames += 1;
            }
            topic::EDGES => {
                let (w, _) = sample::<messages::EdgesSample>(m.data, true).map_err(bad)?;
                self.lines = Some(self.estimator.update(&R::decode_edges(&w).map_err(bad)?));
                self.frame_stamp_ns = Some(w.state_stamp_ns);
                self.report.frames += 1;
            }
            topic::LINES => {
                let (recorded, _) = sample::<LinesSample>(m.data, true).map_err(bad)?;
                if !self.strict && self.frame_stamp_ns != Some(recorded.state_stamp_ns) {
                    return Ok(()); // its frame was not recorded
                }
                let ours = self.lines.as_ref().ok_or_else(|| early("frame or edges"))?;
                let wire =
                    R::encode_lines(ours, recorded.sequence, recorded.estimate_start_ns, recorded.estimate_end_ns);
                self.report.rows.push(compare_lines::<R>(&recorded, &wire, m.log_time_ns, m.data));
            }
            topic::COMMAND => {
                let (recorded, _) = sample::<CommandSample>(m.data, true).map_err(bad)?;
                if !self.strict {
                    // a real-time controller ticks on its own clock with the
                    // newest state and lines it holds, which the recording
                    // need not contain: its commands are not re-computed
                    return Ok(());
                }
                let st = self.state.as_ref().ok_or_else(|| early("state"))?;
                let ours = self.lines.as_ref().ok_or_else(|| early("lines"))?;
                let command = self
                    .controller
                    .step(st, ours)
                    .map_or_else(|| R::zero_command(R::state_stamp_ns(st)), |o| o.command);
                let wire = R::encode_command(&command, recorded.sequence, recorded.issued_ns);
                if let Some(row) = self.report.rows.last_mut().filter(|r| r.command_identical.is_none()) {
                    row.command_identical = Some(messages::to_bytes(&wire) == m.data);
                    row.qdot_change_rad_s =
                        wire.qdot.iter().zip(&recorded.qdot).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                }
            }
            _ => {}
        }
        Ok(())
    }
}

fn compare_lines<R: Robot>(recorded: &LinesSample, ours: &LinesSample, log_ns: u64, bytes: &[u8]) -> Row {
    let legs = (recorded.leg_count.max(ours.leg_count) as usize).min(recorded.legs.len());
    let mut direction = 0.0f64;
    let mut moment = 0.0f64;
    for (a, b) in recorded.legs[..legs].iter().zip(&ours.legs[..legs]) {
        let (ua, ub) = (Vector3::from(a.u), Vector3::from(b.u));
        direction = direction.max(ua.cross(&ub).norm().atan2(ua.dot(&ub)));
        moment = moment.max((Vector3::from(a.h) - Vector3::from(b.h)).norm());
    }
    let pose = |w: &LinesSample| R::decode_lines(w).ok().as_ref().and_then(R::estimated_pose);
    let pose_change = match (pose(recorded), pose(ours)) {
        (Some(a), Some(b)) => (0..R::POSE.len().min(MAX_COORDS)).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max),
        _ => f64::NAN,
    };
    Row {
        sequence: recorded.sequence,
        t_s: log_ns as f64 * 1e-9,
        lines_identical: messages::to_bytes(ours) == bytes,
        direction_change_rad: direction,
        moment_change_m: moment,
        pose_change,
        command_identical: None,
        qdot_change_rad_s: 0.0,
    }
}

/// Sets the dotted `key` of a TOML document to `value` (a TOML value; a
/// bare word is taken as a string).
pub fn set_key(text: &str, setting: &str) -> Result<String, String> {
    let (key, value) = setting.split_once('=').ok_or("expected KEY=VALUE")?;
    let (key, value) = (key.trim(), value.trim());
    let mut doc: toml::Table = text.parse().map_err(|e| format!("the scenario does not parse: {e}"))?;
    let value: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").ok_or("no value")?,
        Err(_) => toml::Value::String(value.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("{key:?} is not a dotted key"));
    }
    let mut table = &mut doc;
    for part in &parts[..parts.len() - 1] {
        let entry = table.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = entry.as_table_mut().ok_or_else(|| format!("{part:?} in {key:?} is a value, not a section"))?;
    }
    table.insert(parts[parts.len() - 1].to_string(), value);
    toml::to_string(&doc).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::set_key;

    #[test]
    fn a_dotted_key_is_set_with_its_toml_type() {
        let text = "name = \"a\"\n[estimator]\nx = 1\n";
        let out: toml::Table = set_key(text, "estimator.x=2.5").unwrap().parse().unwrap();
        assert_eq!(out["estimator"]["x"].as_float(), Some(2.5));
        let out: toml::Table = set_key(text, "estimator.detector.mode = pixel-area").unwrap().parse().unwrap();
        assert_eq!(out["estimator"]["detector"]["mode"].as_str(), Some("pixel-area"));
        assert!(set_key(text, "name.x=1").unwrap_err().contains("not a section"));
        assert!(set_key(text, "novalue").is_err());
        assert!(set_key(text, "a..b=1").is_err());
    }
}
