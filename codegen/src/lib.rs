//! # dtilde-codegen
//!
//! Turns a canonical form of dtilde-symbolic into a Rust function over nalgebra, generic over the
//! scalar (a real type, or SIMD lanes of one). The pipeline: the vector DAG ([`vector`]: term by
//! term, or factored; or the equation by its structure, [`structured`], where that is smaller),
//! then scalar operations ([`scalar`]: component-level CSE and folding), then
//! tokens ([`emit`]), with each kernel's state struct ([`state`]) and its batched form over a
//! slice of states ([`batch`]), none of their names taken twice ([`names`]). Every stage is judged by its operation count ([`OpCount`]),
//! reported in the emitted rustdoc.
#![warn(missing_docs)]

pub mod batch;
pub mod emit;
pub mod expand;
pub mod joints;
pub mod kernel;
pub mod names;
pub mod scalar;
pub mod state;
pub mod structured;
pub mod vector;

pub use emit::{model_kernels, pretty, EquationError};
pub use expand::expand;
pub use kernel::{Kernel, KernelError, Options, STAGES};
pub use scalar::OpCount;
