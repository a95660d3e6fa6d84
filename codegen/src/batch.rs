//! The batched kernels: a slice of states evaluated `L::LANES` at a time on SIMD lanes.
//!
//! The kernels are generic over `T: SimdRealField`, so the same function that takes `f64` takes
//! simba's `WideF64x4` and evaluates four states in one call; `{kernel}_batch::<L>` packs the
//! fields of `L::LANES` states into the lanes of `L`, runs the kernel once, and unpacks the lanes
//! into the outputs, with the scalar kernel for the tail. Every lane does the operations of the
//! scalar kernel in the same order, so its result is the scalar kernel's, bit for bit.

use crate::kernel::{InputKind, Kernel};
use crate::state::state_name;
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};

/// The batched form of a kernel, `{kernel}_batch`.
pub fn batch(k: &Kernel<'_>) -> TokenStream {
    let name = format_ident!("{}_batch", k.name);
    let kernel = Ident::new(&k.name, Span::call_site());
    let state = state_name(&k.name);
    let packed = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        match i.kind {
            InputKind::Vector(_) => quote!(pack_vector::<L, _>(chunk, |s| &s.#f)),
            InputKind::Scalar(_) => quote!(pack::<L, _>(chunk, |s| s.#f)),
            InputKind::Tensor(_) => quote!(pack_matrix::<L, _>(chunk, |s| &s.#f)),
        }
    });
    let tail = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        quote!(s.#f)
    });
    let doc = format!(
        "[`{kernel}`] on every state of `states`, `L::LANES` states per call of the kernel on \
         the lanes of `L`, into `out`: `out[i]` is the kernel on `states[i]`, bit for bit.\n\n\
         `L` is the SIMD type whose lanes are the states' scalar, for f64 simba's `WideF64x4` \
         (re-exported by `dtilde-generated`), for f32 `WideF32x8`:\n\n\
         ```ignore\n{kernel}_batch::<WideF64x4>(&states, &mut out)?;\n```\n\n\
         The states past the last multiple of `L::LANES` go through the scalar kernel. \
         Returns [`LengthMismatch`], and writes nothing, unless `out` is as long as `states`."
    );
    let doc = crate::emit::doc_attrs(&doc);
    let (output, unpack) = if k.is_tensor() {
        (quote!(Matrix3), quote!(unpack_matrix))
    } else {
        (quote!(Vector3), quote!(unpack))
    };
    quote! {
        #doc
        #[inline]
        pub fn #name<L>(
            states: &[#state<<L as ::nalgebra::SimdValue>::Element>],
            out: &mut [::nalgebra::#output<<L as ::nalgebra::SimdValue>::Element>],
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
            for (chunk, o) in (&mut chunks).zip(&mut outs) {
                #unpack(#kernel::<L>(#(#packed),*), o);
            }
            for (s, o) in chunks.remainder().iter().zip(outs.into_remainder()) {
                *o = #kernel(#(#tail),*);
            }
            Ok(())
        }
    }
}

/// What every model's batched kernels share: the error for slices of different lengths, and
/// packing into lanes and back.
pub fn support() -> TokenStream {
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

        /// One scalar of each state of `chunk` (`L::LANES` of them), one a lane.
        #[inline(always)]
        #[allow(dead_code)]
        fn pack<L: ::nalgebra::SimdValue, S>(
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
        fn pack_vector<L: ::nalgebra::SimdValue + ::nalgebra::Scalar, S>(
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
        fn pack_matrix<L: ::nalgebra::SimdValue + ::nalgebra::Scalar, S>(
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
        fn unpack_matrix<L: ::nalgebra::SimdValue + ::nalgebra::Scalar>(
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
        fn unpack<L: ::nalgebra::SimdValue + ::nalgebra::Scalar>(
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
