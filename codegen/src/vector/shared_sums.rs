//! Sums that share items, each shared part added once.
//!
//! A structured lowering writes each body's acceleration as a sum from the platform's centre:
//! a_C + α₀ × p_CO1 + α₁ × p_O1G1 for link 1, a_C + α₀ × p_CO1 + α₁ × p_O1O2 + α₂ × p_O2G2 for
//! link 2, and so on, where a hand recursion adds a_O1 = a_C + α₀ × p_CO1 once and goes on from
//! it. [`VDag::shared_sums`] finds such parts across the whole DAG:
//!
//! - every sum that a node other than a sum reads (or that is a root) is written out in the nodes
//!   that are not sums, its coefficients multiplied through;
//! - then, as long as a pair of items occurs in two of those sums or more with the same ratio of
//!   coefficients (a + r b), the pair is made one sum and put in their place, the pair that occurs
//!   most often first, ties broken by the nodes' order. A pair in k sums saves k − 1 vector
//!   additions; a pair may pair again, so a_C + α₀ × p_CO1 and then (a_C + α₀ × p_CO1) +
//!   α₁ × p_O1O2 become the recursion's a_O1 and a_O2. This is the greedy pairing that Paar gave
//!   for sums of many terms (common subexpressions of additions).
//!
//! Each step is exact (a sum regrouped), which the tests show by expanding the DAG back. The
//! greedy choice is not always the smallest program, so the kernels keep it only where its
//! program is smaller ([`VDag::rewritings`]).

use super::{VDag, VId, VNode};
use dtilde_symbolic::poly::Q;
use num_traits::{CheckedAdd, CheckedDiv, CheckedMul, One, Zero};
use rustc_hash::FxHashMap;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet};

/// How many items the written-out sums may hold together, and how many pairs of items one round
/// of the pairing may count; past either, [`VDag::shared_sums`] leaves the DAG as it is.
const PAIRING_ITEMS: usize = 4096;
const PAIRING_PAIRS: usize = 200_000;

/// An item of a written-out sum: a node of the old DAG (below its length) or a pair made by the
/// pairing (its index past that length).
type Item = u32;

/// A sum written out: each item once, sorted, with its coefficient.
type Form = Vec<(Item, Q)>;

impl VDag {
    /// The DAG of `roots` with the parts its sums share added once, and the new roots; `None`
    /// where no two sums share a pair of items, or past [`PAIRING_ITEMS`] or [`PAIRING_PAIRS`].
    pub fn shared_sums(&self, roots: &[VId]) -> Option<(VDag, Vec<VId>)> {
        let n = self.nodes.len();
        let reached = self.reached(roots);
        // The sums read as values: by a node that is not a sum, or as a root.
        let mut read = vec![false; n];
        for r in roots {
            read[r.0 as usize] = true;
        }
        for (i, node) in self.nodes.iter().enumerate() {
            if reached[i] && !matches!(node, VNode::Lin(_)) {
                for y in node.operands() {
                    read[y.0 as usize] = true;
                }
            }
        }
        let mut written: Vec<Option<Form>> = vec![None; n];
        let mut sums: Vec<(usize, Form)> = Vec::new();
        let mut total = 0usize;
        for i in 0..n {
            let VNode::Lin(items) = &self.nodes[i] else {
                continue;
            };
            if !reached[i] {
                continue;
            }
            let form = self.written_out(items, &written)?;
            if read[i] {
                total += form.len();
                if total > PAIRING_ITEMS {
                    return None;
                }
                sums.push((i, form.clone()));
            }
            written[i] = Some(form);
        }
        let pairs = pair(&mut sums, n as Item)?;
        if pairs.is_empty() {
            return None;
        }
        // The new DAG, children before parents: each sum read as a value from its final form.
        let mut b = Builder {
            new: VDag::new(true),
            map: vec![None; n],
            pairs: &pairs,
            made: vec![None; pairs.len()],
            base: n as Item,
        };
        let mut forms: FxHashMap<usize, Form> = sums.into_iter().collect();
        for (i, node) in self.nodes.iter().enumerate() {
            if !reached[i] {
                continue;
            }
            let v = match node {
                VNode::Lin(_) => match forms.remove(&i) {
                    Some(form) => b.sum(&form),
                    None => continue,
                },
                node => {
                    let node = node.map_operands(|y| b.map[y.0 as usize].expect("read before"));
                    b.new.add(node)
                }
            };
            b.map[i] = Some(v);
        }
        let roots = roots
            .iter()
            .map(|r| b.map[r.0 as usize].expect("a root is built"))
            .collect();
        Some((b.new, roots))
    }

    /// Which nodes `roots` reach.
    pub(super) fn reached(&self, roots: &[VId]) -> Vec<bool> {
        self.uses(roots).into_iter().map(|n| n > 0).collect()
    }

    /// `Σ q v` with each item that is a sum replaced by its written-out form; `None` on an
    /// overflow or past [`PAIRING_ITEMS`].
    fn written_out(&self, items: &[(Q, VId)], written: &[Option<Form>]) -> Option<Form> {
        let mut out: BTreeMap<Item, Q> = BTreeMap::new();
        let mut put = |x: Item, q: Q| -> Option<()> {
            let c = out.entry(x).or_insert_with(Q::zero);
            *c = c.checked_add(&q)?;
            Some(())
        };
        for (q, v) in items {
            match &written[v.0 as usize] {
                Some(form) => {
                    for (x, p) in form {
                        put(*x, q.checked_mul(p)?)?;
                    }
                }
                None => put(v.0, *q)?,
            }
        }
        let form: Form = out.into_iter().filter(|(_, q)| !q.is_zero()).collect();
        (form.len() <= PAIRING_ITEMS).then_some(form)
    }
}

/// A pair of items `a + r b`, as the pairing made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Pair {
    a: Item,
    b: Item,
    r: Q,
}

/// How often each pair occurs, kept sorted by that count too.
#[derive(Default)]
struct Counts {
    of: FxHashMap<Pair, u32>,
    /// `(count, pair)`, the pairs in two sums or more; the last is the next one to make, of
    /// equal counts the first by its items.
    ranked: BTreeSet<(u32, Reverse<Pair>)>,
}

impl Counts {
    fn bump(&mut self, p: Pair, up: bool) {
        let k = self.of.entry(p).or_insert(0);
        if *k >= 2 {
            self.ranked.remove(&(*k, Reverse(p)));
        }
        if up {
            *k += 1;
        } else {
            *k -= 1;
        }
        if *k >= 2 {
            self.ranked.insert((*k, Reverse(p)));
        }
        if *k == 0 {
            self.of.remove(&p);
        }
    }
}

/// The pair of items `(a, qa)` and `(b, qb)`, `a` before `b`; `None` on an overflow.
fn key((a, qa): (Item, Q), (b, qb): (Item, Q)) -> Option<Pair> {
    Some(Pair {
        a,
        b,
        r: qb.checked_div(&qa)?,
    })
}

/// Pairs the items of `sums` (numbered from `base` on) while a pair occurs in two sums or more,
/// most often first; returns the pairs in the order they were made. `None` past
/// [`PAIRING_PAIRS`] or on an overflow.
fn pair(sums: &mut [(usize, Form)], base: Item) -> Option<Vec<Pair>> {
    let mut counts = Counts::default();
    let mut counted = 0usize;
    for (_, form) in sums.iter() {
        counted += form.len() * form.len().saturating_sub(1) / 2;
        if counted > PAIRING_PAIRS {
            return None;
        }
        for (i, &x) in form.iter().enumerate() {
            for &y in &form[i + 1..] {
                counts.bump(key(x, y)?, true);
            }
        }
    }
    let mut pairs: Vec<Pair> = Vec::new();
    while let Some(&(_, Reverse(best))) = counts.ranked.last() {
        let made = base + pairs.len() as Item;
        pairs.push(best);
        for (_, form) in sums.iter_mut() {
            let ia = form.iter().position(|(x, _)| *x == best.a);
            let ib = form.iter().position(|(x, _)| *x == best.b);
            let (Some(ia), Some(ib)) = (ia, ib) else {
                continue;
            };
            let (a, b) = (form[ia], form[ib]);
            if key(a, b)? != best {
                continue;
            }
            counts.bump(best, false);
            form.retain(|(x, _)| *x != best.a && *x != best.b);
            // Made last, so it sorts last.
            let p = (made, a.1);
            for &x in form.iter() {
                let (xa, xb) = if x.0 < a.0 { (x, a) } else { (a, x) };
                counts.bump(key(xa, xb)?, false);
                let (xa, xb) = if x.0 < b.0 { (x, b) } else { (b, x) };
                counts.bump(key(xa, xb)?, false);
                counts.bump(key(x, p)?, true);
            }
            form.push(p);
        }
        // Every sum that held the pair gave it up, so the loop ends: each round removes an
        // item from two sums or more.
        if counts.of.contains_key(&best) {
            return None;
        }
    }
    Some(pairs)
}

/// Builds the new DAG's sums from written-out forms.
struct Builder<'p> {
    new: VDag,
    /// Each old node's new node, once made.
    map: Vec<Option<VId>>,
    pairs: &'p [Pair],
    /// Each pair's new node, once made.
    made: Vec<Option<VId>>,
    base: Item,
}

impl Builder<'_> {
    /// The new node of an item.
    fn item(&mut self, x: Item) -> VId {
        if x < self.base {
            return self.map[x as usize].expect("an item is built before the sums that read it");
        }
        let k = (x - self.base) as usize;
        if let Some(v) = self.made[k] {
            return v;
        }
        let p = self.pairs[k];
        let v = self.sum(&[(p.a, Q::one()), (p.b, p.r)]);
        self.made[k] = Some(v);
        v
    }

    /// The new node of a written-out sum, as it stands (no sum is written out again).
    fn sum(&mut self, form: &[(Item, Q)]) -> VId {
        let mut items: Vec<(Q, VId)> = form.iter().map(|&(x, q)| (q, self.item(x))).collect();
        if let [(q, v)] = items.as_slice() {
            if q.is_one() {
                return *v;
            }
        }
        items.sort_by_key(|(_, v)| *v);
        self.new.add(VNode::Lin(items))
    }
}

#[cfg(test)]
mod tests {
    use super::super::distribute::tests::evaluate;
    use super::super::{VDag, VId, VNode};
    use crate::scalar::program;
    use dtilde_symbolic::poly::{Limits, Q};
    use dtilde_symbolic::symbols::{Letter, VectorId};

    fn input(dag: &mut VDag, k: u32) -> VId {
        dag.add(VNode::Input(Letter::new(VectorId(k), false, 0)))
    }

    /// The scalar program's (mul, add) count.
    fn count(dag: &VDag, root: VId) -> (usize, usize) {
        let (p, outs) = program(dag, &[root], true, true, Vec::new(), None);
        let c = p.count(&outs.concat());
        (c.mul, c.add + c.neg)
    }

    fn same(dag: &VDag, root: VId, new: &VDag, new_root: VId) {
        let lim = Limits::default();
        assert_eq!(
            new.expand(new_root, &lim).unwrap(),
            dag.expand(root, &lim).unwrap()
        );
        let (want, got) = (evaluate(dag, root), evaluate(new, new_root));
        for i in 0..3 {
            assert!((want[i] - got[i]).abs() < 1e-12, "{want:?} {got:?}");
        }
    }

    /// Four bodies' accelerations from one point, a + x₀ + … + xₖ₋₁ + yₖ, each read by a cross
    /// product: the pairing makes the prefixes a + x₀, (a + x₀) + x₁, … once, as a recursion
    /// does, so the sums take 8 vector additions instead of 14.
    #[test]
    fn prefixes_shared_by_sums_are_added_once() {
        let mut dag = VDag::new(true);
        let a = input(&mut dag, 0);
        let x: Vec<VId> = (1..5).map(|k| input(&mut dag, k)).collect();
        let y: Vec<VId> = (5..9).map(|k| input(&mut dag, k)).collect();
        let w = input(&mut dag, 9);
        let mut products = Vec::new();
        for k in 0..4 {
            let mut items = vec![(Q::from(1), a), (Q::from(1), y[k])];
            items.extend(x[..=k].iter().map(|&v| (Q::from(1), v)));
            let s = dag.add(VNode::Lin(items));
            products.push((Q::from(1), dag.cross(w, s)));
        }
        let root = dag.add(VNode::Lin(products));
        let (new, roots) = dag.shared_sums(&[root]).expect("shared pairs");
        same(&dag, root, &new, roots[0]);
        // The crosses' 12 and the root's 9 additions, and 8 vector additions for the sums.
        let (mul, add) = count(&new, roots[0]);
        assert_eq!((mul, add), (24, 12 + 9 + 3 * 8));
        let (_, before) = count(&dag, root);
        assert!(add < before, "{add} against {before}");
    }

    /// A pair occurs with the same ratio of coefficients or not at all: a − b in one sum and
    /// −a + b in another is one pair (taken with −1 in the second), a + b in a third is not it.
    #[test]
    fn pairs_are_taken_with_their_coefficients() {
        let mut dag = VDag::new(true);
        let [a, b, c, d, e, w] = [0, 1, 2, 3, 4, 5].map(|k| input(&mut dag, k));
        let s1 = dag.add(VNode::Lin(vec![
            (Q::from(2), a),
            (Q::from(-2), b),
            (Q::from(1), c),
        ]));
        let s2 = dag.add(VNode::Lin(vec![
            (Q::from(-1), a),
            (Q::from(1), b),
            (Q::from(1), d),
        ]));
        let s3 = dag.add(VNode::Lin(vec![
            (Q::from(1), a),
            (Q::from(1), b),
            (Q::from(1), e),
        ]));
        let p: Vec<(Q, VId)> = [s1, s2, s3]
            .into_iter()
            .map(|s| (Q::from(1), dag.cross(w, s)))
            .collect();
        let root = dag.add(VNode::Lin(p));
        let (new, roots) = dag.shared_sums(&[root]).expect("a shared pair");
        same(&dag, root, &new, roots[0]);
        let pairs: Vec<&VNode> = new
            .nodes
            .iter()
            .filter(|n| matches!(n, VNode::Lin(items) if items.len() == 2))
            .collect();
        assert_eq!(pairs.len(), 3, "a − b, and the two sums that hold it");
        let inputs = |items: &[(Q, VId)]| {
            items
                .iter()
                .all(|(_, v)| matches!(new.nodes[v.0 as usize], VNode::Input(_)))
        };
        assert!(pairs.iter().any(|n| matches!(
            n,
            VNode::Lin(items) if inputs(items) && items[0].0 == -items[1].0
        )));
    }

    /// Sums within sums are written out first, so that an inner sum shared by two outer ones
    /// is found again; and sums that share no pair leave the DAG as it is.
    #[test]
    fn inner_sums_are_written_out_and_unshared_sums_left() {
        let mut dag = VDag::new(true);
        let [a, b, c, d, w] = [0, 1, 2, 3, 4].map(|k| input(&mut dag, k));
        let ab = dag.add(VNode::Lin(vec![(Q::from(1), a), (Q::from(1), b)]));
        let ab_c = dag.add(VNode::Lin(vec![(Q::from(1), ab), (Q::from(1), c)]));
        let ab_d = dag.add(VNode::Lin(vec![(Q::from(1), ab), (Q::from(1), d)]));
        let ab_cd = dag.add(VNode::Lin(vec![(Q::from(1), ab_c), (Q::from(1), d)]));
        let p: Vec<(Q, VId)> = [ab_c, ab_d, ab_cd]
            .into_iter()
            .map(|s| (Q::from(1), dag.cross(w, s)))
            .collect();
        let root = dag.add(VNode::Lin(p));
        let (new, roots) = dag.shared_sums(&[root]).expect("shared pairs");
        same(&dag, root, &new, roots[0]);
        assert!(count(&new, roots[0]).1 <= count(&dag, root).1);
        let mut lone = VDag::new(true);
        let [a, b, c, d, w] = [0, 1, 2, 3, 4].map(|k| input(&mut lone, k));
        let s1 = lone.add(VNode::Lin(vec![(Q::from(1), a), (Q::from(1), b)]));
        let s2 = lone.add(VNode::Lin(vec![(Q::from(1), c), (Q::from(1), d)]));
        let (x1, x2) = (lone.cross(w, s1), lone.cross(w, s2));
        let root = lone.add(VNode::Lin(vec![(Q::from(1), x1), (Q::from(1), x2)]));
        assert!(lone.shared_sums(&[root]).is_none());
    }
}
