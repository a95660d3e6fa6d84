//! The component level: the vector DAG lowered to scalar operations, with component-level CSE
//! (interning, commutative operands ordered) and folding of ones, signs and small constants.

use crate::vector::{TensorSum, VDag, VId, VNode};
use dtilde_symbolic::poly::{SFactor, Q};
use dtilde_symbolic::symbols::{Letter, ScalarId, TensorLetter, VectorId};
use num_traits::{CheckedAdd, CheckedMul, CheckedSub, One, Signed, ToPrimitive, Zero};
use rustc_hash::FxHashMap;

/// A scalar operation's id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SId(pub u32);

/// One scalar operation.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum SOp {
    /// A component (0, 1, 2) of an input vector.
    Component(Letter, u8),
    /// A scalar input.
    Scalar(ScalarId),
    /// The component (i, j), i <= j, of a symmetric tensor input.
    TensorComponent(TensorLetter, u8, u8),
    /// A rational constant.
    Const(Q),
    /// `a + b`
    Add(SId, SId),
    /// `a - b`
    Sub(SId, SId),
    /// `a * b`
    Mul(SId, SId),
    /// `-a`
    Neg(SId),
    /// `a / b` (the reciprocal of a sum of masses; counted as a multiplication)
    Div(SId, SId),
    /// `sin a` (a joint angle's)
    Sin(SId),
    /// `cos a`
    Cos(SId),
    /// Entry (i, j) of a rotation input (`joints::Joints::rotation_names`: `base_R`, `R_J`).
    Rotation(u32, u8, u8),
}

impl SOp {
    /// Its operands, in order.
    pub(crate) fn operands(&self) -> impl Iterator<Item = SId> {
        let (a, b) = match *self {
            SOp::Add(a, b) | SOp::Sub(a, b) | SOp::Mul(a, b) | SOp::Div(a, b) => (Some(a), Some(b)),
            SOp::Neg(a) | SOp::Sin(a) | SOp::Cos(a) => (Some(a), None),
            _ => (None, None),
        };
        a.into_iter().chain(b)
    }
}

mod heights;
mod quotients;
pub(crate) mod rigid;
mod signs;

/// Operation counts, each kind apart (a subtraction counts as an add).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Multiplications.
    pub mul: usize,
    /// Additions and subtractions.
    pub add: usize,
    /// Negations.
    pub neg: usize,
    /// Sines and cosines (of joint angles).
    pub trig: usize,
}

impl OpCount {
    /// All operations together.
    pub fn total(&self) -> usize {
        self.mul + self.add + self.neg
    }
}

/// The scalar program; with `intern`, equal operations are one (component-level CSE).
#[derive(Debug, Default, Clone)]
pub struct SDag {
    /// The operations, operands before their uses.
    pub ops: Vec<SOp>,
    memo: FxHashMap<SOp, SId>,
    intern: bool,
    fold: bool,
    /// The masses each reciprocal of the model sums.
    recips: Vec<Vec<ScalarId>>,
    /// The probe of a tensor-valued form and the column being lowered: the probe's components
    /// are the constants of eⱼ, which folding then drops.
    probe: Option<(VectorId, usize)>,
    /// Letters, tensors and scalars whose values are computed in the program (a jointed model's,
    /// from the joint coordinates) rather than read from inputs.
    pub(crate) bound: Bound,
    /// The sums whose points that turn with one frame are lowered as K x ([`rigid`]), with
    /// their pairs of items; [`rigid::both_ways`] fills it for one of the two programs it
    /// compares.
    pub(crate) rigid: rigid::Pairs,
}

/// The values a jointed kernel computes for its forms' letters ([`crate::joints`]).
#[derive(Debug, Default, Clone)]
pub(crate) struct Bound {
    pub vectors: FxHashMap<Letter, [SId; 3]>,
    pub tensors: FxHashMap<TensorLetter, [[SId; 3]; 3]>,
    pub scalars: FxHashMap<ScalarId, SId>,
}

impl SDag {
    /// An empty program.
    pub fn new(intern: bool, fold: bool) -> Self {
        SDag {
            intern,
            fold,
            ..SDag::default()
        }
    }

    /// An empty program with this one's settings and reciprocals, with room for its operations
    /// (a rebuilding pass's output, which has at most as many).
    pub(crate) fn emptied(&self) -> Self {
        let n = self.ops.len();
        SDag {
            ops: Vec::with_capacity(n),
            memo: FxHashMap::with_capacity_and_hasher(n, Default::default()),
            ..SDag::new(self.intern, self.fold).with_recips(self.recips.clone())
        }
    }

    /// The same program, with the masses each reciprocal of the model sums.
    pub fn with_recips(mut self, recips: Vec<Vec<ScalarId>>) -> Self {
        self.recips = recips;
        self
    }

    fn push(&mut self, op: SOp) -> SId {
        // Leaves are always shared: reading an input or naming a constant costs nothing.
        let leaf = matches!(
            op,
            SOp::Component(..)
                | SOp::Scalar(_)
                | SOp::Const(_)
                | SOp::TensorComponent(..)
                | SOp::Rotation(..)
        );
        if self.intern || leaf {
            if let Some(&id) = self.memo.get(&op) {
                return id;
            }
        }
        let id = SId(self.ops.len() as u32);
        self.ops.push(op.clone());
        if self.intern || leaf {
            self.memo.insert(op, id);
        }
        id
    }

    /// The constant an operation is, if it is one.
    fn constant(&self, id: SId) -> Option<Q> {
        match &self.ops[id.0 as usize] {
            SOp::Const(q) => Some(*q),
            _ => None,
        }
    }

    fn is(&self, id: SId, value: i64) -> bool {
        self.constant(id) == Some(Q::from(value as i128))
    }

    /// The operation on two constants, as a constant: exact where the rational fits, else the
    /// nearest within 2⁻⁶² (a jointed model's rotations of its constants).
    fn folded(
        &mut self,
        a: SId,
        b: SId,
        f: impl Fn(&Q, &Q) -> Option<Q>,
        g: impl Fn(f64, f64) -> f64,
    ) -> Option<SId> {
        let (x, y) = (self.constant(a)?, self.constant(b)?);
        let q = f(&x, &y).unwrap_or_else(|| {
            let v = |q: &Q| {
                q.numer().to_f64().unwrap_or(f64::NAN) / q.denom().to_f64().unwrap_or(f64::NAN)
            };
            const SCALE: i128 = 1 << 62;
            Q::new((g(v(&x), v(&y)) * SCALE as f64).round() as i128, SCALE)
        });
        Some(self.push(SOp::Const(q)))
    }

    pub(crate) fn add(&mut self, a: SId, b: SId) -> SId {
        if let Some(c) = self.folded(a, b, |x, y| x.checked_add(y), |x, y| x + y) {
            return c;
        }
        // Zeros come only from a probe's components (tensor-valued forms), and go at once.
        if self.is(a, 0) {
            return b;
        }
        if self.is(b, 0) {
            return a;
        }
        let (a, b) = if self.intern {
            (a.min(b), a.max(b))
        } else {
            (a, b)
        };
        self.push(SOp::Add(a, b))
    }

    pub(crate) fn sub(&mut self, a: SId, b: SId) -> SId {
        if let Some(c) = self.folded(a, b, |x, y| x.checked_sub(y), |x, y| x - y) {
            return c;
        }
        if self.is(b, 0) {
            return a;
        }
        if self.is(a, 0) {
            return self.push(SOp::Neg(b));
        }
        self.push(SOp::Sub(a, b))
    }

    pub(crate) fn mul(&mut self, a: SId, b: SId) -> SId {
        if let Some(c) = self.folded(a, b, |x, y| x.checked_mul(y), |x, y| x * y) {
            return c;
        }
        if self.is(a, 0) || self.is(b, 1) {
            return a;
        }
        if self.is(b, 0) || self.is(a, 1) {
            return b;
        }
        let (a, b) = if self.intern {
            (a.min(b), a.max(b))
        } else {
            (a, b)
        };
        self.push(SOp::Mul(a, b))
    }

    /// `q · x` as a positive part and a sign: folding turns 2 x into x + x and drops ones.
    fn scaled(&mut self, q: Q, x: SId) -> (bool, SId) {
        let negative = q.is_negative();
        let a = q.abs();
        if a.is_one() {
            return (negative, x);
        }
        if self.fold && a == Q::from(2) {
            return (negative, self.add(x, x));
        }
        let c = self.push(SOp::Const(a));
        (negative, self.mul(c, x))
    }

    /// A term of a linear combination: `q · x` as a sign and a positive part.
    fn term(&mut self, q: Q, x: SId) -> (bool, SId) {
        if self.fold {
            self.scaled(q, x)
        } else if q.is_one() {
            (false, x)
        } else {
            let c = self.push(SOp::Const(q));
            (false, self.mul(c, x))
        }
    }

    /// `±a ± b` as a sign and a positive part: a subtraction where the signs differ.
    fn combine(&mut self, (na, a): (bool, SId), (nb, b): (bool, SId)) -> (bool, SId) {
        match (na, nb) {
            (false, false) => (false, self.add(a, b)),
            (false, true) => (false, self.sub(a, b)),
            (true, false) => (false, self.sub(b, a)),
            (true, true) => (true, self.add(a, b)),
        }
    }

    /// `Σ q_i x_i` as a balanced tree, (a + b) + (c + d): the same additions as a chain, in
    /// log₂ n steps of latency instead of n - 1. For the kernel's outputs, whose partial sums
    /// nothing else shares.
    fn balanced(&mut self, items: &[(Q, SId)]) -> (bool, SId) {
        if let [(q, x)] = items {
            return self.term(*q, *x);
        }
        let (l, r) = items.split_at(items.len() / 2);
        let (l, r) = (self.balanced(l), self.balanced(r));
        self.combine(l, r)
    }

    /// `Σ q_i x_i`: accumulated from the right so that sums sharing a suffix share operations
    /// (ω3 = w3 + ω2 reuses ω2), or balanced.
    fn linear(&mut self, items: &[(Q, SId)], balance: bool) -> SId {
        let acc = if items.is_empty() {
            None
        } else if balance {
            Some(self.balanced(items))
        } else {
            let mut acc: Option<(bool, SId)> = None;
            for &(q, x) in items.iter().rev() {
                let t = self.term(q, x);
                acc = Some(match acc {
                    None => t,
                    Some(a) => self.combine(t, a),
                });
            }
            acc
        };
        match acc {
            None => self.push(SOp::Const(Q::zero())),
            Some((false, x)) => x,
            Some((true, x)) => self.push(SOp::Neg(x)),
        }
    }

    fn dot(&mut self, a: [SId; 3], b: [SId; 3]) -> SId {
        let p: Vec<(Q, SId)> = (0..3).map(|i| (Q::one(), self.mul(a[i], b[i]))).collect();
        self.linear(&p, false)
    }

    fn cross(&mut self, a: [SId; 3], b: [SId; 3]) -> [SId; 3] {
        let mut c = |i: usize, j: usize| {
            let l = self.mul(a[i], b[j]);
            let r = self.mul(a[j], b[i]);
            self.sub(l, r)
        };
        [c(1, 2), c(2, 0), c(0, 1)]
    }

    /// Pushes an operation (a jointed kernel's sines, cosines and inputs).
    pub(crate) fn op(&mut self, op: SOp) -> SId {
        self.push(op)
    }

    fn input(&mut self, l: Letter) -> [SId; 3] {
        if let Some(v) = self.bound.vectors.get(&l) {
            return *v;
        }
        if let Some((t, v)) = l.application() {
            let v = self.input(v);
            return self.apply(t, v);
        }
        if let Some((probe, column)) = self.probe {
            if l.vector() == probe {
                return [0, 1, 2].map(|i| {
                    let q = if i == column { Q::one() } else { Q::zero() };
                    self.push(SOp::Const(q))
                });
            }
        }
        [0, 1, 2].map(|i| self.push(SOp::Component(l, i)))
    }

    /// The tensor atom `t` applied to the components `v`.
    fn apply(&mut self, t: TensorLetter, v: [SId; 3]) -> [SId; 3] {
        [0u8, 1, 2].map(|i| {
            let row = [0u8, 1, 2].map(|j| self.tensor(t, i, j));
            self.dot(row, v)
        })
    }

    /// `(Σ q T + Σ c G(u)) v`: the symmetric sum's six entries, then its rows dotted with `v`.
    /// A parallel-axis tensor c G(u), with w = c u, adds w_j u_j + w_k u_k to entry (i, i) and
    /// −w_i u_j to entry (i, j): six products, and three more for w where c is not a constant.
    fn apply_sum(&mut self, ts: &TensorSum, v: [SId; 3], out: &[[SId; 3]]) -> [SId; 3] {
        let mut entries: [[Vec<(Q, SId)>; 3]; 3] = Default::default();
        for i in 0u8..3 {
            for j in i..3 {
                entries[i as usize][j as usize] = ts
                    .atoms
                    .iter()
                    .map(|(q, t)| (*q, self.tensor(*t, i, j)))
                    .collect();
            }
        }
        for (c, u) in &ts.offsets {
            let u = out[u.0 as usize];
            let (q, w) = match c.as_slice() {
                [(m, q)] if m.is_empty() => (*q, u),
                _ => {
                    let terms: Vec<(Q, SId)> = c
                        .iter()
                        .map(|(m, q)| {
                            let x = if m.is_empty() {
                                self.push(SOp::Const(Q::one()))
                            } else {
                                self.monomial(m)
                            };
                            (*q, x)
                        })
                        .collect();
                    let s = self.linear(&terms, false);
                    (Q::one(), [0, 1, 2].map(|i| self.mul(s, u[i])))
                }
            };
            let d = [0, 1, 2].map(|i| self.mul(w[i], u[i]));
            for i in 0..3 {
                for j in i..3 {
                    if i == j {
                        let (a, b) = ((i + 1) % 3, (i + 2) % 3);
                        entries[i][i].extend([(q, d[a]), (q, d[b])]);
                    } else {
                        let p = self.mul(w[i], u[j]);
                        entries[i][j].push((-q, p));
                    }
                }
            }
        }
        let mut m = [[None::<SId>; 3]; 3];
        for i in 0..3 {
            for j in i..3 {
                let e = self.linear(&entries[i][j], false);
                m[i][j] = Some(e);
                m[j][i] = Some(e);
            }
        }
        let m = m.map(|row| row.map(|e| e.expect("every entry")));
        [0, 1, 2].map(|i| self.dot(m[i], v))
    }

    fn tensor(&mut self, t: TensorLetter, i: u8, j: u8) -> SId {
        if let Some(m) = self.bound.tensors.get(&t) {
            return m[i as usize][j as usize];
        }
        self.push(SOp::TensorComponent(t, i.min(j), i.max(j)))
    }

    /// The product of a monomial's factors (at least one).
    fn monomial(&mut self, factors: &[SFactor]) -> SId {
        let mut s = self.factor(&factors[0]);
        for f in &factors[1..] {
            let x = self.factor(f);
            s = self.mul(s, x);
        }
        s
    }

    fn factor(&mut self, f: &SFactor) -> SId {
        match *f {
            SFactor::Sym(s) => match self.bound.scalars.get(&s) {
                Some(&v) => v,
                None => self.push(SOp::Scalar(s)),
            },
            SFactor::Dot(a, b) => {
                let (a, b) = (self.input(a), self.input(b));
                self.dot(a, b)
            }
            SFactor::Triple(a, b, c) => {
                let (a, b, c) = (self.input(a), self.input(b), self.input(c));
                let bc = self.cross(b, c);
                self.dot(a, bc)
            }
            SFactor::Trace(t) => {
                let d: Vec<(Q, SId)> = (0..3).map(|i| (Q::one(), self.tensor(t, i, i))).collect();
                self.linear(&d, false)
            }
            SFactor::Recip(r) => {
                let masses: Vec<(Q, SId)> = self.recips[r as usize]
                    .clone()
                    .into_iter()
                    .map(|m| (Q::one(), self.push(SOp::Scalar(m))))
                    .collect();
                let sum = self.linear(&masses, false);
                let one = self.push(SOp::Const(Q::one()));
                self.push(SOp::Div(one, sum))
            }
        }
    }

    /// Lowers every node of a vector DAG, each once; returns the components of each node. With
    /// folding, the sums of `roots` are balanced trees.
    pub fn lower(&mut self, dag: &VDag, roots: &[VId]) -> Vec<[SId; 3]> {
        let mut out: Vec<[SId; 3]> = Vec::with_capacity(dag.nodes.len());
        // Points that turn with one frame, α × x + ω × (ω × x), as K(α, ω) x.
        let rigid = std::mem::take(&mut self.rigid);
        for (id, node) in dag.nodes.iter().enumerate() {
            let balance = self.fold && roots.contains(&VId(id as u32));
            let v = match node {
                VNode::Input(l) => self.input(*l),
                VNode::Cross(a, b) => self.cross(out[a.0 as usize], out[b.0 as usize]),
                VNode::Lin(items) if rigid.contains_key(&VId(id as u32)) => {
                    let comps = self.rigid_items(items, &rigid[&VId(id as u32)], &out);
                    comps.map(|c| self.linear(&c, balance))
                }
                VNode::Lin(items) => [0, 1, 2].map(|i| {
                    let comps: Vec<(Q, SId)> = items
                        .iter()
                        .map(|(q, v)| (*q, out[v.0 as usize][i]))
                        .collect();
                    self.linear(&comps, balance)
                }),
                VNode::Scaled(factors, v) => {
                    let s = self.monomial(factors);
                    let v = out[v.0 as usize];
                    [0, 1, 2].map(|i| self.mul(s, v[i]))
                }
                VNode::Poly(monomials, v) => {
                    let terms: Vec<(Q, SId)> = monomials
                        .iter()
                        .map(|(m, q)| (*q, self.monomial(m)))
                        .collect();
                    let s = self.linear(&terms, false);
                    let v = out[v.0 as usize];
                    [0, 1, 2].map(|i| self.mul(s, v[i]))
                }
                VNode::Apply(t, v) => self.apply(*t, out[v.0 as usize]),
                VNode::ApplySum(ts, v) => self.apply_sum(ts, out[v.0 as usize], &out),
            };
            out.push(v);
        }
        self.rigid = rigid;
        out
    }

    /// With folding, the program as it is emitted: its signs carried to where they are free
    /// ([`SDag::with_signs_folded`]), then its sums added in the order their operands are ready
    /// ([`heights`]); without, as it is.
    pub(crate) fn finished(self, roots: Vec<SId>) -> (SDag, Vec<SId>) {
        if !self.fold {
            return (self, roots);
        }
        let (s, roots) = self.with_signs_folded(roots);
        s.with_quotients(&roots).reassociated(&roots)
    }

    /// The operations reachable from `roots`, in program order.
    pub fn live(&self, roots: &[SId]) -> Vec<bool> {
        let mut live = vec![false; self.ops.len()];
        let mut stack: Vec<SId> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut live[id.0 as usize], true) {
                continue;
            }
            stack.extend(self.ops[id.0 as usize].operands());
        }
        live
    }

    /// How many times each operation is read: by the `live` operations and as one of `roots`
    /// (a root listed twice counts twice).
    pub(crate) fn uses(&self, live: &[bool], roots: &[SId]) -> Vec<u32> {
        let mut uses = vec![0u32; self.ops.len()];
        for r in roots {
            uses[r.0 as usize] += 1;
        }
        for (op, _) in self.ops.iter().zip(live).filter(|(_, live)| **live) {
            for x in op.operands() {
                uses[x.0 as usize] += 1;
            }
        }
        uses
    }

    /// The values of `roots` with scalar input i equal to `x[i]` (the unit tests' programs:
    /// scalar inputs, constants and arithmetic).
    #[cfg(test)]
    pub(crate) fn values_at(&self, roots: &[SId], x: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            let at = |s: &SId| v[s.0 as usize];
            v.push(match op {
                SOp::Scalar(s) => x[s.0 as usize],
                SOp::Const(q) => *q.numer() as f64 / *q.denom() as f64,
                SOp::Add(a, b) => at(a) + at(b),
                SOp::Sub(a, b) => at(a) - at(b),
                SOp::Mul(a, b) => at(a) * at(b),
                SOp::Div(a, b) => at(a) / at(b),
                SOp::Neg(a) => -at(a),
                SOp::Sin(a) => at(a).sin(),
                SOp::Cos(a) => at(a).cos(),
                other => unreachable!("not in these programs: {other:?}"),
            });
        }
        roots.iter().map(|r| v[r.0 as usize]).collect()
    }

    /// The operation counts of what `roots` need.
    pub fn count(&self, roots: &[SId]) -> OpCount {
        let mut c = OpCount::default();
        for (op, live) in self.ops.iter().zip(self.live(roots)) {
            if !live {
                continue;
            }
            match op {
                SOp::Add(..) | SOp::Sub(..) => c.add += 1,
                SOp::Mul(..) | SOp::Div(..) => c.mul += 1,
                SOp::Neg(_) => c.neg += 1,
                SOp::Sin(_) | SOp::Cos(_) => c.trig += 1,
                _ => {}
            }
        }
        c
    }
}

/// Lowers `roots` of a fresh vector DAG; returns the program and each root's components. With a
/// `probe` (tensor-valued forms X u), each root gives three outputs, the columns X eⱼ, lowered one
/// after the other into the same program, so that what does not depend on u is computed once.
pub fn program(
    dag: &VDag,
    roots: &[VId],
    intern: bool,
    fold: bool,
    recips: Vec<Vec<ScalarId>>,
    probe: Option<VectorId>,
) -> (SDag, Vec<[SId; 3]>) {
    rigid::both_ways(
        dag,
        roots,
        intern,
        |pairs| {
            let mut s = SDag::new(intern, fold).with_recips(recips.clone());
            s.rigid = pairs;
            lowered(s, dag, roots, probe)
        },
        |(p, outs)| p.count(&outs.concat()),
    )
}

/// [`program`] on a program `s` made ready for it.
fn lowered(
    mut s: SDag,
    dag: &VDag,
    roots: &[VId],
    probe: Option<VectorId>,
) -> (SDag, Vec<[SId; 3]>) {
    let Some(probe) = probe else {
        let comps = s.lower(dag, roots);
        let outs = roots.iter().map(|r| comps[r.0 as usize]).collect();
        return finished_vectors(s, outs);
    };
    let columns: Vec<Vec<[SId; 3]>> = (0..3)
        .map(|j| {
            s.probe = Some((probe, j));
            s.lower(dag, roots)
        })
        .collect();
    s.probe = None;
    let mut outs: Vec<[SId; 3]> = roots
        .iter()
        .flat_map(|r| columns.iter().map(|c| c[r.0 as usize]))
        .collect();
    if s.intern {
        mirrored(&mut outs);
    }
    finished_vectors(s, outs)
}

/// Each tensor's entries below the diagonal as the entries above it: entry (i, j) for i > j is
/// entry (j, i), so that the one value serves both and the tensor is symmetric exactly, as every
/// tensor-valued quantity of the model language is (its tensors are symmetric, and so are
/// `inertia(…)`, sums, scalar multiples and local derivatives of symmetric tensors), where the
/// two entries lowered apart may differ in their last bits. `outs` holds each tensor's columns
/// in turn; the entries no output reads any more are left for [`SDag::finished`] to drop. Part
/// of the component-level CSE, which takes equal values for one.
fn mirrored(outs: &mut [[SId; 3]]) {
    for columns in outs.chunks_mut(3) {
        // Entry (i, j) is column j's component i.
        for (i, j) in [(1, 0), (2, 0), (2, 1)] {
            columns[j][i] = columns[i][j];
        }
    }
}

/// [`SDag::finished`] of a program whose outputs are vectors.
fn finished_vectors(s: SDag, outs: Vec<[SId; 3]>) -> (SDag, Vec<[SId; 3]>) {
    let (s, roots) = s.finished(outs.concat());
    let outs = roots.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    (s, outs)
}
