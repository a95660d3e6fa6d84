//! The unexpanded forms a derivation passes through: expressions with derivatives still applied
//! to sums and products, composites still named, products not yet multiplied out.
//!
//! The arena cannot hold these for the explanation because it interns, and writing a step out
//! means keeping what a person wrote apart from its canonical form (`a × a` stays until the step
//! that says it is zero). Each tree still has a value: [`Tree::expand`] sends it through the
//! engine's own expansion, which is how the tests show that every step keeps the value.

use crate::arena::{Arena, Expanded, ExprId, Kind, Node};
use crate::derive::Differentiator;
use crate::error::DeriveError;
use crate::model::Model;
use crate::poly::{Limits, SFactor, SPoly, VPoly, Q};
use crate::render::Renderer;
use crate::symbols::{FrameId, Letter, ScalarId, TensorLetter};
use num_traits::{One, Zero};
use std::collections::HashMap;

/// An expression as a derivation writes it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Tree {
    /// The zero vector or scalar.
    Zero(Kind),
    /// An input atom.
    Letter(Letter),
    /// A named composite and its definition, shown by name until it is written out.
    Composite(String, Box<Tree>),
    /// A constant scalar symbol (a mass).
    Scalar(ScalarId),
    /// A rational constant standing alone as a scalar (a coefficient of a vector is in a `Sum`).
    Const(Q),
    /// A linear combination of operands of one kind, never empty.
    Sum(Vec<(Q, Tree)>),
    /// A scalar times a scalar or a vector.
    Mul(Box<Tree>, Box<Tree>),
    /// A cross product.
    Cross(Box<Tree>, Box<Tree>),
    /// A dot product.
    Dot(Box<Tree>, Box<Tree>),
    /// The reciprocal of a sum of masses, by its index in the model's table.
    Recip(u32),
    /// A tensor atom applied to a vector.
    Apply(TensorLetter, Box<Tree>),
    /// The sum over the elements of one body (by its index in the model) of a summand.
    MassSum {
        /// The body.
        body: u32,
        /// The summand, in which the element is the body's element letter.
        summand: Box<Tree>,
    },
    /// A canonical form standing as an operand: an expanded summand, a body's reduced part.
    Poly(VPoly),
    /// The parts of one body's sum, added: its sums by degree, then their reductions.
    Parts(Vec<Tree>),
    /// The `order`-th local derivative in `frame`, not yet carried out.
    Deriv {
        /// The frame it is seen from.
        frame: FrameId,
        /// Its order, 1 or more.
        order: u32,
        /// The differentiated expression.
        expr: Box<Tree>,
    },
}

impl Tree {
    /// The tree of an arena expression, as the model writes it: composites named, nested sums
    /// flattened, constant factors written as coefficients.
    pub fn from_arena(model: &Model, id: ExprId) -> Tree {
        convert(&model.arena, &composite_names(model), id, true, false).tidy(model)
    }

    /// The tree of an arena expression for showing it as the model writes it: each composite by
    /// its name only, its definition not converted (a step that writes composites out needs
    /// [`Tree::from_arena`]). Its size is that of the expression's own text, where
    /// [`Tree::from_arena`]'s is that of the expression with every `let` written out, which a
    /// `let` used twice in the next doubles.
    pub fn from_arena_shown(model: &Model, id: ExprId) -> Tree {
        convert(&model.arena, &composite_names(model), id, true, true).tidy(model)
    }

    /// The number of nodes of [`Tree::from_arena`] of `id`, without building it (at most
    /// `u64::MAX`): each arena node counted once for every path to it, as the tree holds it.
    pub(crate) fn written_size(model: &Model, id: ExprId) -> u64 {
        let names = composite_names(model);
        let mut memo = HashMap::new();
        written_size(&model.arena, &names, id, true, &mut memo)
    }

    /// A composite shown by its name only, its definition left out (a zero of its kind): what
    /// a tree that is only rendered needs of it.
    pub fn named(name: &str, kind: Kind) -> Tree {
        Tree::Composite(name.to_owned(), Box::new(Tree::Zero(kind)))
    }

    /// The tree with every composite in it by its name only ([`Tree::named`]), as
    /// [`Tree::from_arena_shown`] converts them: for a tree that is only rendered.
    pub fn shown(&self) -> Tree {
        match self {
            Tree::Composite(name, def) => Tree::named(name, def.kind()),
            other => other.map_children(&mut |c| c.shown()),
        }
    }

    /// The number of nodes, a sum's items and a canonical form's terms among them (at most
    /// `u64::MAX`).
    pub fn size(&self) -> u64 {
        let own = match self {
            Tree::Poly(p) => p.len() as u64,
            _ => 1,
        };
        self.children()
            .into_iter()
            .fold(own, |n, c| n.saturating_add(c.size()))
    }

    /// The tree of an arena expression with sums over bodies, as the model writes it; with
    /// `elements`, the element's position in each summand (its centre plus the element letter)
    /// named `j`, as `sum j in (…)` names it.
    pub fn from_arena_sums(model: &Model, id: ExprId, elements: bool) -> Tree {
        let mut names = composite_names(model);
        for body in model.bodies.iter().filter(|_| elements) {
            let r = model.symbols.letter(body.element, 0);
            let Some(r) = model.arena.find(&Node::Letter(r)) else {
                continue;
            };
            let position = match body.at {
                Some(at) => model.arena.find(&Node::Sum(vec![at, r])),
                None => Some(r),
            };
            if let Some(p) = position {
                names.insert(p, "j");
            }
        }
        convert(&model.arena, &names, id, true, false).tidy(model)
    }

    /// Whether the tree is a vector or a scalar.
    pub fn kind(&self) -> Kind {
        match self {
            Tree::Zero(k) => *k,
            Tree::Composite(_, def) => def.kind(),
            Tree::Letter(_)
            | Tree::Cross(..)
            | Tree::Apply(..)
            | Tree::MassSum { .. }
            | Tree::Parts(_)
            | Tree::Poly(_) => Kind::Vector,
            Tree::Scalar(_) | Tree::Const(_) | Tree::Dot(..) | Tree::Recip(_) => Kind::Scalar,
            Tree::Sum(items) => items[0].1.kind(),
            Tree::Mul(_, x) | Tree::Deriv { expr: x, .. } => x.kind(),
        }
    }

    /// Whether a derivative is still to be carried out somewhere in the tree.
    pub fn has_derivative(&self) -> bool {
        self.any(&|t| matches!(t, Tree::Deriv { .. }))
    }

    /// Whether `pred` holds for this tree or a subtree.
    pub fn any(&self, pred: &dyn Fn(&Tree) -> bool) -> bool {
        pred(self) || self.children().into_iter().any(|c| c.any(pred))
    }

    /// The operands of the tree's top node.
    pub fn children(&self) -> Vec<&Tree> {
        match self {
            Tree::Zero(_)
            | Tree::Letter(_)
            | Tree::Scalar(_)
            | Tree::Const(_)
            | Tree::Recip(_)
            | Tree::Poly(_) => Vec::new(),
            Tree::Composite(_, t)
            | Tree::Deriv { expr: t, .. }
            | Tree::Apply(_, t)
            | Tree::MassSum { summand: t, .. } => vec![t],
            Tree::Sum(items) => items.iter().map(|(_, t)| t).collect(),
            Tree::Parts(items) => items.iter().collect(),
            Tree::Mul(a, b) | Tree::Cross(a, b) | Tree::Dot(a, b) => vec![a, b],
        }
    }

    /// The tree with `f` applied to each child (not to the tree itself).
    pub fn map_children(&self, f: &mut dyn FnMut(&Tree) -> Tree) -> Tree {
        let mut two = |a: &Tree, b: &Tree| (Box::new(f(a)), Box::new(f(b)));
        match self {
            Tree::Zero(_)
            | Tree::Letter(_)
            | Tree::Scalar(_)
            | Tree::Const(_)
            | Tree::Recip(_)
            | Tree::Poly(_) => self.clone(),
            Tree::Apply(t, x) => Tree::Apply(*t, Box::new(f(x))),
            Tree::Parts(items) => Tree::Parts(items.iter().map(&mut *f).collect()),
            Tree::MassSum { body, summand } => Tree::MassSum {
                body: *body,
                summand: Box::new(f(summand)),
            },
            Tree::Mul(a, b) => {
                let (a, b) = two(a, b);
                Tree::Mul(a, b)
            }
            Tree::Cross(a, b) => {
                let (a, b) = two(a, b);
                Tree::Cross(a, b)
            }
            Tree::Dot(a, b) => {
                let (a, b) = two(a, b);
                Tree::Dot(a, b)
            }
            Tree::Composite(n, t) => Tree::Composite(n.clone(), Box::new(f(t))),
            Tree::Sum(items) => Tree::Sum(items.iter().map(|(q, t)| (*q, f(t))).collect()),
            Tree::Deriv { frame, order, expr } => Tree::Deriv {
                frame: *frame,
                order: *order,
                expr: Box::new(f(expr)),
            },
        }
    }

    /// The same value in simpler writing, bottom up: zeros dropped, nested sums flattened, and
    /// d̃H of an atom at home in H written as the next atom (d̃₀(Ω) is the input d̃₀Ω; the two
    /// print alike, so this is notation, not a step).
    pub fn tidy(&self, model: &Model) -> Tree {
        let t = self.map_children(&mut |c| c.tidy(model));
        let zero = Tree::Zero(t.kind());
        let is_zero = |x: &Tree| matches!(x, Tree::Zero(_));
        match t {
            Tree::Mul(ref a, ref b) | Tree::Cross(ref a, ref b) | Tree::Dot(ref a, ref b)
                if is_zero(a) || is_zero(b) =>
            {
                zero
            }
            Tree::Deriv { ref expr, .. } if is_zero(expr) => zero,
            Tree::Deriv {
                frame,
                order: 1,
                ref expr,
            } => match **expr {
                // `explain` derives the equation first, so every order met here is within the
                // limits and `raised` has a next order.
                Tree::Letter(l) if model.symbols.home(l) == frame => match l.raised(1) {
                    Some(next) if model.symbols.exists(next) => Tree::Letter(next),
                    _ => t,
                },
                _ => t,
            },
            Tree::Sum(items) => {
                let mut flat = Vec::new();
                for (q, item) in items {
                    match item {
                        Tree::Zero(_) => {}
                        Tree::Sum(inner) => flat.extend(inner.into_iter().map(|(r, x)| (q * r, x))),
                        other => flat.push((q, other)),
                    }
                }
                match flat.len() {
                    0 => zero,
                    1 if flat[0].0.is_one() => flat.pop().expect("one item").1,
                    _ => Tree::Sum(flat),
                }
            }
            other => other,
        }
    }

    /// The canonical expansion of the tree by the engine (derivatives by its transport theorem).
    pub fn expand(&self, model: &Model) -> Result<Expanded, DeriveError> {
        let limits = model.limits.fresh();
        let diff = Differentiator::new(&model.symbols, limits.clone());
        expand(self, model, &diff, &limits)
    }

    /// The tree rendered; `nested` brackets a sum or a product, as an operand needs.
    pub fn render(&self, r: &Renderer<'_>, nested: bool) -> String {
        let bracket = |s: String| if nested { r.paren(s) } else { s };
        match self {
            Tree::Zero(_) => r.number("0"),
            Tree::Letter(l) => r.letter(*l),
            Tree::Composite(name, _) => r.symbol(name, true),
            Tree::Scalar(s) => r.scalar(*s),
            Tree::Const(q) => r.rational(q),
            Tree::Recip(i) => {
                let masses = &r.recips()[*i as usize].masses;
                let names: Vec<Tree> = masses.iter().map(|&m| Tree::Scalar(m)).collect();
                let sum = Tree::Sum(names.into_iter().map(|m| (Q::one(), m)).collect());
                format!("1/{}", sum.render(r, true))
            }
            Tree::Apply(t, x) => bracket(format!("{} {}", r.tensor_letter(*t), x.render(r, true))),
            Tree::MassSum { body, summand } => {
                let inner = match &**summand {
                    Tree::Sum(_) => true,
                    Tree::Poly(p) => p.len() > 1,
                    _ => false,
                };
                format!(
                    "{}{}",
                    r.sum_over(&r.body_name(*body)),
                    summand.render(r, inner)
                )
            }
            Tree::Poly(p) if p.len() > 1 => bracket(r.display(p)),
            Tree::Parts(items) if items.len() == 1 => items[0].render(r, nested),
            Tree::Parts(items) => {
                let sum = Tree::Sum(items.iter().map(|t| (Q::one(), t.clone())).collect());
                r.paren(sum.render_items(r).concat())
            }
            Tree::Poly(p) => r.display(p),
            Tree::Sum(_) => bracket(self.render_items(r).concat()),
            Tree::Mul(s, x) => bracket(format!("{} {}", s.render(r, true), x.render(r, true))),
            Tree::Cross(a, b) => bracket(format!(
                "{}{}{}",
                a.render(r, true),
                r.cross_op(),
                b.render(r, true)
            )),
            Tree::Dot(a, b) => bracket(format!(
                "{}{}{}",
                a.render(r, true),
                r.dot_op(),
                b.render(r, true)
            )),
            Tree::Deriv { frame, order, expr } => {
                let atom = match **expr {
                    Tree::Letter(l) => l.order() == 0,
                    Tree::Composite(..) | Tree::Scalar(_) => true,
                    _ => false,
                };
                r.derivative(*frame, *order, &expr.render(r, false), atom)
            }
        }
    }

    /// The tree as the items of a sum, each with the sign that joins it to those before: where
    /// a page may break a long line. A tree that is not a sum is one item.
    pub fn render_items(&self, r: &Renderer<'_>) -> Vec<String> {
        match self {
            // An item needs no brackets unless it is a sum (as in the canonical display,
            // `2 Ω × (w₁ × p)`); tidy trees have none, the rules' statements may.
            Tree::Sum(items) => r.signed_items(items.iter().map(|(q, t)| {
                let nested = match t {
                    Tree::Sum(_) | Tree::Parts(_) => true,
                    Tree::Poly(p) => p.len() > 1,
                    _ => false,
                };
                (*q, t.render(r, nested))
            })),
            other => vec![other.render(r, false)],
        }
    }
}

fn composite_names(model: &Model) -> HashMap<ExprId, &str> {
    model
        .composites
        .iter()
        .rev() // the first of two composites with one definition names it
        .map(|c| (c.expr, c.name.as_str()))
        .collect()
}

/// An arena node as a tree; `top` keeps the equation itself from being named as a composite;
/// `shown` leaves a composite's definition out (zero), for a tree that is only rendered.
fn convert(
    arena: &Arena,
    names: &HashMap<ExprId, &str>,
    id: ExprId,
    top: bool,
    shown: bool,
) -> Tree {
    if let (Some(name), false, true) = (names.get(&id), top, shown) {
        return Tree::named(name, arena.kind(id));
    }
    let sub = |i: ExprId| Box::new(convert(arena, names, i, false, shown));
    let tree = match arena.node(id) {
        Node::Letter(l) => Tree::Letter(*l),
        Node::Scalar(s) => Tree::Scalar(*s),
        Node::Const(q) => Tree::Const(*q),
        Node::Sum(items) => Tree::Sum(items.iter().map(|&i| (Q::one(), *sub(i))).collect()),
        Node::Mul(s, x) => match arena.node(*s) {
            Node::Const(q) => Tree::Sum(vec![(*q, *sub(*x))]),
            _ => Tree::Mul(sub(*s), sub(*x)),
        },
        Node::Cross(a, b) => Tree::Cross(sub(*a), sub(*b)),
        Node::Dot(a, b) => Tree::Dot(sub(*a), sub(*b)),
        Node::Deriv { frame, order, expr } => Tree::Deriv {
            frame: *frame,
            order: *order,
            expr: sub(*expr),
        },
        Node::Recip(r) => Tree::Recip(*r),
        Node::Apply { tensor, arg } => Tree::Apply(*tensor, sub(*arg)),
        Node::MassSum { body, summand } => Tree::MassSum {
            body: *body,
            summand: sub(*summand),
        },
    };
    match names.get(&id) {
        Some(name) if !top => Tree::Composite(name.to_string(), Box::new(tree)),
        _ => tree,
    }
}

/// The number of nodes [`convert`] makes of `id` (saturating), memoized by arena node.
fn written_size(
    arena: &Arena,
    names: &HashMap<ExprId, &str>,
    id: ExprId,
    top: bool,
    memo: &mut HashMap<ExprId, u64>,
) -> u64 {
    let named = !top && names.contains_key(&id);
    if let Some(&n) = memo.get(&id) {
        return n.saturating_add(named as u64);
    }
    let mut sub = |i: ExprId| written_size(arena, names, i, false, memo);
    let n = match arena.node(id) {
        Node::Letter(_) | Node::Scalar(_) | Node::Const(_) | Node::Recip(_) => 1,
        Node::Sum(items) => items.iter().fold(1u64, |n, &i| n.saturating_add(sub(i))),
        Node::Mul(s, x) => match arena.node(*s) {
            Node::Const(_) => 1u64.saturating_add(sub(*x)),
            _ => 1u64.saturating_add(sub(*s)).saturating_add(sub(*x)),
        },
        Node::Cross(a, b) | Node::Dot(a, b) => 1u64.saturating_add(sub(*a)).saturating_add(sub(*b)),
        Node::Deriv { expr: x, .. }
        | Node::Apply { arg: x, .. }
        | Node::MassSum { summand: x, .. } => 1u64.saturating_add(sub(*x)),
    };
    memo.insert(id, n);
    n.saturating_add(named as u64)
}

fn expand(
    t: &Tree,
    model: &Model,
    diff: &Differentiator<'_>,
    lim: &Limits,
) -> Result<Expanded, DeriveError> {
    let go = |x: &Tree| expand(x, model, diff, lim);
    let vector = |x: &Tree| match go(x)? {
        Expanded::Vector(v) => Ok(v),
        Expanded::Scalar(_) => unreachable!("the operand is a vector"),
    };
    Ok(match t {
        Tree::Recip(r) => Expanded::Scalar(SPoly::factor(SFactor::Recip(*r))),
        Tree::Apply(tensor, x) => {
            Expanded::Vector(crate::tensor::apply(*tensor, &vector(x)?, lim)?)
        }
        Tree::MassSum { body, summand } => Expanded::Vector(crate::bodies::reduce(
            &model.bodies[*body as usize],
            &vector(summand)?,
            &model.symbols,
            lim,
        )?),
        Tree::Poly(p) => Expanded::Vector(p.clone()),
        Tree::Parts(items) => {
            let mut acc = VPoly::zero();
            for item in items {
                acc.add_scaled(&vector(item)?, &Q::one(), lim)?;
            }
            Expanded::Vector(acc)
        }
        Tree::Zero(Kind::Vector) => Expanded::Vector(VPoly::zero()),
        Tree::Zero(Kind::Scalar) => Expanded::Scalar(SPoly::default()),
        Tree::Letter(l) => Expanded::Vector(VPoly::letter(*l)),
        Tree::Composite(_, def) => go(def)?,
        Tree::Scalar(s) => Expanded::Scalar(SPoly::factor(SFactor::Sym(*s))),
        Tree::Const(q) => Expanded::Scalar(SPoly::constant(*q)),
        Tree::Sum(items) => {
            let mut acc = go(&Tree::Zero(t.kind()))?;
            for (q, item) in items {
                match (&mut acc, go(item)?) {
                    (Expanded::Vector(a), Expanded::Vector(b)) => a.add_scaled(&b, q, lim)?,
                    (Expanded::Scalar(a), Expanded::Scalar(b)) => a.add_scaled(&b, q, lim)?,
                    _ => unreachable!("a sum's operands are of one kind"),
                }
            }
            acc
        }
        Tree::Mul(s, x) => match (go(s)?, go(x)?) {
            (Expanded::Scalar(s), Expanded::Vector(v)) => Expanded::Vector(v.scale(&s, lim)?),
            (Expanded::Scalar(s), Expanded::Scalar(x)) => Expanded::Scalar(s.mul(&x, lim)?),
            _ => unreachable!("the left factor of a product is a scalar"),
        },
        Tree::Cross(a, b) | Tree::Dot(a, b) => match (go(a)?, go(b)?) {
            (Expanded::Vector(a), Expanded::Vector(b)) if matches!(t, Tree::Cross(..)) => {
                Expanded::Vector(a.cross(&b, lim)?)
            }
            (Expanded::Vector(a), Expanded::Vector(b)) => Expanded::Scalar(a.dot(&b, lim)?),
            _ => unreachable!("cross and dot products take vectors"),
        },
        Tree::Deriv { frame, order, expr } => {
            let mut e = go(expr)?;
            for _ in 0..*order {
                e = match e {
                    Expanded::Vector(v) => Expanded::Vector(diff.vector(&v, *frame)?),
                    Expanded::Scalar(s) => Expanded::Scalar(diff.scalar(&s)?),
                };
            }
            e
        }
    })
}

/// A linear combination of `kind`: the zero of that kind when there are no items.
pub fn sum(items: Vec<(Q, Tree)>, kind: Kind) -> Tree {
    if items.is_empty() {
        Tree::Zero(kind)
    } else {
        Tree::Sum(items)
    }
}

/// How many products [`monomials`] gives of `t`, their nodes in all, and the nodes it builds
/// on the way, without building any (saturating). The count of a product of sums is the product
/// of their counts; each product node builds its products from its operands' (so a product
/// nested n deep builds each of its monomials n times, in ever longer prefixes), which is the
/// work that bounds multiplying out. The sum that [`sum`] makes of them is one node more.
pub(crate) fn monomials_size(t: &Tree) -> (u64, u64, u64) {
    let pairs = |a: &Tree, b: &Tree| {
        let ((ca, na, wa), (cb, nb, wb)) = (monomials_size(a), monomials_size(b));
        let count = ca.saturating_mul(cb);
        let nodes = na
            .saturating_mul(cb)
            .saturating_add(nb.saturating_mul(ca))
            .saturating_add(count);
        (count, nodes, wa.saturating_add(wb).saturating_add(nodes))
    };
    match t {
        Tree::Zero(_) => (0, 0, 0),
        Tree::Composite(_, def) => monomials_size(def),
        Tree::Sum(items) => items.iter().fold((0, 0, 0), |(c, n, w), (_, x)| {
            let (cx, nx, wx) = monomials_size(x);
            (
                c.saturating_add(cx),
                n.saturating_add(nx),
                w.saturating_add(wx),
            )
        }),
        Tree::Mul(a, b) | Tree::Cross(a, b) | Tree::Dot(a, b) => pairs(a, b),
        Tree::Const(q) if q.is_zero() => (0, 0, 0),
        other => (1, other.size(), other.size()),
    }
}

/// The tree multiplied out: a sum of coefficient × product of atoms, in the order written.
pub fn monomials(t: &Tree) -> Vec<(Q, Tree)> {
    let pairs = |a: &Tree, b: &Tree, make: fn(Box<Tree>, Box<Tree>) -> Tree| {
        let mut out = Vec::new();
        // Once, not once for each monomial of `a`: in a right-nested product that would cost
        // the depth once more at every level.
        let right = monomials(b);
        for (qa, ma) in monomials(a) {
            for (qb, mb) in &right {
                // A constant factor of a product is a coefficient.
                let (q, m) = match ma {
                    Tree::Const(c) => (qa * qb * c, mb.clone()),
                    _ => (qa * qb, make(Box::new(ma.clone()), Box::new(mb.clone()))),
                };
                out.push((q, m));
            }
        }
        out
    };
    match t {
        Tree::Zero(_) => Vec::new(),
        Tree::Composite(_, def) => monomials(def),
        Tree::Sum(items) => items
            .iter()
            .flat_map(|(q, x)| monomials(x).into_iter().map(move |(r, m)| (*q * r, m)))
            .collect(),
        Tree::Mul(a, b) => pairs(a, b, Tree::Mul),
        Tree::Cross(a, b) => pairs(a, b, Tree::Cross),
        Tree::Dot(a, b) => pairs(a, b, Tree::Dot),
        Tree::Const(q) if q.is_zero() => Vec::new(),
        other => vec![(Q::one(), other.clone())],
    }
}
