//! Rust tokens: each kernel a function generic over `T: SimdRealField + Copy` (a scalar such as
//! f64, or SIMD lanes of scalars), over nalgebra; its state struct ([`crate::state`]) and batched
//! form ([`crate::batch`]).

use crate::kernel::{Input, InputKind, Kernel, KernelError, Options};
use crate::scalar::{SDag, SId, SOp};
use dtilde_symbolic::Model;
use num_traits::ToPrimitive;
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};
use rustc_hash::FxHashMap;

pub(crate) mod fused;
pub(crate) mod trig;

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

/// The names of a program's temporaries, `t0`, `t1`, ... in the order they are written; with
/// another prefix (`t_0`, `t__0`, ...) where a name the body sees, an input's, has that form, so
/// that a temporary never shadows an input (`scalar t0, t1;` read as temporaries computed the
/// wrong value).
#[derive(Debug, Clone, Default)]
pub(crate) struct Temporaries {
    prefix: String,
    index: FxHashMap<SId, usize>,
}

impl Temporaries {
    /// Temporaries whose names are none of `taken`.
    pub(crate) fn avoiding<'a>(taken: impl IntoIterator<Item = &'a str> + Clone) -> Temporaries {
        let mut prefix = String::from("t");
        let clashes = |prefix: &str| {
            taken.clone().into_iter().any(|name| {
                name.strip_prefix(prefix).is_some_and(|rest| {
                    !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit())
                })
            })
        };
        while clashes(&prefix) {
            prefix.push('_');
        }
        Temporaries {
            prefix,
            index: FxHashMap::default(),
        }
    }

    fn contains(&self, id: SId) -> bool {
        self.index.contains_key(&id)
    }

    /// Names `id` the next temporary, and returns that name.
    fn push(&mut self, id: SId) -> Ident {
        let n = self.index.len();
        self.index.insert(id, n);
        format_ident!("{}{}", self.prefix, n)
    }

    /// The name of a temporary already written.
    fn name(&self, id: SId) -> Ident {
        format_ident!("{}{}", self.prefix, self.index[&id])
    }
}

/// The expression of one scalar operation; leaves are written in place, others by name.
fn operand(
    p: &SDag,
    id: SId,
    args: &FxHashMap<InputKind, Ident>,
    names: &Temporaries,
) -> TokenStream {
    match &p.ops[id.0 as usize] {
        SOp::Component(l, i) => {
            let arg = &args[&InputKind::Vector(*l)];
            let c = ident(["x", "y", "z"][*i as usize]);
            quote!(#arg.#c)
        }
        SOp::Scalar(s) => {
            let arg = &args[&InputKind::Scalar(*s)];
            quote!(#arg)
        }
        SOp::TensorComponent(t, i, j) => {
            let arg = &args[&InputKind::Tensor(*t)];
            let (i, j) = (*i as usize, *j as usize);
            quote!(#arg[(#i, #j)])
        }
        // Constants and temporaries are written as for any kernel.
        _ => operand_of(p, id, &FxHashMap::default(), names),
    }
}

/// The expression of one scalar operation, with the leaves read as `args` says (a jointed
/// kernel's state fields); constants in place, others by name.
pub(crate) fn operand_of(
    p: &SDag,
    id: SId,
    args: &FxHashMap<SOp, TokenStream>,
    names: &Temporaries,
) -> TokenStream {
    let op = &p.ops[id.0 as usize];
    if let Some(read) = args.get(op) {
        return read.clone();
    }
    match op {
        SOp::Const(q) => {
            let v = q.numer().to_f64().unwrap_or(f64::NAN) / q.denom().to_f64().unwrap_or(f64::NAN);
            quote!(::nalgebra::convert::<f64, T>(#v))
        }
        _ => {
            let t = names.name(id);
            quote!(#t)
        }
    }
}

/// The expression of an operation that computes (not a leaf), its operands written by `o`.
pub(crate) fn arithmetic(op: &SOp, o: impl Fn(&SId) -> TokenStream) -> Option<TokenStream> {
    Some(match op {
        SOp::Add(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a + #b)
        }
        SOp::Sub(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a - #b)
        }
        SOp::Mul(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a * #b)
        }
        SOp::Neg(a) => {
            let a = o(a);
            quote!(-#a)
        }
        SOp::Div(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a / #b)
        }
        SOp::Sin(a) => {
            let a = o(a);
            let lanes = crate::batch::lanes_module();
            quote!(#lanes::sin_cos(#a).0)
        }
        SOp::Cos(a) => {
            let a = o(a);
            let lanes = crate::batch::lanes_module();
            quote!(#lanes::sin_cos(#a).1)
        }
        _ => return None,
    })
}

/// One `let` per live operation that computes, in program order, with the products that one
/// addition reads fused into it ([`fused`]; the helper first, if any is), operands written by
/// `read`; and the temporaries' names (`names`, none written yet), numbered over the operations
/// that are written.
pub(crate) fn statements(
    p: &SDag,
    roots: &[SId],
    mut names: Temporaries,
    read: impl Fn(SId, &Temporaries) -> TokenStream,
) -> (Vec<TokenStream>, Temporaries) {
    let live = p.live(roots);
    let fusion = fused::Fusion::plan(p, &live, roots);
    let mut lets = Vec::new();
    if fusion.fused > 0 {
        lets.push(fused::helper());
    }
    let pairs = sine_cosine_pairs(p, &live);
    for (i, op) in p.ops.iter().enumerate() {
        if !live[i] || fusion.absorbed[i] || names.contains(SId(i as u32)) {
            continue;
        }
        let o = |id: &SId| read(*id, &names);
        if let Some(&(angle, sin, cos)) = pairs.get(&SId(i as u32)) {
            // Both of one angle from one call, at the first of them: a debug build would
            // otherwise evaluate the polynomial twice (an optimised one merges the calls).
            let a = o(&angle);
            let lanes = crate::batch::lanes_module();
            let (s, c) = (names.push(sin), names.push(cos));
            lets.push(quote!(let (#s, #c): (T, T) = #lanes::sin_cos(#a);));
            continue;
        }
        let Some(e) = fusion.expression(p, i, o).or_else(|| arithmetic(op, o)) else {
            continue;
        };
        let t = names.push(SId(i as u32));
        lets.push(quote!(let #t: T = #e;));
    }
    (lets, names)
}

/// The live sines and cosines whose angle has both, each of them mapped to (angle, sine,
/// cosine).
fn sine_cosine_pairs(p: &SDag, live: &[bool]) -> FxHashMap<SId, (SId, SId, SId)> {
    let mut by_angle: FxHashMap<SId, (Option<SId>, Option<SId>)> = FxHashMap::default();
    for (i, op) in p.ops.iter().enumerate() {
        match op {
            SOp::Sin(a) if live[i] => by_angle.entry(*a).or_default().0 = Some(SId(i as u32)),
            SOp::Cos(a) if live[i] => by_angle.entry(*a).or_default().1 = Some(SId(i as u32)),
            _ => {}
        }
    }
    let mut pairs = FxHashMap::default();
    for (angle, (sin, cos)) in by_angle {
        if let (Some(sin), Some(cos)) = (sin, cos) {
            pairs.insert(sin, (angle, sin, cos));
            pairs.insert(cos, (angle, sin, cos));
        }
    }
    pairs
}

/// The body: one `let` per live operation, then the outputs: vectors, or with `tensor` a
/// `Matrix3` from each three outputs, its columns.
fn body(p: &SDag, outs: &[[SId; 3]], inputs: &[Input], tensor: bool) -> TokenStream {
    let args: FxHashMap<InputKind, Ident> =
        inputs.iter().map(|i| (i.kind, ident(&i.rust))).collect();
    let roots: Vec<SId> = outs.concat();
    let taken = inputs.iter().map(|i| i.rust.as_str());
    let (lets, names) = statements(p, &roots, Temporaries::avoiding(taken), |id, names| {
        operand(p, id, &args, names)
    });
    let vectors: Vec<TokenStream> = if tensor {
        outs.chunks(3)
            .map(|columns| {
                // Matrix3::new takes the entries row by row; entry (i, j) is column j's i-th.
                let entries = (0..3).flat_map(|i| {
                    let (args, names) = (&args, &names);
                    columns.iter().map(move |c| operand(p, c[i], args, names))
                });
                quote!(::nalgebra::Matrix3::new(#(#entries),*))
            })
            .collect()
    } else {
        outs.iter()
            .map(|c| {
                let (x, y, z) = (
                    operand(p, c[0], &args, &names),
                    operand(p, c[1], &args, &names),
                    operand(p, c[2], &args, &names),
                );
                quote!(::nalgebra::Vector3::new(#x, #y, #z))
            })
            .collect()
    };
    let result = if vectors.len() == 1 {
        vectors[0].clone()
    } else {
        quote!((#(#vectors),*))
    };
    quote!(#(#lets)* #result)
}

fn params(inputs: &[Input]) -> Vec<TokenStream> {
    inputs
        .iter()
        .map(|i| {
            let a = ident(&i.rust);
            match i.kind {
                InputKind::Vector(_) => quote!(#a: ::nalgebra::Vector3<T>),
                InputKind::Scalar(_) => quote!(#a: T),
                InputKind::Tensor(_) => quote!(#a: ::nalgebra::Matrix3<T>),
            }
        })
        .collect()
}

/// Doc attributes, one a line, so that formatted code shows them as `///` comments.
pub(crate) fn doc_attrs(doc: &str) -> TokenStream {
    let lines = doc.lines().map(|l| {
        if l.is_empty() {
            String::new()
        } else {
            format!(" {l}")
        }
    });
    quote!(#(#[doc = #lines])*)
}

/// The largest optimised kernel (multiplications, additions and negations) that is always
/// inlined.
pub const ALWAYS_INLINE_OPS: usize = 1500;

/// A kernel's inlining attribute: `#[inline(always)]` for an optimised kernel of at most
/// [`ALWAYS_INLINE_OPS`] operations, `#[inline]` otherwise. Its inputs are vectors by value (17
/// of them for eq21): called out of line, the caller copies each onto the stack and the kernel
/// reads it back, which costs about as much as a small kernel's arithmetic. Inlined, they stay
/// where the caller has them. The naive forms (tens of thousands of operations) are left to the
/// compiler.
fn inline(options: Options, count: crate::scalar::OpCount) -> TokenStream {
    if options == Options::OPTIMISED && count.total() <= ALWAYS_INLINE_OPS {
        quote!(#[inline(always)])
    } else {
        quote!(#[inline])
    }
}

/// The kernel function under `options`, named `name`.
pub fn function(k: &Kernel<'_>, name: &str, options: Options, doc: &str) -> TokenStream {
    let (p, outs) = k.program_of(options);
    let body = body(&p, &outs, &k.inputs, k.is_tensor());
    let params = params(&k.inputs);
    let name = ident(name);
    let doc = doc_attrs(doc);
    let output = k.output_type();
    let inline = inline(options, p.count(&outs.concat()));
    quote! {
        #doc
        #[allow(clippy::too_many_arguments, clippy::let_and_return, unused_parens)]
        #inline
        pub fn #name<T: ::nalgebra::SimdRealField + Copy>(#(#params),*) -> #output {
            #body
        }
    }
}

/// The companion of a truncating mode's kernel: the kept form and the neglected part, so that a
/// controller can check at run time whether the approximation holds.
pub fn companion(k: &Kernel<'_>) -> TokenStream {
    let (p, outs) = k.program(&[&k.kept, &k.neglected], Options::OPTIMISED);
    let count = p.count(&outs.concat());
    let body = body(&p, &outs, &k.companion_inputs, k.is_tensor());
    let params = params(&k.companion_inputs);
    let output = k.output_type();
    let name = format_ident!("{}", crate::names::companion(&k.name));
    let base = &k.name;
    let doc = format!(
        "[`{base}`] together with the terms its mode neglects: returns `(kept, neglected)`; the \
         approximation holds while `neglected` is small next to `kept`.\n\n\
         The neglected part has {} terms. Operation count of both together: {} mul, {} add, {} neg.",
        k.neglected.len(),
        count.mul,
        count.add,
        count.neg
    );
    let doc = doc_attrs(&doc);
    quote! {
        #doc
        #[allow(clippy::too_many_arguments, clippy::let_and_return, unused_parens)]
        #[inline]
        pub fn #name<T: ::nalgebra::SimdRealField + Copy>(#(#params),*)
            -> (#output, #output) {
            #body
        }
    }
}

/// The call of a kernel on slices of inputs in its order, for the generic dispatcher.
fn dispatch_arm(k: &Kernel<'_>) -> TokenStream {
    let name = ident(&k.name);
    let (mut v, mut s, mut t) = (0usize, 0usize, 0usize);
    let args: Vec<TokenStream> = k
        .inputs
        .iter()
        .map(|i| match i.kind {
            InputKind::Vector(_) => {
                v += 1;
                let n = v - 1;
                quote!(vectors[#n])
            }
            InputKind::Scalar(_) => {
                s += 1;
                let n = s - 1;
                quote!(scalars[#n])
            }
            InputKind::Tensor(_) => {
                t += 1;
                let n = t - 1;
                quote!(tensors[#n])
            }
        })
        .collect();
    let (e, m) = (&k.equation, &k.mode);
    quote! {
        (#e, #m) if vectors.len() == #v && scalars.len() == #s && tensors.len() == #t => {
            Some(#name::<T>(#(#args),*))
        }
    }
}

/// A kernel of a model that cannot be emitted: why, and where its equation is declared.
#[derive(Debug, Clone)]
pub struct EquationError {
    /// The span of the equation's name in the model; `None` for a jointed model's kernels, whose
    /// joint-space quantities no equation of the model declares.
    pub span: Option<Span>,
    /// The equation's name; `None` as `span` is.
    pub equation: Option<String>,
    /// Why its kernel cannot be emitted.
    pub error: KernelError,
}

/// Every kernel of a model, its companions, optionally naive variants, and a dispatch table; a
/// kernel that cannot be emitted is an error at its equation.
pub fn model_kernels(model: &Model, naive: bool) -> Result<TokenStream, EquationError> {
    if model.joints.is_some() {
        // A jointed model's kernels are its joint-space quantities, over its joint coordinates.
        return crate::joints::joint_kernels(model).map_err(|error| EquationError {
            span: None,
            equation: None,
            error,
        });
    }
    let mut items = Vec::new();
    let mut table = Vec::new();
    let mut arms = Vec::new();
    let mut tensor_arms = Vec::new();
    let modes: Vec<&str> = model.modes.iter().map(|m| m.name.as_str()).collect();
    let mut names = crate::names::Names::new();
    for eq in &model.equations {
        let at_equation = |error| EquationError {
            span: Some(eq.span),
            equation: Some(eq.name.clone()),
            error,
        };
        // Every mode's kernel from one expansion of the equation.
        let derivations = model
            .derive_modes(&eq.name, &modes)
            .map_err(|e| at_equation(KernelError(e.to_string())))?;
        for d in derivations {
            let k = Kernel::from_derivation(model, d).map_err(at_equation)?;
            names.take_kernel(&k, naive).map_err(at_equation)?;
            items.push(function(&k, &k.name, Options::OPTIMISED, &k.doc()));
            items.push(crate::state::state(&k));
            items.push(crate::batch::batch(&k));
            if k.has_companion() {
                items.push(companion(&k));
            }
            if naive {
                let doc = format!(
                    "The naive term-by-term form of [`{}`], for comparison.",
                    k.name
                );
                items.push(function(
                    &k,
                    &crate::names::naive(&k.name),
                    Options::NAIVE,
                    &doc,
                ));
            }
            let (e, m) = (&k.equation, &k.mode);
            let vector_inputs: Vec<&str> = k
                .inputs
                .iter()
                .filter(|i| matches!(i.kind, InputKind::Vector(_)))
                .map(|i| i.name.as_str())
                .collect();
            let scalar_inputs: Vec<&str> = k
                .inputs
                .iter()
                .filter(|i| matches!(i.kind, InputKind::Scalar(_)))
                .map(|i| i.name.as_str())
                .collect();
            let tensor_inputs: Vec<&str> = k
                .inputs
                .iter()
                .filter(|i| matches!(i.kind, InputKind::Tensor(_)))
                .map(|i| i.name.as_str())
                .collect();
            let c = k.emitted_count();
            let n = k.count(Options::NAIVE);
            let (cm, ca, cn, nm, na, nn) = (c.mul, c.add, c.neg, n.mul, n.add, n.neg);
            let eval = if k.is_tensor() {
                tensor_arms.push(dispatch_arm(&k));
                quote!(|vectors, scalars, tensors| {
                    eval_tensor::<f64>(#e, #m, vectors, scalars, tensors).map(Output::Tensor)
                })
            } else {
                arms.push(dispatch_arm(&k));
                quote!(|vectors, scalars, tensors| {
                    eval::<f64>(#e, #m, vectors, scalars, tensors).map(Output::Vector)
                })
            };
            table.push(quote! {
                Kernel {
                    equation: #e,
                    mode: #m,
                    vector_inputs: &[#(#vector_inputs),*],
                    scalar_inputs: &[#(#scalar_inputs),*],
                    tensor_inputs: &[#(#tensor_inputs),*],
                    eval: #eval,
                    ops: OpCount { mul: #cm, add: #ca, neg: #cn },
                    naive_ops: OpCount { mul: #nm, add: #na, neg: #nn },
                }
            });
        }
    }
    let batch_support = crate::batch::support(quote!());
    Ok(quote! {
        #(#items)*

        #batch_support

        /// Operation counts of a kernel (a subtraction counts as an add).
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct OpCount {
            /// Multiplications.
            pub mul: usize,
            /// Additions and subtractions.
            pub add: usize,
            /// Negations.
            pub neg: usize,
        }

        /// One compiled kernel, for dispatch by equation and mode name.
        #[derive(Debug, Clone, Copy)]
        pub struct Kernel {
            /// The equation's name.
            pub equation: &'static str,
            /// The mode's name.
            pub mode: &'static str,
            /// The vector inputs, in the order `eval` takes them.
            pub vector_inputs: &'static [&'static str],
            /// The scalar inputs, in the order `eval` takes them.
            pub scalar_inputs: &'static [&'static str],
            /// The tensor inputs (symmetric, in the common basis), in the order `eval` takes them.
            pub tensor_inputs: &'static [&'static str],
            /// The kernel in f64, inputs in the order above (`None` for slices of other lengths).
            pub eval: fn(
                &[::nalgebra::Vector3<f64>],
                &[f64],
                &[::nalgebra::Matrix3<f64>],
            ) -> Option<Output<f64>>,
            /// The optimised kernel's operation count.
            pub ops: OpCount,
            /// The naive term-by-term form's operation count.
            pub naive_ops: OpCount,
        }

        /// What a kernel returns: a vector, or a tensor (in the common basis).
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum Output<T: ::nalgebra::Scalar> {
            /// A vector quantity.
            Vector(::nalgebra::Vector3<T>),
            /// A tensor-valued quantity.
            Tensor(::nalgebra::Matrix3<T>),
        }

        impl<T: ::nalgebra::Scalar> Output<T> {
            /// The vector, if the kernel returns one.
            pub fn vector(self) -> Option<::nalgebra::Vector3<T>> {
                match self {
                    Output::Vector(v) => Some(v),
                    Output::Tensor(_) => None,
                }
            }

            /// The tensor, if the kernel returns one.
            pub fn tensor(self) -> Option<::nalgebra::Matrix3<T>> {
                match self {
                    Output::Tensor(t) => Some(t),
                    Output::Vector(_) => None,
                }
            }
        }

        /// Every kernel of the model.
        pub const KERNELS: &[Kernel] = &[#(#table),*];

        /// Runs the vector-valued kernel of `equation` under `mode` on inputs in the order of its
        /// [`Kernel`] entry, for any scalar type; `None` for an unknown kernel, a tensor-valued
        /// one ([`eval_tensor`]), or slices of other lengths.
        pub fn eval<T: ::nalgebra::RealField + Copy>(
            equation: &str,
            mode: &str,
            vectors: &[::nalgebra::Vector3<T>],
            scalars: &[T],
            tensors: &[::nalgebra::Matrix3<T>],
        ) -> Option<::nalgebra::Vector3<T>> {
            let _ = (scalars, tensors);
            match (equation, mode) {
                #(#arms)*
                _ => None,
            }
        }

        /// Runs the tensor-valued kernel of `equation` under `mode` as [`eval`] runs a vector
        /// one; `None` for an unknown kernel, a vector-valued one, or slices of other lengths.
        #[allow(unused_variables)]
        pub fn eval_tensor<T: ::nalgebra::RealField + Copy>(
            equation: &str,
            mode: &str,
            vectors: &[::nalgebra::Vector3<T>],
            scalars: &[T],
            tensors: &[::nalgebra::Matrix3<T>],
        ) -> Option<::nalgebra::Matrix3<T>> {
            match (equation, mode) {
                #(#tensor_arms)*
                _ => None,
            }
        }
    })
}

/// A kernel's source, formatted.
pub fn pretty(tokens: TokenStream) -> Result<String, KernelError> {
    let file: syn::File = syn::parse2(tokens)
        .map_err(|e| KernelError(format!("internal error: emitted code does not parse: {e}")))?;
    Ok(prettyplease::unparse(&file))
}
