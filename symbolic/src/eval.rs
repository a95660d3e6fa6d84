//! Numeric evaluation of canonical forms: the interpreter behind `dtilde eval --interpret`.

use crate::model::Model;
use crate::poly::{SFactor, VPoly, Q};
use crate::symbols::{Letter, ScalarId, TensorLetter};
use nalgebra::{Matrix3, RealField, Vector3};
use std::collections::BTreeMap;

/// A value of one input: a vector, a scalar or a tensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A 3-vector in the common basis.
    Vector([f64; 3]),
    /// A scalar.
    Scalar(f64),
    /// A symmetric 3×3 tensor in the common basis, as rows.
    Tensor([[f64; 3]; 3]),
}

/// An input that could not be used, named.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InputError {
    /// The form needs an input that was not given.
    #[error("missing input `{0}`")]
    Missing(String),
    /// A given name is not an input of the form.
    #[error("unknown input `{name}` (this form takes: {expected})")]
    Unknown {
        /// The name given.
        name: String,
        /// The names the form takes.
        expected: String,
    },
    /// A vector given for a scalar or the reverse.
    #[error("input `{name}` must be {expected}")]
    WrongShape {
        /// The input's name.
        name: String,
        /// What it must be.
        expected: &'static str,
    },
}

/// The values of a form's inputs, resolved to letters and scalar symbols.
#[derive(Debug, Clone, Default)]
pub struct Assignment<T> {
    /// Vector inputs.
    pub vectors: BTreeMap<Letter, Vector3<T>>,
    /// Scalar inputs.
    pub scalars: BTreeMap<ScalarId, T>,
    /// Tensor inputs (symmetric, in the common basis).
    pub tensors: BTreeMap<TensorLetter, Matrix3<T>>,
    /// The reciprocals of sums of masses, computed from the scalar inputs.
    pub recips: BTreeMap<u32, T>,
}

impl Assignment<f64> {
    /// Resolves named values for `form`: every input it takes must be given, and nothing else.
    pub fn for_form(
        model: &Model,
        form: &VPoly,
        named: &BTreeMap<String, Value>,
    ) -> Result<Self, InputError> {
        let expected = model.inputs(form);
        if let Some(name) = named.keys().find(|n| !expected.contains(n)) {
            return Err(InputError::Unknown {
                name: name.clone(),
                expected: expected.join(", "),
            });
        }
        let mut out = Assignment::default();
        let shape = |name: String, expected| InputError::WrongShape { name, expected };
        for l in model.input_letters(form) {
            let name = model.symbols.letter_name(l);
            match named.get(&name) {
                Some(Value::Vector(v)) => {
                    out.vectors.insert(l, Vector3::from(*v));
                }
                Some(_) => return Err(shape(name, "a vector [x, y, z]")),
                None => return Err(InputError::Missing(name)),
            }
        }
        for t in form.tensor_letters() {
            let name = model.symbols.tensor_letter_name(t);
            match named.get(&name) {
                Some(Value::Tensor(rows)) => {
                    out.tensors.insert(t, Matrix3::from_fn(|i, j| rows[i][j]));
                }
                Some(_) => return Err(shape(name, "a tensor, 3 rows [[x, y, z], ...]")),
                None => return Err(InputError::Missing(name)),
            }
        }
        for s in model.input_scalars(form) {
            let name = model.symbols.scalars[s.0 as usize].name.clone();
            match named.get(&name) {
                Some(Value::Scalar(x)) => {
                    out.scalars.insert(s, *x);
                }
                Some(_) => return Err(shape(name, "a number")),
                None => return Err(InputError::Missing(name)),
            }
        }
        for r in form.recips() {
            let recip = &model.recips.recips[r as usize];
            let sum: f64 = recip.masses.iter().map(|m| out.scalars[m]).sum();
            out.recips.insert(r, 1.0 / sum);
        }
        Ok(out)
    }
}

fn coefficient<T: RealField + Copy>(q: &Q) -> T {
    T::from_subset(&(*q.numer() as f64)) / T::from_subset(&(*q.denom() as f64))
}

impl<T: RealField + Copy> Assignment<T> {
    fn vector(&self, l: Letter) -> Vector3<T> {
        if let Some((t, v)) = l.application() {
            return self.tensor(t) * self.vector(v);
        }
        self.vectors.get(&l).copied().unwrap_or_else(Vector3::zeros)
    }

    fn tensor(&self, t: TensorLetter) -> Matrix3<T> {
        self.tensors.get(&t).copied().unwrap_or_else(Matrix3::zeros)
    }

    fn factor(&self, f: &SFactor) -> T {
        match *f {
            SFactor::Sym(s) => self.scalars.get(&s).copied().unwrap_or_else(T::zero),
            SFactor::Dot(a, b) => self.vector(a).dot(&self.vector(b)),
            SFactor::Triple(a, b, c) => self.vector(a).dot(&self.vector(b).cross(&self.vector(c))),
            SFactor::Trace(t) => self.tensor(t).trace(),
            SFactor::Recip(r) => self.recips.get(&r).copied().unwrap_or_else(T::zero),
        }
    }

    /// The value of a tensor-valued form X u, linear in the probe `u`: the tensor whose column j
    /// is X eⱼ.
    pub fn eval_tensor(&self, p: &VPoly, probe: Letter) -> Matrix3<T> {
        let mut with = self.clone();
        let columns: Vec<Vector3<T>> = (0..3)
            .map(|j| {
                with.vectors.insert(probe, Vector3::ith(j, T::one()));
                with.eval(p)
            })
            .collect();
        Matrix3::from_columns(&columns)
    }

    /// The value of a canonical form; an input not assigned counts as zero.
    pub fn eval(&self, p: &VPoly) -> Vector3<T> {
        let mut sum = Vector3::zeros();
        for (t, q) in &p.terms {
            let mut it = t.word.iter().rev();
            let mut v = it.next().map_or_else(Vector3::zeros, |&l| self.vector(l));
            for &l in it {
                v = self.vector(l).cross(&v);
            }
            let s = t
                .scalar
                .iter()
                .fold(coefficient::<T>(q), |acc, f| acc * self.factor(f));
            sum += v * s;
        }
        sum
    }
}
