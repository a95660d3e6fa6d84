//! Modes: the assumptions of a driving mode, applied to a fully expanded form.
//!
//! A mode zeroes atoms (a symbol or a derivative that is identically zero, so its higher
//! derivatives are too; a vector fixed in its home frame) and truncates by degree in declared
//! small letters. Both act on the canonical expansion, never on an unexpanded form: a product of
//! angular velocities hidden inside d̃k(…) is still a product.

use crate::poly::{factor_letters, SFactor, Term, VPoly};
use crate::symbols::{Letter, ScalarId, VectorId};
use crate::terms::Terms;
use std::collections::{BTreeMap, BTreeSet};

/// Terms of degree `degree` or more in `letters` and `scalars` are dropped.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Truncation {
    /// The small letters (an angular velocity itself, never its derivative, in the paper).
    pub letters: BTreeSet<Letter>,
    /// The small scalar symbols.
    pub scalars: BTreeSet<ScalarId>,
    /// The degree from which terms are dropped.
    pub degree: u32,
}

/// A mode of a model.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Mode {
    /// The mode's name (`general`, `fixed`, `limited`).
    pub name: String,
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// For each zeroed vector symbol, the lowest derivative order that is zero.
    pub zero_from: BTreeMap<VectorId, u8>,
    /// Scalar symbols that are zero.
    pub zero_scalars: BTreeSet<ScalarId>,
    /// Degree truncations.
    pub truncations: Vec<Truncation>,
}

/// The result of applying a mode: what it keeps and what its truncation drops.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Applied {
    /// The terms the mode keeps.
    pub kept: VPoly,
    /// The terms the truncations drop (after zeroing): the neglected part of the approximation.
    pub neglected: VPoly,
}

impl Mode {
    /// The mode without assumptions.
    pub fn general() -> Mode {
        Mode {
            name: "general".into(),
            ..Mode::default()
        }
    }

    /// Whether the mode makes a letter identically zero (an applied tensor, when its vector atom
    /// is).
    pub fn zeroes(&self, l: Letter) -> bool {
        self.zero_from
            .get(&l.vector())
            .is_some_and(|&from| l.order() >= from)
    }

    fn term_zeroed(&self, t: &Term) -> bool {
        if t.word.iter().any(|&l| self.zeroes(l)) {
            return true;
        }
        t.scalar.iter().any(|f| match f {
            SFactor::Sym(s) => self.zero_scalars.contains(s),
            _ => {
                let mut ls = BTreeSet::new();
                factor_letters(f, &mut ls);
                ls.iter().any(|&l| self.zeroes(l))
            }
        })
    }

    fn truncated(&self, t: &Term) -> bool {
        self.truncations.iter().any(|tr| degree(t, tr) >= tr.degree)
    }

    /// Applies the mode to a fully expanded form.
    pub fn apply(&self, p: &VPoly) -> Applied {
        // Both parts come out in order, so each is taken as it is, sorted.
        let (neglected, kept): (Vec<_>, Vec<_>) = p
            .terms
            .iter()
            .filter(|(t, _)| !self.term_zeroed(t))
            .map(|(t, q)| (t.clone(), *q))
            .partition(|(t, _)| self.truncated(t));
        Applied {
            kept: VPoly {
                terms: Terms::from_sorted(kept),
            },
            neglected: VPoly {
                terms: Terms::from_sorted(neglected),
            },
        }
    }
}

/// The degree of a term in a truncation's small letters and scalars, with multiplicity.
pub fn degree(t: &Term, tr: &Truncation) -> u32 {
    // An applied tensor (T a) has the degree of its vector atom: tensors are of degree 0.
    let small = |l: &&Letter| {
        let atom = l.application().map_or(**l, |(_, v)| v);
        tr.letters.contains(&atom)
    };
    let mut d = t.word.iter().filter(small).count() as u32;
    for f in &t.scalar {
        d += match *f {
            SFactor::Sym(s) => u32::from(tr.scalars.contains(&s)),
            SFactor::Dot(a, b) => [a, b].iter().filter(small).count() as u32,
            SFactor::Triple(a, b, c) => [a, b, c].iter().filter(small).count() as u32,
            SFactor::Trace(_) | SFactor::Recip(_) => 0,
        };
    }
    d
}
