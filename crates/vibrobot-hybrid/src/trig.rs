//! `sin` and `cos` together, inline, for the closed-form segments' hot loop.
//!
//! The platform's `sin_cos` is a library call that handles every argument; the closed forms
//! evaluate it twice per guard evaluation on moderate arguments (drive phase `ω·t`, mode phase
//! `Ω·τ`). This is fdlibm's algorithm (also in musl and FreeBSD's msun) for `|x| < 2^19·π/2`:
//! Cody–Waite reduction by π/2, then the `__kernel_sin` / `__kernel_cos` minimax polynomials on
//! `[−π/4, π/4]`. Larger or non-finite arguments go to the platform's `sin_cos`.
//!
//! The reduction is fdlibm's first pass alone, in two parts (`π/2 = PIO2_1 + PIO2_1T`), without
//! the third part that fdlibm adds where the reduced argument cancels to far below 1. The
//! missing part and the rounding of `f·PIO2_1T` leave at most about `2^−68` (`≈ 3.4e−21`, for
//! the largest multiple `f < 2^19`) in the reduced argument, so the absolute error stays that of
//! the polynomials, about an ulp of 1 (a test checks ≤ 2.3e−16 against `f64::sin_cos` on
//! millions of arguments), at about a dozen fewer instructions per call. The trade-off is the
//! relative error next to a zero of sin or cos at a large argument, where the result is itself
//! tiny: there it is that absolute `≈ 3.4e−21` rather than an ulp of the result. The closed forms
//! need only the absolute error: they sum terms far larger than it.
//!
//! [`sin_cos2`] does two arguments at once, branch-free up to one range test, in straight-line
//! code that the compiler packs two lanes to a SIMD register (SSE2 on x86-64: `mulpd`, `addpd`,
//! integer masks for the quadrant). Its results are bit for bit those of [`sin_cos`] on each lane
//! (the same operations in the same order), so a caller can switch to it without changing any
//! number. `cargo bench -p vibrobot-core --bench trig` compares the two.

// The constants are written with fdlibm's published digits.
#![allow(clippy::excessive_precision)]

const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// Largest argument reduced here (fdlibm's "medium" range).
const MEDIUM: f64 = 823_549.6; // 2^19·π/2

/// sin on [−π/4, π/4] of `x + y` (`y` the tail of the reduced argument).
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// cos on [−π/4, π/4] of `x + y`.
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    one_minus + (((1.0 - one_minus) - hz) + (z * r - x * y))
}

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // Also takes NaN and infinities.
    if x.is_nan() || x.abs() >= MEDIUM {
        // Far from zero (and NaN, infinities): musl's reduction, the same on every target.
        return libm::sincos(x);
    }
    sin_cos_lane(x)
}

/// [`sin_cos`] for `|x| < MEDIUM` (also one lane of [`sin_cos2`]), branch-free: no `|x| < π/4`
/// shortcut (with `n = 0` the reduction returns `x` and a zero tail exactly), and the quadrant
/// applied by bit masks rather than a jump (whose mispredictions cost more than the whole
/// reduction when the quadrants vary).
#[inline(always)]
fn sin_cos_lane(x: f64) -> (f64, f64) {
    // k = 1.5·2^52 + n with the integer n in the low bits of the significand: `n & 3` is the
    // quadrant (also for n < 0, in two's complement), read without a float-to-int conversion.
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    let k = x * INV_PIO2 + SHIFTER;
    let n = k.to_bits();
    let f = k - SHIFTER;
    // Cody–Waite reduction in two parts: `f·PIO2_1` is exact (33 bits by at most 20) and so is
    // `r1`; `hi + lo` is `r1 − f·PIO2_1T` with its Fast2Sum tail.
    let r1 = x - f * PIO2_1;
    let w = f * PIO2_1T;
    let hi = r1 - w;
    let lo = (r1 - hi) - w;
    let s = kernel_sin(hi, lo).to_bits();
    let c = kernel_cos(hi, lo).to_bits();
    // Quadrant n: (s, c), (c, −s), (−s, −c), (−c, s). Swap when n is odd; sin changes sign
    // for n = 2, 3, cos for n = 1, 2.
    let swap = 0u64.wrapping_sub(n & 1);
    let sin = (s & !swap) | (c & swap);
    let cos = (c & !swap) | (s & swap);
    let sin_sign = (n & 2) << 62;
    let cos_sign = (n.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(sin ^ sin_sign),
        f64::from_bits(cos ^ cos_sign),
    )
}

/// Both lanes through the scalar [`sin_cos`] (NaN, infinities, `|x| ≥ 2^19·π/2`).
#[cold]
#[inline(never)]
fn sin_cos2_scalar(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let (s0, c0) = sin_cos(x[0]);
    let (s1, c1) = sin_cos(x[1]);
    ([s0, s1], [c0, c1])
}

/// `([sin x0, sin x1], [cos x0, cos x1])`: two [`sin_cos`] evaluated together, the lanes in
/// straight-line code that the compiler packs into SIMD registers (two `f64` per SSE2 register on
/// x86-64). Bit for bit the results of [`sin_cos`] on each lane. If either lane is NaN, infinite
/// or `|x| ≥ 2^19·π/2`, both go through the scalar path.
#[inline(always)]
pub fn sin_cos2(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    // `!(a < M)` is also true for NaN; `&` rather than `&&` keeps it one test.
    if !((x[0].abs() < MEDIUM) & (x[1].abs() < MEDIUM)) {
        return sin_cos2_scalar(x);
    }
    let (s0, c0) = sin_cos_lane(x[0]);
    let (s1, c1) = sin_cos_lane(x[1]);
    ([s0, s1], [c0, c1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_platform_sin_cos() {
        // Arguments spread over the ranges the closed forms use (|x| up to 1e5) and beyond.
        let mut rng = crate::test_rng::XorShift::new(0x9e37_79b9_7f4a_7c15);
        let mut worst = 0.0f64;
        for i in 0..2_000_000u64 {
            let unit = rng.unit();
            let scale = [1.0, 10.0, 1e3, 1e5, 1e7][(i % 5) as usize];
            let x = (unit * 2.0 - 1.0) * scale;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        // Both are within an ulp of the true values: they differ by at most ~2.2e-16.
        assert!(worst <= 2.3e-16, "largest difference {worst:e}");
        for x in [
            0.0,
            -0.0,
            1e-300,
            f64::MIN_POSITIVE,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
        ] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(
                (s - s0).abs() <= 2.3e-16 && (c - c0).abs() <= 2.3e-16,
                "{x}"
            );
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
    }

    /// Agrees with `f64::sin_cos` within `tol` and bit for bit with the scalar `sin_cos`.
    fn check_lane(x: f64, s: f64, c: f64, tol: f64) {
        let (s0, c0) = x.sin_cos();
        assert!(
            (s - s0).abs() <= tol && (c - c0).abs() <= tol,
            "x = {x:e}: ({s:e}, {c:e}) against ({s0:e}, {c0:e})"
        );
        let (s1, c1) = sin_cos(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (s1.to_bits(), c1.to_bits()),
            "x = {x:e}"
        );
    }

    #[test]
    fn two_lanes_agree_with_the_platform_and_with_sin_cos() {
        // Each lane draws its own argument and its own scale, so the lanes take different
        // quadrants and one or both may fall outside the reduced range.
        let mut rng = crate::test_rng::XorShift::new(0x2545_f491_4f6c_dd1d);
        let mut worst = 0.0f64;
        let (mut reduced, mut mixed) = (0u32, 0u32);
        for _ in 0..1_000_000u32 {
            let mut x = [0.0; 2];
            for xi in &mut x {
                let r = rng.next_u64();
                let unit = crate::test_rng::XorShift::to_unit(r);
                let scale = [1.0, 10.0, 1e3, 1e5, 1e7][(r % 5) as usize];
                *xi = (unit * 2.0 - 1.0) * scale;
            }
            let in_range = x.map(|xi| xi.abs() < MEDIUM);
            reduced += u32::from(in_range[0] && in_range[1]);
            mixed += u32::from(in_range[0] != in_range[1]);
            let (s, c) = sin_cos2(x);
            for i in 0..2 {
                let (s0, c0) = x[i].sin_cos();
                worst = worst.max((s[i] - s0).abs()).max((c[i] - c0).abs());
                let (s1, c1) = sin_cos(x[i]);
                assert_eq!(
                    (s[i].to_bits(), c[i].to_bits()),
                    (s1.to_bits(), c1.to_bits()),
                    "x = {:e}",
                    x[i]
                );
            }
        }
        assert!(worst <= 2.3e-16, "largest difference {worst:e}");
        // Both paths taken many times.
        assert!(reduced > 500_000 && mixed > 100_000, "{reduced} {mixed}");
    }

    #[test]
    fn two_lanes_special_values() {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        let finite = [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 4.0, // subnormal
            -5e-324,                 // the smallest subnormal
            FRAC_PI_4,
            -FRAC_PI_4,
            FRAC_PI_2,
            PI,
            -PI,
            1.5 * PI,
            2.0 * PI,
            822_000.0 * FRAC_PI_2, // near the top of the reduced range
            MEDIUM,
            1e7,
            f64::MAX,
        ];
        let special = [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for &a in finite.iter().chain(&special) {
            for &b in finite.iter().chain(&special) {
                let (s, c) = sin_cos2([a, b]);
                for (x, s, c) in [(a, s[0], c[0]), (b, s[1], c[1])] {
                    if x.is_finite() {
                        check_lane(x, s, c, 2.3e-16);
                    } else {
                        assert!(s.is_nan() && c.is_nan(), "x = {x}: ({s}, {c})");
                    }
                }
            }
        }
        // sin keeps the sign of zero, cos(±0) = 1 exactly.
        let (s, c) = sin_cos2([-0.0, 0.0]);
        assert_eq!(s.map(f64::to_bits), [(-0.0f64).to_bits(), 0.0f64.to_bits()]);
        assert_eq!(c, [1.0, 1.0]);
        // Tiny arguments: sin x = x exactly.
        let (s, _) = sin_cos2([1e-300, -5e-324]);
        assert_eq!(s, [1e-300, -5e-324]);
    }
}
