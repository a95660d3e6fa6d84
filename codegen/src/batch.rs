//! The batched kernels: a slice of states evaluated `L::LANES` at a time on SIMD lanes.
//!
//! The kernels are generic over `T: SimdRealField`, so the same function that takes `f64` takes
//! simba's `WideF64x4` and evaluates four states in one call; `{kernel}_batch::<L>` packs the
//! fields of `L::LANES` states into the lanes of `L`, runs the kernel once, and unpacks the lanes
//! into the outputs, with the scalar kernel for the tail. Every lane does the operations of the
//! scalar kernel in the same order, so its result is the scalar kernel's, bit for bit.
//!
//! A jointed model's kernels read one `JointState` (SPEC section 9), so theirs pack that state
//! (`joint_state_lanes`) and return an `SMatrix` (`joint_batch`): τ and the bias forces a vector
//! of `DOF` rows, the mass matrix `DOF` × `DOF`. Their sines and cosines are one function of the
//! kernel's scalar (`emit/trig.rs`), the same operations on a lane as on f64, so their lanes are
//! the scalar kernel bit for bit too; their tail takes one more call on lanes, not the scalar
//! kernel (a second instance of the f64 kernel changed how the compiler inlined the first into a
//! caller's loop).

use crate::kernel::{InputKind, Kernel};
use crate::state::state_name;
use dtilde_symbolic::joints::coordinates::Shape;
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};

/// The batched form of a kernel, `{kernel}_batch`.
pub fn batch(k: &Kernel<'_>) -> TokenStream {
    let kernel = Ident::new(&k.name, Span::call_site());
    let state = state_name(&k.name);
    let lanes = lanes_module();
    let chunk = Ident::new("chunk", Span::call_site());
    let packed = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        packed_field(&f, shape(i.kind), &chunk, quote!(#lanes::))
    });
    let tail = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        quote!(s.#f)
    });
    let (output, unpack) = if k.is_tensor() {
        (quote!(Matrix3), quote!(unpack_matrix))
    } else {
        (quote!(Vector3), quote!(unpack))
    };
    let element = quote!(<L as ::nalgebra::SimdValue>::Element);
    batched(
        &kernel,
        ", bit for bit",
        " (re-exported by `dtilde-generated`), ",
        "The states past the last multiple of `L::LANES` go through the scalar kernel.",
        quote!(#state<#element>),
        quote!(::nalgebra::#output<#element>),
        quote! {
            for (chunk, o) in (&mut chunks).zip(&mut outs) {
                #lanes::#unpack(#kernel::<L>(#(#packed),*), o);
            }
            for (s, o) in chunks.remainder().iter().zip(outs.into_remainder()) {
                *o = #kernel(#(#tail),*);
            }
        },
    )
}

/// `{kernel}_batch` over `states: &[state]` into `out: &mut [output]`, with its doc (`exact`
/// after "`out[i]` is the kernel on `states[i]`", `lanes` after the lane types, `tail` on the
/// states past the last chunk) and its length check; `body` evaluates the chunks (`chunks`,
/// `outs`) and the tail.
fn batched(
    kernel: &Ident,
    exact: &str,
    lanes: &str,
    tail: &str,
    state: TokenStream,
    output: TokenStream,
    body: TokenStream,
) -> TokenStream {
    let name = format_ident!("{}", crate::names::batch(&kernel.to_string()));
    let doc = format!(
        "[`{kernel}`] on every state of `states`, `L::LANES` states per call of the kernel on \
         the lanes of `L`, into `out`: `out[i]` is the kernel on `states[i]`{exact}.\n\n\
         `L` is the SIMD type whose lanes are the states' scalar, for f64 simba's \
         `WideF64x4`{lanes}for f32 `WideF32x8`:\n\n\
         ```ignore\n{kernel}_batch::<WideF64x4>(&states, &mut out)?;\n```\n\n\
         {tail} \
         Returns [`LengthMismatch`], and writes nothing, unless `out` is as long as `states`."
    );
    let doc = crate::emit::doc_attrs(&doc);
    quote! {
        #doc
        #[inline]
        pub fn #name<L>(
            states: &[#state],
            out: &mut [#output],
        ) -> ::core::result::Result<(), LengthMismatch>
        where
            L: ::nalgebra::SimdRealField + Copy,
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::SimdRealField + Copy,
        {
            if states.len() != out.len() {
                return Err(LengthMismatch { states: states.len(), out: out.len() });
            }
            let mut chunks = states.chunks_exact(L::LANES);
            let mut outs = out.chunks_exact_mut(L::LANES);
            #body
            Ok(())
        }
    }
}

/// The module of the batched kernels' private helpers, `__dtilde_lanes`: a name of its own, so
/// that a caller's items beside `kernels!` (a `fn pack` of its own, say) do not clash with them.
pub(crate) fn lanes_module() -> Ident {
    Ident::new("__dtilde_lanes", Span::call_site())
}

/// The shape of a kernel's input, as a jointed state's fields have theirs.
pub(crate) fn shape(kind: InputKind) -> Shape {
    match kind {
        InputKind::Scalar(_) => Shape::Scalar,
        InputKind::Vector(_) => Shape::Vector,
        InputKind::Tensor(_) => Shape::Matrix,
    }
}

/// Field `f` of the states of `chunk` packed into lanes as its shape asks, by the helpers of
/// [`lanes_module`] (`helpers`: their path, empty inside the module).
pub(crate) fn packed_field(
    f: &Ident,
    shape: Shape,
    chunk: &Ident,
    helpers: TokenStream,
) -> TokenStream {
    match shape {
        Shape::Scalar => quote!(#helpers pack::<L, _>(#chunk, |s| s.#f)),
        Shape::Vector => quote!(#helpers pack_vector::<L, _>(#chunk, |s| &s.#f)),
        Shape::Matrix => quote!(#helpers pack_matrix::<L, _>(#chunk, |s| &s.#f)),
    }
}

/// Lane `i` of field `f` of a state over lanes (`self`).
pub(crate) fn lane_field(f: &Ident, shape: Shape) -> TokenStream {
    match shape {
        Shape::Scalar => quote!(self.#f.extract(i)),
        Shape::Vector | Shape::Matrix => quote!(self.#f.map(|x| x.extract(i))),
    }
}

/// What every model's batched kernels share: the error for slices of different lengths (public,
/// beside the kernels), and packing into lanes and back (in [`lanes_module`], with `extra`: a
/// jointed model's `pack_joint_state`, from [`joint_state_lanes`]).
pub fn support(extra: TokenStream) -> TokenStream {
    let lanes = lanes_module();
    let helpers = helpers();
    quote! {
        /// A batched kernel was given `states` and `out` of different lengths.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct LengthMismatch {
            /// The number of states.
            pub states: usize,
            /// The number of outputs.
            pub out: usize,
        }

        impl ::core::fmt::Display for LengthMismatch {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                write!(f, "{} states but room for {} outputs", self.states, self.out)
            }
        }

        impl ::core::error::Error for LengthMismatch {}

        /// Packing states into lanes and back, for the batched kernels; a jointed model's
        /// sines and cosines.
        #[doc(hidden)]
        pub mod #lanes {
            #helpers
            #extra
        }
    }
}

/// The helpers of [`lanes_module`] that every model's batched kernels share.
fn helpers() -> TokenStream {
    quote! {
        /// One scalar of each state of `chunk` (`L::LANES` of them), one a lane.
        #[inline(always)]
        #[allow(dead_code)]
        pub(super) fn pack<L: ::nalgebra::SimdValue, S>(
            chunk: &[S],
            get: impl Fn(&S) -> <L as ::nalgebra::SimdValue>::Element,
        ) -> L {
            // `chunk` comes from `chunks_exact(L::LANES)`, so it has a first state.
            let mut lanes = L::splat(get(&chunk[0]));
            for (i, s) in chunk.iter().enumerate().skip(1) {
                lanes.replace(i, get(s));
            }
            lanes
        }

        /// One vector of each state of `chunk`, one a lane of each component.
        #[inline(always)]
        #[allow(dead_code)]
        pub(super) fn pack_vector<L: ::nalgebra::SimdValue + ::nalgebra::Scalar, S>(
            chunk: &[S],
            get: impl Fn(&S) -> &::nalgebra::Vector3<<L as ::nalgebra::SimdValue>::Element>,
        ) -> ::nalgebra::Vector3<L>
        where
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::Scalar + Copy,
        {
            ::nalgebra::Vector3::new(
                pack(chunk, |s| get(s).x),
                pack(chunk, |s| get(s).y),
                pack(chunk, |s| get(s).z),
            )
        }

        /// The tensor fields of `L::LANES` states as one tensor over `L`.
        #[inline(always)]
        #[allow(dead_code)]
        pub(super) fn pack_matrix<L: ::nalgebra::SimdValue + ::nalgebra::Scalar, S>(
            chunk: &[S],
            get: impl Fn(&S) -> &::nalgebra::Matrix3<<L as ::nalgebra::SimdValue>::Element>,
        ) -> ::nalgebra::Matrix3<L>
        where
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::Scalar + Copy,
        {
            ::nalgebra::Matrix3::from_fn(|i, j| pack(chunk, |s| get(s)[(i, j)]))
        }

        /// Lane `i` of the tensor `m` into `out[i]`.
        #[inline(always)]
        #[allow(dead_code)]
        pub(super) fn unpack_matrix<L: ::nalgebra::SimdValue + ::nalgebra::Scalar>(
            m: ::nalgebra::Matrix3<L>,
            out: &mut [::nalgebra::Matrix3<<L as ::nalgebra::SimdValue>::Element>],
        ) where
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::Scalar,
        {
            for (i, o) in out.iter_mut().enumerate() {
                *o = ::nalgebra::Matrix3::from_fn(|r, c| m[(r, c)].extract(i));
            }
        }

        /// Lane `i` of `v` into `out[i]`.
        #[inline(always)]
        #[allow(dead_code)]
        pub(super) fn unpack<L: ::nalgebra::SimdValue + ::nalgebra::Scalar>(
            v: ::nalgebra::Vector3<L>,
            out: &mut [::nalgebra::Vector3<<L as ::nalgebra::SimdValue>::Element>],
        ) where
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::Scalar,
        {
            for (i, o) in out.iter_mut().enumerate() {
                *o = ::nalgebra::Vector3::new(v.x.extract(i), v.y.extract(i), v.z.extract(i));
            }
        }
    }
}

/// A jointed model's state struct in lanes, for [`support`]'s `extra`: `pack_joint_state`,
/// which puts the fields of `L::LANES` states of `JointState<L::Element>` into one
/// `JointState<L>`, each field packed as its shape asks (`fields`: each field's name and shape),
/// and `unpack_lanes`, a vector or matrix over `L` back into one per state.
pub fn joint_state_lanes(fields: &[(Ident, Shape)]) -> TokenStream {
    let chunk = Ident::new("chunk", Span::call_site());
    let packed = fields.iter().map(|(f, shape)| {
        let value = packed_field(f, *shape, &chunk, quote!());
        quote!(#f: #value,)
    });
    quote! {
        /// The states of `chunk` (at most `L::LANES` of them) as one state over `L`, a state a
        /// lane; the lanes past a shorter chunk hold its first state.
        #[inline(always)]
        #[allow(unused_variables)]
        pub(super) fn pack_joint_state<L>(
            chunk: &[super::JointState<<L as ::nalgebra::SimdValue>::Element>],
        ) -> super::JointState<L>
        where
            L: ::nalgebra::SimdValue + ::nalgebra::Scalar + Copy,
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::Scalar + Copy,
        {
            super::JointState { #(#packed)* }
        }

        /// Lane `i` of the vector or matrix `m` into `out[i]`.
        #[inline(always)]
        pub(super) fn unpack_lanes<L, const R: usize, const C: usize>(
            m: ::nalgebra::SMatrix<L, R, C>,
            out: &mut [::nalgebra::SMatrix<<L as ::nalgebra::SimdValue>::Element, R, C>],
        ) where
            L: ::nalgebra::SimdValue + ::nalgebra::Scalar,
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::Scalar,
        {
            for (i, o) in out.iter_mut().enumerate() {
                *o = m.map(|x| x.extract(i));
            }
        }
    }
}

/// The batched form of the jointed kernel `kernel` (`{kernel}_batch`), whose value is an
/// `SMatrix<T, rows, cols>` (τ a vector of `DOF` rows, the mass matrix `DOF` × `DOF`).
pub fn joint_batch(kernel: &Ident, rows: usize, cols: usize) -> TokenStream {
    let element = quote!(<L as ::nalgebra::SimdValue>::Element);
    let lanes = lanes_module();
    batched(
        kernel,
        ", bit for bit",
        ", ",
        "Each lane does the scalar kernel's operations in the same order, its sines and \
         cosines too (one polynomial, the same for f64 and for lanes). The states past the \
         last multiple of `L::LANES` take one more call on lanes (its spare lanes repeat the \
         first of them).",
        quote!(JointState<#element>),
        quote!(::nalgebra::SMatrix<#element, #rows, #cols>),
        quote! {
            for (chunk, o) in (&mut chunks).zip(&mut outs) {
                #lanes::unpack_lanes(#kernel::<L>(&#lanes::pack_joint_state::<L>(chunk)), o);
            }
            // The tail in one more call on lanes, the lanes past it holding its first state
            // (`pack` splats it): no second, scalar, instance of the kernel.
            let rest = chunks.remainder();
            if !rest.is_empty() {
                #lanes::unpack_lanes(
                    #kernel::<L>(&#lanes::pack_joint_state::<L>(rest)),
                    outs.into_remainder(),
                );
            }
        },
    )
}
