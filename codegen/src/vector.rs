//! The vector level: a canonical form becomes a DAG of inputs, cross products and linear
//! combinations, term by term (naive) or factored.
//!
//! Factoring applies the distributive law greedily on either side of a cross product: the terms
//! sharing an outer operand become a × (Σ rest), the terms sharing everything but the outer operand
//! become (Σ heads) × tail, whichever group is larger first. Right groups are where the
//! angular-velocity sums come from (ω1 = Ω + w1 in 2 (Ω + w1) × d̃1 p); interning the DAG computes
//! each of them, and every other repeated subexpression, once.

use dtilde_symbolic::poly::{Limits, SFactor, SPoly, VPoly, Word, Q};
use dtilde_symbolic::symbols::{Letter, TensorLetter};
use num_traits::{CheckedAdd, CheckedMul, One, Zero};
use rustc_hash::FxHashMap;
use std::collections::BTreeMap;

mod absorb;
mod distribute;
mod factor;
mod inward;
mod offsets;
mod parallel_axis;
mod shared_sums;

/// How many nodes [`VDag::lin`] reads at the most to write out the sums among a sum's items.
const FLATTEN_NODES: usize = 64;

/// A node of the vector DAG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VId(pub u32);

/// What a vector node computes.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum VNode {
    /// An input vector.
    Input(Letter),
    /// `a × b`.
    Cross(VId, VId),
    /// `Σ q · v`, items sorted.
    Lin(Vec<(Q, VId)>),
    /// A product of scalar factors times a vector.
    Scaled(Vec<SFactor>, VId),
    /// A sum of such products, `Σ q · monomial`, times a vector: the scalar summed first (the
    /// total mass a sum over bodies multiplies its body-free part by).
    Poly(Vec<(Vec<SFactor>, Q)>, VId),
    /// A tensor atom applied to a vector node (where a letter stands for a value the DAG
    /// computes: [`VDag::build_substituted`]).
    Apply(TensorLetter, VId),
    /// `(Σ q T + Σ c G(u)) v`: tensors applied to the same vector node, summed entry by entry
    /// first and applied once (the bodies of a rigid assembly, each tensor applied to their
    /// common angular velocity); made by [`VDag::distributed`] and [`VDag::parallel_axis`].
    ApplySum(TensorSum, VId),
}

/// A sum of symmetric tensors: tensor atoms with rational coefficients, and the parallel-axis
/// tensors G(u) = |u|² E − u uᵀ = −[u]×² of offsets u (vector nodes), each times a scalar
/// polynomial (u × (x × u) = G(u) x).
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct TensorSum {
    /// `Σ q T`, sorted by tensor.
    pub atoms: Vec<(Q, TensorLetter)>,
    /// `Σ c G(u)`: each coefficient and its offset `u`, sorted by node.
    pub offsets: Vec<(Coefficient, VId)>,
}

/// A scalar polynomial `Σ q · monomial`, sorted by monomial (the empty monomial is a constant).
pub type Coefficient = Vec<(Vec<SFactor>, Q)>;

impl TensorSum {
    /// The same sum with each offset's node `u` replaced by `f(u)`, sorted by the new nodes.
    pub(crate) fn map_nodes(&self, mut f: impl FnMut(VId) -> VId) -> TensorSum {
        let mut offsets: Vec<_> = self
            .offsets
            .iter()
            .map(|(c, u)| (c.clone(), f(*u)))
            .collect();
        offsets.sort_by_key(|(_, u)| *u);
        TensorSum {
            atoms: self.atoms.clone(),
            offsets,
        }
    }
}

/// `Σ q · monomial` reduced by the reciprocals' `rules` (M μ² − 2 μ is −μ for μ = 1 / M), its
/// zeros dropped, sorted; `None` on an overflow.
pub(crate) fn reduced(
    terms: impl IntoIterator<Item = (Vec<SFactor>, Q)>,
    rules: &[dtilde_symbolic::recip::Rule<SFactor>],
) -> Option<Coefficient> {
    let mut out = Vec::new();
    for (m, q) in terms {
        dtilde_symbolic::recip::reduce(m, q, rules, &mut out);
    }
    let mut sum: BTreeMap<Vec<SFactor>, Q> = BTreeMap::new();
    for (m, q) in out {
        let c = sum.entry(m).or_insert_with(Q::zero);
        *c = c.checked_add(&q)?;
    }
    Some(sum.into_iter().filter(|(_, q)| !q.is_zero()).collect())
}

impl VNode {
    /// The same node with each operand `y` replaced by `f(y)` (a node copied into another DAG).
    pub(crate) fn map_operands(&self, mut f: impl FnMut(VId) -> VId) -> VNode {
        match self {
            VNode::Input(l) => VNode::Input(*l),
            VNode::Cross(a, b) => VNode::Cross(f(*a), f(*b)),
            VNode::Lin(items) => VNode::Lin(items.iter().map(|(q, y)| (*q, f(*y))).collect()),
            VNode::Scaled(m, y) => VNode::Scaled(m.clone(), f(*y)),
            VNode::Poly(ms, y) => VNode::Poly(ms.clone(), f(*y)),
            VNode::Apply(t, y) => VNode::Apply(*t, f(*y)),
            VNode::ApplySum(ts, y) => {
                let y = f(*y);
                VNode::ApplySum(ts.map_nodes(f), y)
            }
        }
    }

    /// The nodes this one reads, in order.
    pub fn operands(&self) -> Vec<VId> {
        match self {
            VNode::Input(_) => Vec::new(),
            VNode::Cross(a, b) => vec![*a, *b],
            VNode::Lin(items) => items.iter().map(|(_, x)| *x).collect(),
            VNode::Scaled(_, x) | VNode::Poly(_, x) | VNode::Apply(_, x) => vec![*x],
            VNode::ApplySum(ts, x) => std::iter::once(*x)
                .chain(ts.offsets.iter().map(|(_, u)| *u))
                .collect(),
        }
    }
}

/// The vector DAG; with `intern` equal nodes are one node (vector-level CSE).
#[derive(Debug, Default)]
pub struct VDag {
    /// The nodes, children before parents.
    pub nodes: Vec<VNode>,
    memo: FxHashMap<VNode, VId>,
    intern: bool,
    /// Letters that stand for nodes while a form is built ([`VDag::build_substituted`]).
    subst: FxHashMap<Letter, VId>,
}

impl VDag {
    /// An empty DAG, interning or not.
    pub fn new(intern: bool) -> Self {
        VDag {
            intern,
            ..VDag::default()
        }
    }

    pub(crate) fn add(&mut self, node: VNode) -> VId {
        if self.intern {
            if let Some(&id) = self.memo.get(&node) {
                return id;
            }
        }
        let id = VId(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        if self.intern {
            self.memo.insert(node, id);
        }
        id
    }

    fn input(&mut self, l: Letter) -> VId {
        if let Some(&v) = self.subst.get(&l) {
            return v;
        }
        if let Some((t, v)) = l.application() {
            if let Some(&v) = self.subst.get(&v) {
                return self.add(VNode::Apply(t, v));
            }
        }
        self.add(VNode::Input(l))
    }

    /// `a × b`.
    pub fn cross(&mut self, a: VId, b: VId) -> VId {
        self.add(VNode::Cross(a, b))
    }

    /// `Σ q · monomial` (sorted, non-empty monomials) times `v`.
    pub fn poly(&mut self, monomials: Vec<(Vec<SFactor>, Q)>, v: VId) -> VId {
        match monomials.as_slice() {
            [(m, q)] => {
                let x = self.scaled(m.clone(), v);
                self.lin(vec![(*q, x)])
            }
            _ => self.add(VNode::Poly(monomials, v)),
        }
    }

    /// A monomial of scalar factors (sorted) times `v`; the empty monomial is `v` itself.
    pub fn scaled(&mut self, factors: Vec<SFactor>, v: VId) -> VId {
        if factors.is_empty() {
            return v;
        }
        self.add(VNode::Scaled(factors, v))
    }

    /// `Σ q · v`, the items of one node collected (where their coefficients' sum does not
    /// overflow), the items that are sums written out where that costs no more
    /// ([`VDag::flattened`]: (p + s) − p is s); a single item with coefficient one is the item
    /// itself.
    pub fn lin(&mut self, mut items: Vec<(Q, VId)>) -> VId {
        items.sort_by_key(|(_, v)| *v);
        let mut merged: Vec<(Q, VId)> = Vec::with_capacity(items.len());
        for (q, v) in items {
            match merged.last_mut() {
                Some((p, w)) if *w == v => match p.checked_add(&q) {
                    Some(s) => *p = s,
                    None => merged.push((q, v)),
                },
                _ => merged.push((q, v)),
            }
        }
        merged.retain(|(q, _)| !q.is_zero());
        if let Some(flat) = self.flattened(&merged) {
            merged = flat;
        }
        if merged.len() == 1 && merged[0].0.is_one() {
            return merged[0].1;
        }
        merged.sort();
        self.add(VNode::Lin(merged))
    }

    /// The items of a sum with every item that is itself a sum written out, where a term cancels
    /// or two merge so that the written-out sum costs no more: counted as one addition per item
    /// past the first and one multiplication per coefficient other than ±1, whether or not the
    /// inner sums are computed for other nodes anyway. `None` where no item is a sum, where it
    /// would cost more, where the inner sums reach more than [`FLATTEN_NODES`] nodes, or on an
    /// overflow.
    fn flattened(&self, items: &[(Q, VId)]) -> Option<Vec<(Q, VId)>> {
        fn cost(items: &[(Q, VId)]) -> usize {
            let scaled = items
                .iter()
                .filter(|(q, _)| *q != Q::one() && *q != -Q::one())
                .count();
            items.len().saturating_sub(1) + scaled
        }
        if !items
            .iter()
            .any(|(_, v)| matches!(self.nodes[v.0 as usize], VNode::Lin(_)))
        {
            return None;
        }
        let mut out = BTreeMap::new();
        let mut budget = FLATTEN_NODES;
        for (q, v) in items {
            self.written_into(*q, *v, &mut out, &mut budget)?;
        }
        let flat: Vec<(Q, VId)> = out
            .into_iter()
            .filter(|(_, q)| !q.is_zero())
            .map(|(v, q)| (q, v))
            .collect();
        (cost(&flat) <= cost(items)).then_some(flat)
    }

    /// `q v` written out through its sums into `out`, each node that is not a sum with its
    /// coefficient (zeros kept); `None` past `budget` nodes read or on an overflow.
    pub(crate) fn written_into(
        &self,
        q: Q,
        v: VId,
        out: &mut BTreeMap<VId, Q>,
        budget: &mut usize,
    ) -> Option<()> {
        *budget = budget.checked_sub(1)?;
        match &self.nodes[v.0 as usize] {
            VNode::Lin(items) => {
                for (p, w) in items {
                    self.written_into(q.checked_mul(p)?, *w, out, budget)?;
                }
            }
            _ => {
                let c = out.entry(v).or_insert_with(Q::zero);
                *c = c.checked_add(&q)?;
            }
        }
        Some(())
    }

    /// The right-nested cross product of a word.
    fn word(&mut self, word: &[Letter]) -> VId {
        let (last, rest) = word.split_last().expect("a word has a letter");
        let mut acc = self.input(*last);
        for &l in rest.iter().rev() {
            let x = self.input(l);
            acc = self.cross(x, acc);
        }
        acc
    }

    /// A canonical form as a DAG node, factored, with each letter of `subst` standing for its
    /// node (and a tensor applied to one for the tensor applied to the node).
    pub fn build_substituted(&mut self, p: &VPoly, subst: FxHashMap<Letter, VId>) -> VId {
        self.subst = subst;
        let v = self.build(p, true);
        self.subst.clear();
        v
    }

    /// A canonical form as a DAG node, term by term or factored.
    pub fn build(&mut self, p: &VPoly, factor: bool) -> VId {
        let mut by_scalar: BTreeMap<&[SFactor], Vec<(Q, Word)>> = BTreeMap::new();
        for (t, q) in &p.terms {
            by_scalar
                .entry(t.scalar.as_slice())
                .or_default()
                .push((*q, t.word.clone()));
        }
        let mut items = Vec::new();
        for (scalar, terms) in by_scalar {
            let v = if factor {
                self.factor(terms)
            } else {
                let items = terms.iter().map(|(q, w)| (*q, self.word(w))).collect();
                self.lin(items)
            };
            items.push(if scalar.is_empty() {
                (Q::one(), v)
            } else {
                (Q::one(), self.add(VNode::Scaled(scalar.to_vec(), v)))
            });
        }
        if items.is_empty() {
            return self.lin(Vec::new());
        }
        self.lin(items)
    }
}

impl VDag {
    /// The rewritings of a finished DAG that the kernels choose among by their programs' op
    /// counts: its sums distributed ([`VDag::distributed`]); its parallel-axis terms written
    /// as tensors, then distributed with the tensors' coefficients reduced by the reciprocals'
    /// `rules` ([`VDag::parallel_axis`], [`VDag::distributed_by`]); its scalar factors moved
    /// inward, then distributed, where any moves ([`VDag::inward`]); each of those with the
    /// products its sums can absorb absorbed, where they have any ([`VDag::absorbed`]); the DAG
    /// and each of those with the offsets its mass-weighted sums' positions share taken out,
    /// where they share one ([`VDag::offsets`]); and the DAG and each of these with the parts
    /// their sums share added once, where they share any ([`VDag::shared_sums`]).
    pub fn rewritings(
        &self,
        roots: &[VId],
        rules: &[dtilde_symbolic::recip::Rule<SFactor>],
    ) -> Vec<(VDag, Vec<VId>)> {
        let (tensors, troots) = self.parallel_axis(roots, rules);
        let mut rewritten = vec![
            self.distributed(roots),
            tensors.distributed_by(&troots, rules),
        ];
        if let Some((inward, iroots)) = self.inward(roots, rules) {
            rewritten.push(inward.distributed_by(&iroots, rules));
        }
        let absorbed: Vec<_> = rewritten
            .iter()
            .filter_map(|(d, r)| d.absorbed(r))
            .collect();
        rewritten.extend(absorbed);
        let offsets: Vec<_> = std::iter::once((self, roots))
            .chain(rewritten.iter().map(|(d, r)| (d, r.as_slice())))
            .filter_map(|(d, r)| d.offsets(r, rules))
            .collect();
        rewritten.extend(offsets);
        let shared: Vec<_> = std::iter::once((self, roots))
            .chain(rewritten.iter().map(|(d, r)| (d, r.as_slice())))
            .filter_map(|(d, r)| d.shared_sums(r))
            .collect();
        rewritten.into_iter().chain(shared).collect()
    }

    /// How many cross products the nodes reachable from `root` hold (the tests' measure of a
    /// factoring).
    #[cfg(test)]
    pub(crate) fn crosses(&self, root: VId) -> usize {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = vec![root];
        let mut n = 0;
        while let Some(v) = stack.pop() {
            if std::mem::replace(&mut seen[v.0 as usize], true) {
                continue;
            }
            let node = &self.nodes[v.0 as usize];
            n += usize::from(matches!(node, VNode::Cross(..)));
            stack.extend(node.operands());
        }
        n
    }

    /// Node `root` expanded back into a canonical polynomial (not reduced by the reciprocals'
    /// rules): how the tests prove a program equal to the form it was made from.
    pub fn expand(
        &self,
        root: VId,
        limits: &Limits,
    ) -> Result<VPoly, dtilde_symbolic::error::DeriveError> {
        let mut values: Vec<VPoly> = Vec::with_capacity(root.0 as usize + 1);
        for node in &self.nodes[..=root.0 as usize] {
            let at = |v: &VId| &values[v.0 as usize];
            let value = match node {
                VNode::Input(l) => VPoly::letter(*l),
                VNode::Cross(a, b) => at(a).cross(at(b), limits)?,
                VNode::Lin(items) => {
                    let mut acc = VPoly::zero();
                    for (q, v) in items {
                        acc.add_scaled(at(v), q, limits)?;
                    }
                    acc
                }
                VNode::Scaled(factors, v) => {
                    let s = SPoly {
                        terms: BTreeMap::from([(factors.clone(), Q::one())]),
                    };
                    at(v).scale(&s, limits)?
                }
                VNode::Poly(monomials, v) => {
                    let s = SPoly {
                        terms: monomials.iter().cloned().collect(),
                    };
                    at(v).scale(&s, limits)?
                }
                VNode::Apply(t, v) => dtilde_symbolic::tensor::apply(*t, at(v), limits)?,
                VNode::ApplySum(ts, v) => {
                    let mut acc = VPoly::zero();
                    for (q, t) in &ts.atoms {
                        acc.add_scaled(
                            &dtilde_symbolic::tensor::apply(*t, at(v), limits)?,
                            q,
                            limits,
                        )?;
                    }
                    for (c, u) in &ts.offsets {
                        // G(u) v = u × (v × u).
                        let g = at(u).cross(&at(v).cross(at(u), limits)?, limits)?;
                        let c = SPoly {
                            terms: c.iter().cloned().collect(),
                        };
                        acc.add_scaled(&g.scale(&c, limits)?, &Q::one(), limits)?;
                    }
                    acc
                }
            };
            values.push(value);
        }
        Ok(values.pop().unwrap_or_else(VPoly::zero))
    }
}

/// An arena expression lowered as written: sums stay sums, products stay products.
pub fn from_arena(
    dag: &mut VDag,
    arena: &dtilde_symbolic::Arena,
    id: dtilde_symbolic::ExprId,
) -> Result<VId, crate::kernel::KernelError> {
    use dtilde_symbolic::arena::Node;
    let err =
        |what: &str| crate::kernel::KernelError(format!("a written form cannot contain {what}"));
    Ok(match arena.node(id) {
        Node::Letter(l) => dag.input(*l),
        Node::Sum(items) => {
            let mut v = Vec::new();
            for &i in items {
                v.push((Q::one(), from_arena(dag, arena, i)?));
            }
            dag.lin(v)
        }
        Node::Mul(s, x) => {
            let Node::Const(q) = arena.node(*s) else {
                return Err(err("a product with a scalar symbol"));
            };
            let x = from_arena(dag, arena, *x)?;
            dag.lin(vec![(*q, x)])
        }
        Node::Cross(a, b) => {
            let (a, b) = (from_arena(dag, arena, *a)?, from_arena(dag, arena, *b)?);
            dag.cross(a, b)
        }
        Node::Deriv { .. } => return Err(err("a derivative")),
        Node::MassSum { .. } => return Err(err("a sum over bodies")),
        Node::Apply { .. } => return Err(err("a tensor applied to a vector")),
        Node::Recip(_) => return Err(err("a scalar")),
        Node::Dot(..) | Node::Scalar(_) | Node::Const(_) => return Err(err("a scalar")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dtilde_symbolic::symbols::VectorId;

    /// A sum of sums is written out where a term cancels or merges, and kept where writing it
    /// out would add items; either way it expands to the same polynomial.
    #[test]
    fn sums_of_sums_are_written_out_where_a_term_cancels() {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let [p, s, t, u] = [0, 1, 2, 3].map(|i| d.input(Letter::new(VectorId(i), false, 0)));
        // (p + s) − p = s, one input and no addition.
        let ps = d.lin(vec![(Q::one(), p), (Q::one(), s)]);
        assert_eq!(d.lin(vec![(Q::one(), ps), (Q::from(-1), p)]), s);
        // (p + s + t) − (p + u) / 2 = p / 2 + s + t − u / 2: four items from two, kept.
        let pst = d.lin(vec![(Q::one(), p), (Q::one(), s), (Q::one(), t)]);
        let pu = d.lin(vec![(Q::one(), p), (Q::one(), u)]);
        let kept = d.lin(vec![(Q::one(), pst), (Q::new(-1, 2), pu)]);
        let sorted = |mut items: Vec<(Q, VId)>| {
            items.sort();
            VNode::Lin(items)
        };
        assert_eq!(
            d.nodes[kept.0 as usize],
            sorted(vec![(Q::one(), pst), (Q::new(-1, 2), pu)])
        );
        // 2 (p + s) − (2 p + t) = 2 s − t: two items from two, written out.
        let pt = d.lin(vec![(Q::from(2), p), (Q::one(), t)]);
        let out = d.lin(vec![(Q::from(2), ps), (Q::from(-1), pt)]);
        assert_eq!(
            d.nodes[out.0 as usize],
            sorted(vec![(Q::from(2), s), (Q::from(-1), t)])
        );
        // ((p + s) + t) − p = s + t, two levels down; the inner sum of sums stays nested (writing
        // it out would add an item).
        let pst2 = d.lin(vec![(Q::one(), ps), (Q::one(), t)]);
        assert_eq!(
            d.nodes[pst2.0 as usize],
            sorted(vec![(Q::one(), ps), (Q::one(), t)])
        );
        let two = d.lin(vec![(Q::one(), pst2), (Q::from(-1), p)]);
        assert_eq!(
            d.nodes[two.0 as usize],
            sorted(vec![(Q::one(), s), (Q::one(), t)])
        );
        // (2 p + 3 s) − p + t would write out as p + 3 s + t, an item and a multiplication more
        // than the sum as it is (if 2 p + 3 s is computed anyway): kept.
        let a = d.lin(vec![(Q::from(2), p), (Q::from(3), s)]);
        let costly = d.lin(vec![(Q::one(), a), (Q::from(-1), p), (Q::one(), t)]);
        assert_eq!(
            d.nodes[costly.0 as usize],
            sorted(vec![(Q::one(), a), (Q::from(-1), p), (Q::one(), t)])
        );
        // (p + s) − p − s: nothing left, an empty sum.
        let none = d.lin(vec![(Q::one(), ps), (Q::from(-1), p), (Q::from(-1), s)]);
        assert_eq!(d.nodes[none.0 as usize], VNode::Lin(Vec::new()));
        for (v, items) in [
            (two, vec![(Q::one(), pst2), (Q::from(-1), p)]),
            (
                none,
                vec![(Q::one(), ps), (Q::from(-1), p), (Q::from(-1), s)],
            ),
            (kept, vec![(Q::one(), pst), (Q::new(-1, 2), pu)]),
            (out, vec![(Q::from(2), ps), (Q::from(-1), pt)]),
        ] {
            let mut want = VPoly::zero();
            for (q, x) in items {
                want.add_scaled(&d.expand(x, &lim).unwrap(), &q, &lim)
                    .unwrap();
            }
            assert_eq!(d.expand(v, &lim).unwrap(), want);
        }
    }
}
