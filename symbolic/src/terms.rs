//! The terms of a vector polynomial: one sorted, contiguous list.
//!
//! A polynomial is built mostly whole (a sum or a product collects its terms, orders them once
//! and hands them over; see [`crate::collect`]) and then read in order many times, so its terms
//! sit in one vector sorted by [`Term`], rather than in a tree of nodes that is allocated,
//! walked and freed node by node. Lookups are binary searches; an insertion in order (the usual
//! one) is a push.
//!
//! **Invariant**: the terms are strictly increasing, each term once, no coefficient zero (the
//! last is kept by the code that builds a polynomial, as it was by the ordered map before).

use crate::poly::{Term, Q};

/// The sorted terms of a [`crate::poly::VPoly`] with their coefficients.
#[derive(Clone, Default, PartialEq, Eq)]
pub struct Terms(Vec<(Term, Q)>);

impl Terms {
    /// The number of terms.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The terms and their coefficients, in order.
    pub fn iter(&self) -> Iter<'_> {
        self.0.iter().map(|(t, q)| (t, q))
    }

    /// The terms, in order.
    pub fn keys(&self) -> impl DoubleEndedIterator<Item = &Term> + ExactSizeIterator + Clone {
        self.0.iter().map(|(t, _)| t)
    }

    /// The coefficients, to change in place (a zero must not be left).
    pub fn values_mut(&mut self) -> impl Iterator<Item = &mut Q> {
        self.0.iter_mut().map(|(_, q)| q)
    }

    /// The coefficient of `term`.
    pub fn get(&self, term: &Term) -> Option<&Q> {
        self.find(term).ok().map(|i| &self.0[i].1)
    }

    /// Whether `term` occurs.
    pub fn contains_key(&self, term: &Term) -> bool {
        self.find(term).is_ok()
    }

    /// Sets the coefficient of `term`, returning the one it replaces.
    pub fn insert(&mut self, term: Term, q: Q) -> Option<Q> {
        match self.find(&term) {
            Ok(i) => Some(std::mem::replace(&mut self.0[i].1, q)),
            Err(i) => {
                self.0.insert(i, (term, q));
                None
            }
        }
    }

    /// Where `term` is, or where it would go; an insertion after the last term, the usual one,
    /// is found without a search.
    pub(crate) fn find(&self, term: &Term) -> Result<usize, usize> {
        match self.0.last() {
            None => Err(0),
            Some((last, _)) if last < term => Err(self.0.len()),
            _ => self.0.binary_search_by(|(t, _)| t.cmp(term)),
        }
    }

    /// The entry at `at` of a [`Self::find`], its coefficient to change.
    pub(crate) fn at_mut(&mut self, at: usize) -> &mut Q {
        &mut self.0[at].1
    }

    /// Puts `(term, q)` at `at`, where [`Self::find`] said it goes.
    pub(crate) fn put(&mut self, at: usize, term: Term, q: Q) {
        self.0.insert(at, (term, q));
    }

    /// Removes the entry at `at`.
    pub(crate) fn take(&mut self, at: usize) {
        self.0.remove(at);
    }

    /// Terms already strictly increasing, each once, as [`crate::collect`] orders them.
    pub(crate) fn from_sorted(terms: Vec<(Term, Q)>) -> Terms {
        debug_assert!(terms.windows(2).all(|w| w[0].0 < w[1].0));
        Terms(terms)
    }
}

/// The iterator of [`Terms::iter`].
pub type Iter<'a> = std::iter::Map<std::slice::Iter<'a, (Term, Q)>, fn(&(Term, Q)) -> (&Term, &Q)>;

impl<'a> IntoIterator for &'a Terms {
    type Item = (&'a Term, &'a Q);
    type IntoIter = Iter<'a>;

    fn into_iter(self) -> Iter<'a> {
        self.iter()
    }
}

impl IntoIterator for Terms {
    type Item = (Term, Q);
    type IntoIter = std::vec::IntoIter<(Term, Q)>;

    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

impl FromIterator<(Term, Q)> for Terms {
    /// The terms in order; of a term given twice, the last coefficient is kept, as an ordered
    /// map's `collect` keeps it.
    fn from_iter<I: IntoIterator<Item = (Term, Q)>>(iter: I) -> Terms {
        let mut terms: Vec<(Term, Q)> = iter.into_iter().collect();
        terms.sort_by(|a, b| a.0.cmp(&b.0));
        // Of equal terms, the stable sort left them in their order: keep the last.
        let mut out: Vec<(Term, Q)> = Vec::with_capacity(terms.len());
        for (t, q) in terms {
            match out.last_mut() {
                Some(last) if last.0 == t => last.1 = q,
                _ => out.push((t, q)),
            }
        }
        Terms(out)
    }
}

impl Extend<(Term, Q)> for Terms {
    /// Each `(term, q)` set as [`Terms::insert`] sets it.
    fn extend<I: IntoIterator<Item = (Term, Q)>>(&mut self, iter: I) {
        for (t, q) in iter {
            self.insert(t, q);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbols::{Letter, VectorId};

    fn term(i: u32) -> Term {
        Term {
            scalar: Vec::new(),
            word: crate::poly::smallvec![Letter::new(VectorId(i), false, 0)],
        }
    }

    #[test]
    fn insertion_in_any_order_keeps_the_terms_sorted_and_unique() {
        let mut t = Terms::default();
        for i in [5, 1, 9, 3, 1, 7] {
            t.insert(term(i), Q::from(i as i128));
        }
        let keys: Vec<_> = t.keys().cloned().collect();
        assert_eq!(keys, [1, 3, 5, 7, 9].map(term));
        assert_eq!(t.get(&term(7)), Some(&Q::from(7)));
        assert_eq!(t.insert(term(3), Q::from(4)), Some(Q::from(3)));
        assert!(!t.contains_key(&term(4)));
        let collected: Terms = [
            (term(4), Q::from(1)),
            (term(2), Q::from(2)),
            (term(4), Q::from(3)),
        ]
        .into_iter()
        .collect();
        let pairs: Vec<_> = collected.into_iter().collect();
        assert_eq!(pairs, [(term(2), Q::from(2)), (term(4), Q::from(3))]);
    }
}
