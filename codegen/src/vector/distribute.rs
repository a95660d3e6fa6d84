//! The distributive law across a finished DAG.
//!
//! A structured lowering writes a sum part by part: one body's moment I₁ α + Ω × (I₁ Ω), then the
//! next body's. Where those parts share an operand, [`VDag::distributed`] collects them into one
//! sum, so that the shared operand is used once:
//!
//! - Σ qₖ a × bₖ = a × (Σ qₖ bₖ), and Σ qₖ aₖ × b = (Σ qₖ aₖ) × b;
//! - Σ qₖ Tₖ v = (Σ qₖ Tₖ) v, the tensors summed entry by entry ([`VNode::ApplySum`]), the
//!   parallel-axis tensors of one offset too, their coefficients summed and reduced by the
//!   reciprocals' rules ([`VDag::distributed_by`]);
//! - a sum inside a sum is one sum.
//!
//! Only a node that nothing else uses is taken apart, so that nothing is computed twice; each
//! rule is exact (the cross product is bilinear, applying a tensor linear), which the tests show
//! by expanding the DAG back.

use super::{TensorSum, VDag, VId, VNode};
use dtilde_symbolic::poly::{SFactor, Q};
use dtilde_symbolic::recip::Rule;
use dtilde_symbolic::symbols::TensorLetter;
use num_traits::{CheckedAdd, CheckedMul, One, Zero};
use std::collections::BTreeMap;

impl VDag {
    /// The DAG of `roots` with the distributive law applied across its sums, and the new roots.
    pub fn distributed(&self, roots: &[VId]) -> (VDag, Vec<VId>) {
        self.distributed_by(roots, &[])
    }

    /// [`VDag::distributed`], with the coefficients of the parallel-axis tensors it sums reduced
    /// by the reciprocals' `rules` (so that M μ² − 2 μ, μ = 1 / M, is −μ).
    pub fn distributed_by(&self, roots: &[VId], rules: &[Rule<SFactor>]) -> (VDag, Vec<VId>) {
        let uses = self.uses(roots);
        let mut d = Distributor {
            old: self,
            uses: &uses,
            rules,
            new: VDag::new(true),
            map: vec![None; self.nodes.len()],
        };
        let roots = roots.iter().map(|r| d.node(*r)).collect();
        (d.new, roots)
    }

    /// How many times each node is an operand of a node `roots` reach, or a root.
    pub(super) fn uses(&self, roots: &[VId]) -> Vec<u32> {
        let mut uses = vec![0u32; self.nodes.len()];
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = roots.to_vec();
        for r in roots {
            uses[r.0 as usize] += 1;
        }
        while let Some(v) = stack.pop() {
            if std::mem::replace(&mut seen[v.0 as usize], true) {
                continue;
            }
            let children = self.nodes[v.0 as usize].operands();
            for c in children {
                uses[c.0 as usize] += 1;
                stack.push(c);
            }
        }
        uses
    }
}

struct Distributor<'a> {
    old: &'a VDag,
    uses: &'a [u32],
    rules: &'a [Rule<SFactor>],
    new: VDag,
    /// Each old node's new node, once made.
    map: Vec<Option<VId>>,
}

/// How a term of a sum is collected with others.
#[derive(PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    /// `a × _`, by the old left operand.
    Left(VId),
    /// `_ × b`, by the old right operand.
    Right(VId),
    /// A tensor applied to the old node.
    Applied(VId),
}

impl Distributor<'_> {
    fn once(&self, x: VId) -> bool {
        self.uses[x.0 as usize] == 1
    }

    /// The new node of old node `x`.
    fn node(&mut self, x: VId) -> VId {
        if let Some(v) = self.map[x.0 as usize] {
            return v;
        }
        let old = self.old;
        let v = match &old.nodes[x.0 as usize] {
            VNode::Lin(items) => self.sum(items.clone()),
            node => {
                let node = node.map_operands(|y| self.node(y));
                self.new.add(node)
            }
        };
        self.map[x.0 as usize] = Some(v);
        v
    }

    /// `items` (old nodes) with the sums used only here spliced in; an item whose coefficient
    /// would overflow stays as it is.
    fn flatten(&self, items: Vec<(Q, VId)>, out: &mut Vec<(Q, VId)>) {
        for (q, x) in items {
            match &self.old.nodes[x.0 as usize] {
                VNode::Lin(inner) if self.once(x) => {
                    let scaled: Option<Vec<(Q, VId)>> = inner
                        .iter()
                        .map(|(p, y)| q.checked_mul(p).map(|c| (c, *y)))
                        .collect();
                    match scaled {
                        Some(s) => self.flatten(s, out),
                        None => out.push((q, x)),
                    }
                }
                _ => out.push((q, x)),
            }
        }
    }

    /// The new node of the old sum `items`, its terms collected by shared operands.
    fn sum(&mut self, items: Vec<(Q, VId)>) -> VId {
        let mut flat = Vec::new();
        self.flatten(items, &mut flat);
        // Group the terms used only here: cross products by their left operand, then those left
        // alone by their right operand; applied tensors by what they are applied to.
        let mut groups: BTreeMap<Key, Vec<(Q, VId)>> = BTreeMap::new();
        let mut rest = Vec::new();
        for (q, x) in flat {
            match &self.old.nodes[x.0 as usize] {
                VNode::Cross(a, _) if self.once(x) => {
                    groups.entry(Key::Left(*a)).or_default().push((q, x))
                }
                VNode::Apply(_, v) | VNode::ApplySum(_, v) if self.once(x) => {
                    groups.entry(Key::Applied(*v)).or_default().push((q, x))
                }
                _ => rest.push((q, x)),
            }
        }
        let lone: Vec<VId> = groups
            .iter()
            .filter_map(|(k, g)| match k {
                Key::Left(a) if g.len() == 1 => Some(*a),
                _ => None,
            })
            .collect();
        for a in lone {
            let (q, x) = groups.remove(&Key::Left(a)).expect("a lone group")[0];
            let b = self.operand(x, 1);
            groups.entry(Key::Right(b)).or_default().push((q, x));
        }
        let mut terms = Vec::new();
        for (key, group) in groups {
            if group.len() == 1 {
                let (q, x) = group[0];
                terms.push((q, self.node(x)));
                continue;
            }
            let node = match key {
                Key::Left(shared) | Key::Right(shared) => {
                    // The operand the group's terms differ in: the right one of a left group.
                    let other = usize::from(matches!(key, Key::Left(_)));
                    let rest = group
                        .iter()
                        .map(|(q, x)| (*q, self.operand(*x, other)))
                        .collect();
                    let (shared, rest) = (self.node(shared), self.sum(rest));
                    if other == 1 {
                        self.new.cross(shared, rest)
                    } else {
                        self.new.cross(rest, shared)
                    }
                }
                Key::Applied(v) => match self.tensor_sum(&group) {
                    Some(ts) if ts.atoms.is_empty() && ts.offsets.is_empty() => continue,
                    Some(ts) if ts.atoms.len() == 1 && ts.offsets.is_empty() => {
                        let v = self.node(v);
                        let (q, t) = ts.atoms[0];
                        let x = self.new.add(VNode::Apply(t, v));
                        terms.push((q, x));
                        continue;
                    }
                    Some(ts) => {
                        let v = self.node(v);
                        let ts = ts.map_nodes(|u| self.node(u));
                        self.new.add(VNode::ApplySum(ts, v))
                    }
                    None => {
                        for (q, x) in group {
                            let x = self.node(x);
                            terms.push((q, x));
                        }
                        continue;
                    }
                },
            };
            terms.push((Q::one(), node));
        }
        for (q, x) in rest {
            let x = self.node(x);
            terms.push((q, x));
        }
        self.new.lin(terms)
    }

    /// Operand `i` (0 left, 1 right) of the old cross product `x`.
    fn operand(&self, x: VId, i: usize) -> VId {
        match self.old.nodes[x.0 as usize] {
            VNode::Cross(a, b) => [a, b][i],
            _ => unreachable!("grouped as a cross product"),
        }
    }

    /// Σ q T over the tensors `group`'s items apply, equal tensors collected, zeros dropped
    /// (the parallel-axis tensors of one node too, their coefficients summed); its nodes are
    /// still the old DAG's. `None` on an overflow.
    fn tensor_sum(&self, group: &[(Q, VId)]) -> Option<TensorSum> {
        let mut atoms: BTreeMap<TensorLetter, Q> = BTreeMap::new();
        let mut offsets: BTreeMap<VId, BTreeMap<Vec<SFactor>, Q>> = BTreeMap::new();
        for (q, x) in group {
            let one;
            let ts = match &self.old.nodes[x.0 as usize] {
                VNode::Apply(t, _) => {
                    one = TensorSum {
                        atoms: vec![(Q::one(), *t)],
                        offsets: Vec::new(),
                    };
                    &one
                }
                VNode::ApplySum(ts, _) => ts,
                _ => unreachable!("grouped as an applied tensor"),
            };
            for (p, t) in &ts.atoms {
                let c = atoms.entry(*t).or_insert_with(Q::zero);
                *c = c.checked_add(&q.checked_mul(p)?)?;
            }
            for (coefficient, u) in &ts.offsets {
                let sum = offsets.entry(*u).or_default();
                for (m, p) in coefficient {
                    let c = sum.entry(m.clone()).or_insert_with(Q::zero);
                    *c = c.checked_add(&q.checked_mul(p)?)?;
                }
            }
        }
        Some(TensorSum {
            atoms: atoms
                .into_iter()
                .filter(|(_, q)| !q.is_zero())
                .map(|(t, q)| (q, t))
                .collect(),
            offsets: offsets
                .into_iter()
                .map(|(u, c)| Some((super::reduced(c, self.rules)?, u)))
                .collect::<Option<Vec<_>>>()?
                .into_iter()
                .filter(|(c, _)| !c.is_empty())
                .collect(),
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::super::{VDag, VId, VNode};
    use crate::scalar::{program, SOp};
    use dtilde_symbolic::poly::{Limits, Q};
    use dtilde_symbolic::symbols::{Letter, TensorId, TensorLetter, VectorId};

    /// The program's outputs with every vector component, tensor entry and scalar a value in
    /// [-1, 1] fixed by which input it is (the same in either program).
    pub(crate) fn evaluate(dag: &VDag, root: VId) -> [f64; 3] {
        evaluate_with(dag, root, Vec::new())
    }

    /// [`evaluate`] with the masses each reciprocal sums.
    pub(crate) fn evaluate_with(
        dag: &VDag,
        root: VId,
        recips: Vec<Vec<dtilde_symbolic::symbols::ScalarId>>,
    ) -> [f64; 3] {
        let (p, outs) = program(dag, &[root], true, true, recips, None);
        // A value in [-1, 1] that depends only on which input it is.
        let draw = |op: &SOp| {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            op.hash(&mut h);
            (h.finish() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let q = |q: &Q| *q.numer() as f64 / *q.denom() as f64;
        let mut v: Vec<f64> = Vec::with_capacity(p.ops.len());
        for op in &p.ops {
            let at = |s: &crate::scalar::SId| v[s.0 as usize];
            let x = match op {
                SOp::Component(..) | SOp::TensorComponent(..) | SOp::Scalar(_) => draw(op),
                SOp::Const(c) => q(c),
                SOp::Add(a, b) => at(a) + at(b),
                SOp::Sub(a, b) => at(a) - at(b),
                SOp::Mul(a, b) => at(a) * at(b),
                SOp::Div(a, b) => at(a) / at(b),
                SOp::Neg(a) => -at(a),
                other => unreachable!("not in this test's DAGs: {other:?}"),
            };
            v.push(x);
        }
        outs[0].map(|s| v[s.0 as usize])
    }

    /// Sums of tensors applied to one vector, of cross products sharing an operand, and of sums,
    /// distributed: the same polynomial (expanded back) and the same numbers (the scalar
    /// programs, which sum the tensors' entries before they are applied, evaluated).
    #[test]
    fn distributed_dags_compute_the_same_vector() {
        let lim = Limits::default();
        let (a, b) = (
            Letter::new(VectorId(0), false, 0),
            Letter::new(VectorId(1), false, 0),
        );
        let t = |k: u32| TensorLetter::new(TensorId(k), 0);
        for intern in [true, false] {
            let mut dag = VDag::new(intern);
            let (xa, xb) = (dag.add(VNode::Input(a)), dag.add(VNode::Input(b)));
            let t0a = dag.add(VNode::Apply(t(0), xa));
            let t1a = dag.add(VNode::Apply(t(1), xa));
            let t2a = dag.add(VNode::Apply(t(2), xa));
            // Not interned, one tensor applied twice is two nodes, which collect into that
            // tensor alone with the coefficients summed (3 + 1); interned, it is one node,
            // which the sum holds once with coefficient 4.
            let t5a = dag.add(VNode::Apply(t(5), xa));
            let t5a_again = dag.add(VNode::Apply(t(5), xa));
            let b_t2a = dag.cross(xb, t2a);
            let b_a = dag.cross(xb, xa);
            let t5a_b = dag.cross(t5a, xb);
            let t5a_again_b = dag.cross(t5a_again, xb);
            let a_b = dag.cross(xa, xb);
            let inner = dag.lin(vec![
                (Q::from(3), t5a_b),
                (Q::from(1), t5a_again_b),
                (Q::from(-1), a_b),
            ]);
            let root = dag.lin(vec![
                (Q::from(2), t0a),
                (Q::from(-3), t1a),
                (Q::new(1, 2), b_t2a),
                (Q::from(5), b_a),
                (Q::from(2), inner),
            ]);
            let (d, roots) = dag.distributed(&[root]);
            assert_eq!(
                d.expand(roots[0], &lim).unwrap(),
                dag.expand(root, &lim).unwrap(),
                "intern: {intern}"
            );
            let sums = d
                .nodes
                .iter()
                .filter(|n| matches!(n, VNode::ApplySum(..)))
                .count();
            assert_eq!(sums, 1, "intern: {intern}");
            let (want, got) = (evaluate(&dag, root), evaluate(&d, roots[0]));
            for i in 0..3 {
                assert!(
                    (want[i] - got[i]).abs() < 1e-12,
                    "intern: {intern}: {want:?} {got:?}"
                );
            }
        }
    }
}
