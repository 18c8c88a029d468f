//! `vibrobot`: simulate vibration-driven vibro-impact robots from the command line.
//!
//! The binary only parses, calls the core library, and formats. Exit codes: 0 success, 1 a run
//! that could not finish (Zeno behaviour, step-size underflow) or an orbit not found, 2 bad
//! input, 130 a sweep interrupted by a signal (its finished points kept for `--resume`; an
//! orbit diagram or basin map writes the runs it finished).

mod control_cmd;
mod digest;
mod failure;
mod frame;
mod lock;
mod merge_cmd;
mod models_cmd;
mod optimize_cmd;
mod output;
mod params_cmd;
mod points;
mod reproduce;
mod rigid_cmd;
mod scenario;
mod schedule;
mod serve_cmd;
mod signals;
mod simulate_cmd;
mod steady_cmd;
mod sweep_cmd;
mod table;
mod table_plot;

// The whole-number parser of the options lives with the other input readers in
// `vibrobot-input`; the binary's modules name it as `crate::count`.
use vibrobot_input::count;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use failure::{cause_chain, Failure};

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
    /// Simulate one run of a robot and report its measurements.
    Simulate(simulate_cmd::SimulateArgs),
    /// List a robot's parameters: key, meaning, default, unit.
    Params(params_cmd::ParamsArgs),
    /// List the robots of the library.
    Models(models_cmd::ModelsArgs),
    /// Simulate every point of a grid over any parameters, in parallel, into CSV or Parquet.
    Sweep(sweep_cmd::SweepArgs),
    /// Join the part files of a sharded sweep into the file a single run writes.
    Merge(merge_cmd::MergeArgs),
    /// Run the paper's cases and write a report of its values beside ours.
    Reproduce(reproduce::ReproduceArgs),
    /// Search a box of parameters for the best design under constraints.
    Optimize(optimize_cmd::OptimizeArgs),
    /// Find the drive (F, omega) that moves the robot at a target speed.
    Control(control_cmd::ControlArgs),
    /// Find a periodic steady state by shooting: its period, Floquet multipliers, speed and
    /// start.
    Orbit(steady_cmd::orbit::OrbitArgs),
    /// Draw the orbit diagram over one parameter: stroboscopic samples after a transient.
    Bifurcate(steady_cmd::bifurcate::BifurcateArgs),
    /// Follow a periodic orbit over one parameter, locating its bifurcations.
    Continue(steady_cmd::follow::ContinueArgs),
    /// Map which attractor each start of a grid over two keys settles on.
    Basins(steady_cmd::basins::BasinsArgs),
    /// Simulate the robot as 3-D rigid bodies in a physics engine (the virtual experiment).
    Rigid(rigid_cmd::RigidArgs),
    /// Run the equations and the rigid bodies on one scenario and report them side by side.
    Compare(rigid_cmd::RigidArgs),
    /// Serve the browser app (web/dist) on loopback.
    Serve(serve_cmd::ServeArgs),
}

fn main() -> ExitCode {
    signals::die_on_broken_pipe();
    signals::fail_on_unwritable_stdio();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate_cmd::simulate(args),
        Command::Params(args) => params_cmd::params(args),
        Command::Models(args) => models_cmd::models(args),
        Command::Sweep(args) => sweep_cmd::sweep(args),
        Command::Merge(args) => merge_cmd::merge(args),
        Command::Reproduce(args) => reproduce::reproduce(args),
        Command::Optimize(args) => optimize_cmd::optimize(args),
        Command::Control(args) => control_cmd::control(args),
        Command::Orbit(args) => steady_cmd::orbit::orbit(args),
        Command::Bifurcate(args) => steady_cmd::bifurcate::bifurcate(args),
        Command::Continue(args) => steady_cmd::follow::continue_orbit(args),
        Command::Basins(args) => steady_cmd::basins::basins(args),
        Command::Rigid(args) => rigid_cmd::rigid(args),
        Command::Compare(args) => rigid_cmd::compare(args),
        Command::Serve(args) => serve_cmd::serve(args),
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
