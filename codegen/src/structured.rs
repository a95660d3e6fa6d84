//! A kernel by the model's structure: the equation as written, expanded only where it must be.
//!
//! The canonical form of a dynamics equation is a polynomial in which every product of sums is
//! multiplied out: eq24's p_O × d̃²p_O is 1642 terms, where the structure is one cross product of
//! two vectors, each a short polynomial. Here the equation's arena expression is lowered as
//! written (sums stay sums, cross products and scalar multiples stay operations on vectors), down
//! to the nodes that only an expansion gives a value (local derivatives, sums over the elements
//! of one body, tensors applied, dot products). Those are expanded by the engine and factored as
//! any canonical form is. A sum over bodies is lowered through the form the engine expands it by
//! (the parts free of the element and linear in it summed once, [`Arena::resolve`]).
//!
//! A mode acts on each expanded part. Its zero assumptions are a homomorphism of the polynomials,
//! so they commute with the sums and products between the parts. Its truncation by degree in the
//! small letters is carried by grading: every value is lowered as its parts of each degree below
//! the truncation's, a product of parts of degrees i and j is a part of degree i + j, and what
//! would reach the truncation's degree is never formed. Degrees only add in a product, and every
//! derivative (which lowers a degree) is inside an expanded part, so this is the truncation of
//! the whole expansion. The `_with_neglected` companions keep the canonical program.
//! Whether the structured or the canonical program is emitted is decided by their op counts
//! ([`crate::Kernel::program_of`]); the two are equal as polynomials, which
//! [`crate::vector::VDag::expand`] checks in the tests by expanding the DAG back.
//!
//! [`Arena::resolve`]: dtilde_symbolic::Arena::resolve

use crate::vector::{VDag, VId};
use dtilde_symbolic::arena::{Expanded, Expander, Kind, Node};
use dtilde_symbolic::mode::{degree, Mode, Truncation};
use dtilde_symbolic::poly::{SFactor, VPoly, Q};
use dtilde_symbolic::{ExprId, Model};
use num_traits::{One, Zero};
use std::collections::{BTreeSet, HashMap};

/// What a structured lowering reads: its letters and scalar symbols, to be checked against the
/// kernel's inputs (a letter that cancels in the canonical form is no input of the kernel).
#[derive(Debug, Default)]
pub struct Reads {
    /// The vector, applied-tensor and tensor letters of the expanded parts.
    pub forms: Vec<VPoly>,
    /// The scalar symbols of the scalar multiples, with those their reciprocals sum.
    pub scalars: BTreeSet<dtilde_symbolic::symbols::ScalarId>,
}

/// A value by its degree in the mode's small letters, below the truncation's degree (one part,
/// of degree 0, for a mode without a truncation); `None` where that part is zero.
type Graded = Vec<Option<VId>>;

/// Lowers equation expressions of one model by their structure.
pub struct Lowering<'m> {
    model: &'m Model,
    mode: &'m Mode,
    /// The mode's truncation, if it has one.
    truncation: Option<&'m Truncation>,
    expander: Expander<'m>,
    memo: HashMap<ExprId, Graded>,
    /// What the lowered nodes read.
    pub reads: Reads,
}

impl<'m> Lowering<'m> {
    /// A lowering of `model`'s expressions under `mode`; `None` for a mode with more than one
    /// truncation.
    pub fn new(model: &'m Model, mode: &'m Mode) -> Option<Self> {
        if mode.truncations.len() > 1 {
            return None;
        }
        Some(Lowering {
            model,
            mode,
            truncation: mode.truncations.first(),
            expander: model.expander(),
            memo: HashMap::new(),
            reads: Reads::default(),
        })
    }

    /// The number of degrees kept.
    fn degrees(&self) -> usize {
        self.truncation.map_or(1, |t| t.degree as usize)
    }

    /// The DAG node of the vector expression `id` under the mode, or `None` where an expansion
    /// fails (the canonical kernel reports it).
    pub fn lower(&mut self, dag: &mut VDag, id: ExprId) -> Option<VId> {
        let g = self.graded(dag, id)?;
        let items: Vec<(Q, VId)> = g.into_iter().flatten().map(|v| (Q::one(), v)).collect();
        Some(if items.is_empty() {
            dag.build(&VPoly::zero(), true)
        } else {
            dag.lin(items)
        })
    }

    fn graded(&mut self, dag: &mut VDag, id: ExprId) -> Option<Graded> {
        let id = self.model.arena.resolve(id);
        if let Some(v) = self.memo.get(&id) {
            return Some(v.clone());
        }
        let n = self.degrees();
        let mut by: Vec<Vec<(Q, VId)>> = vec![Vec::new(); n];
        match self.model.arena.node(id).clone() {
            Node::Sum(items) => {
                for i in items {
                    for (d, v) in self.graded(dag, i)?.into_iter().enumerate() {
                        by[d].extend(v.map(|v| (Q::one(), v)));
                    }
                }
            }
            Node::Cross(a, b) => {
                let (a, b) = (self.graded(dag, a)?, self.graded(dag, b)?);
                for (i, x) in a.iter().enumerate() {
                    for (j, y) in b.iter().enumerate().take(n - i) {
                        if let (Some(x), Some(y)) = (x, y) {
                            by[i + j].push((Q::one(), dag.cross(*x, *y)));
                        }
                    }
                }
            }
            Node::Mul(s, x) if self.model.arena.kind(x) == Kind::Vector => match self.scalar(s)? {
                Some(monomials) => {
                    let x = self.graded(dag, x)?;
                    // By the scalar's degree: a constant term scales `x` itself, the rest of a
                    // degree is one scalar times `x`.
                    let mut scalars: Vec<Vec<(Vec<SFactor>, Q)>> = vec![Vec::new(); n];
                    for (m, q) in monomials {
                        let d = self.scalar_degree(&m);
                        if d < n {
                            scalars[d].push((m, q));
                        }
                    }
                    for (ds, monomials) in scalars.into_iter().enumerate() {
                        let (constant, monomials): (Vec<_>, Vec<_>) =
                            monomials.into_iter().partition(|(m, _)| m.is_empty());
                        for (dx, v) in x.iter().enumerate().take(n - ds) {
                            let Some(v) = *v else { continue };
                            by[ds + dx].extend(constant.iter().map(|(_, q)| (*q, v)));
                            if !monomials.is_empty() {
                                by[ds + dx].push((Q::one(), dag.poly(monomials.clone(), v)));
                            }
                        }
                    }
                }
                None => return self.expanded(dag, id),
            },
            _ => return self.expanded(dag, id),
        }
        let g: Graded = by
            .into_iter()
            .map(|items| (!items.is_empty()).then(|| dag.lin(items)))
            .collect();
        self.memo.insert(id, g.clone());
        Some(g)
    }

    /// A scalar monomial's degree in the truncation's small scalars.
    fn scalar_degree(&self, m: &[SFactor]) -> usize {
        let Some(t) = self.truncation else { return 0 };
        m.iter()
            .filter(|f| matches!(f, SFactor::Sym(s) if t.scalars.contains(s)))
            .count()
    }

    /// The monomials of a scalar expression made of symbols and reciprocals (with the mode's zero
    /// scalars dropped); `None` inside for one that holds vectors (a dot product), which is
    /// expanded with its vector instead.
    #[allow(clippy::type_complexity)]
    fn scalar(&mut self, s: ExprId) -> Option<Option<Vec<(Vec<SFactor>, Q)>>> {
        let Expanded::Scalar(p) = self.expander.expand(s).ok()? else {
            return None;
        };
        let mut out = Vec::new();
        for (m, q) in p.terms {
            let mut zero = false;
            for f in &m {
                match *f {
                    SFactor::Sym(x) => {
                        zero |= self.mode.zero_scalars.contains(&x);
                        self.reads.scalars.insert(x);
                    }
                    SFactor::Recip(r) => self
                        .reads
                        .scalars
                        .extend(self.model.recips.recips[r as usize].masses.iter().copied()),
                    _ => return Some(None),
                }
            }
            if !zero && !q.is_zero() {
                out.push((m, q));
            }
        }
        Some(Some(out))
    }

    /// `id` expanded by the engine, the mode applied (its zero assumptions, and its truncation,
    /// which a term of a part keeps through every product only if it keeps it alone), split by
    /// degree, each part factored.
    fn expanded(&mut self, dag: &mut VDag, id: ExprId) -> Option<Graded> {
        let form = self.expander.expand_vector(id).ok()?;
        let kept = self.mode.apply(&form).kept;
        let mut parts = vec![VPoly::zero(); self.degrees()];
        match self.truncation {
            None => parts[0] = kept,
            Some(t) => {
                for (term, q) in &kept.terms {
                    let d = degree(term, t) as usize;
                    parts[d].terms.insert(term.clone(), *q);
                }
            }
        }
        let g: Graded = parts
            .into_iter()
            .map(|p| {
                (!p.is_empty()).then(|| {
                    let v = dag.build(&p, true);
                    self.reads.forms.push(p);
                    v
                })
            })
            .collect();
        self.memo.insert(id, g.clone());
        Some(g)
    }
}

#[cfg(test)]
mod tests {
    use crate::{Kernel, Options};
    use dtilde_symbolic::poly::Limits;
    use dtilde_symbolic::Model;

    /// Every structured lowering of the paper's kernels, expanded back from its DAG and reduced
    /// by the reciprocals' rules, is the kernel's canonical form exactly; and the dynamics
    /// kernels are emitted from it, with fewer operations.
    #[test]
    fn structured_kernels_expand_back_to_their_canonical_forms() {
        let model = Model::paper();
        let lim = Limits::default();
        let mut emitted = Vec::new();
        for eq in ["eq7", "eq21", "eq31", "eq16", "eq24", "eq32"] {
            for mode in ["general", "fixed", "limited"] {
                let k = Kernel::new(&model, eq, mode).unwrap();
                let (dag, root) = k.structured.as_ref().expect("a structured lowering");
                let back = dag.expand(*root, &lim).unwrap();
                let back =
                    dtilde_symbolic::recip::normalize(&back, &model.recips.recips, &lim).unwrap();
                assert_eq!(back, k.kept, "{eq} {mode}");
                if k.is_structured() {
                    let (c, s) = (k.count(Options::OPTIMISED), k.emitted_count());
                    assert!(s.mul + s.add + s.neg < c.mul + c.add + c.neg);
                    emitted.push(format!("{eq}_{mode}"));
                }
            }
        }
        assert_eq!(
            emitted,
            [
                "eq16_general",
                "eq16_fixed",
                "eq16_limited",
                "eq24_general",
                "eq24_fixed",
                "eq24_limited",
                "eq32_general",
                "eq32_fixed",
                "eq32_limited"
            ]
        );
    }
}
