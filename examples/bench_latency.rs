//! Runs `legservo::realtime::bench_latency_with` on the default five-bar
//! scene with placements `supervisor bench latency` does not offer (per
//! stage): prints the table, writes `DIR/latency.json`.
//!
//! ```sh
//! cargo build --release --workspace
//! cargo run --release --example bench_latency -- [SECONDS] [DIR] [free|same:N|per:P,C,E,K] [ideal|thesis-rounding|rendered]
//! ```
//!
//! `LEGSERVO_FIFO=N` runs plant and controller under SCHED_FIFO priority N.

use std::path::PathBuf;

use legservo::realtime::{bench_latency_with, BenchOptions, Placement};
use robots::fivebar::Fivebar;
use robots::Robot;
use scenario::Noise;

fn placement(arg: &str) -> Option<Placement> {
    let cpus = |s: &str| s.split(',').map(|c| c.trim().parse::<u32>().ok()).collect::<Option<Vec<u32>>>();
    match arg.split_once(':') {
        None if arg == "free" => Some(Placement::Free),
        Some(("same", n)) => n.parse().ok().map(Placement::SameCpu),
        Some(("per", list)) => cpus(list).and_then(|v| <[u32; 4]>::try_from(v).ok()).map(Placement::PerStage),
        _ => None,
    }
}

fn main() -> std::process::ExitCode {
    // before any thread: the renderer's Mesa reads it
    camera::set_mesa_runtime_dir();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seconds = args.first().and_then(|s| s.parse::<f64>().ok()).unwrap_or(5.0);
    let out = PathBuf::from(args.get(1).map_or("out/bench", String::as_str));
    let mut options = BenchOptions::default();
    if let Some(p) = args.get(2) {
        match placement(p) {
            Some(p) => options.placement = p,
            None => {
                eprintln!("placement must be free, same:N or per:P,C,E,K; got {p}");
                return std::process::ExitCode::from(2);
            }
        }
    }
    options.noise = match args.get(3).map(String::as_str) {
        None => None,
        Some("ideal") => Some(Noise::Ideal),
        Some("thesis-rounding") => Some(Noise::ThesisRounding),
        Some("rendered") => Some(Noise::Rendered),
        Some(other) => {
            eprintln!("noise must be ideal, thesis-rounding or rendered; got {other}");
            return std::process::ExitCode::from(2);
        }
    };
    options.realtime.fifo_priority = std::env::var("LEGSERVO_FIFO").ok().and_then(|v| v.parse().ok());
    let scene = match Fivebar::parse(Fivebar::DEFAULT_SCENARIO, std::path::Path::new(&Fivebar::default_scenario_path()))
    {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    match bench_latency_with::<Fivebar>(scene, seconds, &out, &options, |status| eprint!("\r  {status}   ")) {
        Ok(report) => {
            eprintln!();
            println!("{report}");
            println!("wrote {}/latency.json", out.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("\nerror: {e}");
            std::process::ExitCode::from(e.exit_code())
        }
    }
}
