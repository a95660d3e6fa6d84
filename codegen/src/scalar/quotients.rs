//! A reciprocal that a few products alone read, divided into them.
//!
//! A centre of mass is ρ Σ mₖ pₖ with ρ = 1 / M: the lowering forms ρ once and multiplies each
//! component by it, one division and three multiplications, where x / M for each component is
//! three divisions. Counted as the kernels count (a division is one operation, with the
//! multiplications), that is one operation fewer, and each component is rounded once instead of
//! twice; on the machines measured, a division of a few components costs no more time than the
//! reciprocal and its products ([`SDag::with_quotients`] is where the programs take it; the
//! README gives the figures). A reciprocal read by more than [`QUOTIENTS`] products, or by
//! anything but a product, stays as it is: then the divisions would queue on the divider.

use super::{SDag, SId, SOp};
use num_traits::One;

/// How many products a reciprocal may be divided into at most.
const QUOTIENTS: usize = 3;

impl SDag {
    /// With folding, every reciprocal 1 / s of the program of `roots` that only products read,
    /// at most [`QUOTIENTS`] of them and none a root, divided into its products: x (1 / s)
    /// becomes x / s, in place (the reciprocal is then read by nothing).
    pub(crate) fn with_quotients(&mut self, roots: &[SId]) {
        if !self.fold {
            return;
        }
        let live = self.live(roots);
        // Each live reciprocal's readers: the products, or None once anything else reads it.
        let mut readers: Vec<Option<Vec<usize>>> = vec![Some(Vec::new()); self.ops.len()];
        for r in roots {
            readers[r.0 as usize] = None;
        }
        for (i, op) in self.ops.iter().enumerate() {
            if !live[i] {
                continue;
            }
            let operands: &[SId] = match op {
                SOp::Add(a, b) | SOp::Sub(a, b) | SOp::Mul(a, b) | SOp::Div(a, b) => &[*a, *b],
                SOp::Neg(a) | SOp::Sin(a) | SOp::Cos(a) => std::slice::from_ref(a),
                _ => &[],
            };
            // A product of the reciprocal with itself is no product to divide into.
            let product = matches!(op, SOp::Mul(a, b) if a != b);
            for x in operands {
                let r = &mut readers[x.0 as usize];
                match (product, r.as_mut()) {
                    (true, Some(list)) => list.push(i),
                    _ => *r = None,
                }
            }
        }
        for r in 0..self.ops.len() {
            let SOp::Div(one, s) = self.ops[r] else {
                continue;
            };
            if !live[r] || self.constant(one).is_none_or(|q| !q.is_one()) {
                continue;
            }
            let Some(products) = readers[r].take() else {
                continue;
            };
            if products.is_empty() || products.len() > QUOTIENTS {
                continue;
            }
            for i in products {
                let SOp::Mul(a, b) = self.ops[i] else {
                    unreachable!("a reader that is a product")
                };
                let x = if a.0 as usize == r { b } else { a };
                let old = std::mem::replace(&mut self.ops[i], SOp::Div(x, s));
                // The program stays interned: the product's entry goes, the quotient's comes.
                self.memo.remove(&old);
                self.memo.entry(SOp::Div(x, s)).or_insert(SId(i as u32));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dtilde_symbolic::poly::Q;
    use dtilde_symbolic::symbols::ScalarId;

    fn eval(p: &SDag, roots: &[SId], x: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = Vec::new();
        for op in &p.ops {
            let at = |s: &SId| v[s.0 as usize];
            v.push(match op {
                SOp::Scalar(s) => x[s.0 as usize],
                SOp::Const(q) => *q.numer() as f64 / *q.denom() as f64,
                SOp::Add(a, b) => at(a) + at(b),
                SOp::Sub(a, b) => at(a) - at(b),
                SOp::Mul(a, b) => at(a) * at(b),
                SOp::Div(a, b) => at(a) / at(b),
                SOp::Neg(a) => -at(a),
                other => unreachable!("not in these programs: {other:?}"),
            });
        }
        roots.iter().map(|r| v[r.0 as usize]).collect()
    }

    /// x, y and z over a mass m through one reciprocal: three divisions, one operation fewer,
    /// the same values to a rounding; four products keep the reciprocal, and so does one that
    /// a sum reads.
    #[test]
    fn a_reciprocal_that_three_products_read_is_divided_into_them() {
        let build = |n: u32, summed: bool| {
            let mut p = SDag::new(true, true);
            let m = p.op(SOp::Scalar(ScalarId(0)));
            let one = p.op(SOp::Const(Q::one()));
            let r = p.op(SOp::Div(one, m));
            let mut roots: Vec<SId> = (1..=n)
                .map(|i| {
                    let x = p.op(SOp::Scalar(ScalarId(i)));
                    p.mul(x, r)
                })
                .collect();
            if summed {
                let y = p.op(SOp::Scalar(ScalarId(n + 1)));
                roots.push(p.add(r, y));
            }
            (p, roots)
        };
        let x = [1.7, 0.3, -2.5, 4.0, 1.25, 0.5];
        for (n, summed, divided) in [
            (3, false, true),
            (1, false, true),
            (4, false, false),
            (2, true, false),
        ] {
            let (mut p, roots) = build(n, summed);
            let before = (p.count(&roots), eval(&p, &roots, &x));
            p.with_quotients(&roots);
            let after = (p.count(&roots), eval(&p, &roots, &x));
            let divisions = roots
                .iter()
                .filter(|r| matches!(p.ops[r.0 as usize], SOp::Div(..)))
                .count();
            assert_eq!(
                divisions,
                if divided { n as usize } else { 0 },
                "{n} {summed}"
            );
            let fewer = if divided { 1 } else { 0 };
            assert_eq!(after.0.mul + fewer, before.0.mul, "{n} {summed}");
            for (a, b) in after.1.iter().zip(&before.1) {
                assert!((a - b).abs() <= 1e-15 * b.abs(), "{a} {b}");
            }
        }
    }
}
