//! Exact equivalence: two expressions are equal exactly when their components, expanded as
//! polynomials in the input components, are equal.
//!
//! This is independent of the canonical form of [`crate::poly`]: cross and dot products are
//! multiplied out component by component, so it also judges the canonical form itself.

use crate::arena::{ExprId, Node};
use crate::error::DeriveError;
use crate::model::Model;
use crate::poly::{add_q, mul_q, Limits, SFactor, VPoly, Q};
use crate::symbols::{Letter, ScalarId, TensorLetter};
use num_traits::{One, Zero};
use std::collections::BTreeMap;

/// A polynomial in the components of the inputs: each monomial is its variables in increasing
/// order, each with its exponent.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CPoly(BTreeMap<Mono, Q>);

/// A monomial: variables in increasing order, each once, with its exponent. A word of n letters
/// has monomials of degree n in at most six variables, so this stays a few pairs long where a
/// list of its variables with repeats would be n long.
type Mono = Vec<(u64, u32)>;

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

fn trace(t: TensorLetter) -> Result<CPoly, DeriveError> {
    (0..3).try_fold(CPoly::default(), |acc, i| {
        acc.add(&tensor_component(t, i, i), Q::one())
    })
}

/// The product of two monomials.
fn times(a: &[(u64, u32)], b: &[(u64, u32)]) -> Mono {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push((a[i].0, a[i].1 + b[j].1));
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

/// A monomial as the sorted list of its variables, each repeated by its exponent, the form
/// [`crate::recip::reduce`] takes; and back.
fn repeated(m: &[(u64, u32)]) -> Vec<u64> {
    m.iter()
        .flat_map(|&(v, e)| std::iter::repeat_n(v, e as usize))
        .collect()
}

fn grouped(vars: &[u64]) -> Mono {
    let mut out: Mono = Vec::new();
    for &v in vars {
        match out.last_mut() {
            Some((last, e)) if *last == v => *e += 1,
            _ => out.push((v, 1)),
        }
    }
    out
}

impl CPoly {
    fn var(v: u64) -> CPoly {
        CPoly([(vec![(v, 1)], Q::one())].into_iter().collect())
    }

    fn constant(q: Q) -> CPoly {
        let mut p = CPoly::default();
        if !q.is_zero() {
            p.0.insert(Vec::new(), q);
        }
        p
    }

    fn add(&self, other: &CPoly, k: Q) -> Result<CPoly, DeriveError> {
        let mut out = self.clone();
        out.add_assign(other, k)?;
        Ok(out)
    }

    fn add_assign(&mut self, other: &CPoly, k: Q) -> Result<(), DeriveError> {
        for (m, q) in &other.0 {
            self.add_monomial(m.clone(), mul_q(q, &k)?)?;
        }
        Ok(())
    }

    /// Adds `q` times a monomial; the coefficients are exact, and one that would overflow is
    /// [`DeriveError::Overflow`] (the coefficients of a long word's components grow as
    /// multinomials).
    fn add_monomial(&mut self, m: Mono, q: Q) -> Result<(), DeriveError> {
        use std::collections::btree_map::Entry;
        match self.0.entry(m) {
            Entry::Vacant(e) => {
                if !q.is_zero() {
                    e.insert(q);
                }
            }
            Entry::Occupied(mut e) => {
                let sum = add_q(e.get(), &q)?;
                if sum.is_zero() {
                    e.remove();
                } else {
                    *e.get_mut() = sum;
                }
            }
        }
        Ok(())
    }

    /// The product, its pairs of monomials spent from the work budget, or
    /// [`DeriveError::ComparisonLimit`].
    fn mul(&self, other: &CPoly, limits: &Limits) -> Result<CPoly, DeriveError> {
        limits
            .spend(self.0.len().saturating_mul(other.0.len()))
            .map_err(|_| DeriveError::ComparisonLimit {
                limit: limits.work_limit,
            })?;
        let mut out = CPoly::default();
        for (ma, qa) in &self.0 {
            for (mb, qb) in &other.0 {
                out.add_monomial(times(ma, mb), mul_q(qa, qb)?)?;
            }
        }
        Ok(out)
    }
}

fn letter(l: Letter, limits: &Limits) -> Result<CVec, DeriveError> {
    if let Some((t, v)) = l.application() {
        let v = letter(v, limits)?;
        let row = |i: usize| {
            (0..3).try_fold(CPoly::default(), |acc, j| {
                acc.add(&tensor_component(t, i, j).mul(&v[j], limits)?, Q::one())
            })
        };
        return Ok([row(0)?, row(1)?, row(2)?]);
    }
    Ok([component(l, 0), component(l, 1), component(l, 2)])
}

fn cross(a: &CVec, b: &CVec, limits: &Limits) -> Result<CVec, DeriveError> {
    let m = |i: usize, j: usize| {
        a[i].mul(&b[j], limits)?
            .add(&a[j].mul(&b[i], limits)?, -Q::one())
    };
    Ok([m(1, 2)?, m(2, 0)?, m(0, 1)?])
}

fn dot(a: &CVec, b: &CVec, limits: &Limits) -> Result<CPoly, DeriveError> {
    a[0].mul(&b[0], limits)?
        .add(&a[1].mul(&b[1], limits)?, Q::one())?
        .add(&a[2].mul(&b[2], limits)?, Q::one())
}

fn scale(s: &CPoly, v: &CVec, limits: &Limits) -> Result<CVec, DeriveError> {
    Ok([
        s.mul(&v[0], limits)?,
        s.mul(&v[1], limits)?,
        s.mul(&v[2], limits)?,
    ])
}

fn add(a: &CVec, b: &CVec) -> Result<CVec, DeriveError> {
    Ok([
        a[0].add(&b[0], Q::one())?,
        a[1].add(&b[1], Q::one())?,
        a[2].add(&b[2], Q::one())?,
    ])
}

/// The component polynomials of a canonical form. Each pair of monomials multiplied is spent
/// from `limits`' work budget: the components of a word of n letters have about n² monomials
/// each, so that a long word costs about n⁴ pairs.
pub fn components(p: &VPoly, limits: &Limits) -> Result<CVec, DeriveError> {
    let mut sum = CVec::default();
    for (t, q) in &p.terms {
        let mut it = t.word.iter().rev();
        let mut v = match it.next() {
            Some(&l) => letter(l, limits)?,
            None => CVec::default(),
        };
        for &l in it {
            v = cross(&letter(l, limits)?, &v, limits)?;
        }
        let s = monomial(*q, &t.scalar, limits)?;
        for (acc, c) in sum.iter_mut().zip(scale(&s, &v, limits)?) {
            acc.add_assign(&c, Q::one())?;
        }
    }
    Ok(sum)
}

/// A vector or scalar of component polynomials.
enum Comp {
    Vector(CVec),
    Scalar(CPoly),
}

/// The component polynomials of an arena expression, multiplied out as written; only its
/// derivatives go through the engine (there is no other way to remove them). Spends from the
/// model's work budget, as the derivation of its derivatives does.
pub fn expr_components(model: &Model, id: ExprId) -> Result<CVec, DeriveError> {
    let rules = recip_rules(model);
    let limits = model.limits.fresh();
    match comp(model, id, &limits)? {
        Comp::Vector([x, y, z]) => Ok([x.reduced(&rules)?, y.reduced(&rules)?, z.reduced(&rules)?]),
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
    fn reduced(&self, rules: &[crate::recip::Rule<u64>]) -> Result<CPoly, DeriveError> {
        if rules.is_empty() {
            return Ok(self.clone());
        }
        let mut out = CPoly::default();
        for (m, q) in &self.0 {
            let mut parts = Vec::new();
            crate::recip::reduce(repeated(m), *q, rules, &mut parts);
            for (m, q) in parts {
                out.add_monomial(grouped(&m), q)?;
            }
        }
        Ok(out)
    }
}

fn comp(model: &Model, id: ExprId, limits: &Limits) -> Result<Comp, DeriveError> {
    let arena = &model.arena;
    Ok(match arena.node(id) {
        Node::Letter(l) => Comp::Vector(letter(*l, limits)?),
        Node::Scalar(s) => Comp::Scalar(scalar_var(*s)),
        Node::Const(q) => Comp::Scalar(CPoly::constant(*q)),
        Node::Sum(items) => {
            let mut parts = items.iter().map(|&i| comp(model, i, limits));
            let first = parts.next().expect("a sum has an operand")?;
            parts.try_fold(first, |acc, p| {
                Ok(match (acc, p?) {
                    (Comp::Vector(a), Comp::Vector(b)) => Comp::Vector(add(&a, &b)?),
                    (Comp::Scalar(a), Comp::Scalar(b)) => Comp::Scalar(a.add(&b, Q::one())?),
                    _ => unreachable!("kind-checked sums"),
                })
            })?
        }
        Node::Mul(s, x) => match (comp(model, *s, limits)?, comp(model, *x, limits)?) {
            (Comp::Scalar(s), Comp::Vector(v)) => Comp::Vector(scale(&s, &v, limits)?),
            (Comp::Scalar(s), Comp::Scalar(t)) => Comp::Scalar(s.mul(&t, limits)?),
            _ => unreachable!("kind-checked products"),
        },
        Node::Cross(a, b) => match (comp(model, *a, limits)?, comp(model, *b, limits)?) {
            (Comp::Vector(a), Comp::Vector(b)) => Comp::Vector(cross(&a, &b, limits)?),
            _ => unreachable!("kind-checked cross products"),
        },
        Node::Dot(a, b) => match (comp(model, *a, limits)?, comp(model, *b, limits)?) {
            (Comp::Vector(a), Comp::Vector(b)) => Comp::Scalar(dot(&a, &b, limits)?),
            _ => unreachable!("kind-checked dot products"),
        },
        Node::Recip(r) => Comp::Scalar(CPoly::var(recip_var(*r))),
        // A sum over elements has no other value than its reduction by the engine.
        Node::MassSum { .. } | Node::Apply { .. } => {
            Comp::Vector(components(&model.expand(id)?, limits)?)
        }
        Node::Deriv { .. } => match model.expander().expand(id)? {
            crate::arena::Expanded::Vector(v) => Comp::Vector(components(&v, limits)?),
            crate::arena::Expanded::Scalar(s) => Comp::Scalar(scalar_components(&s, limits)?),
        },
    })
}

/// `q` times a product of scalar factors, as a component polynomial.
fn monomial(q: Q, factors: &[SFactor], limits: &Limits) -> Result<CPoly, DeriveError> {
    factors.iter().try_fold(CPoly::constant(q), |p, f| {
        let factor = match *f {
            SFactor::Sym(x) => scalar_var(x),
            SFactor::Dot(a, b) => dot(&letter(a, limits)?, &letter(b, limits)?, limits)?,
            SFactor::Triple(a, b, c) => dot(
                &letter(a, limits)?,
                &cross(&letter(b, limits)?, &letter(c, limits)?, limits)?,
                limits,
            )?,
            SFactor::Trace(t) => trace(t)?,
            SFactor::Recip(r) => CPoly::var(recip_var(r)),
        };
        p.mul(&factor, limits)
    })
}

fn scalar_components(s: &crate::poly::SPoly, limits: &Limits) -> Result<CPoly, DeriveError> {
    s.terms.iter().try_fold(CPoly::default(), |acc, (m, q)| {
        acc.add(&monomial(*q, m, limits)?, Q::one())
    })
}

/// Whether two canonical forms are exactly equal, component by component. Two equal canonical
/// forms are equivalent without computing their components; otherwise the components' products
/// are spent from `limits`' work budget, and a comparison that would take more stops at the work
/// limit.
pub fn equivalent(a: &VPoly, b: &VPoly, limits: &Limits) -> Result<bool, DeriveError> {
    Ok(a == b || components(a, limits)? == components(b, limits)?)
}
