//! The hash-consed expression arena: expressions as written, before expansion.
//!
//! Nodes are interned once (`nodes` and `memo`), children refer to earlier entries, so equal
//! subexpressions share one [`ExprId`] and their expansion is computed once.

use crate::bodies::Body;
use crate::derive::Differentiator;
use crate::error::DeriveError;
use crate::poly::{Limits, SFactor, SPoly, VPoly, Q};
use crate::recip::{self, Recip};
use crate::symbols::{FrameId, Letter, ScalarId, Symbols, TensorLetter};
use num_traits::One;
use std::collections::HashMap;
use std::rc::Rc;

/// The stack left below which the expander moves on to a new segment: more than one level of it
/// takes in a debug build (about 7 KiB), with room for what it calls.
pub(crate) const STACK_RED_ZONE: usize = 256 * 1024;
/// The size of each segment the expander's stack grows by.
pub(crate) const STACK_SEGMENT: usize = 4 * 1024 * 1024;

/// An interned expression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ExprId(u32);

/// Whether an expression is a vector or a scalar.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// A 3-vector.
    Vector,
    /// A scalar.
    Scalar,
}

/// One expression node; children are earlier nodes of the same arena.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Node {
    /// An input atom.
    Letter(Letter),
    /// A scalar symbol.
    Scalar(ScalarId),
    /// An exact rational constant.
    Const(Q),
    /// A sum of operands of one kind.
    Sum(Vec<ExprId>),
    /// A scalar times a scalar or a vector.
    Mul(ExprId, ExprId),
    /// The cross product of two vectors.
    Cross(ExprId, ExprId),
    /// The dot product of two vectors.
    Dot(ExprId, ExprId),
    /// The reciprocal of a sum of masses, by its index in the model's table.
    Recip(u32),
    /// A tensor atom applied to a vector expression.
    Apply {
        /// The tensor atom.
        tensor: TensorLetter,
        /// The vector it is applied to.
        arg: ExprId,
    },
    /// The sum over the elements of one body of a summand in which the element is the body's
    /// element letter and its mass the model's element-mass symbol.
    MassSum {
        /// The body, by its index in the model.
        body: u32,
        /// The summand.
        summand: ExprId,
    },
    /// The `order`-th local derivative in `frame`.
    Deriv {
        /// The frame the derivative is seen from.
        frame: FrameId,
        /// The order, 1 or more.
        order: u32,
        /// The differentiated expression.
        expr: ExprId,
    },
}

impl Node {
    /// The node's operands, in order.
    pub fn children(&self) -> impl Iterator<Item = ExprId> + '_ {
        let (list, pair): (&[ExprId], [Option<ExprId>; 2]) = match self {
            Node::Letter(_) | Node::Scalar(_) | Node::Const(_) | Node::Recip(_) => (&[], [None; 2]),
            Node::Sum(items) => (items, [None; 2]),
            Node::Mul(a, b) | Node::Cross(a, b) | Node::Dot(a, b) => (&[], [Some(*a), Some(*b)]),
            Node::Apply { arg, .. } => (&[], [Some(*arg), None]),
            Node::MassSum { summand, .. } => (&[], [Some(*summand), None]),
            Node::Deriv { expr, .. } => (&[], [Some(*expr), None]),
        };
        list.iter().copied().chain(pair.into_iter().flatten())
    }
}

/// The expansion of an expression: a canonical polynomial of its kind.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Expanded {
    /// A vector polynomial.
    Vector(VPoly),
    /// A scalar polynomial.
    Scalar(SPoly),
}

/// A type error found while building a node: what the operator needed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KindError(pub &'static str);

/// The arena of interned expressions.
#[derive(Debug, Clone, Default)]
pub struct Arena {
    nodes: Vec<(Node, Kind)>,
    /// The depth of each node's tree: 1 for an atom, one more than its deepest child otherwise.
    depths: Vec<u32>,
    memo: HashMap<Node, ExprId>,
    /// Nodes the expander expands in place of others, equal to them by an exact rule.
    equivalents: HashMap<ExprId, ExprId>,
    /// Further exact forms of an expression, which a reader may lower in its place (a sum over
    /// bodies body by body, [`crate::bodies`]).
    per_body: HashMap<ExprId, ExprId>,
}

impl Arena {
    /// The node behind an id.
    pub fn node(&self, id: ExprId) -> &Node {
        &self.nodes[id.0 as usize].0
    }

    /// The kind of an expression.
    pub fn kind(&self, id: ExprId) -> Kind {
        self.nodes[id.0 as usize].1
    }

    /// The depth of an expression's tree, its named composites expanded: 1 for an atom, one more
    /// than its deepest child otherwise. Every pass over the arena recurses this deep.
    pub fn depth(&self, id: ExprId) -> u32 {
        self.depths[id.0 as usize]
    }

    /// The distinct expressions under `id`, itself included, each once, in the order a walk
    /// from the first operand meets them. An expression is a DAG: a `let` that the next uses
    /// twice is one node reached two ways, so a walk that visits every path is exponential in a
    /// chain of such `let`s, where this visits each node once.
    pub fn under(&self, id: ExprId) -> Vec<ExprId> {
        let mut seen = std::collections::HashSet::new();
        let (mut out, mut stack) = (Vec::new(), vec![id]);
        while let Some(next) = stack.pop() {
            if seen.insert(next) {
                out.push(next);
                let children: Vec<ExprId> = self.node(next).children().collect();
                stack.extend(children.into_iter().rev());
            }
        }
        out
    }

    /// Whether `pred` holds for `id` or an expression under it (each visited once, [`Arena::under`]).
    pub fn any(&self, id: ExprId, pred: impl Fn(&Node) -> bool) -> bool {
        self.under(id).into_iter().any(|i| pred(self.node(i)))
    }

    /// The number of distinct nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Records `equivalent` as equal to `id` by an exact rule (a sum over bodies split by
    /// linearity, [`crate::bodies`]), for the expander to expand in its place. Explanations,
    /// audits and renderings see `id` as written; the structured lowering of the kernels reads
    /// this form or the body-by-body one ([`Self::set_per_body`]).
    pub fn set_equivalent(&mut self, id: ExprId, equivalent: ExprId) {
        self.equivalents.insert(id, equivalent);
    }

    /// What the expander expands for `id`: its recorded equivalent, or `id` itself.
    pub fn resolve(&self, id: ExprId) -> ExprId {
        if self.equivalents.is_empty() {
            return id;
        }
        self.equivalents.get(&id).copied().unwrap_or(id)
    }

    /// Records `form` as equal to the sum over bodies `id`, written body by body: each body's
    /// summand at its centre times its mass, and the rest of it reduced to its second moments
    /// ([`crate::bodies`]); equal to `id`'s canonical form once both are reduced by the
    /// reciprocals' rules (the split form is reached with μ (Σ m) = 1 applied on the way). The expander expands [`Self::resolve`]'s form; a lowering that
    /// evaluates the bodies one by one may take this one.
    pub fn set_per_body(&mut self, id: ExprId, form: ExprId) {
        self.per_body.insert(id, form);
    }

    /// Whether any sum over bodies has a body-by-body form ([`Self::set_per_body`]).
    pub fn has_per_body(&self) -> bool {
        !self.per_body.is_empty()
    }

    /// The body-by-body form of `id` ([`Self::set_per_body`]), or [`Self::resolve`]'s.
    pub fn resolve_per_body(&self, id: ExprId) -> ExprId {
        self.per_body
            .get(&id)
            .copied()
            .unwrap_or_else(|| self.resolve(id))
    }

    /// The id of `node`, if the arena holds it.
    pub fn find(&self, node: &Node) -> Option<ExprId> {
        self.memo.get(node).copied()
    }

    fn intern(&mut self, node: Node, kind: Kind) -> ExprId {
        if let Some(&id) = self.memo.get(&node) {
            return id;
        }
        let id = ExprId(self.nodes.len() as u32);
        let depth = node.children().map(|c| self.depth(c)).max().unwrap_or(0) + 1;
        self.depths.push(depth);
        self.nodes.push((node.clone(), kind));
        self.memo.insert(node, id);
        id
    }

    /// An input atom.
    pub fn letter(&mut self, l: Letter) -> ExprId {
        self.intern(Node::Letter(l), Kind::Vector)
    }

    /// A scalar symbol.
    pub fn scalar(&mut self, s: ScalarId) -> ExprId {
        self.intern(Node::Scalar(s), Kind::Scalar)
    }

    /// A rational constant.
    pub fn constant(&mut self, q: Q) -> ExprId {
        self.intern(Node::Const(q), Kind::Scalar)
    }

    /// `a + b + …`, all of one kind.
    pub fn sum(&mut self, items: Vec<ExprId>) -> Result<ExprId, KindError> {
        let kind = items
            .first()
            .map(|&i| self.kind(i))
            .ok_or(KindError("a sum needs at least one operand"))?;
        if items.iter().any(|&i| self.kind(i) != kind) {
            return Err(KindError("cannot add a vector and a scalar"));
        }
        Ok(self.intern(Node::Sum(items), kind))
    }

    /// `s · x` for a scalar `s`; either operand may be the scalar.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> Result<ExprId, KindError> {
        match (self.kind(a), self.kind(b)) {
            (Kind::Vector, Kind::Vector) => Err(KindError(
                "`*` needs a scalar on one side: use `^` for the cross product or `dot(a, b)`",
            )),
            (Kind::Vector, Kind::Scalar) => Ok(self.intern(Node::Mul(b, a), Kind::Vector)),
            (Kind::Scalar, kind) => Ok(self.intern(Node::Mul(a, b), kind)),
        }
    }

    /// `a × b`.
    pub fn cross(&mut self, a: ExprId, b: ExprId) -> Result<ExprId, KindError> {
        if self.kind(a) != Kind::Vector || self.kind(b) != Kind::Vector {
            return Err(KindError(
                "`^` (cross product) needs a vector on both sides",
            ));
        }
        Ok(self.intern(Node::Cross(a, b), Kind::Vector))
    }

    /// `a · b`.
    pub fn dot(&mut self, a: ExprId, b: ExprId) -> Result<ExprId, KindError> {
        if self.kind(a) != Kind::Vector || self.kind(b) != Kind::Vector {
            return Err(KindError("`dot` needs a vector on both sides"));
        }
        Ok(self.intern(Node::Dot(a, b), Kind::Scalar))
    }

    /// The reciprocal of the sum of masses with index `r`.
    pub fn recip(&mut self, r: u32) -> ExprId {
        self.intern(Node::Recip(r), Kind::Scalar)
    }

    /// The sum over the elements of body `body` of the vector `summand`.
    pub fn mass_sum(&mut self, body: u32, summand: ExprId) -> Result<ExprId, KindError> {
        if self.kind(summand) != Kind::Vector {
            return Err(KindError("the summand of `sum` must be a vector"));
        }
        Ok(self.intern(Node::MassSum { body, summand }, Kind::Vector))
    }

    /// The tensor atom `tensor` applied to the vector `arg`.
    pub fn apply(&mut self, tensor: TensorLetter, arg: ExprId) -> Result<ExprId, KindError> {
        if self.kind(arg) != Kind::Vector {
            return Err(KindError("a tensor applies to a vector, this is a scalar"));
        }
        Ok(self.intern(Node::Apply { tensor, arg }, Kind::Vector))
    }

    /// The `order`-th local derivative of `expr` in `frame`.
    pub fn deriv(&mut self, frame: FrameId, order: u32, expr: ExprId) -> ExprId {
        let kind = self.kind(expr);
        self.intern(Node::Deriv { frame, order, expr }, kind)
    }
}

/// Expands arena expressions into canonical polynomials, remembering every expansion.
pub struct Expander<'a> {
    arena: &'a Arena,
    symbols: &'a Symbols,
    bodies: &'a [Body],
    recips: &'a [Recip],
    diff: Differentiator<'a>,
    limits: Limits,
    // Shared, so that a subexpression used in many places is not copied at each use.
    memo: HashMap<ExprId, Rc<Expanded>>,
}

impl<'a> Expander<'a> {
    /// An expander over one model's arena and symbols.
    pub fn new(arena: &'a Arena, symbols: &'a Symbols, bodies: &'a [Body], limits: Limits) -> Self {
        Expander {
            arena,
            symbols,
            bodies,
            recips: &[],
            diff: Differentiator::new(symbols, limits.clone()),
            limits,
            memo: HashMap::new(),
        }
    }

    /// The same expander, told the model's reciprocals of masses, so that a vector multiplied by
    /// the total of a reciprocal's masses has μ (Σ m) = 1 applied on the way
    /// ([`recip::times_total`]); the model normalises its forms by the reciprocals' rules in the
    /// end either way.
    pub fn with_recips(mut self, recips: &'a [Recip]) -> Self {
        self.recips = recips;
        self
    }

    /// The canonical expansion of `id`.
    pub fn expand(&mut self, id: ExprId) -> Result<Expanded, DeriveError> {
        Ok(Rc::unwrap_or_clone(self.shared(id)?))
    }

    /// The canonical expansion of `id`, shared with the memo.
    fn shared(&mut self, id: ExprId) -> Result<Rc<Expanded>, DeriveError> {
        let id = self.arena.resolve(id);
        if let Some(e) = self.memo.get(&id) {
            return Ok(Rc::clone(e));
        }
        // The expansion recurses once a level of the expression: on a stack grown where it runs
        // low (`STACK_RED_ZONE`), so that no thread's stack bounds the depth (the model's
        // `MAX_TREE_DEPTH` does).
        let out = Rc::new(stacker::maybe_grow(STACK_RED_ZONE, STACK_SEGMENT, || {
            self.expand_node(id)
        })?);
        self.memo.insert(id, Rc::clone(&out));
        Ok(out)
    }

    /// The canonical expansion of a vector expression, for an expander used once (as
    /// `Model::expand` uses it): the result is not remembered, which saves copying the largest
    /// form of the derivation.
    pub fn into_vector(mut self, id: ExprId) -> Result<VPoly, DeriveError> {
        let id = self.arena.resolve(id);
        Ok(vector(match self.memo.remove(&id) {
            Some(e) => Rc::unwrap_or_clone(e),
            None => self.expand_node(id)?,
        }))
    }

    /// The expansion of `id` from its children's, which are remembered.
    fn expand_node(&mut self, id: ExprId) -> Result<Expanded, DeriveError> {
        let limits = self.limits.clone();
        let lim = &limits;
        let out = match self.arena.node(id).clone() {
            Node::Letter(l) => Expanded::Vector(VPoly::letter(l)),
            Node::Scalar(s) => Expanded::Scalar(SPoly::factor(SFactor::Sym(s))),
            Node::Const(q) => Expanded::Scalar(SPoly::constant(q)),
            Node::Recip(r) => Expanded::Scalar(SPoly::factor(SFactor::Recip(r))),
            Node::MassSum { body, summand } => {
                let summand = self.shared(summand)?;
                let body = &self.bodies[body as usize];
                Expanded::Vector(crate::bodies::reduce(
                    body,
                    as_vector(&summand),
                    self.symbols,
                    lim,
                )?)
            }
            Node::Apply { tensor, arg } => {
                let arg = self.shared(arg)?;
                Expanded::Vector(crate::tensor::apply(tensor, as_vector(&arg), lim)?)
            }
            Node::Sum(items) => {
                let mut parts = Vec::with_capacity(items.len());
                for i in items {
                    parts.push(self.shared(i)?);
                }
                match self.arena.kind(id) {
                    Kind::Vector => {
                        let parts: Vec<&VPoly> = parts.iter().map(|p| as_vector(p)).collect();
                        Expanded::Vector(VPoly::sum(&parts, lim)?)
                    }
                    Kind::Scalar => {
                        let mut acc = SPoly::default();
                        for p in &parts {
                            acc.add_scaled(as_scalar(p), &Q::one(), lim)?;
                        }
                        Expanded::Scalar(acc)
                    }
                }
            }
            Node::Mul(s, x) => {
                let s = self.shared(s)?;
                match &*self.shared(x)? {
                    Expanded::Vector(v) => {
                        let s = as_scalar(&s);
                        Expanded::Vector(match recip::total_of(s, self.recips) {
                            Some(r) => recip::times_total(r, &self.recips[r as usize], v, lim)?,
                            None => v.scale(s, lim)?,
                        })
                    }
                    Expanded::Scalar(t) => Expanded::Scalar(as_scalar(&s).mul(t, lim)?),
                }
            }
            Node::Cross(a, b) => {
                let (a, b) = (self.shared(a)?, self.shared(b)?);
                Expanded::Vector(as_vector(&a).cross(as_vector(&b), lim)?)
            }
            Node::Dot(a, b) => {
                let (a, b) = (self.shared(a)?, self.shared(b)?);
                Expanded::Scalar(as_vector(&a).dot(as_vector(&b), lim)?)
            }
            Node::Deriv { frame, order, expr } => {
                if order > lim.order_limit {
                    return Err(DeriveError::OrderLimit {
                        limit: lim.order_limit,
                        order,
                    });
                }
                let first = self.shared(expr)?;
                if order == 0 {
                    return Ok(Rc::unwrap_or_clone(first));
                }
                let mut e = match &*first {
                    Expanded::Vector(v) => Expanded::Vector(self.diff.vector(v, frame)?),
                    Expanded::Scalar(s) => Expanded::Scalar(self.diff.scalar(s)?),
                };
                for _ in 1..order {
                    e = match e {
                        Expanded::Vector(v) => Expanded::Vector(self.diff.vector(&v, frame)?),
                        Expanded::Scalar(s) => Expanded::Scalar(self.diff.scalar(&s)?),
                    };
                }
                e
            }
        };
        Ok(out)
    }

    /// The canonical expansion of a vector expression.
    pub fn expand_vector(&mut self, id: ExprId) -> Result<VPoly, DeriveError> {
        Ok(vector(self.expand(id)?))
    }
}

// The arena's constructors check kinds, so a vector node always expands to a vector polynomial.
fn vector(e: Expanded) -> VPoly {
    match e {
        Expanded::Vector(v) => v,
        Expanded::Scalar(_) => unreachable!("kind-checked: a vector node expands to a vector"),
    }
}

fn as_vector(e: &Expanded) -> &VPoly {
    match e {
        Expanded::Vector(v) => v,
        Expanded::Scalar(_) => unreachable!("kind-checked: a vector node expands to a vector"),
    }
}

fn as_scalar(e: &Expanded) -> &SPoly {
    match e {
        Expanded::Scalar(s) => s,
        Expanded::Vector(_) => unreachable!("kind-checked: a scalar node expands to a scalar"),
    }
}
