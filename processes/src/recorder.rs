//! The supervisor's side of the shared memory: a passive subscriber to every
//! topic of a run (state, frames' headers or edges, lines, commands,
//! heartbeats) that hands each received sample, decoded and checked, to a
//! callback as an [`Event`], and the supervisor's own heartbeat (the plant
//! moves only while it is fresh: [`Beacon`]).
//!
//! Opening the recorder creates all the run's services, before any stage
//! starts, so the stages only open existing ones. The recorder sleeps in a
//! `WaitSet` (one notification per topic and an interval tick); it never
//! polls. It knows iceoryx2 and the wire types, nothing of summaries or
//! latency statistics (the root crate's `realtime` module does that).

use std::time::Duration;

use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use messages::services::{open, open_beacon, open_frames, Receiver, Sender};
use messages::{
    CommandSample, DecodeError, EdgesSample, FrameHeader, Heartbeat, HeartbeatSample, Ipc, LinesSample, Run, StageId,
    StateSample,
};

use crate::os::now_ns;
use robots::Robot;

/// Why the recorder could not open or run.
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    #[error(transparent)]
    Run(#[from] messages::RunError),
    #[error(transparent)]
    Service(#[from] messages::ServiceError),
    #[error(transparent)]
    Port(#[from] messages::PortError),
    #[error("recorder WaitSet: cannot {what}: {reason}")]
    WaitSet { what: &'static str, reason: String },
    #[error("cannot list the run's nodes: {reason}")]
    NodeList { reason: String },
}

fn ws_err(what: &'static str) -> impl Fn(&dyn std::fmt::Display) -> RecorderError {
    move |e| RecorderError::WaitSet { what, reason: e.to_string() }
}

/// When and from which state the camera made one measurement (frame header or edge set).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CameraTimes {
    pub sequence: u64,
    pub state_stamp_ns: u64,
    pub start_ns: u64,
    pub end_ns: u64,
    /// Where a rendered frame's CPU part ended and its shading began, when
    /// the renderer splits its time.
    pub shade_start_ns: Option<u64>,
    /// A rendered frame's cost and content: the samples shaded, the pixels
    /// listed and held, and whether it was read out in windows (0 and
    /// `false` for an edge set).
    pub samples_shaded: u64,
    pub pixels_listed: u64,
    pub pixels_held: u64,
    pub windowed: bool,
}

/// A received sample's wire bytes, before any check: what a recording keeps.
#[derive(Debug, Clone, Copy)]
pub enum Raw<'a> {
    State(&'a StateSample),
    /// A frame's header and its pixels.
    Frame(&'a FrameHeader, &'a [u8]),
    Edges(&'a EdgesSample),
    Lines(&'a LinesSample),
    Command(&'a CommandSample),
    Heartbeat(&'a HeartbeatSample),
}

/// One received, decoded sample (or a tick of the recorder's own interval).
#[derive(Debug, Clone)]
pub enum Event<R: Robot> {
    State {
        sequence: u64,
        state: robots::State<R>,
    },
    Camera(CameraTimes),
    Lines {
        sequence: u64,
        lines: robots::Lines<R>,
        start_ns: u64,
        end_ns: u64,
    },
    Command {
        sequence: u64,
        command: robots::Command<R>,
        issued_ns: u64,
    },
    Heartbeat(Heartbeat),
    Tick {
        now_ns: u64,
    },
    /// A sample that failed decoding; it reached no one.
    Rejected {
        topic: &'static str,
        error: DecodeError,
    },
}

/// Whether the callback wants more.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// Why [`Recorder::record`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The callback returned [`Flow::Stop`].
    Stopped,
    /// SIGINT or SIGTERM reached this process (Ctrl-C).
    Signal,
}

/// The supervisor's heartbeat: while it is fresh, the plant moves.
pub struct Beacon<'a> {
    tx: &'a Sender<HeartbeatSample>,
    beat: &'a mut Heartbeat,
}

impl Beacon<'_> {
    /// Sends the supervisor's heartbeat stamped `now_ns`: while fresh and
    /// without `hold`, the plant may move; with `hold` it holds at once.
    pub fn send(&mut self, now_ns: u64, hold: bool) -> Result<(), messages::PortError> {
        self.beat.stamp_ns = now_ns;
        self.beat.hold = hold;
        self.beat.sequence += 1;
        self.tx.send(HeartbeatSample::from(&*self.beat)).map(drop)
    }
}

enum CameraRx {
    Frames(Receiver<[u8], FrameHeader>),
    Edges(Receiver<EdgesSample>),
}

/// A node of the run that iceoryx2 lists as dead (its process is gone without cleaning up).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeadNode {
    pub name: String,
    pub pid: u32,
}

/// Subscribers to all topics of a run, and the supervisor's heartbeat.
pub struct Recorder<R: Robot> {
    // Ports first: they drop before the node.
    state_rx: Receiver<StateSample>,
    camera_rx: CameraRx,
    lines_rx: Receiver<LinesSample>,
    command_rx: Receiver<CommandSample>,
    beats_rx: Receiver<HeartbeatSample>,
    beat_tx: Sender<HeartbeatSample>,
    beat: Heartbeat,
    node: Node<Ipc>,
    run: Run,
    robot: std::marker::PhantomData<R>,
}

impl<R: Robot> Recorder<R> {
    /// Joins `run` as node "supervisor" and creates its services; samples
    /// decode as robot `R`'s, `rendered` picks the frame topic (else the
    /// edges topic) for the camera.
    pub fn open(run: &Run, rendered: bool) -> Result<Self, RecorderError> {
        let node = run.node("supervisor")?;
        let camera_rx = if rendered {
            CameraRx::Frames(open_frames(&node, run)?.recording_receiver()?)
        } else {
            CameraRx::Edges(open::<EdgesSample>(&node, run)?.recording_receiver()?)
        };
        let beats = open::<HeartbeatSample>(&node, run)?;
        let beat = Heartbeat {
            stage: StageId::Supervisor,
            pid: std::process::id(),
            sequence: 0,
            stamp_ns: 0,
            cycles: 0,
            last_work_ns: 0,
            max_work_ns: 0,
            missed_deadlines: 0,
            rejected_samples: 0,
            held_ticks: 0,
            source_id: crate::SOURCE_ID,
            hold: false,
        };
        Ok(Self {
            state_rx: open::<StateSample>(&node, run)?.recording_receiver()?,
            camera_rx,
            lines_rx: open::<LinesSample>(&node, run)?.recording_receiver()?,
            command_rx: open::<CommandSample>(&node, run)?.recording_receiver()?,
            beats_rx: beats.recording_receiver()?,
            beat_tx: open_beacon(&node, run)?.sender()?,
            beat,
            node,
            run: run.clone(),
            robot: std::marker::PhantomData,
        })
    }

    /// Sleeps until samples arrive or `tick` passes and hands each one to
    /// `tap` as received and to `on` decoded, until `on` returns
    /// [`Flow::Stop`] or a signal arrives.
    pub fn record(
        &mut self,
        tick: Duration,
        tap: &mut dyn FnMut(Raw<'_>),
        mut on: impl FnMut(&mut Beacon, Event<R>) -> Flow,
    ) -> Result<Ended, RecorderError> {
        let waitset = WaitSetBuilder::new().create::<Ipc>().map_err(|e| ws_err("create")(&e))?;
        let camera_listener = match &self.camera_rx {
            CameraRx::Frames(rx) => rx.listener(),
            CameraRx::Edges(rx) => rx.listener(),
        };
        let attach_err = |e: iceoryx2::waitset::WaitSetAttachmentError| ws_err("attach a listener")(&e);
        let g_state = waitset.attach_notification(self.state_rx.listener()).map_err(attach_err)?;
        let g_camera = waitset.attach_notification(camera_listener).map_err(attach_err)?;
        let g_lines = waitset.attach_notification(self.lines_rx.listener()).map_err(attach_err)?;
        let g_command = waitset.attach_notification(self.command_rx.listener()).map_err(attach_err)?;
        let g_beats = waitset.attach_notification(self.beats_rx.listener()).map_err(attach_err)?;
        let g_tick = waitset.attach_interval(tick).map_err(|e| ws_err("attach the tick")(&e))?;
        let mut beacon = Beacon { tx: &self.beat_tx, beat: &mut self.beat };
        let mut fired = [false; 6];
        loop {
            fired.fill(false);
            let result = waitset
                .wait_and_process_once_with_timeout(
                    |id| {
                        let listeners = [&g_state, &g_camera, &g_lines, &g_command, &g_beats];
                        for (f, g) in fired.iter_mut().zip(listeners) {
                            *f |= id.has_event_from(g);
                        }
                        fired[5] |= id.has_event_from(&g_tick);
                        CallbackProgression::Continue
                    },
                    tick,
                )
                .map_err(|e| ws_err("wait")(&e))?;
            if matches!(result, WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) {
                return Ok(Ended::Signal);
            }
            let mut stop = false;
            let mut emit = |beacon: &mut Beacon, event: Event<R>| stop |= on(beacon, event) == Flow::Stop;
            if fired[0] {
                self.state_rx.take_each(|w| {
                    tap(Raw::State(w));
                    match R::decode_state(w) {
                        Ok(state) => emit(&mut beacon, Event::State { sequence: w.sequence, state }),
                        Err(error) => emit(&mut beacon, Event::Rejected { topic: "state", error }),
                    }
                })?;
            }
            if fired[1] {
                match &self.camera_rx {
                    CameraRx::Frames(rx) => {
                        rx.take_each_slice(|header, payload| {
                            tap(Raw::Frame(header, payload));
                            let checked = header.check(payload.len());
                            emit(
                                &mut beacon,
                                match checked {
                                    Ok(f) => Event::Camera(CameraTimes {
                                        sequence: f.sequence,
                                        state_stamp_ns: f.state_stamp_ns,
                                        start_ns: f.render_start_ns,
                                        end_ns: f.render_end_ns,
                                        shade_start_ns: f.shade_start_ns,
                                        samples_shaded: f.samples_shaded,
                                        pixels_listed: u64::from(f.pixels_listed),
                                        pixels_held: u64::from(f.pixels_held),
                                        windowed: f.windows.whole == 0,
                                    }),
                                    Err(error) => Event::Rejected { topic: "frame", error },
                                },
                            );
                        })?;
                    }
                    CameraRx::Edges(rx) => {
                        rx.take_each(|w| {
                            tap(Raw::Edges(w));
                            match R::decode_edges(w) {
                                Ok(_) => emit(
                                    &mut beacon,
                                    Event::Camera(CameraTimes {
                                        sequence: w.sequence,
                                        state_stamp_ns: w.state_stamp_ns,
                                        start_ns: w.observe_start_ns,
                                        end_ns: w.observe_end_ns,
                                        shade_start_ns: None,
                                        samples_shaded: 0,
                                        pixels_listed: 0,
                                        pixels_held: 0,
                                        windowed: false,
                                    }),
                                ),
                                Err(error) => emit(&mut beacon, Event::Rejected { topic: "edges", error }),
                            }
                        })?;
                    }
                }
            }
            if fired[2] {
                self.lines_rx.take_each(|w| {
                    tap(Raw::Lines(w));
                    match R::decode_lines(w) {
                        Ok(lines) => emit(
                            &mut beacon,
                            Event::Lines {
                                sequence: w.sequence,
                                lines,
                                start_ns: w.estimate_start_ns,
                                end_ns: w.estimate_end_ns,
                            },
                        ),
                        Err(error) => emit(&mut beacon, Event::Rejected { topic: "lines", error }),
                    }
                })?;
            }
            if fired[3] {
                self.command_rx.take_each(|w| {
                    tap(Raw::Command(w));
                    match R::decode_command(w) {
                        Ok(command) => {
                            emit(&mut beacon, Event::Command { sequence: w.sequence, command, issued_ns: w.issued_ns })
                        }
                        Err(error) => emit(&mut beacon, Event::Rejected { topic: "command", error }),
                    }
                })?;
            }
            if fired[4] {
                self.beats_rx.take_each(|w| {
                    tap(Raw::Heartbeat(w));
                    match Heartbeat::try_from(w) {
                        Ok(h) if h.stage == StageId::Supervisor => (),
                        Ok(h) => emit(&mut beacon, Event::Heartbeat(h)),
                        Err(error) => emit(&mut beacon, Event::Rejected { topic: "heartbeat", error }),
                    }
                })?;
            }
            if fired[5] {
                emit(&mut beacon, Event::Tick { now_ns: now_ns() });
            }
            if stop {
                return Ok(Ended::Stopped);
            }
        }
    }

    pub fn run(&self) -> &Run {
        &self.run
    }

    /// This recorder's node (a label in listings).
    pub fn node_name(&self) -> &str {
        self.node.name().as_str()
    }
}

/// The nodes of `run` that iceoryx2 lists as dead (their process is gone without cleaning up).
pub fn dead_nodes(run: &Run) -> Result<Vec<DeadNode>, RecorderError> {
    let mut dead = Vec::new();
    Node::<Ipc>::list(run.config(), |state| {
        if let NodeState::Dead(view) = state {
            let (name, pid) = view
                .details()
                .as_ref()
                .map_or((String::from("?"), 0), |d| (d.name().as_str().to_owned(), d.process_id().value() as u32));
            dead.push(DeadNode { name, pid });
        }
        CallbackProgression::Continue
    })
    .map_err(|e| RecorderError::NodeList { reason: e.to_string() })?;
    Ok(dead)
}
