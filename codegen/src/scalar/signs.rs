//! Signs carried to where they are free.
//!
//! The lowering writes a negation where a sum's sign comes out negative, or a constant is
//! negative (a jointed model's rotated offsets), and it multiplies by a zero component of a
//! constant when that zero is negated first (−0 is not a constant to the folding). Carrying each
//! value's sign beside it instead, −a · b = −(a b), −a + b = b − a, −(−a) = a, sin(−a) = −sin a,
//! cos(−a) = cos a, a sign only costs an operation where it reaches an output (none where that
//! is a difference, −(a − b) = b − a, or a constant's product, −(k y) = (−k) y), and a product with
//! a zero folds away. [`SDag::signs_folded`] rebuilds a program that way. Every step is exact in
//! floating point (a sign flip is exact, and a − b is a + (−b)), so the values are the same up
//! to the sign of a zero, except where a carried sign lets two constants fold into one (a
//! rational computed exactly where the program computed it in f64).

use super::{SDag, SId, SOp};
use num_traits::Signed;

impl SDag {
    /// With folding, this program with its signs carried to where they are free, where that
    /// has fewer operations ([`SDag::signs_folded`]); else the program as it is. Every folded
    /// program passes here: the kernels', the jointed kernels' and those the lowerings are
    /// chosen by.
    pub(crate) fn with_signs_folded(self, roots: Vec<SId>) -> (SDag, Vec<SId>) {
        if !self.fold {
            return (self, roots);
        }
        match self.signs_folded(&roots) {
            Some(folded) => folded,
            None => (self, roots),
        }
    }

    /// The program of `roots` rebuilt with every value's sign carried beside it, and the new
    /// roots; `None` unless it has fewer operations.
    pub(crate) fn signs_folded(&self, roots: &[SId]) -> Option<(SDag, Vec<SId>)> {
        let live = self.live(roots);
        let mut new = self.emptied();
        // Each old operation's new one and whether it is negated: old = ±new.
        let mut map: Vec<(SId, bool)> = Vec::with_capacity(self.ops.len());
        for (i, op) in self.ops.iter().enumerate() {
            if !live[i] {
                // Never read: a placeholder keeps the indices.
                map.push((SId(0), false));
                continue;
            }
            let at = |x: &SId| map[x.0 as usize];
            let v = match op {
                SOp::Const(q) if q.is_negative() => (new.push(SOp::Const(-*q)), true),
                SOp::Add(a, b) => new.signed_sum(at(a), at(b)),
                SOp::Sub(a, b) => {
                    let (y, ny) = at(b);
                    new.signed_sum(at(a), (y, !ny))
                }
                SOp::Mul(a, b) => {
                    let ((x, nx), (y, ny)) = (at(a), at(b));
                    let p = new.mul(x, y);
                    (p, nx != ny && !new.is(p, 0))
                }
                SOp::Div(a, b) => {
                    let ((x, nx), (y, ny)) = (at(a), at(b));
                    (new.push(SOp::Div(x, y)), nx != ny)
                }
                SOp::Neg(a) => {
                    let (x, nx) = at(a);
                    (x, !nx && !new.is(x, 0))
                }
                SOp::Sin(a) => {
                    let (x, nx) = at(a);
                    (new.push(SOp::Sin(x)), nx)
                }
                SOp::Cos(a) => (new.push(SOp::Cos(at(a).0)), false),
                leaf => (new.push(leaf.clone()), false),
            };
            map.push(v);
        }
        let new_roots: Vec<SId> = roots
            .iter()
            .map(|r| match map[r.0 as usize] {
                // −(a − b) is b − a, −(k y) is (−k) y, −(q) is −q.
                (x, true) => match new.ops[x.0 as usize].clone() {
                    SOp::Sub(a, b) => new.sub(b, a),
                    SOp::Const(q) => new.push(SOp::Const(-q)),
                    SOp::Mul(a, b) => match (new.constant(a), new.constant(b)) {
                        (Some(q), _) => {
                            let k = new.push(SOp::Const(-q));
                            new.mul(k, b)
                        }
                        (None, Some(q)) => {
                            let k = new.push(SOp::Const(-q));
                            new.mul(k, a)
                        }
                        (None, None) => new.push(SOp::Neg(x)),
                    },
                    _ => new.push(SOp::Neg(x)),
                },
                (x, false) => x,
            })
            .collect();
        (new.count(&new_roots).total() < self.count(roots).total()).then_some((new, new_roots))
    }

    /// `±x ± y` as a new operation and its sign: a subtraction where the signs differ, a zero
    /// dropped.
    pub(super) fn signed_sum(&mut self, (x, nx): (SId, bool), (y, ny): (SId, bool)) -> (SId, bool) {
        if self.is(x, 0) {
            return (y, ny);
        }
        if self.is(y, 0) {
            return (x, nx);
        }
        match (nx, ny) {
            (false, false) => (self.add(x, y), false),
            (false, true) => (self.sub(x, y), false),
            (true, false) => (self.sub(y, x), false),
            (true, true) => (self.add(x, y), true),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{SDag, SId, SOp};
    use dtilde_symbolic::poly::Q;
    use dtilde_symbolic::symbols::ScalarId;

    fn inputs(p: &mut SDag) -> [SId; 3] {
        [0, 1, 2].map(|i| p.op(SOp::Scalar(ScalarId(i))))
    }

    /// Folded and unfolded agree on a few points, and the folded program has `ops` operations.
    fn check(p: &SDag, roots: &[SId], ops: usize) {
        let (new, new_roots) = p.signs_folded(roots).expect("fewer operations");
        for x in [[0.3, -1.7, 2.5], [-0.9, 0.4, 1.1], [1.5, 2.0, -0.25]] {
            assert_eq!(p.values_at(roots, &x), new.values_at(&new_roots, &x));
        }
        let c = new.count(&new_roots);
        assert_eq!(c.total() + c.trig, ops, "{:?}", new.ops);
    }

    #[test]
    fn a_negated_factor_becomes_a_subtraction() {
        // (−a) b + c = c − a b; (−a)(−b) − c = a b − c: a b once, two subtractions.
        let mut p = SDag::new(true, true);
        let [a, b, c] = inputs(&mut p);
        let na = p.op(SOp::Neg(a));
        let nb = p.op(SOp::Neg(b));
        let m = p.mul(na, b);
        let s = p.add(m, c);
        let mm = p.mul(na, nb);
        let t = p.sub(mm, c);
        check(&p, &[s, t], 3);
    }

    #[test]
    fn a_negated_zero_folds_its_products_away() {
        // a (−0) + b (−c) = −(b c)... written b·(−c) + a·(−0): one product and one sign.
        let mut p = SDag::new(true, true);
        let [a, b, c] = inputs(&mut p);
        let zero = p.op(SOp::Const(Q::from(0)));
        let nz = p.op(SOp::Neg(zero));
        let nc = p.op(SOp::Neg(c));
        let x = p.mul(a, nz);
        let y = p.mul(b, nc);
        let s = p.add(x, y);
        check(&p, &[s], 2);
    }

    #[test]
    fn sines_carry_the_sign_and_cosines_drop_it() {
        // sin(−a) + cos(−a) b = cos(a) b − sin(a): four operations (two of them trigonometric).
        let mut p = SDag::new(true, true);
        let [a, b, _] = inputs(&mut p);
        let na = p.op(SOp::Neg(a));
        let (s, c) = (p.op(SOp::Sin(na)), p.op(SOp::Cos(na)));
        let m = p.mul(c, b);
        let r = p.add(s, m);
        check(&p, &[r], 4);
    }

    #[test]
    fn a_negative_constant_is_a_sign() {
        // −((−3/2) a − (−b)) = (3/2) a − b: two operations, no negation.
        let mut p = SDag::new(true, true);
        let [a, b, _] = inputs(&mut p);
        let k = p.op(SOp::Const(Q::new(-3, 2)));
        let n = p.op(SOp::Neg(b));
        let m = p.mul(k, a);
        let s = p.sub(m, n);
        let r = p.op(SOp::Neg(s));
        check(&p, &[r], 2);
    }

    #[test]
    fn an_output_that_is_a_constant_times_a_value_takes_the_sign_into_the_constant() {
        // −((3/2) a) = (−3/2) a: one product, where the program had a product and a negation.
        let mut p = SDag::new(true, true);
        let [a, _, _] = inputs(&mut p);
        let k = p.op(SOp::Const(Q::new(3, 2)));
        let m = p.mul(k, a);
        let r = p.op(SOp::Neg(m));
        check(&p, &[r], 1);
    }

    #[test]
    fn a_program_without_signs_to_carry_is_left_as_it_is() {
        let mut p = SDag::new(true, true);
        let [a, b, c] = inputs(&mut p);
        let m = p.mul(a, b);
        let s = p.sub(c, m);
        let r = p.op(SOp::Neg(s));
        // c − a b has no sign to carry; −(c − a b) is a b − c, one operation fewer.
        assert!(p.signs_folded(&[s]).is_none());
        check(&p, &[r], 2);
    }
}
