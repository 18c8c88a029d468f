//! A scenario file ([`assemble_text`], the text `assemble` reads from the file), with no
//! `--set` and no `--model`: the file's `model` picks the robot.
//!
//! Checks: no panic; the parameters are finite and inside their domains, and hold each number
//! the file gave; an error has a message that names the file. Inputs past the size the CLI
//! reads ([`MAX_INPUT_BYTES`]) are skipped: the file reader refuses them before parsing.

#![no_main]

use libfuzzer_sys::fuzz_target;
use vibrobot_fuzz::{check_message, check_params, text};
use vibrobot_input::input_file::MAX_INPUT_BYTES;
use vibrobot_input::scenario::{assemble_text, MODEL_KEY};

const PATH: &str = "fuzz.toml";

fuzz_target!(|data: &[u8]| {
    if data.len() as u64 > MAX_INPUT_BYTES {
        return;
    }
    let Some(input) = text(data) else { return };
    match assemble_text(input, PATH, &[], None) {
        Ok(p) => {
            check_params(&p, input);
            let table: toml::Table = input.parse().expect("assembled, so TOML");
            for (key, value) in table.iter().filter(|(k, _)| *k != MODEL_KEY) {
                let v = match value {
                    toml::Value::Float(f) => *f,
                    toml::Value::Integer(i) => *i as f64,
                    other => panic!("{input:?}: `{key}` = {other} assembled"),
                };
                assert_eq!(p.get(key), Some(v), "{input:?}: `{key}`");
            }
        }
        Err(e) => check_message(&e.to_string(), Some(PATH), input),
    }
});
