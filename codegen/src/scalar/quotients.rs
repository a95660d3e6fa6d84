//! A reciprocal that only a few products read becomes their quotients: x / M in place of
//! μ = 1 / M and x μ. Forming μ costs one operation more than it saves when it is read by k ≤ 3
//! products (1 + k against k, a division counted as a multiplication): the centre of mass
//! p_O = μ Σ mₖ pₖ of eq24, whose three components the hand form divides by M.
//!
//! A quotient waits for its numerator and then for the division (13 cycles), where μ is formed
//! beside the numerator from the masses alone and the product takes 4: the quotients lengthen
//! the longest path of a kernel whose numerator is on it. They are kept to at most three, one
//! vector's components, which a vectorising compiler divides in one instruction, and to
//! products that no addition would fuse (a fused product's quotient is a division and an
//! addition, one instruction more). The pass runs before the sums are rebuilt by when their
//! operands are ready (`heights.rs`), whose model gives a division its latency.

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
            // A product that one addition alone reads is fused into it where the target has
            // FMA (`emit/fused.rs`); its quotient would be a division and an addition.
            let fused = products.iter().any(|&p| {
                uses[p] == 1
                    && readers[p].len() == 1
                    && matches!(self.ops[readers[p][0]], SOp::Add(..) | SOp::Sub(..))
            });
            if fused {
                continue;
            }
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
                // Each operand order (`op` keeps the order it is given).
                let x = p.op(SOp::Scalar(ScalarId(2 + i)));
                if i % 2 == 0 {
                    p.op(SOp::Mul(x, mu))
                } else {
                    p.op(SOp::Mul(mu, x))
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

    /// The reciprocal μ = 1 / (a + b) of `p`, with a and b scalar inputs 0 and 1.
    fn reciprocal(p: &mut SDag) -> SId {
        let [a, b] = [0, 1].map(|i| p.op(SOp::Scalar(ScalarId(i))));
        let sum = p.add(a, b);
        let one = p.op(SOp::Const(Q::from(1)));
        p.op(SOp::Div(one, sum))
    }

    #[test]
    fn a_square_of_a_reciprocal_or_a_product_an_addition_fuses_stays() {
        // μ μ: no numerator.
        let mut p = SDag::new(true, true);
        let mu = reciprocal(&mut p);
        let square = p.op(SOp::Mul(mu, mu));
        assert_eq!(p.clone().with_quotients(&[square]).ops, p.ops);
        // x μ + y: the product would be a fused multiply-add; x / (a + b) + y is a division
        // and an addition.
        let mut p = SDag::new(true, true);
        let mu = reciprocal(&mut p);
        let [x, y] = [2, 3].map(|i| p.op(SOp::Scalar(ScalarId(i))));
        let product = p.op(SOp::Mul(x, mu));
        let sum = p.add(product, y);
        assert_eq!(p.clone().with_quotients(&[sum]).ops, p.ops);
        // Read by the output too, the product is not fused: it becomes a quotient.
        let q = p.clone().with_quotients(&[sum, product]);
        assert!(matches!(q.ops[product.0 as usize], SOp::Div(..)));
    }

    #[test]
    fn a_product_of_two_reciprocals_takes_one_quotient() {
        // μ ν, with μ = 1 / (a + b) and ν = 1 / (c + d): μ, the first, is read once, by the
        // product, which becomes ν / (a + b); ν, read by that quotient now, stays.
        let mut p = SDag::new(true, true);
        let mu = reciprocal(&mut p);
        let [c, d] = [2, 3].map(|i| p.op(SOp::Scalar(ScalarId(i))));
        let sum = p.add(c, d);
        let one = p.op(SOp::Const(Q::from(1)));
        let nu = p.op(SOp::Div(one, sum));
        let product = p.op(SOp::Mul(mu, nu));
        let q = p.clone().with_quotients(&[product]);
        assert_eq!(p.count(&[product]).mul, 3);
        assert_eq!(q.count(&[product]).mul, 2, "{:?}", q.ops);
        for x in [[0.3, 1.7, 2.5, -4.0], [-0.9, 4.4, 1.1, 3.0]] {
            let (u, v) = (
                p.values_at(&[product], &x)[0],
                q.values_at(&[product], &x)[0],
            );
            assert!((u - v).abs() <= 4.0 * f64::EPSILON * u.abs(), "{u} {v}");
        }
    }
}
