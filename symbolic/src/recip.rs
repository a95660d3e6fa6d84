//! Reciprocals of sums of masses: how the engine divides by a mass.
//!
//! A centre of mass is Σ mₖ pₖ / Σ mₖ. The engine carries 1 / Σ mₖ as a scalar factor of its own,
//! `μ` ([`SFactor::Recip`]), with its defining relation μ (m_a + m_b + …) = 1 applied as a
//! rewriting rule: the *lead* mass m_a times μ becomes 1 − (m_b + …) μ. Each reciprocal has its
//! own lead, the first body of its set in declaration order, and no two share one, so the rules'
//! leading monomials are coprime: the rules are a Gröbner basis of the relations, and the reduced
//! form (no monomial holds a lead with its μ) is unique. Exact equivalence stays decidable, and a
//! coefficient stays a rational number, not a rational function.

use crate::collect::Collector;
use crate::poly::{mono_mul_into, Limits, SFactor, SPoly, VPoly, Q};
use crate::symbols::ScalarId;
use crate::DeriveError;
use num_traits::One;
use std::collections::BTreeMap;

/// One reciprocal: the masses it sums, in declaration order, and its lead (the first).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recip {
    /// The masses summed, in declaration order.
    pub masses: Vec<ScalarId>,
}

impl Recip {
    /// The mass the rewriting rule eliminates next to this reciprocal.
    pub fn lead(&self) -> ScalarId {
        self.masses[0]
    }
}

/// A rewriting rule over monomials of variables `V`: `lead · recip → 1 − Σ others · recip`.
#[derive(Debug, Clone)]
pub struct Rule<V> {
    /// The reciprocal's variable.
    pub recip: V,
    /// The lead mass's variable.
    pub lead: V,
    /// The other masses' variables.
    pub others: Vec<V>,
}

/// The rules of a table of reciprocals, over the scalar factors of canonical forms.
pub fn factor_rules(recips: &[Recip]) -> Vec<Rule<SFactor>> {
    recips
        .iter()
        .enumerate()
        .map(|(i, r)| Rule {
            recip: SFactor::Recip(i as u32),
            lead: SFactor::Sym(r.lead()),
            others: r.masses[1..].iter().map(|&m| SFactor::Sym(m)).collect(),
        })
        .collect()
}

/// Appends the reduced form of `q · mono` (a sorted monomial) to `out`.
pub fn reduce<V: Ord + Clone>(mono: Vec<V>, q: Q, rules: &[Rule<V>], out: &mut Vec<(Vec<V>, Q)>) {
    for rule in rules {
        let (Some(r), Some(l)) = (
            mono.iter().position(|v| *v == rule.recip),
            mono.iter().position(|v| *v == rule.lead),
        ) else {
            continue;
        };
        let mut rest = mono.clone();
        rest.remove(r.max(l));
        rest.remove(r.min(l));
        for other in &rule.others {
            let mut m = rest.clone();
            m.push(other.clone());
            m.push(rule.recip.clone());
            m.sort();
            reduce(m, -q, rules, out);
        }
        reduce(rest, q, rules, out);
        return;
    }
    out.push((mono, q));
}

/// The reciprocal whose masses `s` sums, each once with coefficient 1 (`mass(B…)` of the
/// reciprocal's bodies, the total a sum over the bodies multiplies its body-free part by).
pub fn total_of(s: &SPoly, recips: &[Recip]) -> Option<u32> {
    if !recips.iter().any(|r| r.masses.len() == s.terms.len()) {
        return None;
    }
    let mut masses = Vec::with_capacity(s.terms.len());
    for (m, q) in &s.terms {
        match m.as_slice() {
            [SFactor::Sym(x)] if q.is_one() => masses.push(*x),
            _ => return None,
        }
    }
    masses.sort();
    recips
        .iter()
        .position(|r| {
            let mut set = r.masses.clone();
            set.sort();
            set == masses
        })
        .map(|r| r as u32)
}

/// `(Σ mₖ) p` for the masses of reciprocal `r`, with μ (Σ mₖ) = 1 applied where a term holds μ:
/// such a term loses one μ, and every other term is multiplied by each mass. Exact; where every
/// term holds μ, as the system's centre crossed with its acceleration does, the product is no
/// larger than `p` instead of one copy of it per mass for the rules to cancel.
pub fn times_total(
    r: u32,
    recip: &Recip,
    p: &VPoly,
    limits: &Limits,
) -> Result<VPoly, DeriveError> {
    limits.spend(p.len())?;
    let mu = SFactor::Recip(r);
    let mut out = Collector::default();
    let mut scalar = Vec::new();
    for (t, q) in &p.terms {
        if let Some(at) = t.scalar.iter().position(|f| *f == mu) {
            scalar.clear();
            scalar.extend_from_slice(&t.scalar);
            scalar.remove(at);
            out.group(&scalar).add(&t.word, *q, limits)?;
        } else {
            for &m in &recip.masses {
                mono_mul_into(&[SFactor::Sym(m)], &t.scalar, &mut scalar);
                out.group(&scalar).add(&t.word, *q, limits)?;
            }
        }
    }
    Ok(out.finish())
}

/// A vector polynomial with every monomial reduced.
pub fn normalize(p: &VPoly, recips: &[Recip], limits: &Limits) -> Result<VPoly, DeriveError> {
    if recips.is_empty() || p.recips().is_empty() {
        return Ok(p.clone());
    }
    let rules = factor_rules(recips);
    let mut out = crate::collect::Collector::default();
    let mut reduced = Vec::new();
    for (t, q) in &p.terms {
        let applies = |r: &Rule<SFactor>| t.scalar.contains(&r.recip) && t.scalar.contains(&r.lead);
        if !rules.iter().any(applies) {
            // Already reduced, as most terms are: no copy of its monomial.
            out.group(&t.scalar).add(&t.word, *q, limits)?;
            continue;
        }
        reduced.clear();
        reduce(t.scalar.clone(), *q, &rules, &mut reduced);
        for (scalar, q) in reduced.drain(..) {
            out.group(&scalar).add(&t.word, q, limits)?;
        }
    }
    Ok(out.finish())
}

/// The table of a model's reciprocals, built while the model is lowered.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// The reciprocals, by index.
    pub recips: Vec<Recip>,
    by_set: BTreeMap<Vec<ScalarId>, u32>,
}

impl Table {
    /// The index of 1 / Σ masses (sorted, without repeats), or why it cannot be carried.
    pub fn intern(&mut self, masses: Vec<ScalarId>) -> Result<u32, String> {
        if let Some(&i) = self.by_set.get(&masses) {
            return Ok(i);
        }
        let lead = masses[0];
        if self.recips.iter().any(|r| r.lead() == lead) {
            return Err(
                "two centres of mass over different sets of bodies that begin with the \
                 same body are not supported: begin one of the sets with another body"
                    .into(),
            );
        }
        let i = self.recips.len() as u32;
        self.recips.push(Recip {
            masses: masses.clone(),
        });
        self.by_set.insert(masses, i);
        Ok(i)
    }
}

#[cfg(test)]
mod tests {
    use crate::poly::{Limits, SFactor, SPoly, VPoly, Q};
    use std::collections::BTreeSet;

    /// (Σ m) μ = 1 applied on the way gives, once normalised, what scaling by the total does: on
    /// the system's centre crossed with its acceleration (every term holds μ²), and on a form
    /// with terms free of μ too.
    #[test]
    fn times_the_total_mass_equals_scaling_by_it() {
        let model = crate::Model::parse(&format!(
            "{}\nderive oo = p_CO ^ dd[A](p_CO);\nderive mixed = p_CO ^ dd[A](p_CO1 + p_CO);",
            include_str!("../models/paper.dtl")
        ))
        .unwrap();
        let lim = Limits::default();
        let recips = &model.recips.recips;
        let mut total = SPoly::default();
        for m in &recips[0].masses {
            total
                .add_scaled(&SPoly::factor(SFactor::Sym(*m)), &Q::from(1), &lim)
                .unwrap();
        }
        assert_eq!(super::total_of(&total, recips), Some(0));
        for eq in ["oo", "mixed"] {
            let v: VPoly = model
                .expander()
                .expand_vector(model.equation(eq).unwrap().expr)
                .unwrap();
            let fast = super::times_total(0, &recips[0], &v, &lim).unwrap();
            let plain = v.scale(&total, &lim).unwrap();
            assert_eq!(
                super::normalize(&fast, recips, &lim).unwrap(),
                super::normalize(&plain, recips, &lim).unwrap(),
                "{eq}"
            );
            assert!(
                fast.len() < plain.len(),
                "{eq}: {} {}",
                fast.len(),
                plain.len()
            );
        }
    }

    /// The alternative the design weighed: coefficients that are rational functions of the masses.
    /// Its terms are this form's terms grouped by everything but the masses and reciprocals.
    #[test]
    fn reciprocal_letters_against_rational_function_coefficients_on_eq24() {
        let model = crate::Model::paper();
        let mut counts = Vec::new();
        for mode in ["general", "fixed", "limited"] {
            let d = model.derive("eq24", mode).unwrap();
            let grouped: BTreeSet<_> = d
                .form()
                .terms
                .keys()
                .map(|t| {
                    let rest: Vec<SFactor> = t
                        .scalar
                        .iter()
                        .filter(|f| !matches!(f, SFactor::Sym(_) | SFactor::Recip(_)))
                        .copied()
                        .collect();
                    (t.word.clone(), rest)
                })
                .collect();
            counts.push((mode, d.form().len(), grouped.len()));
        }
        assert_eq!(
            counts,
            [
                ("general", 2210, 889),
                ("fixed", 473, 141),
                ("limited", 605, 214)
            ],
            "(mode, terms with reciprocal letters, terms with rational-function coefficients)"
        );
    }
}
