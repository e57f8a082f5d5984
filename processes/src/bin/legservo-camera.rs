//! `legservo-camera`: the camera as a process. Woken by each new plant
//! state; at most one measurement per control period (`controller.period_s`),
//! or at `camera.frame_rate_hz` where the scenario gives one,
//! always of a fresh state: states that arrive while it works are skipped,
//! and so is the newest one when it came in during the last measurement
//! (drawing it would add its age, up to a plant period, to the frame's
//! latency; the next state is at most a period away).
//!
//! With `rendered` noise it renders the true robot into a loan of the frame
//! topic's publisher: the renderer's read-back lands in shared memory, which
//! the estimator then reads in place (zero copy; the loan is first filled
//! with the background grey, which the renderer then leaves alone where no
//! leg is). Otherwise it publishes the
//! exact edges through the noise model on the edges topic.

use std::process::ExitCode;

use camera::{CameraError, CameraStage};
use clap::Parser;
use kinematics::{RowSpans, Windows};
use messages::services::{open, open_frames};
use messages::{EdgesSample, FrameHeader, StageId, StateSample, WindowsSample, WireWindows};
use processes::os::now_ns;
use processes::stage::{
    exit_with, period_ns, wait, waitset, Flow, StageArgs, StageError, StageMain, StageNode, MAX_SLEEP,
};
use robots::Robot;

const NAME: &str = "legservo-camera";

#[derive(Parser)]
#[command(name = NAME, about = "legservo camera process: frames (or exact edges) of the newest plant state")]
struct Cli {
    #[command(flatten)]
    stage: StageArgs,
}

fn main() -> ExitCode {
    // before any thread: the renderer's Mesa reads it
    camera::set_mesa_runtime_dir();
    let cli = Cli::parse();
    exit_with(NAME, cli.stage.run(&cli))
}

impl StageMain for Cli {
    fn run<R: Robot>(&self, s: R::Scenario) -> Result<(), StageError> {
        run::<R>(self, &s)
    }
}

/// Where the measurements go.
enum Output {
    Edges(messages::Sender<EdgesSample>),
    Frames {
        tx: messages::Sender<[u8], FrameHeader>,
        width: u32,
        height: u32,
        len: usize,
        readout: Option<Box<Readout>>,
    },
}

/// The windows the estimator last asked for (`readout = "windows"`): the
/// camera draws only those, and says so in each frame's header.
struct Readout {
    rx: messages::Receiver<WindowsSample>,
    /// As received (the header carries it verbatim), and decoded.
    wire: WireWindows,
    windows: Windows,
    spans: RowSpans,
}

impl Readout {
    /// Takes the newest request, if any: one that does not decode is
    /// counted and makes the next frames whole.
    fn update<R: Robot>(&mut self, node: &mut StageNode, width: u32, height: u32) -> Result<(), messages::PortError> {
        let Some(sample) = self.rx.take_newest()? else { return Ok(()) };
        let wire = *sample.payload();
        drop(sample);
        if wire.decode_into(R::ID, &mut self.windows).is_ok() {
            self.wire = wire.windows;
        } else {
            node.rejected();
            self.wire = WireWindows::whole();
            self.windows = Windows::full();
        }
        self.spans.build(&self.windows, width, height);
        Ok(())
    }
}

fn run<R: Robot>(cli: &Cli, s: &R::Scenario) -> Result<(), StageError> {
    let mut camera = R::camera(s)?;
    let mut node = StageNode::open(StageId::Camera, &cli.stage)?;
    let state_rx = open::<StateSample>(node.node(), node.run())?.receiver()?;
    let mut output = match camera.frame_size() {
        None => Output::Edges(open::<EdgesSample>(node.node(), node.run())?.sender()?),
        Some((width, height)) => {
            let len = width as usize * height as usize;
            let readout = match R::settings(s).readout {
                robots::readout::Readout::Windows => Some(Box::new(Readout {
                    rx: open::<WindowsSample>(node.node(), node.run())?.receiver()?,
                    wire: WireWindows::whole(),
                    windows: Windows::full(),
                    spans: RowSpans::full(width, height),
                })),
                robots::readout::Readout::Full => None,
            };
            Output::Frames { tx: open_frames(node.node(), node.run())?.sender(len)?, width, height, len, readout }
        }
    };
    let min_period_ns = period_ns::<R>(s);
    // a camera with a frame rate takes its frames on a fixed grid of that period
    let frame_period_ns = R::settings(s).frame_rate_hz.map(|f| ((1e9 / f).round() as u64).max(min_period_ns));
    let mut frame_due_ns = 0u64;
    let waitset = waitset()?;
    let new_state = waitset
        .attach_notification(state_rx.listener())
        .map_err(|e| StageError::waitset("attach the state listener")(&e))?;
    let beat = waitset
        .attach_interval(node.heartbeat_period())
        .map_err(|e| StageError::waitset("attach the heartbeat")(&e))?;
    eprintln!("{NAME}: ready (run {}, pid {}, {})", cli.stage.run, std::process::id(), camera.describe());

    let (mut last_state_seq, mut last_start_ns, mut last_end_ns) = (None::<u64>, 0u64, 0u64);
    let mut sequence = cli.stage.first_sequence;
    // a state stamped this long before the last measurement ended still counts
    // as fresh (its stamp precedes its publication by the plant's own work)
    let stale_slack_ns = min_period_ns / 10;
    loop {
        let mut woken = false;
        let flow = wait(&waitset, MAX_SLEEP, |id| woken |= id.has_event_from(&new_state) || id.has_event_from(&beat))?;
        if flow == Flow::Stop {
            return Ok(());
        }
        node.beat_if_due(now_ns())?;
        if !woken {
            continue;
        }
        let Some(sample) = state_rx.take_newest()? else { continue };
        let wire = *sample.payload();
        drop(sample);
        let state = match R::decode_state(&wire) {
            Ok(state) if last_state_seq.is_none_or(|l| wire.sequence > l) => state,
            Ok(_) => continue, // the same state again (history): nothing new to see
            Err(_) => {
                node.rejected();
                continue;
            }
        };
        last_state_seq = Some(wire.sequence);
        let stamp_ns = R::state_stamp_ns(&state);
        if stamp_ns + stale_slack_ns < last_end_ns {
            continue; // came in while the last frame was made: wait for the next one
        }
        let start = now_ns();
        if stamp_ns > start {
            node.rejected(); // stamped in the future
            continue;
        }
        match frame_period_ns {
            // the first state at or after the frame's time; a frame that came
            // late moves the grid rather than crowding the next one
            Some(p) => {
                if start < frame_due_ns {
                    continue;
                }
                frame_due_ns = if start - frame_due_ns < p { frame_due_ns + p } else { start + p };
            }
            // At most one measurement per period; a quarter period of slack, so
            // a state that arrives a little early through tick jitter still counts.
            None if start < last_start_ns + min_period_ns * 3 / 4 => continue,
            None => {}
        }
        last_start_ns = start;
        if let Output::Frames { readout: Some(r), width, height, .. } = &mut output {
            r.update::<R>(&mut node, *width, *height)?;
        }
        match measure::<R>(&mut camera, &output, &state, sequence, start) {
            Ok(()) => {
                sequence += 1;
                last_end_ns = now_ns();
                node.worked(last_end_ns.saturating_sub(start));
            }
            // The state cannot be drawn or its edges not computed: no frame this time.
            Err(MeasureError::Camera(CameraError::Robot(_) | CameraError::Leg { .. })) => node.rejected(),
            Err(MeasureError::Camera(e)) => return Err(StageError::Stage { what: "camera", message: e.to_string() }),
            Err(MeasureError::Port(e)) => return Err(e.into()),
        }
    }
}

enum MeasureError {
    Camera(CameraError),
    Port(messages::PortError),
}

impl From<messages::PortError> for MeasureError {
    fn from(e: messages::PortError) -> Self {
        Self::Port(e)
    }
}

fn measure<R: Robot>(
    camera: &mut R::Camera,
    output: &Output,
    state: &robots::State<R>,
    sequence: u64,
    start: u64,
) -> Result<(), MeasureError> {
    match output {
        Output::Edges(tx) => {
            let edges = camera.observe(state).map_err(MeasureError::Camera)?;
            tx.send(R::encode_edges(&edges, sequence, start, now_ns()))?;
        }
        Output::Frames { tx, width, height, len, readout } => {
            let loan_err = |source| messages::PortError::Loan { topic: "frame", source };
            let loan = tx.publisher().loan_slice_uninit(*len).map_err(loan_err)?;
            // initialised with the background, which the renderer then need not write
            let background = camera.background_grey();
            let mut frame = loan.write_from_fn(|_| background);
            let (windows, pixels_held) = match readout {
                Some(r) if !r.spans.is_full() => {
                    camera.capture_windows(state, &r.spans, frame.payload_mut()).map_err(MeasureError::Camera)?;
                    (r.wire, r.spans.pixels() as u32)
                }
                _ => {
                    camera.capture_over_background(state, frame.payload_mut()).map_err(MeasureError::Camera)?;
                    (WireWindows::whole(), *len as u32)
                }
            };
            let timing = camera.last_timing();
            let end = now_ns();
            // the renderer's submission on the run's clock (both are CLOCK_MONOTONIC;
            // `Instant` is opaque, so measured back from now)
            let shade_start_ns = timing
                .and_then(|t| t.submitted)
                .map_or(0, |at| end.saturating_sub(at.elapsed().as_nanos() as u64).clamp(start, end));
            *frame.user_header_mut() = FrameHeader {
                sequence,
                state_stamp_ns: R::state_stamp_ns(state),
                render_start_ns: start,
                render_end_ns: end,
                width: *width,
                height: *height,
                shade_start_ns,
                samples_shaded: timing.map_or(0, |t| t.samples),
                pixels_listed: timing.map_or(0, |t| t.listed.min(u64::from(u32::MAX)) as u32),
                pixels_held,
                windows,
            };
            frame.send().map_err(|source| messages::PortError::Send { topic: "frame", source })?;
            tx.notify()?;
        }
    }
    Ok(())
}
