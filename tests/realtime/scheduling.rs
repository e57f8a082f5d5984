//! Real time without root: the scheduling each stage got is read back and
//! reported (the start's note, `summary.json`), as root (SCHED_FIFO), as a
//! user with an rtprio limit (SCHED_FIFO at that priority) and as a user
//! without (SCHED_OTHER, the camera under SCHED_IDLE, and how to get
//! SCHED_FIFO). The two other users are `nobody` through `setpriv`, with
//! `prlimit` for the limit: where the tests do not run as root they cannot
//! be made, and only the root case runs.

use std::path::Path;
use std::process::Command;

use crate::common::realtime::SERIAL;
use crate::common::{json, temp_dir, text};

/// `supervisor run scenarios/fivebar.toml` (real time) as `nobody`,
/// with RLIMIT_RTPRIO `rtprio` where given (else root's, inherited); its
/// stderr and `summary.json`.
fn run_as_nobody(out: &Path, rtprio: Option<u32>) -> (String, serde_json::Value) {
    std::fs::set_permissions(out, std::os::unix::fs::PermissionsExt::from_mode(0o777)).unwrap();
    let scenario = out.join("scene.toml");
    let text_in =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fivebar.toml")).unwrap();
    std::fs::write(&scenario, text_in).unwrap();
    // readable by nobody whatever this process's umask (a run in this
    // process restricts its own files)
    std::fs::set_permissions(&scenario, std::os::unix::fs::PermissionsExt::from_mode(0o644)).unwrap();
    // the output folder made here, open to nobody: a folder the child made
    // would take this process's umask, which a run in it narrowed (0177)
    let run = out.join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::set_permissions(&run, std::os::unix::fs::PermissionsExt::from_mode(0o777)).unwrap();
    let mut command = match rtprio {
        Some(p) => {
            let mut c = Command::new("prlimit");
            c.arg(format!("--rtprio={p}:{p}")).arg("setpriv");
            c
        }
        None => Command::new("setpriv"),
    };
    let o = command
        .args(["--reuid=65534", "--regid=65534", "--clear-groups"])
        .arg(env!("CARGO_BIN_EXE_supervisor"))
        .args(["run", scenario.to_str().unwrap(), "--out", out.join("run").to_str().unwrap()])
        .env("XDG_RUNTIME_DIR", out)
        .env("HOME", out)
        // without CARGO the supervisor does not rebuild the stage binaries first
        .env_remove("CARGO")
        .output()
        .expect("setpriv runs");
    assert!(o.status.success(), "{}", text(&o));
    (String::from_utf8_lossy(&o.stderr).into_owned(), json(&out.join("run/summary.json")))
}

/// Whether this process's RLIMIT_RTPRIO is above 0 (then `nobody` gets 0 by `prlimit`).
fn rtprio_raised() -> bool {
    std::fs::read_to_string("/proc/self/limits").is_ok_and(|l| {
        l.lines().any(|l| l.starts_with("Max realtime priority") && l.split_whitespace().nth(3) != Some("0"))
    })
}

fn root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .is_ok_and(|s| s.lines().any(|l| l.starts_with("Uid:") && l.split_whitespace().nth(1) == Some("0")))
}

#[test]
fn each_stage_s_scheduling_is_reported_and_how_to_get_real_time() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let out = temp_dir("sched-root");
    let o = crate::common::supervisor(&["bench", "latency", "--seconds", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    if !root() {
        eprintln!("not root: the unprivileged runs cannot be made here");
        return;
    }
    // root: the loop stages under SCHED_FIFO 50, the camera as it is
    let (stderr, summary) = {
        let o = Command::new(env!("CARGO_BIN_EXE_supervisor"))
            .args(["run", "scenarios/fivebar.toml", "--out", out.join("run").to_str().unwrap()])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .env_remove("CARGO")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        (String::from_utf8_lossy(&o.stderr).into_owned(), json(&out.join("run/summary.json")))
    };
    let s = &summary["latency"]["scheduling"];
    assert_eq!(
        (s["plant"].as_str(), s["estimator"].as_str(), s["controller"].as_str()),
        (Some("SCHED_FIFO 50"), Some("SCHED_FIFO 50"), Some("SCHED_FIFO 50")),
        "{s}"
    );
    assert_eq!((s["camera"].as_str(), s["realtime"].as_bool()), (Some("SCHED_OTHER"), Some(true)), "{s}");
    assert!(s["how_to_get_realtime"].is_null() && !stderr.contains("SCHED_FIFO is not allowed"), "{s}");

    // a user with an rtprio limit of 10: SCHED_FIFO 10 (raising a limit
    // needs CAP_SYS_RESOURCE, which a container's root may lack)
    if Command::new("prlimit").args(["--rtprio=10:10", "true"]).status().is_ok_and(|s| s.success()) {
        let dir = temp_dir("sched-limit");
        let (stderr, summary) = run_as_nobody(&dir, Some(10));
        let s = &summary["latency"]["scheduling"];
        let fifo10 = (Some("SCHED_FIFO 10"), Some("SCHED_FIFO 10"));
        assert_eq!((s["plant"].as_str(), s["controller"].as_str()), fifo10, "{s}");
        assert!(s["realtime"] == true && !stderr.contains("SCHED_FIFO is not allowed"), "{s}");
    } else {
        eprintln!("prlimit cannot raise RLIMIT_RTPRIO here: the rtprio-limit case is not run");
    }

    // a user without: SCHED_OTHER, the camera under SCHED_IDLE, said at
    // the start and in the summary, with how to get SCHED_FIFO
    let dir = temp_dir("sched-none");
    let (stderr, summary) = run_as_nobody(&dir, Some(0).filter(|_| rtprio_raised()));
    let s = &summary["latency"]["scheduling"];
    assert_eq!((s["plant"].as_str(), s["camera"].as_str()), (Some("SCHED_OTHER"), Some("SCHED_IDLE")), "{s}");
    assert_eq!(s["realtime"], false, "{s}");
    assert!(s["how_to_get_realtime"].as_str().is_some_and(|h| h.contains("limits.conf")), "{s}");
    assert!(stderr.contains("note: SCHED_FIFO is not allowed for this user"), "{stderr}");
    // it still converges as it does under SCHED_FIFO (a few µm)
    assert!(summary["final_error_m"].as_f64().is_some_and(|e| e < 2e-5), "{summary}");
}
