//! The parallel-axis terms of bodies that turn together, as tensors.
//!
//! A body's centre at u, fixed in a frame that turns with Ω and α, contributes to a moment
//! m u × (α × u + Ω × (Ω × u)). Written as cross products that is four of them per body. It is
//! also m G(u) α + Ω × (m G(u) Ω), with the parallel-axis tensor G(u) = |u|² E − u uᵀ:
//!
//! - u × (x × u) = (u · u) x − (u · x) u = G(u) x;
//! - u × (Ω × (Ω × u)) = Ω × (u × (Ω × u)) = Ω × (G(u) Ω), by Jacobi's identity with
//!   (Ω × u) × (u × Ω) = 0.
//!
//! [`VDag::parallel_axis`] finds, in each cross product U × W, the terms of W that are
//! x × (s u) or x × (x × (s u)) for U = c u (c a scalar polynomial, s a monomial, or a polynomial
//! where the first coefficient of u's linear form is one term; the sums compared as
//! linear forms in the DAG's non-linear nodes, so that Σ mₖ rₖ / M is seen to be the centre's
//! Σ mₖ rₖ times 1 / M), and writes them with u's tensor ([`VNode::ApplySum`]). A term
//! x × (s u + r), whose offset is written from another point (eq32's moment about O₁ with the
//! bodies' positions from C, p_j = p_CO1 + u_j), is split: x × (s u) is a parallel-axis term,
//! x × r stays in W's remainder, and the one scalar all of that remainder holds (the body's mass)
//! moves onto U, so that each body's remainder is one node, (m_j u_j) × a_O1. Alone that is
//! no cheaper; [`VDag::distributed_by`] then sums the tensors of every body applied to the same
//! α and Ω with the bodies' own inertia tensors, so that the composite tensor is formed once and
//! applied twice, as the rigid-body form a person writes. The kernels keep the result only
//! where its program is smaller.
//!
//! Two rewritings go with it. In a sum, the cross products of the same two nodes up to scalars
//! are one, Σ kᵢ (sᵢ a) × (tᵢ b) = (Σ kᵢ sᵢ tᵢ) a × b, its coefficient reduced by the
//! reciprocals' rules (the linear split of a moment about the system's centre writes −μ c × A
//! three ways, with M μ² − 2 μ = −μ), and the result rewritten as above where it holds
//! parallel-axis terms. The terms of a sum that are cross products with one outer operand are
//! gathered, x × Σ kᵢ wᵢ, and a sum of one linear form is one node wherever it is written.

use super::{TensorSum, VDag, VId, VNode};
use dtilde_symbolic::poly::{Limits, SFactor, SPoly, Q};
use dtilde_symbolic::recip::Rule;
use num_traits::{CheckedDiv, CheckedSub, One, Zero};
use rustc_hash::FxHashMap;
use std::collections::BTreeMap;
use std::rc::Rc;

/// A node as a linear form Σ c · b over the nodes b that are not sums or scalar multiples.
type Linear = BTreeMap<VId, SPoly>;

impl VDag {
    /// The DAG of `roots` with the parallel-axis terms of its cross products written as tensors
    /// applied, and the new roots; `rules` (the reciprocals') reduce the coefficients of the
    /// products it collects.
    pub fn parallel_axis(&self, roots: &[VId], rules: &[Rule<SFactor>]) -> (VDag, Vec<VId>) {
        let mut r = Rewriter {
            old: self,
            rules,
            new: VDag::new(true),
            map: vec![None; self.nodes.len()],
            linear: vec![None; self.nodes.len()],
            forms: FxHashMap::default(),
            limits: Limits::default(),
        };
        let roots = roots.iter().map(|x| r.node(*x)).collect();
        (r.new, roots)
    }
}

struct Rewriter<'a> {
    old: &'a VDag,
    /// The reciprocals' rules, which reduce the coefficients of collected products.
    rules: &'a [Rule<SFactor>],
    new: VDag,
    /// Each old node's new node, once made.
    map: Vec<Option<VId>>,
    /// Each old node's linear form, once found (`None` inside: it overflowed).
    linear: Vec<Option<Option<Rc<Linear>>>>,
    /// The new node of each linear form made so far, so that a sum written two ways (the
    /// centre's Σ mₖ rₖ, and the same sum gathered from W's terms) is one node.
    forms: FxHashMap<FormKey, VId>,
    limits: Limits,
}

/// A linear form as a hashable key.
type FormKey = Vec<(VId, Vec<(Vec<SFactor>, Q)>)>;

fn form_key(l: &Linear) -> FormKey {
    l.iter()
        .map(|(b, c)| (*b, c.terms.iter().map(|(m, q)| (m.clone(), *q)).collect()))
        .collect()
}

/// A parallel-axis term found in W: x × (s u) (`twice` false) or x × (x × (s u)).
struct Found {
    x: VId,
    twice: bool,
    s: SPoly,
}

impl Rewriter<'_> {
    fn node(&mut self, x: VId) -> VId {
        if let Some(v) = self.map[x.0 as usize] {
            return v;
        }
        let v = match &self.old.nodes[x.0 as usize] {
            VNode::Cross(a, b) => match self.rewritten(x, &SPoly::constant(Q::one())) {
                Some(v) => v,
                None => {
                    let (a, b) = (self.grouped(*a), self.grouped(*b));
                    self.new.cross(a, b)
                }
            },
            VNode::Lin(items) => match self.collected(x) {
                Some(v) => v,
                None => {
                    let items = items.clone();
                    self.shared(x, |r| {
                        let items = items.into_iter().map(|(q, y)| (q, r.node(y))).collect();
                        r.new.lin(items)
                    })
                }
            },
            VNode::Scaled(f, y) => {
                let c = monomial(f.clone());
                let (f, y) = (f.clone(), *y);
                match self.rewritten(y, &c) {
                    Some(v) => v,
                    None => self.shared(x, |r| {
                        let y = r.node(y);
                        r.new.scaled(f, y)
                    }),
                }
            }
            VNode::Poly(ms, y) => {
                let c = SPoly {
                    terms: ms.iter().cloned().collect(),
                };
                let (ms, y) = (ms.clone(), *y);
                match self.rewritten(y, &c) {
                    Some(v) => v,
                    None => self.shared(x, |r| {
                        let y = r.node(y);
                        r.new.add(VNode::Poly(ms, y))
                    }),
                }
            }
            node => {
                let node = node.map_operands(|y| self.node(y));
                self.new.add(node)
            }
        };
        self.map[x.0 as usize] = Some(v);
        v
    }

    /// `c` times the old node `x`, with its parallel-axis terms as tensors, where `x` is a
    /// cross product that has any.
    fn rewritten(&mut self, x: VId, c: &SPoly) -> Option<VId> {
        let VNode::Cross(a, b) = self.old.nodes[x.0 as usize] else {
            return None;
        };
        self.side(a, b, true, c)
            .or_else(|| self.side(b, a, false, c))
    }

    /// `c · (U × W)` (or `c · (W × U)` where `!left`) with the terms of W that are parallel-axis
    /// terms of U's node as tensors; `None` where there are none.
    fn side(&mut self, u_side: VId, w_side: VId, left: bool, c: &SPoly) -> Option<VId> {
        let (cu, u) = self.scalar_part(u_side)?;
        let lu = self.linear(u)?;
        let lw = self.linear(w_side)?;
        // W's terms grouped by their outer operand x, as x × (Σ k w) or x × (x × (Σ k w)).
        type Group = Vec<(SPoly, VId, VId)>;
        let mut groups: BTreeMap<(VId, bool), Group> = BTreeMap::new();
        let mut rest: Vec<(SPoly, VId)> = Vec::new();
        for (y, k) in lw.iter() {
            match self.outer(*y) {
                Some((x, twice, w)) => {
                    groups
                        .entry((x, twice))
                        .or_default()
                        .push((k.clone(), w, *y))
                }
                None => rest.push((k.clone(), *y)),
            }
        }
        let mut found = Vec::new();
        // The groups x × (s u + r): their remainders x × r, for W's terms that stay a product.
        let mut split: Vec<(VId, bool, Linear)> = Vec::new();
        for ((x, twice), items) in groups {
            let mut sum = Linear::new();
            let mut ok = true;
            for (k, w, _) in &items {
                ok &= self
                    .linear(*w)
                    .is_some_and(|lw| add_scaled(&mut sum, &lw, k, &self.limits).is_some());
            }
            if let Some(s) = ok.then(|| proportional(&lu, &sum, &self.limits)).flatten() {
                found.push(Found { x, twice, s });
            } else if let Some((s, r)) = ok.then(|| split_off(&lu, &sum, &self.limits)).flatten() {
                found.push(Found { x, twice, s });
                split.push((x, twice, r));
            } else {
                rest.extend(items.into_iter().map(|(k, _, y)| (k, y)));
            }
        }
        if found.is_empty() {
            return None;
        }
        let scale = c.mul(&cu, &self.limits).ok()?;
        let mut terms = Vec::new();
        let un = self.node(u);
        for f in found {
            let mut coefficient = scale.mul(&f.s, &self.limits).ok()?;
            if !left {
                coefficient = negated(&coefficient)?;
            }
            let x = self.node(f.x);
            let ts = TensorSum {
                atoms: Vec::new(),
                offsets: vec![(coefficient.terms.into_iter().collect(), un)],
            };
            let applied = self.new.add(VNode::ApplySum(ts, x));
            let term = if f.twice {
                self.new.cross(x, applied)
            } else {
                applied
            };
            terms.push((Q::one(), term));
        }
        if !split.is_empty() {
            let scale = scale
                .mul(&self.scale_out(&mut rest, &mut split)?, &self.limits)
                .ok()?;
            let mut items = vec![(Q::one(), self.sum_of(rest))];
            for (x, twice, r) in split {
                let r: Vec<(SPoly, VId)> = r.into_iter().map(|(b, k)| (k, b)).collect();
                let r = self.combination(&r);
                let term = self.crossed(x, twice, r);
                items.push((Q::one(), term));
            }
            let w = self.new.lin(items);
            let u = self.times(&scale, un);
            let cross = if left {
                self.new.cross(u, w)
            } else {
                self.new.cross(w, u)
            };
            terms.push((Q::one(), cross));
        } else if !rest.is_empty() {
            let w = self.sum_of(rest);
            let un = self.node(u_side);
            let cross = if left {
                self.new.cross(un, w)
            } else {
                self.new.cross(w, un)
            };
            terms.push((Q::one(), self.times(c, cross)));
        }
        Some(self.new.lin(terms))
    }

    /// The monomial that every coefficient of `rest` and of the remainders in `split` holds as
    /// its one term (each body's mass in eq32 fixed), divided out of them and returned; one
    /// where there is none. Moved onto U, it leaves W's remainder the same node for every body,
    /// (m_j u_j) × a_O1, which the distributive law then sums: (Σ m_j u_j) × a_O1.
    fn scale_out(
        &self,
        rest: &mut [(SPoly, VId)],
        split: &mut [(VId, bool, Linear)],
    ) -> Option<SPoly> {
        let one = |k: &SPoly| match k.terms.iter().collect::<Vec<_>>().as_slice() {
            [(m, _)] => Some((*m).clone()),
            _ => None,
        };
        let mut coefficients = rest
            .iter()
            .map(|(k, _)| k)
            .chain(split.iter().flat_map(|(_, _, r)| r.values()));
        let Some(g) = coefficients.next().and_then(one) else {
            return Some(SPoly::constant(Q::one()));
        };
        if g.is_empty() || !coefficients.all(|k| one(k).as_ref() == Some(&g)) {
            return Some(SPoly::constant(Q::one()));
        }
        let divided = |k: &mut SPoly| -> Option<()> {
            let terms = std::mem::take(&mut k.terms);
            for (m, q) in terms {
                k.terms.insert(divide(&m, &g)?, q);
            }
            Some(())
        };
        for (k, _) in rest.iter_mut() {
            divided(k)?;
        }
        for (_, _, r) in split.iter_mut() {
            for k in r.values_mut() {
                divided(k)?;
            }
        }
        Some(monomial(g))
    }

    /// The old sum `x` with its cross products of the same two nodes up to scalars collected,
    /// Σ kᵢ (sᵢ a) × (tᵢ b) = (Σ kᵢ sᵢ tᵢ) a × b (the coefficient reduced by the reciprocals'
    /// rules: the linear split of Σ m (p − p_O) × d̃²(p − p_O) writes −μ c × A three ways,
    /// with M μ² − 2 μ); `None` where no two are such. Made once: a second call finds it.
    fn collected(&mut self, x: VId) -> Option<VId> {
        if let Some(v) = self.map[x.0 as usize] {
            return Some(v);
        }
        let l = self.linear(x)?;
        type Products = Vec<(SPoly, VId)>;
        let mut products: BTreeMap<(VId, VId), Products> = BTreeMap::new();
        let mut others = Vec::new();
        for (y, k) in l.iter() {
            let VNode::Cross(a, b) = self.old.nodes[y.0 as usize] else {
                others.push((k.clone(), *y));
                continue;
            };
            let ((sa, a), (sb, b)) = (self.scalar_part(a)?, self.scalar_part(b)?);
            let c = k.mul(&sa, &self.limits).ok()?.mul(&sb, &self.limits).ok()?;
            // b × a = −a × b: one key for either order.
            let (key, c) = if a <= b {
                ((a, b), c)
            } else {
                ((b, a), negated(&c)?)
            };
            products.entry(key).or_default().push((c, *y));
        }
        if products.values().all(|p| p.len() < 2) {
            return None;
        }
        let mut terms = Vec::new();
        for ((a, b), group) in products {
            if let [(_, y)] = group.as_slice() {
                let (k, y) = (l[y].clone(), *y);
                let y = self.node(y);
                terms.push((Q::one(), self.times(&k, y)));
                continue;
            }
            let mut sum = SPoly::default();
            for (c, _) in &group {
                sum.add_scaled(c, &Q::one(), &self.limits).ok()?;
            }
            let sum = self.reduced(&sum)?;
            if sum.terms.is_empty() {
                continue;
            }
            // The collected product may itself hold parallel-axis terms.
            let term = match self.side(a, b, true, &sum) {
                Some(v) => v,
                None => match self.side(b, a, false, &sum) {
                    Some(v) => v,
                    None => {
                        let (a, b) = (self.node(a), self.node(b));
                        let cross = self.new.cross(a, b);
                        self.times(&sum, cross)
                    }
                },
            };
            terms.push((Q::one(), term));
        }
        for (k, y) in others {
            let y = self.node(y);
            terms.push((Q::one(), self.times(&k, y)));
        }
        let v = self.new.lin(terms);
        self.map[x.0 as usize] = Some(v);
        Some(v)
    }

    /// `c` reduced by the reciprocals' rules; `None` on an overflow.
    fn reduced(&self, c: &SPoly) -> Option<SPoly> {
        let terms = super::reduced(c.terms.iter().map(|(m, q)| (m.clone(), *q)), self.rules)?;
        Some(SPoly {
            terms: terms.into_iter().collect(),
        })
    }

    /// The new node of the old sum or multiple `x`, made by `make` unless a node of the same
    /// linear form was made before.
    fn shared(&mut self, x: VId, make: impl FnOnce(&mut Self) -> VId) -> VId {
        let Some(l) = self.linear(x) else {
            return make(self);
        };
        let key = form_key(&l);
        if let Some(&v) = self.forms.get(&key) {
            return v;
        }
        let v = make(self);
        self.forms.insert(key, v);
        v
    }

    /// The old node `x`, with its terms that are cross products with one outer operand x
    /// (x × wₖ, or x × (x × wₖ)) gathered into one, x × Σ kₖ wₖ, where there are several.
    fn grouped(&mut self, x: VId) -> VId {
        let Some(l) = self.linear(x) else {
            return self.node(x);
        };
        let items: Vec<(SPoly, VId)> = l.iter().map(|(y, k)| (k.clone(), *y)).collect();
        let mut outer: BTreeMap<VId, usize> = BTreeMap::new();
        for (_, y) in &items {
            if let VNode::Cross(a, _) = self.old.nodes[y.0 as usize] {
                *outer.entry(a).or_default() += 1;
            }
        }
        if outer.values().all(|n| *n < 2) {
            return self.node(x);
        }
        self.sum_of(items)
    }

    /// `Σ k · y` over old nodes, the cross products among them with one outer operand gathered.
    fn sum_of(&mut self, items: Vec<(SPoly, VId)>) -> VId {
        let mut groups: BTreeMap<(VId, bool), Vec<(SPoly, VId)>> = BTreeMap::new();
        let mut terms = Vec::new();
        for (k, y) in items {
            match self.outer(y) {
                Some((x, twice, w)) => groups.entry((x, twice)).or_default().push((k, w)),
                None => {
                    let y = self.node(y);
                    terms.push((Q::one(), self.times(&k, y)));
                }
            }
        }
        for ((x, twice), items) in groups {
            let inner = self.combination(&items);
            let term = self.crossed(x, twice, inner);
            terms.push((Q::one(), term));
        }
        self.new.lin(terms)
    }

    /// x × w, or x × (x × w) where `twice`, for the old node `x` and the new node `w`.
    fn crossed(&mut self, x: VId, twice: bool, w: VId) -> VId {
        let xn = self.node(x);
        let once = self.new.cross(xn, w);
        if twice {
            self.new.cross(xn, once)
        } else {
            once
        }
    }

    /// `Σ k · w` over old nodes as one new node, shared with any node of its linear form.
    fn combination(&mut self, items: &[(SPoly, VId)]) -> VId {
        let mut form = Some(Linear::new());
        for (k, w) in items {
            let l = self.linear(*w);
            form = form.zip(l).and_then(|(mut f, l)| {
                add_scaled(&mut f, &l, k, &self.limits)?;
                Some(f)
            });
        }
        let key = form.as_ref().map(form_key);
        if let Some(v) = key.as_ref().and_then(|k| self.forms.get(k)) {
            return *v;
        }
        let terms = items
            .iter()
            .map(|(k, w)| {
                let w = self.node(*w);
                (Q::one(), self.times(k, w))
            })
            .collect();
        let v = self.new.lin(terms);
        if let Some(k) = key {
            self.forms.insert(k, v);
        }
        v
    }

    /// The old node `y` as x × w (`twice` false) or x × (x × w): `(x, twice, w)`, where it is a
    /// cross product.
    fn outer(&self, y: VId) -> Option<(VId, bool, VId)> {
        let VNode::Cross(x, inner) = self.old.nodes[y.0 as usize] else {
            return None;
        };
        Some(match self.old.nodes[inner.0 as usize] {
            VNode::Cross(x2, w) if x2 == x => (x, true, w),
            _ => (x, false, inner),
        })
    }

    /// `c · v` in the new DAG: the constant part as a coefficient, the rest as a polynomial.
    fn times(&mut self, c: &SPoly, v: VId) -> VId {
        let mut items = Vec::new();
        let mut monomials = Vec::new();
        for (m, q) in &c.terms {
            if m.is_empty() {
                items.push((*q, v));
            } else {
                monomials.push((m.clone(), *q));
            }
        }
        if !monomials.is_empty() {
            items.push((Q::one(), self.new.poly(monomials, v)));
        }
        self.new.lin(items)
    }

    /// The old node `x` as a scalar polynomial times a node that is not a scalar multiple.
    fn scalar_part(&self, mut x: VId) -> Option<(SPoly, VId)> {
        let mut c = SPoly::constant(Q::one());
        loop {
            let s = match &self.old.nodes[x.0 as usize] {
                VNode::Scaled(f, y) => (monomial(f.clone()), *y),
                VNode::Poly(ms, y) => (
                    SPoly {
                        terms: ms.iter().cloned().collect(),
                    },
                    *y,
                ),
                VNode::Lin(items) if items.len() == 1 => (SPoly::constant(items[0].0), items[0].1),
                _ => return Some((c, x)),
            };
            c = c.mul(&s.0, &self.limits).ok()?;
            x = s.1;
        }
    }

    /// The old node `x` as a linear form in the nodes that are not sums or scalar multiples.
    fn linear(&mut self, x: VId) -> Option<Rc<Linear>> {
        if let Some(l) = &self.linear[x.0 as usize] {
            return l.clone();
        }
        let l = self.linear_of(x).map(Rc::new);
        self.linear[x.0 as usize] = Some(l.clone());
        l
    }

    fn linear_of(&mut self, x: VId) -> Option<Linear> {
        let mut out = Linear::new();
        match &self.old.nodes[x.0 as usize] {
            VNode::Lin(items) => {
                for (q, y) in items.clone() {
                    let l = self.linear(y)?;
                    add_scaled(&mut out, &l, &SPoly::constant(q), &self.limits)?;
                }
            }
            VNode::Scaled(f, y) => {
                let (c, y) = (monomial(f.clone()), *y);
                let l = self.linear(y)?;
                add_scaled(&mut out, &l, &c, &self.limits)?;
            }
            VNode::Poly(ms, y) => {
                let c = SPoly {
                    terms: ms.iter().cloned().collect(),
                };
                let l = self.linear(*y)?;
                add_scaled(&mut out, &l, &c, &self.limits)?;
            }
            _ => {
                out.insert(x, SPoly::constant(Q::one()));
            }
        }
        Some(out)
    }
}

fn monomial(factors: Vec<SFactor>) -> SPoly {
    SPoly {
        terms: BTreeMap::from([(factors, Q::one())]),
    }
}

/// `−c`; `None` on an overflow.
fn negated(c: &SPoly) -> Option<SPoly> {
    let terms = c
        .terms
        .iter()
        .map(|(m, q)| Some((m.clone(), Q::zero().checked_sub(q)?)))
        .collect::<Option<_>>()?;
    Some(SPoly { terms })
}

/// `out += k · l`, dropping what cancels; `None` on an overflow.
fn add_scaled(out: &mut Linear, l: &Linear, k: &SPoly, limits: &Limits) -> Option<()> {
    for (b, c) in l {
        let kc = k.mul(c, limits).ok()?;
        let e = out.entry(*b).or_default();
        e.add_scaled(&kc, &Q::one(), limits).ok()?;
        if e.terms.is_empty() {
            out.remove(b);
        }
    }
    Some(())
}

/// The scalar s with `b = s · a`, where one exists that is a monomial times a rational, or that
/// is b's first coefficient divided by a's where a's is one term; `None` otherwise.
fn proportional(a: &Linear, b: &Linear, limits: &Limits) -> Option<SPoly> {
    if a.is_empty() || a.len() != b.len() || a.keys().ne(b.keys()) {
        return None;
    }
    let (first, ca) = a.iter().next()?;
    let cb = &b[first];
    let holds = |s: &SPoly| {
        a.iter()
            .all(|(x, c)| c.mul(s, limits).is_ok_and(|sc| sc == b[x]))
    };
    // a's first coefficient one term: s is b's divided by it, term by term.
    if let [(ma, qa)] = ca.terms.iter().collect::<Vec<_>>().as_slice() {
        let s = cb
            .terms
            .iter()
            .map(|(mb, qb)| Some((divide(mb, ma)?, qb.checked_div(qa)?)))
            .collect::<Option<BTreeMap<_, _>>>()
            .map(|terms| SPoly { terms });
        return s.filter(holds);
    }
    // Otherwise a monomial s times one of a's first coefficient's terms is b's first term.
    let (mb, qb) = cb.terms.iter().next()?;
    ca.terms.iter().find_map(|(ma, qa)| {
        let s = SPoly {
            terms: BTreeMap::from([(divide(mb, ma)?, qb.checked_div(qa)?)]),
        };
        holds(&s).then_some(s)
    })
}

/// `b` as `s · a + r`, where `b` holds every node of `a` and more, `s` is found from those
/// nodes as [`proportional`] finds it, and `r` holds none of them: an offset from C that is the
/// offset from O₁ plus p_CO1, x × p_j = x × u_j + x × p_CO1.
fn split_off(a: &Linear, b: &Linear, limits: &Limits) -> Option<(SPoly, Linear)> {
    if a.is_empty() || b.len() <= a.len() || !a.keys().all(|x| b.contains_key(x)) {
        return None;
    }
    let inner: Linear = a.keys().map(|x| (*x, b[x].clone())).collect();
    let s = proportional(a, &inner, limits)?;
    let r = b
        .iter()
        .filter(|(x, _)| !a.contains_key(x))
        .map(|(x, c)| (*x, c.clone()))
        .collect();
    Some((s, r))
}

/// The monomial `a / b` (both sorted), where `b` divides `a`.
fn divide(a: &[SFactor], b: &[SFactor]) -> Option<Vec<SFactor>> {
    let mut rest = a.to_vec();
    for f in b {
        let i = rest.iter().position(|g| g == f)?;
        rest.remove(i);
    }
    Some(rest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dtilde_symbolic::poly::VPoly;
    use dtilde_symbolic::symbols::{Letter, ScalarId, VectorId};

    fn letter(i: u32) -> Letter {
        Letter::new(VectorId(i), false, 0)
    }

    /// The two DAGs' scalar programs give the same numbers on the same inputs.
    fn same_numbers(a: &VDag, ra: VId, b: &VDag, rb: VId, recips: Vec<Vec<ScalarId>>) {
        let evaluate = crate::vector::distribute::tests::evaluate_with;
        let (want, got) = (evaluate(a, ra, recips.clone()), evaluate(b, rb, recips));
        for i in 0..3 {
            let scale = want[i].abs().max(1.0);
            assert!((want[i] - got[i]).abs() < 1e-12 * scale, "{want:?} {got:?}");
        }
    }

    /// Cross products of the same two nodes up to scalars, either way round, are one:
    /// 2 (3 a) × b − (b × a) + (m a) × (−b / 2) = (7 − m / 2) a × b.
    #[test]
    fn proportional_products_are_collected() {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let (a, b) = (
            d.add(VNode::Input(letter(0))),
            d.add(VNode::Input(letter(1))),
        );
        let a3 = d.lin(vec![(Q::from(3), a)]);
        let ma = d.scaled(vec![SFactor::Sym(ScalarId(0))], a);
        let half_b = d.lin(vec![(Q::new(-1, 2), b)]);
        let (p, q, r) = (d.cross(a3, b), d.cross(b, a), d.cross(ma, half_b));
        let root = d.lin(vec![(Q::from(2), p), (Q::from(-1), q), (Q::one(), r)]);
        let (n, roots) = d.parallel_axis(&[root], &[]);
        assert_eq!(d.crosses(root), 3);
        assert_eq!(n.crosses(roots[0]), 1, "{:?}", n.nodes);
        assert_eq!(
            n.expand(roots[0], &lim).unwrap(),
            d.expand(root, &lim).unwrap()
        );
        same_numbers(&d, root, &n, roots[0], Vec::new());
    }

    /// A product collected from two copies is still a parallel-axis term (I α + u × (α × u) +
    /// (2 u) × (α × u) is (I + 3 G(u)) α), and with u on the right, (Ω × (Ω × u)) × u is
    /// −Ω × (G(u) Ω): both end in tensor sums.
    #[test]
    fn collected_products_and_right_hand_offsets_become_tensors() {
        use dtilde_symbolic::symbols::{TensorId, TensorLetter};
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let (omega, alpha, u) = (
            d.add(VNode::Input(letter(0))),
            d.add(VNode::Input(letter(1))),
            d.add(VNode::Input(letter(2))),
        );
        let t = d.add(VNode::Apply(TensorLetter::new(TensorId(0), 0), alpha));
        let au = d.cross(alpha, u);
        let u2 = d.lin(vec![(Q::from(2), u)]);
        let (p, q) = (d.cross(u, au), d.cross(u2, au));
        let ou = d.cross(omega, u);
        let oou = d.cross(omega, ou);
        let r = d.cross(oou, u);
        let root = d.lin(vec![
            (Q::one(), t),
            (Q::one(), p),
            (Q::one(), q),
            (Q::one(), r),
        ]);
        let (n, roots) = d.parallel_axis(&[root], &[]);
        let (n, roots) = n.distributed(&roots);
        let want = d.expand(root, &lim).unwrap();
        let back = n.expand(roots[0], &lim).unwrap();
        assert!(
            back == want || dtilde_symbolic::equiv::equivalent(&back, &want, &lim.fresh()).unwrap()
        );
        let sums: Vec<&TensorSum> = n
            .nodes
            .iter()
            .filter_map(|x| match x {
                VNode::ApplySum(ts, _) => Some(ts),
                _ => None,
            })
            .collect();
        let un = VId(n
            .nodes
            .iter()
            .position(|x| *x == VNode::Input(letter(2)))
            .expect("u in the new DAG") as u32);
        let on_alpha = TensorSum {
            atoms: vec![(Q::one(), TensorLetter::new(TensorId(0), 0))],
            offsets: vec![(vec![(Vec::new(), Q::from(3))], un)],
        };
        assert!(sums.contains(&&on_alpha), "{:?}", n.nodes);
        assert!(
            sums.iter()
                .any(|ts| ts.offsets == vec![(vec![(Vec::new(), Q::from(-1))], un)]),
            "{:?}",
            n.nodes
        );
        same_numbers(&d, root, &n, roots[0], Vec::new());
    }

    /// With μ = 1 / (m₀ + m₁), the three products the linear split writes for the centre,
    /// M (−μ c) × (−μ A) + (−μ c) × A + c × (−μ A), are one, −μ c × A: the coefficient
    /// M μ² − 2 μ is reduced by the reciprocal's rule. Expanded back and evaluated.
    #[test]
    fn collected_coefficients_are_reduced_by_the_reciprocals_rules() {
        use dtilde_symbolic::recip::{factor_rules, normalize, Recip};
        let lim = Limits::default();
        let recips = vec![Recip {
            masses: vec![ScalarId(0), ScalarId(1)],
        }];
        let rules = factor_rules(&recips);
        let mut d = VDag::new(true);
        let (c, a) = (
            d.add(VNode::Input(letter(0))),
            d.add(VNode::Input(letter(1))),
        );
        let mu = vec![SFactor::Recip(0)];
        let mu_c = d.scaled(mu.clone(), c);
        let minus_mu_c = d.lin(vec![(-Q::one(), mu_c)]);
        let mu_a = d.scaled(mu, a);
        let minus_mu_a = d.lin(vec![(-Q::one(), mu_a)]);
        let both = d.cross(minus_mu_c, minus_mu_a);
        let total = vec![
            (vec![SFactor::Sym(ScalarId(0))], Q::one()),
            (vec![SFactor::Sym(ScalarId(1))], Q::one()),
        ];
        let p = d.add(VNode::Poly(total, both));
        let (q, r) = (d.cross(minus_mu_c, a), d.cross(c, minus_mu_a));
        let root = d.lin(vec![(Q::one(), p), (Q::one(), q), (Q::one(), r)]);
        let (n, roots) = d.parallel_axis(&[root], &rules);
        let reduce = |v: VPoly| normalize(&v, &recips, &lim).unwrap();
        assert_eq!(
            reduce(n.expand(roots[0], &lim).unwrap()),
            reduce(d.expand(root, &lim).unwrap())
        );
        // One product, times −μ alone: no mass and no μ² left in any coefficient.
        let mut products = 0;
        for x in &n.nodes {
            match x {
                VNode::Cross(..) => products += 1,
                VNode::Poly(..) => panic!("a polynomial coefficient is left: {:?}", n.nodes),
                VNode::Scaled(f, _) => assert_eq!(f, &vec![SFactor::Recip(0)]),
                _ => {}
            }
        }
        assert_eq!(products, 1, "{:?}", n.nodes);
        same_numbers(&d, root, &n, roots[0], vec![vec![ScalarId(0), ScalarId(1)]]);
    }

    /// Two bodies of one rigid assembly, their moment about a point q of it, each position
    /// written from another point C: mⱼ uⱼ × (a + α × pⱼ + Ω × (Ω × pⱼ)) with pⱼ = q + uⱼ.
    /// The terms in uⱼ become tensors, and what is left of each body's acceleration,
    /// a + α × q + Ω × (Ω × q), is one node, so that after the distributive law the two
    /// bodies share one product (m₁ u₁ + m₂ u₂) × (a + α × q + Ω × (Ω × q)). Expanded back
    /// and evaluated.
    #[test]
    fn offsets_from_another_point_split_off_the_point() {
        for u_on_the_left in [true, false] {
            offsets_split_off(u_on_the_left);
        }
    }

    /// [`offsets_from_another_point_split_off_the_point`] with each body's product written
    /// u × W, or W × u (then the moment's opposite).
    fn offsets_split_off(u_on_the_left: bool) {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let [omega, alpha, a, q, u1, u2] =
            [0, 1, 2, 3, 4, 5].map(|i| d.add(VNode::Input(letter(i))));
        let mut root = Vec::new();
        for (k, u) in [(0, u1), (1, u2)] {
            let p = d.lin(vec![(Q::one(), q), (Q::one(), u)]);
            let ap = d.cross(alpha, p);
            let op = d.cross(omega, p);
            let oop = d.cross(omega, op);
            let acc = d.lin(vec![(Q::one(), a), (Q::one(), ap), (Q::one(), oop)]);
            let w = d.scaled(vec![SFactor::Sym(ScalarId(k))], acc);
            let product = if u_on_the_left {
                d.cross(u, w)
            } else {
                d.cross(w, u)
            };
            root.push((Q::one(), product));
        }
        let root = d.lin(root);
        let (n, roots) = d.parallel_axis(&[root], &[]);
        let (n, roots) = n.distributed(&roots);
        let want = d.expand(root, &lim).unwrap();
        let back = n.expand(roots[0], &lim).unwrap();
        assert!(
            back == want || dtilde_symbolic::equiv::equivalent(&back, &want, &lim.fresh()).unwrap()
        );
        same_numbers(&d, root, &n, roots[0], Vec::new());
        // The tensors, one sum on α and one on Ω, and of the products: Ω × (Ω × q), α × q,
        // Ω × (J Ω) and the one product of the masses' sum.
        let count = |f: fn(&VNode) -> bool| n.nodes.iter().filter(|x| f(x)).count();
        assert_eq!(
            count(|x| matches!(x, VNode::ApplySum(..))),
            2,
            "{:?}",
            n.nodes
        );
        assert_eq!(count(|x| matches!(x, VNode::Cross(..))), 5, "{:?}", n.nodes);
    }

    /// m r × (α × r + Ω × (Ω × r)) for two bodies, and the centre term c × (α × c) with
    /// c = m₁ r₁ + m₂ r₂ written through its parts: all become tensors, and expand back to the
    /// same polynomial.
    #[test]
    fn parallel_axis_terms_expand_back() {
        let lim = Limits::default();
        let mut d = VDag::new(true);
        let (omega, alpha) = (
            d.add(VNode::Input(letter(0))),
            d.add(VNode::Input(letter(1))),
        );
        let r: Vec<VId> = (2..4).map(|i| d.add(VNode::Input(letter(i)))).collect();
        let m = |i: u32| vec![SFactor::Sym(ScalarId(i))];
        let mut terms = Vec::new();
        let mut scaled = Vec::new();
        for (i, &ri) in r.iter().enumerate() {
            let a = d.cross(alpha, ri);
            let o = d.cross(omega, ri);
            let oo = d.cross(omega, o);
            let acc = d.lin(vec![(Q::one(), a), (Q::one(), oo)]);
            let macc = d.scaled(m(i as u32), acc);
            terms.push((Q::one(), d.cross(ri, macc)));
            scaled.push((Q::one(), d.scaled(m(i as u32), ri)));
        }
        // c × (α × (−c / 2)) and (α × c) × c, the second with u on the right.
        let c = d.lin(scaled.clone());
        let parts: Vec<(Q, VId)> = r
            .iter()
            .enumerate()
            .map(|(i, &ri)| {
                let a = d.cross(alpha, ri);
                (Q::new(-1, 2), d.scaled(m(i as u32), a))
            })
            .collect();
        let w = d.lin(parts);
        terms.push((Q::one(), d.cross(c, w)));
        let ac = d.cross(alpha, c);
        terms.push((Q::from(3), d.cross(ac, c)));
        // Coefficients that sum to a polynomial (m₀ + m₁ + m₀) and to one with a constant
        // (2 + m₁), which the scalar program forms with a constant one.
        let a0 = d.cross(alpha, r[0]);
        let r0a0 = d.cross(r[0], a0);
        terms.push((
            Q::one(),
            d.poly(vec![(m(0), Q::one()), (m(1), Q::one())], r0a0),
        ));
        let a1 = d.cross(alpha, r[1]);
        terms.push((Q::from(2), d.cross(r[1], a1)));
        let root = d.lin(terms);
        let (p, roots) = d.parallel_axis(&[root], &[]);
        let tensors = p
            .nodes
            .iter()
            .filter(|n| matches!(n, VNode::ApplySum(ts, _) if !ts.offsets.is_empty()))
            .count();
        // Two bodies' α and Ω terms, and c's α term twice (once each side).
        assert!(tensors >= 5, "{:?}", p.nodes);
        // Equal as vectors: Ω × (u × (Ω × u)) and u × (Ω × (Ω × u)) are different words of the
        // canonical basis (Jacobi's identity on four letters), so compared component by
        // component.
        let want = d.expand(root, &lim).unwrap();
        let equal = |v: &VPoly| {
            *v == want || dtilde_symbolic::equiv::equivalent(v, &want, &lim.fresh()).unwrap()
        };
        assert!(equal(&p.expand(roots[0], &lim).unwrap()));
        let (q, roots) = p.distributed(&roots);
        assert!(equal(&q.expand(roots[0], &lim).unwrap()));
        // After the distributive law, the α terms are one tensor sum applied once.
        let on_alpha = q
            .nodes
            .iter()
            .filter(|n| matches!(n, VNode::ApplySum(_, x) if q.nodes[x.0 as usize] == VNode::Input(letter(1))))
            .count();
        assert_eq!(on_alpha, 1, "{:?}", q.nodes);
        // And the scalar programs, which form each c G(u) from its six products, give the same
        // numbers as the cross products.
        same_numbers(&d, root, &q, roots[0], Vec::new());
    }
}
