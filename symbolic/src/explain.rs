//! The derivation of an equation as numbered steps, the way the paper writes its own: each step
//! names the rule it applies and gives the whole expression after it.
//!
//! The steps start from the equation as the model writes it and rewrite it as a [`Tree`]: the
//! composites written out, then the derivatives carried out innermost first (so the first
//! derivative is finished before the second begins, as in (4)-(6) before (7)), one kind of rule a
//! step: a derivative of order n as n derivatives, linearity, the product rule, a fixed vector's
//! zero local derivative, and the transport theorem one frame of the tree at a time
//! (d/dt x = d̃₀x + Ω × x, then d̃₀x = d̃₁x + w₁ × x). Then products are multiplied out and
//! a × a = 0 applied. The terms collected are the canonical form of [`Model::derive`], not a
//! second computation of it; the mode's assumptions and truncation act on that form, as the
//! engine's modes do.

mod describe;
mod sums;
mod tree;

pub use tree::Tree;

use crate::arena::Kind;
use crate::bodies::MomentRule;
use crate::error::DeriveError;
use crate::mode::Truncation;
use crate::model::{Derivation, Error, Model};
use crate::poly::{VPoly, Q};
use crate::symbols::{FrameId, Letter, ScalarId};
use num_traits::One;

/// The rule a step applies.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Rule {
    /// The quantity as the model writes it.
    Quantity,
    /// A tensor-valued quantity X, shown as X u for a vector u constant in the root frame, and
    /// lowered by (X + Y) u = X u + Y u and (d̃F X) u = d̃F (X u) − X (d̃F u) in these frames.
    Tensor(Vec<FrameId>),
    /// In each body's summand (by body index), the element j at the body's centre plus the
    /// element letter: j = at + r.
    Element(Vec<(u32, Tree)>),
    /// Each body's summand expanded by the engine.
    Expand,
    /// Each body's summand split by its degree in the element letter and its local derivatives.
    Degrees,
    /// Degree 0 is the body's mass at its centre (`zeroth`), degree 1 vanishes (`first`).
    LowDegrees {
        /// Whether a degree-0 sum was reduced.
        zeroth: bool,
        /// Whether a degree-1 sum vanished.
        first: bool,
    },
    /// The degree-2 sums reduced to the second moments, by these rules.
    Moments(Vec<MomentRule>),
    /// Each body's reduced parts added.
    BodyParts,
    /// The bodies' parts added, the derivatives in these frames still around them carried out,
    /// the reciprocals of sums of masses normalized (when `recips`), like terms collected: the
    /// canonical form of [`Model::derive`].
    Summed {
        /// The frames of the derivatives carried out.
        derivatives: Vec<FrameId>,
        /// Whether reciprocals of sums of masses occur.
        recips: bool,
    },
    /// Composite vectors written out as their definitions.
    Composites(Vec<(String, Tree)>),
    /// A derivative of order n written as n derivatives of order one, in these frames and orders.
    Orders(Vec<(FrameId, u32)>),
    /// The derivative of a sum is the sum of the derivatives, in these frames.
    Linearity(Vec<FrameId>),
    /// The product rule, in these frames.
    Product(Vec<FrameId>),
    /// Constants (masses, numbers) have no derivative.
    Constants(Vec<Tree>),
    /// Vectors fixed in their home frame have no local derivative there.
    Fixed(Vec<Letter>),
    /// The transport theorem between two adjacent frames, d̃F x = d̃G x + ω(G/F) × x, applied to
    /// these atoms.
    Transport {
        /// The frame the derivatives were seen from.
        from: FrameId,
        /// The adjacent frame, one step towards the atoms' home frames.
        to: FrameId,
        /// ω(G/F): the angular velocity letter and its sign.
        omega: (Letter, i64),
        /// The atoms it was applied to.
        atoms: Vec<Letter>,
    },
    /// Products multiplied out over sums.
    Distribute,
    /// a × a = 0, for these vectors a.
    SelfCross(Vec<Tree>),
    /// Terms collected into the canonical form: antisymmetry, the Jacobi identity, like terms.
    Collect,
    /// A jointed model's joint letters written in joint coordinates (w_J = q̇_J a_J, ...).
    JointCoordinates(Vec<(Letter, VPoly)>),
    /// A mode's zero assumptions substituted.
    Zero {
        /// The mode.
        mode: String,
        /// The atoms it makes zero that the form contains.
        letters: Vec<Letter>,
        /// The scalar symbols it makes zero that the form contains.
        scalars: Vec<ScalarId>,
    },
    /// A mode's truncation: the terms of high degree in small letters dropped.
    Truncate {
        /// The mode.
        mode: String,
        /// Its truncations, restricted to the small letters the form contains.
        truncations: Vec<Truncation>,
        /// The terms dropped.
        dropped: VPoly,
    },
}

/// The expression after a step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Form {
    /// An unexpanded intermediate form.
    Tree(Tree),
    /// A canonical form: the collected terms, and the mode's forms of them.
    Canonical(VPoly),
}

/// One step: the rule applied and the expression it gives.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Step {
    /// The rule.
    pub rule: Rule,
    /// The expression after it.
    pub form: Form,
}

/// The derivation of one equation under one mode.
#[derive(Debug, Clone)]
pub struct Explanation {
    /// The equation's name.
    pub equation: String,
    /// The mode's name.
    pub mode: String,
    /// The steps, the first being the quantity as written and the last the derived form.
    pub steps: Vec<Step>,
}

/// Which rewrite a ready derivative (one whose operand has no derivative left) takes. The order
/// is the order of preference within a step: each step applies the least class present, to
/// every ready derivative of that class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    Orders,
    Linearity,
    Product,
    Constant,
    Fixed,
    /// From the frame at this depth, to the adjacent frame (so outer frames come first).
    Transport(u32, FrameId, FrameId),
}

/// The nodes of expression an explanation's steps write out, against a limit (the model's work
/// limit): every step gives the whole expression, so the steps of a derivation that the engine
/// finishes at once can be far larger than its result (n steps of n² nodes for a chain of n
/// nested products, 2ⁿ nodes for n `let`s each using the one before twice).
pub(crate) struct Budget {
    limit: u64,
    spent: u64,
}

impl Budget {
    fn new(limit: u64) -> Self {
        Budget { limit, spent: 0 }
    }

    /// Spends `nodes`, or stops at the limit (spending exactly the whole budget is allowed).
    pub(crate) fn spend(&mut self, nodes: u64) -> Result<(), DeriveError> {
        self.spent = self.spent.saturating_add(nodes);
        if self.spent > self.limit {
            return Err(DeriveError::ExplanationLimit { limit: self.limit });
        }
        Ok(())
    }

    /// A step that writes out `t`, spent from the budget.
    pub(crate) fn step(&mut self, rule: Rule, t: &Tree) -> Result<Step, DeriveError> {
        self.spend(t.size())?;
        Ok(Step {
            rule,
            form: Form::Tree(t.clone()),
        })
    }
}

/// Derives `equation` under `mode` step by step. Stops with [`DeriveError::ExplanationLimit`]
/// where the steps would write out more nodes of expression than the model's work limit.
pub fn explain(model: &Model, equation: &str, mode: &str) -> Result<Explanation, Error> {
    // First, so that a derivation past the engine's limits is reported before any rewriting.
    let derived = model.derive(equation, mode)?;
    let eq = model.equation(equation)?;
    let m = model.mode(mode)?;
    let mut budget = Budget::new(model.limits.work_limit);
    // The first tree holds every `let` written out; it is counted before it is built.
    budget.spend(Tree::written_size(model, eq.expr))?;
    let mut steps = if crate::audit::has_mass_sum(model, eq.expr) {
        sums::steps(model, eq, &derived, &mut budget)?
    } else {
        derivatives(model, eq, &derived, &mut budget)?
    };
    if let Some(joints) = &model.joints {
        // The steps end at the expansion in the joint letters; one more writes them in joint
        // coordinates, giving `derive`'s form.
        let raw = model.expand(eq.expr)?;
        let used = raw.letters();
        let subs: Vec<(Letter, VPoly)> = joints
            .substitutions
            .iter()
            .filter(|(l, _)| {
                used.iter()
                    .any(|u| u.application().map_or(*u, |(_, v)| v) == **l)
            })
            .map(|(l, p)| (*l, p.clone()))
            .collect();
        if let Some(last) = steps.last_mut() {
            last.form = Form::Canonical(raw);
        }
        steps.push(Step {
            rule: Rule::JointCoordinates(subs),
            form: Form::Canonical(derived.full.clone()),
        });
    }
    mode_steps(m, &derived, &mut steps);
    Ok(Explanation {
        equation: derived.equation,
        mode: derived.mode,
        steps,
    })
}

/// The steps of a quantity without sums over bodies, up to the collected terms.
fn derivatives(
    model: &Model,
    eq: &crate::model::Equation,
    derived: &Derivation,
    budget: &mut Budget,
) -> Result<Vec<Step>, DeriveError> {
    let mut steps = Vec::new();
    let mut t = Tree::from_arena(model, eq.expr);
    steps.push(Step {
        rule: Rule::Quantity,
        form: Form::Tree(t.clone()),
    });
    // A step at most doubles the tree (the product rule copies each factor once), so a tree is
    // counted when its step is pushed, after it is built.
    let push = |steps: &mut Vec<Step>, budget: &mut Budget, rule, next: Tree, t: &mut Tree| {
        *t = next;
        steps.push(budget.step(rule, t)?);
        Ok::<_, DeriveError>(())
    };

    let mut written = Vec::new();
    let next = write_out(&t, &mut written).tidy(model);
    if !written.is_empty() {
        let definitions = written.iter().map(|(_, d)| d.size());
        budget.spend(definitions.fold(0, u64::saturating_add))?;
        push(&mut steps, budget, Rule::Composites(written), next, &mut t)?;
    }
    while t.has_derivative() {
        let class = least_class(model, &t).expect("every ready derivative has a rule");
        let mut hits = Hits::default();
        let next = rewrite(model, &t, class, &mut hits).tidy(model);
        push(&mut steps, budget, hits.rule(class, model), next, &mut t)?;
    }
    // Multiplying out can be exponential in the tree (a product of sums of sums), and builds
    // each product once for every product node above it: what it builds is counted before it
    // is built (the step's tree among it, one node more for its sum), and not counted again.
    budget.spend(tree::monomials_size(&t).2.saturating_add(1))?;
    let next = tree::sum(tree::monomials(&t), t.kind()).tidy(model);
    if next != t {
        t = next;
        steps.push(Step {
            rule: Rule::Distribute,
            form: Form::Tree(t.clone()),
        });
    }
    let mut squares = Vec::new();
    let next = drop_self_crosses(&t, &mut squares).tidy(model);
    if !squares.is_empty() {
        push(&mut steps, budget, Rule::SelfCross(squares), next, &mut t)?;
    }
    steps.push(Step {
        rule: Rule::Collect,
        form: Form::Canonical(derived.full.clone()),
    });
    Ok(steps)
}

/// The mode's steps after the derived form: its zeroes substituted, its truncation.
fn mode_steps(m: &crate::mode::Mode, derived: &Derivation, steps: &mut Vec<Step>) {
    let occurring = derived.full.letters();
    let letters: Vec<Letter> = occurring.iter().copied().filter(|&l| m.zeroes(l)).collect();
    let scalars: Vec<ScalarId> = derived
        .full
        .scalar_symbols()
        .into_iter()
        .filter(|s| m.zero_scalars.contains(s))
        .collect();
    let applied = &derived.applied;
    if !letters.is_empty() || !scalars.is_empty() {
        let mut zeroed = applied.kept.clone();
        zeroed.terms = (zeroed.terms.into_iter())
            .chain(applied.neglected.terms.clone())
            .collect();
        steps.push(Step {
            rule: Rule::Zero {
                mode: m.name.clone(),
                letters,
                scalars,
            },
            form: Form::Canonical(zeroed),
        });
    }
    if !applied.neglected.is_empty() {
        let truncations = m
            .truncations
            .iter()
            .map(|tr| Truncation {
                letters: tr.letters.intersection(&occurring).copied().collect(),
                ..tr.clone()
            })
            .collect();
        steps.push(Step {
            rule: Rule::Truncate {
                mode: m.name.clone(),
                truncations,
                dropped: applied.neglected.clone(),
            },
            form: Form::Canonical(applied.kept.clone()),
        });
    }
}

/// Every composite replaced by its definition, the names recorded in the order met, each with
/// its definition as the step shows it (the composites in it by name: written out in full, a
/// chain of `let`s would hold each definition inside the next).
fn write_out(t: &Tree, names: &mut Vec<(String, Tree)>) -> Tree {
    match t {
        Tree::Composite(name, def) => {
            if !names.iter().any(|(n, _)| n == name) {
                names.push((name.clone(), def.shown()));
            }
            write_out(def, names)
        }
        other => other.map_children(&mut |c| write_out(c, names)),
    }
}

/// The class of a ready derivative `d̃F^order expr`.
fn classify(model: &Model, frame: FrameId, order: u32, expr: &Tree) -> Option<Class> {
    Some(match expr {
        _ if order > 1 => Class::Orders,
        Tree::Sum(_) => Class::Linearity,
        Tree::Mul(..) | Tree::Cross(..) | Tree::Dot(..) => Class::Product,
        Tree::Scalar(_) | Tree::Const(_) => Class::Constant,
        // `tidy` has already written d̃H of an atom at home in H that has a next derivative.
        Tree::Letter(l) if model.symbols.home(*l) == frame => Class::Fixed,
        Tree::Letter(l) => {
            let to = towards(model, frame, model.symbols.home(*l));
            Class::Transport(model.symbols.frame(frame).depth, frame, to)
        }
        Tree::Zero(_)
        | Tree::Composite(..)
        | Tree::Deriv { .. }
        | Tree::Recip(_)
        | Tree::Apply(..)
        | Tree::MassSum { .. }
        | Tree::Poly(_)
        | Tree::Parts(_) => return None,
    })
}

/// The frame adjacent to `from` on the tree path to `home`.
fn towards(model: &Model, from: FrameId, home: FrameId) -> FrameId {
    let frames = &model.symbols;
    let mut f = home;
    while let Some(parent) = frames.frame(f).parent {
        if parent == from {
            return f;
        }
        f = parent;
    }
    frames
        .frame(from)
        .parent
        .expect("a frame that is not an ancestor of another is not the root")
}

/// ω(to/from) for adjacent frames: the child's angular velocity, signed by the direction.
fn relative(model: &Model, from: FrameId, to: FrameId) -> (Letter, i64) {
    let frames = &model.symbols;
    let (child, sign) = if frames.frame(to).parent == Some(from) {
        (to, 1)
    } else {
        (from, -1)
    };
    let omega = frames.frame(child).omega.expect("a child frame turns");
    (frames.letter(omega, 0), sign)
}

fn least_class(model: &Model, t: &Tree) -> Option<Class> {
    match t {
        Tree::Deriv { frame, order, expr } if !expr.has_derivative() => {
            classify(model, *frame, *order, expr)
        }
        other => other
            .children()
            .into_iter()
            .filter_map(|c| least_class(model, c))
            .min(),
    }
}

/// What a step touched, for its description.
#[derive(Default)]
struct Hits {
    orders: Vec<(FrameId, u32)>,
    frames: Vec<FrameId>,
    constants: Vec<Tree>,
    letters: Vec<Letter>,
}

fn note<T: PartialEq>(list: &mut Vec<T>, x: T) {
    if !list.contains(&x) {
        list.push(x);
    }
}

impl Hits {
    fn rule(self, class: Class, model: &Model) -> Rule {
        match class {
            Class::Orders => Rule::Orders(self.orders),
            Class::Linearity => Rule::Linearity(self.frames),
            Class::Product => Rule::Product(self.frames),
            Class::Constant => Rule::Constants(self.constants),
            Class::Fixed => Rule::Fixed(self.letters),
            Class::Transport(_, from, to) => Rule::Transport {
                from,
                to,
                omega: relative(model, from, to),
                atoms: self.letters,
            },
        }
    }
}

/// `t` with every ready derivative of class `class` rewritten by its rule.
fn rewrite(model: &Model, t: &Tree, class: Class, hits: &mut Hits) -> Tree {
    let Tree::Deriv { frame, order, expr } = t else {
        return t.map_children(&mut |c| rewrite(model, c, class, hits));
    };
    if expr.has_derivative() {
        return t.map_children(&mut |c| rewrite(model, c, class, hits));
    }
    if classify(model, *frame, *order, expr) != Some(class) {
        return t.clone();
    }
    let d = |x: &Tree| Tree::Deriv {
        frame: *frame,
        order: 1,
        expr: Box::new(x.clone()),
    };
    let b = |x: Tree| Box::new(x);
    let one = Q::one;
    match (class, &**expr) {
        (Class::Orders, _) => {
            note(&mut hits.orders, (*frame, *order));
            (0..*order).fold((**expr).clone(), |acc, _| d(&acc))
        }
        (Class::Linearity, Tree::Sum(items)) => {
            note(&mut hits.frames, *frame);
            Tree::Sum(items.iter().map(|(q, x)| (*q, d(x))).collect())
        }
        (Class::Product, Tree::Cross(x, y)) | (Class::Product, Tree::Dot(x, y)) => {
            note(&mut hits.frames, *frame);
            let make = if matches!(**expr, Tree::Cross(..)) {
                Tree::Cross
            } else {
                Tree::Dot
            };
            Tree::Sum(vec![
                (one(), make(b(d(x)), y.clone())),
                (one(), make(x.clone(), b(d(y)))),
            ])
        }
        (Class::Product, Tree::Mul(s, x)) => {
            note(&mut hits.frames, *frame);
            Tree::Sum(vec![
                (one(), Tree::Mul(b(d(s)), x.clone())),
                (one(), Tree::Mul(s.clone(), b(d(x)))),
            ])
        }
        (Class::Constant, c) => {
            note(&mut hits.constants, c.clone());
            Tree::Zero(Kind::Scalar)
        }
        (Class::Fixed, Tree::Letter(l)) => {
            note(&mut hits.letters, *l);
            Tree::Zero(Kind::Vector)
        }
        (Class::Transport(_, from, to), x) => {
            if let Tree::Letter(l) = x {
                note(&mut hits.letters, *l);
            }
            let (omega, sign) = relative(model, from, to);
            let moved = Tree::Deriv {
                frame: to,
                order: 1,
                expr: b(x.clone()),
            };
            let transport = Tree::Cross(b(Tree::Letter(omega)), b(x.clone()));
            Tree::Sum(vec![(one(), moved), (Q::from(sign as i128), transport)])
        }
        _ => unreachable!("`classify` matched the class to the operand"),
    }
}

/// `t` with every product containing a × a dropped, the vectors a recorded.
fn drop_self_crosses(t: &Tree, squares: &mut Vec<Tree>) -> Tree {
    let square = |x: &Tree| matches!(x, Tree::Cross(a, b) if a == b);
    let items = match t {
        Tree::Sum(items) => items.clone(),
        other => vec![(Q::one(), other.clone())],
    };
    let mut kept = Vec::new();
    for (q, m) in items {
        if m.any(&square) {
            collect_squares(&m, squares);
        } else {
            kept.push((q, m));
        }
    }
    tree::sum(kept, t.kind())
}

fn collect_squares(t: &Tree, squares: &mut Vec<Tree>) {
    match t {
        Tree::Cross(a, b) if a == b => note(squares, (**a).clone()),
        other => other
            .children()
            .into_iter()
            .for_each(|c| collect_squares(c, squares)),
    }
}
