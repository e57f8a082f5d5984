//! Raw iceoryx2 ping-pong latency of the loop's payloads (64-byte command,
//! 1280×1024 image), woken by WaitSet, in two processes (default) or two
//! threads. Prints round-trip percentiles and where each end may run.
//!
//! CPU placement matters (a cross-CPU wake-up costs tens of µs in a VM):
//! `--pong-cpu N` starts the ponger under `taskset -c N`; pin the pinger by
//! starting this binary under `taskset -c M`.

use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand, ValueEnum};
use messages::histogram::Histogram;
use messages::pingpong::{copy_baseline_us, ping, ping_pong_threads, PingConfig, PingPongPayload, Ponger};
use messages::{Run, RunName};

/// The ponger's first line on stderr once its services are open.
const PONGER_READY: &str = "ponger ready";

#[derive(Parser)]
#[command(about = "iceoryx2 one-hop ping-pong latency with the loop's payload sizes")]
struct Cli {
    #[command(subcommand)]
    role: Option<Role>,
    #[arg(long, value_enum, default_value = "both")]
    payload: PayloadArg,
    /// Recorded round trips per payload.
    #[arg(long, default_value_t = 10_000)]
    rounds: usize,
    /// Unrecorded round trips first.
    #[arg(long, default_value_t = 200)]
    warmup: usize,
    #[arg(long, value_enum, default_value = "processes")]
    mode: Mode,
    /// Run the ponger process under `taskset -c N`.
    #[arg(long)]
    pong_cpu: Option<u32>,
}

#[derive(Subcommand)]
enum Role {
    /// Internal: the ponger process.
    Pong {
        #[arg(long)]
        run: String,
        #[arg(long, value_enum)]
        payload: PayloadArg,
    },
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PayloadArg {
    Command,
    Image,
    Both,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Mode {
    Processes,
    Threads,
}

fn payloads(arg: PayloadArg) -> Vec<(PayloadArg, PingPongPayload)> {
    let command = (PayloadArg::Command, PingPongPayload::Command);
    let image = (PayloadArg::Image, PingPongPayload::IMAGE_1280X1024);
    match arg {
        PayloadArg::Command => vec![command],
        PayloadArg::Image => vec![image],
        PayloadArg::Both => vec![command, image],
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.role {
        Some(Role::Pong { run, payload }) => run_pong(run, *payload),
        None => run_ping(&cli),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pingpong: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run_pong(run: &str, payload: PayloadArg) -> Result<(), String> {
    let run = Run::new(RunName::new(run).map_err(|e| e.to_string())?).map_err(|e| e.to_string())?;
    let (_, payload) = payloads(payload)[0];
    let ponger = Ponger::open(&run, payload).map_err(|e| e.to_string())?;
    eprintln!("{PONGER_READY} on CPUs {}", allowed_cpus("self"));
    ponger.run(Duration::from_secs(15)).map(drop).map_err(|e| e.to_string())
}

fn run_ping(cli: &Cli) -> Result<(), String> {
    println!("pinger may run on CPUs {}", allowed_cpus("self"));
    for (arg, payload) in payloads(cli.payload) {
        let run = Run::new(RunName::unique("pp").map_err(|e| e.to_string())?).map_err(|e| e.to_string())?;
        let config = PingConfig { warmup: cli.warmup, ..PingConfig::new(payload, cli.rounds) };
        let outcome = match cli.mode {
            Mode::Threads => ping_pong_threads(&run, &config).map_err(|e| e.to_string()),
            Mode::Processes => ping_process(&run, &config, arg, cli.pong_cpu),
        };
        let teardown = run.teardown();
        let report = outcome?;
        teardown.map_err(|e| e.to_string())?;
        let mode = if cli.mode == Mode::Threads { "threads" } else { "processes" };
        print_line(&format!("{} B, {mode}, round trip", report.payload_bytes), &report.histogram());
        if let PingPongPayload::Image { .. } = payload {
            let mut baseline = Histogram::new();
            for us in copy_baseline_us(payload.bytes(), cli.rounds.min(2_000)) {
                baseline.record_ns((us * 1e3) as u64);
            }
            print_line(&format!("{} B memset + memcpy alone", payload.bytes()), &baseline);
        }
    }
    Ok(())
}

fn ping_process(
    run: &Run,
    config: &PingConfig,
    payload: PayloadArg,
    cpu: Option<u32>,
) -> Result<messages::PingPongReport, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    let payload = match payload {
        PayloadArg::Image => "image",
        _ => "command",
    };
    let args = ["pong", "--run", run.name().as_str(), "--payload", payload];
    let mut command = match cpu {
        Some(cpu) => {
            let mut c = Command::new("taskset");
            c.arg("-c").arg(cpu.to_string()).arg(&exe);
            c
        }
        None => Command::new(&exe),
    };
    let mut child =
        command.args(args).stdout(Stdio::null()).spawn().map_err(|e| format!("cannot start the ponger: {e}"))?;
    let report = ping(run, config).map_err(|e| e.to_string());
    let exit = wait_child(&mut child, Duration::from_secs(5));
    let report = report?;
    exit?;
    Ok(report)
}

/// Waits for `child` at most `timeout`, then kills it.
fn wait_child(child: &mut Child, timeout: Duration) -> Result<(), String> {
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(status)) if status.success() => return Ok(()),
            Ok(Some(status)) => return Err(format!("the ponger exited with {status}")),
            Ok(None) if start.elapsed() < timeout => std::thread::sleep(Duration::from_millis(10)),
            Ok(None) => {
                // A leftover ponger is ours: kill exactly it.
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("the ponger did not stop within {} s", timeout.as_secs()));
            }
            Err(e) => return Err(format!("cannot wait for the ponger: {e}")),
        }
    }
}

fn allowed_cpus(pid: &str) -> String {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| s.lines().find_map(|l| l.strip_prefix("Cpus_allowed_list:").map(|v| v.trim().to_owned())))
        .unwrap_or_else(|| "?".into())
}

fn print_line(what: &str, h: &Histogram) {
    match h.percentiles() {
        Some(p) => println!("{what}: {p}"),
        None => println!("{what}: no samples"),
    }
}
