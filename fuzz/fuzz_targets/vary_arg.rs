//! `--vary KEY=LO:HI` ([`Range::parse`]) over every robot.
//!
//! Checks: no panic; a range has finite bounds `LO < HI`, a finite width `HI - LO` (the search
//! steps by fractions of it), and values inside the key's domain at both ends and between
//! them; it reads back from its own form; an error has a message that names the argument's
//! key.

#![no_main]

use libfuzzer_sys::fuzz_target;
use vibrobot_core::study::optimize::Range;
use vibrobot_fuzz::{check_message, check_value, given_key, robots, text};

fuzz_target!(|data: &[u8]| {
    let Some(spec) = text(data) else { return };
    for base in robots() {
        match Range::parse(&base, spec) {
            Ok(range) => {
                assert!(range.lo < range.hi, "{spec:?}: {range}");
                check_value(&base, range.key, range.lo, spec);
                check_value(&base, range.key, range.hi, spec);
                // The search's points are `lo + z·(hi - lo)`, z in [0, 1].
                let width = range.hi - range.lo;
                assert!(width.is_finite(), "{spec:?}: HI - LO = {width}");
                for z in [0.25, 0.5, 0.75] {
                    check_value(&base, range.key, range.lo + z * width, spec);
                }
                let again = Range::parse(&base, &range.to_string());
                assert_eq!(again.as_ref(), Ok(&range), "{spec:?} does not read back");
            }
            Err(e) => check_message(&e.to_string(), given_key(spec), spec),
        }
    }
});
