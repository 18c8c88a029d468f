//! The paper's input data: one validated parameter set.
//!
//! Every field is a plain `f64` in SI units; the table [`PARAMS`] carries each parameter's
//! symbol (the key used by scenario files, `--set`, Python keyword arguments), meaning, default
//! and unit, so that front ends never repeat it. Defaults are the paper's input data (Korendiy
//! 2018, "Numerical solving…" section), which is the embedded default scenario.

use crate::error::{Num, ParamError, Sig};

/// The least length of a run's fastest natural time scale, in steps of its clock: the time
/// between two neighbouring doubles at `t_end`. Finer motion than `1/RESOLUTION` of a clock
/// step cannot be followed — an engagement of a stop stiff enough to last a few clock steps
/// turns to round-off (the energy balance fails by 1e-3 at a contact of ≈ 170 steps, and a
/// contact shorter than a step stalls the run), so such parameters are refused.
pub const RESOLUTION: f64 = 1e4;

/// Physical and run parameters of the two-mass vibro-impact robot (equation (8) of the paper).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Exciting (inner) body mass `m`, kg. Default 0.25.
    pub m: f64,
    /// Platform mass `M` (without the inner body), kg. Default 5.5.
    pub big_m: f64,
    /// Main spring stiffness `c`, N/m. Default 100.
    pub c: f64,
    /// Restricting ("impact") spring stiffness `c1`, N/m. Default 3000.
    pub c1: f64,
    /// Viscous damping of the main spring `mu`, N·s/m. Default 0.
    pub mu: f64,
    /// Viscous damping of the restricting spring `mu1`, N·s/m. Default 0.
    pub mu1: f64,
    /// Clearance Δ (free length of the main spring), m. Default 0.04.
    pub delta: f64,
    /// Fraction of Δ at which the restricting spring engages, –. Default 0.85.
    pub ratio: f64,
    /// Excitation amplitude `F`, N. Default 100.
    pub force: f64,
    /// Excitation circular frequency ω, rad/s. Default 30.
    pub omega: f64,
    /// Excitation initial phase ξ, rad. Default 0.
    pub xi: f64,
    /// Friction coefficient platform–ground `f1`, –. Default 0.17.
    pub f1: f64,
    /// Friction coefficient body–platform `f2`, –. Default 0.17.
    pub f2: f64,
    /// Gravitational acceleration `g`, m/s². Default 9.81.
    pub g: f64,
    /// Initial body position `x1(0)`, m. Default 0.
    pub x1_0: f64,
    /// Initial body velocity `ẋ1(0)`, m/s. Default 0.
    pub v1_0: f64,
    /// Initial platform position `x2(0)`, m. Default 0.
    pub x2_0: f64,
    /// Initial platform velocity `ẋ2(0)`, m/s. Default 0.
    pub v2_0: f64,
    /// Simulated time, s. Default 5.
    pub t_end: f64,
}

impl Default for Params {
    fn default() -> Self {
        let mut p = Params {
            m: 0.0,
            big_m: 0.0,
            c: 0.0,
            c1: 0.0,
            mu: 0.0,
            mu1: 0.0,
            delta: 0.0,
            ratio: 0.0,
            force: 0.0,
            omega: 0.0,
            xi: 0.0,
            f1: 0.0,
            f2: 0.0,
            g: 0.0,
            x1_0: 0.0,
            v1_0: 0.0,
            x2_0: 0.0,
            v2_0: 0.0,
            t_end: 0.0,
        };
        for spec in PARAMS {
            *(spec.field)(&mut p) = spec.default;
        }
        p
    }
}

/// What values a parameter accepts (beyond being finite).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Domain {
    /// Any finite number.
    Any,
    /// Strictly positive.
    Positive,
    /// Zero or positive.
    NonNegative,
    /// In the half-open interval (0, 1].
    UnitInterval,
}

impl Domain {
    /// Whether `v` lies in the domain (NaN and infinities never do).
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Domain::Any => true,
                Domain::Positive => v > 0.0,
                Domain::NonNegative => v >= 0.0,
                Domain::UnitInterval => v > 0.0 && v <= 1.0,
            }
    }

    /// Human description used in error messages.
    pub fn describe(self) -> &'static str {
        match self {
            Domain::Any => "a finite number",
            Domain::Positive => "a finite number > 0",
            Domain::NonNegative => "a finite number >= 0",
            Domain::UnitInterval => "a number in (0, 1]",
        }
    }
}

/// Description of one parameter: its key, meaning, default, unit and allowed values.
pub struct ParamSpec {
    /// Key (the paper's symbol) used in scenario files and `--set`.
    pub key: &'static str,
    /// What it means.
    pub meaning: &'static str,
    /// Default value (the paper's input data).
    pub default: f64,
    /// SI unit, `-` for dimensionless.
    pub unit: &'static str,
    /// Allowed values.
    pub domain: Domain,
    field: fn(&mut Params) -> &mut f64,
    /// The same field, read (no copy of the whole set to reach it).
    read: fn(&Params) -> f64,
}

macro_rules! spec {
    ($key:literal, $field:ident, $meaning:literal, $default:expr, $unit:literal, $domain:ident) => {
        ParamSpec {
            key: $key,
            meaning: $meaning,
            default: $default,
            unit: $unit,
            domain: Domain::$domain,
            field: |p| &mut p.$field,
            read: |p| p.$field,
        }
    };
}

/// Every parameter, in the order of the model notes' table.
pub static PARAMS: &[ParamSpec] = &[
    spec!("m", m, "exciting (inner) body mass", 0.25, "kg", Positive),
    spec!(
        "M",
        big_m,
        "platform mass (without the inner body)",
        5.5,
        "kg",
        Positive
    ),
    spec!("c", c, "main spring stiffness", 100.0, "N/m", NonNegative),
    spec!(
        "c1",
        c1,
        "restricting spring stiffness",
        3000.0,
        "N/m",
        NonNegative
    ),
    spec!(
        "mu",
        mu,
        "viscous damping of the main spring",
        0.0,
        "N*s/m",
        NonNegative
    ),
    spec!(
        "mu1",
        mu1,
        "viscous damping of the restricting spring",
        0.0,
        "N*s/m",
        NonNegative
    ),
    spec!(
        "delta",
        delta,
        "clearance (free length of the main spring)",
        0.04,
        "m",
        Positive
    ),
    spec!(
        "ratio",
        ratio,
        "fraction of delta at which the restricting spring engages",
        0.85,
        "-",
        UnitInterval
    ),
    spec!("F", force, "excitation amplitude", 100.0, "N", NonNegative),
    spec!(
        "omega",
        omega,
        "excitation circular frequency",
        30.0,
        "rad/s",
        Positive
    ),
    spec!("xi", xi, "excitation initial phase", 0.0, "rad", Any),
    spec!(
        "f1",
        f1,
        "friction coefficient platform-ground",
        0.17,
        "-",
        NonNegative
    ),
    spec!(
        "f2",
        f2,
        "friction coefficient body-platform",
        0.17,
        "-",
        NonNegative
    ),
    spec!(
        "g",
        g,
        "gravitational acceleration",
        9.81,
        "m/s^2",
        NonNegative
    ),
    spec!("x1_0", x1_0, "initial body position", 0.0, "m", Any),
    spec!("v1_0", v1_0, "initial body velocity", 0.0, "m/s", Any),
    spec!("x2_0", x2_0, "initial platform position", 0.0, "m", Any),
    spec!("v2_0", v2_0, "initial platform velocity", 0.0, "m/s", Any),
    spec!("t_end", t_end, "simulated time", 5.0, "s", Positive),
];

/// Look a parameter up by key.
pub fn spec(key: &str) -> Option<&'static ParamSpec> {
    PARAMS.iter().find(|s| s.key == key)
}

/// All keys, for error messages.
pub fn keys() -> impl Iterator<Item = &'static str> {
    PARAMS.iter().map(|s| s.key)
}

impl Params {
    /// Set one parameter by key, checking the key and the value's domain.
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), ParamError> {
        let spec = spec(key).ok_or_else(|| ParamError::UnknownKey {
            key: key.to_string(),
        })?;
        if !spec.domain.contains(value) {
            return Err(ParamError::OutOfDomain {
                key: spec.key,
                value,
                expected: spec.domain.describe(),
            });
        }
        *(spec.field)(self) = value;
        Ok(())
    }

    /// Read one parameter by key.
    pub fn get(&self, key: &str) -> Option<f64> {
        spec(key).map(|spec| (spec.read)(self))
    }

    /// Check every field ([`Params::validate_fields`]), then that a run can resolve the
    /// fastest motion they make ([`Params::check_resolution`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.validate_fields()?;
        self.check_resolution()
    }

    /// Check every field's domain (a struct built by hand bypasses [`Params::set`]).
    pub fn validate_fields(&self) -> Result<(), ParamError> {
        for spec in PARAMS {
            let v = (spec.read)(self);
            if !spec.domain.contains(v) {
                return Err(ParamError::OutOfDomain {
                    key: spec.key,
                    value: v,
                    expected: spec.domain.describe(),
                });
            }
        }
        Ok(())
    }

    /// The reduced mass `mM/(m + M)` of the relative motion, kg: the least mass any mode's
    /// relative motion has (the body on a sliding platform).
    pub fn reduced_mass(&self) -> f64 {
        self.m * self.big_m / (self.m + self.big_m)
    }

    /// The fastest natural angular frequency of the relative motion, `√((c + c1)/μ)` with the
    /// reduced mass μ (the restricting spring engaged, the platform sliding), rad/s.
    pub fn fastest_natural_frequency(&self) -> f64 {
        ((self.c + self.c1) / self.reduced_mass()).sqrt()
    }

    /// Whether the fastest natural time scale `1/Ω` ([`Params::fastest_natural_frequency`])
    /// spans at least [`RESOLUTION`] steps of the clock at `t_end`. The error names the stiffer
    /// spring and the most it may be with these masses. Assumes valid fields.
    pub fn check_resolution(&self) -> Result<(), ParamError> {
        // The next double after t_end (> 0) is one unit of its last place up.
        let step = f64::from_bits(self.t_end.to_bits() + 1) - self.t_end;
        let least = RESOLUTION * step;
        let omega = self.fastest_natural_frequency();
        if 1.0 / omega >= least {
            return Ok(());
        }
        let mu = self.reduced_mass();
        let stiffness = self.c + self.c1;
        let (key, value, bound) = match self.furthest_towards_unresolved() {
            "t_end" => {
                // The clock's step at t is 2^(e − 52) for t in [2^e, 2^(e+1)): the longest
                // run keeps it at most 1/(RESOLUTION·Ω).
                let e = (1.0 / (RESOLUTION * omega)).log2().floor() + 52.0;
                let longest = e.exp2() * 2.0;
                (
                    "t_end",
                    self.t_end,
                    format!("less than {} s with these springs and masses", Sig(longest)),
                )
            }
            mass @ ("m" | "M") => {
                // μ = mM/(m + M) at least stiffness·least²: for m, m ≥ μ_min·M/(M − μ_min).
                let mu_min = stiffness * least * least;
                let (value, other) = if mass == "m" {
                    (self.m, self.big_m)
                } else {
                    (self.big_m, self.m)
                };
                let bound = if other > mu_min {
                    format!(
                        "at least {} kg with these springs and t_end",
                        Sig(mu_min * other / (other - mu_min))
                    )
                } else {
                    "softer springs, heavier masses or a shorter run".to_string()
                };
                (mass, value, bound)
            }
            spring => {
                let (value, other) = if spring == "c1" {
                    (self.c1, self.c)
                } else {
                    (self.c, self.c1)
                };
                let most = mu / (least * least) - other;
                let bound = if most > 0.0 {
                    format!("at most {} N/m with these masses and t_end", Sig(most))
                } else {
                    "softer springs, heavier masses or a shorter run".to_string()
                };
                (spring, value, bound)
            }
        };
        Err(ParamError::Combination {
            key,
            value,
            expected: format!(
                "{bound}: the fastest vibration, √((c + c1)/μ) with the reduced mass \
                 μ = mM/(m + M) = {} kg, would have a time scale of {} s, shorter than \
                 {RESOLUTION:e} steps of the run's clock at t_end = {} s ({} s each)",
                Sig(mu),
                Sig(1.0 / omega),
                Num(self.t_end),
                Sig(step)
            ),
        })
    }

    /// The parameter whose departure from the paper's data most shortens the fastest time
    /// scale against the clock's step: by the factor each contributes to `RESOLUTION·step·Ω`
    /// (`√` of a stiffness's ratio, `√` of a mass's inverse ratio, t_end's ratio).
    fn furthest_towards_unresolved(&self) -> &'static str {
        let default = |key: &str| spec(key).expect("a key of the table").default;
        let factors = [
            ("c1", (self.c1 / default("c1")).sqrt()),
            ("c", (self.c / default("c")).sqrt()),
            ("m", (default("m") / self.m).sqrt()),
            ("M", (default("M") / self.big_m).sqrt()),
            ("t_end", self.t_end / default("t_end")),
        ];
        factors
            .iter()
            .fold(factors[0], |best, &f| if f.1 > best.1 { f } else { best })
            .0
    }

    /// Excitation period 2π/ω, s.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.omega
    }

    /// Engagement threshold of the restricting spring, `ratio·Δ`, m.
    pub fn gap(&self) -> f64 {
        self.ratio * self.delta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_input_data() {
        let p = Params::default();
        assert_eq!((p.m, p.big_m, p.c, p.c1), (0.25, 5.5, 100.0, 3000.0));
        assert_eq!(
            (p.force, p.omega, p.f1, p.f2, p.g),
            (100.0, 30.0, 0.17, 0.17, 9.81)
        );
        assert_eq!(p.gap(), 0.85 * 0.04);
        p.validate().unwrap();
    }

    #[test]
    fn set_and_get_round_trip_every_key() {
        let mut p = Params::default();
        for (i, key) in keys().enumerate() {
            let v = 0.5 + i as f64 * 0.01;
            p.set(key, v).unwrap();
            assert_eq!(p.get(key), Some(v), "{key}");
        }
    }

    #[test]
    fn bad_values_name_the_key() {
        let mut p = Params::default();
        for (key, v) in [
            ("m", 0.0),
            ("c", -1.0),
            ("ratio", 1.5),
            ("ratio", 0.0),
            ("omega", f64::NAN),
            ("F", f64::INFINITY),
        ] {
            let e = p.set(key, v).unwrap_err().to_string();
            assert!(e.contains(&format!("`{key}`")), "{e}");
        }
        let e = p.set("mass", 1.0).unwrap_err().to_string();
        assert!(e.contains("mass") && e.contains("omega"), "{e}");
    }

    #[test]
    fn a_stop_too_stiff_for_the_run_clock_is_refused_with_its_limit() {
        // μ = 0.25·5.5/5.75 kg; at t_end = 5 s the clock's step is 2^-50 s ≈ 8.9e-16 s, so
        // 1/Ω must be at least 8.9e-12 s: c + c1 ≤ μ/(8.9e-12 s)² ≈ 3.0e21 N/m.
        let mu = 0.25 * 5.5 / 5.75;
        let step = 2f64.powi(-50);
        let most = mu / (RESOLUTION * step).powi(2) - 100.0;
        assert!((most / 3.0e21 - 1.0).abs() < 0.02, "{most:e}");
        let p = Params {
            c1: most * 0.999,
            ..Params::default()
        };
        p.validate().unwrap();
        let p = Params {
            c1: most * 1.001,
            ..Params::default()
        };
        let e = p.validate().unwrap_err();
        let text = e.to_string();
        assert!(
            matches!(e, ParamError::Combination { key: "c1", .. })
                && text.contains("at most 3.031e21 N/m"),
            "{text}"
        );
        // A shorter run has a finer clock: the same stop is allowed over 1 s.
        Params { t_end: 1.0, ..p }.validate().unwrap();
        // The main spring, where it is the stiffer one; a body so light that no stiffness fits.
        let e = Params {
            c: 1e30,
            c1: 1.0,
            ..Params::default()
        }
        .validate()
        .unwrap_err();
        assert!(matches!(e, ParamError::Combination { key: "c", .. }), "{e}");
        // A body far lighter than the paper's is named, with the least mass that fits.
        let e = Params {
            m: 1e-30,
            ..Params::default()
        }
        .validate()
        .unwrap_err();
        assert!(matches!(e, ParamError::Combination { key: "m", .. }), "{e}");
        // μ_min = 3100 N/m·(1e4·2^-50 s)² ≈ 2.45e-19 kg.
        assert!(e.to_string().contains("at least 2.445e-19 kg"), "{e}");
        // A run far longer than the paper's is named, with the longest that fits: at
        // t_end = 1e10 s the step is 2^-19 s; 1/(1e4·Ω) = 8.78e-7 s allows 2^-21 s, which
        // holds up to t_end < 2^32 s.
        let e = Params {
            t_end: 1e10,
            ..Params::default()
        };
        let e = e.validate().unwrap_err();
        assert!(
            matches!(e, ParamError::Combination { key: "t_end", .. }),
            "{e}"
        );
        assert!(e.to_string().contains("less than 4.295e9 s"), "{e}");
        Params {
            t_end: 4.29e9,
            ..Params::default()
        }
        .validate()
        .unwrap();
        // The paper's data is far inside: 1/Ω = 8.8 ms.
        assert!(1.0 / Params::default().fastest_natural_frequency() > 8e-3);
    }
}
