//! A vector that the positions of a mass-weighted sum all add, taken out of it once.
//!
//! A structured lowering writes each body's position from the model's reference point: link k's
//! centre is p_CO1 + p_O1O2 + … + p_OkGk, so Σ mₖ pₖ adds p_CO1 into the positions where they
//! leave O₁ (two vector additions in the paper's chain, one per branch), where the hand form
//! writes them from O₁ and adds (Σ mₖ) p_CO1 once, as one multiply-add a component.
//! [`VDag::offsets`] does that in any sum with two scaled items or more, Σ qₖ μₖ xₖ (μₖ a monomial
//! of scalars), whose vectors xₖ add one vector y (an item of their sums, reached through sums
//! only) with coefficients cₖ:
//!
//! - Σ qₖ μₖ xₖ = Σ qₖ μₖ (xₖ − cₖ y) + (Σ qₖ cₖ μₖ) y, the y taken out that the most items add;
//!   xₖ − cₖ y is xₖ's tree of sums with y's item left out, so the sums it shares with other
//!   nodes (O₂ on the way to G₂, G₃ and G₄) stay shared.
//! - A centre c = ρ Σ mₖ xₖ, ρ the reciprocal of a total mass M whose every other body is at the
//!   reference point, is read in differences xⱼ − c that do not depend on the reference point.
//!   With every xₖ adding y once, c − y = ρ Σ mₖ xₖ + (ρ Σₖ mₖ − 1) y = ρ (Σ mₖ (xₖ − y) − m′ y),
//!   m′ the masses not in the sum (ρ M = 1): the centre from y's end. A difference whose other
//!   items add y as often as it subtracts c is written from there, (xⱼ − y) − (c − y); another
//!   reader of c reads (c − y) + y. The moment about O in eq24 limited takes this form, as its
//!   hand form takes O from O₁.
//!
//! Only products that the sum alone reads are changed. A position that other nodes read too is
//! then computed both ways, as it was and from y's end, which the op count weighs. Each step is
//! exact (sums regrouped, and ρ M = 1), which the tests show by expanding the DAG back and
//! reducing it by the reciprocals' rules; whether it saves an operation depends on how the
//! positions branch, so the kernels keep it only where the program is smaller
//! ([`VDag::rewritings`]).

use super::{VDag, VId, VNode};
use dtilde_symbolic::poly::{SFactor, Q};
use dtilde_symbolic::recip::Rule;
use num_traits::{CheckedAdd, CheckedMul, One, Zero};
use rustc_hash::FxHashMap;
use std::collections::BTreeMap;

/// How many nodes the items of one vector's sums may reach when they are read for an offset.
const OFFSET_NODES: usize = 64;

/// A sum's offset taken out: the vector `y`, and for each of its items that adds it (by index),
/// its coefficient of `y`.
struct Offset {
    y: VId,
    adds: BTreeMap<usize, Q>,
}

/// A centre ρ Σ mₖ xₖ whose sum's offset is taken out: the sum, and the masses of ρ's total
/// that are not in it.
struct Centre {
    sum: usize,
    absent: Vec<SFactor>,
}

impl VDag {
    /// The DAG of `roots` with an offset taken out of each mass-weighted sum that has one, the
    /// differences from its centres written from the offset's end, and the new roots; `None`
    /// where no sum has one, or on an overflow. `rules` are the reciprocals' (each its lead mass
    /// and the others).
    pub fn offsets(&self, roots: &[VId], rules: &[Rule<SFactor>]) -> Option<(VDag, Vec<VId>)> {
        let uses = self.uses(roots);
        let mut offsets: FxHashMap<usize, Offset> = FxHashMap::default();
        for (i, node) in self.nodes.iter().enumerate() {
            if let (VNode::Lin(items), true) = (node, uses[i] > 0) {
                if let Some(o) = self.offset(items, &uses) {
                    offsets.insert(i, o);
                }
            }
        }
        if offsets.is_empty() {
            return None;
        }
        let mut centres: FxHashMap<usize, Centre> = FxHashMap::default();
        for (i, node) in self.nodes.iter().enumerate() {
            if let (VNode::Scaled(f, s), true) = (node, uses[i] > 0) {
                if let Some(c) = self.centre(f, *s, &offsets, rules) {
                    centres.insert(i, c);
                }
            }
        }
        let mut b = Builder {
            old: self,
            new: VDag::new(true),
            map: vec![None; self.nodes.len()],
            stripped: FxHashMap::default(),
        };
        // Each centre from its offset's end, c − y.
        let mut moved: FxHashMap<usize, VId> = FxHashMap::default();
        for i in 0..self.nodes.len() {
            if uses[i] == 0 {
                continue;
            }
            let v = match &self.nodes[i] {
                VNode::Lin(items) => {
                    let items = match self.difference_offset(items, &centres, &offsets) {
                        Some(y) => b.difference(items, y, &centres, &moved)?,
                        None => match offsets.get(&i) {
                            Some(o) => b.taken_out(items, o, true)?,
                            None => b.mapped(items),
                        },
                    };
                    b.new.lin(items)
                }
                VNode::Scaled(f, _) if centres.contains_key(&i) => {
                    let c = &centres[&i];
                    let o = &offsets[&c.sum];
                    let VNode::Lin(items) = &self.nodes[c.sum] else {
                        unreachable!("a centre's sum is a sum")
                    };
                    let mut items = b.taken_out(items, o, false)?;
                    let y = b.at(o.y);
                    if !c.absent.is_empty() {
                        let others = c.absent.iter().map(|m| (vec![*m], Q::one())).collect();
                        let m_y = b.new.poly(others, y);
                        items.push((-Q::one(), m_y));
                    }
                    let sum = b.new.lin(items);
                    let from_end = b.new.scaled(f.clone(), sum);
                    moved.insert(i, from_end);
                    b.new.lin(vec![(Q::one(), from_end), (Q::one(), y)])
                }
                node => {
                    let node = node.map_operands(|y| b.at(y));
                    b.new.add(node)
                }
            };
            b.map[i] = Some(v);
        }
        let roots = roots
            .iter()
            .map(|r| b.map[r.0 as usize])
            .collect::<Option<Vec<_>>>()?;
        Some(b.new.reachable(&roots))
    }

    /// The vectors a node adds through its sums (zeros left out); `None` past [`OFFSET_NODES`]
    /// nodes or on an overflow.
    fn adds(&self, v: VId) -> Option<BTreeMap<VId, Q>> {
        let mut out = BTreeMap::new();
        let mut budget = OFFSET_NODES;
        self.written_into(Q::one(), v, &mut out, &mut budget)?;
        out.retain(|_, q| !q.is_zero());
        Some(out)
    }

    /// The offset of the sum `items`: of the vectors its scaled items (each read by this sum
    /// alone) add, the one that most of them add, two at least (the first such by node, for a
    /// tie).
    fn offset(&self, items: &[(Q, VId)], uses: &[u32]) -> Option<Offset> {
        let mut by_y: BTreeMap<VId, BTreeMap<usize, Q>> = BTreeMap::new();
        for (j, (_, v)) in items.iter().enumerate() {
            let VNode::Scaled(_, x) = &self.nodes[v.0 as usize] else {
                continue;
            };
            if uses[v.0 as usize] != 1 {
                continue;
            }
            let Some(adds) = self.adds(*x) else {
                continue;
            };
            for (y, c) in adds {
                by_y.entry(y).or_default().insert(j, c);
            }
        }
        let (y, adds) = by_y
            .into_iter()
            .filter(|(_, adds)| adds.len() >= 2)
            .max_by_key(|(y, adds)| (adds.len(), std::cmp::Reverse(*y)))?;
        Some(Offset { y, adds })
    }

    /// The centre `f` times the sum `s`: `f` one reciprocal ρ, every item of `s` one mass of
    /// ρ's total (each once) times a vector that adds the offset once; the masses of the total
    /// not in the sum.
    fn centre(
        &self,
        f: &[SFactor],
        s: VId,
        offsets: &FxHashMap<usize, Offset>,
        rules: &[Rule<SFactor>],
    ) -> Option<Centre> {
        let [r @ SFactor::Recip(_)] = f else {
            return None;
        };
        let o = offsets.get(&(s.0 as usize))?;
        let rule = rules.iter().find(|rule| rule.recip == *r)?;
        let mut absent: Vec<SFactor> = std::iter::once(rule.lead)
            .chain(rule.others.iter().copied())
            .collect();
        let VNode::Lin(items) = &self.nodes[s.0 as usize] else {
            return None;
        };
        for (j, (q, v)) in items.iter().enumerate() {
            let VNode::Scaled(m, _) = &self.nodes[v.0 as usize] else {
                return None;
            };
            let at = absent.iter().position(|a| m.as_slice() == [*a])?;
            if !q.is_one() || o.adds.get(&j) != Some(&Q::one()) {
                return None;
            }
            absent.remove(at);
        }
        Some(Centre {
            sum: s.0 as usize,
            absent,
        })
    }

    /// The offset a difference from a centre is written from: a sum with one item −q c, c a
    /// centre, whose other items add the centre's offset q times together.
    fn difference_offset(
        &self,
        items: &[(Q, VId)],
        centres: &FxHashMap<usize, Centre>,
        offsets: &FxHashMap<usize, Offset>,
    ) -> Option<VId> {
        let mut found = items
            .iter()
            .filter(|(_, v)| centres.contains_key(&(v.0 as usize)));
        let (q, c) = found.next()?;
        if found.next().is_some() {
            return None;
        }
        let y = offsets[&centres[&(c.0 as usize)].sum].y;
        let mut total = Q::zero();
        for (p, v) in items.iter().filter(|(_, v)| v != c) {
            let adds = self.adds(*v)?;
            total = total.checked_add(&p.checked_mul(adds.get(&y).unwrap_or(&Q::zero()))?)?;
        }
        (total == -*q).then_some(y)
    }
}

/// The new DAG as the old one's nodes are rewritten into it.
struct Builder<'a> {
    old: &'a VDag,
    new: VDag,
    map: Vec<Option<VId>>,
    /// Old nodes with an offset left out of their sums, by node and offset.
    stripped: FxHashMap<(VId, VId), Option<VId>>,
}

impl Builder<'_> {
    fn at(&self, v: VId) -> VId {
        self.map[v.0 as usize].expect("children first")
    }

    fn mapped(&self, items: &[(Q, VId)]) -> Vec<(Q, VId)> {
        items.iter().map(|(q, v)| (*q, self.at(*v))).collect()
    }

    /// Old node `v` with every item `y` left out of its sums, all the way down (so that it is
    /// v − c y, c what it adds of `y`); `None` where nothing is left.
    fn without(&mut self, v: VId, y: VId) -> Option<VId> {
        if v == y {
            return None;
        }
        if let Some(s) = self.stripped.get(&(v, y)) {
            return *s;
        }
        let s = match &self.old.nodes[v.0 as usize] {
            VNode::Lin(items) => {
                let items: Vec<(Q, VId)> = items
                    .clone()
                    .into_iter()
                    .filter_map(|(q, w)| self.without(w, y).map(|s| (q, s)))
                    .collect();
                (!items.is_empty()).then(|| self.new.lin(items))
            }
            _ => Some(self.at(v)),
        };
        self.stripped.insert((v, y), s);
        s
    }

    /// The sum `items` with its offset taken out of the scaled items that add it, and, with
    /// `add`, the offset times their weights added once: `None` on an overflow.
    fn taken_out(&mut self, items: &[(Q, VId)], o: &Offset, add: bool) -> Option<Vec<(Q, VId)>> {
        let mut out = Vec::new();
        let mut weights: BTreeMap<Vec<SFactor>, Q> = BTreeMap::new();
        for (j, (q, v)) in items.iter().enumerate() {
            let (Some(c), VNode::Scaled(m, x)) = (o.adds.get(&j), &self.old.nodes[v.0 as usize])
            else {
                out.push((*q, self.at(*v)));
                continue;
            };
            if let Some(x) = self.without(*x, o.y) {
                out.push((*q, self.new.scaled(m.clone(), x)));
            }
            let w = weights.entry(m.clone()).or_insert_with(Q::zero);
            *w = w.checked_add(&q.checked_mul(c)?)?;
        }
        if add {
            let weights: Vec<_> = weights.into_iter().filter(|(_, q)| !q.is_zero()).collect();
            if !weights.is_empty() {
                let y = self.at(o.y);
                out.push((Q::one(), self.new.poly(weights, y)));
            }
        }
        Some(out)
    }

    /// A difference from a centre written from the offset `y`'s end: the centre from there,
    /// the other items with `y` left out.
    fn difference(
        &mut self,
        items: &[(Q, VId)],
        y: VId,
        centres: &FxHashMap<usize, Centre>,
        moved: &FxHashMap<usize, VId>,
    ) -> Option<Vec<(Q, VId)>> {
        let mut out = Vec::new();
        for (q, v) in items {
            if centres.contains_key(&(v.0 as usize)) {
                out.push((*q, *moved.get(&(v.0 as usize))?));
            } else if let Some(s) = self.without(*v, y) {
                out.push((*q, s));
            }
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dtilde_symbolic::poly::{Limits, VPoly};
    use dtilde_symbolic::symbols::{Letter, ScalarId, VectorId};

    fn letters<const N: usize>(d: &mut VDag) -> [VId; N] {
        std::array::from_fn(|i| d.input(Letter::new(VectorId(i as u32), false, 0)))
    }

    fn mass(i: u32) -> Vec<SFactor> {
        vec![SFactor::Sym(ScalarId(i))]
    }

    fn one(v: VId) -> (Q, VId) {
        (Q::one(), v)
    }

    /// m₁ (c + a) + m₂ (c + b + e) + m₃ (c + b + f), the positions of a branching chain from
    /// C: c is taken out, (m₁ + m₂ + m₃) c, and b + e, b + f keep b + … shared; the DAG
    /// expands back to the same polynomial.
    #[test]
    fn an_offset_that_every_position_adds_is_added_once() {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let [c, a, b, e, f] = letters(&mut d);
        let ca = d.lin(vec![one(c), one(a)]);
        let cb = d.lin(vec![one(c), one(b)]);
        let cbe = d.lin(vec![one(cb), one(e)]);
        let cbf = d.lin(vec![one(cb), one(f)]);
        let items = [(1, ca), (2, cbe), (3, cbf)]
            .map(|(m, x)| one(d.scaled(mass(m), x)))
            .to_vec();
        let root = d.lin(items);
        let (new, roots) = d.offsets(&[root], &[]).expect("an offset");
        assert_eq!(
            new.expand(roots[0], &lim).unwrap(),
            d.expand(root, &lim).unwrap()
        );
        let VNode::Lin(items) = &new.nodes[roots[0].0 as usize] else {
            panic!("a sum")
        };
        // m₁ a, m₂ (b + e), m₃ (b + f) and (m₁ + m₂ + m₃) c.
        assert_eq!(items.len(), 4);
        let poly = items
            .iter()
            .find_map(|(_, v)| match &new.nodes[v.0 as usize] {
                VNode::Poly(ms, y) => Some((ms.len(), *y)),
                _ => None,
            })
            .expect("the offset times the total");
        assert_eq!(poly.0, 3);
        assert!(matches!(new.nodes[poly.1 .0 as usize], VNode::Input(_)));
        // b + e and b + f: b is not taken out of the sums, and no sum adds c.
        let sums = new
            .nodes
            .iter()
            .filter(|n| matches!(n, VNode::Lin(items) if items.iter().any(|(_, v)| *v == poly.1)));
        assert_eq!(sums.count(), 0);
    }

    /// A sum whose scaled items share no vector, or only one item has it, or whose product is
    /// read elsewhere, is left alone.
    #[test]
    fn no_offset_without_two_items_that_add_it() {
        let mut d = VDag::new(true);
        let [c, a, b] = letters(&mut d);
        let ca = d.lin(vec![one(c), one(a)]);
        let x = d.scaled(mass(1), ca);
        let y = d.scaled(mass(2), b);
        let root = d.lin(vec![one(x), one(y)]);
        assert!(d.offsets(&[root], &[]).is_none());
        // m₁ (c + a) + m₂ (c + b), with m₁ (c + a) read by a product too.
        let cb = d.lin(vec![one(c), one(b)]);
        let z = d.scaled(mass(2), cb);
        let sum = d.lin(vec![one(x), one(z)]);
        let read = d.cross(x, a);
        let root = d.lin(vec![one(sum), one(read)]);
        assert!(d.offsets(&[root], &[]).is_none());
    }

    /// The moment about a centre, Σ (xₖ − ρ Σ mⱼ xⱼ) × mₖ aₖ with ρ = 1 / (m₀ + m₁ + m₂) and
    /// body 0 at the reference point: from the offset's end, ρ (Σ mⱼ (xⱼ − c) − m₀ c), with the
    /// same value once ρ M = 1 is applied, and the differences (g₁ + h₁) − c′ and g₂ − c′.
    #[test]
    fn differences_from_a_centre_are_written_from_the_offset() {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let [c, g1, g2, a1, a2, h1] = letters(&mut d);
        // Three items, so that the sum's own flattening cannot take c out of x₁ − c: only the
        // rewriting does.
        let x1 = d.lin(vec![one(c), one(g1), one(h1)]);
        let x2 = d.lin(vec![one(c), one(g2)]);
        let s1 = d.scaled(mass(1), x1);
        let s2 = d.scaled(mass(2), x2);
        let sum = d.lin(vec![one(s1), one(s2)]);
        let rho = SFactor::Recip(0);
        let centre = d.scaled(vec![rho], sum);
        let mut terms = Vec::new();
        for (x, a, m) in [(x1, a1, 1), (x2, a2, 2)] {
            let r = d.lin(vec![one(x), (-Q::one(), centre)]);
            let ma = d.scaled(mass(m), a);
            terms.push(one(d.cross(r, ma)));
        }
        let root = d.lin(terms);
        let rules = [Rule {
            recip: rho,
            lead: SFactor::Sym(ScalarId(0)),
            others: vec![SFactor::Sym(ScalarId(1)), SFactor::Sym(ScalarId(2))],
        }];
        let (new, roots) = d.offsets(&[root], &rules).expect("an offset");
        let recips = [dtilde_symbolic::recip::Recip {
            masses: vec![ScalarId(0), ScalarId(1), ScalarId(2)],
        }];
        let norm = |p: &VPoly| dtilde_symbolic::recip::normalize(p, &recips, &lim).unwrap();
        assert_eq!(
            norm(&new.expand(roots[0], &lim).unwrap()),
            norm(&d.expand(root, &lim).unwrap())
        );
        // No sum reads c but the centre's own (m₀ c, subtracted).
        let c_read = new
            .nodes
            .iter()
            .filter(|n| n.operands().contains(&VId(0)))
            .count();
        assert_eq!(c_read, 1, "{:?}", new.nodes);
        // The differences are g₁ − c′ and g₂ − c′.
        let diffs = new
            .nodes
            .iter()
            .filter(|n| matches!(n, VNode::Lin(items) if items.len() == 2 && items.iter().any(|(q, _)| *q == -Q::one())))
            .count();
        assert!(diffs >= 2, "{:?}", new.nodes);
    }
}
