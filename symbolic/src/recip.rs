//! Reciprocals of sums of masses: how the engine divides by a mass.
//!
//! A centre of mass is Σ mₖ pₖ / Σ mₖ. The engine carries 1 / Σ mₖ as a scalar factor of its own,
//! `μ` ([`SFactor::Recip`]), with its defining relation μ (m_a + m_b + …) = 1 applied as a
//! rewriting rule: the *lead* mass m_a times μ becomes 1 − (m_b + …) μ. Each reciprocal has its
//! own lead, the first body of its set in declaration order, and no two share one, so the rules'
//! leading monomials are coprime: the rules are a Gröbner basis of the relations, and the reduced
//! form (no monomial holds a lead with its μ) is unique. Exact equivalence stays decidable, and a
//! coefficient stays a rational number, not a rational function.

use crate::poly::{Limits, SFactor, VPoly, Q};
use crate::symbols::ScalarId;
use crate::DeriveError;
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
    use crate::poly::SFactor;
    use std::collections::BTreeSet;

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
