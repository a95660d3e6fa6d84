//! Local derivatives of canonical polynomials, seen from any frame of the tree.
//!
//! One rule carries everything, the transport theorem applied to an input atom: seen from frame F,
//! d/dt (d̃H^n v) = d̃H^(n+1) v + ω(H/F) × d̃H^n v, where H is the atom's home frame and ω(H/F) the
//! signed sum of relative angular velocities along the tree path. Products follow the product
//! rule; scalars (masses, dot and triple products) have the same derivative in every frame.

use crate::collect::{Collector, Group};
use crate::error::DeriveError;
use crate::poly::{mono_mul, mul_q, prepended, Limits, SFactor, SPoly, Term, VPoly, Word, Q};
use crate::symbols::{FrameId, Letter, Symbols, TensorLetter};
use crate::syntax::Motion;
use crate::tensor;
use num_traits::One;
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

/// Differentiates canonical polynomials in the frames of one model.
pub struct Differentiator<'a> {
    symbols: &'a Symbols,
    limits: Limits,
    /// Each letter's derivative in each frame, computed once: every term of a polynomial that
    /// holds the letter needs it.
    letters: RefCell<HashMap<(Letter, FrameId), Rc<VPoly>>>,
}

impl<'a> Differentiator<'a> {
    /// A differentiator over `symbols`, stopping at `limits`.
    pub fn new(symbols: &'a Symbols, limits: Limits) -> Self {
        Differentiator {
            symbols,
            limits,
            letters: RefCell::default(),
        }
    }

    /// d̃F/dt of one letter: the next local derivative in its home frame plus the transport term.
    pub fn letter(&self, l: Letter, frame: FrameId) -> Result<VPoly, DeriveError> {
        Ok(VPoly::clone(&*self.cached_letter(l, frame)?))
    }

    /// [`Self::letter`], computed once per letter and frame.
    fn cached_letter(&self, l: Letter, frame: FrameId) -> Result<Rc<VPoly>, DeriveError> {
        if let Some(d) = self.letters.borrow().get(&(l, frame)) {
            return Ok(Rc::clone(d));
        }
        let d = Rc::new(self.transport(l, frame)?);
        self.letters.borrow_mut().insert((l, frame), Rc::clone(&d));
        Ok(d)
    }

    fn transport(&self, l: Letter, frame: FrameId) -> Result<VPoly, DeriveError> {
        if let Some((t, v)) = l.application() {
            return self.applied(t, v, frame);
        }
        let mut out = VPoly::zero();
        if self.symbols.vector(l.vector()).motion == Motion::Moves {
            let order = u32::from(l.order()) + 1;
            let next = l
                .raised(1)
                .filter(|_| order <= self.limits.order_limit)
                .ok_or(DeriveError::OrderLimit {
                    limit: self.limits.order_limit,
                    order,
                })?;
            out = VPoly::letter(next);
        }
        let home = self.symbols.home(l);
        for (omega, sign) in self.symbols.relative_omega(home, frame) {
            let transport = VPoly::letter(omega).cross(&VPoly::letter(l), &self.limits)?;
            out.add_scaled(&transport, &Q::from(sign as i128), &self.limits)?;
        }
        Ok(out)
    }

    /// d̃F/dt of `(t v)`, a tensor atom applied to a vector atom: with ω = ω(H/F) for the
    /// tensor's home frame H, d/dt T = d̃H T + [ω×] T − T [ω×], so
    /// d/dt (T v) = (d̃H T) v + ω × (T v) − T (ω × v) + T (d/dt v).
    fn applied(&self, t: TensorLetter, v: Letter, frame: FrameId) -> Result<VPoly, DeriveError> {
        let lim = &self.limits;
        let sym = self.symbols.tensor(t.tensor());
        let mut out = tensor::apply(t, &self.letter(v, frame)?, lim)?;
        if sym.motion == Motion::Moves {
            let next = self.raised_tensor(t)?;
            out.add_scaled(
                &tensor::apply(next, &VPoly::letter(v), lim)?,
                &Q::one(),
                lim,
            )?;
        }
        let tv = VPoly::letter(Letter::applied(t, v).ok_or(DeriveError::NestedTensor)?);
        for (omega, sign) in self.symbols.relative_omega(sym.home, frame) {
            let omega = VPoly::letter(omega);
            let mut transport = omega.cross(&tv, lim)?;
            let inner = tensor::apply(t, &omega.cross(&VPoly::letter(v), lim)?, lim)?;
            transport.add_scaled(&inner, &-Q::one(), lim)?;
            out.add_scaled(&transport, &Q::from(sign as i128), lim)?;
        }
        Ok(out)
    }

    /// The next local derivative of a tensor atom in its home frame, within the order limit.
    fn raised_tensor(&self, t: TensorLetter) -> Result<TensorLetter, DeriveError> {
        let order = u32::from(t.order()) + 1;
        t.raised()
            .filter(|_| order <= self.limits.order_limit)
            .ok_or(DeriveError::OrderLimit {
                limit: self.limits.order_limit,
                order,
            })
    }

    /// d̃F/dt of a vector polynomial.
    pub fn vector(&self, p: &VPoly, frame: FrameId) -> Result<VPoly, DeriveError> {
        let mut out = Collector::default();
        let mut scratch = Vec::new();
        for (term, q) in &p.terms {
            // The scalar factors' derivative times the word.
            if !term.scalar.is_empty() {
                let ds = self.monomial(&term.scalar)?;
                let word = VPoly::from_word(term.word.clone());
                for (t, c) in &word.scale(&ds, &self.limits)?.terms {
                    let c = mul_q(q, c)?;
                    out.group(&t.scalar).add(&t.word, c, &self.limits)?;
                }
            }
            // The word's derivative, one letter at a time, times the scalar factors: the word
            // with its i-th letter replaced by that letter's derivative, crossed with the letters
            // after it, then with those before it from the innermost out.
            for i in 0..term.word.len() {
                let (outer, tail) = (&term.word[..i], &term.word[i + 1..]);
                let d = self.cached_letter(term.word[i], frame)?;
                let sink = &mut Sink {
                    group: out.group(&term.scalar),
                    scratch: &mut scratch,
                };
                for (t, c) in d.terms.iter().filter(|(t, _)| t.scalar.is_empty()) {
                    self.replaced(outer, &t.word, tail, mul_q(q, c)?, sink)?;
                }
                // A letter's derivative has scalar factors of its own where a tensor is applied
                // to a cross product (the trace in T (a × b) = tr(T) a × b − …): those terms go
                // to the group of both monomials.
                for (t, c) in d.terms.iter().filter(|(t, _)| !t.scalar.is_empty()) {
                    let scalar = mono_mul(&term.scalar, &t.scalar);
                    let sink = &mut Sink {
                        group: out.group(&scalar),
                        scratch: &mut scratch,
                    };
                    self.replaced(outer, &t.word, tail, mul_q(q, c)?, sink)?;
                }
            }
        }
        Ok(out.finish())
    }

    /// Adds `outer[0] × (… × ((c · w) × tail))`: the word with one letter replaced by the word
    /// `w` of that letter's derivative.
    fn replaced(
        &self,
        outer: &[Letter],
        w: &[Letter],
        tail: &[Letter],
        c: Q,
        sink: &mut Sink<'_>,
    ) -> Result<(), DeriveError> {
        if tail.is_empty() {
            return self.cross_outer(outer, w, c, sink);
        }
        for (v, k) in self.limits.cross_pair(w, tail)? {
            self.cross_outer(outer, &v, mul_q(&c, &Q::from(k as i128))?, sink)?;
        }
        Ok(())
    }

    /// Adds `outer[0] × (outer[1] × (… × (c · w)))` to the sink. The products are not collected
    /// on the way: the sum collects them once (collecting every intermediate product as well cost
    /// more than all the rewriting).
    fn cross_outer(
        &self,
        outer: &[Letter],
        w: &[Letter],
        c: Q,
        sink: &mut Sink<'_>,
    ) -> Result<(), DeriveError> {
        let lim = &self.limits;
        let Some((&x, rest)) = outer.split_last() else {
            return sink.group.add(w, c, lim);
        };
        if rest.is_empty() {
            // The outermost letter: a product that is one word, as it mostly is, is built in
            // place, spending what `cross_words` would (the pair and the word).
            if let Some(sign) = prepended(x, w, sink.scratch) {
                if sink.scratch.is_empty() {
                    return lim.spend(1);
                }
                lim.spend(2)?;
                let c = mul_q(&c, &Q::from(sign as i128))?;
                return sink.group.add(sink.scratch, c, lim);
            }
        }
        for (v, k) in lim.cross_pair(&[x], w)? {
            let c = mul_q(&c, &Q::from(k as i128))?;
            // One level a letter of `outer`: every sixteenth on a stack grown where it runs low,
            // as the expander's, which sixteen levels of this stay far inside.
            if rest.len() % 16 == 0 {
                stacker::maybe_grow(
                    crate::arena::STACK_RED_ZONE,
                    crate::arena::STACK_SEGMENT,
                    || self.cross_outer(rest, &v, c, sink),
                )?;
            } else {
                self.cross_outer(rest, &v, c, sink)?;
            }
        }
        Ok(())
    }

    /// The derivative of a product of scalar factors (the same in every frame).
    fn monomial(&self, mono: &[SFactor]) -> Result<SPoly, DeriveError> {
        let mut out = SPoly::default();
        for i in 0..mono.len() {
            let d = self.factor(&mono[i])?;
            let mut rest = mono.to_vec();
            rest.remove(i);
            out.add_scaled(
                &d.mul(&SPoly::monomial(rest), &self.limits)?,
                &Q::one(),
                &self.limits,
            )?;
        }
        Ok(out)
    }

    /// The derivative of one scalar factor, taken in the root frame (any frame gives the same).
    fn factor(&self, f: &SFactor) -> Result<SPoly, DeriveError> {
        let root = self.root();
        let lim = &self.limits;
        let v = |l: Letter| VPoly::letter(l);
        Ok(match *f {
            SFactor::Sym(_) | SFactor::Recip(_) => SPoly::default(),
            // The commutator terms of a tensor's derivative are traceless.
            SFactor::Trace(t) => {
                if self.symbols.tensor(t.tensor()).motion == Motion::Moves {
                    SPoly::factor(SFactor::Trace(self.raised_tensor(t)?))
                } else {
                    SPoly::default()
                }
            }
            SFactor::Dot(a, b) => {
                let mut s = self.letter(a, root)?.dot(&v(b), lim)?;
                s.add_scaled(&v(a).dot(&self.letter(b, root)?, lim)?, &Q::one(), lim)?;
                s
            }
            SFactor::Triple(a, b, c) => {
                let mut s = self.letter(a, root)?.dot(&v(b).cross(&v(c), lim)?, lim)?;
                let db = self.letter(b, root)?.cross(&v(c), lim)?;
                s.add_scaled(&v(a).dot(&db, lim)?, &Q::one(), lim)?;
                let dc = v(b).cross(&self.letter(c, root)?, lim)?;
                s.add_scaled(&v(a).dot(&dc, lim)?, &Q::one(), lim)?;
                s
            }
        })
    }

    /// d̃F/dt of a scalar polynomial.
    pub fn scalar(&self, p: &SPoly) -> Result<SPoly, DeriveError> {
        let mut out = SPoly::default();
        for (mono, q) in &p.terms {
            out.add_scaled(&self.monomial(mono)?, q, &self.limits)?;
        }
        Ok(out)
    }

    fn root(&self) -> FrameId {
        let i = self
            .symbols
            .frames
            .iter()
            .position(|f| f.parent.is_none())
            .expect("a model has a root frame");
        FrameId(i as u32)
    }
}

/// Where the products of one term's derivative go: the terms of the sum with its scalar factors,
/// and a buffer for a word built in place.
struct Sink<'s> {
    group: Group<'s>,
    scratch: &'s mut Vec<Letter>,
}

impl VPoly {
    /// A basis word as a polynomial with coefficient one.
    pub fn from_word(word: Word) -> VPoly {
        let mut p = VPoly::zero();
        p.terms.insert(
            Term {
                scalar: Vec::new(),
                word,
            },
            Q::one(),
        );
        p
    }
}

impl SPoly {
    /// One monomial with coefficient one.
    pub fn monomial(mono: Vec<SFactor>) -> SPoly {
        let mut p = SPoly::default();
        p.terms.insert(mono, Q::one());
        p
    }
}
