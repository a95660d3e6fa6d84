//! Arithmetic, the numeric traits simba's `Field` needs, and the conversions from and to scalars
//! (`nalgebra::convert::<f64, WideF64x8>` is every lane the same value).

use crate::{WideBoolF64x8, WideF64x8, LANES};
use core::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};
use num_traits::{FromPrimitive, Num, One, Zero};
use simba::scalar::{SubsetOf, SupersetOf};
use simba::simd::SimdValue;

macro_rules! binary {
    ($($op:ident $method:ident $assign:ident $assign_method:ident;)*) => {$(
        impl $op for WideF64x8 {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                WideF64x8(self.0.$method(rhs.0))
            }
        }

        impl $assign for WideF64x8 {
            #[inline(always)]
            fn $assign_method(&mut self, rhs: Self) {
                *self = self.$method(rhs);
            }
        }
    )*};
}

binary! {
    Add add AddAssign add_assign;
    Sub sub SubAssign sub_assign;
    Mul mul MulAssign mul_assign;
    Div div DivAssign div_assign;
}

impl Rem for WideF64x8 {
    type Output = Self;
    /// The remainder of each lane, as f64's `%` (truncated division).
    #[inline(always)]
    fn rem(self, rhs: Self) -> Self {
        self.lanewise2(rhs, |a, b| a % b)
    }
}

impl RemAssign for WideF64x8 {
    #[inline(always)]
    fn rem_assign(&mut self, rhs: Self) {
        *self = *self % rhs;
    }
}

impl Neg for WideF64x8 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        WideF64x8(-self.0)
    }
}

impl Zero for WideF64x8 {
    #[inline(always)]
    fn zero() -> Self {
        Self::ZERO
    }

    #[inline(always)]
    fn is_zero(&self) -> bool {
        *self == Self::ZERO
    }
}

impl One for WideF64x8 {
    #[inline(always)]
    fn one() -> Self {
        Self::ONE
    }
}

impl Num for WideF64x8 {
    type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;

    /// Every lane the number `s` reads as.
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        f64::from_str_radix(s, radix).map(Self::splat)
    }
}

impl FromPrimitive for WideF64x8 {
    /// Every lane the integer as an f64 (rounded as `as f64` rounds it).
    #[inline(always)]
    fn from_i64(n: i64) -> Option<Self> {
        Some(Self::splat(n as f64))
    }

    /// Every lane the integer as an f64 (rounded as `as f64` rounds it).
    #[inline(always)]
    fn from_u64(n: u64) -> Option<Self> {
        Some(Self::splat(n as f64))
    }

    /// Every lane the number.
    #[inline(always)]
    fn from_f64(n: f64) -> Option<Self> {
        Some(Self::splat(n))
    }
}

/// Each type a subset of itself.
macro_rules! itself {
    ($($t:ty),*) => {$(
        impl SubsetOf<$t> for $t {
            #[inline(always)]
            fn to_superset(&self) -> Self {
                *self
            }

            #[inline(always)]
            fn from_superset_unchecked(element: &Self) -> Self {
                *element
            }

            #[inline(always)]
            fn is_in_subset(_: &Self) -> bool {
                true
            }
        }
    )*};
}

itself!(WideF64x8, WideBoolF64x8);

/// A scalar as lanes: every lane its value as an f64; back, lane 0's value, which is in the
/// scalar's set only when every lane holds the same.
macro_rules! scalar_subset {
    ($($t:ty),*) => {$(
        impl SubsetOf<WideF64x8> for $t {
            #[inline(always)]
            fn to_superset(&self) -> WideF64x8 {
                WideF64x8::splat(f64::from_subset(self))
            }

            #[inline(always)]
            fn from_superset_unchecked(element: &WideF64x8) -> $t {
                element.extract(0).to_subset_unchecked()
            }

            #[inline(always)]
            fn is_in_subset(c: &WideF64x8) -> bool {
                let first = c.extract(0);
                <$t as SubsetOf<f64>>::is_in_subset(&first)
                    && (1..LANES).all(|i| c.extract(i) == first)
            }
        }
    )*};
}

scalar_subset!(u8, u16, u32, u64, usize, i8, i16, i32, i64, isize, f32, f64);
