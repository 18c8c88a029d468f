//! The two-mass robot as three-dimensional rigid bodies in the Rapier physics engine: the open
//! counterpart of the paper's SolidWorks Motion check of its equations.
//!
//! # The bodies
//!
//! * a **support plate**: a fixed half-space `y ≤ 0` (the ground never ends under a robot
//!   that travels);
//! * the **platform** `M`: a steel box (density [`STEEL_DENSITY`]) lying on the plate, its
//!   length chosen so that the body stays on it over the whole stroke the equations predict,
//!   its width twice the body's, its height what makes its mass `M` exactly
//!   ([`Geometry::new`]);
//! * the **exciting body** `m`: a steel cube of mass `m` lying on the platform.
//!
//! Both bodies keep their orientation and stay in the plane `z = 0` (their rotations and `z`
//! are locked, as a guide would keep them): the engine's contacts carry their weights, so the
//! normal forces are `m·g` between body and platform and `(M + m)·g` between platform and plate,
//! as in the equations, and the friction of each contact is the engine's Coulomb friction with
//! the coefficient of the equations (`f2`, `f1`; every collider combines by the minimum, the
//! platform's own coefficient being the larger of the two).
//!
//! # The forces
//!
//! The main spring `c` (with its damper `μ`), the restricting spring `c1` beyond `ratio·Δ` (with
//! `μ1`) and, for `two-sided`, the rear spring `c2` beyond `−ratio2·Δ2` (with `μ2`) act between
//! the bodies as forces of the relative displacement `u = x1 − x2` and velocity, equal and
//! opposite, as in the equations; the drive `F·sin(ω·t + ξ)` pushes the body and pulls the
//! platform. Each is applied over a step at the step's middle: the springs at the relative
//! displacement predicted there, `u + w·dt/2`, the drive at `t + dt/2` — the impulse of each to
//! second order in the step. The engine then integrates the bodies by symplectic Euler with its
//! contact and friction impulses.
//!
//! # What the engine does differently
//!
//! * **Contacts are soft constraints**, solved iteratively (projected Gauss–Seidel, with
//!   warm-starting): the bodies sink into each other by a fraction of a millimetre and the
//!   normal force settles over a few steps instead of being exactly the weight.
//! * **Friction is one coefficient** (static = kinetic, as in the equations), bounded by the
//!   normal impulse of each contact point; a stuck contact is held by the solver to its
//!   iteration's accuracy, so a "stuck" platform creeps at a speed that falls with the step
//!   (the equations hold `ẋ2 = 0` exactly).
//! * **The stop is a spring**, as in the equations, not a collision: no restitution enters.
//! * **Events are not located**: a stick–slip switch or a stop's engagement happens within a
//!   step, so every such instant is off by up to `dt`; the error of the motion is first order.
//!
//! The run starts with a short settling ([`Settings::settle`]) with the bodies held in `x`, so
//! that the contacts carry the weights at `t = 0`.

pub mod scene;

use rapier3d_f64::prelude::*;
use vibrobot_core::run::measure::steady_window;
use vibrobot_core::{Params, Value};

/// Density of steel, kg/m³.
pub const STEEL_DENSITY: f64 = 7850.0;

/// The recommended time step, s, where the robot's fastest period allows it (see
/// [`Settings::for_params`]): the base case's mean speed is then 5.5e-4 m/s from the
/// equations' (the convergence table of `vibrobot compare`).
pub const DEFAULT_DT: f64 = 1e-4;

/// The default step is at most this fraction of the robot's fastest period
/// ([`fastest_period`]).
pub const STEPS_PER_PERIOD: f64 = 200.0;

/// A step longer than this fraction of the fastest period is refused: the springs' explicit
/// forces lose the motion there (a stop ten times stiffer than the paper's sent the base case
/// backwards at 1e-4 s, where the equations go forwards), and become unstable at ω·dt = 2.
pub const LEAST_STEPS_PER_PERIOD: f64 = 40.0;

/// Most steps of a run, the settling's included.
pub const MAX_STEPS: f64 = 1e8;

/// Below this speed the platform counts as stuck, m/s (the engine never holds it exactly).
pub const STICK_SPEED: f64 = 1e-4;

/// The platform extends past the equations' stroke by this fraction of it at each end.
pub const STROKE_MARGIN: f64 = 0.25;

/// The models whose robot these bodies are.
pub const MODELS: [&str; 2] = ["paper", "two-sided"];

/// Why a rigid-body run cannot be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RigidError {
    /// The robot is not one of [`MODELS`].
    #[error(
        "the rigid-body model is the two-mass robot: `--model paper` or `two-sided`, not `{0}`"
    )]
    Model(String),
    /// The body slid off an end of the platform (a platform sized for a stroke the engine
    /// exceeded).
    #[error("the body left the platform at t = {t:.6} s: its centre at u = {u:.4} m, its face at {edge:.4} m, past the platform's end at {end:.4} m (the platform is sized for the equations' stroke and a quarter more; the engine's went farther)")]
    OffPlatform {
        /// When, s.
        t: f64,
        /// The relative displacement there, m.
        u: f64,
        /// The body's face that passed the end, m.
        edge: f64,
        /// The end it passed, m.
        end: f64,
    },
    /// A setting outside its domain.
    #[error("`{name}` = {value} is not allowed: expected {expected}")]
    Setting {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        expected: String,
    },
}

/// How the engine is run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Time step, s.
    pub dt: f64,
    /// Solver iterations per step.
    pub iterations: usize,
    /// Settling time before `t = 0` with the bodies held in `x`, s.
    pub settle: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            dt: DEFAULT_DT,
            iterations: 8,
            settle: 0.05,
        }
    }
}

/// The shortest period of the robot's motion, s, and what sets it: the drive's `2π/ω`, or the
/// relative motion's `2π/√(k/m_r)` with every spring engaged (`k = c + c1 + c2`, the reduced
/// mass `m_r = m·M/(m + M)`: the platform sliding).
pub fn fastest_period(p: &Params) -> (f64, &'static str) {
    let get = |k: &str| p.get(k).unwrap_or(0.0);
    let (m, big_m) = (get("m"), get("M"));
    let stiffness = get("c") + get("c1") + get("c2");
    let spring = std::f64::consts::TAU / (stiffness * (m + big_m) / (m * big_m)).sqrt();
    let drive = std::f64::consts::TAU / get("omega").abs();
    if spring < drive {
        (spring, "the springs' (c + c1 + c2 on the reduced mass)")
    } else {
        (drive, "the drive's (2π/omega)")
    }
}

impl Settings {
    /// The settings for `p`: [`DEFAULT_DT`], or a [`STEPS_PER_PERIOD`]th of its fastest
    /// period where that is shorter.
    pub fn for_params(p: &Params) -> Settings {
        let (period, _) = fastest_period(p);
        Settings {
            dt: DEFAULT_DT.min(period / STEPS_PER_PERIOD),
            ..Settings::default()
        }
    }

    /// Check each setting's domain for a run of `p`: a step that resolves its fastest period
    /// ([`LEAST_STEPS_PER_PERIOD`]), at most [`MAX_STEPS`] steps with the settling.
    pub fn check(&self, p: &Params) -> Result<(), RigidError> {
        let bad = |expected: String| RigidError::Setting {
            name: "dt",
            value: self.dt,
            expected,
        };
        let (period, what) = fastest_period(p);
        let longest = period / LEAST_STEPS_PER_PERIOD;
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(bad(format!("a time step > 0 s, at most {longest:.3e} s")));
        }
        if self.dt > longest {
            return Err(bad(format!(
                "at most {longest:.3e} s: a {LEAST_STEPS_PER_PERIOD}th of the fastest period, {what} {period:.4e} s"
            )));
        }
        let steps = (p.t_end() + self.settle) / self.dt;
        if steps > MAX_STEPS {
            return Err(bad(format!(
                "at least (t_end + settling)/1e8 = {:.3e} s: this run (t_end = {} s, {} s of settling) would take {steps:.3e} steps, at most 1e8; shorten t_end",
                (p.t_end() + self.settle) / MAX_STEPS,
                p.t_end(),
                self.settle
            )));
        }
        if self.iterations == 0 || self.iterations > 1000 {
            return Err(RigidError::Setting {
                name: "iterations",
                value: self.iterations as f64,
                expected: "1 to 1000 solver iterations".into(),
            });
        }
        Ok(())
    }
}

/// The bodies' sizes, m, derived from the masses, steel's density and the stroke.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// The body's sizes along x, y, z.
    pub body: [f64; 3],
    /// The platform's sizes along x, y, z.
    pub platform: [f64; 3],
    /// Where the platform's ends lie along x, relative to the body's rest position on it
    /// (`u = 0`): `[rear, front]`.
    pub ends: [f64; 2],
    /// The front stop's threshold `ratio·Δ` and the rear one's `−ratio2·Δ2` (none for
    /// `paper`), m.
    pub stops: [Option<f64>; 2],
}

impl Geometry {
    /// The bodies for `p`, the body's centre travelling over `stroke = [least u, greatest u]`
    /// relative to its rest position: a steel cube of mass `m`; a platform as long as the
    /// stroke with a [`STROKE_MARGIN`] of it and one and a half cubes more at each end (the
    /// engine's stroke is not the equations'), twice the cube's width, and as high as makes
    /// its mass `M`.
    pub fn new(p: &Params, stroke: [f64; 2]) -> Geometry {
        let get = |k: &str| p.get(k).unwrap_or(0.0);
        let a = (get("m") / STEEL_DENSITY).cbrt();
        let (lo, hi) = (stroke[0].min(0.0), stroke[1].max(0.0));
        let margin = STROKE_MARGIN * (hi - lo) + 1.5 * a;
        let ends = [lo - margin, hi + margin];
        let length = ends[1] - ends[0];
        let width = 2.0 * a;
        let height = get("M") / (STEEL_DENSITY * length * width);
        let front = get("ratio") * get("delta");
        let rear = (p.robot().name() == "two-sided").then(|| -get("ratio2") * get("delta2"));
        Geometry {
            body: [a; 3],
            platform: [length, height, width],
            ends,
            stops: [Some(front), rear],
        }
    }
}

/// One recorded instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Body position and velocity along x, m and m/s.
    pub x1: f64,
    /// Body velocity, m/s.
    pub v1: f64,
    /// Platform position, m.
    pub x2: f64,
    /// Platform velocity, m/s.
    pub v2: f64,
    /// Heights of the body's and the platform's centres, m.
    pub y: [f64; 2],
    /// Whether the front and the rear stop hold the body.
    pub engaged: [bool; 2],
}

/// What a rigid-body run measured: the measurements of the equations' runs that apply, under
/// their names ([`Measured::fields`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measured {
    /// Simulated time, s.
    pub t_end: f64,
    /// Final body position and velocity.
    pub x1_end: f64,
    /// Final body velocity, m/s.
    pub v1_end: f64,
    /// Final platform position, m.
    pub x2_end: f64,
    /// Final platform velocity, m/s.
    pub v2_end: f64,
    /// `(x2(t_end) − x2(0)) / t_end`, m/s.
    pub mean_speed: f64,
    /// Mean platform speed over the last `steady_periods` whole periods, m/s.
    pub steady_speed: f64,
    /// Periods of the steady window.
    pub steady_periods: u32,
    /// Engagements of a restricting spring.
    pub impacts: u64,
    /// Least and greatest `x1 − x2`, m.
    pub min_rel_disp: f64,
    /// Greatest `x1 − x2`, m.
    pub max_rel_disp: f64,
    /// Fraction of the time the platform moves slower than [`STICK_SPEED`].
    pub stick_fraction: f64,
}

impl Measured {
    /// The measurements by name, in the order of the equations' JSON.
    pub fn fields(&self) -> [(&'static str, Value); 12] {
        use Value::{Count, Real};
        [
            ("t_end", Real(self.t_end)),
            ("x1_end", Real(self.x1_end)),
            ("v1_end", Real(self.v1_end)),
            ("x2_end", Real(self.x2_end)),
            ("v2_end", Real(self.v2_end)),
            ("mean_speed", Real(self.mean_speed)),
            ("steady_speed", Real(self.steady_speed)),
            ("steady_periods", Count(u64::from(self.steady_periods))),
            ("impacts", Count(self.impacts)),
            ("min_rel_disp", Real(self.min_rel_disp)),
            ("max_rel_disp", Real(self.max_rel_disp)),
            ("stick_fraction", Real(self.stick_fraction)),
        ]
    }
}

/// A rigid-body run.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// The bodies.
    pub geometry: Geometry,
    /// The measurements.
    pub measured: Measured,
    /// The state every `spacing` seconds from 0, and at the end.
    pub samples: Vec<Sample>,
    /// Steps taken (after the settling).
    pub steps: u64,
    /// The settings.
    pub settings: Settings,
}

impl Run {
    /// The samples as the columns of the trajectory figures: `[t, x1, x2, v2]`.
    pub fn columns(&self) -> [Vec<f64>; 4] {
        let column = |f: fn(&Sample) -> f64| self.samples.iter().map(f).collect();
        [
            column(|s| s.t),
            column(|s| s.x1),
            column(|s| s.x2),
            column(|s| s.v2),
        ]
    }
}

/// The spring and damper force on the body, `−Fs` of the equations, N.
fn spring_force(p: &Springs, u: f64, w: f64) -> (f64, [bool; 2]) {
    let mut fs = p.c * u + p.mu * w;
    let front = u >= p.gap;
    if front {
        fs += p.c1 * (u - p.gap) + p.mu1 * w;
    }
    let rear = p.rear.is_some_and(|(gap2, _, _)| u <= -gap2);
    if let (true, Some((gap2, c2, mu2))) = (rear, p.rear) {
        fs += c2 * (u + gap2) + mu2 * w;
    }
    (-fs, [front, rear])
}

/// The forces between the bodies.
struct Springs {
    c: f64,
    mu: f64,
    c1: f64,
    mu1: f64,
    gap: f64,
    /// `(gap2, c2, μ2)` of the rear spring, where the robot has one.
    rear: Option<(f64, f64, f64)>,
}

/// Simulate `p` as rigid bodies with `settings`, the platform sized for the body's `stroke`
/// (`[least u, greatest u]`: the equations' `min_rel_disp`, `max_rel_disp`), sampling the
/// state every `spacing` seconds.
pub fn simulate(
    p: &Params,
    settings: &Settings,
    stroke: [f64; 2],
    spacing: f64,
) -> Result<Run, RigidError> {
    let name = p.robot().name();
    if !MODELS.contains(&name) {
        return Err(RigidError::Model(name.to_string()));
    }
    let t_end = p.t_end();
    settings.check(p)?;
    let get = |k: &str| p.get(k).unwrap_or(0.0);
    let springs = Springs {
        c: get("c"),
        mu: get("mu"),
        c1: get("c1"),
        mu1: get("mu1"),
        gap: get("ratio") * get("delta"),
        rear: (name == "two-sided" && (get("c2") != 0.0 || get("mu2") != 0.0))
            .then(|| (get("ratio2") * get("delta2"), get("c2"), get("mu2"))),
    };
    let (force, omega, xi) = (get("F"), get("omega"), get("xi"));
    let (f1, f2) = (get("f1"), get("f2"));
    let geometry = Geometry::new(p, stroke);
    let [a, _, _] = geometry.body;
    let [length, height, width] = geometry.platform;

    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, -get("g"), 0.0);
    let ip = &mut world.integration_parameters;
    ip.dt = settings.dt;
    ip.num_solver_iterations = settings.iterations;
    ip.length_unit = a;
    ip.normalized_max_linear_velocity = f64::MAX;
    ip.max_ccd_substeps = 0;

    let rule = CoefficientCombineRule::Min;
    let plate = world.insert_body(RigidBodyBuilder::fixed());
    world.insert_collider(
        ColliderBuilder::halfspace(rapier3d_f64::na::Unit::new_unchecked(Vector::Y))
            .friction(f1)
            .friction_combine_rule(rule)
            .restitution(0.0),
        Some(plate),
    );
    // Rotations locked, as a guide holds them. (Locking z as well switched the engine's
    // friction off altogether: a box sliding on the plate never stopped. Nothing pushes the
    // bodies along z, so they stay at z = 0 unlocked.)
    let guided = LockedAxes::ROTATION_LOCKED;
    let held = guided | LockedAxes::TRANSLATION_LOCKED_X;
    let (x1_0, x2_0) = (get("x1_0"), get("x2_0"));
    let centre = 0.5 * (geometry.ends[0] + geometry.ends[1]);
    let (platform, _) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(x2_0 + centre, 0.5 * height, 0.0))
            .locked_axes(held)
            .can_sleep(false),
        ColliderBuilder::cuboid(0.5 * length, 0.5 * height, 0.5 * width)
            .density(STEEL_DENSITY)
            .friction(f1.max(f2))
            .friction_combine_rule(rule)
            .restitution(0.0),
    );
    let (body, _) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(x1_0, height + 0.5 * a, 0.0))
            .locked_axes(held)
            .can_sleep(false),
        ColliderBuilder::cuboid(0.5 * a, 0.5 * a, 0.5 * a)
            .density(STEEL_DENSITY)
            .friction(f2)
            .friction_combine_rule(rule)
            .restitution(0.0),
    );
    // Settle with the bodies held in x, so that the contacts carry the weights at t = 0.
    let settle_steps = (settings.settle / settings.dt).ceil() as u64;
    for _ in 0..settle_steps {
        world.step();
    }
    for (h, v) in [(platform, get("v2_0")), (body, get("v1_0"))] {
        let rb = &mut world.bodies[h];
        rb.set_locked_axes(guided, true);
        rb.set_linvel(Vector::new(v, 0.0, 0.0), true);
    }
    let origin = [
        world.bodies[body].translation().x - x1_0,
        world.bodies[platform].translation().x - centre - x2_0,
    ];
    let state = |world: &PhysicsWorld, t: f64, engaged: [bool; 2]| {
        let (b, q) = (&world.bodies[body], &world.bodies[platform]);
        Sample {
            t,
            x1: b.translation().x - origin[0],
            v1: b.linvel().x,
            x2: q.translation().x - centre - origin[1],
            v2: q.linvel().x,
            y: [b.translation().y, q.translation().y],
            engaged,
        }
    };

    let period = std::f64::consts::TAU / omega;
    let (window_start, periods) = steady_window(0.0, t_end, period, None).unwrap_or((0.0, 0));
    // Whole steps of dt, and a last shorter one to reach t_end exactly.
    let dt = settings.dt;
    let whole = (t_end / dt * (1.0 + 1e-12)).floor() as u64;
    let rest = t_end - whole as f64 * dt;
    let steps = if rest > 1e-9 * dt {
        whole + 1
    } else {
        whole.max(1)
    };
    let record_every = (spacing / dt).round().max(1.0) as u64;
    let mut now = state(&world, 0.0, [false; 2]);
    let mut samples = vec![now];
    let mut measured = Measured {
        min_rel_disp: now.x1 - now.x2,
        max_rel_disp: now.x1 - now.x2,
        ..Measured::default()
    };
    let mut stuck = 0.0;
    let mut x2_window = (window_start <= 0.0).then_some(now.x2);
    // A run that starts inside a stop starts engaged: no impact at t = 0.
    let mut engaged = spring_force(&springs, now.x1 - now.x2, 0.0).1;
    for k in 0..steps {
        let t = k as f64 * dt;
        let dt = if k + 1 == steps { t_end - t } else { dt };
        world.integration_parameters.dt = dt;
        // The springs at the relative displacement predicted for the step's middle, the drive
        // at its middle: the impulse of each over the step to second order (from the step's
        // start, the base case's mean speed was off by 0.016 m/s at dt = 1e-4 s; so, 5.5e-4).
        let w = now.v1 - now.v2;
        let (spring, now_engaged) = spring_force(&springs, now.x1 - now.x2 + 0.5 * dt * w, w);
        for (i, on) in now_engaged.iter().enumerate() {
            if *on && !engaged[i] {
                measured.impacts += 1;
            }
        }
        engaged = now_engaged;
        let drive = force * (omega * (t + 0.5 * dt) + xi).sin();
        let on_body = spring + drive;
        world.bodies[body].reset_forces(true);
        world.bodies[body].add_force(Vector::new(on_body, 0.0, 0.0), true);
        world.bodies[platform].reset_forces(true);
        world.bodies[platform].add_force(Vector::new(-on_body, 0.0, 0.0), true);
        world.step();
        if now.v2.abs() < STICK_SPEED {
            stuck += dt;
        }
        debug_assert!(stuck <= t_end * (1.0 + 1e-9));
        let t_next = if k + 1 == steps {
            t_end
        } else {
            (k + 1) as f64 * dt
        };
        now = state(&world, t_next, engaged);
        let u = now.x1 - now.x2;
        let [rear_end, front_end] = geometry.ends;
        if u - 0.5 * a < rear_end || u + 0.5 * a > front_end {
            let (end, edge) = if u < 0.0 {
                (rear_end, u - 0.5 * a)
            } else {
                (front_end, u + 0.5 * a)
            };
            return Err(RigidError::OffPlatform {
                t: t_next,
                u,
                edge,
                end,
            });
        }
        measured.min_rel_disp = measured.min_rel_disp.min(u);
        measured.max_rel_disp = measured.max_rel_disp.max(u);
        if x2_window.is_none() && t_next >= window_start {
            x2_window = Some(now.x2);
        }
        if (k + 1) % record_every == 0 || k + 1 == steps {
            samples.push(now);
        }
    }
    let x2_start = samples[0].x2;
    measured.t_end = t_end;
    measured.x1_end = now.x1;
    measured.v1_end = now.v1;
    measured.x2_end = now.x2;
    measured.v2_end = now.v2;
    measured.mean_speed = (now.x2 - x2_start) / t_end;
    measured.steady_periods = periods;
    measured.steady_speed = match x2_window {
        Some(xw) if periods > 0 => (now.x2 - xw) / (t_end - window_start),
        _ => measured.mean_speed,
    };
    // A sum of steps, so that it may pass 1 by round-off.
    measured.stick_fraction = (stuck / t_end).min(1.0);
    Ok(Run {
        geometry,
        measured,
        samples,
        steps,
        settings: Settings { dt, ..*settings },
    })
}
