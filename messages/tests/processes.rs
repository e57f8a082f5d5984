//! Across threads and processes: ping-pong returns its samples, and the
//! teardown cleans what a SIGKILLed process left behind.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use common::{with_timeout, TestRun, LIMIT};
use iceoryx2::node::NodeState;
use iceoryx2::prelude::*;
use messages::pingpong::{ping, ping_pong_threads, PingConfig, PingPongPayload};
use messages::Ipc;

const PINGPONG: &str = env!("CARGO_BIN_EXE_pingpong");

fn node_states(run: &messages::Run) -> (usize, usize) {
    let (mut alive, mut dead) = (0, 0);
    Node::<Ipc>::list(run.config(), |state| {
        match state {
            NodeState::Alive(_) => alive += 1,
            NodeState::Dead(_) => dead += 1,
            _ => (),
        }
        CallbackProgression::Continue
    })
    .unwrap();
    (alive, dead)
}

#[test]
fn ping_pong_in_two_threads_returns_one_round_trip_per_round() {
    with_timeout(LIMIT, || {
        // One run hosts all three: each payload kind has its own services.
        let run = TestRun::new("ppt");
        for payload in [
            PingPongPayload::Command,
            PingPongPayload::Image { width: 64, height: 48 },
            PingPongPayload::IMAGE_1280X1024,
        ] {
            let report = ping_pong_threads(&run, &PingConfig { warmup: 3, ..PingConfig::new(payload, 40) }).unwrap();
            assert_eq!((report.round_trip_us.len(), report.payload_bytes), (40, payload.bytes()));
            assert!(report.round_trip_us.iter().all(|us| us.is_finite() && *us > 0.0));
            assert_eq!(report.histogram().count(), 40);
        }
    });
}

#[test]
fn ping_pong_across_processes_returns_its_samples() {
    with_timeout(LIMIT, || {
        let run = TestRun::new("ppp");
        let mut child = Command::new(PINGPONG)
            .args(["pong", "--run", run.name().as_str(), "--payload", "command"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("the pingpong binary starts");
        let report = ping(&run, &PingConfig { warmup: 3, ..PingConfig::new(PingPongPayload::Command, 30) });
        let status = child.wait().expect("the ponger ends after the stop sample");
        assert_eq!(report.unwrap().round_trip_us.len(), 30);
        assert!(status.success());
    });
}

#[test]
fn pingpong_binary_reports_percentiles() {
    with_timeout(LIMIT, || {
        let out = Command::new(PINGPONG)
            .args(["--rounds", "20", "--warmup", "2", "--payload", "both"])
            .output()
            .expect("the pingpong binary runs");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains("64 B, processes, round trip: n=20 p50="), "{stdout}");
        assert!(stdout.contains("1310720 B, processes, round trip: n=20"), "{stdout}");
    });
}

#[test]
fn teardown_cleans_up_after_a_killed_process() {
    with_timeout(LIMIT, || {
        let run = TestRun::new("kill");
        let mut child = Command::new(PINGPONG)
            .args(["pong", "--run", run.name().as_str(), "--payload", "image"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the pingpong binary starts");
        // Kill it idle, once its services are built (killed half-way through
        // creating a service, iceoryx2's own cleanup gives up; the teardown's
        // file removal still takes everything, but this test is about the
        // cleanup of a dead node).
        let stderr = child.stderr.take().expect("piped stderr");
        let first = BufReader::new(stderr).lines().next().expect("a line").expect("utf-8");
        assert!(first.starts_with("ponger ready"), "{first}");
        assert_eq!(node_states(&run), (1, 0));
        assert!(matches!(run.teardown(), Err(messages::RunError::NodesAlive { .. })));
        child.kill().expect("kill the ponger we started");
        child.wait().expect("reap the ponger");
        assert_eq!(node_states(&run), (0, 1), "the killed ponger's node is dead, not gone");

        let report = run.teardown().unwrap();
        assert_eq!(report.dead_nodes_cleaned, 1);
        assert_eq!(run.leftovers().unwrap(), Vec::<std::path::PathBuf>::new());
    });
}
