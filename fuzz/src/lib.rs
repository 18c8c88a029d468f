//! What the fuzz targets share: the input as text, the robots to parse against, and the checks
//! every parser's result must pass. A failed check panics, which libFuzzer reports as a crash
//! with the input that caused it.

use vibrobot_core::robots;
use vibrobot_core::Params;

/// The input as UTF-8 text; `None` (the input is skipped) where it is not: the command line
/// and the file readers take UTF-8 only.
pub fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// Every robot of the library with its defaults: a parser that takes a robot's parameters is
/// run against each, since keys and domains differ between robots.
pub fn robots() -> impl Iterator<Item = Params> {
    robots::all().map(Params::new)
}

/// The key an argument `KEY=…` names, trimmed, where it names one (text before the first `=`,
/// not blank).
pub fn given_key(arg: &str) -> Option<&str> {
    let (key, _) = arg.split_once('=')?;
    let key = key.trim();
    (!key.is_empty()).then_some(key)
}

/// An error message: not empty, and naming `needle` (the key or the file) where one is given.
pub fn check_message(message: &str, needle: Option<&str>, input: &str) {
    assert!(
        !message.trim().is_empty(),
        "empty error message for {input:?}"
    );
    if let Some(needle) = needle {
        assert!(
            message.contains(needle),
            "the error for {input:?} does not name `{needle}`: {message}"
        );
    }
}

/// `value` is finite and allowed for `key` of `base`'s robot.
pub fn check_value(base: &Params, key: &str, value: f64, input: &str) {
    assert!(
        value.is_finite(),
        "{input:?} gave `{key}` = {value}, not finite"
    );
    let mut probe = *base;
    if let Err(e) = probe.set(key, value) {
        panic!("{input:?} gave `{key}` = {value}, outside its domain: {e}");
    }
}

/// Every field of `p` finite and inside its domain.
pub fn check_params(p: &Params, input: &str) {
    for (spec, v) in p.iter() {
        assert!(
            spec.domain.contains(v),
            "{input:?} gave `{}` = {v}, outside its domain ({})",
            spec.key,
            spec.domain.describe()
        );
    }
}
