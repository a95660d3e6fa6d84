//! The sines and cosines of a kernel's angles, by one function of the kernel's scalar `T`, so that
//! a lane of simba's `WideF64x4` (or of `dtilde-lanes`' `WideF64x8`) computes what the f64 kernel
//! computes, bit for bit.
//!
//! `T::simd_sin` is the library's `sin` for f64 and `wide`'s polynomial for its lanes, so the two
//! kernels differed in the last bits, and the library's sine and cosine were, at about 9 ns the
//! pair one state at a time on this project's machine, a third of a jointed kernel's time.
//! `sin_cos` here is the polynomial of `wide` (Agner Fog's vector class library, after Cephes):
//! the angle reduced by a whole number of quarter turns k in three parts of π/2 (Cody and Waite),
//! a polynomial of degree 13 for the sine and 14 for the cosine on [−π/4, π/4], and k mod 4
//! choosing between them and their signs. Every step is an operation of `T` (rounding to an
//! integer by adding and subtracting 1.5 · 2⁵², not a library `floor`, which is a call at the
//! baseline target), so the f64 kernel and each lane do the same operations.
//!
//! Single precision (`f32`, `WideF32x8`) takes Cephes' `sinf` constants: π/2 in three parts that
//! suit a 24-bit significand, and polynomials of degree 7 and 8. The polynomials are wide's
//! coefficients, evaluated by Horner's rule (wide uses Estrin's). Only lanes of floats and f64
//! and f32 themselves take the polynomial: any other scalar, such as a dual number (whose
//! rounding here would carry a derivative), takes its own `simd_sin_cos`.
//!
//! The reduction is exact while k times each part of π/2 is, for |x| up to 2²⁸ rad (f64) and
//! 2¹³ = 8192 rad (f32, about 1300 turns: a wheel of 10 cm radius after 820 m). An f32 angle past
//! 8192 rad, on a lane or alone, is taken through the f64 reduction and polynomials and its value
//! rounded to f32 once (a branch that a kernel's f32 angles take only when one lane is past it;
//! the f64 kernels never test it). Past 2²⁸ rad in either precision, and for NaN and ±∞, the sine
//! and cosine are NaN, not a wrong value (the library's are right at any angle: a continuous
//! joint that turns further must be wrapped by its caller).
//!
//! Accuracy: within 2 ε |v| of the library's value v up to ±1e8 rad, in f64 and in f32 (1.0 to
//! 1.41 ε measured in f64; 1.03 to 1.04 ε in f32 to ±8192 and 0.67 to 0.91 past it, where the
//! f64 value is rounded: `tests/urdf_kernels.rs`, `the_kernels_sines_and_cosines_*`).
//!
//! "Lanes of floats" is taken as every SIMD type (`LANES > 1`): simba's are lanes of f32 or f64.
//! An angle whose sine and cosine a kernel both reads takes one call (`emit::statements`), so
//! that a debug build, which merges nothing, evaluates the polynomial once.

use proc_macro2::TokenStream;
use quote::quote;

/// The `sin_cos` function of a jointed model's kernels, in the module of the batched kernels'
/// helpers (public there, hidden, so that a test can measure it against the library's).
pub(crate) fn helper() -> TokenStream {
    let mul_add = super::fused::helper();
    quote! {
        /// The sine and cosine of `x`, by the same operations for f64 and for every lane.
        #[inline(always)]
        #[allow(dead_code)]
        pub fn sin_cos<T: ::nalgebra::SimdRealField + Copy>(x: T) -> (T, T) {
            use ::nalgebra::{SimdBool, SimdPartialOrd, SimdValue};
            // Lanes of IEEE floats, or f64 or f32 itself: the polynomial. Any other scalar
            // (dual numbers, whose rounding would carry a derivative; a fixed-point number)
            // takes its own.
            let id = ::core::any::TypeId::of::<T>;
            let floats = <T as SimdValue>::LANES > 1
                || id() == ::core::any::TypeId::of::<f64>()
                || id() == ::core::any::TypeId::of::<f32>();
            if !floats {
                return ::nalgebra::SimdComplexField::simd_sin_cos(x);
            }
            let (mut sine, mut cosine) = reduced(x);
            if ::core::mem::size_of::<<T as SimdValue>::Element>() == 4 {
                // Past 8192 rad the single-precision reduction is not exact: such a lane goes
                // through f64, whose reduction is exact to 2^28 rad, and its value is rounded
                // to f32 once. The same for f32 and for each lane of WideF32x8.
                let xa = ::nalgebra::SimdComplexField::simd_abs(x);
                if xa.simd_gt(::nalgebra::convert::<f64, T>(8192.0)).any() {
                    for i in 0..<T as SimdValue>::LANES {
                        let lane: f64 = ::nalgebra::convert_unchecked(T::splat(x.extract(i)));
                        if ::nalgebra::SimdComplexField::simd_abs(lane) > 8192.0 {
                            let (s, c) = reduced(lane);
                            sine.replace(i, ::nalgebra::convert::<f64, T>(s).extract(0));
                            cosine.replace(i, ::nalgebra::convert::<f64, T>(c).extract(0));
                        }
                    }
                }
            }
            (sine, cosine)
        }

        /// The sine and cosine of `x`, lanes of floats or a float, by the reduction and
        /// polynomials of its own precision: NaN past 2^28 rad in f64 and 8192 in f32.
        #[inline(always)]
        // The constants as the reference implementation writes them.
        #[allow(clippy::excessive_precision)]
        fn reduced<T: ::nalgebra::SimdRealField + Copy>(x: T) -> (T, T) {
            #[inline(always)]
            fn c<T: ::nalgebra::SimdRealField + Copy>(v: f64) -> T {
                ::nalgebra::convert::<f64, T>(v)
            }
            // The kernels' own `mul_add`: fused where the target has FMA, as theirs are.
            #mul_add
            use ::nalgebra::{SimdPartialOrd, SimdValue};
            let single = ::core::mem::size_of::<<T as SimdValue>::Element>() == 4;
            // Rounding to the nearest integer, ties to even, for |v| < 2^51 (2^22 in f32).
            let magic: T = c(if single { 12582912.0 } else { 6755399441055744.0 });
            let round = |v: T| (v + magic) - magic;
            let xa = ::nalgebra::SimdComplexField::simd_abs(x);
            let k = round(xa * c(::core::f64::consts::FRAC_2_PI));
            let (p1, p2, p3) = if single {
                (1.5703125, 4.837512969970703125e-4, 7.54978995489188216e-8)
            } else {
                (
                    7.853981554508209228515625e-1 * 2.0,
                    7.94662735614792836714e-9 * 2.0,
                    3.06161699786838294307e-17 * 2.0,
                )
            };
            let r = mul_add(-k, c(p3), mul_add(-k, c(p2), mul_add(-k, c(p1), xa)));
            let r2 = r * r;
            let (s, co) = if single {
                let s = mul_add(mul_add(c(-1.9515295891e-4), r2, c(8.3321608736e-3)), r2, c(-1.6666654611e-1));
                let co = mul_add(
                    mul_add(c(2.443315711809948e-5), r2, c(-1.388731625493765e-3)),
                    r2,
                    c(4.166664568298827e-2),
                );
                (s, co)
            } else {
                let s = mul_add(
                    mul_add(
                        mul_add(
                            mul_add(mul_add(c(1.58962301576546568060e-10), r2, c(-2.50507477628578072866e-8)), r2, c(2.75573136213857245213e-6)),
                            r2,
                            c(-1.98412698295895385996e-4),
                        ),
                        r2,
                        c(8.33333333332211858878e-3),
                    ),
                    r2,
                    c(-1.66666666666666307295e-1),
                );
                let co = mul_add(
                    mul_add(
                        mul_add(
                            mul_add(mul_add(c(-1.13585365213876817300e-11), r2, c(2.08757008419747316778e-9)), r2, c(-2.75573141792967388112e-7)),
                            r2,
                            c(2.48015872888517045348e-5),
                        ),
                        r2,
                        c(-1.38888888888730564116e-3),
                    ),
                    r2,
                    c(4.16666666666665929218e-2),
                );
                (s, co)
            };
            let s = mul_add(r * r2, s, r);
            let co = mul_add(r2 * r2, co, mul_add(-r2, c(0.5), c(1.0)));
            // k mod 4: k - 4 floor(k / 4), the floor of a quarter of a whole number being the
            // nearest integer to k / 4 - 3/8 (never a tie).
            let q = mul_add(-round(mul_add(k, c(0.25), c(-0.375))), c(4.0), k);
            // The quadrant's choice and signs by arithmetic, not by `select` on conditions: a
            // scalar's select on a flag is a branch where the target has no masked moves (x86
            // before AVX-512), and a branch on the quadrant of a random angle would be
            // mispredicted about half the time. w = q mod 2 is +0 or 1 (q / 2 - 1/4 rounds to +0 for q = 0), so
            // that w a + (1 - w) b is a or b exactly: the products are, and a sum with +0 is,
            // since neither polynomial is -0 (s is +0 or not zero, co is near 1). A sign is +-1
            // taken from a product's sign bit, and multiplying by it is exact.
            let w = mul_add(round(mul_add(q, c(0.5), c(-0.25))), c(-2.0), q);
            let v = c::<T>(1.0) - w;
            let sine = mul_add(w, co, v * s);
            let cosine = mul_add(w, s, v * co);
            // The sine is negative for q = 2, 3, flipped again where x's sign bit is set (so
            // that the sine of -0 is -0); the cosine for q = 1, 2, where (q - 1/2)(q - 5/2) < 0.
            let sine = sine * c::<T>(1.0).simd_copysign(x * (c::<T>(1.5) - q));
            let cosine = cosine * c::<T>(1.0).simd_copysign((q - c(0.5)) * (q - c(2.5)));
            // Past the range where the reduction is exact, no value rather than a wrong one.
            let beyond = xa.simd_gt(c(if single { 8192.0 } else { 268435456.0 }));
            let nan: T = c(f64::NAN);
            (
                nan.select(beyond, sine),
                nan.select(beyond, cosine),
            )
        }
    }
}
