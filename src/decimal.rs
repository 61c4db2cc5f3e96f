//! Numbers with a fixed count of decimals, the same text as `format!("{v:.N}")`, for the
//! CSV logs that write tens of numbers per control cycle.
//!
//! `core::fmt` prints a fixed count of decimals through its exact (big-number) mode, about
//! 1,500 instructions a number. Nearly every number can instead be scaled by `10^N` in
//! floating point and rounded: the product is off from the exact one by at most half an ulp,
//! which only matters when the exact product lies that close to a rounding tie. Those rare
//! numbers (and huge or non-finite ones) go through `core::fmt`, so the text is always
//! exactly what `{:.N}` prints.

use std::fmt::Write as _;

/// Most decimals [`push_fixed`] handles on its fast path; more go through `core::fmt`.
const MAX_FAST_DECIMALS: usize = 9;

/// Appends `v` with exactly `decimals` decimals to `out`, as `write!(out, "{v:.decimals$}")`
/// does (ties to even on the exact binary value, `-` for every negative value and `-0`).
pub fn push_fixed(out: &mut String, v: f64, decimals: usize) {
    if !push_fast(out, v, decimals) {
        let _ = write!(out, "{v:.decimals$}");
    }
}

/// The fast path of [`push_fixed`]; false (with nothing written) where it cannot be sure.
fn push_fast(out: &mut String, v: f64, decimals: usize) -> bool {
    if decimals > MAX_FAST_DECIMALS || !v.is_finite() {
        return false;
    }
    // `decimals` is at most 9, so the scale is an exact power of ten.
    let scale_int = 10u64.pow(decimals as u32);
    let scale = scale_int as f64;
    let p = v.abs() * scale;
    // Below 2^52 every f64 has an exact integer part and `p - floor(p)` is exact.
    if p >= 4_503_599_627_370_496.0 {
        return false;
    }
    let whole = p.floor();
    let frac = p - whole;
    // The exact product differs from `p` by at most half an ulp of `p`, at most
    // `p * 2^-53`; with a margin of four times that (and a floor for tiny `p`), a fraction
    // this far from one half rounds the same way as the exact product.
    let margin = p * (4.0 * f64::EPSILON) + f64::MIN_POSITIVE;
    if (frac - 0.5).abs() <= margin {
        return false;
    }
    // `whole` is an integer below 2^52, so the conversion is exact.
    let n = whole as u64 + u64::from(frac > 0.5);
    if v.is_sign_negative() {
        out.push('-');
    }
    let mut digits = itoa::Buffer::new();
    out.push_str(digits.format(n / scale_int));
    if decimals > 0 {
        out.push('.');
        let frac_digits = digits.format(n % scale_int);
        for _ in frac_digits.len()..decimals {
            out.push('0');
        }
        out.push_str(frac_digits);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn fast(v: f64, d: usize) -> String {
        let mut s = String::new();
        push_fixed(&mut s, v, d);
        s
    }

    #[test]
    fn ties_signs_and_edges_print_as_core_fmt_does() {
        let cases = [
            0.0, -0.0, 0.03125, -0.03125, 0.00005, -0.00001, 0.5, 1.5, 2.5, 9.99995, 0.99999,
            1e-300, -1e-300, 123456.78905, 4.5e15, 1e300, f64::MAX, f64::MIN_POSITIVE,
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY,
        ];
        for v in cases {
            for d in 0..=12 {
                assert_eq!(fast(v, d), format!("{v:.d$}"), "{v:e} with {d} decimals");
            }
        }
    }

    #[test]
    fn the_fast_path_takes_ordinary_trace_numbers() {
        let mut s = String::new();
        assert!(push_fast(&mut s, 300.0027, 4));
        assert_eq!(s, "300.0027");
        s.clear();
        assert!(push_fast(&mut s, -0.7295, 4));
        assert_eq!(s, "-0.7295");
    }

    proptest! {
        #[test]
        fn any_number_prints_as_core_fmt_does(bits in any::<u64>(), d in 0usize..12) {
            let v = f64::from_bits(bits);
            prop_assert_eq!(fast(v, d), format!("{v:.d$}"));
        }

        #[test]
        fn numbers_of_trace_size_print_as_core_fmt_does(v in -2000.0f64..2000.0, d in 0usize..10) {
            prop_assert_eq!(fast(v, d), format!("{v:.d$}"));
        }

        #[test]
        fn numbers_next_to_ties_print_as_core_fmt_does(k in -10_000_000i64..10_000_000, d in 1usize..7, ulps in -3i64..=3) {
            // k + 1/2 units of the last decimal, moved by a few ulps either way.
            let tie = (k as f64 + 0.5) / 10f64.powi(d as i32);
            let v = f64::from_bits((tie.to_bits() as i64 + ulps) as u64);
            prop_assert_eq!(fast(v, d), format!("{v:.d$}"));
        }
    }
}
