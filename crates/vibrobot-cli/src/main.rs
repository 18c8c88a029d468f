//! `vibrobot`: simulate vibration-driven vibro-impact robots from the command line.
//!
//! The binary only parses, calls the core library, and formats. Exit codes: 0 success, 1 a run
//! that could not finish (Zeno behaviour, step-size underflow), 2 bad input, 130 a sweep
//! interrupted by a signal (its finished points kept for `--resume`).

mod control_cmd;
mod count;
mod optimize_cmd;
mod output;
mod plot;
mod reproduce;
mod scenario;
mod schedule;
mod signals;
mod sweep_cmd;
mod table;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use vibrobot_core::integrate::{EventDriven, MoreauJean};
use vibrobot_core::model::two_mass::TwoMass;
use vibrobot_core::params::PARAMS;
use vibrobot_core::record::{default_spacing, Recorder};
use vibrobot_core::{simulate_with_stats, Method, ParamError, RunOptions, SimError};

#[derive(Parser)]
#[command(
    name = "vibrobot",
    version,
    about = "Simulate vibration-driven vibro-impact mobile robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one run of the two-mass robot and report its measurements.
    Simulate(SimulateArgs),
    /// List the parameters: key, meaning, default, unit.
    Params,
    /// Simulate every point of a grid over any parameters, in parallel, into CSV or Parquet.
    Sweep(sweep_cmd::SweepArgs),
    /// Join the part files of a sharded sweep into the file a single run writes.
    Merge(sweep_cmd::MergeArgs),
    /// Run the paper's cases and write a report of its values beside ours.
    Reproduce(reproduce::ReproduceArgs),
    /// Search a box of parameters for the best design under constraints.
    Optimize(optimize_cmd::OptimizeArgs),
    /// Find the drive (F, omega) that moves the robot at a target speed.
    Control(control_cmd::ControlArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    /// Event-driven, every mode switch located; closed-form segments where the modes are
    /// linear, adaptive DOP853 elsewhere (reference).
    Event,
    /// Event-driven with adaptive DOP853 segments only (cross-check of the closed form).
    Adaptive,
    /// Moreau–Jean time-stepping with a fixed step (cross-check).
    Timestep,
}

#[derive(clap::Args)]
struct SimulateArgs {
    /// Scenario file (TOML, keys as listed by `vibrobot params`).
    scenario: Option<PathBuf>,
    /// Override a parameter: KEY=VALUE (repeatable; wins over the scenario file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Simulated time, s (same as --set t_end=S).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    t_end: Option<f64>,
    /// Integration method.
    #[arg(long, value_enum, default_value = "event")]
    method: MethodArg,
    /// Step size of --method timestep, s [default: 1e-5].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    dt: Option<f64>,
    /// Relative tolerance of adaptive segments (--method adaptive, and event where a mode has
    /// no closed form) [default: 1e-10].
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    rtol: Option<f64>,
    /// Most integration steps before the run is abandoned (exit code 1) [default: 1e8].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = crate::count::count::<u64>)]
    max_steps: Option<u64>,
    /// Whole excitation periods at the end of the run for the steady speed [default: last half].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = crate::count::count::<u32>)]
    steady_periods: Option<u32>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
    /// Also write trajectory.csv and plots (PNG and SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Drive the robot with a schedule of F and omega over time (TOML: [[stage]] tables with
    /// until, F, omega, ramp); with --out also draws schedule.png.
    #[arg(long, value_name = "SCHEDULE.toml")]
    schedule: Option<PathBuf>,
}

/// Refuses an `--out` folder that is an existing file, before any work (the folder itself
/// is made when the results are written). `what` says what the folder is for.
fn check_out_dir(dir: Option<&std::path::Path>, what: &str) -> Result<(), Failure> {
    match dir {
        Some(d) if d.exists() && !d.is_dir() => Err(Failure::Input(anyhow::anyhow!(
            "`--out {}`: a file of that name exists; --out names a folder for {what}",
            d.display()
        ))),
        _ => Ok(()),
    }
}

/// A failure, classified for the exit code.
enum Failure {
    /// Bad input: exit 2.
    Input(anyhow::Error),
    /// The run or the output failed: exit 1.
    Run(anyhow::Error),
    /// Stopped by a signal, work kept: exit 130.
    Interrupted(anyhow::Error),
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Param(p) => Failure::Input(p.into()),
            other => Failure::Run(other.into()),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate(args),
        Command::Params => {
            print_params();
            Ok(())
        }
        Command::Sweep(args) => sweep_cmd::sweep(args),
        Command::Merge(args) => sweep_cmd::merge(args),
        Command::Reproduce(args) => reproduce::reproduce(args),
        Command::Optimize(args) => optimize_cmd::optimize(args),
        Command::Control(args) => control_cmd::control(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(e)) => {
            eprintln!("error: {}", cause_chain(&e));
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("error: {}", cause_chain(&e));
            ExitCode::from(1)
        }
        Err(Failure::Interrupted(e)) => {
            eprintln!("{}", cause_chain(&e));
            ExitCode::from(130)
        }
    }
}

/// The error and its causes, each cause once: the library errors already name their source in
/// their own message, so a cause whose text is already there is not repeated.
fn cause_chain(e: &anyhow::Error) -> String {
    let mut message = e.to_string();
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
    }
    message
}

fn print_params() {
    println!("{:<8} {:<58} {:>9}  unit", "key", "meaning", "default");
    for s in PARAMS {
        println!(
            "{:<8} {:<58} {:>9}  {}",
            s.key, s.meaning, s.default, s.unit
        );
    }
}

fn bad_option(name: &'static str, value: f64, expected: &str) -> Failure {
    Failure::Input(
        ParamError::BadOption {
            name,
            value,
            expected: expected.to_string(),
        }
        .into(),
    )
}

fn simulate(args: SimulateArgs) -> Result<(), Failure> {
    let sets = scenario::overrides(&args.set, args.t_end);
    let params = scenario::assemble(args.scenario.as_deref(), &sets)
        .map_err(|e| Failure::Input(e.into()))?;
    let method = match args.method {
        MethodArg::Event | MethodArg::Adaptive => {
            if let Some(dt) = args.dt {
                return Err(bad_option(
                    "dt",
                    dt,
                    "no --dt with --method event (it sets the step of --method timestep)",
                ));
            }
            let defaults = EventDriven::default();
            Method::EventDriven(EventDriven {
                rtol: args.rtol.unwrap_or(defaults.rtol),
                closed_form: matches!(args.method, MethodArg::Event),
                max_steps: args.max_steps.unwrap_or(defaults.max_steps),
                ..defaults
            })
        }
        MethodArg::Timestep => {
            if let Some(r) = args.rtol {
                return Err(bad_option(
                    "rtol",
                    r,
                    "no --rtol with --method timestep (use --dt)",
                ));
            }
            if let Some(n) = args.max_steps {
                return Err(bad_option(
                    "max-steps",
                    n as f64,
                    "no --max-steps with --method timestep (the step count is t_end/dt)",
                ));
            }
            Method::TimeStep(MoreauJean {
                dt: args.dt.unwrap_or(1e-5),
            })
        }
    };
    let options = RunOptions {
        method,
        steady_periods: args.steady_periods,
    };
    check_out_dir(args.out.as_deref(), "the trajectory and plots")?;
    let method_name = match args.method {
        MethodArg::Event => "event",
        MethodArg::Adaptive => "adaptive",
        MethodArg::Timestep => "timestep",
    };
    if let Some(file) = &args.schedule {
        let out = args.out.as_deref();
        return schedule::simulate(file, &params, &options, method_name, args.json, out);
    }
    let (summary, stats) = if let Some(dir) = &args.out {
        // Dense enough to draw: 200 samples per excitation period, at least 2000 in all.
        let spacing = default_spacing(params.period(), params.t_end);
        let mut recorder = Recorder::new(spacing);
        let result = simulate_with_stats(&params, &options, &mut recorder)?;
        let files = output::write_trajectory(dir, &TwoMass::new(&params), &recorder.rows)
            .context("writing the trajectory")
            .map_err(Failure::Run)?;
        for f in files {
            eprintln!("wrote {f}");
        }
        result
    } else {
        simulate_with_stats(&params, &options, &mut ())?
    };
    print!(
        "{}",
        output::report(&summary, &stats, method_name, args.json)
    );
    Ok(())
}
