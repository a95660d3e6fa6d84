//! A model: the frames, symbols, composites, modes and equations of one mechanism, lowered from
//! the syntax tree with every semantic check (names, frames, kinds, orders) done once, here.

use crate::arena::{Arena, Expander, ExprId, Kind};
use crate::bodies::Body;
use crate::error::{DeriveError, ModelError};
use crate::mode::{Applied, Mode, Truncation};
use crate::poly::{Limits, VPoly, Q};
use crate::recip;
use crate::symbols::{
    Frame, FrameId, Letter, ScalarId, ScalarSym, Symbols, TensorSym, VectorId, VectorSym,
};
use crate::syntax::{self, ExprKind, Item, ModelAst, Motion, Name, PrintedBody, Rule};
use proc_macro2::Span;
use std::collections::HashMap;

mod tensor_valued;

/// How deep an expression's tree may be with the composites it names written out: above what one
/// expression within the parser's limits reaches, and within what the recursive passes over the
/// arena (expansion, explanation, rendering, code generation) have stack for.
const MAX_TREE_DEPTH: u32 = 1200;

/// What an expression or a quantity is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A scalar.
    Scalar,
    /// A 3-vector.
    Vector,
    /// A 3×3 tensor X, derived as the vector X u for the model's probe u
    /// ([`Symbols::probe`](crate::symbols::Symbols::probe)): linear in u, its columns are X u at
    /// u = e₁, e₂, e₃.
    Tensor,
}

/// A named composite vector (`let p_CM = p_CO1 + p_O1M;`).
#[derive(Debug, Clone)]
pub struct Composite {
    /// Its name.
    pub name: String,
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// Its definition in the arena.
    pub expr: ExprId,
}

/// A quantity to derive (`derive eq7 = dd[A](p_CM);`).
#[derive(Debug, Clone)]
pub struct Equation {
    /// Its name (`eq7`).
    pub name: String,
    /// Doc comment lines; the first is its title.
    pub doc: Vec<String>,
    /// The quantity, as written, in the arena: for a tensor-valued one, applied to the probe.
    pub expr: ExprId,
    /// A vector, or a tensor ([`Shape::Tensor`]).
    pub shape: Shape,
    /// Where it was declared.
    pub span: Span,
}

/// A form of an equation as a paper prints it (`printed "(7)" of eq7 in general = …;`), for the
/// audit to compare with the derived one.
#[derive(Debug, Clone)]
pub struct Printed {
    /// The paper's label, `(7)`.
    pub label: String,
    /// Doc comment lines: where it is printed and the choices of its transcription.
    pub doc: Vec<String>,
    /// The equation it is a form of (an equation of the model).
    pub equation: String,
    /// The mode it is a form under (a mode of the model).
    pub mode: String,
    /// The form.
    pub form: PrintedForm,
    /// Where its label was written.
    pub span: Span,
}

/// What a printed form is, lowered.
#[derive(Debug, Clone)]
pub enum PrintedForm {
    /// A well-formed vector expression, as printed.
    Form(ExprId),
    /// A form no expression states, why, and its nearest well-formed reading if one is clear.
    IllFormed {
        /// Why it is ill-formed.
        reason: String,
        /// The nearest well-formed reading, a vector expression.
        reading: Option<ExprId>,
    },
}

/// A lowered model.
#[derive(Debug, Clone)]
pub struct Model {
    /// Frames and symbols.
    pub symbols: Symbols,
    /// Every expression of the model.
    pub arena: Arena,
    /// Named composites, in declaration order.
    pub composites: Vec<Composite>,
    /// Modes: `general` first, then the declared ones in order.
    pub modes: Vec<Mode>,
    /// Equations in declaration order.
    pub equations: Vec<Equation>,
    /// Printed forms in declaration order.
    pub printed: Vec<Printed>,
    /// Bodies in declaration order.
    pub bodies: Vec<Body>,
    /// The reciprocals of sums of masses that centres of mass divide by.
    pub recips: recip::Table,
    /// The limits every derivation of this model stops at.
    pub limits: Limits,
    /// A jointed model's joints, coordinates and constants (SPEC section 9).
    pub joints: Option<crate::joints::Joints>,
}

/// An error of a lookup or a derivation.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Error {
    /// No equation of that name.
    #[error("unknown equation `{name}` (the model has: {available})")]
    UnknownEquation {
        /// The name asked for.
        name: String,
        /// The names there are.
        available: String,
    },
    /// No mode of that name.
    #[error("unknown mode `{name}` (the model has: {available})")]
    UnknownMode {
        /// The name asked for.
        name: String,
        /// The names there are.
        available: String,
    },
    /// The derivation stopped at a limit.
    #[error(transparent)]
    Derive(#[from] DeriveError),
    /// What was asked is not done for this equation.
    #[error("{0}")]
    Unsupported(String),
}

/// One equation derived under one mode.
#[derive(Debug, Clone)]
pub struct Derivation {
    /// The equation's name.
    pub equation: String,
    /// The mode's name.
    pub mode: String,
    /// The full expansion, before the mode.
    pub full: VPoly,
    /// What the mode keeps, and what its truncation neglects.
    pub applied: Applied,
}

impl Derivation {
    /// The derived form under the mode.
    pub fn form(&self) -> &VPoly {
        &self.applied.kept
    }
}

impl Model {
    /// Parses and lowers a model file's text.
    pub fn parse(src: &str) -> Result<Model, ModelError> {
        Model::from_ast(&crate::parse::parse_model(src)?)
    }

    /// Parses and lowers a model given as tokens (the proc macro's input).
    pub fn parse_tokens(tokens: proc_macro2::TokenStream) -> Result<Model, ModelError> {
        Model::from_ast(&crate::parse::parse_model_tokens(tokens)?)
    }

    /// The paper's model, from the model file shipped with this crate.
    pub fn paper() -> Model {
        Model::parse(crate::PAPER_MODEL).expect("the shipped paper model is valid (tested)")
    }

    /// The paper's model read together with the paper's printed forms
    /// ([`crate::PAPER_PRINTED`]), the model the audit reads.
    pub fn paper_printed() -> Model {
        Model::parse_sources(&[crate::PAPER_MODEL, crate::PAPER_PRINTED])
            .expect("the shipped paper model and printed forms are valid (tested)")
    }

    /// Parses and lowers several model texts read together, in order, as one model (a model and
    /// a file of printed forms that uses its names). An error comes with the index of the text it
    /// is in.
    pub fn parse_sources(sources: &[&str]) -> Result<Model, (usize, ModelError)> {
        let mut asts = Vec::with_capacity(sources.len());
        for (i, src) in sources.iter().enumerate() {
            asts.push(crate::parse::parse_model(src).map_err(|e| (i, e))?);
        }
        let joined = |n: usize| ModelAst {
            items: asts[..n].iter().flat_map(|a| a.items.clone()).collect(),
        };
        Model::from_ast(&joined(asts.len())).map_err(|e| {
            // Spans do not say which text they are in: the error is in the first text whose
            // items, added to those before it, fail. Lowering reads items in order and reports a
            // clash at the later name, so that is where it is.
            let at = (1..asts.len())
                .find(|&n| Model::from_ast(&joined(n)).is_err())
                .map_or(asts.len().saturating_sub(1), |n| n - 1);
            (at, e)
        })
    }

    /// Lowers a syntax tree.
    pub fn from_ast(ast: &ModelAst) -> Result<Model, ModelError> {
        let (ast, plan) = crate::joints::desugar(ast)?;
        let mut model = Lowering::default().run(&ast)?;
        let constants = crate::joints::constants(&ast, &model)?;
        if let Some(plan) = plan {
            model.joints = Some(crate::joints::resolve(plan, &model, constants)?);
            // A joint at rest has no acceleration either: `zero qd_J` zeroes `qdd_J`.
            for mode in &mut model.modes {
                let rates: Vec<ScalarId> = mode.zero_scalars.iter().copied().collect();
                for r in rates {
                    let name = &model.symbols.scalars[r.0 as usize].name;
                    if let Some(acc) = crate::joints::acceleration_of(name) {
                        if let Some(a) = model.symbols.scalar_by_name(&acc) {
                            mode.zero_scalars.insert(a);
                        }
                    }
                }
            }
        } else if !constants.vectors.is_empty()
            || !constants.scalars.is_empty()
            || !constants.tensors.is_empty()
        {
            let first = ast.items.iter().find_map(|i| match i {
                Item::Vector(v) | Item::Tensor(v) if v.value.is_some() => Some(v.names[0].span),
                Item::Scalar(v) if v.value.is_some() => Some(v.names[0].span),
                _ => None,
            });
            return Err(ModelError::new(
                first.unwrap_or_else(Span::call_site),
                "a constant's value belongs to a jointed model, whose kernels take joint coordinates: join the frames with joints, or declare the symbol without a value",
            ));
        }
        Ok(model)
    }

    /// The same model with another term limit.
    pub fn with_term_limit(mut self, limit: usize) -> Model {
        self.limits.term_limit = limit;
        self
    }

    /// The same model with another work limit (pairs of terms multiplied by one derivation).
    pub fn with_work_limit(mut self, limit: u64) -> Model {
        self.limits.work_limit = limit;
        self
    }

    /// The equation called `name`.
    pub fn equation(&self, name: &str) -> Result<&Equation, Error> {
        self.equations
            .iter()
            .find(|e| e.name == name)
            .ok_or_else(|| Error::UnknownEquation {
                name: name.into(),
                available: join(self.equations.iter().map(|e| e.name.as_str())),
            })
    }

    /// The mode called `name`.
    pub fn mode(&self, name: &str) -> Result<&Mode, Error> {
        self.modes
            .iter()
            .find(|m| m.name == name)
            .ok_or_else(|| Error::UnknownMode {
                name: name.into(),
                available: join(self.modes.iter().map(|m| m.name.as_str())),
            })
    }

    /// An expander over this model, for expanding several expressions with shared work.
    pub fn expander(&self) -> Expander<'_> {
        Expander::new(
            &self.arena,
            &self.symbols,
            &self.bodies,
            self.limits.fresh(),
        )
        .with_recips(&self.recips.recips)
    }

    /// The canonical expansion of a vector expression of this model, its reciprocals of masses
    /// reduced ([`crate::recip`]).
    pub fn expand(&self, id: ExprId) -> Result<VPoly, DeriveError> {
        let v = self.expander().into_vector(id)?;
        recip::normalize(&v, &self.recips.recips, &self.limits)
    }

    /// An equation's full expansion; in a jointed model, in joint coordinates.
    fn expand_equation(&self, eq: &Equation) -> Result<VPoly, Error> {
        let full = self.expand(eq.expr)?;
        match &self.joints {
            Some(j) => j.substitute(&full, self),
            None => Ok(full),
        }
    }

    /// Derives equation `equation` under mode `mode`.
    pub fn derive(&self, equation: &str, mode: &str) -> Result<Derivation, Error> {
        let eq = self.equation(equation)?;
        let m = self.mode(mode)?;
        let full = self.expand_equation(eq)?;
        Ok(Derivation {
            equation: eq.name.clone(),
            mode: m.name.clone(),
            applied: m.apply(&full),
            full,
        })
    }

    /// Derives `equation` under each of `modes` from one expansion: what `derive` does once per
    /// mode, with the full form expanded once.
    pub fn derive_modes(&self, equation: &str, modes: &[&str]) -> Result<Vec<Derivation>, Error> {
        let eq = self.equation(equation)?;
        let modes = modes
            .iter()
            .map(|m| self.mode(m))
            .collect::<Result<Vec<_>, _>>()?;
        let full = self.expand_equation(eq)?;
        Ok(modes
            .into_iter()
            .map(|m| Derivation {
                equation: eq.name.clone(),
                mode: m.name.clone(),
                applied: m.apply(&full),
                full: full.clone(),
            })
            .collect())
    }

    /// The input names a form takes, in structural order: its vector atoms (those that tensors
    /// are applied to among them), its tensor atoms, and its scalar symbols (the masses its
    /// reciprocals sum among them).
    pub fn inputs(&self, form: &VPoly) -> Vec<String> {
        let mut names: Vec<String> = self
            .input_letters(form)
            .into_iter()
            .map(|l| self.symbols.letter_name(l))
            .collect();
        names.extend(
            form.tensor_letters()
                .into_iter()
                .map(|t| self.symbols.tensor_letter_name(t)),
        );
        names.extend(
            self.input_scalars(form)
                .into_iter()
                .map(|s| self.symbols.scalars[s.0 as usize].name.clone()),
        );
        names
    }

    /// The vector atoms a form takes: its letters, with each applied tensor's vector atom in
    /// place of the application.
    pub fn input_letters(&self, form: &VPoly) -> std::collections::BTreeSet<Letter> {
        form.letters()
            .into_iter()
            .map(|l| l.application().map_or(l, |(_, v)| v))
            .filter(|l| Some(l.vector()) != self.symbols.probe)
            .collect()
    }

    /// The scalar symbols a form takes: its own and those its reciprocals sum.
    pub fn input_scalars(&self, form: &VPoly) -> std::collections::BTreeSet<ScalarId> {
        let mut out = form.scalar_symbols();
        for r in form.recips() {
            out.extend(self.recips.recips[r as usize].masses.iter().copied());
        }
        out
    }

    /// The scalar symbols that are the masses of bodies (which must be positive).
    pub fn masses(&self) -> std::collections::BTreeSet<ScalarId> {
        self.bodies.iter().map(|b| b.mass).collect()
    }

    /// The composites whose expansion is a plain sum of letters, for folding in display.
    pub fn linear_composites(&self) -> Vec<(String, Vec<(Letter, Q)>)> {
        let mut out = Vec::new();
        for c in &self.composites {
            // A scalar composite (`let k = 2 * m;`) folds nothing, and is no vector to expand.
            if self.arena.kind(c.expr) != Kind::Vector {
                continue;
            }
            let Ok(v) = self.expand(c.expr) else { continue };
            let linear: Option<Vec<(Letter, Q)>> = v
                .terms
                .iter()
                .map(|(t, q)| (t.scalar.is_empty() && t.word.len() == 1).then(|| (t.word[0], *q)))
                .collect();
            if let Some(linear) = linear.filter(|l| l.len() >= 2) {
                out.push((c.name.clone(), linear));
            }
        }
        out
    }
}

fn join<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names.collect::<Vec<_>>().join(", ")
}

/// What a name in the model refers to.
#[derive(Debug, Clone, Copy)]
enum Binding {
    Composite(ExprId),
    Scalar(u32),
    Tensor(u32),
    /// A tensor-valued `let`, by its index in `tensor_lets`: lowered where it is applied.
    TensorLet(usize),
}

#[derive(Default)]
struct Lowering {
    symbols: Symbols,
    arena: Arena,
    composites: Vec<Composite>,
    modes: Vec<Mode>,
    equations: Vec<Equation>,
    printed: Vec<Printed>,
    /// The equation and mode names of each printed form, checked once every item is read.
    printed_refs: Vec<(Name, Name)>,
    bodies: Vec<Body>,
    recips: recip::Table,
    /// The element-mass symbol of the sums over bodies, declared with the first body.
    element_mass: Option<ScalarId>,
    /// Whether a `sum` over bodies is being lowered: sums do not nest, since every sum over a
    /// body has that body's one element letter.
    in_sum: bool,
    limits: Limits,
    /// Every symbol name declared so far: vectors, angular velocities, scalars and composites
    /// share one namespace; frames, modes and equations each have their own.
    names: HashMap<String, Span>,
    /// The same names in the order they were declared, with what each is.
    declared: Vec<(Name, &'static str)>,
    bindings: HashMap<String, Binding>,
    /// The values of the tensor-valued `let`s.
    tensor_lets: Vec<syntax::Expr>,
    /// Each tensor-valued `let` lowered, by its index, the vector it is applied to and the
    /// derivative order around it.
    tensor_memo: HashMap<(usize, ExprId, u32), ExprId>,
    /// How many tensor-valued `let`s are being lowered inside one another.
    tensor_let_depth: usize,
    /// Each frame by name: a model of thousands of frames looks up one for every symbol.
    frame_ids: HashMap<String, FrameId>,
}

/// The indefinite article of `word`: "an angular velocity", "a vector".
fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

impl Lowering {
    fn declare(&mut self, name: &Name, what: &'static str) -> Result<(), ModelError> {
        if self.names.contains_key(&name.text) {
            return Err(ModelError::new(
                name.span,
                format!(
                    "duplicate name: {} {what} called `{}`, but that name is already declared",
                    article(what),
                    name.text
                ),
            ));
        }
        self.names.insert(name.text.clone(), name.span);
        self.declared.push((name.clone(), what));
        Ok(())
    }

    /// Rejects a name that is also the input name of a local derivative of another symbol
    /// (`dB_p` where `p` moves in `B`): in expressions, modes and the inputs of `eval` and the
    /// kernels it would stand for two things.
    fn check_derivative_names(&self) -> Result<(), ModelError> {
        for (name, what) in &self.declared {
            if let Some((symbol, order)) = self.symbols.derivative_of(&name.text) {
                let nth = match order {
                    1 => String::new(),
                    2 => "second ".into(),
                    3 => "third ".into(),
                    n => format!("{n}th "),
                };
                return Err(ModelError::new(
                    name.span,
                    format!(
                        "the {what} `{}` has the name of the {nth}local derivative of `{symbol}`, an input of the model: rename it",
                        name.text
                    ),
                ));
            }
        }
        Ok(())
    }

    fn frame(&self, name: &Name) -> Result<FrameId, ModelError> {
        self.frame_ids.get(&name.text).copied().ok_or_else(|| {
            ModelError::new(
                name.span,
                format!(
                    "unknown frame `{}` (declared frames: {})",
                    name.text,
                    join(self.symbols.frames.iter().map(|f| f.name.as_str()))
                ),
            )
        })
    }

    fn run(mut self, ast: &ModelAst) -> Result<Model, ModelError> {
        self.frames(ast)?;
        for item in &ast.items {
            match item {
                Item::Frame(_) | Item::Gravity(_) => {}
                Item::Vector(v) => {
                    let home = self.frame(&v.frame)?;
                    for n in &v.names {
                        self.declare(n, "vector")?;
                        self.symbols.vectors.push(VectorSym {
                            name: n.text.clone(),
                            doc: v.doc.clone(),
                            home,
                            motion: v.motion,
                            angular: false,
                        });
                    }
                }
                Item::Tensor(t) => {
                    let home = self.frame(&t.frame)?;
                    for n in &t.names {
                        self.declare(n, "tensor")?;
                        let id = self.symbols.tensors.len() as u32;
                        if id as usize >= crate::symbols::MAX_TENSORS {
                            return Err(ModelError::new(n.span, "too many tensors"));
                        }
                        self.symbols.tensors.push(TensorSym {
                            name: n.text.clone(),
                            doc: t.doc.clone(),
                            home,
                            motion: t.motion,
                        });
                        self.bindings.insert(n.text.clone(), Binding::Tensor(id));
                    }
                }
                Item::Body(b) => {
                    let body = self.body(b)?;
                    self.bodies.push(body);
                }
                Item::Scalar(s) => {
                    for n in &s.names {
                        self.declare(n, "scalar")?;
                        let id = self.symbols.scalars.len() as u32;
                        self.symbols.scalars.push(ScalarSym {
                            name: n.text.clone(),
                            doc: s.doc.clone(),
                        });
                        self.bindings.insert(n.text.clone(), Binding::Scalar(id));
                    }
                }
                Item::Let(l) if self.shape(&l.value) == Shape::Tensor => {
                    self.declare(&l.name, "composite")?;
                    self.bindings.insert(
                        l.name.text.clone(),
                        Binding::TensorLet(self.tensor_lets.len()),
                    );
                    self.tensor_lets.push(l.value.clone());
                }
                Item::Let(l) => {
                    let expr = self.expr(&l.value, 0)?;
                    self.declare(&l.name, "composite")?;
                    self.bindings
                        .insert(l.name.text.clone(), Binding::Composite(expr));
                    self.composites.push(Composite {
                        name: l.name.text.clone(),
                        doc: l.doc.clone(),
                        expr,
                    });
                }
                Item::Mode(m) => {
                    if m.name.text == "general" && !m.rules.is_empty() {
                        return Err(ModelError::new(
                            m.name.span,
                            "mode `general` is the mode without assumptions: give a mode with assumptions another name",
                        ));
                    }
                    if self.modes.iter().any(|d| d.name == m.name.text) {
                        return Err(ModelError::new(
                            m.name.span,
                            format!("duplicate mode `{}`", m.name.text),
                        ));
                    }
                    let mode = self.mode(m)?;
                    self.modes.push(mode);
                }
                Item::Derive(d) => {
                    let shape = self.shape(&d.value);
                    let expr = if shape == Shape::Tensor {
                        let probe = self.probe();
                        let u = self.arena.letter(self.symbols.letter(probe, 0));
                        self.tensor_expr(&d.value, u, 0)?
                    } else {
                        self.expr(&d.value, 0)?
                    };
                    if self.arena.kind(expr) != Kind::Vector {
                        return Err(ModelError::new(
                            d.value.span,
                            format!("`{}` must derive a vector, this is a scalar", d.name.text),
                        ));
                    }
                    if self.equations.iter().any(|q| q.name == d.name.text) {
                        return Err(ModelError::new(
                            d.name.span,
                            format!("duplicate equation `{}`", d.name.text),
                        ));
                    }
                    self.equations.push(Equation {
                        name: d.name.text.clone(),
                        doc: d.doc.clone(),
                        expr,
                        shape: if shape == Shape::Tensor {
                            Shape::Tensor
                        } else {
                            Shape::Vector
                        },
                        span: d.name.span,
                    });
                }
                Item::Printed(p) => {
                    let printed = self.printed(p)?;
                    self.printed.push(printed);
                    self.printed_refs.push((p.equation.clone(), p.mode.clone()));
                }
            }
        }
        if !self.modes.iter().any(|m| m.name == "general") {
            self.modes.insert(0, Mode::general());
        }
        self.check_derivative_names()?;
        self.check_printed_refs()?;
        if let Some(p) = self.symbols.probe {
            // The probe is shown as `u`, unless the model has a name `u` of its own.
            if self.names.contains_key("u") {
                self.symbols.vectors[p.0 as usize].name = "u_probe".into();
            }
        }
        Ok(Model {
            symbols: self.symbols,
            arena: self.arena,
            composites: self.composites,
            modes: self.modes,
            equations: self.equations,
            printed: self.printed,
            bodies: self.bodies,
            recips: self.recips,
            limits: self.limits,
            joints: None,
        })
    }

    /// Lowers a body: its mass a scalar, its inertia a tensor at home in its frame, its spin a
    /// vector that moves there, given exactly when the inertia tensor moves.
    fn body(&mut self, b: &syntax::BodyDecl) -> Result<Body, ModelError> {
        if self.bodies.iter().any(|x| x.name == b.name.text) {
            return Err(ModelError::new(
                b.name.span,
                format!("duplicate body `{}`", b.name.text),
            ));
        }
        let frame = self.frame(&b.frame)?;
        let frame_name = &self.symbols.frame(frame).name;
        if let Some(other) = self
            .bodies
            .iter()
            .find(|x| self.symbols.scalars[x.mass.0 as usize].name == b.mass.text)
        {
            return Err(ModelError::new(
                b.mass.span,
                format!(
                    "body `{}` has the mass `{}` of body `{}`: give each body a mass symbol of its own",
                    b.name.text, b.mass.text, other.name
                ),
            ));
        }
        let Some(&Binding::Scalar(mass)) = self.bindings.get(&b.mass.text) else {
            return Err(ModelError::new(
                b.mass.span,
                format!(
                    "the mass of body `{}` must be a scalar symbol, `{}` is not one",
                    b.name.text, b.mass.text
                ),
            ));
        };
        let inertia = match &b.inertia {
            None => None,
            Some(n) => {
                let Some(&Binding::Tensor(t)) = self.bindings.get(&n.text) else {
                    return Err(ModelError::new(
                        n.span,
                        format!(
                            "the inertia of body `{}` must be a tensor symbol, `{}` is not one",
                            b.name.text, n.text
                        ),
                    ));
                };
                if self.symbols.tensors[t as usize].home != frame {
                    return Err(ModelError::new(
                        n.span,
                        format!("the inertia tensor `{}` of body `{}` must be at home in its frame {frame_name}", n.text, b.name.text),
                    ));
                }
                Some(crate::symbols::TensorId(t))
            }
        };
        let moving = inertia.is_some_and(|t| self.symbols.tensor(t).motion == Motion::Moves);
        let spin = match &b.spin {
            None if moving => {
                return Err(ModelError::new(
                    b.name.span,
                    format!("the elements of body `{}` move in frame {frame_name} (its inertia tensor moves there): name their angular momentum relative to the frame with `spin h;`", b.name.text),
                ))
            }
            None => None,
            Some(n) if !moving => {
                return Err(ModelError::new(
                    n.span,
                    format!("body `{}` is rigid (its inertia tensor is fixed in its frame, or it has none), so it has no `spin`", b.name.text),
                ))
            }
            Some(n) => {
                let v = self.symbols.vector_by_name(&n.text).filter(|&v| {
                    let sym = self.symbols.vector(v);
                    !sym.angular && sym.home == frame && sym.motion == Motion::Moves
                });
                let Some(v) = v else {
                    return Err(ModelError::new(
                        n.span,
                        format!("the spin of body `{}` must be a vector that moves in its frame {frame_name}, `{}` is not one", b.name.text, n.text),
                    ));
                };
                Some(v)
            }
        };
        let at = match &b.at {
            None => None,
            Some(e) => {
                let id = self.expr(e, 0)?;
                if self.arena.kind(id) != Kind::Vector {
                    return Err(ModelError::new(
                        e.span,
                        format!("the centre of body `{}` must be a vector", b.name.text),
                    ));
                }
                Some(id)
            }
        };
        let element = VectorId(self.symbols.vectors.len() as u32);
        self.symbols.vectors.push(VectorSym {
            name: format!("r[{}]", b.name.text),
            doc: vec![format!(
                "an element of body {}, from its centre",
                b.name.text
            )],
            home: frame,
            motion: if moving { Motion::Moves } else { Motion::Fixed },
            angular: false,
        });
        let element_mass = *self.element_mass.get_or_insert_with(|| {
            let id = ScalarId(self.symbols.scalars.len() as u32);
            self.symbols.scalars.push(ScalarSym {
                name: "m[j]".into(),
                doc: vec!["the mass of an element of a body".into()],
            });
            id
        });
        Ok(Body {
            name: b.name.text.clone(),
            doc: b.doc.clone(),
            frame,
            mass: ScalarId(mass),
            at,
            inertia,
            spin,
            element,
            element_mass,
        })
    }

    /// The bodies a list of names refers to, by index.
    fn body_ids(&self, names: &[Name]) -> Result<Vec<usize>, ModelError> {
        let mut out: Vec<usize> = Vec::new();
        for n in names {
            let Some(i) = self.bodies.iter().position(|b| b.name == n.text) else {
                let declared = if self.bodies.is_empty() {
                    "the model declares no body: `body NAME in FRAME { mass m; ... }`".to_owned()
                } else {
                    format!(
                        "declared bodies: {}",
                        join(self.bodies.iter().map(|b| b.name.as_str()))
                    )
                };
                return Err(ModelError::new(
                    n.span,
                    format!("unknown body `{}` ({declared})", n.text),
                ));
            };
            if out.contains(&i) {
                return Err(ModelError::new(
                    n.span,
                    format!("body `{}` is listed twice", n.text),
                ));
            }
            out.push(i);
        }
        Ok(out)
    }

    /// `sum j in (B…) { e }`: the summand lowered once per body, with `j` its element's position
    /// from the reference point and `m_j` the element's mass.
    fn mass_sum(
        &mut self,
        e: &syntax::Expr,
        element: &Name,
        bodies: &[Name],
        summand: &syntax::Expr,
        order: u32,
    ) -> Result<ExprId, ModelError> {
        if self.in_sum {
            return Err(ModelError::new(
                e.span,
                "a `sum` over bodies inside another `sum` is not supported: write the product of two sums with `let`",
            ));
        }
        let ids = self.body_ids(bodies)?;
        let mass_name = format!("m_{}", element.text);
        for name in [&element.text, &mass_name] {
            if self.names.contains_key(name) {
                return Err(ModelError::new(
                    element.span,
                    format!("the element's `{name}` is already a name of the model: name the element otherwise"),
                ));
            }
        }
        let kind_err = |k: crate::arena::KindError| ModelError::new(e.span, k.0);
        let mut parts = Vec::new();
        let mut lowered_sums = Vec::new();
        for i in ids {
            let body = self.bodies[i].clone();
            let r = self.arena.letter(self.symbols.letter(body.element, 0));
            let position = match body.at {
                Some(at) => self.arena.sum(vec![at, r]).map_err(kind_err)?,
                None => r,
            };
            self.bindings
                .insert(element.text.clone(), Binding::Composite(position));
            self.bindings
                .insert(mass_name.clone(), Binding::Scalar(body.element_mass.0));
            self.in_sum = true;
            let lowered = self.expr(summand, order);
            self.in_sum = false;
            self.bindings.remove(&element.text);
            self.bindings.remove(&mass_name);
            let lowered = lowered?;
            parts.push(self.arena.mass_sum(i as u32, lowered).map_err(kind_err)?);
            lowered_sums.push(crate::bodies::BodySummand {
                body: i as u32,
                position,
                summand: lowered,
            });
        }
        let sum = self.arena.sum(parts).map_err(kind_err)?;
        // Expanded by linearity: what does not depend on the body once for all of them.
        let element_mass = self.bodies[lowered_sums[0].body as usize].element_mass;
        let split =
            crate::bodies::by_linearity(&mut self.arena, &self.bodies, &lowered_sums, element_mass)
                .map_err(kind_err)?;
        if let Some(equivalent) = split {
            self.arena.set_equivalent(sum, equivalent);
        }
        let per_body =
            crate::bodies::body_by_body(&mut self.arena, &self.bodies, &lowered_sums, element_mass)
                .map_err(kind_err)?;
        // A form that is the sum itself (every body kept whole) would only hide the split.
        if let Some(form) = per_body.filter(|&f| f != sum) {
            self.arena.set_per_body(sum, form);
        }
        Ok(sum)
    }

    /// `mass(B…)` and `centre(B…)`.
    fn bodies_expr(
        &mut self,
        e: &syntax::Expr,
        names: &[Name],
        centre: bool,
    ) -> Result<ExprId, ModelError> {
        let ids = self.body_ids(names)?;
        let kind_err = |k: crate::arena::KindError| ModelError::new(e.span, k.0);
        let masses: Vec<ExprId> = ids
            .iter()
            .map(|&i| self.bodies[i].mass)
            .collect::<Vec<_>>()
            .into_iter()
            .map(|m| self.arena.scalar(m))
            .collect();
        if !centre {
            return self.arena.sum(masses).map_err(kind_err);
        }
        let mut moments = Vec::new();
        for (&i, &m) in ids.iter().zip(&masses) {
            if let Some(at) = self.bodies[i].at {
                moments.push(self.arena.mul(m, at).map_err(kind_err)?);
            }
        }
        if moments.is_empty() {
            return Err(ModelError::new(
                e.span,
                "every one of these bodies is at the reference point: their centre is the reference point itself",
            ));
        }
        let mut set: Vec<ScalarId> = ids.iter().map(|&i| self.bodies[i].mass).collect();
        set.sort();
        set.dedup();
        let r = self
            .recips
            .intern(set)
            .map_err(|message| ModelError::new(e.span, message))?;
        let recip = self.arena.recip(r);
        let sum = self.arena.sum(moments).map_err(kind_err)?;
        self.arena.mul(recip, sum).map_err(kind_err)
    }

    /// Lowers a printed form: a label, and vector expressions.
    fn printed(&mut self, p: &syntax::PrintedDecl) -> Result<Printed, ModelError> {
        if p.label.text.trim().is_empty() {
            return Err(ModelError::new(
                p.label.span,
                "the label of a printed form must not be empty",
            ));
        }
        let duplicate = self.printed.iter().any(|q| {
            (q.label.as_str(), q.equation.as_str(), q.mode.as_str())
                == (&p.label.text, &p.equation.text, &p.mode.text)
        });
        if duplicate {
            return Err(ModelError::new(
                p.label.span,
                format!(
                    "duplicate printed form \"{}\" of `{}` in `{}`",
                    p.label.text, p.equation.text, p.mode.text
                ),
            ));
        }
        let form = match &p.body {
            PrintedBody::Form(e) => PrintedForm::Form(self.printed_expr(e, &p.label)?),
            PrintedBody::IllFormed { reason, reading } => {
                if reason.trim().is_empty() {
                    return Err(ModelError::new(
                        p.label.span,
                        format!(
                            "printed form \"{}\" is ill-formed, so say why: the reason is empty",
                            p.label.text
                        ),
                    ));
                }
                let reading = match reading {
                    Some(e) => Some(self.printed_expr(e, &p.label)?),
                    None => None,
                };
                PrintedForm::IllFormed {
                    reason: reason.clone(),
                    reading,
                }
            }
        };
        Ok(Printed {
            label: p.label.text.clone(),
            doc: p.doc.clone(),
            equation: p.equation.text.clone(),
            mode: p.mode.text.clone(),
            form,
            span: p.label.span,
        })
    }

    /// A printed form's expression, which states a vector as every equation does.
    fn printed_expr(&mut self, e: &syntax::Expr, label: &Name) -> Result<ExprId, ModelError> {
        let id = self.expr(e, 0)?;
        if self.arena.kind(id) != Kind::Vector {
            return Err(ModelError::new(
                e.span,
                format!(
                    "printed form \"{}\" must be a vector, this is a scalar",
                    label.text
                ),
            ));
        }
        Ok(id)
    }

    /// Every printed form names an equation and a mode of the model (declared anywhere in it).
    fn check_printed_refs(&self) -> Result<(), ModelError> {
        for (equation, mode) in &self.printed_refs {
            if !self.equations.iter().any(|q| q.name == equation.text) {
                return Err(ModelError::new(
                    equation.span,
                    format!(
                        "unknown equation `{}` (the model has: {})",
                        equation.text,
                        join(self.equations.iter().map(|q| q.name.as_str()))
                    ),
                ));
            }
            if !self.modes.iter().any(|m| m.name == mode.text) {
                return Err(ModelError::new(
                    mode.span,
                    format!(
                        "unknown mode `{}` (the model has: {})",
                        mode.text,
                        join(self.modes.iter().map(|m| m.name.as_str()))
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Declares every frame first (parents may be declared later), then checks the tree: one
    /// root, no cycles.
    fn frames(&mut self, ast: &ModelAst) -> Result<(), ModelError> {
        let decls: Vec<&syntax::FrameDecl> = ast
            .items
            .iter()
            .filter_map(|i| match i {
                Item::Frame(f) => Some(f),
                _ => None,
            })
            .collect();
        let mut spans = Vec::new();
        for f in &decls {
            let id = FrameId(self.symbols.frames.len() as u32);
            if self.frame_ids.insert(f.name.text.clone(), id).is_some() {
                return Err(ModelError::new(
                    f.name.span,
                    format!("duplicate frame `{}`", f.name.text),
                ));
            }
            self.symbols.frames.push(Frame {
                name: f.name.text.clone(),
                doc: f.doc.clone(),
                parent: None,
                omega: None,
                depth: 0,
            });
            spans.push(f.name.span);
        }
        let mut root: Option<&Name> = None;
        for (i, f) in decls.iter().enumerate() {
            match &f.parent {
                None => {
                    if let Some(r) = root {
                        return Err(ModelError::new(
                            f.name.span,
                            format!(
                                "a second root frame `{}`: `{}` has no parent already, so give this one `in PARENT turns OMEGA`",
                                f.name.text, r.text
                            ),
                        ));
                    }
                    root = Some(&f.name);
                }
                Some((parent, None)) => {
                    let p = self.frame(parent)?;
                    self.symbols.frames[i].parent = Some(p);
                }
                Some((parent, Some(omega))) => {
                    let p = self.frame(parent)?;
                    self.declare(omega, "angular velocity")?;
                    let id = VectorId(self.symbols.vectors.len() as u32);
                    self.symbols.vectors.push(VectorSym {
                        name: omega.text.clone(),
                        doc: vec![format!(
                            "angular velocity of frame {} relative to frame {}",
                            f.name.text, parent.text
                        )],
                        home: FrameId(i as u32),
                        motion: Motion::Moves,
                        angular: true,
                    });
                    self.symbols.frames[i].parent = Some(p);
                    self.symbols.frames[i].omega = Some(id);
                }
            }
        }
        if decls.is_empty() {
            return Err(ModelError::new(
                Span::call_site(),
                "the model declares no frame: write at least `frame A;`",
            ));
        }
        if root.is_none() {
            return Err(ModelError::new(
                spans[0],
                "no root frame: every frame has a parent, so the frames form a cycle",
            ));
        }
        // Depths, and cycles: walking up from any frame must reach the root before a repeat.
        for (i, &span) in spans.iter().enumerate() {
            let mut f = FrameId(i as u32);
            let mut depth = 0u32;
            let mut path = vec![self.symbols.frames[i].name.clone()];
            let mut seen = vec![f];
            while let Some(p) = self.symbols.frame(f).parent {
                depth += 1;
                f = p;
                path.push(self.symbols.frame(f).name.clone());
                if seen.contains(&f) {
                    return Err(ModelError::new(
                        span,
                        format!(
                            "frame `{}` is in a cycle of frames: {}",
                            self.symbols.frames[i].name,
                            path.join(" -> ")
                        ),
                    ));
                }
                seen.push(f);
            }
            self.symbols.frames[i].depth = depth;
        }
        Ok(())
    }

    fn mode(&self, m: &syntax::ModeDecl) -> Result<Mode, ModelError> {
        let mut mode = Mode {
            name: m.name.text.clone(),
            doc: m.doc.clone(),
            ..Mode::default()
        };
        for rule in &m.rules {
            match rule {
                Rule::Zero(names) => {
                    for n in names {
                        if let Some(Binding::Scalar(s)) = self.bindings.get(&n.text) {
                            mode.zero_scalars.insert(crate::symbols::ScalarId(*s));
                            continue;
                        }
                        let l = self.mode_letter(n, &m.name)?;
                        let from = mode.zero_from.entry(l.vector()).or_insert(l.order());
                        *from = (*from).min(l.order());
                    }
                }
                Rule::Fixed(names) => {
                    for n in names {
                        let Some(v) = self.symbols.vector_by_name(&n.text) else {
                            return Err(ModelError::new(
                                n.span,
                                format!(
                                    "`fixed` in mode `{}` needs a vector symbol, `{}` is not one",
                                    m.name.text, n.text
                                ),
                            ));
                        };
                        let from = mode.zero_from.entry(v).or_insert(1);
                        *from = (*from).min(1);
                    }
                }
                Rule::Small { names, degree, .. } => {
                    let mut tr = Truncation {
                        degree: *degree,
                        ..Truncation::default()
                    };
                    for n in names {
                        if let Some(Binding::Scalar(s)) = self.bindings.get(&n.text) {
                            tr.scalars.insert(crate::symbols::ScalarId(*s));
                        } else {
                            tr.letters.insert(self.mode_letter(n, &m.name)?);
                        }
                    }
                    mode.truncations.push(tr);
                }
            }
        }
        Ok(mode)
    }

    fn check_order(&self, n: &Name, order: u32) -> Result<(), ModelError> {
        if order > self.limits.order_limit {
            return Err(ModelError::new(
                n.span,
                format!(
                    "derivative of order {order} is above the order limit of {}",
                    self.limits.order_limit
                ),
            ));
        }
        Ok(())
    }

    fn mode_letter(&self, n: &Name, mode: &Name) -> Result<Letter, ModelError> {
        match self.symbols.letter_by_name(&n.text) {
            Some(Ok(l)) => {
                self.check_order(n, l.order().into())?;
                Ok(l)
            }
            Some(Err(v)) => Err(self.fixed_derivative(n, v)),
            None => Err(ModelError::new(
                n.span,
                format!(
                    "mode `{}` names `{}`, which is not a symbol of the model",
                    mode.text, n.text
                ),
            )),
        }
    }

    fn fixed_derivative(&self, n: &Name, v: VectorId) -> ModelError {
        let sym = self.symbols.vector(v);
        ModelError::new(
            n.span,
            format!(
                "`{}` is fixed in frame {}: it has no local derivative there",
                sym.name,
                self.symbols.frame(sym.home).name
            ),
        )
    }

    /// Lowers an expression; `order` is the derivative order already applied around it. Its tree,
    /// with the composites it names expanded, may be at most [`MAX_TREE_DEPTH`] deep: the parser
    /// bounds one expression, and this bounds what `let`s build from each other.
    fn expr(&mut self, e: &syntax::Expr, order: u32) -> Result<ExprId, ModelError> {
        let id = self.expr_node(e, order)?;
        self.bounded(id, e.span)
    }

    /// `id`, unless its tree is deeper than [`MAX_TREE_DEPTH`]: then an error at `span`.
    fn bounded(&self, id: ExprId, span: Span) -> Result<ExprId, ModelError> {
        if self.arena.depth(id) > MAX_TREE_DEPTH {
            return Err(ModelError::new(
                span,
                format!(
                    "expression nested too deeply with the `let`s it uses written out (limit {MAX_TREE_DEPTH} levels): write it with fewer `let`s built on each other"
                ),
            ));
        }
        Ok(id)
    }

    fn expr_node(&mut self, e: &syntax::Expr, order: u32) -> Result<ExprId, ModelError> {
        let kind_err = |k: crate::arena::KindError| ModelError::new(e.span, k.0);
        Ok(match &e.kind {
            ExprKind::Name(n) => self.name(n, order)?,
            ExprKind::Int(i) => self.arena.constant(Q::from(*i as i128)),
            ExprKind::Neg(a) => {
                let a = self.expr(a, order)?;
                let minus = self.arena.constant(Q::from(-1));
                self.arena.mul(minus, a).map_err(kind_err)?
            }
            ExprKind::Add(a, b) | ExprKind::Sub(a, b) => {
                let a = self.expr(a, order)?;
                let mut b = self.expr(b, order)?;
                if matches!(e.kind, ExprKind::Sub(..)) {
                    let minus = self.arena.constant(Q::from(-1));
                    b = self.arena.mul(minus, b).map_err(kind_err)?;
                }
                self.arena.sum(vec![a, b]).map_err(kind_err)?
            }
            ExprKind::Mul(t, v)
                if (self.shape(t), self.shape(v)) == (Shape::Tensor, Shape::Vector) =>
            {
                self.applied(t, v, order)?
            }
            ExprKind::Mul(v, t)
                if (self.shape(v), self.shape(t)) == (Shape::Vector, Shape::Tensor) =>
            {
                return Err(ModelError::new(
                    e.span,
                    "a tensor is applied to a vector written after it: write `T * v`",
                ))
            }
            ExprKind::Inertia { .. } => return Err(self.tensor_here(e)),
            ExprKind::Mul(a, b) => {
                let (a, b) = (self.expr(a, order)?, self.expr(b, order)?);
                self.arena.mul(a, b).map_err(kind_err)?
            }
            ExprKind::Div(a, b) => {
                let inv = self.reciprocal(b)?;
                let a = self.expr(a, order)?;
                self.arena.mul(inv, a).map_err(kind_err)?
            }
            ExprKind::Cross(a, b) => {
                let (a, b) = (self.expr(a, order)?, self.expr(b, order)?);
                self.arena.cross(a, b).map_err(kind_err)?
            }
            ExprKind::Dot(a, b) => {
                let (a, b) = (self.expr(a, order)?, self.expr(b, order)?);
                self.arena.dot(a, b).map_err(kind_err)?
            }
            ExprKind::Deriv {
                frame,
                order: n,
                expr,
            } => {
                let (f, total) = self.derivative_frame(e, frame, order, *n)?;
                let inner = self.expr(expr, total)?;
                self.arena.deriv(f, *n, inner)
            }
            ExprKind::Sum {
                element,
                bodies,
                body,
            } => self.mass_sum(e, element, bodies, body, order)?,
            ExprKind::Mass(bodies) => self.bodies_expr(e, bodies, false)?,
            ExprKind::Centre(bodies) => self.bodies_expr(e, bodies, true)?,
        })
    }

    /// The frame of `d[F; n](…)` at derivative order `order`, and the total order, which must
    /// stay within the order limit.
    fn derivative_frame(
        &self,
        e: &syntax::Expr,
        frame: &Name,
        order: u32,
        n: u32,
    ) -> Result<(FrameId, u32), ModelError> {
        let f = self.frame(frame)?;
        let total = order.saturating_add(n);
        if total > self.limits.order_limit {
            return Err(ModelError::new(
                e.span,
                format!(
                    "derivative of order {total} is above the order limit of {}",
                    self.limits.order_limit
                ),
            ));
        }
        Ok((f, total))
    }

    /// `1 / n` for the right side of `/`, which must be a nonzero integer literal.
    fn reciprocal(&mut self, b: &syntax::Expr) -> Result<ExprId, ModelError> {
        match b.kind {
            ExprKind::Int(den) if den != 0 => Ok(self.arena.constant(Q::new(1, den as i128))),
            _ => Err(ModelError::new(
                b.span,
                "`/` needs a nonzero integer literal on its right",
            )),
        }
    }

    /// The error for a tensor-valued expression where a vector or a scalar must be.
    fn tensor_here(&self, e: &syntax::Expr) -> ModelError {
        let what = match &e.kind {
            ExprKind::Name(n) => format!("`{}` is a tensor", n.text),
            _ => "this is a tensor".into(),
        };
        ModelError::new(
            e.span,
            format!(
                "{what}: apply it to a vector (`T * v`), or derive it as a quantity of its own"
            ),
        )
    }

    /// Resolves a name; `order` is the derivative order around it, which with the order of a
    /// named atom (`d1d1_p`) must stay within the order limit.
    fn name(&mut self, n: &Name, order: u32) -> Result<ExprId, ModelError> {
        if let Some(b) = self.bindings.get(&n.text) {
            return Ok(match *b {
                Binding::Composite(id) => id,
                Binding::Scalar(s) => self.arena.scalar(crate::symbols::ScalarId(s)),
                Binding::Tensor(_) | Binding::TensorLet(_) => {
                    return Err(self.tensor_here(&syntax::Expr {
                        kind: ExprKind::Name(n.clone()),
                        span: n.span,
                    }))
                }
            });
        }
        if self.symbols.tensor_letter_by_name(&n.text).is_some() {
            return Err(self.tensor_here(&syntax::Expr {
                kind: ExprKind::Name(n.clone()),
                span: n.span,
            }));
        }
        match self.symbols.letter_by_name(&n.text) {
            Some(Ok(l)) => {
                self.check_order(n, u32::from(l.order()) + order)?;
                Ok(self.arena.letter(l))
            }
            Some(Err(v)) => Err(self.fixed_derivative(n, v)),
            None => Err(ModelError::new(
                n.span,
                format!(
                    "unknown name `{}`: not a vector, scalar, composite or input atom of the model",
                    n.text
                ),
            )),
        }
    }
}
