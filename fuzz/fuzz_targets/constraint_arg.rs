//! `--constraint KEY<=VALUE` / `KEY>=VALUE` ([`Constraint`]'s `FromStr`), and the same text as
//! `--objective NAME` ([`Objective::parse`]).
//!
//! Checks: no panic; a constraint has a finite bound that it holds at, and reads back from its
//! own form; an error has a message that names the constrained name where one is given.

#![no_main]

use libfuzzer_sys::fuzz_target;
use vibrobot_core::study::optimize::{Constraint, Objective, Quantity};
use vibrobot_fuzz::{check_message, text};

fuzz_target!(|data: &[u8]| {
    let Some(spec) = text(data) else { return };
    match spec.parse::<Constraint>() {
        Ok(c) => {
            assert!(c.bound.is_finite(), "{spec:?}: bound {}", c.bound);
            assert_eq!(c.violation(c.bound), 0.0, "{spec:?}: violated at its bound");
            let again = c.to_string().parse::<Constraint>();
            assert_eq!(again.as_ref(), Ok(&c), "{spec:?} does not read back");
        }
        Err(e) => {
            let name = spec
                .split_once("<=")
                .or_else(|| spec.split_once(">="))
                .map(|(n, _)| n.trim())
                .filter(|n| !n.is_empty());
            check_message(&e.to_string(), name, spec);
        }
    }
    match Objective::parse(spec, None) {
        Ok(o) => {
            assert_eq!(
                Quantity::parse(o.quantity.name()),
                Ok(o.quantity),
                "{spec:?}"
            );
        }
        Err(e) => check_message(&e.to_string(), Some(spec.trim()), spec),
    }
});
