//! Starting, watching and stopping the four stage processes: where their
//! binaries are, their command lines (the run's effective scenario file and
//! its name), their CPU placement (through
//! `taskset`), their logs, their exit, and a shutdown that always ends with
//! every child reaped (SIGTERM, wait, SIGKILL). Dropping a [`ProcessSet`]
//! kills and reaps whatever is still running, so no error path leaves a
//! stage behind.
//!
//! Knows process handling only: nothing of samples or iceoryx2.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use processes::os::{condition, send_signal, Condition, Kill};

use super::{Placement, RealtimeError, StageName};

/// Environment variable that names the directory of the stage binaries.
pub const BIN_DIR_ENV: &str = "LEGSERVO_BIN_DIR";

/// The binary of each stage, in [`STAGES`](super::STAGES) order.
pub const BINARIES: [&str; 4] = ["legservo-plant", "legservo-camera", "legservo-estimator", "legservo-controller"];

/// Where the stage binaries are: `dir` if given, else `$LEGSERVO_BIN_DIR`,
/// else the directory of the current executable, or its parent when that is
/// cargo's `deps/` or `examples/` (tests and examples live there, the stage
/// binaries one up).
pub fn find_binaries(dir: Option<&Path>) -> Result<[PathBuf; 4], RealtimeError> {
    let dir = match dir.map(Path::to_path_buf).or_else(|| std::env::var_os(BIN_DIR_ENV).map(PathBuf::from)) {
        Some(d) => d,
        None => {
            let exe = std::env::current_exe().map_err(|source| RealtimeError::CurrentExe { source })?;
            let here = exe.parent().map(Path::to_path_buf).unwrap_or_default();
            match here.file_name() {
                Some(n) if n == "deps" || n == "examples" => here.parent().map(Path::to_path_buf).unwrap_or(here),
                _ => here,
            }
        }
    };
    let mut out: [PathBuf; 4] = Default::default();
    for (slot, name) in out.iter_mut().zip(BINARIES) {
        let path = dir.join(name);
        if !path.is_file() {
            return Err(RealtimeError::MissingBinary { binary: name, dir: dir.clone() });
        }
        *slot = path;
    }
    Ok(out)
}

/// The command-line arguments every stage gets: the run's effective
/// scenario file (which names the robot) and the run's name.
pub fn stage_args(scenario_path: &Path, run: &str) -> Vec<String> {
    vec!["--scenario".into(), scenario_path.display().to_string(), "--run".into(), run.into()]
}

/// How one stage process is scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Scheduling {
    pub cpu: Option<u32>,
    /// SCHED_FIFO priority (needs CAP_SYS_NICE or an rtprio limit).
    pub fifo: Option<u8>,
    /// SCHED_IDLE (any user may); not with `fifo`.
    pub idle: bool,
    pub nice: i32,
}

/// One running stage.
struct Stage {
    name: StageName,
    child: Child,
    exit: Option<ExitStatus>,
}

/// The run's stage processes.
#[derive(Default)]
pub struct ProcessSet {
    stages: Vec<Stage>,
}

impl ProcessSet {
    /// Starts `binary` for `name` with `args`, stdout and stderr into `log`,
    /// placed by `how`: on a CPU (`taskset -c`), under SCHED_FIFO (`chrt
    /// -f`) or SCHED_IDLE (`chrt -i 0`), niced (`nice -n`). Each wrapper execs the next, so the child's
    /// pid is the stage's.
    pub fn spawn(
        &mut self,
        name: StageName,
        binary: &Path,
        args: &[String],
        how: Scheduling,
        log: &Path,
    ) -> Result<u32, RealtimeError> {
        let Scheduling { cpu, fifo, idle, nice } = how;
        let io = |source| RealtimeError::Spawn { stage: name.as_str(), source };
        // a restarted stage's log goes on after its predecessor's
        let restart = self.stages.iter().any(|s| s.name == name);
        let out = std::fs::OpenOptions::new().create(true).write(true).append(restart).truncate(!restart).open(log);
        let out = out.map_err(io)?;
        let err = out.try_clone().map_err(io)?;
        let mut argv: Vec<std::ffi::OsString> = Vec::new();
        if let Some(cpu) = cpu {
            argv.extend(["taskset".into(), "-c".into(), cpu.to_string().into()]);
        }
        if let Some(priority) = fifo {
            argv.extend(["chrt".into(), "-f".into(), priority.to_string().into()]);
        } else if idle {
            argv.extend(["chrt".into(), "-i".into(), "0".into()]);
        }
        if nice != 0 {
            argv.extend(["nice".into(), "-n".into(), nice.to_string().into()]);
        }
        argv.push(binary.as_os_str().to_owned());
        let mut command = Command::new(&argv[0]);
        command.args(&argv[1..]);
        let child = command.args(args).stdin(Stdio::null()).stdout(out).stderr(err).spawn().map_err(io)?;
        let pid = child.id();
        match self.stages.iter_mut().find(|s| s.name == name) {
            // the one replaced has been reaped (see `kill`)
            Some(s) => *s = Stage { name, child, exit: None },
            None => self.stages.push(Stage { name, child, exit: None }),
        }
        Ok(pid)
    }

    /// The pid of `name`'s current process.
    pub fn pid(&self, name: StageName) -> Option<u32> {
        self.stages.iter().find(|s| s.name == name).map(|s| s.child.id())
    }

    /// The first stage not yet reaped whose process is stopped (SIGSTOP)
    /// or exiting (killed, its teardown under way), read from `/proc`.
    pub fn unwell(&self) -> Option<(StageName, Condition)> {
        self.stages.iter().filter(|s| s.exit.is_none()).find_map(|s| match condition(s.child.id()) {
            Some(c @ (Condition::Stopped | Condition::Exiting)) => Some((s.name, c)),
            _ => None,
        })
    }

    /// SIGKILL to `name`'s process (stopped or not) and its reaping; a
    /// process that has already exited is only reaped.
    pub fn kill(&mut self, name: StageName) {
        if let Some(s) = self.stages.iter_mut().find(|s| s.name == name) {
            if s.exit.is_none() {
                let _ = s.child.kill();
                s.exit = s.child.wait().ok();
            }
        }
    }

    /// The first stage that has exited since the last call, with its status.
    pub fn exited(&mut self) -> Option<(StageName, ExitStatus)> {
        for s in &mut self.stages {
            if s.exit.is_none() {
                if let Ok(Some(status)) = s.child.try_wait() {
                    s.exit = Some(status);
                    return Some((s.name, status));
                }
            }
        }
        None
    }

    /// SIGTERM to every running stage (the plant first: it stops moving), a
    /// wait of at most `timeout` for all to exit, SIGKILL for the rest; all
    /// reaped. Returns the stages that had to be killed.
    pub fn shutdown(&mut self, timeout: Duration) -> Vec<StageName> {
        let mut order: Vec<usize> = (0..self.stages.len()).collect();
        order.sort_by_key(|&i| usize::from(self.stages[i].name != StageName::Plant));
        for i in order {
            let s = &mut self.stages[i];
            if s.exit.is_none() && matches!(s.child.try_wait(), Ok(None)) {
                // A failure means it is already gone; the wait below reaps it.
                let _ = send_signal(s.child.id(), Kill::Terminate);
            }
        }
        let start = Instant::now();
        loop {
            let running =
                self.stages.iter_mut().filter(|s| s.exit.is_none()).fold(0, |n, s| match s.child.try_wait() {
                    Ok(Some(status)) => {
                        s.exit = Some(status);
                        n
                    }
                    _ => n + 1,
                });
            if running == 0 || start.elapsed() >= timeout {
                break;
            }
            // Waiting for processes to exit: a short sleep, not a hot loop.
            std::thread::sleep(Duration::from_millis(5));
        }
        self.kill_rest()
    }

    fn kill_rest(&mut self) -> Vec<StageName> {
        let mut killed = Vec::new();
        for s in &mut self.stages {
            if s.exit.is_none() {
                let _ = s.child.kill();
                s.exit = s.child.wait().ok();
                killed.push(s.name);
            }
        }
        killed
    }
}

impl Drop for ProcessSet {
    fn drop(&mut self) {
        self.kill_rest();
    }
}

/// The CPU of each stage under `placement`, in [`STAGES`](super::STAGES) order.
pub fn cpus(placement: &Placement) -> [Option<u32>; 4] {
    match placement {
        Placement::Free => [None; 4],
        Placement::SameCpu(cpu) => [Some(*cpu); 4],
        Placement::PerStage(cpus) => cpus.map(Some),
    }
}

/// A stage's log file in `out`.
pub fn log_path(out: &Path, name: StageName) -> PathBuf {
    out.join(format!("{}.log", name.as_str()))
}
