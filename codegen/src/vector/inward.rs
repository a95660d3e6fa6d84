//! Scalar factors moved inward, onto the operand that differs.
//!
//! Taken body by body, a sum over bodies is Σₖ mₖ (a_C + d̃Ω × pₖ + Ω × (Ω × pₖ)): each body's
//! mass multiplies the whole of its part, so the distributive pass sees no two products that
//! share an operand, and every body pays for its own cross products. [`VDag::inward`] moves each
//! factor as far in as it goes:
//!
//! - m (Σ qᵢ vᵢ) = Σ qᵢ (m vᵢ), the sum spliced into the sum that reads it;
//! - m (a × b) = a × (m b), onto the operand read only here (the right one if both are, or
//!   neither);
//! - in a sum, the items that scale one node are collected: Σ cᵢ v = (Σ cᵢ) v, one scalar
//!   polynomial times v (m_C a_C + m₁ a_C + … = M a_C).
//!
//! The example becomes M a_C + Σₖ d̃Ω × (mₖ pₖ) + Σₖ Ω × (Ω × (mₖ pₖ)), which the distributive
//! pass then writes d̃Ω × S + Ω × (Ω × S) with S = Σₖ mₖ pₖ computed once, as a person writes the
//! first moment of an assembly. Only nodes that nothing else reads are taken apart, so nothing is
//! computed twice; each step is an identity (the cross product is bilinear), which the tests show
//! by expanding the DAG back.

use super::{reduced, Coefficient, VDag, VId, VNode};
use dtilde_symbolic::poly::{SFactor, Q};
use dtilde_symbolic::recip::Rule;
use num_traits::{CheckedMul, One};
use std::collections::BTreeMap;

impl VDag {
    /// The DAG of `roots` with its scalar factors moved inward and the items of one node in a
    /// sum collected, and the new roots; `None` where nothing moves.
    pub fn inward(&self, roots: &[VId], rules: &[Rule<SFactor>]) -> Option<(VDag, Vec<VId>)> {
        let uses = self.uses(roots);
        let mut m = Mover {
            old: self,
            uses: &uses,
            rules,
            new: VDag::new(true),
            map: vec![None; self.nodes.len()],
            moved: false,
        };
        let roots: Vec<VId> = roots.iter().map(|r| m.node(*r)).collect::<Option<_>>()?;
        m.moved.then_some((m.new, roots))
    }
}

struct Mover<'a> {
    old: &'a VDag,
    uses: &'a [u32],
    rules: &'a [Rule<SFactor>],
    new: VDag,
    /// Each old node's new node, once made.
    map: Vec<Option<VId>>,
    /// Whether a factor moved or items were collected.
    moved: bool,
}

/// Whether a coefficient is a rational alone, and which.
fn rational(c: &Coefficient) -> Option<Q> {
    match c.as_slice() {
        [(m, q)] if m.is_empty() => Some(*q),
        _ => None,
    }
}

impl Mover<'_> {
    fn once(&self, x: VId) -> bool {
        self.uses[x.0 as usize] == 1
    }

    /// `c · d`, reduced by the reciprocals' rules; `None` on an overflow.
    fn times(&self, c: &Coefficient, d: &Coefficient) -> Option<Coefficient> {
        let mut terms = Vec::with_capacity(c.len() * d.len());
        for (m, p) in c {
            for (n, q) in d {
                let mut mono: Vec<SFactor> = m.iter().chain(n).cloned().collect();
                mono.sort();
                terms.push((mono, p.checked_mul(q)?));
            }
        }
        reduced(terms, self.rules)
    }

    /// The new node of old node `x`.
    fn node(&mut self, x: VId) -> Option<VId> {
        if let Some(v) = self.map[x.0 as usize] {
            return Some(v);
        }
        let v = match &self.old.nodes[x.0 as usize] {
            VNode::Lin(items) => {
                let terms = items.iter().map(|(q, y)| (vec![(Vec::new(), *q)], *y));
                self.sum(terms.collect())?
            }
            VNode::Scaled(f, y) => self.scale(vec![(f.clone(), Q::one())], *y)?,
            VNode::Poly(c, y) => self.scale(c.clone(), *y)?,
            node => {
                let node = node.clone();
                let mut failed = false;
                let node = node.map_operands(|y| {
                    self.node(y).unwrap_or_else(|| {
                        failed = true;
                        y
                    })
                });
                if failed {
                    return None;
                }
                self.new.add(node)
            }
        };
        self.map[x.0 as usize] = Some(v);
        Some(v)
    }

    /// The new node of `c` times old node `y`, the factor moved into `y` where only this reads
    /// it.
    fn scale(&mut self, c: Coefficient, y: VId) -> Option<VId> {
        if let Some(q) = rational(&c) {
            let v = self.node(y)?;
            return Some(self.new.lin(vec![(q, v)]));
        }
        if self.once(y) {
            match &self.old.nodes[y.0 as usize] {
                VNode::Lin(items) => {
                    self.moved = true;
                    let terms: Option<Vec<_>> = items
                        .iter()
                        .map(|(q, z)| Some((self.times(&c, &vec![(Vec::new(), *q)])?, *z)))
                        .collect();
                    return self.sum(terms?);
                }
                VNode::Cross(a, b) => {
                    let (a, b) = (*a, *b);
                    self.moved = true;
                    // Onto the operand read only here; the right one if both are, or neither.
                    if self.once(a) && !self.once(b) {
                        let (a, b) = (self.scale(c, a)?, self.node(b)?);
                        return Some(self.new.cross(a, b));
                    }
                    let (a, b) = (self.node(a)?, self.scale(c, b)?);
                    return Some(self.new.cross(a, b));
                }
                VNode::Scaled(f, z) => {
                    let c = self.times(&c, &vec![(f.clone(), Q::one())])?;
                    return self.scale(c, *z);
                }
                VNode::Poly(d, z) => {
                    let c = self.times(&c, d)?;
                    return self.scale(c, *z);
                }
                _ => {}
            }
        }
        let v = self.node(y)?;
        Some(self.written(c, v))
    }

    /// `c` times new node `v`, as a node: a constant term of `c` is a coefficient of `v`, the
    /// rest a scaled node or a polynomial times `v` (whose monomials are not empty).
    fn written(&mut self, c: Coefficient, v: VId) -> VId {
        let (constant, rest): (Coefficient, Coefficient) =
            c.into_iter().partition(|(m, _)| m.is_empty());
        let mut items: Vec<(Q, VId)> = constant.into_iter().map(|(_, q)| (q, v)).collect();
        match rest.as_slice() {
            [] => {}
            [(m, q)] => {
                let x = self.new.scaled(m.clone(), v);
                items.push((*q, x));
            }
            _ => items.push((Q::one(), self.new.poly(rest, v))),
        }
        self.new.lin(items)
    }

    /// The new node of the old sum `Σ cᵢ yᵢ`: the sums and scaled nodes only it reads spliced in,
    /// then the items of one node collected.
    fn sum(&mut self, terms: Vec<(Coefficient, VId)>) -> Option<VId> {
        let mut flat: Vec<(Coefficient, VId)> = Vec::new();
        self.splice(terms, &mut flat)?;
        let mut by_node: BTreeMap<VId, Vec<Coefficient>> = BTreeMap::new();
        for (c, y) in flat {
            by_node.entry(y).or_default().push(c);
        }
        let mut items = Vec::new();
        for (y, cs) in by_node {
            let c = if cs.len() == 1 {
                cs.into_iter().next().expect("one coefficient")
            } else {
                // A change where two items that scale the node merge into one polynomial, or
                // terms cancel: a constant beside one monomial is written apart again.
                let scaling = |c: &Coefficient| c.iter().filter(|(m, _)| !m.is_empty()).count();
                let parts = cs.iter().filter(|c| scaling(c) > 0).count();
                let before: usize = cs.iter().map(scaling).sum();
                let c = reduced(cs.into_iter().flatten(), self.rules)?;
                if parts > 1 || scaling(&c) < before {
                    self.moved = true;
                }
                c
            };
            if c.is_empty() {
                continue;
            }
            let v = match rational(&c) {
                Some(q) => {
                    let v = self.node(y)?;
                    (q, v)
                }
                None => (Q::one(), self.scale(c, y)?),
            };
            items.push(v);
        }
        Some(self.new.lin(items))
    }

    /// `terms` with each sum or scaled node only they read spliced in, its coefficients
    /// multiplied through.
    fn splice(
        &self,
        terms: Vec<(Coefficient, VId)>,
        out: &mut Vec<(Coefficient, VId)>,
    ) -> Option<()> {
        for (c, y) in terms {
            if !self.once(y) {
                out.push((c, y));
                continue;
            }
            match &self.old.nodes[y.0 as usize] {
                VNode::Lin(items) => {
                    let inner: Option<Vec<_>> = items
                        .iter()
                        .map(|(q, z)| Some((self.times(&c, &vec![(Vec::new(), *q)])?, *z)))
                        .collect();
                    self.splice(inner?, out)?;
                }
                VNode::Scaled(f, z) => {
                    let c = self.times(&c, &vec![(f.clone(), Q::one())])?;
                    self.splice(vec![(c, *z)], out)?;
                }
                VNode::Poly(d, z) => {
                    let c = self.times(&c, d)?;
                    self.splice(vec![(c, *z)], out)?;
                }
                _ => out.push((c, y)),
            }
        }
        Some(())
    }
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

    fn m(i: u32) -> SFactor {
        SFactor::Sym(ScalarId(i))
    }

    fn crosses(d: &VDag, root: VId) -> usize {
        let uses = d.uses(&[root]);
        d.nodes
            .iter()
            .zip(uses)
            .filter(|(n, u)| matches!(n, VNode::Cross(..)) && *u > 0)
            .count()
    }

    /// Σₖ mₖ (a + w × pₖ + Ω × (Ω × pₖ)) over three bodies, with the platform's m₀ a: the masses
    /// move onto the positions, a is scaled once by m₀ + m₁ + m₂ + m₃, and once distributed the
    /// products are w × S and Ω × (Ω × S), S = Σ mₖ pₖ. Expanded back and evaluated.
    #[test]
    fn masses_move_onto_the_positions_and_the_shared_parts_are_collected() {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let [a, om, w] = [0, 1, 2].map(|k| input(&mut d, k));
        let mut items = vec![(Q::one(), d.scaled(vec![m(0)], a))];
        for k in 1..4 {
            let p = input(&mut d, 2 + k);
            let x = d.cross(om, p);
            let y = d.cross(om, x);
            let z = d.cross(w, p);
            let part = d.lin(vec![(Q::one(), a), (Q::one(), y), (Q::one(), z)]);
            items.push((Q::one(), d.scaled(vec![m(k)], part)));
        }
        let root = d.lin(items);
        let (moved, roots) = d.inward(&[root], &[]).expect("the factors move");
        let (dist, droots) = moved.distributed(&roots);
        let want = d.expand(root, &lim).unwrap();
        assert_eq!(moved.expand(roots[0], &lim).unwrap(), want);
        assert_eq!(dist.expand(droots[0], &lim).unwrap(), want);
        let (x, y) = (
            evaluate_with(&d, root, Vec::new()),
            evaluate_with(&dist, droots[0], Vec::new()),
        );
        for i in 0..3 {
            assert!((x[i] - y[i]).abs() < 1e-12, "{x:?} {y:?}");
        }
        // a is read once, by one polynomial in the four masses.
        let polys: Vec<usize> = moved
            .nodes
            .iter()
            .filter_map(|n| match n {
                VNode::Poly(c, v) if *v == VId(0) => Some(c.len()),
                _ => None,
            })
            .collect();
        assert_eq!(polys, vec![4]);
        assert_eq!(crosses(&d, root), 9);
        assert_eq!(crosses(&dist, droots[0]), 3);
    }

    /// A factor on a product that another node reads stays where it is; a rational factor is a
    /// coefficient and moves nothing.
    #[test]
    fn a_factor_stays_on_a_node_that_others_read() {
        let mut d = VDag::new(true);
        let [p, om] = [0, 1].map(|k| input(&mut d, k));
        let x = d.cross(om, p);
        let s = d.scaled(vec![m(3)], x);
        let y = d.cross(x, p);
        let root = d.lin(vec![(Q::one(), s), (Q::one(), y)]);
        assert!(d.inward(&[root], &[]).is_none());
    }

    /// m₃ x + m₄ x + 2 x, x read twice: collected into one node of x, (m₃ + m₄) x + 2 x, the
    /// constant a coefficient (a polynomial's monomials are never empty). Expanded back and
    /// evaluated; m₃ x + 2 x alone has nothing to collect.
    #[test]
    fn items_of_one_node_with_a_constant_are_collected() {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let [p, om] = [0, 1].map(|k| input(&mut d, k));
        let x = d.cross(om, p);
        let (s3, s4) = (d.scaled(vec![m(3)], x), d.scaled(vec![m(4)], x));
        let alone = d.lin(vec![(Q::one(), s3), (Q::from(2), x)]);
        assert!(d.inward(&[alone], &[]).is_none());
        let root = d.lin(vec![(Q::one(), s3), (Q::one(), s4), (Q::from(2), x)]);
        let (moved, roots) = d.inward(&[root], &[]).expect("collected");
        assert_eq!(
            moved.expand(roots[0], &lim).unwrap(),
            d.expand(root, &lim).unwrap()
        );
        let (want, got) = (
            evaluate_with(&d, root, Vec::new()),
            evaluate_with(&moved, roots[0], Vec::new()),
        );
        for i in 0..3 {
            assert!((want[i] - got[i]).abs() < 1e-12, "{want:?} {got:?}");
        }
        let polys: Vec<usize> = moved
            .nodes
            .iter()
            .filter_map(|n| match n {
                VNode::Poly(c, _) => Some(c.len()),
                _ => None,
            })
            .collect();
        assert_eq!(polys, vec![2], "{:?}", moved.nodes);
        assert_eq!(crosses(&moved, roots[0]), 1);
    }

    /// m₁ (a × (b + c)) with b + c read only there: the factor moves to the right operand and
    /// through the sum; m₂² ((a + e) × e) with e read by another product: onto the left operand,
    /// the one read only here.
    #[test]
    fn a_factor_goes_to_the_operand_read_only_here() {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let [a, b, c, e] = [0, 1, 2, 3].map(|k| input(&mut d, k));
        let bc = d.lin(vec![(Q::one(), b), (Q::one(), c)]);
        let x = d.cross(a, bc);
        let sx = d.scaled(vec![m(1)], x);
        // (a + e) × e, with e read by other products: the factor goes onto a + e.
        let ae = d.lin(vec![(Q::one(), a), (Q::one(), e)]);
        let y = d.cross(ae, e);
        let sy = d.scaled(vec![m(2), m(2)], y);
        let z = d.cross(e, b);
        let root = d.lin(vec![(Q::one(), sx), (Q::from(-3), sy), (Q::one(), z)]);
        let (moved, roots) = d.inward(&[root], &[]).expect("the factors move");
        assert_eq!(
            moved.expand(roots[0], &lim).unwrap(),
            d.expand(root, &lim).unwrap()
        );
        // Every factor reached an input: m₁ b, m₁ c, m₂² a and m₂² e (the sum a + e taken apart).
        let mut scaled: Vec<(Vec<SFactor>, VId)> = moved
            .nodes
            .iter()
            .filter_map(|n| match n {
                VNode::Scaled(f, v) => Some((f.clone(), *v)),
                _ => None,
            })
            .collect();
        scaled.sort();
        let at = |v: VId| moved.nodes.iter().position(|n| *n == d.nodes[v.0 as usize]);
        let mut want: Vec<(Vec<SFactor>, VId)> = [
            (vec![m(1)], b),
            (vec![m(1)], c),
            (vec![m(2), m(2)], a),
            (vec![m(2), m(2)], e),
        ]
        .into_iter()
        .map(|(f, v)| (f, VId(at(v).expect("an input") as u32)))
        .collect();
        want.sort();
        assert_eq!(scaled, want, "{:?}", moved.nodes);
        let (x, y) = (
            evaluate_with(&d, root, Vec::new()),
            evaluate_with(&moved, roots[0], Vec::new()),
        );
        for i in 0..3 {
            assert!((x[i] - y[i]).abs() < 1e-12, "{x:?} {y:?}");
        }
    }
}
