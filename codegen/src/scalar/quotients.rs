//! A reciprocal that only a few products read becomes their quotients: x / M in place of
//! μ = 1 / M and x μ. Forming μ costs one operation more than it saves when it is read by k ≤ 3
//! products (1 + k against k, a division counted as a multiplication): the centre of mass
//! p_O = μ Σ mₖ pₖ of eq24, whose three components the hand form divides by M.
//!
//! A quotient waits for its numerator and then for the division (13 cycles), where μ is formed
//! beside the numerator from the masses alone and the product takes 4: the quotients lengthen
//! the longest path of a kernel whose numerator is on it. They are kept to at most three, one
//! vector's components, which a vectorising compiler divides in one instruction.

use super::{SDag, SId, SOp};
use num_traits::One;

/// The most products of one reciprocal that become quotients.
const MAX_QUOTIENTS: usize = 3;

impl SDag {
    /// The program with every reciprocal `1 / d` that at most [`MAX_QUOTIENTS`] products read,
    /// and nothing else (no root), written as their quotients `x / d`: the same operations but
    /// one, and the same values but for rounding (x / d is rounded once, x (1 / d) twice).
    pub(crate) fn with_quotients(mut self, roots: &[SId]) -> SDag {
        let live = self.live(roots);
        let uses = self.uses(&live, roots);
        let mut readers: Vec<Vec<usize>> = vec![Vec::new(); self.ops.len()];
        for (i, op) in self.ops.iter().enumerate() {
            if live[i] {
                for x in op.operands() {
                    readers[x.0 as usize].push(i);
                }
            }
        }
        for r in 0..self.ops.len() {
            let SOp::Div(one, d) = self.ops[r] else {
                continue;
            };
            let is_one = matches!(&self.ops[one.0 as usize], SOp::Const(q) if q.is_one());
            let products = &readers[r];
            if !live[r]
                || !is_one
                || products.len() > MAX_QUOTIENTS
                || products.len() != uses[r] as usize
            {
                continue;
            }
            let numerators: Option<Vec<SId>> = products
                .iter()
                .map(|&p| match self.ops[p] {
                    SOp::Mul(a, b) if b.0 as usize == r && a.0 as usize != r => Some(a),
                    SOp::Mul(a, b) if a.0 as usize == r && b.0 as usize != r => Some(b),
                    _ => None,
                })
                .collect();
            let Some(numerators) = numerators else {
                continue;
            };
            for (&p, x) in products.iter().zip(numerators) {
                // The product's interned entry would now name the quotient.
                let product = self.ops[p].clone();
                self.memo.remove(&product);
                self.ops[p] = SOp::Div(x, d);
            }
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::super::{SDag, SId, SOp};
    use dtilde_symbolic::poly::Q;
    use dtilde_symbolic::symbols::ScalarId;

    /// A program of `readers` products of x_i by μ = 1 / (a + b), and `root_reads` says whether
    /// μ is an output too; its program with quotients and its operation count.
    fn products_of_a_reciprocal(readers: u32, root_reads: bool) -> (SDag, SDag, Vec<SId>) {
        let mut p = SDag::new(true, true);
        let [a, b] = [0, 1].map(|i| p.op(SOp::Scalar(ScalarId(i))));
        let sum = p.add(a, b);
        let one = p.op(SOp::Const(Q::from(1)));
        let mu = p.op(SOp::Div(one, sum));
        let mut roots: Vec<SId> = (0..readers)
            .map(|i| {
                let x = p.op(SOp::Scalar(ScalarId(2 + i)));
                if i % 2 == 0 {
                    p.mul(x, mu)
                } else {
                    p.mul(mu, x)
                }
            })
            .collect();
        if root_reads {
            roots.push(mu);
        }
        let q = p.clone().with_quotients(&roots);
        (p, q, roots)
    }

    #[test]
    fn a_reciprocal_read_by_three_products_becomes_three_quotients() {
        let (p, q, roots) = products_of_a_reciprocal(3, false);
        assert_eq!(p.count(&roots).mul, 4);
        assert_eq!(q.count(&roots).mul, 3, "{:?}", q.ops);
        let quotients = roots
            .iter()
            .filter(|r| matches!(q.ops[r.0 as usize], SOp::Div(..)))
            .count();
        assert_eq!(quotients, 3);
        for x in [[0.3, 1.7, 2.5, -4.0, 0.75], [-0.9, 4.4, 1.1, 3.0, -2.0]] {
            let (before, after) = (p.values_at(&roots, &x), q.values_at(&roots, &x));
            for (u, v) in before.iter().zip(&after) {
                assert!((u - v).abs() <= 4.0 * f64::EPSILON * u.abs(), "{u} {v}");
            }
            // Each is the quotient itself, rounded once.
            for (i, v) in after.iter().enumerate() {
                assert_eq!(*v, x[2 + i] / (x[0] + x[1]));
            }
        }
    }

    #[test]
    fn a_reciprocal_read_more_widely_stays() {
        // Four products: 1 + 4 operations against 4 quotients, whose divisions would cost more
        // time than the one they save.
        let (p, q, _) = products_of_a_reciprocal(4, false);
        assert_eq!(q.ops, p.ops);
        // A reciprocal that is an output itself.
        let (p, q, _) = products_of_a_reciprocal(2, true);
        assert_eq!(q.ops, p.ops);
    }
}
