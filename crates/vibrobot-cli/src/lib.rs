//! The input readers of the `vibrobot` command line, as a library so that they can be tested
//! and fuzzed on their own (`fuzz/`): scenario files and `--set` overrides ([`scenario`]),
//! schedule files ([`schedule_file`]) and the size-limited file read both use
//! ([`input_file`]), with the whole-number options ([`count`]) that the scenario's shared
//! options parse. Everything else of the command line lives in the binary (`main.rs`).

pub mod count;
pub mod input_file;
pub mod scenario;
pub mod schedule_file;
