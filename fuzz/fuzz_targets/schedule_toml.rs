//! A schedule file ([`schedule_file::parse`], the text `--schedule FILE` reads).
//!
//! Checks: no panic; a schedule has at least one stage, its ends finite and increasing from
//! after 0, its `F` and `omega` inside their domains; an error has a message that names the
//! file. Inputs past the size the CLI reads ([`MAX_INPUT_BYTES`]) are skipped.

#![no_main]

use libfuzzer_sys::fuzz_target;
use vibrobot_core::params::DRIVE_DOMAINS;
use vibrobot_fuzz::{check_message, text};
use vibrobot_input::input_file::MAX_INPUT_BYTES;
use vibrobot_input::schedule_file;

const PATH: &str = "fuzz.toml";

fuzz_target!(|data: &[u8]| {
    if data.len() as u64 > MAX_INPUT_BYTES {
        return;
    }
    let Some(input) = text(data) else { return };
    match schedule_file::parse(input, PATH) {
        Ok(schedule) => {
            let stages = schedule.stages();
            assert!(!stages.is_empty(), "{input:?}: no stage");
            let mut previous = 0.0;
            for s in stages {
                assert!(
                    s.until.is_finite() && s.until > previous,
                    "{input:?}: until {} after {previous}",
                    s.until
                );
                previous = s.until;
                for (key, domain) in DRIVE_DOMAINS {
                    let value = match key {
                        "F" => s.force,
                        "omega" => s.omega,
                        _ => None,
                    };
                    if let Some(v) = value {
                        assert!(domain.contains(v), "{input:?}: `{key}` = {v}");
                    }
                }
            }
        }
        Err(e) => check_message(&e.to_string(), Some(PATH), input),
    }
});
