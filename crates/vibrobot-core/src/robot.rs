//! The robot interface: what every command needs of a robot, above its hybrid model.
//!
//! Two levels, one for each side of the run:
//!
//! * [`Robot`] is what front ends and studies see, chosen by name ([`crate::robots`]): its
//!   parameter table, the checks of its values together, the columns of its trajectory, and
//!   one run from a [`Params`] to a [`RunOutput`]. It is object-safe, so that a sweep, a
//!   search or a front end holds `&'static dyn Robot` and never names a model type.
//! * [`RobotModel`] is what the run pipeline ([`crate::run`]) needs of the concrete hybrid
//!   model behind it: the model for one leg of the drive, its initial state, its
//!   measurements ([`MobileRobot`]) and its trajectory row. A robot's [`Robot::run`] is one
//!   line: [`crate::run::pipeline`] over its model type.
//!
//! The measurements every robot reports are those of a mobile robot ([`crate::run::measure`]):
//! they need only the platform's position and velocity, the exciting body's position and
//! velocity relative to it, whether the platform sticks, whether a stop is engaged, and the
//! energy budget.

use vibrobot_hybrid::integrate::moreau_jean::MoreauJeanModel;
use vibrobot_hybrid::model::{ClosedForm, HybridModel};

use crate::error::{ParamError, SimError};
use crate::params::{ParamSpec, Params};
use crate::run::schedule::Leg;
use crate::run::{RunOutput, RunRequest, Watch};

/// Budget of the mechanical energy over a run, J.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Kinetic energy.
    pub kinetic: f64,
    /// Elastic energy of the springs.
    pub elastic: f64,
    /// Work done by the drive since the start.
    pub drive_work: f64,
    /// Energy dissipated by friction since the start.
    pub friction_loss: f64,
    /// Energy dissipated by viscous damping since the start.
    pub damping_loss: f64,
}

/// What the measurements need to know of a mobile robot model.
pub trait MobileRobot<const N: usize>: HybridModel<N> {
    /// Platform (robot body) position, m.
    fn platform_position(&self, x: &[f64; N]) -> f64;
    /// Platform velocity, m/s.
    fn platform_velocity(&self, x: &[f64; N]) -> f64;
    /// Displacement of the exciting body relative to the platform, m.
    fn relative_displacement(&self, x: &[f64; N]) -> f64;
    /// Velocity of the exciting body relative to the platform, m/s.
    fn relative_velocity(&self, x: &[f64; N]) -> f64;
    /// Whether the platform is stuck to the ground in `mode`.
    fn platform_stuck(&self, mode: Self::Mode) -> bool;
    /// Whether the restricting spring (the impact stop) is engaged in `mode`.
    fn stop_engaged(&self, mode: Self::Mode) -> bool;
    /// Energy budget at a state.
    fn energy(&self, t: f64, x: &[f64; N]) -> Energy;
    /// Excitation period, s.
    fn period(&self) -> f64;
}

/// What a column of a recorded trajectory holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    /// Time, s (the first column).
    Time,
    /// A real value of the state or of the forces at that instant.
    Value,
    /// The mode's code (text).
    Mode,
    /// `1` where the row is a mode switch, `0` otherwise.
    Event,
}

/// One column of a recorded trajectory: its name (the CSV header, the Python attribute),
/// meaning, unit and kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    /// Name.
    pub name: &'static str,
    /// What it holds.
    pub meaning: &'static str,
    /// SI unit (`-` for none).
    pub unit: &'static str,
    /// Kind.
    pub kind: ColumnKind,
}

impl Column {
    /// A column of real values.
    pub const fn value(name: &'static str, meaning: &'static str, unit: &'static str) -> Self {
        Column {
            name,
            meaning,
            unit,
            kind: ColumnKind::Value,
        }
    }
}

/// A robot of the library, as front ends and studies see it.
pub trait Robot:
    Send + Sync + std::panic::RefUnwindSafe + std::panic::UnwindSafe + 'static
{
    /// The name it is chosen by (`--model`, `model =`, `model=`).
    fn name(&self) -> &'static str;
    /// One line on what it is.
    fn summary(&self) -> &'static str;
    /// Its parameters, ending with `t_end` ([`crate::params`]).
    fn table(&self) -> &'static [ParamSpec];
    /// Checks of the values together, beyond each key's domain (every field is valid).
    fn check(&self, p: &Params) -> Result<(), ParamError>;
    /// The weight of the whole robot, N (the cost of transport's denominator per metre).
    fn total_weight(&self, p: &Params) -> f64;
    /// The platform's position at the start of a run, m.
    fn start_position(&self, p: &Params) -> f64;
    /// The columns of its recorded trajectory, in the order of `trajectory.csv`.
    fn columns(&self) -> &'static [Column];
    /// One run of `request` (validated by [`crate::run::run`]) over the drive's `legs`.
    fn run(
        &self,
        request: &RunRequest,
        legs: &[Leg],
        watch: Option<&mut dyn Watch>,
    ) -> Result<RunOutput, SimError>;
}

/// What the run pipeline needs of a robot's hybrid model: `N` state components, `K`
/// generalised coordinates for time-stepping.
pub trait RobotModel<const N: usize, const K: usize>:
    MobileRobot<N> + ClosedForm<N> + MoreauJeanModel<N, K> + Sized
{
    /// The model for one leg of the drive: a constant leg is the plain model (`F`, `ω` of the
    /// leg, its phase carried in `ξ`); a changing one drives with the leg itself.
    fn driven(p: &Params, leg: &Leg) -> Self;
    /// The state at the start of a run, from the parameters.
    fn initial_state(&self) -> [f64; N];
    /// The mode's code in a trajectory's `mode` column.
    fn mode_code(&self, mode: <Self as HybridModel<N>>::Mode) -> String;
    /// The [`ColumnKind::Value`] columns of a recorded instant, in the order of
    /// [`Robot::columns`].
    fn row(&self, t: f64, x: &[f64; N], mode: <Self as HybridModel<N>>::Mode, out: &mut Vec<f64>);
}
