//! `--set KEY=VALUE` ([`parse_set`], then [`assemble`] without a file) for every robot: each
//! line of the input is one `--set` argument (at most 8), so that a key set twice is reached.
//!
//! Checks: no panic; the assembled parameters are finite and inside their domains, and hold
//! the value each `--set` gave; an error has a message that names a given key (or the
//! argument, where it has none).

#![no_main]

use libfuzzer_sys::fuzz_target;
use vibrobot_fuzz::{check_message, check_params, robots, text};
use vibrobot_input::scenario::{assemble, parse_set};

fuzz_target!(|data: &[u8]| {
    let Some(input) = text(data) else { return };
    let sets: Vec<String> = input.split('\n').take(8).map(str::to_string).collect();
    for s in &sets {
        if let Ok((key, _)) = parse_set(s) {
            assert!(!key.is_empty() && key == key.trim(), "{s:?}: key {key:?}");
        }
    }
    for base in robots() {
        let model = base.robot().name();
        match assemble(None, &sets, Some(model)) {
            Ok(p) => {
                check_params(&p, input);
                for s in &sets {
                    let (key, value) = parse_set(s).expect("assembled, so KEY=VALUE");
                    let v: f64 = value.trim().parse().expect("assembled, so a number");
                    assert_eq!(p.get(key), Some(v), "{s:?} for {model}");
                }
            }
            Err(e) => {
                let message = e.to_string();
                let named = sets.iter().any(|s| match parse_set(s) {
                    Ok((key, _)) => message.contains(key),
                    Err(_) => message.contains(s.as_str()),
                });
                check_message(&message, None, input);
                assert!(
                    named,
                    "the error for {input:?} names no argument: {message}"
                );
            }
        }
    }
});
