//! # dtilde-generated
//!
//! Every equation × mode of the paper's model (`symbolic/models/paper.dtl`) as a kernel, generated
//! at build time by `dtilde_macros::kernels!`: generic over `T: nalgebra::RealField + Copy` (f32,
//! f64, dual numbers), taking `Vector3<T>` inputs named as in the paper's notation (in lower case)
//! and returning `Vector3<T>`. Each function's documentation shows the expanded form it computes
//! and its operation count. The limited mode's kernels have a `_with_neglected` companion that
//! also returns the terms the approximation drops, to check at run time whether it holds.
#![no_std]
#![warn(missing_docs)]

dtilde_macros::kernels!(file = "../symbolic/models/paper.dtl", naive);
