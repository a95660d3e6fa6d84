//! # dtilde-lanes
//!
//! Eight f64 lanes for the batched kernels: [`WideF64x8`], over `wide::f64x8`, which is one
//! AVX-512 register where the target has AVX-512 (`-C target-cpu=native` on such a machine) and
//! two 256-bit halves elsewhere. simba's own lane types (`WideF64x4`, `WideF32x8`) stop at four
//! f64; its `AutoF64x8`, an `[f64; 8]` whose operations the compiler is left to vectorise, is
//! vectorised in some kernels and not in others (`docs/performance-history.md`, "Eight f64
//! lanes, on a Zen 5"). Every operation a kernel does here is one of `wide`'s vector
//! operations, as on `WideF64x4`.
//!
//! The type implements simba's `SimdRealField` and what it needs, so every kernel of dtilde,
//! generic over `T: SimdRealField + Copy`, takes it:
//!
//! ```
//! use dtilde_lanes::WideF64x8;
//! use nalgebra::{SimdValue, Vector3};
//!
//! let a = Vector3::from_fn(|i, _| WideF64x8::from([i as f64; 8]));
//! let b = Vector3::from_fn(|_, _| WideF64x8::splat(2.0));
//! assert_eq!(a.cross(&b).map(|x| x.extract(5)), Vector3::new(-2.0, 4.0, -2.0));
//! ```
//!
//! Arithmetic, comparisons, selection, `sqrt`, `mul_add` (fused where the target has FMA), `abs`,
//! `copysign`, `sin` and `cos` are `wide`'s vector operations; the functions the kernels never
//! call (`exp`, `ln`, `powf`, the inverse and hyperbolic functions, rounding) are taken lane by
//! lane through f64's own, as simba's four-lane types take them.
#![no_std]
#![warn(missing_docs)]

mod ops;
mod real;

use simba::simd::{PrimitiveSimdValue, SimdBool, SimdValue};

/// Eight f64, one state a lane: the kernels evaluate eight states per call on it.
#[repr(transparent)]
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct WideF64x8(pub wide::f64x8);

/// The lane-wise booleans of [`WideF64x8`]'s comparisons: each lane all ones (true) or all zeros
/// (false), as `wide`'s comparisons return them. A lane is read by its sign bit (as `wide`'s
/// `select`, `all` and `any` read it), so a mask built by hand must set or clear whole lanes.
#[repr(transparent)]
#[derive(Copy, Clone, Debug, Default)]
pub struct WideBoolF64x8(pub wide::f64x8);

impl PartialEq for WideBoolF64x8 {
    /// Equal lane by lane as bits (a true lane, all ones, is a NaN as an f64).
    #[inline(always)]
    fn eq(&self, other: &Self) -> bool {
        self.0.to_bits() == other.0.to_bits()
    }
}

const LANES: usize = 8;

impl WideF64x8 {
    /// Every lane zero.
    pub const ZERO: Self = WideF64x8(wide::f64x8::ZERO);
    /// Every lane one.
    pub const ONE: Self = WideF64x8(wide::f64x8::ONE);

    /// The lanes as an array.
    #[inline(always)]
    pub fn to_array(self) -> [f64; LANES] {
        self.0.to_array()
    }

    /// `f` of each lane.
    #[inline(always)]
    pub(crate) fn lanewise(self, f: impl Fn(f64) -> f64) -> Self {
        Self::from(self.to_array().map(f))
    }

    /// `f` of each pair of lanes of `self` and `other`.
    #[inline(always)]
    pub(crate) fn lanewise2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (a, b) = (self.to_array(), other.to_array());
        Self::from(core::array::from_fn(|i| f(a[i], b[i])))
    }
}

impl From<[f64; LANES]> for WideF64x8 {
    #[inline(always)]
    fn from(lanes: [f64; LANES]) -> Self {
        WideF64x8(wide::f64x8::from(lanes))
    }
}

impl From<WideF64x8> for [f64; LANES] {
    #[inline(always)]
    fn from(v: WideF64x8) -> Self {
        v.to_array()
    }
}

impl From<[bool; LANES]> for WideBoolF64x8 {
    #[inline(always)]
    fn from(lanes: [bool; LANES]) -> Self {
        WideBoolF64x8(wide::f64x8::from(lanes.map(mask_of)))
    }
}

/// A lane of a mask: every bit set for true.
#[inline(always)]
fn mask_of(b: bool) -> f64 {
    f64::from_bits(if b { u64::MAX } else { 0 })
}

impl PrimitiveSimdValue for WideF64x8 {}
impl PrimitiveSimdValue for WideBoolF64x8 {}

impl SimdValue for WideF64x8 {
    const LANES: usize = LANES;
    type Element = f64;
    type SimdBool = WideBoolF64x8;

    #[inline(always)]
    fn splat(val: f64) -> Self {
        WideF64x8(wide::f64x8::splat(val))
    }

    #[inline(always)]
    fn extract(&self, i: usize) -> f64 {
        self.to_array()[i]
    }

    #[inline(always)]
    unsafe fn extract_unchecked(&self, i: usize) -> f64 {
        // SAFETY: the caller promises i < LANES.
        unsafe { *self.to_array().get_unchecked(i) }
    }

    #[inline(always)]
    fn replace(&mut self, i: usize, val: f64) {
        let mut lanes = self.to_array();
        lanes[i] = val;
        *self = Self::from(lanes);
    }

    #[inline(always)]
    unsafe fn replace_unchecked(&mut self, i: usize, val: f64) {
        let mut lanes = self.to_array();
        // SAFETY: the caller promises i < LANES.
        unsafe { *lanes.get_unchecked_mut(i) = val };
        *self = Self::from(lanes);
    }

    #[inline(always)]
    fn select(self, cond: WideBoolF64x8, other: Self) -> Self {
        WideF64x8(cond.0.select(self.0, other.0))
    }
}

impl SimdValue for WideBoolF64x8 {
    const LANES: usize = LANES;
    type Element = bool;
    type SimdBool = Self;

    #[inline(always)]
    fn splat(val: bool) -> Self {
        WideBoolF64x8(wide::f64x8::splat(mask_of(val)))
    }

    #[inline(always)]
    fn extract(&self, i: usize) -> bool {
        assert!(i < LANES, "lane {i} of {LANES}");
        (self.bitmask() >> i) & 1 == 1
    }

    #[inline(always)]
    unsafe fn extract_unchecked(&self, i: usize) -> bool {
        (self.bitmask() >> i) & 1 == 1
    }

    #[inline(always)]
    fn replace(&mut self, i: usize, val: bool) {
        let mut lanes = self.0.to_array();
        lanes[i] = mask_of(val);
        *self = WideBoolF64x8(wide::f64x8::from(lanes));
    }

    #[inline(always)]
    unsafe fn replace_unchecked(&mut self, i: usize, val: bool) {
        let mut lanes = self.0.to_array();
        // SAFETY: the caller promises i < LANES.
        unsafe { *lanes.get_unchecked_mut(i) = mask_of(val) };
        *self = WideBoolF64x8(wide::f64x8::from(lanes));
    }

    #[inline(always)]
    fn select(self, cond: Self, other: Self) -> Self {
        WideBoolF64x8(cond.0.select(self.0, other.0))
    }
}

impl core::ops::Not for WideBoolF64x8 {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        WideBoolF64x8(!self.0)
    }
}

impl core::ops::BitAnd for WideBoolF64x8 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, rhs: Self) -> Self {
        WideBoolF64x8(self.0 & rhs.0)
    }
}

impl core::ops::BitOr for WideBoolF64x8 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, rhs: Self) -> Self {
        WideBoolF64x8(self.0 | rhs.0)
    }
}

impl core::ops::BitXor for WideBoolF64x8 {
    type Output = Self;
    #[inline(always)]
    fn bitxor(self, rhs: Self) -> Self {
        WideBoolF64x8(self.0 ^ rhs.0)
    }
}

impl SimdBool for WideBoolF64x8 {
    /// Lane i's sign bit as bit i.
    #[inline(always)]
    fn bitmask(self) -> u64 {
        u64::from(self.0.to_bitmask())
    }

    #[inline(always)]
    fn and(self) -> bool {
        self.all()
    }

    #[inline(always)]
    fn or(self) -> bool {
        self.any()
    }

    #[inline(always)]
    fn xor(self) -> bool {
        self.bitmask().count_ones() % 2 == 1
    }

    #[inline(always)]
    fn all(self) -> bool {
        self.0.all()
    }

    #[inline(always)]
    fn any(self) -> bool {
        self.0.any()
    }

    #[inline(always)]
    fn none(self) -> bool {
        self.0.none()
    }

    #[inline(always)]
    fn if_else<Res: SimdValue<SimdBool = Self>>(
        self,
        if_value: impl FnOnce() -> Res,
        else_value: impl FnOnce() -> Res,
    ) -> Res {
        if_value().select(self, else_value())
    }

    #[inline(always)]
    fn if_else2<Res: SimdValue<SimdBool = Self>>(
        self,
        if_value: impl FnOnce() -> Res,
        else_if: (impl FnOnce() -> Self, impl FnOnce() -> Res),
        else_value: impl FnOnce() -> Res,
    ) -> Res {
        let (a, b, c) = (if_value(), else_if.1(), else_value());
        a.select(self, b.select(else_if.0(), c))
    }

    #[inline(always)]
    fn if_else3<Res: SimdValue<SimdBool = Self>>(
        self,
        if_value: impl FnOnce() -> Res,
        else_if: (impl FnOnce() -> Self, impl FnOnce() -> Res),
        else_else_if: (impl FnOnce() -> Self, impl FnOnce() -> Res),
        else_value: impl FnOnce() -> Res,
    ) -> Res {
        let (a, b, c, d) = (if_value(), else_if.1(), else_else_if.1(), else_value());
        a.select(self, b.select(else_if.0(), c.select(else_else_if.0(), d)))
    }
}
