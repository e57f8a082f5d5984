//! `supervisor replay FILE.mcap [--scenario FILE] [--set KEY=VALUE]… [--out DIR]`.

use std::path::{Path, PathBuf};

use legservo::record::SCENARIO_ATTACHMENT;
use legservo::replay::{replay, set_key, ReplayError};
use legservo::RunError;
use recording::Recording;
use robots::registry::{self, Scene};
use robots::Robot;

struct ReplayCmd<'a> {
    path: &'a Path,
    bytes: Vec<u8>,
    rec: Recording,
    changed: bool,
    csv: PathBuf,
}

fn replay_for<R: Robot>(cmd: ReplayCmd<'_>, s: R::Scenario) -> Result<(), RunError> {
    R::validate(&s)?;
    let settings = R::settings(&s);
    println!(
        "replay of {} · {} {} · {} law · {} noise",
        cmd.path.display(),
        R::NAME,
        cmd.rec.metadata.get("run").and_then(|m| m.get("mode")).map_or("?", String::as_str),
        settings.law,
        settings.noise.name()
    );
    if let Some(why) = &cmd.rec.cut_off {
        println!("  the recording is cut off (read up to its last complete chunk: {why})");
    }
    let report = replay::<R>(cmd.path, &cmd.bytes, &cmd.rec, &s)?;
    if let Some(dir) = cmd.csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        robots::output::create_dir(dir)?;
    }
    std::fs::write(&cmd.csv, report.csv()).map_err(robots::OutputError::io(&cmd.csv))?;
    println!("  {} frames re-estimated", report.frames);
    if report.missed_reads > 0 {
        println!(
            "  {} reads fell outside the windows the frames hold (refused): the recorded frames were read out in \
             windows; record with `readout = \"full\"` in [camera.render] to try other estimator settings on whole frames",
            report.missed_reads
        );
    }
    print!("{report}");
    println!("  frame by frame: {}", cmd.csv.display());
    let realtime = report.mode == "realtime";
    if report.bit_exact() && !realtime {
        println!("bit-exact: the lines and commands are the recorded ones");
    } else if report.bit_exact() {
        println!("bit-exact: the lines re-estimated from the recorded frames are the recorded ones");
    } else if cmd.changed {
        println!("with the changed settings the replay differs from the recording (above)");
    } else if realtime {
        println!("the lines differ from the recorded ones: the estimator tracked frames the recording missed");
    } else {
        return Err(ReplayError::Mismatch {
            path: cmd.path.to_path_buf(),
            lines: report.rows.len(),
            lines_differ: report.lines_differ(),
            commands: report.commands(),
            commands_differ: report.commands_differ(),
            csv: cmd.csv,
        }
        .into());
    }
    Ok(())
}

pub fn replay_cmd(path: &Path, scenario: Option<&Path>, set: &[String], out: Option<&Path>) -> Result<(), RunError> {
    let bytes = std::fs::read(path).map_err(|source| ReplayError::Read { path: path.to_path_buf(), source })?;
    let rec = recording::visit(&bytes, |_| true)
        .map_err(|reason| ReplayError::NotRecording { path: path.to_path_buf(), reason })?;
    if let Some(reason) = rec.damaged.clone() {
        return Err(ReplayError::Damaged { path: path.to_path_buf(), reason }.into());
    }
    let (mut text, origin) = match scenario {
        Some(file) => (
            std::fs::read_to_string(file)
                .map_err(|source| scenario::ScenarioError::Io { path: file.to_path_buf(), source })?,
            file.to_path_buf(),
        ),
        None => {
            let Some(toml) = rec.attachments.get(SCENARIO_ATTACHMENT) else {
                return Err(ReplayError::NotRecording {
                    path: path.to_path_buf(),
                    reason: format!("no {SCENARIO_ATTACHMENT} attachment: not a legservo recording"),
                }
                .into());
            };
            let text = String::from_utf8(toml.clone()).map_err(|_| ReplayError::NotRecording {
                path: path.to_path_buf(),
                reason: format!("its {SCENARIO_ATTACHMENT} is not UTF-8"),
            })?;
            (text, path.to_path_buf())
        }
    };
    for setting in set {
        text = set_key(&text, setting).map_err(|reason| ReplayError::Set {
            path: origin.clone(),
            setting: setting.clone(),
            reason,
        })?;
    }
    let csv = match out {
        Some(dir) => dir.join("replay.csv"),
        None => path.with_extension("replay.csv"),
    };
    let cmd = ReplayCmd { path, bytes, rec, changed: scenario.is_some() || !set.is_empty(), csv };
    let scene = Scene { kind: registry::robot_of(&text, &origin)?, text, origin };
    robots::with_scenario!(scene, R, s => replay_for::<R>(cmd, s))?
}
