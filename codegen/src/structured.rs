//! A kernel by the model's structure: the equation as written, expanded only where it must be.
//!
//! The canonical form of a dynamics equation is a polynomial in which every product of sums is
//! multiplied out: eq24's p_O × d̃²p_O is 1642 terms, where the structure is one cross product of
//! two vectors, each a short polynomial. Here the equation's arena expression is lowered as
//! written (sums stay sums, cross products and scalar multiples stay operations on vectors).
//! Local derivatives are taken by the chain's structure (`structured/derivatives.rs`), and what
//! only an expansion gives a value (sums over the elements of one body, tensors applied, dot
//! products, and the derivatives that module does not take) is expanded by the engine, in the
//! flattened tree where it applies (`structured/flattened.rs`), and factored as any canonical
//! form is. A sum over bodies is lowered through the form the engine expands it by (the parts
//! free of the element and linear in it summed once, [`Arena::resolve`]).
//!
//! A mode acts on each expanded part and on each letter a derivative is taken of. Its zero
//! assumptions are a homomorphism of the polynomials, so they commute with the sums and products
//! between the parts. Its truncation by degree in the small letters is carried by grading: every
//! value is lowered as its parts of each degree below the truncation's, a product of parts of
//! degrees i and j is a part of degree i + j, and what would reach the truncation's degree is
//! never formed. Degrees only add in a product, and every derivative (which lowers a degree) is
//! taken of a letter or a linear form, or inside an expanded part, never of a truncated value,
//! so this is the truncation of the whole expansion. The `_with_neglected` companions keep the
//! canonical program. Whether the structured or the canonical program is emitted is decided by
//! their op counts ([`crate::Kernel::program_of`]); the two are the same vector, which
//! [`crate::vector::VDag::expand`] checks in the tests by expanding the DAG back (to the same
//! polynomial, or to one with the same components where the canonical basis leaves Jacobi's
//! identity on four-letter words unrewritten).
//!
//! [`Arena::resolve`]: dtilde_symbolic::Arena::resolve

mod derivatives;
mod flattened;

pub use derivatives::Grouping;
pub use flattened::Flat;

use crate::vector::{VDag, VId, VNode};
use dtilde_symbolic::arena::{Expanded, Expander, Kind, Node};
use dtilde_symbolic::mode::{degree, Mode, Truncation};
use dtilde_symbolic::poly::{SFactor, SPoly, VPoly, Q};
use dtilde_symbolic::{ExprId, Model};
use num_traits::{One, Zero};
use rustc_hash::FxHashMap;
use std::collections::BTreeSet;

/// What the part of `dag` that `roots` reach reads, as one polynomial: a term for each input
/// letter and one for each scalar monomial. Its inputs (as a kernel's are found) are those the
/// program takes; a part built but not used (a product that reaches the truncation's degree)
/// reads nothing.
pub fn live_reads(dag: &VDag, roots: &[VId]) -> VPoly {
    let mut live = vec![false; dag.nodes.len()];
    let mut stack: Vec<VId> = roots.to_vec();
    let mut letters = Vec::new();
    let mut monomials: Vec<Vec<SFactor>> = Vec::new();
    let mut tensors = Vec::new();
    while let Some(v) = stack.pop() {
        if std::mem::replace(&mut live[v.0 as usize], true) {
            continue;
        }
        match &dag.nodes[v.0 as usize] {
            VNode::Input(l) => letters.push(*l),
            VNode::Cross(a, b) => stack.extend([*a, *b]),
            VNode::Lin(items) => stack.extend(items.iter().map(|(_, x)| *x)),
            VNode::Scaled(m, x) => {
                monomials.push(m.clone());
                stack.push(*x);
            }
            VNode::Poly(ms, x) => {
                monomials.extend(ms.iter().map(|(m, _)| m.clone()));
                stack.push(*x);
            }
            VNode::Apply(t, x) => {
                tensors.push(*t);
                stack.push(*x);
            }
            VNode::ApplySum(ts, x) => {
                tensors.extend(ts.atoms.iter().map(|(_, t)| *t));
                for (c, u) in &ts.offsets {
                    monomials.extend(c.iter().map(|(m, _)| m.clone()).filter(|m| !m.is_empty()));
                    stack.push(*u);
                }
                stack.push(*x);
            }
        }
    }
    let lim = dtilde_symbolic::poly::Limits::default();
    let mut out = VPoly::zero();
    for &l in &letters {
        let _ = out.add_scaled(&VPoly::letter(l), &Q::one(), &lim);
    }
    // A plain vector atom (an applied letter's own, where the first letter is one) to carry
    // the monomials and the tensors read.
    let plain = letters
        .first()
        .map(|l| l.application().map_or(*l, |(_, v)| v));
    if let Some(l) = plain {
        // A tensor applied to a node reads the tensor (and the node's letters).
        for t in tensors {
            if let Some(a) = dtilde_symbolic::symbols::Letter::applied(t, l) {
                let _ = out.add_scaled(&VPoly::letter(a), &Q::one(), &lim);
            }
        }
        for m in monomials {
            let s = SPoly {
                terms: std::collections::BTreeMap::from([(m, Q::one())]),
            };
            if let Ok(t) = VPoly::letter(l).scale(&s, &lim) {
                let _ = out.add_scaled(&t, &Q::one(), &lim);
            }
        }
    }
    out
}

/// A value by its degree in the mode's small letters, below the truncation's degree (one part,
/// of degree 0, for a mode without a truncation); `None` where that part is zero.
type Graded = Vec<Option<VId>>;

/// Each degree's items as one node (`None` for a degree without any, or whose items cancel).
fn join(dag: &mut VDag, by: Vec<Vec<(Q, VId)>>) -> Graded {
    by.into_iter()
        .map(|items| {
            let v = (!items.is_empty()).then(|| dag.lin(items))?;
            (!matches!(&dag.nodes[v.0 as usize], VNode::Lin(items) if items.is_empty()))
                .then_some(v)
        })
        .collect()
}

/// Of a kernel's structured lowerings, the smallest by `ops`: for either form of the sums over
/// bodies (split by linearity; body by body, where the model records such a form), the best of
/// `lowerings(per_body)` (one a grouping), as lowered or as one of its `rewritings`. The two
/// forms are rewritten apart: the split leaves eq32 fixed's parallel-axis terms for the
/// rewriting to collect, the body-by-body form leaves fewer products in general and limited.
pub(crate) fn smallest<T, K: Ord + Copy>(
    model: &Model,
    lowerings: impl Fn(bool) -> Vec<T>,
    rewritings: impl Fn(&T) -> Vec<T>,
    ops: impl Fn(&T) -> K,
) -> Option<T> {
    let counted = |t: T| (ops(&t), t);
    [false, true]
        .into_iter()
        .filter(|&per_body| !per_body || model.arena.has_per_body())
        .filter_map(|per_body| {
            lowerings(per_body)
                .into_iter()
                .map(counted)
                .min_by_key(|(n, _)| *n)
        })
        .flat_map(|best| {
            let rewritten: Vec<_> = rewritings(&best.1).into_iter().map(counted).collect();
            std::iter::once(best).chain(rewritten)
        })
        .min_by_key(|(n, _)| *n)
        .map(|(_, t)| t)
}

/// Lowers equation expressions of one model by their structure.
pub struct Lowering<'m> {
    model: &'m Model,
    mode: &'m Mode,
    /// The mode's truncation, if it has one.
    truncation: Option<&'m Truncation>,
    expander: Expander<'m>,
    memo: FxHashMap<ExprId, Graded>,
    /// The memos of [`derivatives`]: expressions, letters and relative angular velocities by
    /// frame and order.
    derivs: derivatives::Memo,
    /// Which linear forms a derivative is taken of as one.
    grouping: derivatives::Grouping,
    /// Whether a sum over bodies is lowered body by body ([`Arena::resolve_per_body`]) rather
    /// than by linearity.
    ///
    /// [`Arena::resolve_per_body`]: dtilde_symbolic::Arena::resolve_per_body
    per_body: bool,
    /// The flattened tree and an expander in it, where the model has one.
    flat: Option<(&'m Flat, Expander<'m>)>,
    /// Every letter of the expanded parts before the mode acted on them.
    pub seen: BTreeSet<dtilde_symbolic::symbols::Letter>,
}

impl<'m> Lowering<'m> {
    /// A lowering of `model`'s expressions under `mode`; `None` for a mode with more than one
    /// truncation.
    pub fn new(
        model: &'m Model,
        mode: &'m Mode,
        flat: Option<&'m Flat>,
        grouping: Grouping,
    ) -> Option<Self> {
        if mode.truncations.len() > 1 {
            return None;
        }
        // The canonical form is reduced by the reciprocals' rules before the mode acts, and the
        // rule m_lead μ = 1 − (others) μ moves a mass's degree: a mode that zeroes a mass of a
        // reciprocal, or counts one as small, would act on the parts differently.
        let masses: BTreeSet<_> = model
            .recips
            .recips
            .iter()
            .flat_map(|r| r.masses.iter().copied())
            .collect();
        let small = mode.truncations.iter().flat_map(|t| t.scalars.iter());
        if mode
            .zero_scalars
            .iter()
            .chain(small)
            .any(|s| masses.contains(s))
        {
            return None;
        }
        Some(Lowering {
            model,
            mode,
            truncation: mode.truncations.first(),
            expander: model.expander(),
            memo: FxHashMap::default(),
            derivs: derivatives::Memo::default(),
            grouping,
            per_body: false,
            flat: flat.map(|f| {
                let e = dtilde_symbolic::arena::Expander::new(
                    &model.arena,
                    &f.symbols,
                    &model.bodies,
                    model.limits.fresh(),
                )
                .with_recips(&model.recips.recips);
                (f, e)
            }),
            seen: BTreeSet::new(),
        })
    }

    /// The same lowering with every sum over bodies taken body by body where `yes`: each body's
    /// summand at its centre (eq32's (p_O1Gk) × m_k (a_C + d²p_CGk), one product a body), where
    /// the default sums the parts free of the body and linear in it once for all of them.
    pub fn body_by_body(mut self, yes: bool) -> Self {
        self.per_body = yes;
        self
    }

    /// What `id` is lowered as: the form of a sum over bodies this lowering takes.
    fn resolve(&self, id: ExprId) -> ExprId {
        if self.per_body {
            self.model.arena.resolve_per_body(id)
        } else {
            self.model.arena.resolve(id)
        }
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
        let id = self.resolve(id);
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
                for (d, v) in self.cross(dag, &a, &b).into_iter().enumerate() {
                    by[d].extend(v.map(|v| (Q::one(), v)));
                }
            }
            Node::Mul(s, x) if self.model.arena.kind(x) == Kind::Vector => match self.scalar(s)? {
                // Zero: what it multiplies is not read.
                Some(monomials) if monomials.is_empty() => {}
                Some(monomials) => {
                    let x = self.graded(dag, x)?;
                    for (d, v) in self.scaled(dag, monomials, &x).into_iter().enumerate() {
                        by[d].extend(v.map(|v| (Q::one(), v)));
                    }
                }
                None => return self.expanded(dag, id),
            },
            Node::Deriv { frame, order, expr } if self.derivable(expr, frame) => {
                let g = self.deriv(dag, frame, order, expr)?;
                self.memo.insert(id, g.clone());
                return Some(g);
            }
            _ => return self.expanded(dag, id),
        }
        let g = join(dag, by);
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

    /// The scalar `monomials` (of symbols and reciprocals) times the value `x`, by degree: a
    /// constant term scales `x` itself, the rest of a degree is one scalar times `x`.
    fn scaled(&self, dag: &mut VDag, monomials: Vec<(Vec<SFactor>, Q)>, x: &Graded) -> Graded {
        let n = self.degrees();
        let mut by: Vec<Vec<(Q, VId)>> = vec![Vec::new(); n];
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
        join(dag, by)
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
                    SFactor::Sym(x) => zero |= self.mode.zero_scalars.contains(&x),
                    SFactor::Recip(_) => {}
                    _ => return Some(None),
                }
            }
            if zero || q.is_zero() {
                continue;
            }
            out.push((m, q));
        }
        Some(Some(out))
    }

    /// `id` expanded by the engine, the mode applied (its zero assumptions, and its truncation,
    /// which a term of a part keeps through every product only if it keeps it alone), split by
    /// degree, each part factored.
    fn expanded(&mut self, dag: &mut VDag, id: ExprId) -> Option<Graded> {
        if let Some(g) = self.flat_expanded(dag, id) {
            return Some(g);
        }
        let form = self.expander.expand_vector(id).ok()?;
        self.seen.extend(form.letters());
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
            .map(|p| (!p.is_empty()).then(|| dag.build(&p, true)))
            .collect();
        self.memo.insert(id, g.clone());
        Some(g)
    }
}

#[cfg(test)]
mod tests {
    use super::{Flat, Grouping, Lowering};
    use crate::vector::{VDag, VId, VNode};
    use crate::{Kernel, Options};
    use dtilde_symbolic::poly::Limits;
    use dtilde_symbolic::Model;

    /// Lowers `eq` under `mode` by every grouping, with the sums over bodies split by linearity
    /// and body by body, with and without the flattened tree, and
    /// checks that each expands back to the kernel's canonical form; returns how many of the
    /// lowerings hold a tensor applied to a computed node (the flattened tree's expansions).
    fn every_lowering_expands_back(model: &Model, eq: &str, mode: &str) -> usize {
        let lim = Limits::default();
        let k = Kernel::new(model, eq, mode).unwrap();
        let (m, e) = (model.mode(mode).unwrap(), model.equation(eq).unwrap());
        let flat = Flat::new(&model.symbols);
        let mut applied = 0;
        let lowerings = Grouping::ALL
            .into_iter()
            .flat_map(|g| [(g, false), (g, true)]);
        for flat in [flat.as_ref(), None] {
            for (g, per_body) in lowerings.clone() {
                let mut lowering = Lowering::new(model, m, flat, g)
                    .expect("a lowering")
                    .body_by_body(per_body);
                let mut dag = VDag::new(true);
                let root = lowering.lower(&mut dag, e.expr).expect("lowered");
                // The lowering as it is, with its parallel-axis terms as tensors, and each
                // rewriting the kernels choose among.
                let rules = dtilde_symbolic::recip::factor_rules(&model.recips.recips);
                let (tensors, troots) = dag.parallel_axis(&[root], &rules);
                let rewritten = dag.rewritings(&[root], &rules);
                let rewritings = rewritten
                    .iter()
                    .enumerate()
                    .map(|(i, (d, roots))| (d, roots[0], format!("rewriting {i}")));
                for (dag, root, how) in [
                    (&dag, root, "as lowered".to_string()),
                    (&tensors, troots[0], "parallel axis".to_string()),
                ]
                .into_iter()
                .chain(rewritings)
                {
                    let back = dag.expand(root, &lim).unwrap();
                    let back = dtilde_symbolic::recip::normalize(&back, &model.recips.recips, &lim)
                        .unwrap();
                    // The canonical basis does not rewrite every identity of words of four
                    // letters (Jacobi's among them), so a lowering may expand to another
                    // polynomial of the same vector: compared then component by component.
                    assert!(
                        back == k.kept
                            || dtilde_symbolic::equiv::equivalent(&back, &k.kept, &lim.fresh())
                                .unwrap(),
                        "{eq} {mode} {g:?} {how} flat: {} body by body: {per_body}",
                        flat.is_some()
                    );
                }
                // As lowered (the distributed DAG only regroups these).
                applied += usize::from(dag.nodes.iter().any(|n| matches!(n, VNode::Apply(..))));
            }
        }
        applied
    }

    /// eq32's sums over bodies taken body by body make a smaller program than split by
    /// linearity in the general and limited modes (one product a body, positions from O₁), and
    /// the kernels are emitted from it: the structured kernel has at most the body-by-body
    /// lowering's operation count (less where a rewriting of it is smaller), and fewer than any
    /// lowering of the split or rewriting of one.
    #[test]
    fn eq32_is_lowered_body_by_body() {
        let model = Model::paper();
        let e = model.equation("eq32").unwrap();
        let flat = Flat::new(&model.symbols);
        for mode in ["general", "limited"] {
            let m = model.mode(mode).unwrap();
            let recips: Vec<_> = model
                .recips
                .recips
                .iter()
                .map(|r| r.masses.clone())
                .collect();
            let count = |dag: &VDag, root: VId| {
                let (p, outs) =
                    crate::scalar::program(dag, &[root], true, true, recips.clone(), None);
                let c = p.count(&outs.concat());
                c.mul + c.add + c.neg
            };
            let rules = dtilde_symbolic::recip::factor_rules(&model.recips.recips);
            // The smallest lowering by the groupings, and the smallest of those and their
            // rewritings.
            let ops = |per_body: bool| {
                let (mut lowered, mut rewritten) = (usize::MAX, usize::MAX);
                for g in Grouping::ALL {
                    let mut lowering = Lowering::new(&model, m, flat.as_ref(), g)
                        .unwrap()
                        .body_by_body(per_body);
                    let mut dag = VDag::new(true);
                    let root = lowering.lower(&mut dag, e.expr).unwrap();
                    let n = count(&dag, root);
                    lowered = lowered.min(n);
                    rewritten = rewritten.min(n);
                    for (d, roots) in dag.rewritings(&[root], &rules) {
                        rewritten = rewritten.min(count(&d, roots[0]));
                    }
                }
                (lowered, rewritten)
            };
            let ((split, split_rewritten), (per_body, _)) = (ops(false), ops(true));
            assert!(per_body < split, "{mode}: {per_body} against {split}");
            let k = Kernel::new(&model, "eq32", mode).unwrap();
            let c = k.emitted_count();
            let emitted = c.mul + c.add + c.neg;
            assert!(emitted <= per_body, "{mode}");
            // Nothing the split form gives, rewritten or not, is as small.
            assert!(
                emitted < split_rewritten,
                "{mode}: {emitted} against {split_rewritten}"
            );
        }
    }

    /// Every lowering of the paper's equations, by each grouping and in either tree, is the
    /// canonical form (as a polynomial or component by component); the dynamics use the
    /// flattened tree's expansions.
    #[test]
    fn every_grouping_and_tree_expands_back_on_the_paper() {
        let model = Model::paper();
        for eq in ["eq7", "eq21", "eq31", "eq16", "eq24", "eq32"] {
            for mode in ["general", "fixed", "limited"] {
                let applied = every_lowering_expands_back(&model, eq, mode);
                if matches!(eq, "eq24" | "eq32") {
                    assert!(applied > 0, "{eq} {mode}");
                }
            }
        }
    }

    /// The same on a tree with two branches, derivatives seen from frames other than the root,
    /// third derivatives (of a segment and of angular velocities, whose transport leaves the
    /// letter itself out of ω at every order), a moving tensor with spin, a moving centre, and
    /// truncations of degree 2 and 3 (where αₖ has parts of two degrees and the flattened tree
    /// gives way to the model's own).
    #[test]
    fn every_grouping_and_tree_expands_back_on_a_branching_tree() {
        let model = Model::parse(
            "frame A; frame 0 in A turns Omega; frame 1 in 0 turns w1; frame 3 in 1 turns w3;
             frame 4 in 0 turns w4;
             vector a fixed in 3; vector b moves in 4; vector c moves in 1; vector h moves in 3;
             scalar m_1, m_2; tensor I_1 moves in 3; tensor I_2 fixed in 4;
             body B1 in 3 { mass m_1; at c + a; inertia I_1; spin h; }
             body B2 in 4 { mass m_2; at b; inertia I_2; }
             let p_O = centre(B1, B2);
             mode still { zero w1, w3; fixed b; }
             mode slow { small Omega, w1, w3, w4 degree 2; }
             mode slower { small Omega, w1 degree 3; }
             derive jerk = d[A](dd[A](a + c)) + dd[1](b) + d[4](a ^ (w1 ^ b));
             derive spins = d[A](dd[A](w3)) + dd[3](w1) + d[A](d[A](Omega ^ w4));
             derive moment = sum j in (B1, B2) { (j - p_O) ^ (m_j * dd[A](j - p_O)) };
             derive seen = sum j in (B1, B2) { j ^ (m_j * dd[1](j)) };
             derive force = sum j in (B1, B2) { m_j * d[A](dd[A](j)) };",
        )
        .unwrap();
        for eq in ["jerk", "spins", "moment", "seen", "force"] {
            for mode in ["general", "still", "slow", "slower"] {
                let applied = every_lowering_expands_back(&model, eq, mode);
                if eq == "moment" && mode != "slower" {
                    assert!(applied > 0, "{eq} {mode}");
                }
            }
        }
    }

    /// The same with tensors applied explicitly (`T * v`): to a computed vector, to a letter's
    /// derivative, under a derivative in the root and in a moving frame, and to a second
    /// derivative of a moving vector.
    #[test]
    fn every_grouping_and_tree_expands_back_with_applied_tensors() {
        let model = Model::parse(
            "frame A; frame 0 in A turns Omega; frame 1 in 0 turns w1; frame 2 in 1 turns w2;
             frame 4 in 0 turns w4;
             vector a fixed in 2; vector b moves in 4; vector c fixed in 1;
             tensor I_1 fixed in 2; tensor I_2 moves in 4;
             mode still { zero w1; fixed b; }
             mode slow { small Omega, w1, w4 degree 2; }
             derive applied = I_1 * (w1 ^ a) + d[A](I_2 * w4) + I_1 * d[0](w1)
                 + I_2 * dd[A](b) + d[1](I_1 * (w2 ^ c));",
        )
        .unwrap();
        for mode in ["general", "still", "slow"] {
            let applied = every_lowering_expands_back(&model, "applied", mode);
            assert!(applied > 0, "{mode}");
        }
    }

    /// Every structured lowering of the paper's kernels, expanded back from its DAG and reduced
    /// by the reciprocals' rules, is the kernel's canonical form (exactly, or component by
    /// component); and the dynamics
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
                // The parallel-axis tensors write u × (Ω × (Ω × u)) as Ω × (u × (Ω × u)), another
                // word of the canonical basis for the same vector (Jacobi's identity on four
                // letters): compared then component by component.
                assert!(
                    back == k.kept
                        || dtilde_symbolic::equiv::equivalent(&back, &k.kept, &lim.fresh())
                            .unwrap(),
                    "{eq} {mode}"
                );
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

    /// What a DAG reads names every tensor it applies, also where the first letter it reaches is
    /// itself an applied tensor (a part expanded in the model's own tree beside one of the
    /// flattened tree's).
    #[test]
    fn live_reads_name_every_tensor_applied_to_a_node() {
        use dtilde_symbolic::poly::VPoly;
        use dtilde_symbolic::symbols::{Letter, TensorId, TensorLetter, VectorId};
        let (a, b) = (
            Letter::new(VectorId(0), false, 0),
            Letter::new(VectorId(1), false, 0),
        );
        let (i, j) = (
            TensorLetter::new(TensorId(0), 0),
            TensorLetter::new(TensorId(1), 0),
        );
        let mut dag = VDag::new(true);
        let x = dag.build(&VPoly::letter(Letter::applied(i, a).unwrap()), true);
        let subst = rustc_hash::FxHashMap::from_iter([(b, x)]);
        let y = dag.build_substituted(&VPoly::letter(Letter::applied(j, b).unwrap()), subst);
        assert!(matches!(dag.nodes[y.0 as usize], VNode::Apply(t, v) if t == j && v == x));
        let root = dag.lin(vec![
            (num_traits::One::one(), x),
            (num_traits::One::one(), y),
        ]);
        let reads = super::live_reads(&dag, &[root]);
        let tensors: Vec<_> = reads.tensor_letters().into_iter().collect();
        assert_eq!(tensors, [i, j]);
    }

    /// A mode that zeroes a mass of a reciprocal, or counts one as small, acts on the canonical
    /// form after the reciprocals' rules have moved the masses' degrees: those kernels keep the
    /// canonical program.
    #[test]
    fn modes_on_the_masses_of_a_reciprocal_keep_the_canonical_kernel() {
        let text = format!(
            "{}\nmode light {{ small m_4 degree 1; }}\nmode still {{ zero m_C; }}\n",
            include_str!("../../symbolic/models/paper.dtl")
        );
        let model = Model::parse(&text).unwrap();
        for mode in ["light", "still"] {
            let k = Kernel::new(&model, "eq24", mode).unwrap();
            assert!(k.structured.is_none(), "{mode}");
        }
    }

    /// Scalars that are no masses of a reciprocal, zeroed or small, are graded and zeroed in the
    /// structured lowering as the mode does in the canonical form.
    #[test]
    fn zero_and_small_scalars_act_as_on_the_canonical_form() {
        let model = Model::parse(
            "frame A; frame 1 in A turns w1; vector a fixed in 1; vector c moves in A;
             scalar m_1, k; tensor I_1 fixed in 1;
             body B1 in 1 { mass m_1; at a; inertia I_1; }
             mode still { zero k; }
             mode slow { small w1, k degree 2; }
             derive s = sum j in (B1) { (j ^ (m_j * dd[A](j))) + (m_j * k) * (c ^ (w1 ^ j)) };",
        )
        .unwrap();
        let lim = Limits::default();
        for mode in ["general", "still", "slow"] {
            let k = Kernel::new(&model, "s", mode).unwrap();
            let (dag, root) = k.structured.as_ref().expect(mode);
            assert_eq!(dag.expand(*root, &lim).unwrap(), k.kept, "{mode}");
        }
    }
}
