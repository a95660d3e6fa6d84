//! Bodies and the sums over their elements, reduced exactly to masses, centres and inertia tensors.
//!
//! An element of a body sits at `p_G + r` (`r` from the body's centre G, the body's *element
//! letter*). A summand Σ m f(p) splits by its degree in `r` and its local derivatives in the
//! body's frame: degree 0 gives the mass times f(p_G); degree 1 vanishes (Σ m r = 0 defines the
//! centre, and Σ m d̃r = Σ m d̃²r = 0 since the centre is fixed in the frame); degree 2 gives the
//! second moments. With J = Σ m r rᵀ = ½ tr(I) E − I for the inertia tensor I about the centre,
//! and, for elements that move in the frame, h = Σ m r × d̃r (the body's `spin`):
//!
//! * Σ m r rᵀ = J, Σ m r d̃rᵀ = ½ d̃J − ½ [h×] (its symmetric part is d̃J, its skew part the spin),
//! * Σ m r × d̃²r = d̃h.
//!
//! Every degree-2 term is first flattened (a × (b × c) = b (a · c) − c (a · b)) until the two
//! element letters sit in dot products or in the last one or two letters, then each shape is one
//! of `c · (M d)`, `tr M`, `M c`, `x × (M c)` or the skew part, for the moment M of the pair; the
//! products are rebuilt in the canonical basis. A summand that needs a moment no tensor gives
//! (Σ m d̃r d̃rᵀ, third moments) is an error that says so.

mod linear;

pub(crate) use linear::{body_by_body, by_linearity, BodySummand};

use crate::error::DeriveError;
use crate::poly::{flatten, mono_mul, Flat, Limits, SFactor, SMono, SPoly, VPoly, Q};
use crate::symbols::{FrameId, Letter, ScalarId, Symbols, TensorId, TensorLetter, VectorId};
use crate::tensor;
use crate::ExprId;
use num_traits::One;

/// A body: a rigid body attached to a frame, or one whose elements move in it.
#[derive(Debug, Clone)]
pub struct Body {
    /// Its name.
    pub name: String,
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The frame it is attached to.
    pub frame: FrameId,
    /// Its mass.
    pub mass: ScalarId,
    /// Its centre, from the model's reference point (`None`: the reference point itself).
    pub at: Option<ExprId>,
    /// Its inertia tensor about its centre (`None`: a point mass).
    pub inertia: Option<TensorId>,
    /// The angular momentum of its moving elements relative to its frame, about its centre.
    pub spin: Option<VectorId>,
    /// The element letter's vector: an element's position from the centre.
    pub element: VectorId,
    /// The element's mass, the symbol every summand is proportional to.
    pub element_mass: ScalarId,
}

/// Σ over the elements of `body` of `summand`, exactly: what the reduced parts of [`split`]
/// add up to.
pub fn reduce(
    body: &Body,
    summand: &VPoly,
    symbols: &Symbols,
    limits: &Limits,
) -> Result<VPoly, DeriveError> {
    let [all, _] = reduce_by_degree(body, summand, symbols, limits, false)?.0;
    Ok(all)
}

/// A rule of the second moments that a reduction applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum MomentRule {
    /// Σ m r rᵀ = J = ½ tr(I) E − I (and its trace, tr J = ½ tr I).
    Second,
    /// Σ m r d̃rᵀ = ½ d̃J − ½ [h×] (and its trace, ½ tr d̃J).
    Rate,
    /// Σ m r × d̃r = h.
    Spin,
    /// Σ m r × d̃²r = d̃h.
    SpinRate,
}

/// A body's summand split by its degree in the element letter and its local derivatives, and
/// each part's sum over the elements: what [`reduce`] adds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Split {
    /// The terms of degree 0, 1 and 2 of the summand (each still holding the element's mass);
    /// they add up to the summand.
    pub by_degree: [VPoly; 3],
    /// Σ over the elements of each part: the body's mass times the degree-0 part at the centre
    /// (the centre's position in place of the element's), zero, and the second moments.
    pub reduced: [VPoly; 3],
    /// The rules of the second moments the degree-2 part was reduced by, in their order.
    pub rules: Vec<MomentRule>,
}

/// `summand` split by degree in the element of `body`, each part summed over the elements.
pub fn split(
    body: &Body,
    summand: &VPoly,
    symbols: &Symbols,
    limits: &Limits,
) -> Result<Split, DeriveError> {
    let ([zeroth, second], rules) = reduce_by_degree(body, summand, symbols, limits, true)?;
    let mut by_degree = [VPoly::zero(), VPoly::zero(), VPoly::zero()];
    for (term, q) in &summand.terms {
        let degree = term_degree(body, term);
        by_degree[degree.min(2)].terms.insert(term.clone(), *q);
    }
    Ok(Split {
        by_degree,
        reduced: [zeroth, VPoly::zero(), second],
        rules,
    })
}

/// The degree of a term in the element letter of `body` and its local derivatives.
fn term_degree(body: &Body, term: &crate::poly::Term) -> usize {
    term.word
        .iter()
        .filter(|l| l.vector() == body.element)
        .count()
        + term
            .scalar
            .iter()
            .map(|f| factor_degree(f, body.element))
            .sum::<usize>()
}

/// The sums of the degree-0 and degree-2 parts of `summand` (with `apart`; without, their
/// total first and zero second), and the rules of the second moments applied.
fn reduce_by_degree(
    body: &Body,
    summand: &VPoly,
    symbols: &Symbols,
    limits: &Limits,
    apart: bool,
) -> Result<([VPoly; 2], Vec<MomentRule>), DeriveError> {
    let moments = Moments {
        body,
        symbols,
        limits,
        used: Default::default(),
    };
    // The parts are many and mostly alike: collected by hashing, ordered once.
    let mut outs = [
        crate::collect::Collector::default(),
        crate::collect::Collector::default(),
    ];
    let second = usize::from(apart);
    for (term, q) in &summand.terms {
        let dm = SFactor::Sym(body.element_mass);
        let Some(at) = term.scalar.iter().position(|f| *f == dm) else {
            return Err(moments.error("must be proportional to the element's mass in every term"));
        };
        let mut scalar = term.scalar.clone();
        scalar.remove(at);
        if scalar.contains(&dm) {
            return Err(moments.error("must be proportional to the element's mass, not its square"));
        }
        let element = |l: &Letter| l.vector() == body.element;
        if term.word.iter().any(|l| l.is_applied() && element(l)) {
            return Err(moments.error("applies a tensor to the element's position"));
        }
        match term_degree(body, term) {
            0 => {
                let mut mono = scalar;
                mono.push(SFactor::Sym(body.mass));
                mono.sort();
                outs[0].group(&mono).add(&term.word, *q, limits)?;
            }
            1 => {}
            2 => {
                let part = moments.second(&scalar, &term.word)?;
                outs[second].add_poly(&part, q, limits)?;
            }
            degree => {
                return Err(moments.error(&format!(
                    "has a term of degree {degree} in the element's position and its rates: \
                     moments above the second are not carried"
                )))
            }
        }
    }
    let [a, b] = outs;
    let rules = moments.used.into_inner().into_iter().collect();
    Ok(([a.finish(), b.finish()], rules))
}

/// How many element letters a scalar factor holds.
fn factor_degree(f: &SFactor, element: VectorId) -> usize {
    let count = |l: &Letter| usize::from(!l.is_applied() && l.vector() == element);
    match *f {
        SFactor::Dot(a, b) => count(&a) + count(&b),
        SFactor::Triple(a, b, c) => count(&a) + count(&b) + count(&c),
        _ => 0,
    }
}

/// Where one element letter sits in a flattened term.
enum Held {
    /// `c · u`, for a vector `c` free of the element.
    Lin(VPoly, Letter),
    /// `u · v`.
    Pair(Letter, Letter),
    /// `a · (u × v)`.
    Skew(Letter, Letter, Letter),
}

/// The second moments of one body.
struct Moments<'a> {
    body: &'a Body,
    symbols: &'a Symbols,
    limits: &'a Limits,
    /// The rules applied so far.
    used: std::cell::RefCell<std::collections::BTreeSet<MomentRule>>,
}

impl Moments<'_> {
    fn error(&self, problem: &str) -> DeriveError {
        DeriveError::MassSum {
            body: self.body.name.clone(),
            problem: problem.to_string(),
        }
    }

    fn note(&self, rule: MomentRule) {
        self.used.borrow_mut().insert(rule);
    }

    fn is_element(&self, l: Letter) -> bool {
        !l.is_applied() && l.vector() == self.body.element
    }

    fn tensor(&self, order: u8) -> Option<TensorLetter> {
        self.body.inertia.map(|t| TensorLetter::new(t, order))
    }

    fn spin(&self, order: u8) -> VPoly {
        self.body.spin.map_or_else(VPoly::zero, |h| {
            VPoly::letter(self.symbols.letter(h, order))
        })
    }

    /// `½ tr(T) c − T c`: J c for the tensor atom of order `order` (J, or d̃J).
    fn j(&self, order: u8, c: &VPoly) -> Result<VPoly, DeriveError> {
        let Some(t) = self.tensor(order) else {
            return Ok(VPoly::zero());
        };
        let mut out = VPoly::zero();
        let trace_c = c.scale(&SPoly::factor(SFactor::Trace(t)), self.limits)?;
        out.add_scaled(&trace_c, &Q::new(1, 2), self.limits)?;
        out.add_scaled(&tensor::apply(t, c, self.limits)?, &-Q::one(), self.limits)?;
        Ok(out)
    }

    /// The moment Σ m u vᵀ of two element letters applied to `c`.
    fn apply(&self, u: Letter, v: Letter, c: &VPoly) -> Result<VPoly, DeriveError> {
        let lim = self.limits;
        match (u.order(), v.order()) {
            (0, 0) => {
                self.note(MomentRule::Second);
                self.j(0, c)
            }
            (0, 1) | (1, 0) => {
                self.note(MomentRule::Rate);
                // Σ m r d̃rᵀ = ½ d̃J − ½ [h×]; its transpose has + ½ [h×].
                let mut out = VPoly::zero();
                out.add_scaled(&self.j(1, c)?, &Q::new(1, 2), lim)?;
                let sign = if u.order() == 0 { -1 } else { 1 };
                out.add_scaled(&self.spin(0).cross(c, lim)?, &Q::new(sign, 2), lim)?;
                Ok(out)
            }
            _ => Err(self.unsupported(u, v)),
        }
    }

    /// The trace of the moment Σ m u vᵀ.
    fn trace(&self, u: Letter, v: Letter) -> Result<SPoly, DeriveError> {
        let Some(order) = (match (u.order(), v.order()) {
            (0, 0) => Some(0),
            (0, 1) | (1, 0) => Some(1),
            _ => None,
        }) else {
            return Err(self.unsupported(u, v));
        };
        self.note(if order == 0 {
            MomentRule::Second
        } else {
            MomentRule::Rate
        });
        let Some(t) = self.tensor(order) else {
            return Ok(SPoly::default());
        };
        // tr J = ½ tr I, and tr(Σ m r d̃rᵀ) = ½ tr d̃J = ¼ tr d̃I.
        let k = if order == 0 {
            Q::new(1, 2)
        } else {
            Q::new(1, 4)
        };
        let mut out = SPoly::default();
        out.add_scaled(&SPoly::factor(SFactor::Trace(t)), &k, self.limits)?;
        Ok(out)
    }

    /// Σ m u × v.
    fn skew(&self, u: Letter, v: Letter) -> Result<VPoly, DeriveError> {
        let (sign, order) = match (u.order(), v.order()) {
            (0, 0) | (1, 1) => return Ok(VPoly::zero()),
            (0, 1) => (1, 0),
            (1, 0) => (-1, 0),
            (0, 2) => (1, 1),
            (2, 0) => (-1, 1),
            _ => return Err(self.unsupported(u, v)),
        };
        self.note(if order == 0 {
            MomentRule::Spin
        } else {
            MomentRule::SpinRate
        });
        let mut out = VPoly::zero();
        out.add_scaled(&self.spin(order), &Q::from(sign), self.limits)?;
        Ok(out)
    }

    fn unsupported(&self, u: Letter, v: Letter) -> DeriveError {
        let name = |l: Letter| self.symbols.letter_name(l);
        self.error(&format!(
            "needs the moment Σ m {} {}ᵀ, which no inertia tensor or relative angular momentum \
             gives",
            name(u),
            name(v)
        ))
    }

    /// The sum of `scalar · word` over the elements, for a term of degree 2 in them.
    fn second(&self, scalar: &SMono, word: &[Letter]) -> Result<VPoly, DeriveError> {
        let lim = self.limits;
        let mut out = VPoly::zero();
        for (c, s, flat) in flatten(word) {
            let factors = mono_mul(scalar, &s);
            let mut held = Vec::new();
            let mut plain = Vec::new();
            for f in factors {
                match self.held(f)? {
                    Some(h) => held.push(h),
                    None => plain.push(f),
                }
            }
            let plain = SPoly::monomial(plain);
            let part = match (held.as_slice(), flat) {
                ([Held::Lin(a, u), Held::Lin(b, v)], flat) => {
                    let quad = a.dot(&self.apply(*u, *v, b)?, lim)?;
                    self.flat(flat)?.scale(&quad, lim)?
                }
                ([Held::Pair(u, v)], flat) => self.flat(flat)?.scale(&self.trace(*u, *v)?, lim)?,
                ([Held::Skew(a, u, v)], flat) => {
                    let s = VPoly::letter(*a).dot(&self.skew(*u, *v)?, lim)?;
                    self.flat(flat)?.scale(&s, lim)?
                }
                ([Held::Lin(a, u)], Flat::One(v)) if self.is_element(v) => self.apply(v, *u, a)?,
                ([Held::Lin(a, u)], Flat::Two(x, v)) if self.is_element(v) => {
                    VPoly::letter(x).cross(&self.apply(v, *u, a)?, lim)?
                }
                ([Held::Lin(a, u)], Flat::Two(v, x)) if self.is_element(v) => {
                    let mut p = VPoly::zero();
                    let m = VPoly::letter(x).cross(&self.apply(v, *u, a)?, lim)?;
                    p.add_scaled(&m, &-Q::one(), lim)?;
                    p
                }
                ([], Flat::Two(u, v)) if self.is_element(u) && self.is_element(v) => {
                    self.skew(u, v)?
                }
                _ => return Err(self.error("has a product of the element's position with itself in a form that is not carried")),
            };
            out.add_scaled(&part.scale(&plain, lim)?, &Q::from(c as i128), lim)?;
        }
        Ok(out)
    }

    /// The flattened vector part of a term, free of element letters.
    fn flat(&self, flat: Flat) -> Result<VPoly, DeriveError> {
        Ok(match flat {
            Flat::One(x) => VPoly::letter(x),
            Flat::Two(x, y) => VPoly::letter(x).cross(&VPoly::letter(y), self.limits)?,
        })
    }

    /// A scalar factor that holds element letters, as a [`Held`]; `None` for a factor free of
    /// them.
    fn held(&self, f: SFactor) -> Result<Option<Held>, DeriveError> {
        let e = |l: Letter| self.is_element(l);
        Ok(match f {
            SFactor::Dot(a, b) if e(a) && e(b) => Some(Held::Pair(a, b)),
            SFactor::Dot(a, b) if e(a) => Some(Held::Lin(VPoly::letter(b), a)),
            SFactor::Dot(a, b) if e(b) => Some(Held::Lin(VPoly::letter(a), b)),
            SFactor::Triple(a, b, c) => {
                // a · (b × c) is invariant under cyclic shifts: rotate the element letters first.
                let rotations = [(a, b, c), (b, c, a), (c, a, b)];
                let found = rotations
                    .into_iter()
                    .find(|&(x, y, _)| e(x) && e(y))
                    .or_else(|| rotations.into_iter().find(|&(x, _, _)| e(x)));
                match found {
                    // u · (v × a) = a · (u × v)
                    Some((x, y, z)) if e(y) => Some(Held::Skew(z, x, y)),
                    Some((x, y, z)) => {
                        let yz = VPoly::letter(y).cross(&VPoly::letter(z), self.limits)?;
                        Some(Held::Lin(yz, x))
                    }
                    None => None,
                }
            }
            _ => None,
        })
    }
}
