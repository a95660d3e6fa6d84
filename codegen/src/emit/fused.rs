//! Fused multiply-adds: a product that one addition or subtraction reads, and nothing else, is
//! written into it as `mul_add(a, b, c)` = a b + c, one instruction where the target has FMA.
//!
//! The kernels are generic, so the choice is the target's: the helper each kernel body declares
//! ([`helper`]) calls `SimdComplexField::simd_mul_add` where `target_feature = "fma"` is enabled
//! (f64 and f32 as one `vfmadd`, simba's wide lanes as the packed one, dual numbers as their
//! own product and sum) and writes `a * b + c` elsewhere, which is the unfused program exactly:
//! without FMA nothing changes, and a software fused multiply-add (what `f64::mul_add` is
//! without the instruction) is never called. A subtraction fuses with a negated operand,
//! `c − a b` as `mul_add(−a, b, c)` and `a b − c` as `mul_add(a, b, −c)`, which the compiler
//! selects as `vfnmadd` and `vfmsub`. Operation counts are unchanged (a fused product is a
//! multiplication and an addition); [`Fusion::fused`] says how many were fused.

use crate::scalar::{SDag, SId, SOp};
use proc_macro2::TokenStream;
use quote::quote;

/// Which products are fused, and into which additions.
pub(crate) struct Fusion {
    /// For each operation, the product an addition or subtraction takes in fused.
    into: Vec<Option<SId>>,
    /// For each operation, whether it is a product fused into its reader (not written itself).
    pub(crate) absorbed: Vec<bool>,
    /// How many products are fused.
    pub(crate) fused: usize,
}

impl Fusion {
    /// The fusion of the live operations of `p` that `roots` need: in program order, each
    /// addition or subtraction takes one of its operands in if that is a product read only
    /// there (not by another operation, not as an output), its second operand first.
    pub(crate) fn plan(p: &SDag, live: &[bool], roots: &[SId]) -> Fusion {
        let n = p.ops.len();
        let uses = p.uses(live, roots);
        let mut into = vec![None; n];
        let mut absorbed = vec![false; n];
        let mut fused = 0;
        for (i, op) in p.ops.iter().enumerate() {
            let (SOp::Add(a, b) | SOp::Sub(a, b)) = op else {
                continue;
            };
            if !live[i] {
                continue;
            }
            // Read once, so by this addition alone: no product is fused twice.
            let fusable =
                |x: &SId| matches!(p.ops[x.0 as usize], SOp::Mul(..)) && uses[x.0 as usize] == 1;
            let Some(m) = [*b, *a].into_iter().find(fusable) else {
                continue;
            };
            into[i] = Some(m);
            absorbed[m.0 as usize] = true;
            fused += 1;
        }
        Fusion {
            into,
            absorbed,
            fused,
        }
    }

    /// The expression of operation `i` with its product fused, its operands written by `o`;
    /// `None` if it fuses none.
    pub(crate) fn expression(
        &self,
        p: &SDag,
        i: usize,
        o: impl Fn(&SId) -> TokenStream,
    ) -> Option<TokenStream> {
        let m = self.into[i]?;
        let SOp::Mul(x, y) = &p.ops[m.0 as usize] else {
            return None;
        };
        let (x, y) = (o(x), o(y));
        Some(match &p.ops[i] {
            SOp::Add(a, b) => {
                let c = o(if *b == m { a } else { b });
                quote!(mul_add(#x, #y, #c))
            }
            // c − x y
            SOp::Sub(a, b) if *b == m => {
                let c = o(a);
                quote!(mul_add(-#x, #y, #c))
            }
            // x y − c
            SOp::Sub(_, b) => {
                let c = o(b);
                quote!(mul_add(#x, #y, -#c))
            }
            _ => return None,
        })
    }
}

/// What a structured program is chosen by: its operations, then, between programs with as many,
/// its instructions with each fused product and its addition one (as a target with FMA runs
/// them), so that of two programs with the same count the one with more multiply-adds is kept.
pub(crate) fn cost(p: &SDag, roots: &[SId]) -> (usize, usize) {
    let c = p.count(roots);
    let total = c.mul + c.add + c.neg + c.trig;
    let fused = Fusion::plan(p, &p.live(roots), roots).fused;
    (total, total - fused)
}

/// The helper a kernel body declares when it fuses: `a b + c`, fused where the target has FMA.
pub(crate) fn helper() -> TokenStream {
    quote! {
        #[inline(always)]
        fn mul_add<T: ::nalgebra::SimdRealField + Copy>(a: T, b: T, c: T) -> T {
            if cfg!(target_feature = "fma") {
                ::nalgebra::SimdComplexField::simd_mul_add(a, b, c)
            } else {
                a * b + c
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dtilde_symbolic::symbols::ScalarId;

    /// a, b, c, d as scalar inputs of a fresh program.
    fn inputs(p: &mut SDag) -> [SId; 4] {
        [0, 1, 2, 3].map(|i| p.op(SOp::Scalar(ScalarId(i))))
    }

    fn written(p: &SDag, f: &Fusion, i: SId) -> String {
        let o = |id: &SId| {
            let name = format!("x{}", id.0);
            let t = proc_macro2::Ident::new(&name, proc_macro2::Span::call_site());
            quote!(#t)
        };
        f.expression(p, i.0 as usize, o)
            .map(|t| t.to_string())
            .unwrap_or_default()
    }

    #[test]
    fn a_product_read_once_by_an_addition_is_fused_into_it() {
        let mut p = SDag::new(true, false);
        let [a, b, c, _] = inputs(&mut p);
        let m = p.mul(a, b);
        let s = p.add(c, m);
        let live = p.live(&[s]);
        let f = Fusion::plan(&p, &live, &[s]);
        assert_eq!(f.fused, 1);
        assert!(f.absorbed[m.0 as usize]);
        assert_eq!(written(&p, &f, s), "mul_add (x0 , x1 , x2)");
    }

    #[test]
    fn a_subtraction_fuses_with_the_negated_operand() {
        // c − a b = mul_add(−a, b, c); a b − c = mul_add(a, b, −c).
        let mut p = SDag::new(true, false);
        let [a, b, c, d] = inputs(&mut p);
        let m = p.mul(a, b);
        let left = p.sub(c, m);
        let n = p.mul(c, d);
        let right = p.sub(n, a);
        let roots = [left, right];
        let f = Fusion::plan(&p, &p.live(&roots), &roots);
        assert_eq!(f.fused, 2);
        assert_eq!(written(&p, &f, left), "mul_add (- x0 , x1 , x2)");
        assert_eq!(written(&p, &f, right), "mul_add (x2 , x3 , - x0)");
    }

    #[test]
    fn a_product_read_twice_or_an_output_is_not_fused() {
        let mut p = SDag::new(true, false);
        let [a, b, c, d] = inputs(&mut p);
        let m = p.mul(a, b);
        let s = p.add(m, c);
        let t = p.add(m, d);
        let n = p.mul(c, d);
        let u = p.add(n, a);
        // m is read by two additions, n is an output as well as read by u.
        let roots = [s, t, u, n];
        let f = Fusion::plan(&p, &p.live(&roots), &roots);
        assert_eq!(f.fused, 0);
        assert!(f.absorbed.iter().all(|x| !x));
        assert_eq!(written(&p, &f, s), "");
    }

    #[test]
    fn each_product_is_fused_once_and_one_per_addition() {
        // (a b + c d): one product is fused, the other stays a `let` the fused one reads.
        let mut p = SDag::new(true, false);
        let [a, b, c, d] = inputs(&mut p);
        let m = p.mul(a, b);
        let n = p.mul(c, d);
        let s = p.add(m, n);
        let f = Fusion::plan(&p, &p.live(&[s]), &[s]);
        assert_eq!(f.fused, 1);
        assert_eq!(
            (f.absorbed[m.0 as usize], f.absorbed[n.0 as usize]),
            (false, true)
        );
        assert_eq!(written(&p, &f, s), format!("mul_add (x2 , x3 , x{})", m.0));
    }
}
