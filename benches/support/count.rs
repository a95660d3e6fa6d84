//! A scalar that counts the arithmetic done with it, for the operation counts of the hand-written
//! forms: run a form once on `Counted` inputs and read what it did, in the kinds and by the rules
//! of the kernels' own counts (`dtilde_codegen::OpCount`: a subtraction is an add, a division a
//! mul).
//!
//! One rule of its own: a product with an operand exactly 1 is not counted. nalgebra's matrix
//! product is a `gemm` with α = β = 1 (each element `α · a · x + β · y`), and a compiler folds
//! x · 1 away in f64; the inputs are random, never exactly 1. Nothing else is discounted: an
//! addition of zero is counted, since a compiler must keep x + 0 in f64 (−0 + 0 = +0).

use nalgebra::Scalar;
use num_traits::{One, Zero};
use std::cell::Cell;
use std::fmt;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Operations counted, each kind apart.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Ops {
    pub mul: usize,
    pub add: usize,
    pub neg: usize,
}

impl fmt::Display for Ops {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}/{}", self.mul, self.add, self.neg)
    }
}

thread_local! {
    static OPS: Cell<Ops> = const { Cell::new(Ops { mul: 0, add: 0, neg: 0 }) };
}

/// The kinds of operation counted.
#[derive(Clone, Copy)]
enum Kind {
    Mul,
    Add,
    Neg,
}

fn tally(kind: Kind) {
    OPS.with(|c| {
        let mut o = c.get();
        match kind {
            Kind::Mul => o.mul += 1,
            Kind::Add => o.add += 1,
            Kind::Neg => o.neg += 1,
        }
        c.set(o);
    });
}

/// The operations `f` does on this thread.
pub fn count<R>(f: impl FnOnce() -> R) -> (R, Ops) {
    OPS.with(|c| c.set(Ops::default()));
    let r = f();
    (r, OPS.with(|c| c.get()))
}

/// An f64 whose arithmetic is counted.
#[derive(Clone, Copy, PartialEq, PartialOrd)]
pub struct Counted(pub f64);

impl fmt::Debug for Counted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl Add for Counted {
    type Output = Self;
    fn add(self, b: Self) -> Self {
        tally(Kind::Add);
        Counted(self.0 + b.0)
    }
}

impl Sub for Counted {
    type Output = Self;
    fn sub(self, b: Self) -> Self {
        tally(Kind::Add);
        Counted(self.0 - b.0)
    }
}

impl Mul for Counted {
    type Output = Self;
    fn mul(self, b: Self) -> Self {
        if self.0 != 1.0 && b.0 != 1.0 {
            tally(Kind::Mul);
        }
        Counted(self.0 * b.0)
    }
}

impl Div for Counted {
    type Output = Self;
    fn div(self, b: Self) -> Self {
        tally(Kind::Mul);
        Counted(self.0 / b.0)
    }
}

impl Neg for Counted {
    type Output = Self;
    fn neg(self) -> Self {
        tally(Kind::Neg);
        Counted(-self.0)
    }
}

impl AddAssign for Counted {
    fn add_assign(&mut self, b: Self) {
        *self = *self + b;
    }
}

impl SubAssign for Counted {
    fn sub_assign(&mut self, b: Self) {
        *self = *self - b;
    }
}

impl MulAssign for Counted {
    fn mul_assign(&mut self, b: Self) {
        *self = *self * b;
    }
}

impl DivAssign for Counted {
    fn div_assign(&mut self, b: Self) {
        *self = *self / b;
    }
}

impl Zero for Counted {
    fn zero() -> Self {
        Counted(0.0)
    }
    fn is_zero(&self) -> bool {
        self.0 == 0.0
    }
}

impl One for Counted {
    fn one() -> Self {
        Counted(1.0)
    }
}

/// The scalars the hand-written forms run on: f64, and `Counted` to count them.
pub trait Real:
    Scalar
    + Copy
    + Zero
    + One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
}

impl<T> Real for T where
    T: Scalar
        + Copy
        + Zero
        + One
        + Add<Output = Self>
        + Sub<Output = Self>
        + Mul<Output = Self>
        + Div<Output = Self>
        + Neg<Output = Self>
        + AddAssign
        + SubAssign
        + MulAssign
        + DivAssign
{
}
