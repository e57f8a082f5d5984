//! `legservo-estimator`: the estimator as a process. Woken by each frame
//! (`rendered`: it runs the edge detector on the image in shared memory,
//! in place) or each set of exact edges (`ideal`, `thesis-rounding`), it
//! publishes the leg lines with their fit quality and the stamps of its
//! work. A frame whose header does not match its payload or the calibrated
//! camera's size, or whose sequence does not advance, is counted and dropped.
//! `--resume FILE` starts its tracking from an estimate it published (a restart).

use std::process::ExitCode;

use clap::Parser;
use estimator::{EstimatorStage, GreyImage};
use kinematics::{RowSpans, Windows};
use messages::services::{open, open_frames, Receiver};
use messages::{EdgesSample, FrameHeader, LinesSample, StageId, WindowsSample};
use processes::os::now_ns;
use processes::stage::{exit_with, wait, waitset, Flow, StageArgs, StageError, StageMain, StageNode, MAX_SLEEP};
use robots::Robot;

const NAME: &str = "legservo-estimator";

#[derive(Parser)]
#[command(name = NAME, about = "legservo estimator process: leg lines from each frame or edge set")]
struct Cli {
    #[command(flatten)]
    stage: StageArgs,
    /// Take up tracking from the estimate in this file (the bytes of a
    /// `LinesSample` this robot's estimator published): how the supervisor
    /// restarts a dead estimator where the legs are.
    #[arg(long)]
    resume: Option<std::path::PathBuf>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    exit_with(NAME, cli.stage.run(&cli))
}

impl StageMain for Cli {
    fn run<R: Robot>(&self, s: R::Scenario) -> Result<(), StageError> {
        run::<R>(self, &s)
    }
}

enum Input {
    Frames(Receiver<[u8], FrameHeader>),
    Edges(Receiver<EdgesSample>),
}

impl Input {
    fn listener(&self) -> &iceoryx2::port::listener::Listener<messages::Ipc> {
        match self {
            Self::Frames(rx) => rx.listener(),
            Self::Edges(rx) => rx.listener(),
        }
    }
}

/// What one input gave: the lines and when the estimate started, or why nothing.
// A stack value per input: boxing the lines would allocate per frame.
#[allow(clippy::large_enum_variant)]
enum Outcome<L> {
    Lines { lines: L, start_ns: u64 },
    Nothing,
    Rejected,
}

struct Estimating<R: Robot> {
    estimator: R::Estimator,
    width: u32,
    height: u32,
    last_sequence: Option<u64>,
    /// `readout = "windows"`: where the estimator asks for the next
    /// frame's windows; the windows a frame holds, and their pixels.
    windows_tx: Option<messages::Sender<WindowsSample>>,
    windows: Windows,
    spans: RowSpans,
}

impl<R: Robot> Estimating<R> {
    fn is_new(&mut self, sequence: u64) -> bool {
        let new = self.last_sequence.is_none_or(|l| sequence > l);
        if new {
            self.last_sequence = Some(sequence);
        }
        new
    }

    fn next(&mut self, input: &Input) -> Result<Outcome<robots::Lines<R>>, StageError> {
        match input {
            Input::Frames(rx) => {
                let Some(sample) = rx.take_newest()? else { return Ok(Outcome::Nothing) };
                let Ok(info) = sample.user_header().check(sample.payload().len()) else {
                    return Ok(Outcome::Rejected);
                };
                if (info.width, info.height) != (self.width, self.height) || !self.is_new(info.sequence) {
                    return Ok(Outcome::Rejected);
                }
                let start_ns = now_ns();
                // the pixels the frame holds: a read outside them is refused
                if info.windows.decode_into(&mut self.windows).is_err() {
                    return Ok(Outcome::Rejected);
                }
                self.spans.build(&self.windows, info.width, info.height);
                let Some(image) =
                    GreyImage::new(sample.payload(), info.width, info.height).and_then(|i| i.windowed(&self.spans))
                else {
                    return Ok(Outcome::Rejected);
                };
                let lines = self.estimator.update_from_image(&image, info.state_stamp_ns);
                drop(sample);
                if let Some(tx) = &self.windows_tx {
                    self.windows.clear();
                    self.estimator.next_windows(&mut self.windows);
                    tx.send(WindowsSample::new(R::ID, info.sequence, &self.windows))?;
                }
                Ok(Outcome::Lines { lines, start_ns })
            }
            Input::Edges(rx) => {
                let Some(sample) = rx.take_newest()? else { return Ok(Outcome::Nothing) };
                let wire = *sample.payload();
                drop(sample);
                let Ok(obs) = R::decode_edges(&wire) else { return Ok(Outcome::Rejected) };
                if !self.is_new(wire.sequence) {
                    return Ok(Outcome::Rejected);
                }
                let start_ns = now_ns();
                Ok(Outcome::Lines { lines: self.estimator.update(&obs), start_ns })
            }
        }
    }
}

fn run<R: Robot>(cli: &Cli, s: &R::Scenario) -> Result<(), StageError> {
    let settings = R::settings(s);
    let (k, noise) = (settings.intrinsics, settings.noise);
    let mut work = Estimating::<R> {
        estimator: R::estimator(s)?,
        width: k.width_px,
        height: k.height_px,
        last_sequence: None,
        windows_tx: None,
        windows: Windows::full(),
        spans: RowSpans::full(k.width_px, k.height_px),
    };
    if let Some(path) = &cli.resume {
        let bad = |message: String| StageError::Stage { what: "the estimate to resume from", message };
        let bytes = std::fs::read(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        let wire = messages::from_bytes::<LinesSample>(&bytes).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        let lines = R::decode_lines(&wire).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        work.estimator.resume(&lines);
    }
    let mut node = StageNode::open(StageId::Estimator, &cli.stage)?;
    let input = match noise {
        kinematics::NoiseModel::Rendered => Input::Frames(open_frames(node.node(), node.run())?.receiver()?),
        _ => Input::Edges(open::<EdgesSample>(node.node(), node.run())?.receiver()?),
    };
    if noise == kinematics::NoiseModel::Rendered && settings.readout == robots::readout::Readout::Windows {
        work.windows_tx = Some(open::<WindowsSample>(node.node(), node.run())?.sender()?);
    }
    let lines_tx = open::<LinesSample>(node.node(), node.run())?.sender()?;
    let waitset = waitset()?;
    let new_input = waitset
        .attach_notification(input.listener())
        .map_err(|e| StageError::waitset("attach the input listener")(&e))?;
    let beat = waitset
        .attach_interval(node.heartbeat_period())
        .map_err(|e| StageError::waitset("attach the heartbeat")(&e))?;
    eprintln!("{NAME}: ready (run {}, pid {})", cli.stage.run, std::process::id());

    let mut sequence = cli.stage.first_sequence;
    loop {
        let mut woken = false;
        let flow = wait(&waitset, MAX_SLEEP, |id| woken |= id.has_event_from(&new_input) || id.has_event_from(&beat))?;
        if flow == Flow::Stop {
            return Ok(());
        }
        node.beat_if_due(now_ns())?;
        if !woken {
            continue;
        }
        match work.next(&input)? {
            Outcome::Lines { lines, start_ns } => {
                let end_ns = now_ns();
                lines_tx.send(R::encode_lines(&lines, sequence, start_ns, end_ns))?;
                sequence += 1;
                node.worked(end_ns.saturating_sub(start_ns));
            }
            Outcome::Nothing => (),
            Outcome::Rejected => node.rejected(),
        }
    }
}
