//! The greedy factoring of one scalar monomial's words ([`VDag::build`]).
//!
//! The terms sharing an outer operand become a × (Σ rest), the terms sharing everything but the
//! outer operand become (Σ heads) × tail, whichever group is larger first; ties go to the smaller
//! letter or tail, and the terms of a group keep their order. The counts of heads and tails are
//! kept as terms leave ([`Tally`]), so that each step costs the group it takes rather than every
//! term left: the canonical form of eq21 at N = 64 has tens of thousands of terms.

use super::{VDag, VId};
use dtilde_symbolic::poly::{smallvec, Word, Q};
use num_traits::One;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet};

/// How many of the terms left share each key, the most shared first, and which terms have it.
struct Tally<K> {
    /// The terms with each key, in order, including those that have left.
    members: BTreeMap<K, Vec<usize>>,
    /// How many with each key are left.
    left: BTreeMap<K, usize>,
    /// (count, key) of every key with terms left: the last is the most shared, the smallest key
    /// among equals.
    ranked: BTreeSet<(usize, Reverse<K>)>,
}

impl<K: Ord + Copy> Tally<K> {
    fn new(keys: impl Iterator<Item = K>) -> Self {
        let mut members: BTreeMap<K, Vec<usize>> = BTreeMap::new();
        for (i, k) in keys.enumerate() {
            members.entry(k).or_default().push(i);
        }
        let left: BTreeMap<K, usize> = members.iter().map(|(k, m)| (*k, m.len())).collect();
        let ranked = left.iter().map(|(k, n)| (*n, Reverse(*k))).collect();
        Tally {
            members,
            left,
            ranked,
        }
    }

    /// The most shared key and how many terms left have it.
    fn best(&self) -> Option<(K, usize)> {
        self.ranked.last().map(|(n, Reverse(k))| (*k, *n))
    }

    /// One term with `k` has left.
    fn leave(&mut self, k: K) {
        let n = self.left.get_mut(&k).expect("a key of a term left");
        self.ranked.remove(&(*n, Reverse(k)));
        *n -= 1;
        if *n > 0 {
            self.ranked.insert((*n, Reverse(k)));
        }
    }
}

impl VDag {
    /// The factored sum of `terms`, words under one scalar monomial.
    pub(super) fn factor(&mut self, terms: Vec<(Q, Word)>) -> VId {
        let mut items: Vec<(Q, VId)> = Vec::new();
        let (singles, rest): (Vec<_>, Vec<_>) = terms.into_iter().partition(|(_, w)| w.len() == 1);
        for (q, w) in singles {
            let x = self.input(w[0]);
            items.push((q, x));
        }
        let mut heads = Tally::new(rest.iter().map(|(_, w)| w[0]));
        let mut tails = Tally::new(rest.iter().map(|(_, w)| &w[1..]));
        let mut alive = vec![true; rest.len()];
        while let (Some((head, head_n)), Some((tail, tail_n))) = (heads.best(), tails.best()) {
            if head_n.max(tail_n) == 1 {
                for (q, w) in rest.iter().zip(&alive).filter(|(_, a)| **a).map(|(t, _)| t) {
                    let x = self.word(w);
                    items.push((*q, x));
                }
                break;
            }
            let by_head = head_n >= tail_n;
            let members = if by_head {
                &heads.members[&head]
            } else {
                &tails.members[tail]
            };
            let group: Vec<usize> = members.iter().copied().filter(|&i| alive[i]).collect();
            for &i in &group {
                alive[i] = false;
                let w = &rest[i].1;
                heads.leave(w[0]);
                tails.leave(&w[1..]);
            }
            if by_head {
                // a × x + a × y = a × (x + y)
                let inner: Vec<(Q, Word)> = group
                    .iter()
                    .map(|&i| (rest[i].0, Word::from_slice(&rest[i].1[1..])))
                    .collect();
                let (c, inner) = common(inner);
                let a = self.input(head);
                let x = self.factor(inner);
                items.push((c, self.cross(a, x)));
            } else {
                // a × t + b × t = (a + b) × t
                let heads: Vec<(Q, Word)> = group
                    .iter()
                    .map(|&i| (rest[i].0, smallvec![rest[i].1[0]]))
                    .collect();
                let (c, heads) = common(heads);
                let h = self.factor(heads);
                let t = self.word(tail);
                items.push((c, self.cross(h, t)));
            }
        }
        self.lin(items)
    }
}

/// Pulls a coefficient common to every item out: `(c, items / c)`.
fn common(items: Vec<(Q, Word)>) -> (Q, Vec<(Q, Word)>) {
    let c = items[0].0;
    if items.iter().all(|(q, _)| *q == c) {
        (c, items.into_iter().map(|(_, w)| (Q::one(), w)).collect())
    } else {
        (Q::one(), items)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dtilde_symbolic::poly::{Limits, VPoly};
    use dtilde_symbolic::symbols::{Letter, VectorId};
    use dtilde_symbolic::{chain_model, Model, PAPER_MODEL};

    #[test]
    fn a_factored_form_expands_back_to_itself_with_fewer_products() {
        // The canonical forms of the paper's kinematics and of eq21 for six links, every mode:
        // the factored DAG expanded back by the engine's own products is the form exactly, and it
        // has fewer cross products than the form term by term.
        let cases = [
            (PAPER_MODEL.to_string(), vec!["eq7", "eq21", "eq31"]),
            (chain_model(6), vec!["eq21"]),
        ];
        let lim = Limits::default();
        for (src, equations) in cases {
            let model = Model::parse(&src).expect("the model parses");
            for eq in equations {
                for mode in ["general", "fixed", "limited"] {
                    let kept: VPoly = model.derive(eq, mode).expect("derives").applied.kept;
                    let mut factored = VDag::new(true);
                    let root = factored.build(&kept, true);
                    assert_eq!(factored.expand(root, &lim).unwrap(), kept, "{eq} {mode}");
                    let mut plain = VDag::new(true);
                    let flat = plain.build(&kept, false);
                    let (f, p) = (factored.crosses(root), plain.crosses(flat));
                    assert!(
                        f < p,
                        "{eq} {mode}: {f} cross products factored, {p} term by term"
                    );
                }
            }
        }
    }

    #[test]
    fn a_term_taken_by_one_group_is_not_taken_again_by_another() {
        // a × x + b × x + c × x + d × x + a × y + a × z: the tail x (four terms) is taken first,
        // a × x with it; the head a then has two terms left, not three.
        let l = |i: u32| VPoly::letter(Letter::new(VectorId(i), false, 0));
        let lim = Limits::default();
        let (x, y, z) = (l(9), l(8), l(7));
        let mut p = VPoly::zero();
        for (u, v) in [(0, &x), (1, &x), (2, &x), (3, &x), (0, &y), (0, &z)] {
            p.add_scaled(&l(u).cross(v, &lim).unwrap(), &Q::one(), &lim)
                .unwrap();
        }
        assert_eq!(p.terms.len(), 6);
        let mut dag = VDag::new(true);
        let root = dag.build(&p, true);
        assert_eq!(dag.expand(root, &lim).unwrap(), p);
        // (a + b + c + d) × x + a × (y + z)
        assert_eq!(dag.crosses(root), 2);
    }
}
