//! Expanded parts with each frame's angular velocity as one letter.
//!
//! A part the lowering must expand (a body's sum over its elements, a tensor applied) is
//! expanded in the *flattened* frame tree: every frame turns directly in the root, with its
//! angular velocity relative to the root as one letter Wₖ, at home in frame k and moving there.
//! The flattened form is a polynomial in the Wₖ and their derivatives d̃ₖⁿWₖ, where the form of
//! the model itself writes each Wₖ out as the sum Ω + w₁ + … + wₖ along the path: a link's
//! I αₖ + ωₖ × (I ωₖ) is two terms here and thirty in the paper's fourth link. Each letter then
//! stands for its value, computed once by [`super::derivatives`] from the model's own letters:
//! Wₖ for ω(k/root), d̃ₖⁿWₖ for d̃ₖⁿ ω(k/root), and a tensor applied to one for the tensor applied
//! to that value ([`VNode::Apply`](crate::vector::VNode::Apply)).
//!
//! Why this is the same polynomial: both trees give every frame the same angular velocity
//! relative to every other (ω(H/F) = Wₕ − W_F there, ω(H/A) − ω(F/A) here), so every rule the
//! engine applies (the transport theorem for letters and tensors, the product rule, the bodies'
//! moments, the identities of its basis) holds with the Wₖ replaced by those values, and the
//! derivatives of a Wₖ seen from any frame are those of ω(k/root). The tests expand every
//! lowering back into the model's letters and compare it with the canonical form.
//!
//! The mode acts on the model's letters: on those of the flattened form by [`Mode::apply`], and
//! on the values the Wₖ stand for as they are built. A value that has parts of more than one
//! degree under a truncation cannot stand for one letter of one degree; such a part is expanded
//! in the model's own tree.
//!
//! [`Mode::apply`]: dtilde_symbolic::Mode::apply

use super::{Graded, Lowering};
use crate::vector::{VDag, VId};
use dtilde_symbolic::mode::degree;
use dtilde_symbolic::poly::{SFactor, VPoly};
use dtilde_symbolic::symbols::{FrameId, Letter, Symbols, VectorId, VectorSym};
use dtilde_symbolic::syntax::Motion;
use dtilde_symbolic::ExprId;
use rustc_hash::FxHashMap;
use std::collections::BTreeSet;

/// A model's symbols with its frame tree flattened.
pub struct Flat {
    /// The symbols: the model's, every frame a child of the root, and the new letters.
    pub symbols: Symbols,
    /// Each new angular velocity's vector and the frame whose angular velocity relative to the
    /// root it is.
    omegas: FxHashMap<VectorId, FrameId>,
}

impl Flat {
    /// `symbols` with every frame turning directly in the root; `None` where no frame is below
    /// another frame than the root (the tree is already flat).
    pub fn new(symbols: &Symbols) -> Option<Flat> {
        let root = symbols.frames.iter().position(|f| f.parent.is_none())?;
        let root = FrameId(root as u32);
        if symbols.frames.iter().all(|f| f.depth <= 1) {
            return None;
        }
        let mut flat = symbols.clone();
        let mut omegas = FxHashMap::default();
        for (k, frame) in symbols.frames.iter().enumerate() {
            let id = FrameId(k as u32);
            if id == root {
                continue;
            }
            let f = &mut flat.frames[k];
            f.parent = Some(root);
            f.depth = 1;
            f.omega = None;
            if !symbols.relative_omega(id, root).is_empty() {
                let v = VectorId(flat.vectors.len() as u32);
                flat.vectors.push(VectorSym {
                    name: format!("W_{}", frame.name),
                    doc: Vec::new(),
                    home: id,
                    motion: Motion::Moves,
                    angular: true,
                });
                flat.frames[k].omega = Some(v);
                omegas.insert(v, id);
            }
        }
        Some(Flat {
            symbols: flat,
            omegas,
        })
    }

    /// The frame whose angular velocity the letter's vector is, if it is one of the new letters.
    fn frame_of(&self, l: Letter) -> Option<FrameId> {
        let atom = l.application().map_or(l, |(_, v)| v);
        self.omegas.get(&atom.vector()).copied()
    }
}

impl Lowering<'_> {
    /// `id` expanded in the flattened tree, the new letters standing for their values; `None`
    /// where that does not apply (no flattened tree, a new letter inside a scalar factor, a
    /// value of more than one degree, a failed expansion), and the caller expands `id` in the
    /// model's own tree.
    pub(super) fn flat_expanded(&mut self, dag: &mut VDag, id: ExprId) -> Option<Graded> {
        let (flat, expander) = self.flat.as_mut()?;
        let flat: &Flat = flat;
        let form = expander.expand_vector(id).ok()?;
        let root = self
            .model
            .symbols
            .frames
            .iter()
            .position(|f| f.parent.is_none())?;
        let root = FrameId(root as u32);
        // The new letters the form holds, by their atoms.
        let mut atoms = BTreeSet::new();
        for (t, _) in &form.terms {
            for f in &t.scalar {
                if !matches!(f, SFactor::Sym(_) | SFactor::Recip(_) | SFactor::Trace(_)) {
                    let mut ls = BTreeSet::new();
                    dtilde_symbolic::poly::factor_letters(f, &mut ls);
                    if ls.iter().any(|&l| flat.frame_of(l).is_some()) {
                        return None;
                    }
                }
            }
            for &l in &t.word {
                if flat.frame_of(l).is_some() {
                    atoms.insert(l.application().map_or(l, |(_, v)| v));
                }
            }
        }
        let frames: Vec<(Letter, FrameId)> = atoms
            .iter()
            .map(|&a| (a, flat.frame_of(a).expect("a new letter")))
            .collect();
        // Each new letter's value: one node of one degree, or none (zero under the mode).
        let mut subst: FxHashMap<Letter, VId> = FxHashMap::default();
        let mut degrees: FxHashMap<Letter, usize> = FxHashMap::default();
        let mut zero: BTreeSet<Letter> = BTreeSet::new();
        for (a, k) in frames {
            let value = self.omega_value(dag, k, root, u32::from(a.order()))?;
            let parts: Vec<(usize, VId)> = value
                .iter()
                .enumerate()
                .filter_map(|(d, v)| v.map(|v| (d, v)))
                .collect();
            match parts.as_slice() {
                [] => {
                    zero.insert(a);
                }
                [(d, v)] => {
                    subst.insert(a, *v);
                    degrees.insert(a, *d);
                }
                _ => return None,
            }
        }
        let atom = |l: &Letter| l.application().map_or(*l, |(_, v)| v);
        self.seen.extend(
            form.letters()
                .into_iter()
                .filter(|l| !degrees.contains_key(&atom(l)) && !zero.contains(&atom(l))),
        );
        // New letters that stand for one node are one letter, so that the factoring groups
        // them (every link of an arm the mode holds fixed turns with Ω).
        let mut first: FxHashMap<VId, Letter> = FxHashMap::default();
        let mut rename: FxHashMap<Letter, Letter> = FxHashMap::default();
        for (&a, &v) in subst.iter().collect::<std::collections::BTreeMap<_, _>>() {
            rename.insert(a, *first.entry(v).or_insert(a));
        }
        let renamed = |l: Letter| match l.application() {
            Some((t, v)) => rename
                .get(&v)
                .and_then(|&r| Letter::applied(t, r))
                .unwrap_or(l),
            None => rename.get(&l).copied().unwrap_or(l),
        };
        let kept = self.mode.apply(&form).kept;
        let mut terms: std::collections::BTreeMap<dtilde_symbolic::poly::Term, dtilde_symbolic::Q> =
            std::collections::BTreeMap::new();
        for (term, q) in &kept.terms {
            if term.word.iter().any(|l| zero.contains(&atom(l))) {
                continue;
            }
            let mut t = term.clone();
            for l in &mut t.word {
                *l = renamed(*l);
            }
            // a × a = 0 at the innermost product of a right-nested word.
            if matches!(t.word.as_slice(), [.., a, b] if a == b) {
                continue;
            }
            let sum = terms.entry(t).or_default();
            *sum = num_traits::CheckedAdd::checked_add(&*sum, q)?;
        }
        let mut parts = vec![VPoly::zero(); self.degrees()];
        for (term, q) in &terms {
            if num_traits::Zero::is_zero(q) {
                continue;
            }
            let own = self.truncation.map_or(0, |t| degree(term, t) as usize);
            let new: usize = term.word.iter().filter_map(|l| degrees.get(&atom(l))).sum();
            if own + new < parts.len() {
                parts[own + new].terms.insert(term.clone(), *q);
            }
        }
        let g: Graded = parts
            .into_iter()
            .map(|p| (!p.is_empty()).then(|| dag.build_substituted(&p, subst.clone())))
            .collect();
        self.memo.insert(id, g.clone());
        Some(g)
    }

    /// The value of d̃ₖⁿWₖ: d̃ₖⁿ ω(k/root) in the model's letters (for n = 1 the recursion's
    /// αₖ, since ω × ω = 0).
    fn omega_value(&mut self, dag: &mut VDag, k: FrameId, root: FrameId, n: u32) -> Option<Graded> {
        if n <= 1 {
            return self.omega(dag, k, root, n, None);
        }
        let mut form = VPoly::zero();
        for (w, sign) in self.model.symbols.relative_omega(k, root) {
            let q = dtilde_symbolic::Q::from(sign as i128);
            form.add_scaled(&VPoly::letter(w), &q, &self.model.limits)
                .ok()?;
        }
        self.deriv_linear(dag, &form, k, n)
    }
}
