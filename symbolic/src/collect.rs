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
        // Sorted on a key that holds the length and the first letter, so that many
        // comparisons never reach the words on the heap; ties compare the terms. The keys are
        // sorted beside the terms' indices, so the sort moves 24 bytes an entry, not a term.
        let mut terms = Vec::with_capacity(self.len);
        let mut keys = Vec::with_capacity(self.len);
        for (scalar, words) in self.words {
            let short = words
                .short
                .into_iter()
                .map(|((n, w), q)| (w[..n as usize].to_vec(), q));
            for (word, q) in short.chain(words.long) {
                // The word's length, then its first letter (a letter's key is 64 bits): a prefix
                // of the term order, so the keys order the terms wherever they differ.
                let first = word.first().map_or(0, |l| l.key());
                let key = (word.len() as u128) << 64 | first as u128;
                keys.push((key, terms.len()));
                let scalar = scalar.clone();
                terms.push(Some((Term { scalar, word }, q)));
            }
        }
        keys.sort_unstable_by(|a, b| {
            let term = |i: usize| &terms[i].as_ref().expect("each index once").0;
            a.0.cmp(&b.0).then_with(|| term(a.1).cmp(term(b.1)))
        });
        VPoly {
            terms: crate::terms::Terms::from_sorted(
                keys.into_iter()
                    .map(|(_, i)| terms[i].take().expect("each index once"))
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
    /// Adds `q · word`, checking the term limit as [`VPoly`]'s own sums do.
    pub(crate) fn add(
        &mut self,
        word: &[Letter],
        q: Q,
        limits: &Limits,
    ) -> Result<(), DeriveError> {
        let new = match *word {
            [a] => add_to(&mut self.words.short, &(1, [a; 3]), |k| *k, q)?,
            [a, b] => add_to(&mut self.words.short, &(2, [a, b, a]), |k| *k, q)?,
            [a, b, c] => add_to(&mut self.words.short, &(3, [a, b, c]), |k| *k, q)?,
            _ => add_to(&mut self.words.long, word, <[Letter]>::to_vec, q)?,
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

/// A multiply-rotate hash (FxHash's) for words and monomials of small integers: the default
/// hasher's resistance to chosen keys costs more than the rest of a sum, and is not needed for
/// keys that come from the model.
#[derive(Default, Clone, Copy)]
struct FastHasher(u64);

impl FastHasher {
    fn mix(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(5) ^ n).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

impl std::hash::Hasher for FastHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.mix(u64::from_le_bytes(b));
        }
    }

    fn write_u32(&mut self, n: u32) {
        self.mix(n.into());
    }

    fn write_u64(&mut self, n: u64) {
        self.mix(n);
    }

    fn write_usize(&mut self, n: usize) {
        self.mix(n as u64);
    }

    fn finish(&self) -> u64 {
        // The multiply leaves the low bits, which pick the bucket, the weakest: fold the high in.
        self.0 ^ (self.0 >> 32)
    }
}

type Fast = std::hash::BuildHasherDefault<FastHasher>;
