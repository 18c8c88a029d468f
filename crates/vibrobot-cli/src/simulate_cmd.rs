//! `vibrobot simulate`: one run of any robot, its measurements, and with `--out` its
//! trajectory and plots; with `--schedule` a drive that changes in time.

use std::path::PathBuf;

use anyhow::Context;
use clap::ValueEnum;
use vibrobot_core::robots::run_streaming;
use vibrobot_core::run::{MethodError, MethodOption};
use vibrobot_core::{run, Method, RunOptions, RunRequest};

use crate::failure::{bad_option, check_out_dir, Failure};
use crate::scenario::{self, ModelArg};
use crate::{output, schedule};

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

impl MethodArg {
    /// The core's name of the method.
    fn name(self) -> &'static str {
        match self {
            MethodArg::Event => "event",
            MethodArg::Adaptive => "adaptive",
            MethodArg::Timestep => "timestep",
        }
    }
}

/// Arguments of `vibrobot simulate`.
#[derive(clap::Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML, keys as listed by `vibrobot params`; `model = "NAME"` picks the
    /// robot).
    scenario: Option<PathBuf>,
    #[command(flatten)]
    model: ModelArg,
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

/// The method and its options as the command line spells them.
fn method(args: &SimulateArgs) -> Result<Method, Failure> {
    Method::from_name(args.method.name(), args.rtol, args.dt, args.max_steps).map_err(|e| match e {
        MethodError::Unused { option, value, .. } => match option {
            MethodOption::Dt => bad_option(
                "dt",
                value,
                "no --dt with --method event (it sets the step of --method timestep)",
            ),
            MethodOption::Rtol => {
                bad_option("rtol", value, "no --rtol with --method timestep (use --dt)")
            }
            MethodOption::MaxSteps => bad_option(
                "max_steps",
                value,
                "no --max-steps with --method timestep (the step count is t_end/dt)",
            ),
        },
        unknown @ MethodError::Unknown { .. } => Failure::Input(unknown.into()),
    })
}

/// `vibrobot simulate`.
pub fn simulate(args: SimulateArgs) -> Result<(), Failure> {
    let sets = scenario::overrides(&args.set, args.t_end);
    let params = scenario::assemble(args.scenario.as_deref(), &sets, args.model.name())
        .map_err(|e| Failure::Input(e.into()))?;
    let options = RunOptions {
        method: method(&args)?,
        steady_periods: args.steady_periods,
    };
    check_out_dir(args.out.as_deref(), "the trajectory and plots")?;
    let schedule = args
        .schedule
        .as_deref()
        .map(schedule::read)
        .transpose()
        .map_err(|e| Failure::Input(e.into()))?;
    let mut request = RunRequest {
        schedule: schedule.as_ref(),
        ..RunRequest::new(params, options)
    };
    if args.out.is_some() {
        // Dense enough to draw: 200 samples per period of the fastest drive, at least 2000
        // in all; and, under a schedule, the platform at every drive cycle's start.
        request.record = Some(request.default_spacing());
        request.cycles = schedule.is_some();
    }
    let out = match &args.out {
        None => run(&request, None)?,
        Some(dir) => {
            // The trajectory is streamed to its file as the run goes; the plots are drawn from
            // a bounded digest of it. A run that fails keeps what it wrote up to the failure.
            let spacing = request.record.expect("recording");
            let t_end = request.params.t_end();
            let robot = request.params.robot();
            let mut file =
                output::TrajectoryFile::create(dir, robot.columns(), (0.0, t_end), t_end / spacing)
                    .map_err(Failure::Run)?;
            let result = run_streaming(&request, &mut file, None);
            let mut files = file
                .finish(dir, &robot.words())
                .context("writing the trajectory")
                .map_err(Failure::Run)?;
            let out = match result {
                Ok(out) => out,
                Err(e) => {
                    for f in files {
                        eprintln!("wrote {f} (up to the failure)");
                    }
                    return Err(e.into());
                }
            };
            if schedule.is_some() {
                let end = (out.summary.t_end, out.summary.x2_end);
                files.extend(
                    schedule::draw(
                        dir,
                        &request.legs(),
                        &out.cycles,
                        end,
                        request.params.spec("F").map(|(_, s)| s),
                    )
                    .context("drawing the schedule")
                    .map_err(Failure::Run)?,
                );
            }
            for f in files {
                eprintln!("wrote {f}");
            }
            out
        }
    };
    print!(
        "{}",
        output::report(
            &out.summary,
            &out.stats,
            options.method.name(),
            args.json,
            &request.params.robot().words()
        )
    );
    Ok(())
}
