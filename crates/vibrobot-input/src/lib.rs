//! The readers of vibrobot's user input, apart from the command line so that they can be
//! tested and fuzzed on their own (`fuzz/`) without building the command line's dependencies:
//! scenario files and `--set` overrides ([`scenario`]), schedule files ([`schedule_file`]) and
//! the size-limited file read both use ([`input_file`]), with the whole-number options
//! ([`count`]). The command line (`vibrobot-cli`) holds the clap arguments that call them.

pub mod count;
pub mod input_file;
pub mod scenario;
pub mod schedule_file;
