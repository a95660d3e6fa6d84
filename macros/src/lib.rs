//! # dtilde-macros
//!
//! `kernels!` turns a model into Rust kernels at build time. The macro holds no logic of its own:
//! it hands its tokens to [`dtilde_codegen::expand`].
//!
//! ```ignore
//! dtilde_macros::kernels!(file = "models/arm.dtl");          // a model file, relative to the crate
//! dtilde_macros::kernels!(file = "models/arm.dtl", naive);   // also the naive forms
//! dtilde_macros::kernels! {                                  // a model inline
//!     frame A; frame B in A turns W; vector p fixed in B;
//!     derive acc = dd[A](p);
//! }
//! ```
//! Each equation × mode becomes `pub fn {equation}_{mode}<T: RealField + Copy>(...)`; a mode with
//! a truncation also gets `{equation}_{mode}_with_neglected`; `KERNELS` lists them all. Invoke it
//! once per module: it also defines the `Kernel` and `OpCount` types of that table.

use proc_macro::TokenStream;

/// The kernels of a model: `kernels!(file = "path")` or the model inline.
#[proc_macro]
pub fn kernels(input: TokenStream) -> TokenStream {
    dtilde_codegen::expand(input.into()).into()
}
