//! Unit tests of identifiers, text escaping and number formatting.

use super::format::{self, comment_text, num, quaternion, string_literal};
use super::ident::{clean, fnv1a, is_legal, is_reserved, Namer, MAX_IDENT};

#[test]
fn reserved_words_are_rejected_in_any_case() {
    for w in ["ENDPROC", "endproc", "Retry", "TRYNEXT", "goto", "TRUE", "task", "ERRNO", "tool0"] {
        assert!(is_reserved(w), "{w}");
        assert!(!is_legal(w), "{w}");
    }
    assert!(is_legal("p_descend"));
    assert!(!is_legal("_x"));
    assert!(!is_legal("1x"));
    assert!(!is_legal(&"a".repeat(33)));
    assert!(is_legal(&"a".repeat(32)));
}

#[test]
fn clean_keeps_letters_digits_and_single_underscores() {
    assert_eq!(clean("back off"), "back_off");
    assert_eq!(clean("say \"hi\"; MoveL"), "say_hi_MoveL");
    assert_eq!(clean("\n!;"), "");
    assert_eq!(clean("Gehäuse 2"), "Geh_use_2");
}

#[test]
fn names_are_legal_unique_and_deterministic() {
    let long = "a".repeat(200);
    let mut n = Namer::new();
    let a = n.name("p_", &["Insert", "1", &long]);
    assert!(a.len() <= MAX_IDENT && is_legal(&a), "{a}");
    assert!(a.ends_with(&format!("{:08x}", fnv1a(&["Insert", "1", &long].join("\u{1f}")))), "{a}");
    // Same key, same name; a name that cleans to the same text gets a different one.
    assert_eq!(n.name("p_", &["Insert", "1", &long]), a);
    let b = n.name("p_", &["back off"]);
    let c = n.name("p_", &["back_off"]);
    assert_eq!(b, "p_back_off");
    assert_ne!(b.to_ascii_lowercase(), c.to_ascii_lowercase());
    assert!(is_legal(&c) && c.len() <= MAX_IDENT);
    // Case differences collide in RAPID.
    let d = n.name("p_", &["BACK_OFF"]);
    assert_ne!(d.to_ascii_lowercase(), b.to_ascii_lowercase());
    // A fresh namer gives the same names in the same order.
    let mut m = Namer::new();
    assert_eq!(m.name("p_", &["Insert", "1", &long]), a);
    // Keywords only ever appear behind a prefix, and a prefix that completes one is renamed.
    let mut k = Namer::new();
    let e = k.name("", &["ENDPROC"]);
    assert!(is_legal(&e), "{e}");
    let empty = k.name("r_", &["\n\"!"]);
    assert!(is_legal(&empty), "{empty}");
}

#[test]
fn part_lists_that_join_alike_are_different_keys() {
    // Plan and cell text may contain the characters a naive key would use as separators.
    let mut n = Namer::new();
    let joined = n.name("t_", &["a\u{1f}b"]);
    let split = n.name("t_", &["a", "b"]);
    let shifted = n.name("t_", &["a\u{1f}", "b"]);
    assert_ne!(joined.to_ascii_lowercase(), split.to_ascii_lowercase());
    assert_ne!(split.to_ascii_lowercase(), shifted.to_ascii_lowercase());
    assert_ne!(joined.to_ascii_lowercase(), shifted.to_ascii_lowercase());
    assert_eq!(n.name("t_", &["a", "b"]), split);
}

#[test]
fn reserved_names_stay_taken() {
    let mut n = Namer::new();
    n.reserve("n_state");
    let s = n.name("n_", &["STATE"]);
    assert_ne!(s.to_ascii_lowercase(), "n_state");
    assert!(is_legal(&s));
}

#[test]
fn comments_and_strings_cannot_break_out() {
    let evil = "a\"b\\c\nENDPROC\r\n! x; \u{7f}é";
    let c = comment_text(evil);
    assert!(!c.contains(['"', '\\', '\n', '\r']), "{c}");
    assert!(c.is_ascii());
    assert_eq!(c, "a'b/c ENDPROC ! x; ??");
    let s = string_literal(evil);
    assert!(s.starts_with('"') && s.ends_with('"'));
    assert_eq!(s.matches('"').count(), 2);
    let long = string_literal(&"y".repeat(500));
    assert_eq!(long.len(), 80 + 2);
    assert!(long.ends_with("...\""));
    assert!(comment_text(&"z".repeat(500)).len() <= format::MAX_COMMENT_TEXT);
}

#[test]
fn numbers_have_no_exponent_and_no_negative_zero() {
    assert_eq!(num(1.0), "1");
    assert_eq!(num(-0.0), "0");
    assert_eq!(num(-0.0000001), "0");
    assert_eq!(num(0.8), "0.8");
    assert_eq!(num(-12.3456789), "-12.345679");
    assert_eq!(num(1e12), "1000000000000");
}

#[test]
fn the_fast_number_path_prints_what_rounding_to_six_decimals_prints() {
    // Plan-like values (mm, deg, N with a few decimals), sums that are not exact, values at
    // the 6-decimal boundary, large and tiny ones.
    let mut values = vec![0.1 + 0.2, 1.0 / 3.0, 2.5e-7, 5e-7, 4.9999995e-7, 0.0000015, 999_999_999.5, 123_456_789.123_456_7, -0.000_000_4];
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    for i in -20_000i32..20_000 {
        values.push(f64::from(i) / 1000.0);
        values.push(f64::from(i) * 0.05 - 0.3);
        // A fixed xorshift sequence of doubles over many magnitudes.
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let mant = (x >> 11) as f64 / (1u64 << 53) as f64;
        values.push((mant - 0.5) * 10f64.powi((i.rem_euclid(24)) - 12));
    }
    for v in values {
        assert_eq!(num(v), format::fixed(v, 6, true), "{v:e}");
    }
}

#[test]
fn quaternions_are_normalized_scalar_first_with_eight_decimals() {
    // 90 degrees about z.
    let rz = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    let q = quaternion(&rz);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for (a, b) in q.iter().zip([h, 0.0, 0.0, h]) {
        assert!((a - b).abs() < 1e-12, "{q:?}");
    }
    assert_eq!(format::orient(q), "[0.70710678,0.00000000,0.00000000,0.70710678]");
    // A slightly scaled, non-orthonormal matrix still gives a unit quaternion.
    let off = [[0.0, -1.02, 0.0], [0.99, 0.0, 0.01], [0.0, 0.0, 1.01]];
    let q = quaternion(&off);
    let n: f64 = q.iter().map(|x| x * x).sum();
    assert!((n - 1.0).abs() < 1e-12);
    // q1 >= 0: the same rotation is written one way.
    let x180 = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
    assert_eq!(format::orient(quaternion(&x180)), "[0.00000000,1.00000000,0.00000000,0.00000000]");
}

#[test]
fn euler_zyx_matches_the_thesis_convention() {
    // rz = 90: x axis onto y.
    let m = format::euler_zyx(0.0, 0.0, 90.0);
    assert!((m[1][0] - 1.0).abs() < 1e-12 && m[0][0].abs() < 1e-12);
    // rx = 180, rz = 180 is a half turn about y.
    let q = quaternion(&format::euler_zyx(180.0, 0.0, 180.0));
    assert!((q[2].abs() - 1.0).abs() < 1e-9, "{q:?}");
}

#[test]
fn robtargets_carry_conf_and_unused_external_axes() {
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    assert_eq!(
        format::robtarget([1.5, -2.0, 3.0], &id, [0, -1, 0, 4], None),
        "[[1.5,-2,3],[1.00000000,0.00000000,0.00000000,0.00000000],[0,-1,0,4],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]"
    );
    assert_eq!(format::extax(Some(-135.0)), "[-135,9E+09,9E+09,9E+09,9E+09,9E+09]");
}

#[test]
fn source_map_lookup_finds_the_innermost_region() {
    use super::map::{MapEntry, Origin, SourceMap};
    let e = |s, e, state: Option<&str>| MapEntry {
        module: "M".into(),
        start_line: s,
        end_line: e,
        origin: Origin { state: state.map(super::map::Text::from), ..Origin::default() },
    };
    let m = SourceMap { entries: vec![e(10, 40, None), e(12, 20, Some("descend"))] };
    assert_eq!(m.lookup("M", 15).and_then(|r| r.origin.state.as_deref()), Some("descend"));
    assert_eq!(m.lookup("M", 30).map(|r| r.start_line), Some(10));
    assert!(m.lookup("M", 41).is_none());
    assert!(m.lookup("Other", 15).is_none());
}

/// Regions as the emitter nests them: a region, split into parts, each part a region of
/// its own or a gap, recursively; widths and depths from `seed`.
fn nested_regions(seed: &[u8], module: &str, start: usize, end: usize, depth: usize, out: &mut Vec<super::map::MapEntry>, k: &mut usize) {
    use super::map::{MapEntry, Origin, Text};
    let next = |k: &mut usize| {
        *k += 1;
        usize::from(seed[*k % seed.len()])
    };
    out.push(MapEntry { module: module.into(), start_line: start, end_line: end, origin: Origin { state: Some(Text::from(format!("{start}-{end}-{}", out.len()))), ..Origin::default() } });
    if depth == 0 || end <= start + 1 {
        return;
    }
    let mut at = start + next(k) % 2;
    while at <= end {
        let width = 1 + next(k) % (end - start);
        let stop = (at + width - 1).min(end);
        if next(k) % 3 != 0 {
            nested_regions(seed, module, at, stop, depth - 1, out, k);
        }
        at = stop + 1 + next(k) % 2;
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 200, ..Default::default() })]

    /// The index answers every line as the linear look-up does: on nested regions (the
    /// indexed path, with regions repeated exactly as an emitted block and its state may
    /// be) and on arbitrary ones (the fallback).
    #[test]
    fn source_map_index_agrees_with_lookup(seed in proptest::collection::vec(proptest::prelude::any::<u8>(), 1..64), crossing in proptest::collection::vec((0usize..60, 0usize..60), 0..12), repeat in 0usize..4) {
        use super::map::SourceMap;
        let mut entries = Vec::new();
        let mut k = 0;
        nested_regions(&seed, "M", 1, 50, 4, &mut entries, &mut k);
        nested_regions(&seed, "N", 3, 20, 3, &mut entries, &mut k);
        for i in 0..repeat.min(entries.len()) {
            let mut e = entries[i * 7 % entries.len()].clone();
            e.origin.action = Some("again".into());
            entries.push(e);
        }
        let nested = SourceMap { entries: entries.clone() };
        let mut wild = entries;
        for (a, b) in crossing {
            wild.push(super::map::MapEntry { module: "M".into(), start_line: a, end_line: b, origin: Default::default() });
        }
        let wild = SourceMap { entries: wild };
        for m in [&nested, &wild] {
            let index = m.index();
            for module in ["M", "N", "O"] {
                for line in 0..62 {
                    proptest::prop_assert_eq!(index.lookup(module, line).map(|e| e as *const _), m.lookup(module, line).map(|e| e as *const _), "{} line {}", module, line);
                }
            }
        }
    }
}

#[test]
fn offline_weights_invert_the_jacobian_transpose() {
    use super::weights::weights_from_jacobian;
    // Three joints: tau = J^T f.
    let j: [Vec<f64>; 6] = [
        vec![0.0, 0.3, 0.1],
        vec![0.4, 0.0, 0.2],
        vec![0.1, -0.2, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![1.0, 0.0, 0.0],
        vec![0.0, 0.0, 1.0],
    ];
    let w = weights_from_jacobian(&j).expect("weights");
    // W J^T is the projection onto the wrenches the joints can feel: applied twice it
    // changes nothing, and a wrench made from joint torques comes back exactly.
    let tau = [0.5, -1.0, 2.0];
    let f: Vec<f64> = (0..6).map(|k| (0..3).map(|i| w[k][i] * tau[i]).sum()).collect();
    let back: Vec<f64> = (0..3).map(|i| (0..6).map(|k| j[k][i] * f[k]).sum()).collect();
    for (a, b) in back.iter().zip(tau) {
        assert!((a - b).abs() < 1e-9, "{back:?}");
    }
    assert!(weights_from_jacobian(&[vec![1.0], vec![], vec![], vec![], vec![], vec![]]).is_none());
    assert!(weights_from_jacobian(&std::array::from_fn(|_| vec![f64::NAN])).is_none());
}

#[test]
fn the_arm_model_gives_weights_for_every_arm_of_the_built_in_cell() {
    let cell = crate::cell::Cell::default_dual_arm();
    let models = super::weights::arm_model_weights(&cell).expect("models");
    let arms: Vec<&str> = models.iter().map(|m| m.arm.as_str()).collect();
    assert_eq!(arms, ["ROB_R", "ROB_L"]);
    for m in &models {
        assert_eq!(m.joints.iter().map(|j| j.axis).collect::<Vec<_>>(), [1, 2, 3, 4, 5, 6]);
        assert!(m.weights.iter().all(|r| r.len() == 6 && r.iter().all(|v| v.is_finite())));
    }
}

#[test]
fn writer_regions_come_in_opening_order_with_their_last_lines() {
    use super::map::Origin;
    use super::writer::Writer;
    let named = |s: &str| Origin { state: Some(s.into()), ..Origin::default() };
    let mut w = Writer::new("M", 2);
    w.line("a");
    w.begin(named("outer"));
    w.open("PROC p()");
    w.begin(named("inner"));
    w.line("x := 1;");
    w.line("y := 2;");
    w.end();
    w.begin(named("second"));
    w.line("z := 3;");
    w.end();
    w.close("ENDPROC");
    w.end();
    w.begin(named("unclosed"));
    w.line("b");
    let (text, regions) = w.finish();
    assert_eq!(text, "a\nPROC p()\n  x := 1;\n  y := 2;\n  z := 3;\nENDPROC\nb\n");
    let got: Vec<(usize, usize, Option<&str>)> = regions.iter().map(|r| (r.start_line, r.end_line, r.origin.state.as_deref())).collect();
    assert_eq!(got, [(2, 6, Some("outer")), (3, 4, Some("inner")), (5, 5, Some("second")), (7, 7, Some("unclosed"))]);
    assert!(regions.iter().all(|r| r.module == "M"));
}

#[test]
fn the_number_display_writes_what_num_returns() {
    for v in [0.0, -0.0, 1.0, -3.0, 0.8, 1.0 / 3.0, -12.3456789, 1e-300, 2.5e-7, 999_999_999.5, 1e12, -1e15] {
        assert_eq!(format!("{}", format::Num(v)), format::fixed(v, 6, true), "{v:e}");
    }
    let t = format::Robtarget { pos: [1.5, -2.0, 3.0], orient: "[1,0,0,0]", conf: [0, -1, 0, 4], arm_angle: Some(-135.0) };
    assert_eq!(t.to_string(), "[[1.5,-2,3],[1,0,0,0],[0,-1,0,4],[-135,9E+09,9E+09,9E+09,9E+09,9E+09]]");
}

#[test]
fn fresh_names_are_the_names_a_first_lookup_gives() {
    let long = "b".repeat(100);
    let mut a = Namer::new();
    let mut b = Namer::new();
    let keys: [&[&str]; 5] = [&["Insert", "1", "left", "t0c0", "x"], &["Insert", "1", "left", "t0c0", "x", "tol"], &[&long, "2"], &["back off"], &["back_off"]];
    for parts in keys {
        let fresh = a.fresh_name_ref("c_", parts).to_string();
        assert_eq!(fresh, b.name("c_", parts));
        assert!(is_legal(&fresh) && fresh.len() <= MAX_IDENT, "{fresh}");
    }
    // A fresh name is taken like any other: asking again gives a different one.
    let again = a.fresh_name_ref("c_", &["back off"]).to_string();
    assert_ne!(again.to_ascii_lowercase(), "c_back_off");
    assert!(is_legal(&again));
}

#[test]
fn digits_and_number_text_match_the_formatter() {
    for n in [0u64, 7, 10, 99, 1234567890, u64::MAX] {
        assert_eq!(format::Digits::new(n).as_str(), n.to_string());
    }
    for v in [0.0, -0.0, 12.0, -12.0, 999_999_999.0, -999_999_999.0, 0.5, -0.25, 1e12, f64::NAN] {
        assert_eq!(format::NumText::new(v).as_str(), format::fixed(v, 6, true), "{v:e}");
    }
}

#[test]
fn angle_thresholds_are_wrapped_into_the_euler_range() {
    use super::emit::wrap_degrees;
    assert_eq!(wrap_degrees(180.0), 180.0);
    assert_eq!(wrap_degrees(-180.0), -180.0);
    assert_eq!(wrap_degrees(270.0), -90.0);
    assert_eq!(wrap_degrees(-270.0), 90.0);
    assert_eq!(wrap_degrees(540.0), 180.0);
    assert_eq!(wrap_degrees(12.5), 12.5);
}

/// The emitted `f_skc_angdiff` makes one correction of `a - b`; with `a` an `EulerZYX`
/// reading in [-180, 180] and `b` a wrapped threshold this is the interpreter's wrapped
/// difference, so RAPID and the simulator agree on every angle guard (at exactly half a
/// turn either may say +180 or -180: the same angle).
#[test]
fn one_correction_of_wrapped_angles_is_the_interpreters_difference() {
    use super::emit::wrap_degrees;
    let rapid = |a: f64, b: f64| {
        let d = a - b;
        if d > 180.0 {
            d - 360.0
        } else if d < -180.0 {
            d + 360.0
        } else {
            d
        }
    };
    for i in 0..=72 {
        let a = -180.0 + 5.0 * i as f64;
        for j in -150..=150 {
            let b = 3.7 * j as f64;
            let interp = crate::interp::supervise::diff(3, a, b);
            let emitted = rapid(a, wrap_degrees(b));
            let same = (interp - emitted).abs() < 1e-9 || (interp.abs() == 180.0 && emitted.abs() == 180.0);
            assert!(same, "a {a} b {b}: interpreter {interp}, RAPID {emitted}");
            assert!((-180.0..=180.0).contains(&emitted), "a {a} b {b}: {emitted}");
        }
    }
}
