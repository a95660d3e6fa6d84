//! `WideF64x8` against f64, lane by lane: every operation the kernels do on their scalar is, on
//! each lane, f64's own operation, bit for bit (the kernels' batched forms are tested against the
//! scalar kernels in the root package's `tests/batch.rs`, `dynamics.rs` and `urdf_kernels.rs`);
//! the functions that are `wide`'s polynomials (sin, cos) are within a few ε of f64's.

use dtilde_lanes::{WideBoolF64x8, WideF64x8};
use nalgebra::{SimdBool, SimdComplexField, SimdPartialOrd, SimdRealField, SimdValue};
use proptest::prelude::*;

fn lanes() -> impl Strategy<Value = [f64; 8]> {
    prop::array::uniform8(prop_oneof![
        4 => -1e6..1e6f64,
        1 => -1.0..1.0f64,
        1 => Just(0.0),
        1 => Just(-0.0),
    ])
}

/// Each lane of `got` is `want` of the same lanes of the arguments, as bits (so that -0 and +0
/// differ, and NaN equals NaN of the same bits).
fn each(what: &str, got: WideF64x8, want: impl Fn(usize) -> f64) -> Result<(), TestCaseError> {
    for i in 0..8 {
        let (g, w) = (got.extract(i), want(i));
        prop_assert_eq!(
            g.to_bits(),
            w.to_bits(),
            "{}, lane {}: {} against {}",
            what,
            i,
            g,
            w
        );
    }
    Ok(())
}

proptest! {
    #[test]
    fn arithmetic_is_f64s_on_each_lane(a in lanes(), b in lanes(), c in lanes()) {
        let (x, y, z) = (WideF64x8::from(a), WideF64x8::from(b), WideF64x8::from(c));
        each("x + y", x + y, |i| a[i] + b[i])?;
        each("x - y", x - y, |i| a[i] - b[i])?;
        each("x * y", x * y, |i| a[i] * b[i])?;
        each("x / y", x / y, |i| a[i] / b[i])?;
        each("x % y", x % y, |i| a[i] % b[i])?;
        each("-x", -x, |i| -a[i])?;
        let mut w = x;
        w += y;
        w *= z;
        w -= x;
        w /= y;
        each("w", w, |i| (((a[i] + b[i]) * c[i]) - a[i]) / b[i])?;
        // Fused where the target has FMA (as the kernels' own `mul_add` asks for it only there),
        // otherwise a product and a sum.
        let fused = x.simd_mul_add(y, z);
        if cfg!(target_feature = "fma") {
            each("fused", fused, |i| a[i].mul_add(b[i], c[i]))?;
        } else {
            each("fused", fused, |i| a[i] * b[i] + c[i])?;
        }
        each("x.simd_abs().simd_sqrt()", x.simd_abs().simd_sqrt(), |i| a[i].abs().sqrt())?;
        each("x.simd_abs()", x.simd_abs(), |i| a[i].abs())?;
        each("x.simd_copysign(y)", x.simd_copysign(y), |i| a[i].copysign(b[i]))?;
        // The larger and the smaller: of +0 and -0 either (as IEEE 754's maxNum), so by value.
        for i in 0..8 {
            prop_assert_eq!(x.simd_max(y).extract(i), a[i].max(b[i]));
            prop_assert_eq!(x.simd_min(y).extract(i), a[i].min(b[i]));
        }
        each("x.simd_floor()", x.simd_floor(), |i| a[i].floor())?;
        each("x.simd_atan2(y)", x.simd_atan2(y), |i| a[i].atan2(b[i]))?;
        each("x.simd_exp()", x.simd_exp(), |i| a[i].exp())?;
    }

    #[test]
    fn comparisons_select_lane_by_lane(a in lanes(), b in lanes()) {
        let (x, y) = (WideF64x8::from(a), WideF64x8::from(b));
        let gt = x.simd_gt(y);
        for i in 0..8 {
            prop_assert_eq!(gt.extract(i), a[i] > b[i]);
            prop_assert_eq!(x.simd_lt(y).extract(i), a[i] < b[i]);
            prop_assert_eq!(x.simd_ge(y).extract(i), a[i] >= b[i]);
            prop_assert_eq!(x.simd_le(y).extract(i), a[i] <= b[i]);
            prop_assert_eq!(x.simd_eq(y).extract(i), a[i] == b[i]);
            prop_assert_eq!(x.simd_ne(y).extract(i), a[i] != b[i]);
            prop_assert_eq!((!gt).extract(i), a[i] <= b[i] || a[i].is_nan() || b[i].is_nan());
        }
        each("select", x.select(gt, y), |i| if a[i] > b[i] { a[i] } else { b[i] })?;
        let mask = (0..8).fold(0u64, |m, i| m | (u64::from(a[i] > b[i]) << i));
        prop_assert_eq!(gt.bitmask(), mask);
        prop_assert_eq!(gt.all(), mask == 0xff);
        prop_assert_eq!(gt.any(), mask != 0);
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
    // A scalar converted to lanes is every lane; back, it is the scalar only when all agree.
    let c: WideF64x8 = nalgebra::convert(0.25f64);
    assert_eq!(c, WideF64x8::splat(0.25));
    assert_eq!(nalgebra::try_convert::<WideF64x8, f64>(c), Some(0.25));
    assert_eq!(nalgebra::try_convert::<WideF64x8, f64>(x), None);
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
