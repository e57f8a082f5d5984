//! Samples through real iceoryx2 services in one process: round trips,
//! rejection of garbage, newest-sample semantics, wake-ups, isolation of runs.

mod common;

use std::time::Duration;

use common::{with_timeout, TestRun, LIMIT};
use iceoryx2::prelude::*;
use kinematics::nalgebra::Vector3;
use kinematics::stage::LegEstimate;
use kinematics::Line;
use messages::services::{open, open_frames};
use messages::{
    CommandSample, DecodeError, FrameInfo, Heartbeat, HeartbeatSample, Ipc, LinesSample, StageId, StateSample,
};

/// A two-joint robot's state.
fn state(stamp_ns: u64, sequence: u64) -> StateSample {
    StateSample::from_joints(stamp_ns, sequence, &[0.3, -1.2], &[0.01, -0.02], None)
}

type Joints = ([f64; 2], [f64; 2], Option<[f64; 6]>);

const JOINTS: Result<Joints, DecodeError> = Ok(([0.3, -1.2], [0.01, -0.02], None));

const END_EFFECTOR: [f64; 3] = [0.0, 0.2, 0.0];

/// A two-leg robot's estimate.
fn legs() -> [LegEstimate; 2] {
    let leg = |p: Vector3<f64>, d: Vector3<f64>| LegEstimate {
        line_c: Line::from_point_direction(&p, &d).expect("non-zero direction"),
        valid: true,
        residual_px: 0.3,
        points: 25,
    };
    [
        leg(Vector3::new(0.1, 0.0, 1.0), Vector3::new(0.0, 1.0, 0.1)),
        leg(Vector3::new(-0.1, 0.0, 1.0), Vector3::new(0.3, 1.0, 0.0)),
    ]
}

fn lines(sequence: u64, start_ns: u64, end_ns: u64) -> LinesSample {
    LinesSample::from_legs(11, sequence, (start_ns, end_ns), &legs(), Some(END_EFFECTOR), None)
}

#[test]
fn each_sample_type_round_trips_through_iceoryx2() {
    with_timeout(LIMIT, || {
        let run = TestRun::new("rt");
        let node = run.node("roundtrip").unwrap();

        let ch = open::<StateSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        tx.send(state(5, 1)).unwrap();
        let got = rx.take_newest().unwrap().expect("a state sample");
        assert_eq!((got.payload().decode_joints::<2>(false), got.payload().sequence), (JOINTS, 1));
        assert_eq!(got.payload().stamp_ns, 5);

        let ch = open::<CommandSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        tx.send(CommandSample::from_joints(5, 2, 9, &[0.5, -0.25])).unwrap();
        let got = rx.take_newest().unwrap().expect("a command sample");
        assert_eq!((got.payload().decode_joints::<2>(), got.payload().state_stamp_ns), (Ok([0.5, -0.25]), 5));
        assert_eq!(got.payload().issued_ns, 9);

        let ch = open::<LinesSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        tx.send(lines(3, 100, 140)).unwrap();
        let got = rx.take_newest().unwrap().expect("a lines sample");
        assert_eq!(got.payload().decode_legs::<2>(), Ok(legs()));
        assert_eq!(got.payload().decode_end_effector(), Ok(Some(Vector3::from(END_EFFECTOR))));
        assert_eq!((got.payload().estimate_start_ns, got.payload().estimate_end_ns), (100, 140));

        let ch = open::<HeartbeatSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        let beat = Heartbeat {
            stage: StageId::Estimator,
            pid: std::process::id(),
            sequence: 4,
            stamp_ns: 77,
            cycles: 1000,
            last_work_ns: 300,
            max_work_ns: 900,
            missed_deadlines: 1,
            rejected_samples: 2,
            held_ticks: 5,
            source_id: 7,
            hold: false,
        };
        tx.send(HeartbeatSample::from(&beat)).unwrap();
        let got = rx.take_newest().unwrap().expect("a heartbeat");
        assert_eq!(Heartbeat::try_from(got.payload()), Ok(beat));

        let ch = open_frames(&node, &run).unwrap();
        let (w, h) = (1280u32, 1024u32);
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender((w * h) as usize).unwrap());
        let pixels: Vec<u8> = (0..w * h).map(|i| (i * 7 % 251) as u8).collect();
        let info = FrameInfo {
            sequence: 6,
            state_stamp_ns: 5,
            render_start_ns: 20,
            render_end_ns: 30,
            width: w,
            height: h,
            shade_start_ns: Some(24),
            samples_shaded: 0,
            pixels_listed: 0,
            pixels_held: 0,
            windows: messages::WireWindows::whole(),
        };
        tx.send_frame(&info, &pixels).unwrap();
        let got = rx.take_newest().unwrap().expect("a frame");
        assert_eq!(got.user_header().check(got.payload().len()), Ok(info));
        assert!(got.payload() == pixels.as_slice());
    });
}

#[test]
fn garbage_in_a_received_sample_is_rejected() {
    with_timeout(LIMIT, || {
        let run = TestRun::new("garbage");
        let node = run.node("garbage").unwrap();

        let ch = open::<StateSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        let mut bad = state(1, 0);
        bad.qdot[0] = f64::NAN;
        tx.send(bad).unwrap();
        let got = rx.take_newest().unwrap().expect("a state sample");
        let decoded = got.payload().decode_joints::<2>(false);
        assert!(matches!(decoded, Err(DecodeError::NonFinite { field: "state.qdot", .. })));

        let ch = open::<LinesSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        let mut bad = lines(0, 0, 0);
        bad.leg_count = 1_000_000;
        bad.has_end_effector = 0xdead_beef;
        tx.send(bad).unwrap();
        let got = rx.take_newest().unwrap().expect("a lines sample");
        assert!(matches!(got.payload().decode_legs::<2>(), Err(DecodeError::WrongCount { found: 1_000_000, .. })));
        assert!(got.payload().decode_end_effector().is_err(), "a flag that is neither 0 nor 1");

        let ch = open::<CommandSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        let mut bad = CommandSample::from_joints(0, 0, 0, &[0.0, 0.0]);
        bad.qdot[1] = f64::NEG_INFINITY;
        tx.send(bad).unwrap();
        let got = rx.take_newest().unwrap().expect("a command");
        assert!(got.payload().decode_joints::<2>().is_err());

        // A header that promises more pixels than the payload holds.
        let ch = open_frames(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender(64).unwrap());
        let lying = FrameInfo {
            sequence: 0,
            state_stamp_ns: 0,
            render_start_ns: 0,
            render_end_ns: 0,
            width: 1280,
            height: 1024,
            shade_start_ns: None,
            samples_shaded: 0,
            pixels_listed: 0,
            pixels_held: 0,
            windows: messages::WireWindows::whole(),
        };
        tx.send_frame(&lying, &[0u8; 64]).unwrap();
        let got = rx.take_newest().unwrap().expect("a frame");
        assert!(matches!(got.user_header().check(got.payload().len()), Err(DecodeError::ImageSize { .. })));
    });
}

#[test]
fn subscriber_with_buffer_one_receives_the_newest_of_five() {
    with_timeout(LIMIT, || {
        let run = TestRun::new("newest");
        let node = run.node("newest").unwrap();
        let ch = open::<StateSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        for sequence in 1..=5 {
            tx.send(state(sequence * 10, sequence)).unwrap();
        }
        let got = rx.take_newest().unwrap().expect("the newest sample");
        assert_eq!((got.payload().sequence, got.payload().stamp_ns), (5, 50));
        drop(got);
        assert!(rx.take_newest().unwrap().is_none(), "older samples must not be queued");

        let ch = open_frames(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender(16).unwrap());
        for sequence in 1..=5u8 {
            let info = FrameInfo {
                sequence: sequence.into(),
                state_stamp_ns: 0,
                render_start_ns: 0,
                render_end_ns: 0,
                width: 4,
                height: 4,
                shade_start_ns: None,
                samples_shaded: 0,
                pixels_listed: 0,
                pixels_held: 0,
                windows: messages::WireWindows::whole(),
            };
            tx.send_frame(&info, &[sequence; 16]).unwrap();
        }
        let got = rx.take_newest().unwrap().expect("the newest frame");
        assert_eq!((got.user_header().sequence, got.payload()[0]), (5, 5));
    });
}

#[test]
fn take_each_gets_the_newest_sample_of_every_publisher() {
    with_timeout(LIMIT, || {
        let run = TestRun::new("each");
        let node = run.node("each").unwrap();
        let ch = open::<HeartbeatSample>(&node, &run).unwrap();
        let rx = ch.receiver().unwrap();
        let senders: Vec<_> = (0..3).map(|_| ch.sender().unwrap()).collect();
        let beat = |stage, sequence| Heartbeat {
            stage,
            pid: 1,
            sequence,
            stamp_ns: sequence,
            cycles: 0,
            last_work_ns: 0,
            max_work_ns: 0,
            missed_deadlines: 0,
            rejected_samples: 0,
            held_ticks: 0,
            source_id: 7,
            hold: false,
        };
        let stages = [StageId::Plant, StageId::Camera, StageId::Supervisor];
        for (tx, stage) in senders.iter().zip(stages) {
            for sequence in 1..=3 {
                tx.send(HeartbeatSample::from(&beat(stage, sequence))).unwrap();
            }
        }
        // take_newest would give one publisher's sample; take_each gives each one's newest.
        let mut got = Vec::new();
        let count = rx.take_each(|s| got.push(Heartbeat::try_from(s).unwrap())).unwrap();
        got.sort_by_key(|h| h.stage as u32);
        assert_eq!(count, 3);
        assert_eq!(got, stages.map(|s| beat(s, 3)).to_vec());
        assert_eq!(rx.take_each(|_| ()).unwrap(), 0);
    });
}

#[test]
fn edges_round_trip_through_iceoryx2() {
    with_timeout(LIMIT, || {
        use kinematics::stage::LegEdges;
        let run = TestRun::new("edges");
        let node = run.node("edges").unwrap();
        let ch = open::<messages::EdgesSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        let e = |a: f64, c: f64| Vector3::new(a.cos(), a.sin(), c);
        let legs = [None, Some(LegEdges { edges_px: [e(1.0, 3.0), e(1.1, 4.0)], residual_px: 0.1, points: 12 })];
        tx.send(messages::EdgesSample::from_legs(9, &legs, 4, 10, 12)).unwrap();
        let got = rx.take_newest().unwrap().expect("the edge set");
        assert_eq!((got.payload().sequence, got.payload().state_stamp_ns), (4, 9));
        assert_eq!(got.payload().decode_legs::<2>(), Ok(legs));
    });
}

#[test]
fn a_sent_sample_wakes_the_waitset_of_its_receiver() {
    with_timeout(LIMIT, || {
        let run = TestRun::new("wake");
        let node = run.node("wake").unwrap();
        let ch = open::<CommandSample>(&node, &run).unwrap();
        let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
        let waitset = WaitSetBuilder::new().create::<Ipc>().unwrap();
        let guard = waitset.attach_notification(rx.listener()).unwrap();
        tx.send(CommandSample::from_joints(3, 1, 4, &[0.0, 0.0])).unwrap();
        let mut woke = false;
        // The 30 s timeout only bounds a failure; a pass wakes at once.
        waitset
            .wait_and_process_once_with_timeout(
                |id| {
                    woke |= id.has_event_from(&guard);
                    CallbackProgression::Continue
                },
                Duration::from_secs(30),
            )
            .unwrap();
        assert!(woke, "the notification did not arrive");
        assert_eq!(rx.take_newest().unwrap().map(|s| s.payload().state_stamp_ns), Some(3));
        assert_eq!(rx.drain_events().unwrap(), 0, "take_newest drains the listener");
    });
}

#[test]
fn runs_with_different_prefixes_do_not_see_each_other() {
    with_timeout(LIMIT, || {
        let (run_a, run_b) = (TestRun::new("isoa"), TestRun::new("isob"));
        let (node_a, node_b) = (run_a.node("a").unwrap(), run_b.node("b").unwrap());
        let (ch_a, ch_b) =
            (open::<StateSample>(&node_a, &run_a).unwrap(), open::<StateSample>(&node_b, &run_b).unwrap());
        let (rx_b, tx_a) = (ch_b.receiver().unwrap(), ch_a.sender().unwrap());
        assert_eq!(tx_a.send(state(1, 1)).unwrap(), 0, "run A's publisher reached a subscriber");
        assert!(rx_b.take_newest().unwrap().is_none());

        let mut seen_by_b = Vec::new();
        Node::<Ipc>::list(run_b.config(), |n| {
            seen_by_b.push(*n.node_id());
            CallbackProgression::Continue
        })
        .unwrap();
        assert_eq!(seen_by_b, vec![*node_b.id()]);

        for leftover in run_a.leftovers().unwrap() {
            let name = leftover.to_string_lossy().into_owned();
            assert!(!name.contains(run_b.prefix()) && !name.starts_with(&run_b.root().to_string_lossy().into_owned()));
        }
    });
}

#[test]
fn teardown_leaves_nothing_of_the_run() {
    with_timeout(LIMIT, || {
        let run = TestRun::new("td");
        {
            let node = run.node("td").unwrap();
            let ch = open::<StateSample>(&node, &run).unwrap();
            let frames = open_frames(&node, &run).unwrap();
            let (rx, tx) = (ch.receiver().unwrap(), ch.sender().unwrap());
            let (frx, ftx) = (frames.receiver().unwrap(), frames.sender(64).unwrap());
            tx.send(state(1, 1)).unwrap();
            let info = FrameInfo {
                sequence: 1,
                state_stamp_ns: 1,
                render_start_ns: 1,
                render_end_ns: 1,
                width: 8,
                height: 8,
                shade_start_ns: None,
                samples_shaded: 0,
                pixels_listed: 0,
                pixels_held: 0,
                windows: messages::WireWindows::whole(),
            };
            ftx.send_frame(&info, &[1; 64]).unwrap();
            assert!(rx.take_newest().unwrap().is_some() && frx.take_newest().unwrap().is_some());
            let leftovers = run.leftovers().unwrap();
            assert!(
                leftovers.iter().any(|p| p.starts_with("/dev/shm")),
                "no shared memory under the prefix: {leftovers:?}"
            );
            assert!(
                matches!(run.teardown(), Err(messages::RunError::NodesAlive { alive: 1, .. })),
                "teardown must refuse while a node lives"
            );
        }
        run.teardown().unwrap();
        assert_eq!(run.leftovers().unwrap(), Vec::<std::path::PathBuf>::new());
        assert_eq!(run.teardown().unwrap(), messages::TeardownReport::default(), "a second teardown finds nothing");
    });
}
