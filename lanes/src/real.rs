//! simba's traits of a real field for [`WideF64x8`]: the comparisons, signs, constants and
//! functions of `SimdPartialOrd`, `SimdSigned`, `SimdRealField` and `SimdComplexField`.

use crate::{WideBoolF64x8, WideF64x8};
use num_traits::{One, Zero};
use simba::scalar::{ComplexField, Field, RealField};
use simba::simd::{SimdComplexField, SimdPartialOrd, SimdRealField, SimdSigned, SimdValue};

impl SimdPartialOrd for WideF64x8 {
    #[inline(always)]
    fn simd_gt(self, other: Self) -> WideBoolF64x8 {
        WideBoolF64x8(self.0.simd_gt(other.0))
    }

    #[inline(always)]
    fn simd_lt(self, other: Self) -> WideBoolF64x8 {
        WideBoolF64x8(self.0.simd_lt(other.0))
    }

    #[inline(always)]
    fn simd_ge(self, other: Self) -> WideBoolF64x8 {
        WideBoolF64x8(self.0.simd_ge(other.0))
    }

    #[inline(always)]
    fn simd_le(self, other: Self) -> WideBoolF64x8 {
        WideBoolF64x8(self.0.simd_le(other.0))
    }

    #[inline(always)]
    fn simd_eq(self, other: Self) -> WideBoolF64x8 {
        WideBoolF64x8(self.0.simd_eq(other.0))
    }

    #[inline(always)]
    fn simd_ne(self, other: Self) -> WideBoolF64x8 {
        WideBoolF64x8(self.0.simd_ne(other.0))
    }

    #[inline(always)]
    fn simd_max(self, other: Self) -> Self {
        WideF64x8(self.0.max(other.0))
    }

    #[inline(always)]
    fn simd_min(self, other: Self) -> Self {
        WideF64x8(self.0.min(other.0))
    }

    /// As f64's: `min` below it, else `max` above it, else the lane itself (a NaN stays NaN).
    #[inline(always)]
    fn simd_clamp(self, min: Self, max: Self) -> Self {
        min.select(self.simd_lt(min), max.select(self.simd_gt(max), self))
    }

    /// The least lane, as a fold of f64's `min` from lane 0 (NaN only if every lane is).
    #[inline(always)]
    fn simd_horizontal_min(self) -> f64 {
        let lanes = self.to_array();
        lanes[1..].iter().fold(lanes[0], |m, x| m.min(*x))
    }

    /// The greatest lane, as a fold of f64's `max` from lane 0.
    #[inline(always)]
    fn simd_horizontal_max(self) -> f64 {
        let lanes = self.to_array();
        lanes[1..].iter().fold(lanes[0], |m, x| m.max(*x))
    }
}

impl SimdSigned for WideF64x8 {
    #[inline(always)]
    fn simd_abs(&self) -> Self {
        WideF64x8(self.0.abs())
    }

    /// As f64's: zero where `self <= other`, `self - other` otherwise (NaN in, NaN out).
    #[inline(always)]
    fn simd_abs_sub(&self, other: &Self) -> Self {
        Self::zero().select(self.simd_le(*other), *self - *other)
    }

    #[inline(always)]
    fn simd_signum(&self) -> Self {
        self.lanewise(<f64 as ComplexField>::signum)
    }

    /// As f64's: the sign bit clear (+0 and +∞ included).
    #[inline(always)]
    fn is_simd_positive(&self) -> WideBoolF64x8 {
        WideBoolF64x8(self.0.is_sign_positive())
    }

    /// As f64's: the sign bit set (-0 and -∞ included).
    #[inline(always)]
    fn is_simd_negative(&self) -> WideBoolF64x8 {
        WideBoolF64x8(self.0.is_sign_negative())
    }
}

impl Field for WideF64x8 {}

/// `fn $name() -> Self` for each constant, every lane f64's.
macro_rules! constants {
    ($($name:ident = $value:expr;)*) => {$(
        #[inline(always)]
        fn $name() -> Self {
            Self::splat($value)
        }
    )*};
}

impl SimdRealField for WideF64x8 {
    #[inline(always)]
    fn simd_atan2(self, other: Self) -> Self {
        self.lanewise2(other, <f64 as RealField>::atan2)
    }

    #[inline(always)]
    fn simd_copysign(self, sign: Self) -> Self {
        WideF64x8(self.0.copysign(sign.0))
    }

    constants! {
        simd_default_epsilon = f64::EPSILON;
        simd_pi = core::f64::consts::PI;
        simd_two_pi = 2.0 * core::f64::consts::PI;
        simd_frac_pi_2 = core::f64::consts::FRAC_PI_2;
        simd_frac_pi_3 = core::f64::consts::FRAC_PI_3;
        simd_frac_pi_4 = core::f64::consts::FRAC_PI_4;
        simd_frac_pi_6 = core::f64::consts::FRAC_PI_6;
        simd_frac_pi_8 = core::f64::consts::FRAC_PI_8;
        simd_frac_1_pi = core::f64::consts::FRAC_1_PI;
        simd_frac_2_pi = core::f64::consts::FRAC_2_PI;
        simd_frac_2_sqrt_pi = core::f64::consts::FRAC_2_SQRT_PI;
        simd_e = core::f64::consts::E;
        simd_log2_e = core::f64::consts::LOG2_E;
        simd_log10_e = core::f64::consts::LOG10_E;
        simd_ln_2 = core::f64::consts::LN_2;
        simd_ln_10 = core::f64::consts::LN_10;
    }
}

/// `fn $name(self) -> Self`, f64's function of each lane.
macro_rules! lanewise {
    ($($name:ident => $f:ident;)*) => {$(
        #[inline(always)]
        fn $name(self) -> Self {
            self.lanewise(<f64 as ComplexField>::$f)
        }
    )*};
}

impl SimdComplexField for WideF64x8 {
    type SimdRealField = Self;

    #[inline(always)]
    fn from_simd_real(re: Self) -> Self {
        re
    }

    #[inline(always)]
    fn simd_real(self) -> Self {
        self
    }

    #[inline(always)]
    fn simd_imaginary(self) -> Self {
        Self::zero()
    }

    #[inline(always)]
    fn simd_modulus(self) -> Self {
        WideF64x8(self.0.abs())
    }

    #[inline(always)]
    fn simd_modulus_squared(self) -> Self {
        self * self
    }

    #[inline(always)]
    fn simd_argument(self) -> Self {
        self.lanewise(<f64 as ComplexField>::argument)
    }

    #[inline(always)]
    fn simd_norm1(self) -> Self {
        WideF64x8(self.0.abs())
    }

    #[inline(always)]
    fn simd_scale(self, factor: Self) -> Self {
        self * factor
    }

    #[inline(always)]
    fn simd_unscale(self, factor: Self) -> Self {
        self / factor
    }

    /// As f64's: `(self, 1)` where `self >= 0`, `(-self, -1)` otherwise (NaN included).
    #[inline(always)]
    fn simd_to_exp(self) -> (Self, Self) {
        let ge = self.simd_ge(Self::zero());
        (self.select(ge, -self), Self::one().select(ge, -Self::one()))
    }

    #[inline(always)]
    fn simd_signum(self) -> Self {
        <Self as SimdSigned>::simd_signum(&self)
    }

    #[inline(always)]
    fn simd_mul_add(self, a: Self, b: Self) -> Self {
        WideF64x8(self.0.mul_add(a.0, b.0))
    }

    #[inline(always)]
    fn simd_abs(self) -> Self {
        WideF64x8(self.0.abs())
    }

    #[inline(always)]
    fn simd_hypot(self, other: Self) -> Self {
        self.lanewise2(other, <f64 as ComplexField>::hypot)
    }

    #[inline(always)]
    fn simd_recip(self) -> Self {
        Self::one() / self
    }

    #[inline(always)]
    fn simd_conjugate(self) -> Self {
        self
    }

    #[inline(always)]
    fn simd_sqrt(self) -> Self {
        WideF64x8(self.0.sqrt())
    }

    #[inline(always)]
    fn simd_sin(self) -> Self {
        WideF64x8(self.0.sin())
    }

    #[inline(always)]
    fn simd_cos(self) -> Self {
        WideF64x8(self.0.cos())
    }

    #[inline(always)]
    fn simd_sin_cos(self) -> (Self, Self) {
        let (s, c) = self.0.sin_cos();
        (WideF64x8(s), WideF64x8(c))
    }

    lanewise! {
        simd_floor => floor;
        simd_ceil => ceil;
        simd_round => round;
        simd_trunc => trunc;
        simd_fract => fract;
        simd_tan => tan;
        simd_asin => asin;
        simd_acos => acos;
        simd_atan => atan;
        simd_sinh => sinh;
        simd_cosh => cosh;
        simd_tanh => tanh;
        simd_asinh => asinh;
        simd_acosh => acosh;
        simd_atanh => atanh;
        simd_log2 => log2;
        simd_log10 => log10;
        simd_ln => ln;
        simd_ln_1p => ln_1p;
        simd_exp => exp;
        simd_exp2 => exp2;
        simd_exp_m1 => exp_m1;
        simd_cbrt => cbrt;
    }

    #[inline(always)]
    fn simd_log(self, base: Self) -> Self {
        self.lanewise2(base, <f64 as ComplexField>::log)
    }

    #[inline(always)]
    fn simd_powi(self, n: i32) -> Self {
        self.lanewise(|x| <f64 as ComplexField>::powi(x, n))
    }

    #[inline(always)]
    fn simd_powf(self, n: Self) -> Self {
        self.lanewise2(n, <f64 as ComplexField>::powf)
    }

    #[inline(always)]
    fn simd_powc(self, n: Self) -> Self {
        self.lanewise2(n, <f64 as ComplexField>::powc)
    }

    #[inline(always)]
    fn simd_horizontal_sum(self) -> f64 {
        self.0.reduce_add()
    }

    #[inline(always)]
    fn simd_horizontal_product(self) -> f64 {
        self.to_array().into_iter().product()
    }
}
