//! A kernel: one equation under one mode, its inputs, and its programs at every optimisation stage.

use crate::scalar::{program, OpCount, SDag, SId};
use crate::vector::{VDag, VId};
use dtilde_symbolic::poly::VPoly;
use dtilde_symbolic::symbols::{Letter, ScalarId, TensorLetter, VectorId};
use dtilde_symbolic::{Model, Renderer};
use std::cell::OnceCell;

/// Which optimisation passes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Factor common operands out of the terms (and collect angular-velocity sums).
    pub factor: bool,
    /// Compute each repeated vector subexpression once.
    pub vector_cse: bool,
    /// Compute each repeated scalar operation once.
    pub component_cse: bool,
    /// Fold ones, signs and small constant coefficients.
    pub fold: bool,
}

impl Options {
    /// The naive term-by-term form.
    pub const NAIVE: Options = Options {
        factor: false,
        vector_cse: false,
        component_cse: false,
        fold: false,
    };
    /// Every pass.
    pub const OPTIMISED: Options = Options {
        factor: true,
        vector_cse: true,
        component_cse: true,
        fold: true,
    };
}

/// The passes in order, each stage including the ones before it.
pub const STAGES: [(&str, Options); 5] = [
    ("naive (term by term)", Options::NAIVE),
    (
        "+ factoring and angular-velocity sums",
        Options {
            factor: true,
            ..Options::NAIVE
        },
    ),
    (
        "+ vector-level CSE",
        Options {
            factor: true,
            vector_cse: true,
            ..Options::NAIVE
        },
    ),
    (
        "+ component-level CSE",
        Options {
            factor: true,
            vector_cse: true,
            component_cse: true,
            fold: false,
        },
    ),
    ("+ folding of ones, signs and constants", Options::OPTIMISED),
];

/// One input of a kernel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Input {
    /// Its name in the paper's notation (`d1d1_p_O1M`).
    pub name: String,
    /// Its Rust argument name (`d1d1_p_o1m`).
    pub rust: String,
    /// A vector input's letter, or a scalar input's symbol.
    pub kind: InputKind,
}

/// Whether an input is a vector or a scalar.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InputKind {
    /// A `Vector3<T>` argument.
    Vector(Letter),
    /// A `T` argument.
    Scalar(ScalarId),
    /// A `Matrix3<T>` argument (symmetric).
    Tensor(TensorLetter),
}

/// One equation under one mode, ready to emit.
pub struct Kernel<'m> {
    /// The model it comes from.
    pub model: &'m Model,
    /// The equation's name.
    pub equation: String,
    /// The mode's name.
    pub mode: String,
    /// The function's name (`eq7_limited`).
    pub name: String,
    /// What the mode keeps. Read, not changed, once the kernel is made: its program is built
    /// from it once, and the choice of the structured program made against that.
    pub kept: VPoly,
    /// What the mode's truncation neglects (empty without truncation).
    pub neglected: VPoly,
    /// The inputs of `kept`, in structural order.
    pub inputs: Vec<Input>,
    /// The inputs of `kept` and `neglected` together (for the companion).
    pub companion_inputs: Vec<Input>,
    /// For a tensor-valued equation, the probe u of its forms X u: the kernel returns the
    /// `Matrix3` whose columns are X eⱼ.
    pub probe: Option<VectorId>,
    /// The equation lowered by the model's structure ([`crate::structured`]), where the mode
    /// allows it and the lowering reads only the kernel's inputs.
    pub structured: Option<(VDag, VId)>,
    /// Whether the kernel is emitted from `structured`: its program has fewer operations than
    /// the canonical form's (decided once, when the kernel is made).
    emits_structured: bool,
    /// The canonical form's program with every pass, built once: the choice above, the counts
    /// and the emission all read it.
    canonical: OnceCell<Program>,
    /// The structured lowering's program with every pass, built once.
    structured_program: OnceCell<Option<Program>>,
}

/// A scalar program and the components of its outputs.
type Program = (SDag, Vec<[SId; 3]>);

/// A kernel that cannot be emitted, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KernelError(pub String);

impl std::fmt::Display for KernelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for KernelError {}

/// A valid Rust identifier from a name in the paper's notation: lower case.
pub fn rust_name(name: &str) -> Result<String, KernelError> {
    let lower = name.to_lowercase();
    match syn::parse_str::<syn::Ident>(&lower) {
        Ok(_) => Ok(lower),
        Err(_) => Err(KernelError(format!(
            "`{name}` does not make a Rust identifier (`{lower}`): rename it"
        ))),
    }
}

/// The kernel's name, `EQUATION_MODE` lowercased (`eq7_limited`), checked to be a Rust
/// identifier as a whole: either part alone may be a keyword (mode `type` makes `e_type`, whose
/// state struct is `ETypeState`), which does not make the kernel's name one.
fn kernel_name(equation: &str, mode: &str) -> Result<String, KernelError> {
    let name = format!("{}_{}", equation.to_lowercase(), mode.to_lowercase());
    match syn::parse_str::<syn::Ident>(&name) {
        Ok(_) => Ok(name),
        Err(_) => Err(KernelError(format!(
            "the kernel of `{equation}` in mode `{mode}` would be `{name}`, which is not a Rust \
             identifier: rename the equation or the mode"
        ))),
    }
}

fn inputs_of(model: &Model, forms: &[&VPoly]) -> Result<Vec<Input>, KernelError> {
    let mut letters = std::collections::BTreeSet::new();
    let mut tensors = std::collections::BTreeSet::new();
    let mut scalars = std::collections::BTreeSet::new();
    for f in forms {
        letters.extend(model.input_letters(f));
        tensors.extend(f.tensor_letters());
        scalars.extend(model.input_scalars(f));
    }
    let mut out = Vec::new();
    for l in letters {
        let name = model.symbols.letter_name(l);
        out.push(Input {
            rust: rust_name(&name)?,
            name,
            kind: InputKind::Vector(l),
        });
    }
    for t in tensors {
        let name = model.symbols.tensor_letter_name(t);
        out.push(Input {
            rust: rust_name(&name)?,
            name,
            kind: InputKind::Tensor(t),
        });
    }
    for s in scalars {
        let name = model.symbols.scalars[s.0 as usize].name.clone();
        out.push(Input {
            rust: rust_name(&name)?,
            name,
            kind: InputKind::Scalar(s),
        });
    }
    if let Some(i) = out.iter().find(|i| i.rust == "mul_add") {
        return Err(KernelError(format!(
            "the input `{}` takes the name of the kernel's fused multiply-add, `mul_add`: rename it",
            i.name
        )));
    }
    let mut seen = std::collections::BTreeMap::new();
    for i in &out {
        if let Some(other) = seen.insert(i.rust.clone(), i.name.clone()) {
            return Err(KernelError(format!(
                "inputs `{other}` and `{}` are both `{}` in Rust: rename one",
                i.name, i.rust
            )));
        }
    }
    Ok(out)
}

/// What a mode without a doc comment assumes, from its rules as the model language writes them
/// (`zero w1, d1_p_O1M; small Omega, w1 degree 2`), or `no assumption`.
fn assumptions(model: &Model, mode: &dtilde_symbolic::Mode) -> String {
    let symbols = &model.symbols;
    let scalar = |s: &ScalarId| symbols.scalars[s.0 as usize].name.clone();
    let mut rules = Vec::new();
    // A vector is zero from the order of its first vanishing derivative: that atom is zero.
    let zero: Vec<String> = mode
        .zero_from
        .iter()
        .map(|(&v, &from)| symbols.letter_name(symbols.letter(v, from)))
        .chain(mode.zero_scalars.iter().map(scalar))
        .collect();
    if !zero.is_empty() {
        rules.push(format!("zero {}", zero.join(", ")));
    }
    for t in &mode.truncations {
        let small: Vec<String> = t
            .letters
            .iter()
            .map(|&l| symbols.letter_name(l))
            .chain(t.scalars.iter().map(scalar))
            .collect();
        rules.push(format!("small {} degree {}", small.join(", "), t.degree));
    }
    if rules.is_empty() {
        "no assumption".into()
    } else {
        format!("`{}`", rules.join("; "))
    }
}

impl<'m> Kernel<'m> {
    /// The kernel of `equation` under `mode`.
    pub fn new(model: &'m Model, equation: &str, mode: &str) -> Result<Self, KernelError> {
        let d = model
            .derive(equation, mode)
            .map_err(|e| KernelError(e.to_string()))?;
        Self::from_derivation(model, d)
    }

    /// The kernel of a derivation of `model` (as [`Model::derive_modes`] gives them, one
    /// expansion for every mode).
    pub fn from_derivation(
        model: &'m Model,
        d: dtilde_symbolic::Derivation,
    ) -> Result<Self, KernelError> {
        let (equation, mode) = (d.equation.as_str(), d.mode.as_str());
        let name = kernel_name(equation, mode)?;
        let tensor = model
            .equation(equation)
            .is_ok_and(|e| e.shape == dtilde_symbolic::model::Shape::Tensor);
        let probe = if tensor { model.symbols.probe } else { None };
        let inputs = inputs_of(model, &[&d.applied.kept])?;
        let companion_inputs = inputs_of(model, &[&d.applied.kept, &d.applied.neglected])?;
        let structured = if tensor || model.joints.is_some() {
            None
        } else {
            structured(model, equation, mode, &inputs)
        };
        let mut k = Kernel {
            model,
            equation: d.equation,
            mode: d.mode,
            name,
            kept: d.applied.kept,
            neglected: d.applied.neglected,
            inputs,
            companion_inputs,
            probe,
            structured,
            emits_structured: false,
            canonical: OnceCell::new(),
            structured_program: OnceCell::new(),
        };
        k.emits_structured = k
            .structured_built()
            .is_some_and(|s| total(s) < total(k.canonical()));
        Ok(k)
    }

    /// Whether the kernel returns a tensor (`Matrix3<T>`) rather than a vector.
    pub fn is_tensor(&self) -> bool {
        self.probe.is_some()
    }

    /// The Rust type of the kernel's value over `T`.
    pub fn output_type(&self) -> proc_macro2::TokenStream {
        if self.is_tensor() {
            quote::quote!(::nalgebra::Matrix3<T>)
        } else {
            quote::quote!(::nalgebra::Vector3<T>)
        }
    }

    /// Whether the mode truncates, so that a companion returning the neglected part exists.
    pub fn has_companion(&self) -> bool {
        self.model
            .mode(&self.mode)
            .is_ok_and(|m| !m.truncations.is_empty())
    }

    /// The scalar program of the given forms under `options`, and their components.
    pub fn program(&self, forms: &[&VPoly], options: Options) -> (SDag, Vec<[SId; 3]>) {
        let mut dag = VDag::new(options.vector_cse);
        let roots: Vec<_> = forms.iter().map(|f| dag.build(f, options.factor)).collect();
        program(
            &dag,
            &roots,
            options.component_cse,
            options.fold,
            recip_masses(self.model),
            self.probe,
        )
    }

    /// The operation count of the canonical form's program under `options`.
    pub fn count(&self, options: Options) -> OpCount {
        if options == Options::OPTIMISED {
            let (p, outs) = self.canonical();
            return p.count(&outs.concat());
        }
        let (p, outs) = self.program(&[&self.kept], options);
        p.count(&outs.concat())
    }

    /// The canonical form's program with every pass.
    fn canonical(&self) -> &Program {
        self.canonical
            .get_or_init(|| self.program(&[&self.kept], Options::OPTIMISED))
    }

    /// The structured lowering's program with every pass, where there is one.
    fn structured_built(&self) -> Option<&Program> {
        self.structured_program
            .get_or_init(|| {
                let (dag, root) = self.structured.as_ref()?;
                Some(program(
                    dag,
                    &[*root],
                    true,
                    true,
                    recip_masses(self.model),
                    self.probe,
                ))
            })
            .as_ref()
    }

    /// The program of the structured lowering, with every pass.
    pub fn structured_program(&self) -> Option<(SDag, Vec<[SId; 3]>)> {
        self.structured_built().cloned()
    }

    /// The program the kernel is emitted from with every pass: the structured program where it
    /// has fewer operations than the canonical form's.
    fn emitted(&self) -> &Program {
        match self.structured_built() {
            Some(s) if self.emits_structured => s,
            _ => self.canonical(),
        }
    }

    /// The program the kernel is emitted from under `options`: with every pass, the structured
    /// program where it has fewer operations than the canonical form's.
    pub fn program_of(&self, options: Options) -> (SDag, Vec<[SId; 3]>) {
        if options == Options::OPTIMISED {
            return self.emitted().clone();
        }
        self.program(&[&self.kept], options)
    }

    /// Whether the kernel is emitted from its structured program.
    pub fn is_structured(&self) -> bool {
        self.emits_structured
    }

    /// The operation count of the emitted kernel.
    pub fn emitted_count(&self) -> OpCount {
        let (p, outs) = self.emitted();
        p.count(&outs.concat())
    }

    /// The operation count after each pass, in order.
    pub fn stage_counts(&self) -> Vec<(&'static str, OpCount)> {
        STAGES.iter().map(|(n, o)| (*n, self.count(*o))).collect()
    }

    /// The rustdoc of the kernel: its expanded form in Unicode and LaTeX, and its op counts.
    pub fn doc(&self) -> String {
        let eq = self.model.equation(&self.equation).ok();
        let title = eq.and_then(|e| e.doc.first()).cloned().unwrap_or_default();
        let mode_doc = self
            .model
            .mode(&self.mode)
            .ok()
            .map(|m| {
                m.doc
                    .first()
                    .cloned()
                    .unwrap_or_else(|| assumptions(self.model, m))
            })
            .unwrap_or_else(|| "no assumption".into());
        let uni = Renderer::new(self.model, dtilde_symbolic::Format::Unicode);
        let tex = Renderer::new(self.model, dtilde_symbolic::Format::Latex);
        let mut s = format!(
            "`{}` under mode `{}`: {title}\n\n",
            self.equation, self.mode
        );
        s.push_str(&format!("Mode `{}`: {mode_doc}\n\n", self.mode));
        if self.is_tensor() {
            s.push_str(
                "A tensor X, in the common basis: the forms below show X u for any vector u, and \
                 the kernel returns the matrix whose columns are X e₁, X e₂, X e₃.\n\n",
            );
        }
        s.push_str("# Expanded form\n\n```text\n");
        s.push_str(&uni.display(&self.kept));
        s.push_str(&format!(
            "\n```\n\n{} canonical terms:\n\n```text\n",
            self.kept.len()
        ));
        for line in uni.canonical_lines(&self.kept) {
            s.push_str(&format!("{line}\n"));
        }
        s.push_str("```\n\nLaTeX:\n\n```text\n");
        s.push_str(&tex.display(&self.kept));
        s.push_str("\n```\n\n# Operation count\n\n| pass | mul | add | neg |\n|---|---|---|---|\n");
        for (name, c) in self.stage_counts() {
            s.push_str(&format!("| {name} | {} | {} | {} |\n", c.mul, c.add, c.neg));
        }
        if self.is_structured() {
            let c = self.emitted_count();
            s.push_str(&format!(
                "| by the model's structure (emitted) | {} | {} | {} |\n",
                c.mul, c.add, c.neg
            ));
        }
        s.push_str("\n# Inputs\n\n");
        for i in &self.inputs {
            s.push_str(&format!("- `{}`: `{}`\n", i.rust, i.name));
        }
        s
    }
}

/// The operation count of an expression as written (its named parts, such as ω1 = Ω + w1,
/// computed once), under the same lowering as the kernels: how a hand-derived form is costed.
pub fn written_count(model: &Model, expr: dtilde_symbolic::ExprId) -> Result<OpCount, KernelError> {
    let mut dag = VDag::new(true);
    let root = crate::vector::from_arena(&mut dag, &model.arena, expr)?;
    let (p, outs) = program(&dag, &[root], true, true, recip_masses(model), None);
    Ok(p.count(&outs.concat()))
}

/// The number of operations of a program.
fn total((p, outs): &Program) -> usize {
    let c = p.count(&outs.concat());
    c.mul + c.add + c.neg
}

/// `equation` under `mode` lowered by its structure, if the mode allows it and every letter and
/// scalar the lowering reads is an input of the canonical kernel: of the lowerings by each
/// [`Grouping`](crate::structured::Grouping), with the sums over bodies split by linearity or
/// taken body by body, the one whose program has the fewest operations (then the most fused
/// multiply-adds, `emit::fused::cost`), as lowered or rewritten
/// ([`VDag::rewritings`]: its sums collected by shared operands, its parallel-axis terms as
/// tensors).
fn structured(model: &Model, equation: &str, mode: &str, inputs: &[Input]) -> Option<(VDag, VId)> {
    use crate::structured::{Flat, Grouping, Lowering};
    let eq = model.equation(equation).ok()?;
    let mode = model.mode(mode).ok()?;
    let flat = Flat::new(&model.symbols);
    let kinds: rustc_hash::FxHashSet<InputKind> = inputs.iter().map(|i| i.kind).collect();
    let ops = |(dag, root): &(VDag, VId)| {
        let (p, outs) = program(dag, &[*root], true, true, recip_masses(model), None);
        crate::emit::fused::cost(&p, &outs.concat())
    };
    let rules = dtilde_symbolic::recip::factor_rules(&model.recips.recips);
    crate::structured::smallest(
        model,
        |per_body| {
            Grouping::ALL
                .into_iter()
                .filter_map(|grouping| {
                    let mut lowering =
                        Lowering::new(model, mode, flat.as_ref(), grouping)?.body_by_body(per_body);
                    let mut dag = VDag::new(true);
                    let root = lowering.lower(&mut dag, eq.expr)?;
                    let reads = crate::structured::live_reads(&dag, &[root]);
                    let read = inputs_of(model, &[&reads]).ok()?;
                    let covered = read.iter().all(|i| kinds.contains(&i.kind));
                    covered.then_some((dag, root))
                })
                .collect()
        },
        |(dag, root)| {
            dag.rewritings(&[*root], &rules)
                .into_iter()
                .map(|(d, roots)| (d, roots[0]))
                .collect()
        },
        ops,
    )
}

/// The masses each reciprocal of a model sums, by index.
fn recip_masses(model: &Model) -> Vec<Vec<dtilde_symbolic::symbols::ScalarId>> {
    model
        .recips
        .recips
        .iter()
        .map(|r| r.masses.clone())
        .collect()
}
