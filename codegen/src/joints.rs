//! The kernels of a jointed model (SPEC section 9): `tau` and `bias` under every mode and the
//! `mass_matrix`, each a function of the emitted `JointState` struct of joint coordinates.
//!
//! The program of a kernel starts with the coordinates: the rotations of the link frames from
//! the joint angles and the common-basis components of every link constant, computed by
//! [`dtilde_symbolic::joints::coordinates`] over the scalar program itself (`Program`), so
//! that the sine and cosine of each angle are taken once and the rotations of the constants fold
//! where they are numbers. The forms are then lowered as any kernel's are, their letters bound
//! to those components, and each entry is its axis · its form.

use crate::emit::{doc_attrs, operand_of, statements, Temporaries};
use crate::kernel::{rust_name, KernelError, Options};
use crate::scalar::{Bound, OpCount, SDag, SId, SOp};
use crate::vector::VDag;
use dtilde_symbolic::joints::coordinates::{self, Arith, Shape};
use dtilde_symbolic::joints::JointForms;
use dtilde_symbolic::poly::{VPoly, Q};
use dtilde_symbolic::symbols::{Letter, ScalarId, TensorId, TensorLetter};
use dtilde_symbolic::Model;
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};
use rustc_hash::FxHashMap;

/// The scalar program as the coordinates' arithmetic.
struct Program<'a> {
    dag: &'a mut SDag,
}

impl Arith for Program<'_> {
    type S = SId;
    fn constant(&mut self, q: Q) -> SId {
        self.dag.op(SOp::Const(q))
    }
    fn add(&mut self, a: SId, b: SId) -> SId {
        self.dag.add(a, b)
    }
    fn sub(&mut self, a: SId, b: SId) -> SId {
        self.dag.sub(a, b)
    }
    fn mul(&mut self, a: SId, b: SId) -> SId {
        self.dag.mul(a, b)
    }
    fn sin(&mut self, a: SId) -> SId {
        self.dag.op(SOp::Sin(a))
    }
    fn cos(&mut self, a: SId) -> SId {
        self.dag.op(SOp::Cos(a))
    }
    fn scalar(&mut self, s: ScalarId) -> SId {
        self.dag.op(SOp::Scalar(s))
    }
    fn vector(&mut self, l: Letter, i: u8) -> SId {
        self.dag.op(SOp::Component(l, i))
    }
    fn tensor(&mut self, t: TensorId, i: u8, j: u8) -> SId {
        self.dag
            .op(SOp::TensorComponent(TensorLetter::new(t, 0), i, j))
    }
    fn rotation(&mut self, index: u32, i: u8, j: u8) -> SId {
        self.dag.op(SOp::Rotation(index, i, j))
    }
}

/// One joint-space kernel: a quantity under a mode.
pub struct JointKernel<'m> {
    /// The model.
    pub model: &'m Model,
    /// `tau`, `bias` or `mass_matrix`.
    pub quantity: &'static str,
    /// The mode (`general` for the mass matrix, the same in every mode).
    pub mode: String,
    /// The function's name.
    pub name: String,
    /// Each output's axis and form: the entries, or the upper triangle row by row.
    pub parts: Vec<(Letter, VPoly)>,
    /// The number of generalised coordinates.
    pub dof: usize,
}

impl<'m> JointKernel<'m> {
    /// The kernels of a mode's forms: `tau` and `bias`, and with `mass_matrix` the mass matrix.
    pub fn of_forms(
        model: &'m Model,
        forms: JointForms,
        mass_matrix: bool,
    ) -> Vec<JointKernel<'m>> {
        let dof = forms.tau.len();
        let mode = forms.mode.clone();
        let mut out = vec![
            JointKernel {
                model,
                quantity: "tau",
                name: format!("tau_{mode}"),
                mode: mode.clone(),
                parts: forms.tau,
                dof,
            },
            JointKernel {
                model,
                quantity: "bias",
                name: format!("bias_{mode}"),
                mode: mode.clone(),
                parts: forms.bias,
                dof,
            },
        ];
        if mass_matrix {
            out.push(JointKernel {
                model,
                quantity: "mass_matrix",
                name: "mass_matrix".into(),
                mode,
                parts: forms.mass_matrix.into_iter().flatten().collect(),
                dof,
            });
        }
        out
    }

    /// The program the kernel is emitted from under `options`: with every pass, the structured
    /// program ([`Self::structured`]) where it has fewer operations than the forms' own.
    pub fn program(&self, options: Options) -> (SDag, Vec<SId>) {
        let forms: Vec<&VPoly> = self.parts.iter().map(|(_, f)| f).collect();
        let mut vdag = VDag::new(options.vector_cse);
        let roots: Vec<_> = forms
            .iter()
            .map(|f| vdag.build(f, options.factor))
            .collect();
        let canonical = self.assemble(options, &forms, &vdag, &roots);
        if options != Options::OPTIMISED {
            return canonical;
        }
        let total = |(p, outs): &(SDag, Vec<SId>)| {
            let c = p.count(outs);
            c.mul + c.add + c.neg + c.trig
        };
        match self.structured() {
            Some((reads, dag, roots)) => {
                let reads: Vec<&VPoly> = reads.iter().collect();
                let s = self.assemble(options, &reads, &dag, &roots);
                if total(&s) < total(&canonical) {
                    s
                } else {
                    canonical
                }
            }
            None => canonical,
        }
    }

    /// `tau` and `bias` lowered by the model's structure ([`crate::structured`]), one root per
    /// entry, with the forms the lowering read (whose letters the coordinates must give); `None`
    /// for the mass matrix, for a mode that cannot be said of the joint letters, and where the
    /// lowering reads a state input the kernel's forms do not. Of the lowerings by each
    /// [`Grouping`](crate::structured::Grouping), with the sums over bodies split by linearity
    /// or taken body by body, the one whose program has the fewest operations (then the most
    /// fused multiply-adds, `emit::fused::cost`), as lowered or
    /// rewritten ([`VDag::rewritings`](crate::vector::VDag::rewritings): its sums collected by
    /// shared operands, its parallel-axis terms as tensors).
    #[allow(clippy::type_complexity)]
    pub fn structured(&self) -> Option<(Vec<VPoly>, VDag, Vec<crate::vector::VId>)> {
        if !matches!(self.quantity, "tau" | "bias") {
            return None;
        }
        let flat = crate::structured::Flat::new(&self.model.symbols);
        let ops = |(reads, dag, roots): &(Vec<VPoly>, VDag, Vec<crate::vector::VId>)| {
            let reads: Vec<&VPoly> = reads.iter().collect();
            let (p, outs) = self.assemble(Options::OPTIMISED, &reads, dag, roots);
            crate::emit::fused::cost(&p, &outs)
        };
        let rules = dtilde_symbolic::recip::factor_rules(&self.model.recips.recips);
        crate::structured::smallest(
            self.model,
            |per_body| {
                crate::structured::Grouping::ALL
                    .into_iter()
                    .filter_map(|g| self.structured_by(g, flat.as_ref(), per_body))
                    .collect()
            },
            |(reads, dag, roots)| {
                dag.rewritings(roots, &rules)
                    .into_iter()
                    .map(|(d, r)| (reads.clone(), d, r))
                    .collect()
            },
            ops,
        )
    }

    /// `tau` or `bias` lowered with one grouping of the derivatives.
    #[allow(clippy::type_complexity)]
    fn structured_by(
        &self,
        grouping: crate::structured::Grouping,
        flat: Option<&crate::structured::Flat>,
        per_body: bool,
    ) -> Option<(Vec<VPoly>, VDag, Vec<crate::vector::VId>)> {
        let joints = self.model.joints().ok()?;
        let mut mode = joints.letter_mode(self.model.mode(&self.mode).ok()?)?;
        if self.quantity == "bias" {
            // τ with every acceleration zero: the entries' acceleration letters are the highest
            // derivatives the forms hold, so zeroing them from their order on is the same.
            for e in &joints.entries {
                let l = e.letter.0;
                let z = mode.zero_from.entry(l.vector()).or_insert(l.order());
                *z = (*z).min(l.order());
            }
        }
        let mut lowering = crate::structured::Lowering::new(self.model, &mode, flat, grouping)?
            .body_by_body(per_body);
        let mut dag = VDag::new(true);
        let mut roots = Vec::with_capacity(joints.entries.len());
        for e in &joints.entries {
            roots.push(match &e.equation {
                Some(eq) => lowering.lower(&mut dag, self.model.equation(eq).ok()?.expr)?,
                None => dag.build(&VPoly::zero(), true),
            });
        }
        if self.quantity == "bias" {
            // The premise of zeroing from the acceleration letters' orders: no part holds a
            // higher derivative of those vectors (a model whose constants move with the joints
            // could); where one does, the forms' own kernel stays.
            let higher = lowering.seen.iter().any(|l| {
                joints.entries.iter().any(|e| {
                    let a = e.letter.0;
                    l.vector() == a.vector() && l.order() > a.order()
                })
            });
            if higher {
                return None;
            }
        }
        let reads = crate::structured::live_reads(&dag, &roots);
        let axes: Vec<Letter> = self.parts.iter().map(|(a, _)| *a).collect();
        let state = |forms: &[&VPoly]| -> std::collections::BTreeSet<String> {
            coordinates::input_names(self.model, joints, forms, &axes)
                .into_iter()
                .map(|(n, _)| n)
                .collect()
        };
        let own: Vec<&VPoly> = self.parts.iter().map(|(_, f)| f).collect();
        if !state(&[&reads]).is_subset(&state(&own)) {
            return None;
        }
        Some((vec![reads], dag, roots))
    }

    /// The coordinates, then `vdag` with its letters bound to them, then each root projected
    /// on its part's axis; with the frames' tensors where that has no more operations of any
    /// kind (`scalar::rigid::both_ways`).
    fn assemble(
        &self,
        options: Options,
        forms: &[&VPoly],
        vdag: &VDag,
        roots: &[crate::vector::VId],
    ) -> (SDag, Vec<SId>) {
        crate::scalar::rigid::both_ways(
            vdag,
            roots,
            options.component_cse,
            |pairs| self.assembled(options, forms, vdag, roots, pairs),
            |(p, outs)| p.count(outs),
        )
    }

    /// [`Self::assemble`], with the pairs of the frames' tensors (none, or all).
    fn assembled(
        &self,
        options: Options,
        forms: &[&VPoly],
        vdag: &VDag,
        roots: &[crate::vector::VId],
        pairs: crate::scalar::rigid::Pairs,
    ) -> (SDag, Vec<SId>) {
        let joints = self
            .model
            .joints()
            .expect("a joint kernel's model is jointed");
        let mut dag = SDag::new(options.component_cse, options.fold);
        dag.rigid = pairs;
        let axes: Vec<Letter> = self.parts.iter().map(|(a, _)| *a).collect();
        let values = coordinates::values(
            &mut Program { dag: &mut dag },
            self.model,
            joints,
            forms,
            &axes,
        );
        dag.bound = Bound {
            vectors: values.vectors.iter().map(|(l, v)| (*l, *v)).collect(),
            tensors: values.tensors.iter().map(|(t, m)| (*t, *m)).collect(),
            scalars: values.scalars.iter().map(|(s, v)| (*s, *v)).collect(),
        };
        let comps = dag.lower(vdag, roots);
        let outs: Vec<SId> = roots
            .iter()
            .zip(&axes)
            .map(|(r, a)| {
                let v = comps[r.0 as usize];
                let a = values.vectors[a];
                let p0 = dag.mul(a[0], v[0]);
                let p1 = dag.mul(a[1], v[1]);
                let p2 = dag.mul(a[2], v[2]);
                let s = dag.add(p0, p1);
                dag.add(s, p2)
            })
            .collect();
        dag.finished(outs)
    }

    /// The operation count under `options`.
    pub fn count(&self, options: Options) -> OpCount {
        let (p, outs) = self.program(options);
        p.count(&outs)
    }

    /// The columns of the value: the mass matrix is `dof` × `dof`, τ and the bias a vector.
    fn columns(&self) -> usize {
        if self.quantity == "mass_matrix" {
            self.dof
        } else {
            1
        }
    }

    /// The function's tokens, over `state`, the model's state struct.
    fn function(&self) -> TokenStream {
        let (p, outs) = self.program(Options::OPTIMISED);
        let count = p.count(&outs);
        let live = p.live(&outs);
        let s = &self.model.symbols;
        let rotations = self
            .model
            .joints()
            .map(|j| j.rotation_names())
            .unwrap_or_default();
        // Each input read: a field of the state.
        let mut args: FxHashMap<SOp, TokenStream> = FxHashMap::default();
        for (i, op) in p.ops.iter().enumerate() {
            if !live[i] {
                continue;
            }
            let field = |name: &str| format_ident!("{}", field_name(name));
            let read = match op {
                SOp::Scalar(sc) => {
                    let f = field(&s.scalars[sc.0 as usize].name);
                    quote!(state.#f)
                }
                SOp::Component(l, c) => {
                    let f = field(&s.letter_name(*l));
                    let c = Ident::new(["x", "y", "z"][*c as usize], Span::call_site());
                    quote!(state.#f.#c)
                }
                SOp::TensorComponent(t, a, b) => {
                    let f = field(&s.tensor(t.tensor()).name);
                    let (a, b) = (*a as usize, *b as usize);
                    quote!(state.#f[(#a, #b)])
                }
                SOp::Rotation(r, a, b) => {
                    let f = field(&rotations[*r as usize]);
                    let (a, b) = (*a as usize, *b as usize);
                    quote!(state.#f[(#a, #b)])
                }
                _ => continue,
            };
            args.insert(op.clone(), read);
        }
        // The body sees one name besides its temporaries: `state`.
        let (lets, names) = statements(&p, &outs, Temporaries::avoiding(["state"]), |id, names| {
            operand_of(&p, id, &args, names)
        });
        let values: Vec<TokenStream> = outs
            .iter()
            .map(|o| operand_of(&p, *o, &args, &names))
            .collect();
        let dof = self.dof;
        let (output, result) = if self.quantity == "mass_matrix" {
            // The upper triangle, mirrored: symmetric by construction.
            let mut entries = vec![quote!(); dof * dof];
            let mut it = values.iter();
            for i in 0..dof {
                for j in i..dof {
                    let v = it
                        .next()
                        .expect("one value per entry of the upper triangle");
                    entries[i * dof + j] = v.clone();
                    entries[j * dof + i] = v.clone();
                }
            }
            (
                quote!(::nalgebra::SMatrix<T, #dof, #dof>),
                quote!(::nalgebra::SMatrix::<T, #dof, #dof>::from_row_slice(&[#(#entries),*])),
            )
        } else {
            (
                quote!(::nalgebra::SVector<T, #dof>),
                quote!(::nalgebra::SVector::<T, #dof>::from([#(#values),*])),
            )
        };
        let name = format_ident!("{}", self.name);
        let what = match self.quantity {
            "tau" => "the generalised forces τ: the base's first, then one per moving joint".to_owned(),
            "bias" => "the bias forces h(q, q̇) = τ at q̈ = 0".to_owned(),
            _ => "the mass matrix M(q), the coefficients of the accelerations in τ: its upper triangle is computed and mirrored, so it is symmetric by construction; the same in every mode".to_owned(),
        };
        let terms: usize = self.parts.iter().map(|(_, f)| f.len()).sum();
        let doc = format!(
            "`{}` [{}]: {what}.\n\nFrom {} terms of the derived forms. Operation count: {} mul, {} add, {} neg, {} sin/cos.",
            self.quantity, self.mode, terms, count.mul, count.add, count.neg, count.trig
        );
        let doc = doc_attrs(&doc);
        quote! {
            #doc
            #[allow(
                clippy::let_and_return,
                unused_parens,
                clippy::excessive_precision,
                clippy::approx_constant
            )]
            #[inline]
            pub fn #name<T: ::nalgebra::SimdRealField + Copy>(state: &JointState<T>) -> #output {
                #(#lets)*
                #result
            }
        }
    }
}

/// The forms a kernel is made of: before the substitution where the mode can be said of the
/// joint letters (so that each angular velocity and its sums are computed once, from q̇ and the
/// axis), else in joint coordinates.
pub fn kernel_forms(model: &Model, mode: &str) -> Result<JointForms, KernelError> {
    let error = |e: dtilde_symbolic::Error| KernelError(e.to_string());
    let forms = match model.joint_letter_forms(mode).map_err(error)? {
        Some(forms) => forms,
        None => model.joint_forms(mode).map_err(error)?,
    };
    with_coordinates(forms)
}

/// The forms, or an error if the model has no coordinates: a state struct of no field, generic
/// over an unused `T`, would not compile.
fn with_coordinates(forms: JointForms) -> Result<JointForms, KernelError> {
    if forms.tau.is_empty() {
        return Err(KernelError(
            "the model has no coordinates (a fixed base and no moving joint): there is no tau, \
             bias or mass matrix to write a kernel of"
                .to_owned(),
        ));
    }
    Ok(forms)
}

/// A state field's name: the input's, lowercased as Rust wants.
fn field_name(input: &str) -> String {
    rust_name(input).unwrap_or_else(|_| input.to_lowercase())
}

/// The kernels of a jointed model: its state struct, `tau_MODE` and `bias_MODE` for every mode,
/// and `mass_matrix`.
pub fn joint_kernels(model: &Model) -> Result<TokenStream, KernelError> {
    joint_kernels_of(model, kernel_forms_by_mode(model)?, |_| true)
}

/// [`kernel_forms`] of every mode, in the model's order, each equation expanded once for all.
fn kernel_forms_by_mode(model: &Model) -> Result<Vec<JointForms>, KernelError> {
    model
        .joint_forms_by_mode()
        .map_err(|e| KernelError(e.to_string()))?
        .into_iter()
        .map(with_coordinates)
        .collect()
}

/// The state struct and the one kernel of `quantity` under `mode` (`dtilde emit tau`), and its
/// operation count under `options` (the kernel itself is always the optimised one; with
/// [`Options::NAIVE`], the count is that of the naive term-by-term form).
pub fn joint_kernel(
    model: &Model,
    quantity: &str,
    mode: &str,
    options: Options,
) -> Result<(TokenStream, OpCount), KernelError> {
    model.mode(mode).map_err(|e| KernelError(e.to_string()))?;
    let every = kernel_forms_by_mode(model)?;
    let (name, count) = kernel_count(model, quantity, mode, options, &every)?;
    Ok((joint_kernels_of(model, every, |k| k.name == name)?, count))
}

/// The operation count of the one kernel of `quantity` under `mode`, as [`joint_kernel`] gives
/// it, without writing the kernels (`dtilde emit tau --counts`).
pub fn joint_kernel_count(
    model: &Model,
    quantity: &str,
    mode: &str,
    options: Options,
) -> Result<OpCount, KernelError> {
    model.mode(mode).map_err(|e| KernelError(e.to_string()))?;
    let forms = kernel_forms(model, counted_mode(model, quantity, mode))?;
    Ok(kernel_count(model, quantity, mode, options, &[forms])?.1)
}

/// The mode whose forms the kernel of `quantity` under `mode` is written from: `mode`'s, and for
/// the mass matrix, the same in every mode, the first mode's, as [`joint_kernels`] writes it.
fn counted_mode<'a>(model: &'a Model, quantity: &str, mode: &'a str) -> &'a str {
    match model.modes.first() {
        Some(first) if quantity == "mass_matrix" => &first.name,
        _ => mode,
    }
}

/// The kernel's name and its count under `options`, from the forms among `every` that it is
/// written from ([`counted_mode`]).
fn kernel_count(
    model: &Model,
    quantity: &str,
    mode: &str,
    options: Options,
    every: &[JointForms],
) -> Result<(String, OpCount), KernelError> {
    model.mode(mode).map_err(|e| KernelError(e.to_string()))?;
    let name = if quantity == "mass_matrix" {
        "mass_matrix".to_owned()
    } else {
        format!("{quantity}_{mode}")
    };
    let counted = counted_mode(model, quantity, mode);
    let forms = every
        .iter()
        .find(|f| f.mode == counted)
        .cloned()
        .ok_or_else(|| KernelError(format!("unknown mode `{counted}`")))?;
    let count = JointKernel::of_forms(model, forms, true)
        .into_iter()
        .find(|k| k.name == name)
        .map(|k| k.count(options))
        .ok_or_else(|| KernelError(format!("no joint-space quantity `{quantity}`")))?;
    Ok((name, count))
}

/// The kernels of `every` mode's forms (in the model's order, the first giving the mass matrix)
/// that `keep` keeps, with the state struct of every input any of them reads.
fn joint_kernels_of(
    model: &Model,
    every: Vec<JointForms>,
    keep: impl Fn(&JointKernel<'_>) -> bool,
) -> Result<TokenStream, KernelError> {
    let joints = model.joints().map_err(|e| KernelError(e.to_string()))?;
    let mut kernels = Vec::new();
    for (i, forms) in every.into_iter().enumerate() {
        kernels.extend(JointKernel::of_forms(model, forms, i == 0));
    }
    // Every input any kernel reads, in the order of the first kernel that reads it.
    let mut inputs: Vec<(String, Shape)> = Vec::new();
    for k in &kernels {
        let forms: Vec<&VPoly> = k.parts.iter().map(|(_, f)| f).collect();
        let axes: Vec<Letter> = k.parts.iter().map(|(a, _)| *a).collect();
        for input in coordinates::input_names(model, joints, &forms, &axes) {
            if !inputs.iter().any(|(n, _)| *n == input.0) {
                inputs.push(input);
            }
        }
    }
    // Coordinates first, in the order of tau: q, then qd, then qdd of each.
    let labels: Vec<String> = joints.entries.iter().map(|e| e.label.clone()).collect();
    let rank = |name: &str| {
        for (k, prefix) in ["q_", "qd_", "qdd_"].iter().enumerate() {
            if let Some(j) = name.strip_prefix(prefix) {
                if let Some(i) = labels.iter().position(|l| l == j) {
                    return (0, i, k);
                }
            }
        }
        (1, 0, 0)
    };
    inputs.sort_by_key(|(n, _)| rank(n));
    let dof = joints.entries.len();
    let mut names = crate::names::Names::jointed();
    for k in kernels.iter().filter(|k| keep(k)) {
        names.take_joint_kernel(k)?;
    }
    let functions: Vec<TokenStream> = kernels
        .iter()
        .filter(|k| keep(k))
        .map(|k| {
            let batch = crate::batch::joint_batch(&format_ident!("{}", k.name), dof, k.columns());
            let function = k.function();
            quote!(#function #batch)
        })
        .collect();
    let lanes = crate::batch::joint_state_lanes(
        &inputs
            .iter()
            .map(|(name, shape)| (format_ident!("{}", field_name(name)), *shape))
            .collect::<Vec<_>>(),
    );
    let trig = crate::emit::trig::helper();
    let support = crate::batch::support(quote!(#lanes #trig));
    let fields: Vec<TokenStream> = inputs
        .iter()
        .map(|(name, shape)| {
            let f = format_ident!("{}", field_name(name));
            let doc = doc_attrs(&input_doc(model, name));
            let ty = match shape {
                Shape::Scalar => quote!(T),
                Shape::Vector => quote!(::nalgebra::Vector3<T>),
                Shape::Matrix => quote!(::nalgebra::Matrix3<T>),
            };
            quote!(#doc pub #f: #ty,)
        })
        .collect();
    let scalar_only = inputs.iter().all(|(_, s)| *s == Shape::Scalar);
    // q, qd, qdd by coordinate, when every input is a coordinate: the slices a controller holds.
    let from = if scalar_only && inputs.iter().all(|(n, _)| rank(n).0 == 0) {
        let sets: Vec<TokenStream> = inputs
            .iter()
            .map(|(name, _)| {
                let (_, i, k) = rank(name);
                let f = format_ident!("{}", field_name(name));
                let slice = format_ident!("{}", ["q", "qd", "qdd"][k]);
                quote!(#f: #slice[#i],)
            })
            .collect();
        quote! {
            impl<T: Copy> JointState<T> {
                /// The state from the positions, rates and accelerations of the coordinates, in the
                /// order of [`COORDINATES`].
                pub fn from_coordinates(q: &[T; DOF], qd: &[T; DOF], qdd: &[T; DOF]) -> Self {
                    let _ = (q, qd, qdd);
                    JointState { #(#sets)* }
                }
            }
        }
    } else {
        quote!()
    };
    let lane_fields = inputs.iter().map(|(name, shape)| {
        let f = format_ident!("{}", field_name(name));
        let value = crate::batch::lane_field(&f, *shape);
        quote!(#f: #value,)
    });
    let lanes_module = crate::batch::lanes_module();
    let in_lanes = quote! {
        impl<L> JointState<L>
        where
            L: ::nalgebra::SimdValue + ::nalgebra::Scalar + Copy,
            <L as ::nalgebra::SimdValue>::Element: ::nalgebra::Scalar + Copy,
        {
            /// `L::LANES` states in the lanes of `L`, state `i` in lane `i` of every field: the
            /// state on which a kernel evaluates them all in one call, as its `_batch` does chunk
            /// by chunk. A caller that evaluates the same states many times keeps them so; lane
            /// `i` of a kernel's value is the kernel on `states[i]`, bit for bit (nalgebra's
            /// `SimdValue::extract` reads it). `None` unless `states` holds `L::LANES` states.
            #[inline]
            pub fn from_lanes(
                states: &[JointState<<L as ::nalgebra::SimdValue>::Element>],
            ) -> Option<Self> {
                if states.len() != L::LANES {
                    return None;
                }
                Some(#lanes_module::pack_joint_state::<L>(states))
            }

            /// The state in lane `i`: what [`Self::from_lanes`] put there; `None` past
            /// `L::LANES`.
            #[inline]
            pub fn lane(&self, i: usize) -> Option<JointState<<L as ::nalgebra::SimdValue>::Element>> {
                if i >= L::LANES {
                    return None;
                }
                Some(JointState { #(#lane_fields)* })
            }
        }
    };
    let labels = labels.iter();
    Ok(quote! {
        /// The number of generalised coordinates: the base's, then one per moving joint.
        pub const DOF: usize = #dof;
        /// The generalised coordinates, in the order of `tau` and of the mass matrix's rows.
        pub const COORDINATES: [&str; #dof] = [#(#labels),*];
        /// The state the kernels read: one field per input, named as `dtilde inputs` names it.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct JointState<T> {
            #(#fields)*
        }
        #from
        #in_lanes
        #support
        #(#functions)*
    })
}

fn input_doc(model: &Model, name: &str) -> String {
    if name == "base_R" {
        return "The floating base's orientation: the rotation from its frame to the common basis."
            .into();
    }
    if let Some(joint) = name.strip_prefix("R_") {
        return format!(
            "The orientation of spherical joint {joint}'s child relative to its parent (after the origin's rpy), as a rotation."
        );
    }
    let s = &model.symbols;
    let or_name = |doc: Vec<String>| {
        if doc.is_empty() {
            format!("`{name}`.")
        } else {
            doc.join(" ")
        }
    };
    if let Some(sc) = s.scalar_by_name(name) {
        return or_name(s.scalars[sc.0 as usize].doc.clone());
    }
    if let Some(Ok(l)) = s.letter_by_name(name) {
        let v = s.vector(l.vector());
        let doc = or_name(v.doc.clone());
        if v.motion == dtilde_symbolic::syntax::Motion::Fixed {
            let frame = &s.frame(v.home).name;
            return format!("{doc} Components in frame {frame}'s basis.");
        }
        return if l.order() == 0 {
            format!("{doc} Components in the common basis.")
        } else {
            format!("A local derivative of: {doc} Components in the common basis.")
        };
    }
    if let Some(t) = s.tensor_by_name(name) {
        let frame = &s.frame(s.tensor(t).home).name;
        return format!(
            "{} Components in frame {frame}'s basis.",
            or_name(s.tensor(t).doc.clone())
        );
    }
    format!("`{name}`.")
}

#[cfg(test)]
mod tests {
    use super::{kernel_forms, JointKernel};
    use crate::Options;
    use dtilde_symbolic::poly::Limits;
    use dtilde_symbolic::urdf::{model_text, Base};
    use dtilde_symbolic::Model;

    /// Every mode's forms from one expansion of each equation are each mode's own forms: by the
    /// joint letters where the mode can be said of them, in joint coordinates where it cannot (a
    /// planar base's x rate zeroed without its y).
    #[test]
    fn the_forms_of_every_mode_at_once_are_each_modes_own() {
        let urdf = include_str!("../../tests/fixtures/urdf/arm7.urdf");
        let text = format!(
            "{}\nmode partial {{ small qd_joint2 degree 2; }}\nmode sideways {{ zero qd_base_x; }}\n",
            model_text(urdf, Base::Planar).unwrap()
        );
        let model = Model::parse(&text).unwrap();
        let every = model.joint_forms_by_mode().unwrap();
        assert_eq!(every.len(), model.modes.len());
        let mut in_coordinates = Vec::new();
        for (forms, mode) in every.iter().zip(&model.modes) {
            if model.joint_letter_forms(&mode.name).unwrap().is_none() {
                in_coordinates.push(mode.name.as_str());
            }
            let alone = kernel_forms(&model, &mode.name).unwrap();
            assert_eq!(forms.mode, mode.name);
            assert!(forms.tau == alone.tau, "{}: tau", mode.name);
            assert!(forms.bias == alone.bias, "{}: bias", mode.name);
            assert!(forms.mass_matrix == alone.mass_matrix, "{}: M", mode.name);
        }
        assert_eq!(in_coordinates, ["sideways"]);

        // `emit --counts` (which builds no kernel) counts what `emit` counts: the mass matrix,
        // the same in every mode, from the first mode's forms. (On this arm the letters' and
        // sideways' coordinates give the mass matrix as many operations, so these equalities
        // would hold with sideways' forms too: they check the two paths agree, not the choice.)
        for quantity in ["mass_matrix", "tau"] {
            let counted =
                super::joint_kernel_count(&model, quantity, "sideways", Options::OPTIMISED)
                    .unwrap();
            let (_, written) =
                super::joint_kernel(&model, quantity, "sideways", Options::OPTIMISED).unwrap();
            assert_eq!(counted, written, "{quantity}");
        }
        let general =
            super::joint_kernel_count(&model, "mass_matrix", "general", Options::OPTIMISED);
        assert_eq!(
            super::joint_kernel_count(&model, "mass_matrix", "sideways", Options::OPTIMISED),
            general
        );
    }

    /// The structured `tau` and `bias` of the 7-joint arm on every base, expanded back from their
    /// DAGs, are their joint-letter forms exactly, entry by entry; and `tau_general` is emitted
    /// from its structured program, with fewer operations. The arm's flange is on a fixed joint:
    /// a frame with no angular velocity of its own inside the flattened tree, whose new letter
    /// has link7's value.
    #[test]
    fn structured_joint_kernels_expand_back_to_their_forms() {
        let urdf = include_str!("../../tests/fixtures/urdf/arm7.urdf");
        let lim = Limits::default();
        for base in [Base::Fixed, Base::Planar, Base::Floating] {
            // A mode in which one joint's rate is small: the links below it have angular
            // velocities of two degrees, so their bodies are expanded in the model's own tree
            // beside the flattened tree's expansions of the bodies above.
            let text = format!(
                "{}\nmode partial {{ small qd_joint2 degree 2; }}\n",
                model_text(urdf, base).unwrap()
            );
            let model = Model::parse(&text).unwrap();
            for mode in &model.modes {
                let forms = kernel_forms(&model, &mode.name).unwrap();
                for k in JointKernel::of_forms(&model, forms, true) {
                    let Some((reads, dag, roots)) = k.structured() else {
                        assert_eq!(k.quantity, "mass_matrix", "{base:?} {}", k.name);
                        continue;
                    };
                    for ((_, form), root) in k.parts.iter().zip(&roots) {
                        // Component by component where the rewritings write a four-letter word
                        // another way (the parallel-axis terms, Jacobi's identity).
                        let back = dag.expand(*root, &lim).unwrap();
                        assert!(
                            &back == form
                                || dtilde_symbolic::equiv::equivalent(&back, form, &lim.fresh())
                                    .unwrap(),
                            "{}",
                            k.name
                        );
                    }
                    // What the lowering reads names every tensor it applies to a node, so the
                    // coordinates rotate each one.
                    let read = reads[0].tensor_letters();
                    for node in &dag.nodes {
                        let applied = match node {
                            crate::vector::VNode::Apply(t, _) => vec![*t],
                            crate::vector::VNode::ApplySum(ts, _) => {
                                ts.atoms.iter().map(|(_, t)| *t).collect()
                            }
                            _ => Vec::new(),
                        };
                        for t in &applied {
                            assert!(read.contains(t), "{base:?} {} {t:?}", k.name);
                        }
                    }
                    if k.name == "tau_general" {
                        let canonical = {
                            let mut v = crate::vector::VDag::new(true);
                            let forms: Vec<_> = k.parts.iter().map(|(_, f)| f).collect();
                            let r: Vec<_> = forms.iter().map(|f| v.build(f, true)).collect();
                            let (p, o) = k.assemble(Options::OPTIMISED, &forms, &v, &r);
                            p.count(&o)
                        };
                        let emitted = k.count(Options::OPTIMISED);
                        assert!(
                            emitted.mul < canonical.mul,
                            "{base:?}: {emitted:?} {canonical:?}"
                        );
                    }
                }
            }
        }
    }

    /// Every angle's sine and cosine come from one call of the kernels' `sin_cos`, in every
    /// kernel: arm7 on a planar base has eight angles (the yaw and seven joints), and `tau`
    /// reads both functions of each.
    #[test]
    fn each_angle_takes_one_call_for_its_sine_and_cosine() {
        let urdf = include_str!("../../tests/fixtures/urdf/arm7.urdf");
        let model = Model::parse(&model_text(urdf, Base::Planar).unwrap()).unwrap();
        for (quantity, mode) in [
            ("tau", "general"),
            ("bias", "fixed"),
            ("mass_matrix", "general"),
        ] {
            let (tokens, _) =
                super::joint_kernel(&model, quantity, mode, Options::OPTIMISED).unwrap();
            let text = tokens.to_string();
            let kernel = &text[text.find("JointState < T >) ->").expect("the kernel")..];
            let calls: Vec<&str> = kernel
                .match_indices("__dtilde_lanes :: sin_cos (")
                .map(|(at, _)| kernel[at..].split(')').next().unwrap_or_default())
                .collect();
            let mut angles = calls.clone();
            angles.sort_unstable();
            angles.dedup();
            assert_eq!(
                angles.len(),
                calls.len(),
                "{quantity}: an angle called twice: {calls:?}"
            );
            assert!(
                !kernel.contains("sin_cos (state . q_base_yaw) . 0"),
                "{quantity}"
            );
            assert!(
                calls.len() <= 8 && !calls.is_empty(),
                "{quantity}: {calls:?}"
            );
        }
    }
}
