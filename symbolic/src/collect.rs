//! The sums that collect many products at once, such as a derivative's: like terms gathered in
//! hash maps, then put in structural order once.

use crate::error::DeriveError;
use crate::poly::{add_q, Limits, SFactor, SMono, Term, VPoly, Word, Q};
use crate::symbols::Letter;
use num_traits::Zero;
use std::collections::HashMap;

/// Like terms collected by hashing, put in structural order once at the end: a sum of many
/// products (a derivative's) costs a hash a product instead of a walk down the ordered tree that
/// compares words on every level. Words of up to three letters (nearly all) are keyed by value,
/// so a lookup never reads the heap; a longer word is copied only when it is new to the sum. The
/// order of the result is the [`Term`] order; the hash order is never seen.
#[derive(Default)]
pub(crate) struct Collector {
    /// Each scalar monomial's index in `words`.
    index: HashMap<SMono, usize, Fast>,
    words: Vec<(SMono, Words)>,
    /// The group used last: runs of products share a monomial (every letter of one term's
    /// derivative, the words of one product of terms), found again without hashing.
    last: usize,
    len: usize,
}

/// The words of one scalar monomial: the short ones as (length, letters padded with the first).
#[derive(Default)]
struct Words {
    short: HashMap<(u8, [Letter; 3]), Q, Fast>,
    long: HashMap<Word, Q, Fast>,
}

/// The terms of a [`Collector`] with one scalar monomial.
pub(crate) struct Group<'c> {
    words: &'c mut Words,
    len: &'c mut usize,
}

impl Collector {
    /// The terms with the scalar factors `scalar`, to add to.
    pub(crate) fn group(&mut self, scalar: &[SFactor]) -> Group<'_> {
        let same = self
            .words
            .get(self.last)
            .is_some_and(|(m, _)| m[..] == *scalar);
        if !same {
            self.last = match self.index.get(scalar) {
                Some(&i) => i,
                None => {
                    self.index.insert(scalar.to_vec(), self.words.len());
                    self.words.push((scalar.to_vec(), Words::default()));
                    self.words.len() - 1
                }
            };
        }
        Group {
            words: &mut self.words[self.last].1,
            len: &mut self.len,
        }
    }

    /// The collected terms as a canonical polynomial.
    pub(crate) fn finish(self) -> VPoly {
        // Each term is sorted by a key of integers, which for a word of up to three letters
        // (nearly all) is the term order itself: the word's length and the ranks of its letters
        // among the sum's, then the rank of its scalar monomial among the sum's. Longer words with
        // equal keys (the same length and first three letters) are then put in order as terms.
        // The keys are sorted beside the terms' indices, so the sort moves 32 bytes an entry, not
        // a term, and never reaches the heap. (A rank or an index fits 32 bits: 2^32 terms of 88
        // bytes would not fit in memory.)
        let mut scalars: Vec<usize> = (0..self.words.len()).collect();
        scalars.sort_unstable_by(|&a, &b| self.words[a].0.cmp(&self.words[b].0));
        let mut scalar_rank = vec![0u32; scalars.len()];
        for (r, &g) in scalars.iter().enumerate() {
            scalar_rank[g] = r as u32;
        }
        let mut letter_rank: HashMap<Letter, u32, Fast> = HashMap::default();
        for (_, words) in &self.words {
            let short = words.short.keys().map(|(n, w)| &w[..*n as usize]);
            for word in short.chain(words.long.keys().map(|w| &w[..])) {
                for l in word.iter().take(3) {
                    letter_rank.entry(*l).or_insert(0);
                }
            }
        }
        let mut letters: Vec<Letter> = letter_rank.keys().copied().collect();
        letters.sort_unstable();
        for (r, l) in letters.iter().enumerate() {
            letter_rank.insert(*l, r as u32 + 1);
        }
        let mut terms = Vec::with_capacity(self.len);
        let mut keys = Vec::with_capacity(self.len);
        for ((scalar, words), rank) in self.words.into_iter().zip(scalar_rank) {
            let short = words
                .short
                .into_iter()
                .map(|((n, w), q)| (Word::from_slice(&w[..n as usize]), q));
            for (word, q) in short.chain(words.long) {
                // The whole length, the order's first criterion, in the top 32 bits (a word of
                // 2^32 letters would take tens of GB, far past the term and work limits).
                let mut key = u128::from(u32::try_from(word.len()).unwrap_or(u32::MAX));
                for i in 0..3 {
                    key = key << 32 | u128::from(word.get(i).map_or(0, |l| letter_rank[l]));
                }
                // A longer word's monomial comes after the rest of its word in the order.
                let rank = if word.len() > 3 { 0 } else { rank };
                keys.push((key, rank, terms.len() as u32));
                terms.push(Some((
                    Term {
                        scalar: scalar.clone(),
                        word,
                    },
                    q,
                )));
            }
        }
        keys.sort_unstable();
        // Equal keys are words of four letters or more that agree on their length and first three
        // letters.
        let term = |i: u32| &terms[i as usize].as_ref().expect("each index once").0;
        let mut run = 0;
        while run < keys.len() {
            let same = |k: &(u128, u32, u32)| (k.0, k.1) == (keys[run].0, keys[run].1);
            let end = run + keys[run..].iter().take_while(|k| same(k)).count();
            if end - run > 1 {
                keys[run..end].sort_unstable_by(|a, b| term(a.2).cmp(term(b.2)));
            }
            run = end;
        }
        VPoly {
            terms: crate::terms::Terms::from_sorted(
                keys.into_iter()
                    .map(|(_, _, i)| terms[i as usize].take().expect("each index once"))
                    .collect(),
            ),
        }
    }
}

impl Collector {
    /// Adds `q · p`, each term to its group.
    pub(crate) fn add_poly(
        &mut self,
        p: &VPoly,
        q: &Q,
        limits: &Limits,
    ) -> Result<(), DeriveError> {
        for (t, c) in &p.terms {
            let c = crate::poly::mul_q(q, c)?;
            self.group(&t.scalar).add(&t.word, c, limits)?;
        }
        Ok(())
    }
}

impl Group<'_> {
    /// Adds `q · word` (nothing, for a zero `q`), checking the term limit as [`VPoly`]'s own
    /// sums do.
    pub(crate) fn add(
        &mut self,
        word: &[Letter],
        q: Q,
        limits: &Limits,
    ) -> Result<(), DeriveError> {
        if q.is_zero() {
            return Ok(());
        }
        let new = match *word {
            [a] => add_to(&mut self.words.short, &(1, [a; 3]), |k| *k, q)?,
            [a, b] => add_to(&mut self.words.short, &(2, [a, b, a]), |k| *k, q)?,
            [a, b, c] => add_to(&mut self.words.short, &(3, [a, b, c]), |k| *k, q)?,
            _ => add_to(
                &mut self.words.long,
                word,
                |w: &[Letter]| Word::from_slice(w),
                q,
            )?,
        };
        match new {
            Some(true) => *self.len += 1,
            Some(false) => *self.len -= 1,
            None => {}
        }
        if *self.len > limits.term_limit {
            return Err(DeriveError::TermLimit {
                limit: limits.term_limit,
                reached: *self.len,
            });
        }
        Ok(())
    }
}

/// Adds `q` to the entry `key` of `map`, dropping it if the sum is zero: `Some(true)` when a term
/// was added, `Some(false)` when one was dropped.
fn add_to<K, B>(
    map: &mut HashMap<K, Q, Fast>,
    key: &B,
    owned: impl FnOnce(&B) -> K,
    q: Q,
) -> Result<Option<bool>, DeriveError>
where
    K: std::borrow::Borrow<B> + std::hash::Hash + Eq,
    B: std::hash::Hash + Eq + ?Sized,
{
    let Some(c) = map.get_mut(key) else {
        map.insert(owned(key), q);
        return Ok(Some(true));
    };
    let sum = add_q(c, &q)?;
    if sum.is_zero() {
        map.remove(key);
        return Ok(Some(false));
    }
    *c = sum;
    Ok(None)
}

/// FxHash for words and monomials of small integers: the default hasher's resistance to chosen
/// keys costs more than the rest of a sum, and is not needed for keys that come from the model.
type Fast = rustc_hash::FxBuildHasher;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbols::{ScalarId, VectorId};
    use proptest::prelude::*;

    fn letter(i: u8) -> Letter {
        Letter::new(VectorId(u32::from(i)), i < 2, 0)
    }

    proptest! {
        /// The sum comes out as the ordered map of the same additions would hold it: words of
        /// one to six letters over few letters (so long words share their first three), under a
        /// few scalar monomials, some added twice and some cancelled.
        #[test]
        fn a_sum_comes_out_in_the_term_order(
            adds in prop::collection::vec(
                (prop::collection::vec(0u8..5, 1..7), 0usize..4, -2i64..3),
                0..200,
            )
        ) {
            let monomials: [SMono; 4] = [
                vec![],
                vec![SFactor::Sym(ScalarId(0))],
                vec![SFactor::Sym(ScalarId(1))],
                vec![SFactor::Sym(ScalarId(0)), SFactor::Sym(ScalarId(1))],
            ];
            let limits = Limits::default();
            let mut sum = Collector::default();
            let mut truth: std::collections::BTreeMap<Term, i128> = Default::default();
            for (letters, m, c) in &adds {
                let word: Word = letters.iter().map(|&i| letter(i)).collect();
                sum.group(&monomials[*m]).add(&word, Q::from(i128::from(*c)), &limits).unwrap();
                let term = Term { scalar: monomials[*m].clone(), word };
                *truth.entry(term).or_default() += i128::from(*c);
            }
            let got: Vec<(Term, Q)> = sum.finish().terms.into_iter().collect();
            let want: Vec<(Term, Q)> = truth
                .into_iter()
                .filter(|(_, c)| *c != 0)
                .map(|(t, c)| (t, Q::from(c)))
                .collect();
            prop_assert_eq!(got, want);
        }
    }

    #[test]
    fn long_words_come_out_by_length_first() {
        // 256 letters from b and 257 from a: the shorter first, whatever their letters (the key
        // once held lengths only up to 255, and the letters decided).
        let (a, b) = (letter(0), letter(1));
        let limits = Limits::default();
        let mut sum = Collector::default();
        let short: Word = std::iter::repeat_n(b, 256).collect();
        let long: Word = std::iter::repeat_n(a, 257).collect();
        for w in [&long, &short] {
            sum.group(&[]).add(w, Q::from(1), &limits).unwrap();
        }
        let lengths: Vec<usize> = sum
            .finish()
            .terms
            .into_iter()
            .map(|(t, _)| t.word.len())
            .collect();
        assert_eq!(lengths, [256, 257]);
    }
}
