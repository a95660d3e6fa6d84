//! The accelerations of points that turn with one frame, written with one tensor. In a sum,
//! c (α × x + ω × (ω × x)) is c K x with
//!
//! K(α, ω) = [α]× + ω ωᵀ − |ω|² E,
//!
//! whose entries (the squares and products of ω's components, and α's added off the diagonal:
//! 6 multiplications, 9 additions) the component-level CSE forms once for every point of the
//! same (α, ω). Each point then costs the 9 products of K x, three items in each component of
//! its sum (9 multiplications, 9 additions), where the two cross products of ω × (ω × x) and the
//! one of α × x cost 18 multiplications and 9 additions and their two items 6 additions: a point
//! saves 9 multiplications and 6 additions, and the frame's K costs 6 and 9 once. It is taken
//! for a frame with two points or more (its centre and its next joint in the recursion a hand
//! Newton-Euler writes, aₖ₊₁ = aₖ + αₖ × lₖ + ωₖ × (ωₖ × lₖ)), where it has fewer operations of
//! both kinds; for one point alone it would trade 3 multiplications for 3 additions.

use super::{SDag, SId};
use crate::vector::{VDag, VId, VNode};
use dtilde_symbolic::poly::Q;
use num_traits::One;
use std::collections::{HashMap, HashSet};

/// Two items of a sum node, c (σ α × x + ω × (ω × x)), to be lowered as c K(σ α, ω) x.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Pair {
    /// The indices, in the sum's items, of the α × x item and the ω × (ω × x) item.
    items: (usize, usize),
    alpha: VId,
    /// σ = −1: the α item is c (−α × x).
    negated: bool,
    omega: VId,
    x: VId,
    coefficient: Q,
}

/// The pairs to lower as K x, by sum node: those of every frame (α, ω, σ) that has two points
/// x or more among the sums the roots reach. Each cross product taken apart is read by its
/// pair's item alone (ω × x by ω × (ω × x), and that and α × x by the sum), so nothing else
/// still needs it computed.
pub(super) fn pairs(dag: &VDag, roots: &[VId]) -> HashMap<VId, Vec<Pair>> {
    let uses = uses(dag, roots);
    let used_once = |v: VId| uses.get(&v) == Some(&1);
    let cross = |v: VId| match dag.nodes[v.0 as usize] {
        VNode::Cross(a, b) => Some((a, b)),
        _ => None,
    };
    // s ω × (ω × x) for an item node read once, whose inner product is read once.
    let double = |v: VId| -> Option<(VId, VId, Q)> {
        let (a, b) = cross(v)?;
        [(a, b, Q::one()), (b, a, -Q::one())]
            .into_iter()
            .find_map(|(w, c, outer)| {
                let (p, q) = cross(c).filter(|_| used_once(c))?;
                let (x, inner) = if p == w {
                    (q, Q::one())
                } else if q == w {
                    (p, -Q::one())
                } else {
                    return None;
                };
                (x != w).then_some((w, x, outer * inner))
            })
    };
    let mut found: Vec<(VId, Pair)> = Vec::new();
    for (id, node) in dag.nodes.iter().enumerate() {
        let VNode::Lin(items) = node else { continue };
        let id = VId(id as u32);
        if !uses.contains_key(&id) {
            continue;
        }
        let mut taken: HashSet<usize> = HashSet::new();
        for (j, &(q, v)) in items.iter().enumerate() {
            if !used_once(v) {
                continue;
            }
            let Some((omega, x, s)) = double(v) else {
                continue;
            };
            let coefficient = q * s;
            let alpha = items.iter().enumerate().find_map(|(k, &(qk, u))| {
                if k == j || taken.contains(&k) || !used_once(u) {
                    return None;
                }
                let (a, b) = cross(u)?;
                let (alpha, sign) = if b == x {
                    (a, Q::one())
                } else if a == x {
                    (b, -Q::one())
                } else {
                    return None;
                };
                let value = qk * sign;
                if value == coefficient {
                    Some((k, alpha, false))
                } else if value == -coefficient {
                    Some((k, alpha, true))
                } else {
                    None
                }
            });
            if let Some((k, alpha, negated)) = alpha {
                taken.extend([j, k]);
                let items = (k, j);
                found.push((
                    id,
                    Pair {
                        items,
                        alpha,
                        negated,
                        omega,
                        x,
                        coefficient,
                    },
                ));
            }
        }
    }
    let mut points: HashMap<(VId, bool, VId), HashSet<VId>> = HashMap::new();
    for (_, p) in &found {
        points
            .entry((p.alpha, p.negated, p.omega))
            .or_default()
            .insert(p.x);
    }
    let mut by_sum: HashMap<VId, Vec<Pair>> = HashMap::new();
    for (id, p) in found {
        if points[&(p.alpha, p.negated, p.omega)].len() >= 2 {
            by_sum.entry(id).or_default().push(p);
        }
    }
    by_sum
}

/// How many times each node the roots reach is read (a root once more); the nodes they do not
/// reach have no entry.
fn uses(dag: &VDag, roots: &[VId]) -> HashMap<VId, usize> {
    let mut live: HashSet<VId> = HashSet::new();
    let mut stack = roots.to_vec();
    while let Some(v) = stack.pop() {
        if live.insert(v) {
            stack.extend(dag.nodes[v.0 as usize].operands());
        }
    }
    let mut uses: HashMap<VId, usize> = live.iter().map(|&v| (v, 0)).collect();
    for r in roots {
        *uses.entry(*r).or_default() += 1;
    }
    for v in &live {
        for u in dag.nodes[v.0 as usize].operands() {
            *uses.entry(u).or_default() += 1;
        }
    }
    uses
}

impl SDag {
    /// The items of a sum node's components, each pair of `pairs` replaced by the products of
    /// its c K x.
    pub(super) fn rigid_items(
        &mut self,
        items: &[(Q, VId)],
        pairs: &[Pair],
        out: &[[SId; 3]],
    ) -> [Vec<(Q, SId)>; 3] {
        let taken: HashSet<usize> = pairs.iter().flat_map(|p| [p.items.0, p.items.1]).collect();
        let mut comps: [Vec<(Q, SId)>; 3] = [0, 1, 2].map(|i| {
            items
                .iter()
                .enumerate()
                .filter(|(k, _)| !taken.contains(k))
                .map(|(_, (q, v))| (*q, out[v.0 as usize][i]))
                .collect()
        });
        for p in pairs {
            let k = self.rigid_tensor(out[p.alpha.0 as usize], p.negated, out[p.omega.0 as usize]);
            let x = out[p.x.0 as usize];
            for (i, row) in k.iter().enumerate() {
                for (j, &(s, e)) in row.iter().enumerate() {
                    let product = self.mul(e, x[j]);
                    comps[i].push((p.coefficient * s, product));
                }
            }
        }
        comps
    }

    /// K(σ α, ω) = σ [α]× + ω ωᵀ − |ω|² E, each entry as a sign and a value: the diagonal
    /// −(ω_j² + ω_k²), the entries off it ω_i ω_j ± α_k.
    fn rigid_tensor(
        &mut self,
        alpha: [SId; 3],
        negated: bool,
        omega: [SId; 3],
    ) -> [[(Q, SId); 3]; 3] {
        let square = omega.map(|w| self.mul(w, w));
        let sigma = if negated { -Q::one() } else { Q::one() };
        // [α]×: entry (i, j) for j = i + 1 is −α_l, for j = i + 2 it is +α_l (l the third index).
        let mut entry = |i: usize, j: usize| -> (Q, SId) {
            if i == j {
                let (p, q) = ((i + 1) % 3, (i + 2) % 3);
                let sum = self.linear(&[(Q::one(), square[p]), (Q::one(), square[q])], false);
                return (-Q::one(), sum);
            }
            let sign = if j == (i + 1) % 3 {
                -Q::one()
            } else {
                Q::one()
            };
            let l = 3 - i - j;
            let product = self.mul(omega[i.min(j)], omega[i.max(j)]);
            let value = self.linear(&[(Q::one(), product), (sigma * sign, alpha[l])], false);
            (Q::one(), value)
        };
        [0, 1, 2].map(|i| [0, 1, 2].map(|j| entry(i, j)))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{SDag, SId, SOp};
    use crate::vector::{VDag, VId, VNode};
    use dtilde_symbolic::poly::Q;
    use dtilde_symbolic::symbols::{Letter, VectorId};
    use num_traits::One;

    fn letter(i: u32) -> Letter {
        Letter::new(VectorId(i), false, 0)
    }

    /// The roots' components, every input component a value in [-1, 1] fixed by which it is.
    fn evaluate(p: &SDag, outs: &[[SId; 3]]) -> Vec<f64> {
        let draw = |op: &SOp| {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            op.hash(&mut h);
            (h.finish() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut v: Vec<f64> = Vec::with_capacity(p.ops.len());
        for op in &p.ops {
            let at = |s: &SId| v[s.0 as usize];
            let x = match op {
                SOp::Component(..) => draw(op),
                SOp::Const(c) => *c.numer() as f64 / *c.denom() as f64,
                SOp::Add(a, b) => at(a) + at(b),
                SOp::Sub(a, b) => at(a) - at(b),
                SOp::Mul(a, b) => at(a) * at(b),
                SOp::Neg(a) => -at(a),
                other => unreachable!("not in this test's DAGs: {other:?}"),
            };
            v.push(x);
        }
        outs.iter().flatten().map(|s| v[s.0 as usize]).collect()
    }

    /// The lowering with interning (and so K x) and without, their values and counts.
    fn lowered(d: &VDag, roots: &[VId]) -> (Vec<f64>, Vec<f64>, super::super::OpCount) {
        let mut with = SDag::new(true, true);
        let outs = with.lower(d, roots);
        let outs: Vec<[SId; 3]> = roots.iter().map(|r| outs[r.0 as usize]).collect();
        let mut without = SDag::new(false, true);
        let plain = without.lower(d, roots);
        let plain: Vec<[SId; 3]> = roots.iter().map(|r| plain[r.0 as usize]).collect();
        let count = with.count(&outs.concat());
        (evaluate(&with, &outs), evaluate(&without, &plain), count)
    }

    /// The recursion a hand Newton-Euler writes, two points of one frame: the joint a₁ = a₀ + α ×
    /// l + ω × (ω × l) and the centre a₁ + α × c + ω × (ω × c), each cross product written in a
    /// different orientation and sign (x × α with −1, (ω × x) × ω with −1). Lowered as K x:
    /// the same numbers, and 6 + 2·9 = 24 multiplications where the cross products take 36.
    #[test]
    fn two_points_of_one_frame_take_the_tensor() {
        let mut d = VDag::new(true);
        let [a0, alpha, omega, l, c] = [0, 1, 2, 3, 4].map(|i| d.add(VNode::Input(letter(i))));
        let (al, wl) = (d.cross(alpha, l), d.cross(omega, l));
        let wwl = d.cross(omega, wl);
        let joint = d.lin(vec![(Q::one(), a0), (Q::one(), al), (Q::one(), wwl)]);
        let (ca, wc) = (d.cross(c, alpha), d.cross(omega, c));
        let wcw = d.cross(wc, omega);
        let centre = d.lin(vec![(Q::one(), joint), (-Q::one(), ca), (-Q::one(), wcw)]);
        let roots = [joint, centre];
        assert_eq!(
            super::pairs(&d, &roots)
                .values()
                .map(Vec::len)
                .sum::<usize>(),
            2
        );
        let (got, want, count) = lowered(&d, &roots);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-12, "{got:?} {want:?}");
        }
        assert_eq!((count.mul, count.add), (24, 9 + 2 * 9));
    }

    /// One point alone keeps its cross products (K would trade 3 multiplications for 3
    /// additions), and so does a point whose ω × x is read elsewhere too.
    #[test]
    fn one_point_or_a_shared_inner_product_keeps_the_cross_products() {
        let mut d = VDag::new(true);
        let [a0, alpha, omega, l, c] = [0, 1, 2, 3, 4].map(|i| d.add(VNode::Input(letter(i))));
        let (al, wl) = (d.cross(alpha, l), d.cross(omega, l));
        let wwl = d.cross(omega, wl);
        let joint = d.lin(vec![(Q::one(), a0), (Q::one(), al), (Q::one(), wwl)]);
        assert!(super::pairs(&d, &[joint]).is_empty());
        let (ac, wc) = (d.cross(alpha, c), d.cross(omega, c));
        let wwc = d.cross(omega, wc);
        let centre = d.lin(vec![(Q::one(), joint), (Q::one(), ac), (Q::one(), wwc)]);
        let coriolis = d.lin(vec![(Q::from(2), wc)]);
        let pairs = super::pairs(&d, &[centre, coriolis]);
        assert!(pairs.is_empty(), "{pairs:?}");
    }
}
