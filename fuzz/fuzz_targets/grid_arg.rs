//! `--grid KEY=START:STOP:COUNT` ([`Axis::parse`]) over every robot, and `--shard I/N`
//! ([`Shard::parse`]) in both layouts, on the same text.
//!
//! Checks: no panic; an axis holds finite values inside the key's domain (its ends and values
//! between them), at least one, and reads back from its own `--grid` form; a shard has
//! `I < N` and numbers each point of a small grid once; an error has a message that names
//! the argument's key.

#![no_main]

use libfuzzer_sys::fuzz_target;
use vibrobot_core::study::sweep::{Axis, Layout, Shard};
use vibrobot_fuzz::{check_message, check_value, given_key, robots, text};

fuzz_target!(|data: &[u8]| {
    let Some(spec) = text(data) else { return };
    for base in robots() {
        match Axis::parse(&base, spec) {
            Ok(axis) => {
                let n = axis.len();
                assert!(n >= 1, "{spec:?}: an axis without values");
                // The ends, and values between them: a sweep runs every one.
                for i in [0, 1, n / 2, n.saturating_sub(2), n - 1] {
                    if i < n {
                        check_value(&base, axis.key, axis.value(i), spec);
                    }
                }
                let again = Axis::parse(&base, &axis.to_string());
                assert_eq!(again.as_ref(), Ok(&axis), "{spec:?} does not read back");
            }
            Err(e) => {
                check_message(&e.to_string(), given_key(spec), spec);
                assert!(!e.field().is_empty(), "{spec:?}: no field named");
            }
        }
    }
    for layout in [Layout::Interleaved, Layout::Contiguous] {
        match Shard::parse(spec, layout) {
            Ok(shard) => {
                assert!(shard.count >= 1 && shard.index < shard.count, "{spec:?}");
                for total in [0, 1, 7, 100] {
                    let len = shard.len(total);
                    let indices: Vec<u64> = shard.indices(total).collect();
                    assert_eq!(indices.len() as u64, len, "{spec:?} of {total}");
                    assert!(indices.iter().all(|&i| i < total), "{spec:?} of {total}");
                    assert!(indices.windows(2).all(|w| w[0] < w[1]), "{spec:?}");
                }
            }
            Err(e) => check_message(&e.to_string(), None, spec),
        }
    }
});
