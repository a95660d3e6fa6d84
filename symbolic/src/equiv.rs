//! Exact equivalence: two expressions are equal exactly when their components, expanded as
//! polynomials in the input components, are equal.
//!
//! This is independent of the canonical form of [`crate::poly`]: cross and dot products are
//! multiplied out component by component, so it also judges the canonical form itself.

use crate::arena::{ExprId, Node};
use crate::error::DeriveError;
use crate::model::Model;
use crate::poly::{SFactor, VPoly, Q};
use crate::symbols::{Letter, ScalarId, TensorLetter};
use num_traits::{One, Zero};
use std::collections::BTreeMap;

/// A polynomial in the components of the inputs: monomials are sorted variable lists.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CPoly(BTreeMap<Vec<u64>, Q>);

/// A vector of component polynomials.
pub type CVec = [CPoly; 3];

// Variables: a vector atom's component is its key (whose two top bits are 00 or 01) with the
// component's index in bits 56..58; the other variables have both top bits set.
const OTHER: u64 = 3 << 62;

fn component(l: Letter, i: usize) -> CPoly {
    CPoly::var(l.key() | ((i as u64) << 56))
}

fn scalar_var(s: ScalarId) -> CPoly {
    CPoly::var(OTHER | u64::from(s.0))
}

fn recip_var(r: u32) -> u64 {
    OTHER | (1 << 32) | u64::from(r)
}

/// The component (i, j) of a symmetric tensor atom: one variable for (i, j) and (j, i).
fn tensor_component(t: TensorLetter, i: usize, j: usize) -> CPoly {
    let pair = (i.min(j) * 3 + i.max(j)) as u64;
    CPoly::var(OTHER | (2 << 32) | (u64::from(t.key()) << 4) | pair)
}

fn trace(t: TensorLetter) -> CPoly {
    (0..3).fold(CPoly::default(), |acc, i| {
        acc.add(&tensor_component(t, i, i), Q::one())
    })
}

impl CPoly {
    fn var(v: u64) -> CPoly {
        CPoly([(vec![v], Q::one())].into_iter().collect())
    }

    fn constant(q: Q) -> CPoly {
        let mut p = CPoly::default();
        if !q.is_zero() {
            p.0.insert(Vec::new(), q);
        }
        p
    }

    fn add(&self, other: &CPoly, k: Q) -> CPoly {
        let mut out = self.clone();
        out.add_assign(other, k);
        out
    }

    fn add_assign(&mut self, other: &CPoly, k: Q) {
        for (m, q) in &other.0 {
            self.add_monomial(m.clone(), *q * k);
        }
    }

    fn add_monomial(&mut self, m: Vec<u64>, q: Q) {
        use std::collections::btree_map::Entry;
        match self.0.entry(m) {
            Entry::Vacant(e) => {
                if !q.is_zero() {
                    e.insert(q);
                }
            }
            Entry::Occupied(mut e) => {
                *e.get_mut() += q;
                if e.get().is_zero() {
                    e.remove();
                }
            }
        }
    }

    fn mul(&self, other: &CPoly) -> CPoly {
        let mut out = CPoly::default();
        for (ma, qa) in &self.0 {
            for (mb, qb) in &other.0 {
                let mut m = ma.clone();
                m.extend_from_slice(mb);
                m.sort_unstable();
                out.add_monomial(m, *qa * *qb);
            }
        }
        out
    }
}

fn letter(l: Letter) -> CVec {
    if let Some((t, v)) = l.application() {
        let v = letter(v);
        let row = |i: usize| {
            (0..3).fold(CPoly::default(), |acc, j| {
                acc.add(&tensor_component(t, i, j).mul(&v[j]), Q::one())
            })
        };
        return [row(0), row(1), row(2)];
    }
    [component(l, 0), component(l, 1), component(l, 2)]
}

fn cross(a: &CVec, b: &CVec) -> CVec {
    let m = |i: usize, j: usize| a[i].mul(&b[j]).add(&a[j].mul(&b[i]), -Q::one());
    [m(1, 2), m(2, 0), m(0, 1)]
}

fn dot(a: &CVec, b: &CVec) -> CPoly {
    a[0].mul(&b[0])
        .add(&a[1].mul(&b[1]), Q::one())
        .add(&a[2].mul(&b[2]), Q::one())
}

fn scale(s: &CPoly, v: &CVec) -> CVec {
    [s.mul(&v[0]), s.mul(&v[1]), s.mul(&v[2])]
}

fn add(a: &CVec, b: &CVec) -> CVec {
    [
        a[0].add(&b[0], Q::one()),
        a[1].add(&b[1], Q::one()),
        a[2].add(&b[2], Q::one()),
    ]
}

/// The component polynomials of a canonical form.
pub fn components(p: &VPoly) -> CVec {
    let mut sum = CVec::default();
    for (t, q) in &p.terms {
        let mut it = t.word.iter().rev();
        let mut v = it.next().map(|&l| letter(l)).unwrap_or_default();
        for &l in it {
            v = cross(&letter(l), &v);
        }
        let s = monomial(*q, &t.scalar);
        for (acc, c) in sum.iter_mut().zip(scale(&s, &v)) {
            acc.add_assign(&c, Q::one());
        }
    }
    sum
}

/// A vector or scalar of component polynomials.
enum Comp {
    Vector(CVec),
    Scalar(CPoly),
}

/// The component polynomials of an arena expression, multiplied out as written; only its
/// derivatives go through the engine (there is no other way to remove them).
pub fn expr_components(model: &Model, id: ExprId) -> Result<CVec, DeriveError> {
    let rules = recip_rules(model);
    match comp(model, id)? {
        Comp::Vector(v) => Ok(v.map(|c| c.reduced(&rules))),
        Comp::Scalar(_) => Ok(CVec::default()),
    }
}

/// The rules of [`crate::recip`] over component variables.
fn recip_rules(model: &Model) -> Vec<crate::recip::Rule<u64>> {
    let var = |s: ScalarId| OTHER | u64::from(s.0);
    model
        .recips
        .recips
        .iter()
        .enumerate()
        .map(|(i, r)| crate::recip::Rule {
            recip: recip_var(i as u32),
            lead: var(r.lead()),
            others: r.masses[1..].iter().map(|&m| var(m)).collect(),
        })
        .collect()
}

impl CPoly {
    /// The polynomial with every monomial reduced by the reciprocals' relations.
    fn reduced(&self, rules: &[crate::recip::Rule<u64>]) -> CPoly {
        if rules.is_empty() {
            return self.clone();
        }
        let mut out = CPoly::default();
        for (m, q) in &self.0 {
            let mut parts = Vec::new();
            crate::recip::reduce(m.clone(), *q, rules, &mut parts);
            for (m, q) in parts {
                out.add_monomial(m, q);
            }
        }
        out
    }
}

fn comp(model: &Model, id: ExprId) -> Result<Comp, DeriveError> {
    let arena = &model.arena;
    Ok(match arena.node(id) {
        Node::Letter(l) => Comp::Vector(letter(*l)),
        Node::Scalar(s) => Comp::Scalar(scalar_var(*s)),
        Node::Const(q) => Comp::Scalar(CPoly::constant(*q)),
        Node::Sum(items) => {
            let mut parts = items.iter().map(|&i| comp(model, i));
            let first = parts.next().expect("a sum has an operand")?;
            parts.try_fold(first, |acc, p| {
                Ok(match (acc, p?) {
                    (Comp::Vector(a), Comp::Vector(b)) => Comp::Vector(add(&a, &b)),
                    (Comp::Scalar(a), Comp::Scalar(b)) => Comp::Scalar(a.add(&b, Q::one())),
                    _ => unreachable!("kind-checked sums"),
                })
            })?
        }
        Node::Mul(s, x) => match (comp(model, *s)?, comp(model, *x)?) {
            (Comp::Scalar(s), Comp::Vector(v)) => Comp::Vector(scale(&s, &v)),
            (Comp::Scalar(s), Comp::Scalar(t)) => Comp::Scalar(s.mul(&t)),
            _ => unreachable!("kind-checked products"),
        },
        Node::Cross(a, b) => match (comp(model, *a)?, comp(model, *b)?) {
            (Comp::Vector(a), Comp::Vector(b)) => Comp::Vector(cross(&a, &b)),
            _ => unreachable!("kind-checked cross products"),
        },
        Node::Dot(a, b) => match (comp(model, *a)?, comp(model, *b)?) {
            (Comp::Vector(a), Comp::Vector(b)) => Comp::Scalar(dot(&a, &b)),
            _ => unreachable!("kind-checked dot products"),
        },
        Node::Recip(r) => Comp::Scalar(CPoly::var(recip_var(*r))),
        // A sum over elements has no other value than its reduction by the engine.
        Node::MassSum { .. } | Node::Apply { .. } => Comp::Vector(components(&model.expand(id)?)),
        Node::Deriv { .. } => match model.expander().expand(id)? {
            crate::arena::Expanded::Vector(v) => Comp::Vector(components(&v)),
            crate::arena::Expanded::Scalar(s) => Comp::Scalar(scalar_components(&s)),
        },
    })
}

/// `q` times a product of scalar factors, as a component polynomial.
fn monomial(q: Q, factors: &[SFactor]) -> CPoly {
    factors.iter().fold(CPoly::constant(q), |p, f| {
        p.mul(&match *f {
            SFactor::Sym(x) => scalar_var(x),
            SFactor::Dot(a, b) => dot(&letter(a), &letter(b)),
            SFactor::Triple(a, b, c) => dot(&letter(a), &cross(&letter(b), &letter(c))),
            SFactor::Trace(t) => trace(t),
            SFactor::Recip(r) => CPoly::var(recip_var(r)),
        })
    })
}

fn scalar_components(s: &crate::poly::SPoly) -> CPoly {
    s.terms.iter().fold(CPoly::default(), |acc, (m, q)| {
        acc.add(&monomial(*q, m), Q::one())
    })
}

/// Whether two canonical forms are exactly equal, component by component. Two equal canonical
/// forms are equivalent without computing their components (those of a long word cost about
/// its length to the fourth).
pub fn equivalent(a: &VPoly, b: &VPoly) -> bool {
    a == b || components(a) == components(b)
}
