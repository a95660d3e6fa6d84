//! `WideF64x8` against f64, lane by lane: every operation the kernels do on their scalar is, on
//! each lane, f64's own operation, bit for bit (a NaN for a NaN, whatever its payload), on
//! finite numbers, ±0, ±∞, NaN and subnormals (the kernels' batched forms are tested against the
//! scalar kernels in the root package's `tests/batch.rs`, `dynamics.rs` and `urdf_kernels.rs`);
//! the functions that are `wide`'s polynomials (sin, cos) are within a few ε of f64's; the rest of
//! simba's traits answer as they do for f64.

use dtilde_lanes::{WideBoolF64x8, WideF64x8};
use nalgebra::{
    ComplexField, RealField, SimdBool, SimdComplexField, SimdPartialOrd, SimdRealField, SimdValue,
};
use num_traits::Signed;
use proptest::prelude::*;
use simba::simd::SimdSigned;

fn lanes() -> impl Strategy<Value = [f64; 8]> {
    prop::array::uniform8(prop_oneof![
        4 => -1e6..1e6f64,
        1 => -1.0..1.0f64,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => prop_oneof![
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::MIN_POSITIVE / 3.0),
            Just(-5e-324),
        ],
    ])
}

/// `g` and `w` are the same f64: the same bits (so that -0 and +0 differ), or both NaN.
fn same(g: f64, w: f64) -> bool {
    g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan())
}

/// Each lane of `got` is `want` of the same lanes of the arguments ([`same`]).
fn each(what: &str, got: WideF64x8, want: impl Fn(usize) -> f64) -> Result<(), TestCaseError> {
    for i in 0..8 {
        let (g, w) = (got.extract(i), want(i));
        prop_assert!(same(g, w), "{}, lane {}: {} against {}", what, i, g, w);
    }
    Ok(())
}

proptest! {
    #[test]
    fn what_the_kernels_do_is_f64s_on_each_lane(a in lanes(), b in lanes(), c in lanes()) {
        let (x, y, z) = (WideF64x8::from(a), WideF64x8::from(b), WideF64x8::from(c));
        each("+", x + y, |i| a[i] + b[i])?;
        each("-", x - y, |i| a[i] - b[i])?;
        each("*", x * y, |i| a[i] * b[i])?;
        each("/", x / y, |i| a[i] / b[i])?;
        each("%", x % y, |i| a[i] % b[i])?;
        each("neg", -x, |i| -a[i])?;
        let mut w = x;
        w += y;
        w *= z;
        w -= x;
        w /= y;
        each("assignments", w, |i| (((a[i] + b[i]) * c[i]) - a[i]) / b[i])?;
        // Fused where the target has FMA (as the kernels' own `mul_add` asks for it only there;
        // wide fuses on aarch64's NEON too), otherwise a product and a sum.
        let fused = x.simd_mul_add(y, z);
        if cfg!(any(target_feature = "fma", target_arch = "aarch64")) {
            each("mul_add", fused, |i| a[i].mul_add(b[i], c[i]))?;
        } else {
            each("mul_add", fused, |i| a[i] * b[i] + c[i])?;
        }
        each("sqrt", x.simd_sqrt(), |i| a[i].sqrt())?;
        each("abs", x.simd_abs(), |i| a[i].abs())?;
        each("copysign", x.simd_copysign(y), |i| a[i].copysign(b[i]))?;
        let splat: WideF64x8 = nalgebra::convert(c[3]);
        each("convert", splat, |_| c[3])?;
    }

    #[test]
    fn the_rest_answers_as_for_f64(a in lanes(), b in lanes(), c in lanes()) {
        let (x, y, z) = (WideF64x8::from(a), WideF64x8::from(b), WideF64x8::from(c));
        // The larger and the smaller: of +0 and -0 either (as IEEE 754's maxNum), so by value.
        for i in 0..8 {
            let (max, min) = (x.simd_max(y).extract(i), x.simd_min(y).extract(i));
            prop_assert!(max == a[i].max(b[i]) || (max.is_nan() && a[i].max(b[i]).is_nan()));
            prop_assert!(min == a[i].min(b[i]) || (min.is_nan() && a[i].min(b[i]).is_nan()));
            prop_assert_eq!(x.is_simd_positive().extract(i), Signed::is_positive(&a[i]));
            prop_assert_eq!(x.is_simd_negative().extract(i), Signed::is_negative(&a[i]));
        }
        // simba's f64 functions, lane by lane (those no kernel calls go through them).
        each("floor", x.simd_floor(), |i| ComplexField::floor(a[i]))?;
        each("atan2", x.simd_atan2(y), |i| RealField::atan2(a[i], b[i]))?;
        each("exp", x.simd_exp(), |i| ComplexField::exp(a[i]))?;
        each("powf", x.simd_powf(y), |i| ComplexField::powf(a[i], b[i]))?;
        each("signum", SimdSigned::simd_signum(&x), |i| ComplexField::signum(a[i]))?;
        each("abs_sub", x.simd_abs_sub(&y), |i| Signed::abs_sub(&a[i], &b[i]))?;
        each("clamp", x.simd_clamp(y, z), |i| SimdPartialOrd::simd_clamp(a[i], b[i], c[i]))?;
        let (modulus, sign) = x.simd_to_exp();
        each("to_exp", modulus, |i| ComplexField::to_exp(a[i]).0)?;
        each("to_exp sign", sign, |i| ComplexField::to_exp(a[i]).1)?;
        let fold = |f: fn(f64, f64) -> f64| a[1..].iter().fold(a[0], |m, v| f(m, *v));
        prop_assert!(same(x.simd_horizontal_min(), fold(f64::min)));
        prop_assert!(same(x.simd_horizontal_max(), fold(f64::max)));
    }

    #[test]
    fn comparisons_select_lane_by_lane(a in lanes(), b in lanes()) {
        let (x, y) = (WideF64x8::from(a), WideF64x8::from(b));
        let (gt, lt) = (x.simd_gt(y), x.simd_lt(y));
        for i in 0..8 {
            prop_assert_eq!(gt.extract(i), a[i] > b[i]);
            prop_assert_eq!(lt.extract(i), a[i] < b[i]);
            prop_assert_eq!(x.simd_ge(y).extract(i), a[i] >= b[i]);
            prop_assert_eq!(x.simd_le(y).extract(i), a[i] <= b[i]);
            prop_assert_eq!(x.simd_eq(y).extract(i), a[i] == b[i]);
            prop_assert_eq!(x.simd_ne(y).extract(i), a[i] != b[i]);
            prop_assert_eq!((!gt).extract(i), a[i].partial_cmp(&b[i]) != Some(std::cmp::Ordering::Greater));
        }
        each("select", x.select(gt, y), |i| if a[i] > b[i] { a[i] } else { b[i] })?;
        each("if_else", gt.if_else(|| x, || y), |i| if a[i] > b[i] { a[i] } else { b[i] })?;
        each("if_else2", gt.if_else2(|| x, (|| lt, || y), || -x), |i| {
            if a[i] > b[i] {
                a[i]
            } else if a[i] < b[i] {
                b[i]
            } else {
                -a[i]
            }
        })?;
        let mask = (0..8).fold(0u64, |m, i| m | (u64::from(a[i] > b[i]) << i));
        prop_assert_eq!(gt.bitmask(), mask);
        prop_assert_eq!(gt.all(), mask == 0xff);
        prop_assert_eq!(gt.and(), mask == 0xff);
        prop_assert_eq!(gt.any(), mask != 0);
        prop_assert_eq!(gt.or(), mask != 0);
        prop_assert_eq!(gt.none(), mask == 0);
        prop_assert_eq!(gt.xor(), mask.count_ones() % 2 == 1);
    }

    #[test]
    fn sines_and_cosines_are_within_a_few_epsilon(a in prop::array::uniform8(-100.0..100.0f64)) {
        let x = WideF64x8::from(a);
        let (s, c) = x.simd_sin_cos();
        for (i, a) in a.iter().enumerate() {
            prop_assert!((s.extract(i) - a.sin()).abs() <= 4.0 * f64::EPSILON);
            prop_assert!((c.extract(i) - a.cos()).abs() <= 4.0 * f64::EPSILON);
            prop_assert_eq!(x.simd_sin().extract(i), s.extract(i));
            prop_assert_eq!(x.simd_cos().extract(i), c.extract(i));
        }
    }
}

#[test]
fn lanes_are_put_and_read_one_by_one() {
    let mut x = WideF64x8::splat(1.5);
    x.replace(3, -2.0);
    assert_eq!(x.to_array(), [1.5, 1.5, 1.5, -2.0, 1.5, 1.5, 1.5, 1.5]);
    assert_eq!(<[f64; 8]>::from(x), x.to_array());
    let mut b = WideBoolF64x8::splat(false);
    b.replace(6, true);
    assert_eq!(b.bitmask(), 1 << 6);
    assert_eq!(
        b,
        WideBoolF64x8::from([false, false, false, false, false, false, true, false])
    );
    assert_eq!((b | !b).bitmask(), 0xff);
    assert_eq!((b & !b).bitmask(), 0);
    assert_eq!((b ^ b).bitmask(), 0);
    // A lane of a mask is read by its sign bit, as `select` reads it.
    let by_sign = WideBoolF64x8(wide::f64x8::from([
        -0.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0,
    ]));
    assert_eq!(by_sign.bitmask(), 0b0101);
    assert!(by_sign.extract(2) && !by_sign.extract(3));
    assert!(by_sign.any() && !by_sign.all());
    // A scalar converted to lanes is every lane; back, it is the scalar only when all agree,
    // and then as simba converts an f64.
    let c: WideF64x8 = nalgebra::convert(0.25f64);
    assert_eq!(c, WideF64x8::splat(0.25));
    assert_eq!(nalgebra::try_convert::<WideF64x8, f64>(c), Some(0.25));
    assert_eq!(nalgebra::try_convert::<WideF64x8, f64>(x), None);
    assert_eq!(
        nalgebra::try_convert::<WideF64x8, i32>(WideF64x8::splat(3.0)),
        Some(3)
    );
    assert_eq!(
        nalgebra::try_convert::<WideF64x8, i32>(WideF64x8::splat(3.5)),
        nalgebra::try_convert::<f64, i32>(3.5),
        "as simba converts an f64"
    );
    assert_eq!(
        <WideF64x8 as num_traits::Num>::from_str_radix("2.5", 10).ok(),
        Some(WideF64x8::splat(2.5))
    );
    assert_eq!(WideF64x8::simd_pi().extract(7), std::f64::consts::PI);
    assert_eq!(x.simd_horizontal_max(), 1.5);
    assert_eq!(x.simd_horizontal_min(), -2.0);
    assert_eq!(x.simd_horizontal_sum(), 8.5);
    assert_eq!(
        WideF64x8::from([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]).simd_horizontal_product(),
        40320.0
    );
}

#[test]
fn nalgebra_runs_on_it() {
    use nalgebra::{Matrix3, Vector3};
    let lanes: [f64; 8] = std::array::from_fn(|i| i as f64 - 3.5);
    let v = Vector3::new(
        WideF64x8::from(lanes),
        WideF64x8::splat(2.0),
        WideF64x8::from(lanes.map(|x| x * x)),
    );
    let m = Matrix3::from_fn(|r, c| WideF64x8::splat((r * 3 + c) as f64));
    let got = m * v.cross(&v.map(|x| x * WideF64x8::splat(0.5) + WideF64x8::ONE));
    for (i, l) in lanes.iter().enumerate() {
        let v1 = Vector3::new(*l, 2.0, l * l);
        let m1 = Matrix3::from_fn(|r, c| (r * 3 + c) as f64);
        let want = m1 * v1.cross(&v1.map(|x| x * 0.5 + 1.0));
        assert_eq!(got.map(|x| x.extract(i)), want, "lane {i}");
    }
}
