//! Faults in the real-time loop: a stage killed while the robot moves must
//! leave the robot still within the freshness bounds (`[supervision]`), and
//! the run's summary must say how far it moved without a fresh measurement.
//!
//! Guarded by a timeout (a hang guard); no time is asserted, only what the
//! summary reports of the motion.

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use common::realtime::{
    assert_clean, assert_killed, disturb, options, out_dir, run_name, stage_pids, with_timeout, SERIAL,
};
use legservo::realtime::{run_realtime_with, RealtimeError, StageName};
use processes::os::{send_signal, Kill};
use robots::fivebar::schema::Scenario;
use robots::fivebar::Fivebar;

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fivebar.toml")
}

/// The default scene as it is (rendered frames), long enough not to end first.
fn default_scene() -> Scenario {
    let mut s = Scenario::load(&scenario_path()).expect("the default scene loads");
    s.run.duration_s = 30.0;
    s
}

/// Sends `signal` to `victim` 0.6 s into the motion of the default scene,
/// checks the run's result with `check`; returns the run's `summary.json`
/// (written for a failed run too).
fn disturb_at_0_6_s(
    victim: StageName,
    signal: Kill,
    check: impl FnOnce(Result<(), RealtimeError>),
) -> serde_json::Value {
    let tag = format!("fault-{victim}-{signal:?}");
    let (run, out) = (run_name("fault"), out_dir(&tag));
    let result = disturb::<Fivebar>(default_scene(), &run, &out, 0.6, victim, |pid| {
        send_signal(pid, signal).expect("the signal is sent")
    });
    if signal == Kill::Stop {
        // let a frozen stage go, should it still be there
        for pid in stage_pids(&run, None) {
            let _ = send_signal(pid, Kill::Continue);
        }
    }
    assert_clean(&run);
    check(result);
    let text = std::fs::read_to_string(Path::new(&out).join("summary.json")).expect("a failed run writes its summary");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

#[test]
fn a_killed_camera_or_estimator_stops_the_robot_at_once() {
    with_timeout(Duration::from_secs(240), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        for victim in [StageName::Camera, StageName::Estimator] {
            let summary = disturb_at_0_6_s(victim, Kill::Kill, |result| assert_killed(victim, result));
            let sup = &summary["latency"]["supervision"];
            let travel = sup["travel_on_stale_lines_rad"].as_f64().expect("travel_on_stale_lines_rad");
            eprintln!("killed the {victim}: {travel:.2e} rad on stale lines; {}", summary["stop_reason"]);
            assert!(travel <= 0.01, "{victim}: {travel} rad of joint travel on stale lines");
            assert!(summary["stop_reason"].as_str().is_some_and(|r| r.contains(victim.as_str())), "{summary}");
        }
    });
}

/// A camera that is stopped (SIGSTOP) is seen stopped on the supervisor's
/// next tick: the run fails naming it, the plant is ordered to hold, and
/// nothing moves on stale lines.
#[test]
fn a_stopped_camera_is_seen_at_once_and_leaves_the_robot_still() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let summary = disturb_at_0_6_s(StageName::Camera, Kill::Stop, |result| {
            assert!(matches!(result, Err(RealtimeError::StageFailed { stage: StageName::Camera, .. })), "{result:?}")
        });
        let sup = &summary["latency"]["supervision"];
        let travel = sup["travel_on_stale_lines_rad"].as_f64().expect("travel_on_stale_lines_rad");
        let fault = &summary["latency"]["faults"][0];
        eprintln!("stopped the camera: {travel:.2e} rad on stale lines; {fault}");
        assert!(travel <= 0.01, "{travel} rad of joint travel on stale lines");
        assert_eq!(fault["kind"], "stopped", "{fault}");
        assert_eq!(fault["restarted"], false, "{fault}");
        assert!(fault["travel_after_detection_rad"].as_f64().is_some_and(|t| t <= 0.01), "{fault}");
    });
}

/// A stage silent for `supervision.hang_timeout_ms` has hung: with a bound
/// below every stage's period, the first check after the start finds one.
#[test]
fn a_stage_silent_for_the_hang_timeout_ends_the_run_as_hung() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("hang"), out_dir("hang"));
        let mut s = default_scene();
        s.supervision = Some(scenario::SupervisionSection { hang_timeout_ms: Some(0.001), ..Default::default() });
        let result = run_realtime_with::<Fivebar>(&s, &out, &options(&run), |_| ());
        assert_clean(&run);
        assert!(
            matches!(&result, Err(RealtimeError::StageFailed { reason, .. }) if reason.contains("hung")),
            "{result:?}"
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["latency"]["faults"][0]["kind"], "hung", "{}", summary["latency"]);
    });
}

/// A normal run keeps to the bounds: it converges, and moves (next to)
/// nothing on stale lines (a stall of the shared machine may make a few
/// lines late; the controller then holds).
#[test]
fn a_normal_run_never_holds_for_stale_inputs() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("fresh"), out_dir("fresh"));
        let mut s = default_scene();
        s.run.duration_s = 2.0;
        // while it moves, no file of the run is open to other users
        let mut open_to_others: Option<Vec<String>> = None;
        run_realtime_with::<Fivebar>(&s, &out, &options(&run), |st| {
            if open_to_others.is_none() && st.phase == legservo::realtime::Phase::Running {
                open_to_others = Some(files_open_to_others(&run));
            }
        })
        .expect("the run ends");
        assert_eq!(open_to_others, Some(Vec::new()), "files of the running run that other users may open");
        assert_clean(&run);
        let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
        let sup = &summary["latency"]["supervision"];
        eprintln!("a normal run: {sup}; final error {} m", summary["final_error_m"]);
        assert!(sup["travel_on_stale_lines_rad"].as_f64().is_some_and(|t| t < 0.01), "{sup}");
        // the plant never lacked a fresh command; the controller held at most
        // through one stall of the lines' age bound (30 ticks)
        assert_eq!(sup["plant_held_ticks"].as_u64(), Some(0), "{sup}");
        assert!(sup["controller_held_ticks"].as_u64().is_some_and(|n| n <= 30), "{sup}");
        assert!((sup["max_lines_age_ms"].as_f64().unwrap() - 30.0).abs() < 1e-9, "{sup}");
        // the rendered default scene ends within a few µm in 2 s
        assert!(summary["final_error_m"].as_f64().is_some_and(|e| e < 2e-5), "{summary}");
    });
}

/// A camera at 50 frames/s (`camera.frame_rate_hz`) is slow, not failed:
/// no fault, nothing moves on stale lines, no more estimates than a 50 Hz
/// schedule has (on the run's clock), and the run converges as the
/// full-rate one does.
#[test]
fn a_camera_slowed_to_50_frames_per_second_is_no_fault() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let (run, out) = (run_name("slow"), out_dir("slow"));
        let mut s = default_scene();
        s.run.duration_s = 3.0;
        s.camera.frame_rate_hz = Some(50.0);
        s.validate().unwrap();
        run_realtime_with::<Fivebar>(&s, &out, &options(&run), |_| ()).expect("the run converges");
        assert_clean(&run);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        let l = &summary["latency"];
        let travel = l["supervision"]["travel_on_stale_lines_rad"].as_f64().unwrap();
        let gaps = estimate_gaps(&std::fs::read_to_string(out.join("trajectory.csv")).unwrap());
        let span: f64 = gaps.iter().sum();
        eprintln!(
            "50 fps camera: {} estimates over {span:.3} s, {travel:.1e} rad on stale lines, {}",
            gaps.len() + 1,
            summary["final_error_m"]
        );
        assert_eq!(l["faults"], serde_json::json!([]), "{l}");
        // the camera keeps to a 50 Hz schedule on the run's clock (a late
        // frame and an on-time one may come closer than 20 ms, never more
        // frames than the schedule has)
        assert!(gaps.len() > 10 && (gaps.len() as f64) <= span * 50.0 + 1.0, "{} gaps over {span} s", gaps.len());
        assert!(travel <= 0.01, "{travel} rad on stale lines");
        assert!(summary["final_error_m"].as_f64().is_some_and(|e| e < 2e-5), "{summary}");
    });
}

/// The times (s) between successive changes of the estimate in a
/// five-bar `trajectory.csv` (a change is a new frame's lines).
fn estimate_gaps(csv: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name} column"));
    let (t, x, y) = (col("t_s"), col("x_est_m"), col("y_est_m"));
    let (mut last, mut changes) = (None::<(String, String)>, Vec::new());
    for line in lines {
        let v: Vec<&str> = line.split(',').collect();
        let estimate = (v[x].to_string(), v[y].to_string());
        if last.as_ref().is_some_and(|l| *l != estimate) {
            changes.push(v[t].parse::<f64>().expect("t_s"));
        }
        last = Some(estimate);
    }
    changes.windows(2).map(|w| w[1] - w[0]).collect()
}

/// The run's root directory if other users may enter or list it, and its
/// shared-memory files that they may read or write (what is inside the
/// root is out of their reach when the root is not).
fn files_open_to_others(run: &str) -> Vec<String> {
    use std::os::unix::fs::PermissionsExt;
    let mode = |p: &Path| std::fs::metadata(p).map(|m| m.permissions().mode()).unwrap_or(0);
    let root = PathBuf::from(format!("/tmp/lsv-{run}"));
    let mut open = Vec::new();
    if mode(&root) & 0o077 != 0 {
        open.push(format!("{} ({:o})", root.display(), mode(&root) & 0o777));
    }
    for entry in std::fs::read_dir("/dev/shm").unwrap().flatten() {
        let path = entry.path();
        let ours = entry.file_name().to_string_lossy().starts_with(&format!("lsv_{run}_"));
        if ours && mode(&path) & 0o066 != 0 {
            open.push(format!("{} ({:o})", path.display(), mode(&path) & 0o777));
        }
    }
    open
}

/// Starts `supervisor run scenarios/fivebar.toml --out OUT` (real time) and
/// returns it once its status line shows the motion at `after_s` or later.
fn supervisor_moving(out: &Path, after_s: f64) -> std::process::Child {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(["run", "scenarios/fivebar.toml", "--out", out.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        // without CARGO the supervisor does not rebuild the stage binaries first
        .env_remove("CARGO")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("supervisor starts");
    let mut stderr = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        use std::io::Read;
        let (mut buf, mut seen, mut told) = ([0u8; 4096], String::new(), false);
        while let Ok(n) = stderr.read(&mut buf) {
            if n == 0 {
                break;
            }
            seen.push_str(&String::from_utf8_lossy(&buf[..n]));
            if !told && latest_t_s(&seen).is_some_and(|t| t >= after_s) {
                told = true;
                let _ = tx.send(());
            }
        }
    });
    rx.recv_timeout(Duration::from_secs(60)).unwrap_or_else(|e| panic!("the run gets to {after_s} s: {e}"));
    child
}

/// Ctrl-C: the run stops, its summary and trajectory are written, the
/// summary says why it stopped, `converged` follows the final error, and the
/// exit code is 130.
#[test]
fn an_interrupted_run_says_so_and_exits_130() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let out = common::temp_dir("sigint");
        let mut child = supervisor_moving(&out, 1.0);
        send_signal(child.id(), Kill::Interrupt).expect("SIGINT");
        let status = child.wait().expect("supervisor exits");
        assert_eq!(status.code(), Some(130), "exit status {status:?}");
        let summary = common::json(&out.join("summary.json"));
        let reason = summary["stop_reason"].as_str().unwrap_or_default();
        assert!(reason.contains("interrupted"), "{summary}");
        let (e, tol) = (summary["final_error_m"].as_f64().unwrap(), summary["tolerance_m"].as_f64().unwrap());
        assert_eq!(summary["converged"].as_bool(), Some(e <= tol), "{summary}");
        assert!(out.join("trajectory.csv").exists());
    });
}

/// The motion's time in the last status line of a real-time run's stderr
/// (`t  0.46/3.00 s …`).
fn latest_t_s(stderr: &str) -> Option<f64> {
    let line = stderr.rsplit('\r').find(|l| l.contains("/") && l.trim_start().starts_with('t'))?;
    line.trim_start().strip_prefix('t')?.split('/').next()?.trim().parse().ok()
}

/// The run name (`--run NAME`) of the stage processes whose parent is `pid`.
fn run_of_children(pid: u32) -> Option<String> {
    for entry in std::fs::read_dir("/proc").ok()?.flatten() {
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else { continue };
        // pid (comm) state ppid …: comm may hold spaces, so split after the last ')'
        let ppid = stat.rsplit_once(')').and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
        if ppid != Some(pid) {
            continue;
        }
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else { continue };
        let args: Vec<String> = cmdline.split(|&b| b == 0).map(|a| String::from_utf8_lossy(a).into_owned()).collect();
        if let Some(w) = args.windows(2).find(|w| w[0] == "--run") {
            return Some(w[1].clone());
        }
    }
    None
}

/// kill -9 of the supervisor: its stages stop by themselves, its files stay
/// until `supervisor clean` (or the next real-time run, which cleans first)
/// removes them; nothing of the run is left after.
#[test]
fn a_killed_supervisor_s_run_is_cleaned_up_after() {
    with_timeout(Duration::from_secs(120), || {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let out = common::temp_dir("supkill");
        let mut child = supervisor_moving(&out, 0.4);
        let run = run_of_children(child.id()).expect("the supervisor's stages name their run");
        send_signal(child.id(), Kill::Kill).expect("kill -9");
        let _ = child.wait();
        // the trajectory written as the run went is there, up to about the
        // last 100 ms before the kill (the run had reached t = 0.4 s)
        let csv = std::fs::read_to_string(out.join("trajectory.csv")).expect("the live trajectory.csv");
        let last_t: f64 = csv.lines().last().and_then(|l| l.split(',').next()?.parse().ok()).expect("rows");
        assert!(
            csv.lines().count() > 100 && last_t >= 0.25,
            "{} rows, the last at t = {last_t} s",
            csv.lines().count()
        );
        // the stages notice their parent is gone and stop
        let t0 = std::time::Instant::now();
        while !stage_pids(&run, None).is_empty() && t0.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(50));
        }
        assert_eq!(stage_pids(&run, None), Vec::<u32>::new(), "stages of run {run} outlived their supervisor");
        let left = messages::Run::new(messages::RunName::new(&run).unwrap()).unwrap().leftovers().unwrap();
        assert!(!left.is_empty(), "a killed supervisor leaves its run's files (else this test tests nothing)");
        std::thread::sleep(legservo::realtime::STALE_AFTER + Duration::from_millis(200));
        let o = common::supervisor(&["clean"]);
        let said = common::text(&o);
        assert!(o.status.success() && said.contains(&format!("removed run {run}")), "{said}");
        assert_clean(&run);
    });
}
