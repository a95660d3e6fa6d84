//! A product whose operand is a sum of the other products' operands, absorbed into them.
//!
//! The linear split of a moment about the system's centre O writes Σ p_j × m_j a_j − μ c × A,
//! with c = Σ m_j p_j and A = Σ m_j a_j: four products and one more for the centre, whose right
//! operand A is the sum of the others' right operands. The hand form takes the moment about O
//! instead, Σ (p_j − μ c) × m_j a_j: one product fewer, and A is never summed.
//! [`VDag::absorbed`] does that in any sum Σ qₖ aₖ × bₖ + k L × R (k a rational times a monomial
//! of scalars) where R = Σ rₖ bₖ over the sum's own right operands, or L = Σ rₖ aₖ over its left
//! ones (either way round: the cross product is antisymmetric):
//!
//! - k L × Σ rₖ bₖ = Σ qₖ ((k rₖ / qₖ) L) × bₖ, so aₖ becomes aₖ + (k rₖ / qₖ) L;
//! - k (Σ rₖ aₖ) × R = Σ qₖ aₖ × ((k rₖ / qₖ) R), so bₖ becomes bₖ + (k rₖ / qₖ) R.
//!
//! Only products no other node reads are changed, so that nothing is computed twice. Each step is
//! exact (the cross product is bilinear), which the tests show by expanding the DAG back; it
//! trades one product for a sum per term, so the kernels keep it only where the program is
//! smaller ([`VDag::rewritings`]).

use super::{VDag, VId, VNode};
use dtilde_symbolic::poly::{SFactor, Q};
use num_traits::{CheckedDiv, CheckedMul, One, Zero};
use rustc_hash::FxHashMap;

/// Which side of the sum's products a product's operand sums.
#[derive(Clone, Copy, PartialEq)]
enum Side {
    Left,
    Right,
}

/// A product of a sum absorbed into the sum's other products: `(k, monomial, L, R)` for the term
/// `k · monomial · (L × R)`.
type Product = (Q, Vec<SFactor>, VId, VId);

impl VDag {
    /// The DAG of `roots` with one product absorbed in each sum that can absorb one (the first
    /// it finds), and the new roots; `None` where no sum can.
    pub fn absorbed(&self, roots: &[VId]) -> Option<(VDag, Vec<VId>)> {
        let uses = self.uses(roots);
        let once = |v: VId| uses[v.0 as usize] == 1;
        // For each sum, the product it absorbs and the products that change.
        let mut plans: FxHashMap<usize, Plan> = FxHashMap::default();
        for (i, node) in self.nodes.iter().enumerate() {
            let VNode::Lin(items) = node else {
                continue;
            };
            if uses[i] == 0 {
                continue;
            }
            if let Some(plan) = self.plan(items, &once) {
                plans.insert(i, plan);
            }
        }
        if plans.is_empty() {
            return None;
        }
        let mut new = VDag::new(true);
        let mut map: Vec<Option<VId>> = vec![None; self.nodes.len()];
        for (i, node) in self.nodes.iter().enumerate() {
            if uses[i] == 0 {
                continue;
            }
            let at = |map: &[Option<VId>], y: VId| map[y.0 as usize].expect("children first");
            let v = match (node, plans.get(&i)) {
                (VNode::Lin(items), Some(plan)) => {
                    let mut out = Vec::new();
                    for (j, (q, y)) in items.iter().enumerate() {
                        if j == plan.item {
                            continue;
                        }
                        match plan.changed.get(&j) {
                            Some(&(c, other)) => {
                                let VNode::Cross(a, b) = self.nodes[y.0 as usize] else {
                                    return None;
                                };
                                let (a, b) = (at(&map, a), at(&map, b));
                                let scaled = new.scaled(plan.monomial.clone(), at(&map, other));
                                let x = match plan.side {
                                    Side::Right => {
                                        let a = new.lin(vec![(Q::one(), a), (c, scaled)]);
                                        new.cross(a, b)
                                    }
                                    Side::Left => {
                                        let b = new.lin(vec![(Q::one(), b), (c, scaled)]);
                                        new.cross(a, b)
                                    }
                                };
                                out.push((*q, x));
                            }
                            None => out.push((*q, at(&map, *y))),
                        }
                    }
                    new.lin(out)
                }
                (node, _) => {
                    let node = node.map_operands(|y| at(&map, y));
                    new.add(node)
                }
            };
            map[i] = Some(v);
        }
        let roots = roots
            .iter()
            .map(|r| map[r.0 as usize])
            .collect::<Option<Vec<_>>>()?;
        Some(new.reachable(&roots))
    }

    /// The part of the DAG that `roots` reach, as a DAG of its own (the absorbed products and
    /// what only they read left out), and the new roots.
    pub(super) fn reachable(&self, roots: &[VId]) -> (VDag, Vec<VId>) {
        let reached = self.reached(roots);
        let mut new = VDag::new(true);
        let mut map: Vec<Option<VId>> = vec![None; self.nodes.len()];
        for (i, node) in self.nodes.iter().enumerate() {
            if reached[i] {
                let node = node.map_operands(|y| map[y.0 as usize].expect("children first"));
                map[i] = Some(new.add(node));
            }
        }
        let roots = roots
            .iter()
            .map(|r| map[r.0 as usize].expect("a root is reached"))
            .collect();
        (new, roots)
    }

    /// How the sum `items` absorbs one of its products, if it can.
    fn plan(&self, items: &[(Q, VId)], once: &dyn Fn(VId) -> bool) -> Option<Plan> {
        // The products the sum alone reads, by operand: (item, coefficient, left, right).
        let crosses: Vec<(usize, Q, VId, VId)> = items
            .iter()
            .enumerate()
            .filter_map(|(j, (q, y))| match self.nodes[y.0 as usize] {
                VNode::Cross(a, b) if once(*y) => Some((j, *q, a, b)),
                _ => None,
            })
            .collect();
        for (j, (q, y)) in items.iter().enumerate() {
            let Some((k, monomial, l, r)) = self.product(*q, *y, once) else {
                continue;
            };
            // k L × R with R summing right operands, or L summing left ones; either operand, as
            // −k R × L, where it sums the other side's.
            let tries = [
                (r, Side::Right, l, k),
                (l, Side::Left, r, k),
                (l, Side::Right, r, -k),
                (r, Side::Left, l, -k),
            ];
            for (summed, side, other, k) in tries {
                let VNode::Lin(parts) = &self.nodes[summed.0 as usize] else {
                    continue;
                };
                let mut changed = FxHashMap::default();
                let ok = parts.iter().all(|(rk, part)| {
                    let found = crosses.iter().find(|(i, _, a, b)| {
                        *i != j && !changed.contains_key(i) && {
                            let operand = if side == Side::Right { *b } else { *a };
                            operand == *part
                        }
                    });
                    let Some(&(i, qi, _, _)) = found else {
                        return false;
                    };
                    let Some(c) = k.checked_mul(rk).and_then(|x| x.checked_div(&qi)) else {
                        return false;
                    };
                    changed.insert(i, (c, other));
                    true
                });
                if ok && !changed.is_empty() {
                    return Some(Plan {
                        item: j,
                        side,
                        monomial,
                        changed,
                    });
                }
            }
        }
        None
    }

    /// Item `(q, y)` of a sum as `k · monomial · (L × R)`, where `y` and what it scales are read
    /// by the sum alone.
    fn product(&self, q: Q, mut y: VId, once: &dyn Fn(VId) -> bool) -> Option<Product> {
        let mut monomial = Vec::new();
        let mut k = q;
        loop {
            if !once(y) {
                return None;
            }
            match &self.nodes[y.0 as usize] {
                VNode::Cross(l, r) => {
                    monomial.sort();
                    return (!k.is_zero()).then_some((k, monomial, *l, *r));
                }
                VNode::Scaled(f, x) => {
                    monomial.extend(f.iter().cloned());
                    y = *x;
                }
                VNode::Lin(inner) if inner.len() == 1 => {
                    k = k.checked_mul(&inner[0].0)?;
                    y = inner[0].1;
                }
                _ => return None,
            }
        }
    }
}

/// How one sum absorbs one of its products.
struct Plan {
    /// The absorbed product's item.
    item: usize,
    /// Which operands of the other products the absorbed product's operand sums: `Right`, so
    /// that their left operands change (aₖ + c L), or `Left`, so that their right ones do.
    side: Side,
    /// The absorbed product's monomial of scalars.
    monomial: Vec<SFactor>,
    /// Each changed product's item: the coefficient c and the node x (old) of its new operand,
    /// the old one plus c · monomial · x.
    changed: FxHashMap<usize, (Q, VId)>,
}

#[cfg(test)]
mod tests {
    use super::super::distribute::tests::evaluate_with;
    use super::super::{VDag, VId, VNode};
    use dtilde_symbolic::poly::{Limits, SFactor, Q};
    use dtilde_symbolic::symbols::{Letter, ScalarId, VectorId};
    use num_traits::One;

    fn input(dag: &mut VDag, k: u32) -> VId {
        dag.add(VNode::Input(Letter::new(VectorId(k), false, 0)))
    }

    /// 2 p₁ × b₁ + p₂ × b₂ + p₃ × b₃ − μ c × Σ b_j is 2 (p₁ − μ c / 2) × b₁ + Σ (p_j − μ c) × b_j
    /// for the others: three products
    /// instead of four; and with c on the right (A × μ c), the same by antisymmetry. Expanded
    /// back and evaluated.
    #[test]
    fn a_product_of_a_sum_of_right_operands_is_absorbed() {
        let lim = Limits::default();
        for c_on_the_right in [false, true] {
            let mut dag = VDag::new(true);
            let c = input(&mut dag, 0);
            let p: Vec<VId> = (1..4).map(|k| input(&mut dag, k)).collect();
            let b: Vec<VId> = (4..7).map(|k| input(&mut dag, k)).collect();
            // The first body's product counted twice: its operand takes half the centre.
            let mut items: Vec<(Q, VId)> = p
                .iter()
                .zip(&b)
                .enumerate()
                .map(|(k, (p, b))| (Q::from(if k == 0 { 2 } else { 1 }), dag.cross(*p, *b)))
                .collect();
            let total = dag.lin(b.iter().map(|b| (Q::one(), *b)).collect());
            let centre = if c_on_the_right {
                dag.cross(total, c)
            } else {
                dag.cross(c, total)
            };
            let mu = dag.scaled(vec![SFactor::Recip(0)], centre);
            let sign = if c_on_the_right { Q::one() } else { -Q::one() };
            items.push((sign, mu));
            let root = dag.lin(items);
            let (new, roots) = dag.absorbed(&[root]).expect("absorbed");
            assert_eq!(
                new.expand(roots[0], &lim).unwrap(),
                dag.expand(root, &lim).unwrap()
            );
            let recips = vec![vec![ScalarId(0), ScalarId(1)]];
            let (want, got) = (
                evaluate_with(&dag, root, recips.clone()),
                evaluate_with(&new, roots[0], recips),
            );
            for i in 0..3 {
                assert!((want[i] - got[i]).abs() < 1e-12, "{want:?} {got:?}");
            }
            let crosses = new
                .nodes
                .iter()
                .filter(|n| matches!(n, VNode::Cross(..)))
                .count();
            assert_eq!(crosses, 3, "{:?}", new.nodes);
        }
    }

    /// The left-hand cases: p₁ × b₁ + p₂ × b₂ + k (p₁ + p₂) × x is p₁ × (b₁ + k x) + p₂ × (b₂ + k x),
    /// and x × (p₁ + p₂) the same with −k. Expanded back; two products instead of three.
    #[test]
    fn a_product_of_a_sum_of_left_operands_is_absorbed() {
        let lim = Limits::default();
        for sum_on_the_right in [false, true] {
            let mut dag = VDag::new(true);
            let [p1, p2, b1, b2, x] = [0, 1, 2, 3, 4].map(|k| input(&mut dag, k));
            let (y1, y2) = (dag.cross(p1, b1), dag.cross(p2, b2));
            let total = dag.lin(vec![(Q::one(), p1), (Q::one(), p2)]);
            let product = if sum_on_the_right {
                dag.cross(x, total)
            } else {
                dag.cross(total, x)
            };
            let root = dag.lin(vec![(Q::one(), y1), (Q::one(), y2), (Q::from(3), product)]);
            let (new, roots) = dag.absorbed(&[root]).expect("absorbed");
            assert_eq!(
                new.expand(roots[0], &lim).unwrap(),
                dag.expand(root, &lim).unwrap(),
                "sum on the right: {sum_on_the_right}"
            );
            let crosses = new
                .nodes
                .iter()
                .filter(|n| matches!(n, VNode::Cross(..)))
                .count();
            assert_eq!(crosses, 2, "{:?}", new.nodes);
        }
    }

    /// A product is not absorbed where its sum holds an operand that no product of the sum has,
    /// or where a product it would change is read elsewhere too.
    #[test]
    fn a_product_is_absorbed_only_into_products_the_sum_alone_reads() {
        let mut dag = VDag::new(true);
        let [c, p1, p2, b1, b2, x] = [0, 1, 2, 3, 4, 5].map(|k| input(&mut dag, k));
        let (y1, y2) = (dag.cross(p1, b1), dag.cross(p2, b2));
        let stranger = dag.lin(vec![(Q::one(), b1), (Q::one(), x)]);
        let centre = dag.cross(c, stranger);
        let root = dag.lin(vec![(Q::one(), y1), (Q::one(), y2), (-Q::one(), centre)]);
        assert!(dag.absorbed(&[root]).is_none());
        let total = dag.lin(vec![(Q::one(), b1), (Q::one(), b2)]);
        let centre = dag.cross(c, total);
        let sum = dag.lin(vec![(Q::one(), y1), (Q::one(), y2), (-Q::one(), centre)]);
        let again = dag.cross(y1, x);
        let root = dag.lin(vec![(Q::one(), sum), (Q::one(), again)]);
        assert!(dag.absorbed(&[root]).is_none());
    }
}
