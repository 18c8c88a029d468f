//! Whole-number options (`--max-steps 1e8`, `--budget 400`): clap's own parser takes digits
//! only, while the help and the messages write large counts as `1e8`.

/// `text` as a whole number of type `T`: digits (`100000000`) or a number in scientific
/// notation whose value is whole (`1e8`, `2.5e3`), from 0 to `T`'s largest value. The error
/// says what is allowed.
pub fn count<T: Count>(text: &str) -> Result<T, String> {
    let expected = || "expected a whole number >= 0, in digits or as 1e8".to_string();
    let value: u64 = match text.trim().parse::<u64>() {
        Ok(v) => v,
        Err(_) => {
            let v: f64 = text.trim().parse().map_err(|_| expected())?;
            // `u64::MAX as f64` is 2^64, one past the largest u64: strictly below it.
            if !(v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < u64::MAX as f64) {
                return Err(expected());
            }
            v as u64
        }
    };
    let too_large = || format!("expected a whole number from 0 to {}", T::LARGEST);
    if value > T::LARGEST {
        return Err(too_large());
    }
    T::try_from(value).map_err(|_| too_large())
}

/// `text` as a worker count (`--threads`): a whole number from 1 to
/// [`vibrobot_core::study::MAX_THREADS`]; the error says so whatever was wrong (a negative
/// number used to be told "a whole number >= 0", and then 0 was refused).
pub fn threads(text: &str) -> Result<usize, String> {
    let max = vibrobot_core::study::MAX_THREADS;
    let expected = || format!("expected 1 to {max} worker threads");
    match count::<usize>(text) {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(expected()),
    }
}

/// A type of count: its largest value as a `u64`.
pub trait Count: TryFrom<u64> {
    /// `Self::MAX`.
    const LARGEST: u64;
}

impl Count for u32 {
    const LARGEST: u64 = u32::MAX as u64;
}

impl Count for u64 {
    const LARGEST: u64 = u64::MAX;
}

impl Count for usize {
    const LARGEST: u64 = usize::MAX as u64;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_take_digits_and_whole_scientific_numbers() {
        assert_eq!(count::<u64>("100000000"), Ok(100_000_000));
        assert_eq!(count::<u64>("1e8"), Ok(100_000_000));
        assert_eq!(count::<u64>("2.5e3"), Ok(2500));
        assert_eq!(count::<u32>("0"), Ok(0));
        assert_eq!(count::<u32>("4294967295"), Ok(u32::MAX));
        for bad in ["-1", "1.5", "1e-3", "nan", "inf", "", "ten"] {
            let e = count::<u32>(bad).unwrap_err();
            assert!(
                e.contains("a whole number >= 0, in digits or as 1e8"),
                "{bad}: {e}"
            );
        }
        for bad in ["4294967296", "1e10"] {
            let e = count::<u32>(bad).unwrap_err();
            assert!(
                e.contains("a whole number from 0 to 4294967295"),
                "{bad}: {e}"
            );
        }
        assert!(count::<u64>("1e20").is_err());
        // A worker count: 1 to 1024, and one message for every other text.
        assert_eq!(threads("2"), Ok(2));
        assert_eq!(threads("1024"), Ok(1024));
        for bad in ["-1", "0", "1025", "1e20", "two", "1.5"] {
            assert_eq!(
                threads(bad),
                Err("expected 1 to 1024 worker threads".to_string()),
                "{bad}"
            );
        }
        assert_eq!(count::<u64>("18446744073709551615"), Ok(u64::MAX));
    }
}
