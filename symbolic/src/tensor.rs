//! Symmetric tensors applied to vectors, in the canonical form.
//!
//! A tensor atom d̃H^n T is applied to vector atoms only: the applied letter `(T a)` of
//! [`Letter::applied`]. Applied to a cross product, a symmetric tensor is rewritten with
//! `T (a × b) = tr(T) a × b − (T a) × b − a × (T b)`, the linear form of
//! `(T a) × b + a × (T b) = (tr(T) E − Tᵀ)(a × b)`, which holds for every 3×3 matrix. So every
//! application in a canonical form is one letter, and the Lie basis of [`crate::poly`] carries
//! the rest (`Ω × (I Ω)` is the basis word `[Ω, (I Ω)]`).

use crate::error::DeriveError;
use crate::poly::{Limits, SFactor, SPoly, VPoly, Word, Q};
use crate::symbols::{Letter, TensorLetter};
use num_traits::One;

/// `t · v` for a tensor atom and a canonical vector polynomial.
pub fn apply(t: TensorLetter, v: &VPoly, limits: &Limits) -> Result<VPoly, DeriveError> {
    let mut out = crate::poly::VSum::default();
    for (term, q) in &v.terms {
        let applied = apply_word(t, &term.word, limits)?;
        let scaled = applied.scale(&SPoly::monomial(term.scalar.clone()), limits)?;
        out.add(&scaled, q, limits)?;
    }
    Ok(out.finish())
}

/// `t · w` for one basis word `w`.
fn apply_word(t: TensorLetter, word: &[Letter], limits: &Limits) -> Result<VPoly, DeriveError> {
    match word {
        [] => Ok(VPoly::zero()),
        [a] => Letter::applied(t, *a)
            .map(VPoly::letter)
            .ok_or(DeriveError::NestedTensor),
        [a, rest @ ..] => {
            // T (a × W) = tr(T) a × W − (T a) × W − a × (T W)
            let w = VPoly::from_word(Word::from_slice(rest));
            let whole = VPoly::from_word(Word::from_slice(word));
            let mut out = whole.scale(&SPoly::factor(SFactor::Trace(t)), limits)?;
            let ta = apply_word(t, &[*a], limits)?;
            out.add_scaled(&ta.cross(&w, limits)?, &-Q::one(), limits)?;
            let tw = apply_word(t, rest, limits)?;
            out.add_scaled(&VPoly::letter(*a).cross(&tw, limits)?, &-Q::one(), limits)?;
            Ok(out)
        }
    }
}
