//! Local derivatives by the chain's structure.
//!
//! d̃F^n of an expression linear in the letters (a sum of letters with constant scalar
//! coefficients: a chain of segments, a centre of mass) is lowered by the rule the engine's
//! differentiator applies to a letter (`dtilde_symbolic::derive`): seen from F,
//! d/dt (d̃H^m v) = d̃H^(m+1) v + ω(H/F) × d̃H^m v, once for all the letters of one home frame H,
//! d̃F p = p⁺ + Σ_H ω(H/F) × p_H, and again for higher orders by Leibniz' rule (with binomial
//! coefficients). Frames whose angular velocities are the same node under the mode (every link
//! of an arm the mode holds fixed) are one group. The relative angular velocity is built frame
//! by frame down the tree, ω(H/F) = ω(P/F) + w_H, and so are its derivatives, each once for all
//! that need it. For a chain of links this is the recursion a person writes by hand:
//! ωₖ = ωₖ₋₁ + wₖ, αₖ = αₖ₋₁ + d̃wₖ + ωₖ₋₁ × wₖ (wₖ × wₖ is never formed: a letter's transport
//! leaves the letter out of ω, for every order), and the segments fixed in link k accelerate as
//! αₖ × p_k + ωₖ × (ωₖ × p_k), with p_k their sum, computed once for every body they reach.
//! Sums, constant multiples and cross products of other expressions are lowered by linearity
//! and the product rule down to linear ones.
//!
//! The mode acts on the letters, which is where it acts on the expanded form: its zero
//! assumptions substitute zero for letters, so they commute with the sums and products above.
//! Values are graded by degree as in the rest of the lowering. Every derivative here is taken of
//! a linear form, never of a truncated value, and a product's degree is the sum of its factors',
//! so the parts kept are the truncation of the expansion.

use super::{join, Graded, Lowering};
use crate::vector::{VDag, VId};
use dtilde_symbolic::arena::{Kind, Node};
use dtilde_symbolic::mode::degree;
use dtilde_symbolic::poly::{SFactor, Term, VPoly, Q};
use dtilde_symbolic::symbols::{FrameId, Letter};
use dtilde_symbolic::syntax::Motion;
use dtilde_symbolic::ExprId;
use num_traits::One;
use rustc_hash::FxHashMap;
use std::collections::BTreeMap;

/// Which linear forms a derivative is taken of as one: the choice between sharing each letter's
/// derivative among every form that holds it and transporting the letters of one frame together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grouping {
    /// None: a derivative is expanded whole.
    Expanded,
    /// Each letter alone: its derivatives are shared by every form that holds it.
    Letters,
    /// Every linear form as one, its letters grouped by their frames' angular velocities.
    Forms,
}

impl Grouping {
    /// Every grouping, each a lowering a kernel may be emitted from.
    pub const ALL: [Grouping; 3] = [Grouping::Letters, Grouping::Forms, Grouping::Expanded];
}

/// A linear form's terms, as a memo's key.
type Key = Vec<(Term, Q)>;

/// What the derivatives lowered so far are, each computed once.
#[derive(Default)]
pub(super) struct Memo {
    /// Whether an expression's derivatives in a frame can be lowered here.
    derivable: FxHashMap<(ExprId, FrameId), bool>,
    /// d̃F^n of an expression.
    exprs: FxHashMap<(ExprId, FrameId, u32), Graded>,
    /// d̃F^n of a linear form.
    linear: FxHashMap<(Key, FrameId, u32), Graded>,
    /// d̃F^n of ω(H/F), less one letter of it (whose cross product with itself vanishes).
    omegas: FxHashMap<(FrameId, FrameId, u32, Option<Letter>), Graded>,
}

/// A linear form as a sum over its letters, each letter once times the sum of its coefficients
/// (Σ m_B over the bodies a segment reaches is summed before it multiplies the segment).
fn by_letter(dag: &mut VDag, p: &VPoly) -> VId {
    let mut letters: BTreeMap<Letter, Vec<(Vec<SFactor>, Q)>> = BTreeMap::new();
    for (t, q) in &p.terms {
        letters
            .entry(t.word[0])
            .or_default()
            .push((t.scalar.clone(), *q));
    }
    let mut items = Vec::with_capacity(letters.len());
    for (l, monomials) in letters {
        let x = dag.build(&VPoly::letter(l), true);
        match monomials.as_slice() {
            [(m, q)] if m.is_empty() => items.push((*q, x)),
            _ => {
                let (constant, monomials): (Vec<_>, Vec<_>) =
                    monomials.into_iter().partition(|(m, _)| m.is_empty());
                items.extend(constant.into_iter().map(|(_, q)| (q, x)));
                if !monomials.is_empty() {
                    items.push((Q::one(), dag.poly(monomials, x)));
                }
            }
        }
    }
    dag.lin(items)
}

/// The binomial coefficient C(n, k).
fn binomial(n: u32, k: u32) -> Q {
    let mut c: i128 = 1;
    for i in 0..k {
        c = c * i128::from(n - i) / i128::from(i + 1);
    }
    Q::from(c)
}

impl Lowering<'_> {
    /// Whether d̃F^n of `id` can be lowered by its structure: it is linear in the letters, or
    /// made of such parts by sums, cross products, multiples by constant scalars (symbols,
    /// reciprocals) and local derivatives seen from the same frame.
    pub(super) fn derivable(&mut self, id: ExprId, frame: FrameId) -> bool {
        let id = self.resolve(id);
        if let Some(&b) = self.derivs.derivable.get(&(id, frame)) {
            return b;
        }
        if self.grouping == Grouping::Expanded {
            return false;
        }
        let b = self.linear(id).is_some()
            || match self.model.arena.node(id).clone() {
                Node::Sum(items) => items.iter().all(|&i| self.derivable(i, frame)),
                Node::Cross(a, b) => self.derivable(a, frame) && self.derivable(b, frame),
                Node::Mul(s, x) => {
                    self.model.arena.kind(x) == Kind::Vector
                        && matches!(self.scalar(s), Some(Some(_)))
                        && self.derivable(x, frame)
                }
                Node::Deriv { frame: g, expr, .. } => g == frame && self.derivable(expr, frame),
                _ => false,
            };
        self.derivs.derivable.insert((id, frame), b);
        b
    }

    /// The expansion of `id` where it is linear in letters that are no applied tensors, with
    /// constant scalar coefficients (symbols and reciprocals); the terms the mode's zero scalars
    /// zero are left out.
    fn linear(&mut self, id: ExprId) -> Option<VPoly> {
        if self.model.arena.kind(id) != Kind::Vector {
            return None;
        }
        let letter = |i: ExprId| matches!(self.model.arena.node(i), Node::Letter(_));
        let allowed = match self.grouping {
            Grouping::Letters => letter(id),
            Grouping::Forms => true,
            Grouping::Expanded => false,
        };
        if !allowed {
            return None;
        }
        let p = self.expander.expand_vector(id).ok()?;
        let mut out = VPoly::zero();
        for (t, q) in &p.terms {
            let [l] = t.word.as_slice() else { return None };
            if l.application().is_some() {
                return None;
            }
            let mut zero = false;
            for f in &t.scalar {
                match *f {
                    SFactor::Sym(s) => zero |= self.mode.zero_scalars.contains(&s),
                    SFactor::Recip(_) => {}
                    _ => return None,
                }
            }
            if !zero {
                out.terms.insert(t.clone(), *q);
            }
        }
        Some(out)
    }

    /// d̃F^n of `id`, which [`Self::derivable`] accepts; `None` where a letter would pass the
    /// order limit (the canonical kernel reports it).
    pub(super) fn deriv(
        &mut self,
        dag: &mut VDag,
        frame: FrameId,
        n: u32,
        id: ExprId,
    ) -> Option<Graded> {
        if n == 0 {
            return self.graded(dag, id);
        }
        let id = self.resolve(id);
        if let Some(g) = self.derivs.exprs.get(&(id, frame, n)) {
            return Some(g.clone());
        }
        let g = if let Some(p) = self.linear(id) {
            self.deriv_linear(dag, &p, frame, n)?
        } else {
            match self.model.arena.node(id).clone() {
                Node::Sum(items) => {
                    let mut parts = Vec::with_capacity(items.len());
                    for i in items {
                        parts.push((Q::one(), self.deriv(dag, frame, n, i)?));
                    }
                    self.combine(dag, parts)
                }
                Node::Cross(a, b) => {
                    let mut parts = Vec::new();
                    for k in 0..=n {
                        let x = self.deriv(dag, frame, k, a)?;
                        let y = self.deriv(dag, frame, n - k, b)?;
                        parts.push((binomial(n, k), self.cross(dag, &x, &y)));
                    }
                    self.combine(dag, parts)
                }
                Node::Mul(s, x) => {
                    let Some(Some(monomials)) = self.scalar(s) else {
                        return None;
                    };
                    let x = self.deriv(dag, frame, n, x)?;
                    self.scaled(dag, monomials, &x)
                }
                Node::Deriv {
                    frame: g,
                    order,
                    expr,
                } if g == frame => self.deriv(dag, frame, n + order, expr)?,
                _ => return None,
            }
        };
        self.derivs.exprs.insert((id, frame, n), g.clone());
        Some(g)
    }

    /// d̃F^n of the linear form `p`: `p` itself under the mode for n = 0, else the next
    /// derivatives in the letters' home frames plus, for each group of letters whose frames turn
    /// with the same ω(H/F), Σₖ C(n−1, k) (d̃F^k ω(H/F)) × (d̃F^(n−1−k) p_H).
    pub(super) fn deriv_linear(
        &mut self,
        dag: &mut VDag,
        p: &VPoly,
        frame: FrameId,
        n: u32,
    ) -> Option<Graded> {
        if p.is_empty() {
            return Some(vec![None; self.degrees()]);
        }
        let key: Key = p.terms.iter().map(|(t, q)| (t.clone(), *q)).collect();
        let key = (key, frame, n);
        if let Some(g) = self.derivs.linear.get(&key) {
            return Some(g.clone());
        }
        let g = if n == 0 {
            self.seen.extend(p.letters());
            let kept = self.mode.apply(p).kept;
            let mut parts = vec![VPoly::zero(); self.degrees()];
            for (term, q) in &kept.terms {
                let d = self.truncation.map_or(0, |t| degree(term, t) as usize);
                parts[d].terms.insert(term.clone(), *q);
            }
            parts
                .into_iter()
                .map(|p| (!p.is_empty()).then(|| by_letter(dag, &p)))
                .collect()
        } else {
            let symbols = &self.model.symbols;
            let lim = &self.model.limits;
            let mut next = VPoly::zero();
            let mut groups: BTreeMap<(FrameId, Option<Letter>), VPoly> = BTreeMap::new();
            for (t, q) in &p.terms {
                let l = t.word[0];
                if symbols.vector(l.vector()).motion == Motion::Moves {
                    if u32::from(l.order()) + 1 > lim.order_limit {
                        return None;
                    }
                    let mut raised = t.clone();
                    raised.word[0] = l.raised(1)?;
                    next.terms.insert(raised, *q);
                }
                let home = symbols.home(l);
                let less = symbols
                    .relative_omega(home, frame)
                    .iter()
                    .any(|(w, _)| *w == l)
                    .then_some(l);
                groups
                    .entry((home, less))
                    .or_default()
                    .terms
                    .insert(t.clone(), *q);
            }
            let mut parts = vec![(Q::one(), self.deriv_linear(dag, &next, frame, n - 1)?)];
            for k in 0..n {
                let mut merged: Vec<(Graded, VPoly)> = Vec::new();
                for ((home, less), part) in &groups {
                    let w = self.omega(dag, *home, frame, k, *less)?;
                    if w.iter().all(Option::is_none) {
                        continue;
                    }
                    match merged.iter_mut().find(|(g, _)| *g == w) {
                        Some((_, sum)) => {
                            sum.add_scaled(part, &Q::one(), &self.model.limits).ok()?
                        }
                        None => merged.push((w, part.clone())),
                    }
                }
                for (w, part) in merged {
                    let x = self.deriv_linear(dag, &part, frame, n - 1 - k)?;
                    parts.push((binomial(n - 1, k), self.cross(dag, &w, &x)));
                }
            }
            self.combine(dag, parts)
        };
        self.derivs.linear.insert(key, g.clone());
        Some(g)
    }

    /// d̃F^k of ω(H/F), without the letter `less` where it is one of its terms.
    pub(super) fn omega(
        &mut self,
        dag: &mut VDag,
        of: FrameId,
        from: FrameId,
        k: u32,
        less: Option<Letter>,
    ) -> Option<Graded> {
        let symbols = &self.model.symbols;
        let path = symbols.relative_omega(of, from);
        let less = less.filter(|e| path.iter().any(|(l, _)| l == e));
        let key = (of, from, k, less);
        if let Some(g) = self.derivs.omegas.get(&key) {
            return Some(g.clone());
        }
        let mut parts = Vec::new();
        if of != from && self.is_ancestor(from, of) {
            // Down the tree: ω(H/F) = ω(P/F) + w_H.
            let f = symbols.frame(of);
            let parent = f.parent.expect("a frame below another has a parent");
            let own = f.omega.map(|v| symbols.letter(v, 0));
            let up = self.omega(dag, parent, from, k, less.filter(|e| Some(*e) != own))?;
            parts.push((Q::one(), up));
            if let Some(w) = own.filter(|w| Some(*w) != less) {
                let w = self.deriv_linear(dag, &VPoly::letter(w), from, k)?;
                parts.push((Q::one(), w));
            }
        } else {
            for (w, sign) in path {
                if Some(w) != less {
                    let w = self.deriv_linear(dag, &VPoly::letter(w), from, k)?;
                    parts.push((Q::from(sign as i128), w));
                }
            }
        }
        let g = self.combine(dag, parts);
        self.derivs.omegas.insert(key, g.clone());
        Some(g)
    }

    /// Whether `a` is `b` or one of its ancestors.
    fn is_ancestor(&self, a: FrameId, b: FrameId) -> bool {
        let mut f = Some(b);
        while let Some(x) = f {
            if x == a {
                return true;
            }
            f = self.model.symbols.frame(x).parent;
        }
        false
    }

    /// `Σ q · x` of graded values.
    fn combine(&mut self, dag: &mut VDag, parts: Vec<(Q, Graded)>) -> Graded {
        let mut by: Vec<Vec<(Q, VId)>> = vec![Vec::new(); self.degrees()];
        for (q, g) in parts {
            for (d, v) in g.into_iter().enumerate() {
                by[d].extend(v.map(|v| (q, v)));
            }
        }
        join(dag, by)
    }

    /// `a × b` of graded values, below the truncation's degree.
    pub(super) fn cross(&mut self, dag: &mut VDag, a: &Graded, b: &Graded) -> Graded {
        let n = self.degrees();
        let mut by: Vec<Vec<(Q, VId)>> = vec![Vec::new(); n];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate().take(n - i) {
                if let (Some(x), Some(y)) = (x, y) {
                    by[i + j].push((Q::one(), dag.cross(*x, *y)));
                }
            }
        }
        join(dag, by)
    }
}
