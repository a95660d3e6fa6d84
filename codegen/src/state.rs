//! A kernel's inputs as one struct, one named field per input: `Eq21GeneralState<T>`, which a
//! caller fills by name instead of passing seventeen positional vectors in the right order.

use crate::kernel::{Input, InputKind, Kernel};
use dtilde_symbolic::syntax::Motion;
use dtilde_symbolic::Model;
use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;

/// The state struct's name: the kernel's in upper camel case, `eq21_general` → `Eq21GeneralState`.
pub fn state_name(kernel: &str) -> Ident {
    let mut s: String = kernel
        .split('_')
        .map(|part| {
            let mut c = part.chars();
            c.next()
                .map(|f| f.to_uppercase().chain(c).collect::<String>())
                .unwrap_or_default()
        })
        .collect();
    s.push_str("State");
    Ident::new(&s, Span::call_site())
}

fn ordinal(n: u8) -> String {
    match n {
        1 => "first".into(),
        2 => "second".into(),
        3 => "third".into(),
        n => format!("{n}th"),
    }
}

/// A doc comment as one sentence: its lines joined, ending with a full stop.
fn sentence(doc: &[String]) -> Option<String> {
    let s = doc.join(" ");
    let s = s.trim();
    match s.chars().last() {
        None => None,
        Some('.' | '!' | '?') => Some(s.to_string()),
        Some(_) => Some(format!("{s}.")),
    }
}

/// What the model says of an input: its symbol's doc comment, where it lives, and for a local
/// derivative which one it is.
pub fn input_doc(model: &Model, input: &Input) -> String {
    match input.kind {
        InputKind::Tensor(t) => {
            let sym = model.symbols.tensor(t.tensor());
            let home = &model.symbols.frame(sym.home).name;
            let what = sentence(&sym.doc).unwrap_or_else(|| "A symmetric tensor.".into());
            if t.order() == 0 {
                format!(
                    "`{}`, at home in frame {home}, in the common basis: {what}",
                    input.name
                )
            } else {
                format!(
                    "`{}`: the {} local derivative in frame {home} of `{}`. `{}`: {what}",
                    input.name,
                    ordinal(t.order()),
                    sym.name,
                    sym.name
                )
            }
        }
        InputKind::Scalar(s) => {
            let sym = &model.symbols.scalars[s.0 as usize];
            let what = sentence(&sym.doc).unwrap_or_else(|| "A scalar constant.".into());
            format!("`{}`: {what}", input.name)
        }
        InputKind::Vector(l) => {
            let v = model.symbols.vector(l.vector());
            let home = &model.symbols.frame(v.home).name;
            let motion = match v.motion {
                Motion::Fixed => format!(", fixed in frame {home}"),
                Motion::Moves if !v.angular => format!(", moving in frame {home}"),
                Motion::Moves => String::new(),
            };
            let what = sentence(&v.doc).unwrap_or_else(|| "A vector.".into());
            if l.order() == 0 {
                format!("`{}`{motion}: {what}", input.name)
            } else {
                format!(
                    "`{}`: the {} local derivative in frame {home} of `{}`. `{}`{motion}: {what}",
                    input.name,
                    ordinal(l.order()),
                    v.name,
                    v.name
                )
            }
        }
    }
}

/// The type of an input's field over the scalar `T`.
pub fn field_type(input: &Input) -> TokenStream {
    match input.kind {
        InputKind::Vector(_) => quote!(::nalgebra::Vector3<T>),
        InputKind::Scalar(_) => quote!(T),
        InputKind::Tensor(_) => quote!(::nalgebra::Matrix3<T>),
    }
}

/// The struct of a kernel's inputs, with `from_inputs` (the order of its `KERNELS` entry) and
/// `eval` (the kernel on it).
pub fn state(k: &Kernel<'_>) -> TokenStream {
    let name = state_name(&k.name);
    let kernel = Ident::new(&k.name, Span::call_site());
    let fields = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        let doc = format!(" {}", input_doc(k.model, i));
        let ty = field_type(i);
        quote!(#[doc = #doc] pub #f: #ty,)
    });
    let (mut v, mut s, mut t) = (0usize, 0usize, 0usize);
    let from = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        match i.kind {
            InputKind::Vector(_) => {
                v += 1;
                let n = v - 1;
                quote!(#f: vectors[#n])
            }
            InputKind::Scalar(_) => {
                s += 1;
                let n = s - 1;
                quote!(#f: scalars[#n])
            }
            InputKind::Tensor(_) => {
                t += 1;
                let n = t - 1;
                quote!(#f: tensors[#n])
            }
        }
    });
    let from: Vec<TokenStream> = from.collect();
    let args = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        quote!(self.#f)
    });
    let doc = format!(
        " The inputs of [`{}`], by name: the state one evaluation needs. Over `f64` (or any \
         `RealField`) it is one state; [`{}_batch`] takes a slice of them.",
        k.name, k.name
    );
    let eval_doc = format!(" [`{}`] on this state.", k.name);
    let output = k.output_type();
    let lanes = crate::batch::lanes_module();
    let states = Ident::new("states", Span::call_site());
    let packed = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        let value =
            crate::batch::packed_field(&f, crate::batch::shape(i.kind), &states, quote!(#lanes::));
        quote!(#f: #value)
    });
    let lane = k.inputs.iter().map(|i| {
        let f = Ident::new(&i.rust, Span::call_site());
        let value = crate::batch::lane_field(&f, crate::batch::shape(i.kind));
        quote!(#f: #value)
    });
    let lanes_doc = format!(
        " `L::LANES` states in the lanes of `L`, state `i` in lane `i` of every field: the \
         state on which [`{kernel}`] evaluates them all in one call, as [`{kernel}_batch`] does \
         chunk by chunk. A caller that evaluates the same states many times keeps them so; \
         lane `i` of the output is the kernel on `states[i]`, bit for bit (nalgebra's \
         `SimdValue::extract` reads it). `None` unless `states` holds `L::LANES` states.\n\n\
         ```ignore\n\
         let lanes = {name}::<WideF64x4>::from_lanes(&states[..4]).unwrap();\n\
         let out = lanes.eval(); // out.extract(2) is the kernel on states[2]\n\
         ```"
    );
    quote! {
        #[doc = #doc]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct #name<T: ::nalgebra::Scalar> {
            #(#fields)*
        }

        impl<T: ::nalgebra::SimdRealField + Copy> #name<T> {
            /// The state from its inputs in the order of the kernel's [`KERNELS`] entry;
            /// `None` for slices of other lengths.
            pub fn from_inputs(
                vectors: &[::nalgebra::Vector3<T>],
                scalars: &[T],
                tensors: &[::nalgebra::Matrix3<T>],
            ) -> Option<Self> {
                let _ = (scalars, tensors);
                if vectors.len() != #v || scalars.len() != #s || tensors.len() != #t {
                    return None;
                }
                Some(#name { #(#from),* })
            }

            #[doc = #eval_doc]
            #[inline]
            pub fn eval(&self) -> #output {
                #kernel(#(#args),*)
            }
        }

        impl<L> #name<L>
        where
            L: ::nalgebra::SimdRealField + Copy,
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::SimdRealField + Copy,
        {
            #[doc = #lanes_doc]
            #[inline]
            pub fn from_lanes(
                states: &[#name<<L as ::nalgebra::SimdValue>::Element>],
            ) -> Option<Self> {
                if states.len() != L::LANES {
                    return None;
                }
                Some(#name { #(#packed),* })
            }

            /// The state in lane `i`: what [`Self::from_lanes`] put there; `None` past
            /// `L::LANES`.
            #[inline]
            pub fn lane(&self, i: usize) -> Option<#name<<L as ::nalgebra::SimdValue>::Element>> {
                if i >= L::LANES {
                    return None;
                }
                Some(#name { #(#lane),* })
            }
        }
    }
}
