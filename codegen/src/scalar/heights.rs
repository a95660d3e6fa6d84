//! Sums reassociated by when their operands are ready.
//!
//! The lowering accumulates a sum from the right, so that sums sharing a suffix share their
//! additions (ω3 = w3 + ω2 reuses ω2), and balances only the outputs' sums. Inside a kernel that
//! leaves chains whose first operand waits for the last: eq21 general's longest path was 44
//! cycles (with the latencies below, and FMA) where the hand-written recursion's is 33, although
//! it has fewer operations. One state at a time, the longest path is a bound on a call that an
//! out-of-order core can only partly hide behind the next call's work.
//!
//! A tree of additions and subtractions whose partial sums nothing else reads (not another
//! operation, not an output) can be added in any order with the same operations. This pass
//! rebuilds each such tree from its operands, the *leaves* (everything below it that is not
//! such a partial sum: inputs, products, shared sums), by adding at each step the two operands
//! that are ready first: Huffman's construction on ready times, which gives each tree the
//! earliest completion its leaves allow when every addition takes as long. A shared sum stays
//! as it is, a leaf of the trees that read it, so nothing the lowering shares is lost.
//!
//! Each addition is written as soon as both its operands are, in the program's order, as the
//! chain's partial sums were; a product that one sum reads is written just before the addition
//! that takes it, where it fuses into a multiply-add. Written where the tree's root stood, a
//! tree's additions kept all its leaves live until then, and measured slower (the README's
//! Performance section).
//!
//! The operations are the same: n leaves take n − 1 additions and subtractions either way, and a
//! sign never costs a negation. A leaf's sign is + or −; two negative operands add into a
//! negative partial sum, which a later subtraction takes, and the first leaf of every tree is
//! positive (`a + b` and `a − b` both keep their first operand's sign), so a positive operand
//! always remains to take the last one. Reassociating changes the rounding, not the value.

use super::{SDag, SId, SOp};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Cycles from an operation's operands to its result: an addition and a multiplication 3, a
/// division 13, as on current x86 cores (a fused multiply-add, where the target has one, is 4
/// from its three operands); a sign flip 1; a sine or cosine, a call, about 20. Inputs are
/// ready at 0.
fn latency(op: &SOp) -> u32 {
    match op {
        SOp::Add(..) | SOp::Sub(..) | SOp::Mul(..) => 3,
        SOp::Div(..) => 13,
        SOp::Neg(_) => 1,
        SOp::Sin(_) | SOp::Cos(_) => 20,
        _ => 0,
    }
}

/// An operation's operands.
fn operands(op: &SOp) -> impl Iterator<Item = SId> {
    let (a, b) = match *op {
        SOp::Add(a, b) | SOp::Sub(a, b) | SOp::Mul(a, b) | SOp::Div(a, b) => (Some(a), Some(b)),
        SOp::Neg(a) | SOp::Sin(a) | SOp::Cos(a) => (Some(a), None),
        _ => (None, None),
    };
    a.into_iter().chain(b)
}

/// When `op` is ready, its operands' ready times in `ready`.
fn ready_at(op: &SOp, ready: &[u32]) -> u32 {
    operands(op).map(|x| ready[x.0 as usize]).max().unwrap_or(0) + latency(op)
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
    /// no more operations than this one (interning may find a rebuilt sum already computed).
    pub(crate) fn reassociated(&self, roots: &[SId]) -> (SDag, Vec<SId>) {
        let live = self.live(roots);
        let trees = Trees::of(self, &live, roots);
        let plans = trees.plans(&live);
        // Each addition of a plan is written as soon as both its operands are, in the program's
        // order: where the lowering wrote a chain, its partial sums were written among their
        // operands, and writing a tree only where its root stood would keep all its leaves live
        // until then. `due[i]`: the additions written once operation i is.
        let mut due: Vec<Vec<(usize, usize)>> = vec![Vec::new(); self.ops.len()];
        for (t, plan) in plans.iter().enumerate() {
            let mut after: Vec<usize> = Vec::with_capacity(plan.nodes.len());
            for (k, node) in plan.nodes.iter().enumerate() {
                let at = match *node {
                    Node::Leaf(x, _) => match self.ops[x.0 as usize] {
                        SOp::Mul(a, b) if trees.deferred(x.0 as usize) => a.0.max(b.0) as usize,
                        _ => x.0 as usize,
                    },
                    Node::Sum(a, b) => {
                        let at = after[a].max(after[b]);
                        due[at].push((t, k));
                        at
                    }
                };
                after.push(at);
            }
        }
        let mut new = SDag::new(self.intern, self.fold).with_recips(self.recips.clone());
        let mut map: Vec<SId> = vec![SId(0); self.ops.len()];
        let mut values: Vec<Vec<(SId, bool)>> = plans
            .iter()
            .map(|p| vec![(SId(0), false); p.nodes.len()])
            .collect();
        for (i, op) in self.ops.iter().enumerate() {
            if !live[i] {
                continue;
            }
            let at = |x: &SId| map[x.0 as usize];
            let written = !(trees.partial(i) || trees.deferred(i) || trees.root(i));
            if written {
                map[i] = match op {
                    SOp::Mul(a, b) => new.mul(at(a), at(b)),
                    SOp::Div(a, b) => new.push(SOp::Div(at(a), at(b))),
                    SOp::Neg(a) => new.push(SOp::Neg(at(a))),
                    SOp::Sin(a) => new.push(SOp::Sin(at(a))),
                    SOp::Cos(a) => new.push(SOp::Cos(at(a))),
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
                        let v = match self.ops[x.0 as usize] {
                            SOp::Mul(p, q) if trees.deferred(x.0 as usize) => {
                                new.mul(map[p.0 as usize], map[q.0 as usize])
                            }
                            _ => map[x.0 as usize],
                        };
                        (v, neg)
                    }
                    Node::Sum(..) => values[t][n],
                };
                let (x, y) = (operand(a), operand(b));
                let v = new.signed_sum(x, y);
                values[t][k] = v;
                if k + 1 == plan.nodes.len() {
                    debug_assert!(
                        !v.1,
                        "the first leaf is positive, and so is every sum it is in"
                    );
                    map[plan.root.0 as usize] = if v.1 { new.push(SOp::Neg(v.0)) } else { v.0 };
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
/// of two earlier nodes, with the signs they carry.
#[derive(Debug, Clone, Copy)]
enum Node {
    Leaf(SId, bool),
    Sum(usize, usize),
}

/// A sum's operands, and whether it subtracts the second.
fn sum_operands(op: &SOp) -> (SId, SId, bool) {
    match *op {
        SOp::Add(a, b) => (a, b, false),
        SOp::Sub(a, b) => (a, b, true),
        _ => unreachable!("only sums have leaves"),
    }
}

/// The trees of sums of a program: who reads each operation.
struct Trees<'p> {
    p: &'p SDag,
    uses: Vec<u32>,
    read_by_sum: Vec<bool>,
}

impl<'p> Trees<'p> {
    fn of(p: &'p SDag, live: &[bool], roots: &[SId]) -> Self {
        let mut uses = vec![0u32; p.ops.len()];
        let mut read_by_sum = vec![false; p.ops.len()];
        for r in roots {
            uses[r.0 as usize] += 1;
        }
        for (op, _) in p.ops.iter().zip(live).filter(|(_, live)| **live) {
            let sum = matches!(op, SOp::Add(..) | SOp::Sub(..));
            for x in operands(op) {
                uses[x.0 as usize] += 1;
                read_by_sum[x.0 as usize] |= sum;
            }
        }
        Trees {
            p,
            uses,
            read_by_sum,
        }
    }

    /// Read once, by a sum, and not an output (an output is read by its root).
    fn once_by_a_sum(&self, i: usize) -> bool {
        self.uses[i] == 1 && self.read_by_sum[i]
    }

    fn is_sum(&self, i: usize) -> bool {
        matches!(self.p.ops[i], SOp::Add(..) | SOp::Sub(..))
    }

    /// A partial sum: a sum that only one sum reads, part of that sum's tree.
    fn partial(&self, i: usize) -> bool {
        self.is_sum(i) && self.once_by_a_sum(i)
    }

    /// The root of a tree: a sum that is not a partial one.
    fn root(&self, i: usize) -> bool {
        self.is_sum(i) && !self.once_by_a_sum(i)
    }

    /// A product that only one sum reads: a leaf of that sum's tree, computed just before the
    /// addition that takes it (where it fuses into a multiply-add).
    fn deferred(&self, i: usize) -> bool {
        matches!(self.p.ops[i], SOp::Mul(..)) && self.once_by_a_sum(i)
    }

    /// The leaves of the tree of sums at `id`, each with its sign (`negated` flips them all),
    /// left to right.
    fn leaves(&self, id: SId, negated: bool, out: &mut Vec<(bool, SId)>) {
        let (a, b, minus) = sum_operands(&self.p.ops[id.0 as usize]);
        for (x, neg) in [(a, negated), (b, negated != minus)] {
            if self.partial(x.0 as usize) {
                self.leaves(x, neg, out);
            } else {
                out.push((neg, x));
            }
        }
    }

    /// Each tree's plan, in program order: its leaves added two at a time, the two that are
    /// ready first each time (ties in the leaves' order), with the ready times of the program
    /// as the plans rebuild it (a deferred product ready as soon as its operands are).
    fn plans(&self, live: &[bool]) -> Vec<Plan> {
        let mut ready = vec![0u32; self.p.ops.len()];
        let mut plans = Vec::new();
        let mut leaves = Vec::new();
        for (i, op) in self.p.ops.iter().enumerate() {
            if !live[i] || self.partial(i) {
                continue;
            }
            if !self.root(i) {
                ready[i] = ready_at(op, &ready);
                continue;
            }
            leaves.clear();
            self.leaves(SId(i as u32), false, &mut leaves);
            let mut nodes: Vec<Node> = leaves.iter().map(|&(neg, x)| Node::Leaf(x, neg)).collect();
            // (ready, node, negated): the smallest first.
            let mut heap: BinaryHeap<Reverse<(u32, usize, bool)>> = leaves
                .iter()
                .enumerate()
                .map(|(k, &(neg, x))| Reverse((ready[x.0 as usize], k, neg)))
                .collect();
            let done = loop {
                let Reverse((ta, a, na)) = heap.pop().expect("a tree has two leaves or more");
                let Some(Reverse((tb, b, nb))) = heap.pop() else {
                    break ta;
                };
                nodes.push(Node::Sum(a, b));
                heap.push(Reverse((ta.max(tb) + 3, nodes.len() - 1, na && nb)));
            };
            ready[i] = done;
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
    use dtilde_symbolic::symbols::ScalarId;

    fn inputs<const N: usize>(p: &mut SDag) -> [SId; N] {
        std::array::from_fn(|i| p.op(SOp::Scalar(ScalarId(i as u32))))
    }

    /// The values of `roots` with scalar input i equal to `x[i]`.
    fn eval(p: &SDag, roots: &[SId], x: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = Vec::with_capacity(p.ops.len());
        for op in &p.ops {
            let at = |s: &SId| v[s.0 as usize];
            v.push(match op {
                SOp::Scalar(s) => x[s.0 as usize],
                SOp::Add(a, b) => at(a) + at(b),
                SOp::Sub(a, b) => at(a) - at(b),
                SOp::Mul(a, b) => at(a) * at(b),
                SOp::Neg(a) => -at(a),
                other => unreachable!("not in these programs: {other:?}"),
            });
        }
        roots.iter().map(|r| v[r.0 as usize]).collect()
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
        assert_eq!(eval(&p, &[s3], &x), eval(&r, &roots, &x));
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
            assert_eq!(eval(&p, &[s], &x), eval(&r, &roots, &x));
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
        assert_eq!(eval(&p, &[s, t], &x), eval(&r, &roots, &x));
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
        assert_eq!(eval(&r, &roots, &x), vec![3.0, 6.0]);
    }
}
