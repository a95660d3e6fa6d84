//! # dtilde-generated
//!
//! Every equation × mode of the paper's model (`symbolic/models/paper.dtl`) as a kernel, generated
//! at build time by `dtilde_macros::kernels!`: generic over `T: nalgebra::SimdRealField + Copy`,
//! so over any real scalar (f32, f64, dual numbers) and over SIMD lanes of one ([`WideF64x4`],
//! [`WideF64x8`], [`WideF32x8`]: 4 or 8 states per call), taking `Vector3<T>` inputs named as in the paper's
//! notation (in lower case) and returning `Vector3<T>`. Each function's documentation shows the
//! expanded form it computes and its operation count. The limited mode's kernels have a
//! `_with_neglected` companion that also returns the terms the approximation drops, to check at
//! run time whether it holds. With the feature `naive`, each kernel also has a `{kernel}_naive`
//! companion, its term-by-term form, for comparison (the benches enable it).
//!
//! Each kernel also has a state struct with one named field per input (`Eq21GeneralState`), and a
//! batched form over a slice of them that packs the states into SIMD lanes:
//!
//! ```
//! use dtilde_generated::{eq7_fixed_batch, Eq7FixedState, WideF64x4};
//! use nalgebra::Vector3;
//!
//! let state = Eq7FixedState {
//!     omega: Vector3::new(0.0, 0.0, 1.0),
//!     d0_omega: Vector3::zeros(),
//!     p_co1: Vector3::new(1.0, 0.0, 0.0),
//!     p_o1m: Vector3::new(0.0, 1.0, 0.0),
//! };
//! let states = [state; 10];
//! let mut out = [Vector3::zeros(); 10];
//! eq7_fixed_batch::<WideF64x4>(&states, &mut out).unwrap();
//! assert_eq!(out[9], Vector3::new(-1.0, -1.0, 0.0));
//! assert_eq!(out[9], state.eval());
//! ```
#![no_std]
#![warn(missing_docs)]

/// SIMD lanes for the batched kernels: 4 × f64 and 8 × f32 (simba's types over `wide`; without
/// AVX enabled at compile time, `WideF64x4` is two 128-bit SSE2 registers), and 8 × f64
/// (`dtilde-lanes`' type over `wide`'s eight f64: one AVX-512 register where the target has
/// AVX-512, as with `-C target-cpu=native` on such a machine, and otherwise two halves of
/// `wide`'s four f64).
pub use dtilde_lanes::WideF64x8;
pub use simba::simd::{WideF32x8, WideF64x4};

#[cfg(not(feature = "naive"))]
dtilde_macros::kernels!(file = "../symbolic/models/paper.dtl");
#[cfg(feature = "naive")]
dtilde_macros::kernels!(file = "../symbolic/models/paper.dtl", naive);
