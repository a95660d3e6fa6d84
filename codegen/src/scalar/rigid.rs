//! The accelerations of points that turn with one frame, written with one tensor. In a sum,
//! c (α × x + ω × (ω × x)) is c K x with
//!
//! K(α, ω) = [α]× + ω ωᵀ − |ω|² E,
//!
//! whose entries (the squares and products of ω's components, and α's added off the diagonal:
//! 6 multiplications, 9 additions) the component-level CSE forms once for every point of the
//! same (α, ω). Each point then costs the 9 products of K x, each (K x)ᵢ summed apart and added
//! to its sum as one item (9 multiplications, 9 additions), where the two cross products of ω × (ω × x) and the
//! one of α × x cost 18 multiplications and 9 additions and their two items 6 additions: a point
//! saves 9 multiplications and 6 additions, and the frame's K costs 6 and 9 once. It is tried
//! for a frame with two points or more (its centre and its next joint in the recursion a hand
//! Newton-Euler writes, aₖ₊₁ = aₖ + αₖ × lₖ + ωₖ × (ωₖ × lₖ)), where in the DAG's arithmetic it
//! has fewer operations of both kinds; for one point alone it would trade 3 multiplications for
//! 3 additions. What the scalar program then folds or shares can take the gain away (a zero
//! component, products the interned program already has for another root), so the program is
//! lowered both ways and this one kept only where it has no more operations of any kind
//! ([`both_ways`]).

use super::{OpCount, SDag, SId};
use crate::vector::{VDag, VId, VNode};
use dtilde_symbolic::poly::Q;
use num_traits::One;
use rustc_hash::{FxHashMap, FxHashSet};

/// Two items of a sum node, c (σ α × x + ω × (ω × x)), to be lowered as c K(σ α, ω) x.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Pair {
    /// The indices, in the sum's items, of the α × x item and the ω × (ω × x) item.
    items: (usize, usize),
    alpha: VId,
    /// σ = −1: the α item is c (−α × x).
    negated: bool,
    omega: VId,
    x: VId,
    coefficient: Q,
}

/// The pairs of items to lower as K x, by sum node.
pub(crate) type Pairs = FxHashMap<VId, Vec<Pair>>;

/// The other operand of a cross product `c` one of whose operands is `known`, and the sign of
/// `c` against known × other: +1 for (known, other), −1 for (other, known).
fn other(c: (VId, VId), known: VId) -> Option<(VId, Q)> {
    match c {
        (a, b) if a == known => Some((b, Q::one())),
        (a, b) if b == known => Some((a, -Q::one())),
        _ => None,
    }
}

/// The pairs to lower as K x, by sum node: those of every frame (α, ω, σ) that has two points
/// x or more among the sums the roots reach. Each cross product taken apart is read by its
/// pair's item alone (ω × x by ω × (ω × x), and that and α × x by the sum), so nothing else
/// still needs it computed.
fn pairs(dag: &VDag, roots: &[VId]) -> Pairs {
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
                let (x, inner) = other(cross(c).filter(|_| used_once(c))?, w)?;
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
        let mut taken: FxHashSet<usize> = FxHashSet::default();
        for (j, &(q, v)) in items.iter().enumerate() {
            if taken.contains(&j) || !used_once(v) {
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
                // Against x × α; α × x is its negative.
                let (alpha, sign) = other(cross(u)?, x)?;
                let value = -(qk * sign);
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
    let mut points: FxHashMap<(VId, bool, VId), FxHashSet<VId>> = FxHashMap::default();
    for (_, p) in &found {
        points
            .entry((p.alpha, p.negated, p.omega))
            .or_default()
            .insert(p.x);
    }
    let mut by_sum: FxHashMap<VId, Vec<Pair>> = FxHashMap::default();
    for (id, p) in found {
        if points[&(p.alpha, p.negated, p.omega)].len() >= 2 {
            by_sum.entry(id).or_default().push(p);
        }
    }
    by_sum
}

/// The program `build` makes with no pairs, or, where sums of `roots` have points of one frame
/// (found only with interning, which forms each frame's K once for all its points), the one it
/// makes with them if that has no more operations of any kind and fewer in all. A frame's K
/// pays for itself in the DAG's arithmetic, but what the scalar program folds or shares (a zero
/// component, a product the interned program already has for another root, a point that is
/// another's in its components) can take that away.
pub(crate) fn both_ways<P>(
    dag: &VDag,
    roots: &[VId],
    intern: bool,
    build: impl Fn(Pairs) -> P,
    count: impl Fn(&P) -> OpCount,
) -> P {
    let found = if intern {
        pairs(dag, roots)
    } else {
        Pairs::default()
    };
    let plain = build(Pairs::default());
    if found.is_empty() {
        return plain;
    }
    let rigid = build(found);
    let (a, b) = (count(&plain), count(&rigid));
    if b.mul <= a.mul && b.add <= a.add && b.neg <= a.neg && b.total() < a.total() {
        rigid
    } else {
        plain
    }
}

/// How many times each node the roots reach is read (a root once more); the nodes they do not
/// reach have no entry.
fn uses(dag: &VDag, roots: &[VId]) -> FxHashMap<VId, usize> {
    let mut live: FxHashSet<VId> = FxHashSet::default();
    let mut stack = roots.to_vec();
    while let Some(v) = stack.pop() {
        if live.insert(v) {
            stack.extend(dag.nodes[v.0 as usize].operands());
        }
    }
    let mut uses: FxHashMap<VId, usize> = live.iter().map(|&v| (v, 0)).collect();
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
    /// The items of a sum node's components, each pair of `pairs` replaced by its c K x. Those
    /// come first: a sum accumulates from the right, so the other items keep the partial sums
    /// they share with other sums.
    pub(super) fn rigid_items(
        &mut self,
        items: &[(Q, VId)],
        pairs: &[Pair],
        out: &[[SId; 3]],
    ) -> [Vec<(Q, SId)>; 3] {
        let taken: FxHashSet<usize> = pairs.iter().flat_map(|p| [p.items.0, p.items.1]).collect();
        let mut comps: [Vec<(Q, SId)>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for p in pairs {
            let k = self.rigid_tensor(out[p.alpha.0 as usize], p.negated, out[p.omega.0 as usize]);
            let x = out[p.x.0 as usize];
            for (i, row) in k.iter().enumerate() {
                let products: Vec<(Q, SId)> = row
                    .iter()
                    .zip(x)
                    .map(|(&(s, e), xj)| (s, self.mul(e, xj)))
                    .collect();
                // (K x)ᵢ summed apart, in two steps, and then added as one item: a sum that
                // carries a recursion (aₖ₊₁ = aₖ + K lₖ) waits one addition for it, not three.
                let kx = self.linear(&products, true);
                comps[i].push((p.coefficient, kx));
            }
        }
        for (i, c) in comps.iter_mut().enumerate() {
            c.extend(
                items
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| !taken.contains(k))
                    .map(|(_, (q, v))| (*q, out[v.0 as usize][i])),
            );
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
    use super::super::{program, OpCount, SDag, SId, SOp};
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

    /// `roots` lowered with interning and folding, with and without the frames' tensors: the
    /// values and counts of each.
    fn both(d: &VDag, roots: &[VId]) -> [(Vec<f64>, OpCount); 2] {
        [false, true].map(|rigid| {
            let mut p = SDag::new(true, true);
            if rigid {
                p.rigid = super::pairs(d, roots);
            }
            let outs = p.lower(d, roots);
            let outs: Vec<[SId; 3]> = roots.iter().map(|r| outs[r.0 as usize]).collect();
            (evaluate(&p, &outs), p.count(&outs.concat()))
        })
    }

    fn assert_close(a: &[f64], b: &[f64]) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-12, "{a:?} {b:?}");
        }
    }

    /// Two points x1, x2 of one frame, each in a sum c_i (σ α × x + ω × (ω × x)) written with the
    /// cross products in the orientations `orient` picks: 0 is ω × (ω × x), 1 ω × (x × ω) with
    /// the sign flipped, 2 (ω × x) × ω flipped, 3 (x × ω) × ω; α × x, or x × α flipped.
    fn frame(d: &mut VDag, c: Q, negated: bool, orient: [usize; 2]) -> ([VId; 2], [VId; 4]) {
        let [a0, alpha, omega, x1, x2] = [0, 1, 2, 3, 4].map(|i| d.add(VNode::Input(letter(i))));
        let sigma = if negated { -Q::one() } else { Q::one() };
        let sum = |d: &mut VDag, base: VId, x: VId, orient: usize| {
            let (ww, s) = match orient {
                0 => (d.cross(omega, x), Q::one()),
                1 => (d.cross(x, omega), -Q::one()),
                2 => (d.cross(omega, x), -Q::one()),
                _ => (d.cross(x, omega), Q::one()),
            };
            let outer = if orient < 2 {
                d.cross(omega, ww)
            } else {
                d.cross(ww, omega)
            };
            let (ax, t) = if orient.is_multiple_of(2) {
                (d.cross(alpha, x), Q::one())
            } else {
                (d.cross(x, alpha), -Q::one())
            };
            d.lin(vec![(Q::one(), base), (c * sigma * t, ax), (c * s, outer)])
        };
        let joint = sum(d, a0, x1, orient[0]);
        let centre = sum(d, joint, x2, orient[1]);
        ([joint, centre], [alpha, omega, x1, x2])
    }

    /// The recursion a hand Newton-Euler writes, two points of one frame (a joint
    /// a₁ = a₀ + α × l + ω × (ω × l), a centre a₁ + α × c + ω × (ω × c)), in every orientation
    /// of the cross products, with α's sign either way: the same numbers as the cross products,
    /// and 6 + 2·9 = 24 multiplications and 9 + 2·9 additions where they take 36 and 30.
    #[test]
    fn two_points_of_one_frame_take_the_tensor() {
        for negated in [false, true] {
            for orient in [[0, 0], [1, 2], [2, 3], [3, 1]] {
                let mut d = VDag::new(true);
                let (roots, _) = frame(&mut d, Q::one(), negated, orient);
                let found = super::pairs(&d, &roots);
                assert_eq!(found.values().map(Vec::len).sum::<usize>(), 2, "{orient:?}");
                let [(want, plain), (got, rigid)] = both(&d, &roots);
                assert_close(&got, &want);
                assert_eq!((plain.mul, plain.add), (36, 30), "{orient:?}");
                assert_eq!((rigid.mul, rigid.add), (24, 27), "{orient:?}");
            }
        }
    }

    /// The DAG's arithmetic is not the program's: where another root reads l × α, c × α, l × ω
    /// and c × ω, the interned program already has the products of α × l and ω × l (its
    /// operands ordered), so taking those apart saves nothing and K costs its own. `program`
    /// keeps the cross products there, and the tensor where it costs no more of any kind (a
    /// coefficient of 2 too: K x is one item, doubled once).
    #[test]
    fn the_program_keeps_the_tensor_only_where_it_costs_no_more() {
        for (c, shared, rigid) in [(1, false, true), (2, false, true), (1, true, false)] {
            let mut d = VDag::new(true);
            let (roots, [alpha, omega, l, x]) = frame(&mut d, Q::from(c), false, [0, 0]);
            let mut roots = roots.to_vec();
            if shared {
                let items = [(l, alpha), (x, alpha), (l, omega), (x, omega)]
                    .map(|(a, b)| (Q::one(), d.cross(a, b)));
                roots.push(d.lin(items.to_vec()));
            }
            let [(want, plain), (_, with)] = both(&d, &roots);
            let (p, outs) = program(&d, &roots, true, true, Vec::new(), None);
            let chosen = p.count(&outs.concat());
            assert_eq!(chosen, if rigid { with } else { plain }, "{c} {shared}");
            assert!(
                chosen.mul <= plain.mul && chosen.add <= plain.add,
                "{c} {shared}"
            );
            assert_close(&evaluate(&p, &outs), &want);
        }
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
