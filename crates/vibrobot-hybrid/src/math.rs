//! Elementary functions that give the same bits on every target.
//!
//! `f64::exp`, `f64::sin` and the like call the platform's math library: glibc on Linux, a
//! different implementation on `wasm32-unknown-unknown`, and they differ in the last bit for a
//! few per cent of arguments. A run's events and measurements then differ between the command
//! line and the browser app (8e-11 of the mean speed and a different step count were seen on
//! the electromagnetic robot). Every run's arithmetic therefore takes its exponentials, powers
//! and trigonometric functions from here: the `libm` crate (musl's algorithms in Rust, correctly
//! rounded to within an ulp), and this crate's own [`crate::trig::sin_cos`] kernel where the
//! argument is in its range. Square roots are IEEE operations, exact everywhere, and stay
//! `f64::sqrt`. Tests and reference solutions may use `std`'s functions.

/// `eˣ`.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `xʸ`.
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// The cube root.
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}

/// `log₂ x`.
#[inline]
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// `2ˣ`.
#[inline]
pub fn exp2(x: f64) -> f64 {
    libm::exp2(x)
}

/// `sin x`.
#[inline]
pub fn sin(x: f64) -> f64 {
    crate::trig::sin_cos(x).0
}

/// `cos x`.
#[inline]
pub fn cos(x: f64) -> f64 {
    crate::trig::sin_cos(x).1
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    crate::trig::sin_cos(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The functions agree with the platform's to within an ulp or two (they are not meant to
    /// be bit-equal to it: they are meant to be the same on every platform).
    #[test]
    fn they_agree_with_the_platforms_functions_to_an_ulp() {
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
        for k in 0..2000 {
            let x = -40.0 + 0.0401 * k as f64;
            assert!(close(exp(x / 4.0), (x / 4.0).exp()), "exp {x}");
            assert!(close(sin(x * 1e3), (x * 1e3).sin()) || (x * 1e3).sin().abs() < 1e-12);
            assert!(close(cos(x), x.cos()) || x.cos().abs() < 1e-12, "cos {x}");
            assert!(close(pow(x.abs(), 1.5), x.abs().powf(1.5)), "pow {x}");
            assert!(close(cbrt(x), x.cbrt()), "cbrt {x}");
        }
        assert_eq!(exp2(-3.0), 0.125);
        assert_eq!(log2(1024.0), 10.0);
    }
}
