//! Canonical vector and scalar polynomials: the normal form every derived expression reaches.
//!
//! A vector polynomial is a sum of terms `q · s · w`: an exact rational `q`, a monomial `s` of
//! scalar factors (masses, dot products and triple products of letters) and a *word* `w`, the
//! right-nested cross product `w0 × (w1 × (… × wn))` of letters.
//!
//! **Invariant**: every word is a basis word: its last letter is a greatest letter of the word
//! (and a two-letter word has distinct letters). Cross products obey antisymmetry and the Jacobi
//! identity, so the right-nested words whose innermost letter is the greatest span every cross
//! product, with none of the redundancy of a sort-only form: Ω × (w1 × p) + (Ω × w1) × p +
//! w1 × (Ω × p) becomes the single term 2 Ω × (w1 × p). In three dimensions this basis is exact
//! up to degree three; beyond that, exact equality is decided by [`crate::equiv`].

use crate::collect::Collector;
use crate::error::DeriveError;
use crate::symbols::{Letter, ScalarId, TensorLetter};
use crate::terms::Terms;
use num_rational::Ratio;
use num_traits::{One, Zero};
pub use smallvec::{smallvec, SmallVec};
use std::collections::BTreeMap;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Exact rational coefficient.
pub type Q = Ratio<i128>;

/// A right-nested cross product of letters, `w[0] × (w[1] × (…))`; one letter is the letter itself.
/// Up to three letters (nearly every word) are held inline, without a heap allocation.
pub type Word = SmallVec<[Letter; 3]>;

/// Basis words with integer coefficients, as a cross product of two words is rewritten: mostly
/// one or two words ((a × b) × c by Jacobi's identity), held inline.
pub type Words = SmallVec<[(Word, i64); 2]>;

/// A scalar factor of a term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SFactor {
    /// A constant scalar symbol (a mass).
    Sym(ScalarId),
    /// `a · b`, with `a <= b`.
    Dot(Letter, Letter),
    /// `a · (b × c)`, with `a < b < c`.
    Triple(Letter, Letter, Letter),
    /// The trace of a tensor atom.
    Trace(TensorLetter),
    /// The reciprocal of a sum of masses (`1 / (m_C + m_1 + …)`), by its index in the model's
    /// table of reciprocals (see [`crate::recip`]).
    Recip(u32),
}

/// A product of scalar factors, sorted; the empty product is 1.
pub type SMono = Vec<SFactor>;

/// One term's shape: its scalar monomial and its word. Ordered by degree, then word, then scalars.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Term {
    /// The scalar factors.
    pub scalar: SMono,
    /// The cross-product word.
    pub word: Word,
}

impl Ord for Term {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        (self.word.len(), &self.word, &self.scalar).cmp(&(
            other.word.len(),
            &other.word,
            &other.scalar,
        ))
    }
}

impl PartialOrd for Term {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// A canonical vector polynomial: terms with nonzero coefficients, in structural order.
#[derive(Clone, Default, PartialEq, Eq)]
pub struct VPoly {
    /// The terms and their coefficients (never zero), in order.
    pub terms: Terms,
}

/// A canonical scalar polynomial: monomials with nonzero coefficients.
#[derive(Clone, Default, PartialEq, Eq)]
pub struct SPoly {
    /// The monomials and their coefficients (never zero).
    pub terms: BTreeMap<SMono, Q>,
}

impl fmt::Debug for VPoly {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_map()
            .entries(self.terms.iter().map(|(t, q)| (t, q.to_string())))
            .finish()
    }
}

impl fmt::Debug for SPoly {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_map()
            .entries(self.terms.iter().map(|(t, q)| (t, q.to_string())))
            .finish()
    }
}

/// A sum of many vector polynomials, collected by hashing and ordered once: for a form rebuilt
/// term by term, where adding each part into the result in turn would move the result's terms
/// every time.
#[derive(Default)]
pub struct VSum(Collector);

impl VSum {
    /// Adds `q · p`.
    pub fn add(&mut self, p: &VPoly, q: &Q, limits: &Limits) -> Result<(), DeriveError> {
        self.0.add_poly(p, q, limits)
    }

    /// Adds `q · term`.
    pub fn add_term(&mut self, term: &Term, q: Q, limits: &Limits) -> Result<(), DeriveError> {
        self.0.group(&term.scalar).add(&term.word, q, limits)
    }

    /// The sum.
    pub fn finish(self) -> VPoly {
        self.0.finish()
    }
}

/// The limits that stop a derivation before it blows up.
///
/// Clones share one work counter, so the expander and the differentiator of a derivation spend
/// from one budget; [`Limits::fresh`] starts a new one.
#[derive(Debug, Clone)]
pub struct Limits {
    /// The most terms any intermediate polynomial may have.
    pub term_limit: usize,
    /// The highest total order of local derivative.
    pub order_limit: u32,
    /// The most units of work one derivation may do: a unit is a pair of terms multiplied, or a
    /// word produced while a cross product of two words is rewritten into the basis. Bounds the
    /// time of a derivation whose forms stay small but whose products are many or long.
    pub work_limit: u64,
    work: Arc<AtomicU64>,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            term_limit: 1_000_000,
            order_limit: 8,
            work_limit: 20_000_000,
            work: Arc::default(),
        }
    }
}

impl Limits {
    /// The same limits with a new, unspent work budget.
    pub fn fresh(&self) -> Limits {
        Limits {
            work: Arc::default(),
            ..self.clone()
        }
    }

    /// The pairs of terms multiplied so far.
    pub fn work_done(&self) -> u64 {
        self.work.load(Ordering::Relaxed)
    }

    /// The cross product of two words, its words spent from the work budget.
    fn words(&self, u: &[Letter], v: &[Letter]) -> Result<Words, DeriveError> {
        let left = self.work_limit.saturating_sub(self.work_done());
        let mut budget = left;
        let words = cross_words(u, v, &mut budget);
        self.spend((left - budget) as usize)?;
        words.ok_or(DeriveError::WorkLimit {
            limit: self.work_limit,
        })
    }

    /// `u × v` for two basis words, as basis words with integer coefficients, spending one pair
    /// and the words of the rewriting: the product of one term by one word.
    pub(crate) fn cross_pair(&self, u: &[Letter], v: &[Letter]) -> Result<Words, DeriveError> {
        self.spend(1)?;
        self.words(u, v)
    }

    /// Spends `pairs` products of terms, or stops at the work limit.
    pub(crate) fn spend(&self, pairs: usize) -> Result<(), DeriveError> {
        let done = self.work.fetch_add(pairs as u64, Ordering::Relaxed) + pairs as u64;
        // Spending exactly the whole budget is allowed; only going past it stops.
        if done > self.work_limit {
            return Err(DeriveError::WorkLimit {
                limit: self.work_limit,
            });
        }
        Ok(())
    }
}

/// Adds `q` to the coefficient of `term`, dropping it if the sum is zero, and checks the size.
fn accumulate_term(
    terms: &mut Terms,
    term: Term,
    q: Q,
    limits: &Limits,
) -> Result<(), DeriveError> {
    match terms.find(&term) {
        Ok(at) => {
            let sum = add_q(terms.at_mut(at), &q)?;
            if sum.is_zero() {
                terms.take(at);
            } else {
                *terms.at_mut(at) = sum;
            }
        }
        Err(at) => {
            terms.put(at, term, q);
            if terms.len() > limits.term_limit {
                return Err(DeriveError::TermLimit {
                    limit: limits.term_limit,
                    reached: terms.len(),
                });
            }
        }
    }
    Ok(())
}

/// Adds `q` to the entry `key` of `map`, dropping it if the sum is zero, and checks the size.
fn accumulate<K: Ord>(
    map: &mut BTreeMap<K, Q>,
    key: K,
    q: Q,
    limits: &Limits,
) -> Result<(), DeriveError> {
    use std::collections::btree_map::Entry;
    match map.entry(key) {
        Entry::Vacant(e) => {
            e.insert(q);
            if map.len() > limits.term_limit {
                return Err(DeriveError::TermLimit {
                    limit: limits.term_limit,
                    reached: map.len(),
                });
            }
        }
        Entry::Occupied(mut e) => {
            let sum = add_q(e.get(), &q)?;
            if sum.is_zero() {
                e.remove();
            } else {
                *e.get_mut() = sum;
            }
        }
    }
    Ok(())
}

// Nearly every coefficient is an integer; `Ratio`'s own arithmetic reduces by two gcds of i128
// each time, which made up a good part of a derivation. The integer paths give the same reduced
// values.

/// `a + b`, exact, or [`DeriveError::Overflow`].
pub(crate) fn add_q(a: &Q, b: &Q) -> Result<Q, DeriveError> {
    let sum = if a.is_integer() && b.is_integer() {
        a.numer().checked_add(*b.numer()).map(Q::from_integer)
    } else {
        num_traits::CheckedAdd::checked_add(a, b)
    };
    sum.ok_or(DeriveError::Overflow)
}

/// `a · b`, exact, or [`DeriveError::Overflow`].
pub(crate) fn mul_q(a: &Q, b: &Q) -> Result<Q, DeriveError> {
    let product = if a.is_integer() && b.is_integer() {
        let (x, y) = (*a.numer(), *b.numer());
        // Two integers of 64 bits cannot overflow 128 (i128's checked product is a library
        // call, and this is most of a derivation's products).
        if let (Ok(x), Ok(y)) = (i64::try_from(x), i64::try_from(y)) {
            return Ok(Q::from_integer(i128::from(x) * i128::from(y)));
        }
        x.checked_mul(y).map(Q::from_integer)
    } else {
        num_traits::CheckedMul::checked_mul(a, b)
    };
    product.ok_or(DeriveError::Overflow)
}

/// The product of two scalar monomials.
pub fn mono_mul(a: &[SFactor], b: &[SFactor]) -> SMono {
    let mut out = Vec::with_capacity(a.len() + b.len());
    mono_mul_into(a, b, &mut out);
    out
}

/// The most products of terms that a product of polynomials puts in order one by one; more are
/// collected by hashing.
const SMALL: usize = 16;

/// The product of two scalar monomials, written into `out`.
pub(crate) fn mono_mul_into(a: &[SFactor], b: &[SFactor], out: &mut Vec<SFactor>) {
    out.clear();
    out.extend_from_slice(a);
    out.extend_from_slice(b);
    out.sort_unstable();
}

/// `x × w` when it is at most one basis word, as `cross_words` gives it: the word is left in
/// `buf` (empty when the product is zero) and its sign returned. `None` when it takes the Jacobi
/// identity.
pub(crate) fn prepended(x: Letter, w: &[Letter], buf: &mut Vec<Letter>) -> Option<i64> {
    buf.clear();
    match w {
        [y] if x == *y => Some(1),
        [y] if x > *y => {
            buf.extend([*y, x]);
            Some(-1)
        }
        _ if x <= *w.last()? => {
            buf.push(x);
            buf.extend_from_slice(w);
            Some(1)
        }
        _ => None,
    }
}

/// Pushes a word unless the budget of words is spent.
fn push(out: &mut Words, word: Word, c: i64, budget: &mut u64) {
    if *budget > 0 {
        *budget -= 1;
        out.push((word, c));
    }
}

/// `x × w` for a letter and a basis word, as basis words with integer coefficients. Every word
/// produced, final or intermediate, spends one unit of `budget`; at zero the recursion stops.
fn ad(x: Letter, w: &[Letter], out: &mut Words, sign: i64, budget: &mut u64) {
    if *budget == 0 {
        return;
    }
    match w {
        [] => {}
        [y] => match x.cmp(y) {
            std::cmp::Ordering::Less => push(out, smallvec![x, *y], sign, budget),
            std::cmp::Ordering::Equal => {}
            std::cmp::Ordering::Greater => push(out, smallvec![*y, x], -sign, budget),
        },
        [v1, rest @ ..] => {
            let last = *w.last().expect("nonempty");
            if x <= last {
                let mut word = Word::with_capacity(w.len() + 1);
                word.push(x);
                word.extend_from_slice(w);
                push(out, word, sign, budget);
            } else {
                // x is greater than every letter of w: move it inwards with the derivation rule
                // x × (v1 × W) = (x × v1) × W + v1 × (x × W), where (x × v1) × W = W × (v1 × x).
                lie(rest, &[*v1, x], out, sign, budget);
                let mut inner = Words::new();
                ad(x, rest, &mut inner, 1, budget);
                for (word, c) in inner {
                    ad(*v1, &word, out, sign * c, budget);
                }
            }
        }
    }
}

/// `u × v` for two basis words, as basis words with integer coefficients (Jacobi:
/// (u1 × U) × V = u1 × (U × V) − U × (u1 × V)).
fn lie(u: &[Letter], v: &[Letter], out: &mut Words, sign: i64, budget: &mut u64) {
    if *budget == 0 {
        return;
    }
    match u {
        [] => {}
        [x] => ad(*x, v, out, sign, budget),
        [u1, rest @ ..] => {
            let mut uv = Words::new();
            lie(rest, v, &mut uv, 1, budget);
            for (word, c) in uv {
                ad(*u1, &word, out, sign * c, budget);
            }
            let mut u1v = Words::new();
            ad(*u1, v, &mut u1v, 1, budget);
            for (word, c) in u1v {
                lie(rest, &word, out, -sign * c, budget);
            }
        }
    }
}

/// The cross product of two basis words in the basis, or `None` when it would take more than
/// `budget` words to compute (long words expand exponentially under the Jacobi identity).
pub fn cross_words(u: &[Letter], v: &[Letter], budget: &mut u64) -> Option<Words> {
    let mut out = Words::new();
    lie(u, v, &mut out, 1, budget);
    (*budget > 0).then_some(out)
}

/// A word flattened into a scalar multiple of one letter or of one cross of two letters, using
/// a × (b × c) = b (a · c) − c (a · b); this is how dot products of words are reduced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Flat {
    One(Letter),
    Two(Letter, Letter),
}

fn dot_factor(a: Letter, b: Letter) -> SFactor {
    SFactor::Dot(a.min(b), a.max(b))
}

pub(crate) fn flatten(word: &[Letter]) -> Vec<(i64, SMono, Flat)> {
    match word {
        [] => Vec::new(),
        [x] => vec![(1, Vec::new(), Flat::One(*x))],
        [x, rest @ ..] => {
            let mut out = Vec::new();
            for (c, s, f) in flatten(rest) {
                match f {
                    Flat::One(y) => match x.cmp(&y) {
                        std::cmp::Ordering::Less => out.push((c, s, Flat::Two(*x, y))),
                        std::cmp::Ordering::Equal => {}
                        std::cmp::Ordering::Greater => out.push((-c, s, Flat::Two(y, *x))),
                    },
                    Flat::Two(y, z) => {
                        out.push((c, mono_mul(&s, &[dot_factor(*x, z)]), Flat::One(y)));
                        out.push((-c, mono_mul(&s, &[dot_factor(*x, y)]), Flat::One(z)));
                    }
                }
            }
            out
        }
    }
}

/// `a · (b × c)` as a signed canonical triple, or `None` when two letters coincide.
fn triple(a: Letter, b: Letter, c: Letter) -> Option<(i64, SFactor)> {
    let mut v = [a, b, c];
    let mut sign = 1;
    for i in 0..3 {
        for j in 0..2 - i {
            if v[j] > v[j + 1] {
                v.swap(j, j + 1);
                sign = -sign;
            }
        }
    }
    if v[0] == v[1] || v[1] == v[2] {
        None
    } else {
        Some((sign, SFactor::Triple(v[0], v[1], v[2])))
    }
}

fn dot_flat(a: Flat, b: Flat) -> Vec<(i64, SMono)> {
    match (a, b) {
        (Flat::One(x), Flat::One(y)) => vec![(1, vec![dot_factor(x, y)])],
        (Flat::One(x), Flat::Two(y, z)) | (Flat::Two(y, z), Flat::One(x)) => triple(x, y, z)
            .map(|(s, t)| (s, vec![t]))
            .into_iter()
            .collect(),
        (Flat::Two(a, b), Flat::Two(c, d)) => vec![
            (1, mono_mul(&[dot_factor(a, c)], &[dot_factor(b, d)])),
            (-1, mono_mul(&[dot_factor(a, d)], &[dot_factor(b, c)])),
        ],
    }
}

impl VPoly {
    /// The zero vector.
    pub fn zero() -> Self {
        VPoly::default()
    }

    /// One letter.
    pub fn letter(l: Letter) -> Self {
        let mut p = VPoly::zero();
        p.terms.insert(
            Term {
                scalar: Vec::new(),
                word: smallvec![l],
            },
            Q::one(),
        );
        p
    }

    /// Whether this is the zero vector.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// The number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// Adds `q · other` to `self`: the two sorted lists merged, or, for a few terms, each put
    /// in its place.
    pub fn add_scaled(&mut self, other: &VPoly, q: &Q, limits: &Limits) -> Result<(), DeriveError> {
        // Each insertion moves the terms after it: beyond a couple, one merge moves fewer.
        if other.len() <= 2 {
            for (t, c) in &other.terms {
                accumulate_term(&mut self.terms, t.clone(), mul_q(c, q)?, limits)?;
            }
            return Ok(());
        }
        let mine = std::mem::take(&mut self.terms).into_iter();
        let mut out = Vec::with_capacity(mine.len() + other.len());
        let mut theirs = other.terms.iter().peekable();
        let mut mine = mine.peekable();
        loop {
            let order = match (mine.peek(), theirs.peek()) {
                (None, None) => break,
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (Some((a, _)), Some((b, _))) => a.cmp(b),
            };
            match order {
                std::cmp::Ordering::Less => out.push(mine.next().expect("peeked")),
                std::cmp::Ordering::Greater => {
                    let (t, c) = theirs.next().expect("peeked");
                    out.push((t.clone(), mul_q(c, q)?));
                }
                std::cmp::Ordering::Equal => {
                    let (t, a) = mine.next().expect("peeked");
                    let (_, c) = theirs.next().expect("peeked");
                    let sum = add_q(&a, &mul_q(c, q)?)?;
                    if !sum.is_zero() {
                        out.push((t, sum));
                    }
                }
            }
        }
        if out.len() > limits.term_limit {
            return Err(DeriveError::TermLimit {
                limit: limits.term_limit,
                reached: out.len(),
            });
        }
        self.terms = Terms::from_sorted(out);
        Ok(())
    }

    /// `self × other`.
    pub fn cross(&self, other: &VPoly, limits: &Limits) -> Result<VPoly, DeriveError> {
        limits.spend(self.len().saturating_mul(other.len()))?;
        if self.len().saturating_mul(other.len()) <= SMALL {
            return self.cross_small(other, limits);
        }
        // The products are many and mostly alike: collected by hashing, ordered once.
        let mut out = Collector::default();
        let (mut scalar, mut word) = (Vec::new(), Vec::new());
        for (ta, qa) in &self.terms {
            for (tb, qb) in &other.terms {
                let q = mul_q(qa, qb)?;
                mono_mul_into(&ta.scalar, &tb.scalar, &mut scalar);
                let mut group = out.group(&scalar);
                // A letter times a word is mostly one word, built in place: what `cross_words`
                // would give, spending what it would (a word).
                let one = match (&ta.word[..], &tb.word[..]) {
                    ([x], w) => prepended(*x, w, &mut word),
                    (w, [y]) => prepended(*y, w, &mut word).map(|sign| -sign),
                    _ => None,
                };
                if let Some(sign) = one {
                    if !word.is_empty() {
                        limits.spend(1)?;
                        group.add(&word, mul_q(&q, &Q::from(sign as i128))?, limits)?;
                    }
                    continue;
                }
                for (word, c) in limits.words(&ta.word, &tb.word)? {
                    group.add(&word, mul_q(&q, &Q::from(c as i128))?, limits)?;
                }
            }
        }
        Ok(out.finish())
    }

    /// `self × other` for few products, each put in order as it comes (the hash maps of a
    /// [`Collector`] cost more than they save on a handful of terms).
    fn cross_small(&self, other: &VPoly, limits: &Limits) -> Result<VPoly, DeriveError> {
        let mut out = VPoly::zero();
        for (ta, qa) in &self.terms {
            for (tb, qb) in &other.terms {
                let q = mul_q(qa, qb)?;
                let scalar = mono_mul(&ta.scalar, &tb.scalar);
                for (word, c) in limits.words(&ta.word, &tb.word)? {
                    let term = Term {
                        scalar: scalar.clone(),
                        word,
                    };
                    accumulate_term(
                        &mut out.terms,
                        term,
                        mul_q(&q, &Q::from(c as i128))?,
                        limits,
                    )?;
                }
            }
        }
        Ok(out)
    }

    /// The sum of `parts`.
    pub fn sum(parts: &[&VPoly], limits: &Limits) -> Result<VPoly, DeriveError> {
        let total: usize = parts.iter().map(|p| p.len()).sum();
        let Some(largest) = (0..parts.len()).max_by_key(|&i| parts[i].len()) else {
            return Ok(VPoly::zero());
        };
        // A few terms beside the largest part are put in its list; more are collected by
        // hashing and ordered once.
        if total - parts[largest].len() <= SMALL {
            let mut acc = parts[largest].clone();
            for (i, p) in parts.iter().enumerate() {
                if i != largest {
                    acc.add_scaled(p, &Q::one(), limits)?;
                }
            }
            return Ok(acc);
        }
        let mut out = Collector::default();
        for p in parts {
            out.add_poly(p, &Q::one(), limits)?;
        }
        Ok(out.finish())
    }

    /// `self · other`.
    pub fn dot(&self, other: &VPoly, limits: &Limits) -> Result<SPoly, DeriveError> {
        limits.spend(self.len().saturating_mul(other.len()))?;
        let mut out = SPoly::default();
        for (ta, qa) in &self.terms {
            let fa = flatten(&ta.word);
            for (tb, qb) in &other.terms {
                let q = mul_q(qa, qb)?;
                let base = mono_mul(&ta.scalar, &tb.scalar);
                for (ca, sa, a) in &fa {
                    for (cb, sb, b) in flatten(&tb.word) {
                        for (c, s) in dot_flat(*a, b) {
                            let mono = mono_mul(&mono_mul(&base, sa), &mono_mul(&sb, &s));
                            let k = Q::from((ca * cb * c) as i128);
                            accumulate(&mut out.terms, mono, mul_q(&q, &k)?, limits)?;
                        }
                    }
                }
            }
        }
        Ok(out)
    }

    /// `s · self` for a scalar polynomial `s`.
    pub fn scale(&self, s: &SPoly, limits: &Limits) -> Result<VPoly, DeriveError> {
        limits.spend(self.len().saturating_mul(s.terms.len()))?;
        if let Some((m, q)) = s.terms.iter().next().filter(|_| s.terms.len() == 1) {
            // A constant keeps every term and its order: the coefficients scaled in place.
            if m.is_empty() {
                let mut out = self.clone();
                for c in out.terms.values_mut() {
                    *c = mul_q(c, q)?;
                }
                return Ok(out);
            }
        }
        let mut out = Collector::default();
        let mut scalar = Vec::new();
        for (m, qs) in &s.terms {
            for (t, qt) in &self.terms {
                mono_mul_into(m, &t.scalar, &mut scalar);
                out.group(&scalar).add(&t.word, mul_q(qs, qt)?, limits)?;
            }
        }
        Ok(out.finish())
    }

    /// Every letter that occurs, in words or in scalar factors.
    pub fn letters(&self) -> std::collections::BTreeSet<Letter> {
        let mut out = std::collections::BTreeSet::new();
        for t in self.terms.keys() {
            out.extend(t.word.iter().copied());
            for f in &t.scalar {
                factor_letters(f, &mut out);
            }
        }
        out
    }

    /// Every tensor atom that occurs, applied in a letter or under a trace.
    pub fn tensor_letters(&self) -> std::collections::BTreeSet<TensorLetter> {
        let mut letters = self.letters();
        let mut out = std::collections::BTreeSet::new();
        for t in self.terms.keys() {
            for f in &t.scalar {
                if let SFactor::Trace(x) = f {
                    out.insert(*x);
                }
            }
        }
        letters.retain(|l| l.is_applied());
        out.extend(
            letters
                .iter()
                .filter_map(|l| l.application())
                .map(|(t, _)| t),
        );
        out
    }

    /// Every reciprocal of a sum of masses that occurs.
    pub fn recips(&self) -> std::collections::BTreeSet<u32> {
        let mut out = std::collections::BTreeSet::new();
        for t in self.terms.keys() {
            for f in &t.scalar {
                if let SFactor::Recip(r) = f {
                    out.insert(*r);
                }
            }
        }
        out
    }

    /// Every scalar symbol that occurs.
    pub fn scalar_symbols(&self) -> std::collections::BTreeSet<ScalarId> {
        let mut out = std::collections::BTreeSet::new();
        for t in self.terms.keys() {
            for f in &t.scalar {
                if let SFactor::Sym(s) = f {
                    out.insert(*s);
                }
            }
        }
        out
    }
}

/// The letters in one scalar factor.
pub fn factor_letters(f: &SFactor, out: &mut std::collections::BTreeSet<Letter>) {
    match *f {
        SFactor::Sym(_) | SFactor::Trace(_) | SFactor::Recip(_) => {}
        SFactor::Dot(a, b) => {
            out.insert(a);
            out.insert(b);
        }
        SFactor::Triple(a, b, c) => {
            out.insert(a);
            out.insert(b);
            out.insert(c);
        }
    }
}

impl SPoly {
    /// A constant.
    pub fn constant(q: Q) -> Self {
        let mut p = SPoly::default();
        if !q.is_zero() {
            p.terms.insert(Vec::new(), q);
        }
        p
    }

    /// One scalar factor.
    pub fn factor(f: SFactor) -> Self {
        let mut p = SPoly::default();
        p.terms.insert(vec![f], Q::one());
        p
    }

    /// Adds `q · other` to `self`.
    pub fn add_scaled(&mut self, other: &SPoly, q: &Q, limits: &Limits) -> Result<(), DeriveError> {
        for (m, c) in &other.terms {
            accumulate(&mut self.terms, m.clone(), mul_q(c, q)?, limits)?;
        }
        Ok(())
    }

    /// `self · other`.
    pub fn mul(&self, other: &SPoly, limits: &Limits) -> Result<SPoly, DeriveError> {
        limits.spend(self.terms.len().saturating_mul(other.terms.len()))?;
        let mut out = SPoly::default();
        for (ma, qa) in &self.terms {
            for (mb, qb) in &other.terms {
                accumulate(&mut out.terms, mono_mul(ma, mb), mul_q(qa, qb)?, limits)?;
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbols::VectorId;

    fn l(i: u32) -> Letter {
        Letter::new(VectorId(i), false, 0)
    }

    fn is_basis(w: &[Letter]) -> bool {
        let last = *w.last().unwrap();
        w.iter().all(|x| *x <= last) && !(w.len() == 2 && w[0] == w[1])
    }

    /// Every basis word of up to `len` letters over the first four letters.
    fn basis_words(len: usize) -> Vec<Word> {
        let letters: Vec<Letter> = (0..4).map(l).collect();
        let mut words: Vec<Word> = letters.iter().map(|x| smallvec![*x]).collect();
        for _ in 1..len {
            let longer: Vec<Word> = words
                .iter()
                .flat_map(|w| {
                    letters
                        .iter()
                        .map(move |x| w.iter().chain([x]).copied().collect())
                })
                .filter(|w: &Word| is_basis(w))
                .collect();
            words.extend(longer);
            words.sort();
            words.dedup();
        }
        words
    }

    /// A word's value when letter i is the integer vector `vs[i]`: right-nested cross products.
    fn value(w: &[Letter], vs: &[[i64; 3]]) -> [i64; 3] {
        let cross = |a: [i64; 3], b: [i64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let at = |x: &Letter| vs[(0..4).position(|i| l(i) == *x).unwrap()];
        let (last, rest) = w.split_last().unwrap();
        rest.iter().rev().fold(at(last), |acc, x| cross(at(x), acc))
    }

    #[test]
    fn cross_words_is_the_cross_product_of_vectors() {
        // Exact in integers: the rewriting into the basis (Jacobi's identity) against u × v
        // computed from the vectors themselves, for every pair of basis words of up to three
        // letters over four letters.
        let vs = [[2, -1, 3], [1, 4, -2], [-3, 1, 5], [4, 2, 1]];
        let words = basis_words(3);
        for u in &words {
            for v in &words {
                let mut sum = [0i64; 3];
                for (w, c) in cross_words(u, v, &mut { u64::MAX }).unwrap() {
                    assert!(is_basis(&w), "{u:?} x {v:?} -> {w:?}");
                    let x = value(&w, &vs);
                    (0..3).for_each(|i| sum[i] += c * x[i]);
                }
                let (a, b) = (value(u, &vs), value(v, &vs));
                let want = [
                    a[1] * b[2] - a[2] * b[1],
                    a[2] * b[0] - a[0] * b[2],
                    a[0] * b[1] - a[1] * b[0],
                ];
                assert_eq!(sum, want, "{u:?} x {v:?}");
            }
        }
    }

    #[test]
    fn products_stay_in_the_basis() {
        let letters: Vec<Letter> = (0..4).map(l).collect();
        let mut words: Vec<Word> = letters.iter().map(|x| smallvec![*x]).collect();
        for _ in 0..2 {
            let mut next = Vec::new();
            for a in &letters {
                for w in &words {
                    for (word, _) in cross_words(&[*a], w, &mut { u64::MAX }).unwrap() {
                        assert!(is_basis(&word), "{word:?}");
                        next.push(word);
                    }
                }
            }
            words.extend(next);
            words.sort();
            words.dedup();
        }
        for u in words.iter().take(12) {
            for v in words.iter().take(12) {
                for (word, _) in cross_words(u, v, &mut { u64::MAX }).unwrap() {
                    assert!(is_basis(&word), "{u:?} x {v:?} -> {word:?}");
                }
            }
        }
    }

    #[test]
    fn jacobi_triple_collapses_to_one_term() {
        // Omega < w1 < p: Ω × (w1 × p) + (Ω × w1) × p + w1 × (Ω × p) = 2 Ω × (w1 × p)
        let (om, w1, p) = (l(0), l(1), l(2));
        let lim = Limits::default();
        let one = |x| VPoly::letter(x);
        let a = one(om)
            .cross(&one(w1).cross(&one(p), &lim).unwrap(), &lim)
            .unwrap();
        let b = one(om)
            .cross(&one(w1), &lim)
            .unwrap()
            .cross(&one(p), &lim)
            .unwrap();
        let c = one(w1)
            .cross(&one(om).cross(&one(p), &lim).unwrap(), &lim)
            .unwrap();
        let mut sum = a.clone();
        sum.add_scaled(&b, &Q::one(), &lim).unwrap();
        sum.add_scaled(&c, &Q::one(), &lim).unwrap();
        let mut twice = VPoly::zero();
        twice.add_scaled(&a, &Q::from(2), &lim).unwrap();
        assert_eq!(sum, twice);
        assert_eq!(sum.len(), 1);
    }

    /// The alternative basis the design weighed: every cross of three or more letters expanded
    /// into dot products (a × (b × c) = b (a · c) − c (a · b)), leaving only letters and crosses
    /// of two. It keeps more terms on the paper's equations, and loses the paper's nested form.
    fn dot_basis_len(p: &VPoly) -> usize {
        let mut out: BTreeMap<(SMono, Vec<Letter>), Q> = BTreeMap::new();
        for (t, q) in &p.terms {
            for (c, s, f) in flatten(&t.word) {
                let word = match f {
                    Flat::One(x) => vec![x],
                    Flat::Two(x, y) => vec![x, y],
                };
                let key = (mono_mul(&t.scalar, &s), word);
                let e = out.entry(key).or_insert_with(Q::zero);
                *e += *q * Q::from(c as i128);
            }
        }
        out.values().filter(|q| !q.is_zero()).count()
    }

    #[test]
    fn the_right_normed_basis_keeps_fewer_terms_than_the_dot_basis() {
        let model = crate::Model::paper();
        let mut counts = Vec::new();
        for eq in ["eq7", "eq21", "eq31"] {
            let d = model.derive(eq, "general").unwrap();
            counts.push((eq, d.form().len(), dot_basis_len(d.form())));
        }
        assert_eq!(
            counts,
            [("eq7", 10, 14), ("eq21", 52, 87), ("eq31", 15, 20)],
            "(equation, right-normed terms, dot-basis terms)"
        );
    }

    #[test]
    fn self_cross_vanishes() {
        let lim = Limits::default();
        let a = VPoly::letter(l(3));
        assert!(a.cross(&a, &lim).unwrap().is_zero());
    }

    #[test]
    fn term_limit_is_reported() {
        let lim = Limits {
            term_limit: 3,
            ..Limits::default()
        };
        let mut sum = VPoly::zero();
        let err = (0..5)
            .try_for_each(|i| sum.add_scaled(&VPoly::letter(l(i)), &Q::one(), &lim))
            .unwrap_err();
        assert_eq!(
            err,
            DeriveError::TermLimit {
                limit: 3,
                reached: 4
            }
        );
    }
}
