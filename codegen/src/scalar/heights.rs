//! Sums reassociated by when their operands are ready.
//!
//! The lowering accumulates a sum from the right, so that sums sharing a suffix share their
//! additions (ω3 = w3 + ω2 reuses ω2), and balances only the outputs' sums. Inside a kernel that
//! leaves chains whose first operand waits for the last. One state at a time, the longest path
//! through a program is a bound on a call that an out-of-order core can only partly hide behind
//! the next call's work.
//!
//! A tree of additions and subtractions whose partial sums nothing else reads (not another
//! operation, not an output) can be added in any order with the same operations. This pass
//! rebuilds every such tree from its operands, the *leaves* (everything below it that is not
//! one of its partial sums: inputs, products, other trees' sums), by adding at each step the two
//! operands that are ready first: Huffman's construction on ready times ([`latency`]), which
//! gives each tree the earliest completion its leaves allow when every addition takes as long,
//! and so, tree by tree, a program whose longest path is no longer than before. A sum that
//! several operations read is the root of a tree of its own and a leaf of the trees that read
//! it: its value is computed once, as before, so nothing the lowering shares is lost.
//!
//! Each addition is written as soon as both its operands are, in the program's order, as the
//! chain's partial sums were. Written where the tree's root stood, a tree's additions kept all
//! its leaves live until then, and measured slower (`docs/performance-history.md`). A
//! product that one sum reads is written just before the addition that takes it, so that it is
//! not live before; whether it fuses into that addition is [`crate::emit::fused`]'s to decide.
//!
//! No operation is added: n leaves take n − 1 additions and subtractions either way, and a sign
//! is carried beside each value (two negative operands add into a negative partial sum, which a
//! later subtraction takes). A tree's first leaf is positive (`a + b` and `a − b` keep their
//! first operand's sign), so a positive operand always remains to take the last negative one,
//! unless constant leaves fold into a zero, which two operations fewer then pay for with one
//! negation. Interning may find a rebuilt sum already computed, so a program can lose
//! operations. Reassociating changes the rounding, not the value.

use super::{SDag, SId, SOp};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Cycles from an operation's operands to its result, the model the trees are built by: an
/// addition and a multiplication 3, a division 13, a sign flip 1, a sine or cosine 20. Inputs
/// are ready at 0. (This is a target without FMA, where nothing is fused: a fused multiply-add
/// is 4 cycles from every operand, which the model does not see.)
fn latency(op: &SOp) -> u32 {
    match op {
        SOp::Add(..) | SOp::Sub(..) | SOp::Mul(..) => 3,
        SOp::Div(..) => 13,
        SOp::Neg(_) => 1,
        SOp::Sin(_) | SOp::Cos(_) => 20,
        _ => 0,
    }
}

/// When `op` is ready, its operands' ready times in `ready`.
fn ready_at(op: &SOp, ready: &[u32]) -> u32 {
    op.operands()
        .map(|x| ready[x.0 as usize])
        .max()
        .unwrap_or(0)
        + latency(op)
}

impl SDag {
    /// The longest path of `roots`, in the cycles of [`latency`].
    #[cfg(test)]
    fn longest_path(&self, roots: &[SId]) -> u32 {
        let mut ready: Vec<u32> = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            ready.push(ready_at(op, &ready));
        }
        roots.iter().map(|r| ready[r.0 as usize]).max().unwrap_or(0)
    }

    /// The program of `roots` with each tree of additions whose partial sums nothing else reads
    /// added in the order its operands are ready (the module's doc), and the new roots. It has
    /// no more operations than this one.
    pub(crate) fn reassociated(&self, roots: &[SId]) -> (SDag, Vec<SId>) {
        let trees = Trees::of(self, roots);
        let plans = trees.plans();
        // `due[i]`: the additions written once operation i is, each (plan, node).
        let mut due: Vec<Vec<(usize, usize)>> = vec![Vec::new(); self.ops.len()];
        for (t, plan) in plans.iter().enumerate() {
            let mut after: Vec<usize> = Vec::with_capacity(plan.nodes.len());
            for (k, node) in plan.nodes.iter().enumerate() {
                let position = match *node {
                    Node::Leaf(x, _) => match trees.deferred_product(x) {
                        Some((a, b)) => a.0.max(b.0) as usize,
                        None => x.0 as usize,
                    },
                    Node::Sum(a, b) => {
                        let position = after[a].max(after[b]);
                        due[position].push((t, k));
                        position
                    }
                };
                after.push(position);
            }
        }
        let mut new = self.emptied();
        let mut map: Vec<SId> = vec![SId(0); self.ops.len()];
        let mut values: Vec<Vec<(SId, bool)>> = plans
            .iter()
            .map(|p| vec![(SId(0), false); p.nodes.len()])
            .collect();
        for (i, op) in self.ops.iter().enumerate() {
            if !trees.live[i] {
                continue;
            }
            if trees.written(i) {
                let new_of = |x: &SId| map[x.0 as usize];
                map[i] = match op {
                    SOp::Mul(a, b) => new.mul(new_of(a), new_of(b)),
                    SOp::Div(a, b) => new.push(SOp::Div(new_of(a), new_of(b))),
                    SOp::Neg(a) => new.push(SOp::Neg(new_of(a))),
                    SOp::Sin(a) => new.push(SOp::Sin(new_of(a))),
                    SOp::Cos(a) => new.push(SOp::Cos(new_of(a))),
                    SOp::Add(..) | SOp::Sub(..) => unreachable!("every sum is in a tree"),
                    leaf => new.push(leaf.clone()),
                };
            }
            for &(t, k) in &due[i] {
                let plan = &plans[t];
                let Node::Sum(a, b) = plan.nodes[k] else {
                    unreachable!("only sums are due")
                };
                let mut operand = |n: usize| match plan.nodes[n] {
                    Node::Leaf(x, neg) => {
                        let v = match trees.deferred_product(x) {
                            Some((p, q)) => new.mul(map[p.0 as usize], map[q.0 as usize]),
                            None => map[x.0 as usize],
                        };
                        (v, neg)
                    }
                    Node::Sum(..) => values[t][n],
                };
                let (x, y) = (operand(a), operand(b));
                let v = new.signed_sum(x, y);
                values[t][k] = v;
                if k + 1 == plan.nodes.len() {
                    // Negative only where constant leaves folded into a zero (the module's doc).
                    map[plan.root.0 as usize] = match v {
                        (x, true) => new.push(SOp::Neg(x)),
                        (x, false) => x,
                    };
                }
            }
        }
        let new_roots: Vec<SId> = roots.iter().map(|r| map[r.0 as usize]).collect();
        debug_assert!(new.count(&new_roots).total() <= self.count(roots).total());
        (new, new_roots)
    }
}

/// A tree of sums rebuilt: its leaves, then its additions, each of two earlier nodes, the
/// last the tree's value.
struct Plan {
    root: SId,
    nodes: Vec<Node>,
}

/// A node of a [`Plan`]: a leaf (an operation of the old program) with its sign, or the sum
/// of two earlier nodes (each with the sign it carries).
#[derive(Debug, Clone, Copy)]
enum Node {
    Leaf(SId, bool),
    Sum(usize, usize),
}

/// The trees of sums of a program: which operations are live, and who reads each.
struct Trees<'p> {
    p: &'p SDag,
    live: Vec<bool>,
    uses: Vec<u32>,
    read_by_sum: Vec<bool>,
}

impl<'p> Trees<'p> {
    fn of(p: &'p SDag, roots: &[SId]) -> Self {
        let live = p.live(roots);
        let uses = p.uses(&live, roots);
        let mut read_by_sum = vec![false; p.ops.len()];
        for (op, _) in p.ops.iter().zip(&live).filter(|(_, live)| **live) {
            if matches!(op, SOp::Add(..) | SOp::Sub(..)) {
                for x in op.operands() {
                    read_by_sum[x.0 as usize] = true;
                }
            }
        }
        Trees {
            p,
            live,
            uses,
            read_by_sum,
        }
    }

    fn is_sum(&self, i: usize) -> bool {
        matches!(self.p.ops[i], SOp::Add(..) | SOp::Sub(..))
    }

    /// Read once, by a sum, and not an output (an output is read by its root).
    fn once_by_a_sum(&self, i: usize) -> bool {
        self.uses[i] == 1 && self.read_by_sum[i]
    }

    /// A partial sum: a sum that only one sum reads, part of that sum's tree.
    fn partial(&self, i: usize) -> bool {
        self.is_sum(i) && self.once_by_a_sum(i)
    }

    /// The root of a tree: a sum that is not a partial one.
    fn root(&self, i: usize) -> bool {
        self.is_sum(i) && !self.once_by_a_sum(i)
    }

    /// The operands of a product that only one sum reads: a leaf of that sum's tree, written
    /// just before the addition that takes it.
    fn deferred_product(&self, x: SId) -> Option<(SId, SId)> {
        match self.p.ops[x.0 as usize] {
            SOp::Mul(a, b) if self.once_by_a_sum(x.0 as usize) => Some((a, b)),
            _ => None,
        }
    }

    /// Whether operation `i` is written where it stands: not a sum (written by its tree's plan)
    /// and not a deferred product.
    fn written(&self, i: usize) -> bool {
        !self.is_sum(i) && self.deferred_product(SId(i as u32)).is_none()
    }

    /// The leaves of the tree of sums at `root`, each with its sign, left to right.
    fn leaves(&self, root: SId, out: &mut Vec<(SId, bool)>) {
        // (operation, negated), the right operand pushed first so that the left comes out first.
        let mut stack = vec![(root, false)];
        while let Some((x, negated)) = stack.pop() {
            if x != root && !self.partial(x.0 as usize) {
                out.push((x, negated));
                continue;
            }
            let (a, b, minus) = match self.p.ops[x.0 as usize] {
                SOp::Add(a, b) => (a, b, false),
                SOp::Sub(a, b) => (a, b, true),
                _ => unreachable!("a tree's inner nodes are sums"),
            };
            stack.push((b, negated != minus));
            stack.push((a, negated));
        }
    }

    /// Each tree's plan, in program order: its leaves added two at a time, the two that are
    /// ready first each time (ties in the leaves' order), with the ready times of the program
    /// as the plans rebuild it (a deferred product ready as soon as its operands are, plus its
    /// own latency).
    fn plans(&self) -> Vec<Plan> {
        let mut ready = vec![0u32; self.p.ops.len()];
        let mut plans = Vec::new();
        let mut leaves = Vec::new();
        for (i, op) in self.p.ops.iter().enumerate() {
            if !self.live[i] || self.partial(i) {
                continue;
            }
            if !self.root(i) {
                ready[i] = ready_at(op, &ready);
                continue;
            }
            leaves.clear();
            self.leaves(SId(i as u32), &mut leaves);
            let mut nodes: Vec<Node> = leaves.iter().map(|&(x, neg)| Node::Leaf(x, neg)).collect();
            // (ready, node): the smallest first; node numbers make every key distinct.
            let mut heap: BinaryHeap<Reverse<(u32, usize)>> = leaves
                .iter()
                .enumerate()
                .map(|(k, &(x, _))| Reverse((ready[x.0 as usize], k)))
                .collect();
            ready[i] = loop {
                let Reverse((ta, a)) = heap.pop().expect("a tree has two leaves or more");
                let Some(Reverse((tb, b))) = heap.pop() else {
                    break ta;
                };
                nodes.push(Node::Sum(a, b));
                heap.push(Reverse((ta.max(tb) + 3, nodes.len() - 1)));
            };
            plans.push(Plan {
                root: SId(i as u32),
                nodes,
            });
        }
        plans
    }
}

#[cfg(test)]
mod tests {
    use super::super::{SDag, SId, SOp};
    use dtilde_symbolic::poly::Q;
    use dtilde_symbolic::symbols::ScalarId;

    fn inputs<const N: usize>(p: &mut SDag) -> [SId; N] {
        std::array::from_fn(|i| p.op(SOp::Scalar(ScalarId(i as u32))))
    }

    #[test]
    fn a_chain_behind_a_late_operand_is_added_first() {
        // ((a b) c) d is ready at 9; e + f + g + (a b c d) from the right: g + p at 12,
        // f + that at 15, e + that at 18. Reassociated: (e + f) + g at 6, then + p at 12.
        let mut p = SDag::new(true, true);
        let [a, b, c, d, e, f, g] = inputs::<7>(&mut p);
        let ab = p.mul(a, b);
        let abc = p.mul(ab, c);
        let q = p.mul(abc, d);
        let s1 = p.add(g, q);
        let s2 = p.add(f, s1);
        let s3 = p.add(e, s2);
        assert_eq!(p.longest_path(&[s3]), 18);
        let (r, roots) = p.reassociated(&[s3]);
        assert_eq!(r.longest_path(&roots), 12);
        assert_eq!(r.count(&roots), p.count(&[s3]));
        // e + f is written as soon as e and f are, before the products it does not wait for.
        let first = |f: fn(&SOp) -> bool| r.ops.iter().position(f).expect("an operation");
        assert!(first(|op| matches!(op, SOp::Add(..))) < first(|op| matches!(op, SOp::Mul(..))));
        let x = [0.5, -1.25, 2.0, 3.0, 0.75, -2.5, 1.5];
        assert_eq!(p.values_at(&[s3], &x), r.values_at(&roots, &x));
    }

    #[test]
    fn signs_become_subtractions_and_never_negations() {
        // a − (b + (c − (d + e))) = a − b − c + d + e: four subtractions and additions.
        let mut p = SDag::new(true, true);
        let [a, b, c, d, e] = inputs::<5>(&mut p);
        let de = p.add(d, e);
        let cde = p.sub(c, de);
        let bcde = p.add(b, cde);
        let s = p.sub(a, bcde);
        let (r, roots) = p.reassociated(&[s]);
        let count = r.count(&roots);
        assert_eq!((count.add, count.neg), (4, 0));
        assert_eq!(r.longest_path(&roots), 9);
        for x in [[0.5, -1.25, 2.0, 3.0, 0.75], [1.0, 2.0, 4.0, 8.0, 16.0]] {
            assert_eq!(p.values_at(&[s], &x), r.values_at(&roots, &x));
        }
    }

    #[test]
    fn a_shared_partial_sum_stays_shared() {
        // s = a + (b + c) and t = d + (b + c): b + c is read twice, so it is a leaf of both and
        // computed once; three additions before and after.
        let mut p = SDag::new(true, true);
        let [a, b, c, d] = inputs::<4>(&mut p);
        let bc = p.add(b, c);
        let s = p.add(a, bc);
        let t = p.add(d, bc);
        let (r, roots) = p.reassociated(&[s, t]);
        assert_eq!(r.count(&roots).add, 3);
        let x = [1.5, -0.5, 0.25, 2.0];
        assert_eq!(p.values_at(&[s, t], &x), r.values_at(&roots, &x));
    }

    #[test]
    fn an_output_read_by_another_sum_is_kept() {
        // u = a + b is an output and an operand of v = u + c: u stays, v reads it.
        let mut p = SDag::new(true, true);
        let [a, b, c] = inputs::<3>(&mut p);
        let u = p.add(a, b);
        let v = p.add(u, c);
        let (r, roots) = p.reassociated(&[u, v]);
        assert_eq!(r.count(&roots).add, 2);
        let x = [1.0, 2.0, 3.0];
        assert_eq!(r.values_at(&roots, &x), vec![3.0, 6.0]);
    }

    #[test]
    fn two_negative_leaves_add_into_a_negative_partial_sum() {
        // (a b c) − x − y: x and y are ready first, x + y is negative, and a b c − (x + y)
        // takes it: two subtractions and additions, no negation.
        let mut p = SDag::new(true, true);
        let [a, b, c, x, y] = inputs::<5>(&mut p);
        let ab = p.mul(a, b);
        let abc = p.mul(ab, c);
        let s1 = p.sub(abc, x);
        let s = p.sub(s1, y);
        let (r, roots) = p.reassociated(&[s]);
        let count = r.count(&roots);
        assert_eq!((count.add, count.neg), (2, 0));
        assert!(r.ops.contains(&SOp::Add(x.min(y), x.max(y))), "{:?}", r.ops);
        assert_eq!(r.longest_path(&roots), 9);
        let v = [0.5, -1.25, 2.0, 3.0, 0.75];
        assert_eq!(p.values_at(&[s], &v), r.values_at(&roots, &v));
    }

    #[test]
    fn constant_leaves_that_cancel_leave_a_negation_in_place_of_two_operations() {
        // (1 − a b) − 1: the constants are ready first and fold into 0, so the tree is −(a b).
        let mut p = SDag::new(true, true);
        let [a, b] = inputs::<2>(&mut p);
        let one = p.op(SOp::Const(Q::from(1)));
        let ab = p.mul(a, b);
        let s1 = p.sub(one, ab);
        let s = p.sub(s1, one);
        let (r, roots) = p.reassociated(&[s]);
        let count = r.count(&roots);
        assert_eq!((count.mul, count.add, count.neg), (1, 0, 1));
        assert_eq!(r.values_at(&roots, &[1.5, -2.0]), vec![3.0]);
    }

    #[test]
    fn random_programs_keep_their_values_and_shorten_their_longest_paths() {
        // Programs of sums and products of small integers over six inputs (exact in f64),
        // several outputs, some read again by later operations and one listed twice.
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = |n: usize| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % n as u64) as usize
        };
        for _ in 0..200 {
            let mut p = SDag::new(true, true);
            let mut values: Vec<SId> = inputs::<6>(&mut p).to_vec();
            for _ in 0..24 {
                let x = values[next(values.len())];
                let v = match next(5) {
                    // A product takes an input, so that the values stay small.
                    0 => {
                        let input = values[next(6)];
                        p.mul(x, input)
                    }
                    1 | 2 => p.add(x, values[next(values.len())]),
                    _ => p.sub(x, values[next(values.len())]),
                };
                values.push(v);
            }
            let n = values.len();
            let roots = [values[n - 1], values[n - 5], values[n - 9], values[n - 1]];
            let (r, new_roots) = p.reassociated(&roots);
            let (before, after) = (p.count(&roots), r.count(&new_roots));
            assert!(after.total() <= before.total() && after.neg <= before.neg);
            assert!(r.longest_path(&new_roots) <= p.longest_path(&roots));
            for x in [
                [1.0, -2.0, 3.0, 2.0, -1.0, 1.0],
                [2.0, 1.0, -1.0, -2.0, 3.0, 1.0],
            ] {
                assert_eq!(p.values_at(&roots, &x), r.values_at(&new_roots, &x));
            }
        }
    }
}
