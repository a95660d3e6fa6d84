//! From joint coordinates to the common basis: the values of a jointed form's letters.
//!
//! The canonical forms of a jointed model are coordinate-free: their letters are link constants
//! (joint origins, axes, centres, tensors), each fixed in its link's frame, and the base's
//! motion. To evaluate them, each link frame's orientation in the common basis is composed
//! from the root down, R_child = R_parent R_rpy R_joint(q), with a rotation about a unit axis
//! a as R = c I + s [a]× + (1 − c) a aᵀ (c = cos q, s = sin q, each once); a constant c fixed in
//! frame F is then R_F c, a tensor T is R_F T R_Fᵀ.
//!
//! The computation is written once, over [`Arith`]: the interpreter runs it on `f64`
//! ([`Numeric`]), and the code generator on its scalar program, where the same steps become
//! shared operations, zeros and ones folded away.

use super::{BaseKind, Joints};
use crate::model::Model;
use crate::poly::{SFactor, VPoly, Q};
use crate::symbols::{FrameId, Letter, ScalarId, TensorId, TensorLetter};
use crate::syntax::{JointKind, Motion};
use num_traits::{One, Zero};
use std::collections::{BTreeMap, BTreeSet};

/// The arithmetic the coordinates are computed in.
pub trait Arith {
    /// A scalar value (a number, or an operation of a program).
    type S: Copy;
    /// A constant.
    fn constant(&mut self, q: Q) -> Self::S;
    /// `a + b`
    fn add(&mut self, a: Self::S, b: Self::S) -> Self::S;
    /// `a - b`
    fn sub(&mut self, a: Self::S, b: Self::S) -> Self::S;
    /// `a * b`
    fn mul(&mut self, a: Self::S, b: Self::S) -> Self::S;
    /// `sin a`
    fn sin(&mut self, a: Self::S) -> Self::S;
    /// `cos a`
    fn cos(&mut self, a: Self::S) -> Self::S;
    /// A scalar input (a joint coordinate, or a constant the model keeps as a symbol).
    fn scalar(&mut self, s: ScalarId) -> Self::S;
    /// A vector input's component: a constant the model keeps as a symbol, in its home frame;
    /// a moving vector (the floating base's), in the common basis.
    fn vector(&mut self, l: Letter, i: u8) -> Self::S;
    /// A tensor constant's component (i, j), i <= j, in its home frame.
    fn tensor(&mut self, t: TensorId, i: u8, j: u8) -> Self::S;
    /// Entry (i, j) of rotation input `index` ([`Joints::rotation_names`]: a floating base's
    /// `base_R`, a spherical joint's `R_J`).
    fn rotation(&mut self, index: u32, i: u8, j: u8) -> Self::S;
}

/// A 3×3 matrix of an arithmetic's scalars, as rows.
pub type Mat<S> = [[S; 3]; 3];

/// The values of a form's letters in the common basis.
#[derive(Debug, Clone)]
pub struct Values<S> {
    /// Each vector letter's components.
    pub vectors: BTreeMap<Letter, [S; 3]>,
    /// Each tensor letter's components (symmetric).
    pub tensors: BTreeMap<TensorLetter, Mat<S>>,
    /// Each scalar symbol's value.
    pub scalars: BTreeMap<ScalarId, S>,
}

/// An f64 approximation of a rational, and its exact value back as a rational within 2⁻⁶².
fn to_q(x: f64) -> Q {
    const SCALE: i128 = 1 << 62;
    Q::new((x * SCALE as f64).round() as i128, SCALE)
}

fn to_f64(q: &Q) -> f64 {
    *q.numer() as f64 / *q.denom() as f64
}

/// The sine and cosine of an rpy angle, exactly 0 and ±1 at a whole number of quarter turns.
///
/// An angle within 8 ε of k π/2 (relative to the larger of |k π/2| and 1) is that quarter turn:
/// the text `1.5707963267948966`, which URDF files write for π/2, is the double nearest π/2, and
/// its library cosine, 6.1e-17, is the rounding of π/2 to a double, not a tilt of the frame.
/// Taken as such it would be a coefficient of its own in every product through the joint, where
/// the quarter turn has a zero. `1.5708`, a tilt of 3.7e-6 from π/2 as written, is not snapped.
fn rpy_sin_cos(a: f64) -> (f64, f64) {
    use std::f64::consts::FRAC_PI_2;
    let k = (a / FRAC_PI_2).round();
    let quarter = k * FRAC_PI_2;
    if k.abs() <= 1024.0 && (a - quarter).abs() <= 8.0 * f64::EPSILON * quarter.abs().max(1.0) {
        match (k as i64).rem_euclid(4) {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        a.sin_cos()
    }
}

/// The rotation of roll, pitch, yaw (URDF: R = Rz(y) Ry(p) Rx(r)), as rationals within 2⁻⁶²; a
/// whole number of quarter turns in an angle is exact (`rpy_sin_cos`).
pub fn rpy_matrix(rpy: &[Q; 3]) -> [[Q; 3]; 3] {
    let [(sr, cr), (sp, cp), (sy, cy)] = rpy.map(|a| rpy_sin_cos(to_f64(&a)));
    let m = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ];
    m.map(|row| row.map(to_q))
}

struct Frames<'a, A: Arith> {
    joints: &'a Joints,
    model: &'a Model,
    rotations: BTreeMap<FrameId, Option<Mat<A::S>>>,
}

fn mat_mul<A: Arith>(ar: &mut A, a: &Mat<A::S>, b: &Mat<A::S>) -> Mat<A::S> {
    let mut out = [[a[0][0]; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            let p0 = ar.mul(a[i][0], b[0][j]);
            let p1 = ar.mul(a[i][1], b[1][j]);
            let p2 = ar.mul(a[i][2], b[2][j]);
            let s = ar.add(p0, p1);
            *x = ar.add(s, p2);
        }
    }
    out
}

fn mat_vec<A: Arith>(ar: &mut A, m: &Mat<A::S>, v: &[A::S; 3]) -> [A::S; 3] {
    [0, 1, 2].map(|i| {
        let p0 = ar.mul(m[i][0], v[0]);
        let p1 = ar.mul(m[i][1], v[1]);
        let p2 = ar.mul(m[i][2], v[2]);
        let s = ar.add(p0, p1);
        ar.add(s, p2)
    })
}

fn constant_mat<A: Arith>(ar: &mut A, m: &[[Q; 3]; 3]) -> Mat<A::S> {
    m.map(|row| row.map(|q| ar.constant(q)))
}

impl<A: Arith> Frames<'_, A> {
    /// The frame's orientation in the common basis; `None` for the identity (the root, and
    /// frames rigidly the root's).
    fn rotation(&mut self, ar: &mut A, f: FrameId) -> Option<Mat<A::S>> {
        if let Some(r) = self.rotations.get(&f) {
            return *r;
        }
        let r = self.compute(ar, f);
        self.rotations.insert(f, r);
        r
    }

    fn compute(&mut self, ar: &mut A, f: FrameId) -> Option<Mat<A::S>> {
        let s = &self.model.symbols;
        s.frame(f).parent?;
        if f == self.joints.base_frame {
            return match self.joints.base {
                BaseKind::Fixed => None,
                BaseKind::Planar => {
                    let yaw = s.scalar_by_name("q_base_yaw").expect("a planar base's yaw");
                    let q = ar.scalar(yaw);
                    let (c, sn) = (ar.cos(q), ar.sin(q));
                    let (zero, one) = (ar.constant(Q::zero()), ar.constant(Q::one()));
                    let minus = ar.sub(zero, sn);
                    Some([[c, minus, zero], [sn, c, zero], [zero, zero, one]])
                }
                BaseKind::Floating => {
                    Some([0u8, 1, 2].map(|i| [0u8, 1, 2].map(|j| ar.rotation(0, i, j))))
                }
            };
        }
        let joint = self
            .joints
            .joints
            .iter()
            .find(|j| j.child == f)
            .expect("every frame below the base has a joint")
            .clone();
        let parent = self.rotation(ar, joint.parent);
        let rpy = joint
            .rpy
            .iter()
            .any(|a| !a.is_zero())
            .then(|| constant_mat(ar, &rpy_matrix(&joint.rpy)));
        let turn = match (joint.kind, joint.axis, joint.coordinates) {
            (JointKind::Revolute, Some(axis), Some([q, _, _])) => {
                let a = self.axis(ar, axis);
                let q = ar.scalar(q);
                Some(about_axis(ar, &a, q))
            }
            (JointKind::Spherical, _, _) => {
                let name = format!("R_{}", joint.name);
                let index = self
                    .joints
                    .rotation_names()
                    .iter()
                    .position(|n| *n == name)
                    .expect("a spherical joint has a rotation input")
                    as u32;
                Some([0u8, 1, 2].map(|i| [0u8, 1, 2].map(|j| ar.rotation(index, i, j))))
            }
            _ => None,
        };
        let mut r: Option<Mat<A::S>> = parent;
        for m in [rpy, turn].into_iter().flatten() {
            r = Some(match r {
                None => m,
                Some(r) => mat_mul(ar, &r, &m),
            });
        }
        r
    }

    /// An axis's components in its own frame.
    fn axis(&mut self, ar: &mut A, axis: crate::symbols::VectorId) -> [A::S; 3] {
        match self.joints.constants.vectors.get(&axis) {
            Some(v) => v.map(|q| ar.constant(q)),
            None => {
                let l = self.model.symbols.letter(axis, 0);
                [0, 1, 2].map(|i| ar.vector(l, i))
            }
        }
    }
}

/// The rotation by angle q about the unit axis a: c I + s [a]× + (1 − c) a aᵀ.
fn about_axis<A: Arith>(ar: &mut A, a: &[A::S; 3], q: A::S) -> Mat<A::S> {
    let (c, s) = (ar.cos(q), ar.sin(q));
    let one = ar.constant(Q::one());
    let k = ar.sub(one, c);
    let ka = a.map(|x| ar.mul(k, x));
    let sa = a.map(|x| ar.mul(s, x));
    let mut m = [[c; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            let outer = ar.mul(ka[i], a[j]);
            *x = if i == j { ar.add(outer, c) } else { outer };
        }
    }
    // + s [a]×: [[0, −a_z, a_y], [a_z, 0, −a_x], [−a_y, a_x, 0]].
    m[0][1] = ar.sub(m[0][1], sa[2]);
    m[1][0] = ar.add(m[1][0], sa[2]);
    m[0][2] = ar.add(m[0][2], sa[1]);
    m[2][0] = ar.sub(m[2][0], sa[1]);
    m[1][2] = ar.sub(m[1][2], sa[0]);
    m[2][1] = ar.add(m[2][1], sa[0]);
    m
}

/// The letters, tensor letters and scalars that `forms` and the `axes` need; a joint letter
/// (w_J in a form before the substitution) needs what its substitution holds instead.
pub fn needs(
    forms: &[&VPoly],
    axes: &[Letter],
    joints: &Joints,
) -> (BTreeSet<Letter>, BTreeSet<TensorLetter>, BTreeSet<ScalarId>) {
    let (mut letters, tensors, mut scalars) = direct(forms, axes);
    let joint: Vec<Letter> = letters
        .iter()
        .copied()
        .filter(|l| joints.substitutions.contains_key(l))
        .collect();
    for l in joint {
        letters.remove(&l);
        let p = &joints.substitutions[&l];
        letters.extend(p.letters());
        scalars.extend(p.scalar_symbols());
    }
    (letters, tensors, scalars)
}

/// The letters, tensor letters and scalars that occur in `forms` and the `axes`.
fn direct(
    forms: &[&VPoly],
    axes: &[Letter],
) -> (BTreeSet<Letter>, BTreeSet<TensorLetter>, BTreeSet<ScalarId>) {
    let mut letters: BTreeSet<Letter> = axes.iter().copied().collect();
    let mut tensors = BTreeSet::new();
    let mut scalars = BTreeSet::new();
    for f in forms {
        for l in f.letters() {
            match l.application() {
                Some((t, v)) => {
                    tensors.insert(t);
                    letters.insert(v);
                }
                None => {
                    letters.insert(l);
                }
            }
        }
        tensors.extend(f.tensor_letters());
        for t in f.terms.keys() {
            for factor in &t.scalar {
                if let SFactor::Sym(s) = factor {
                    scalars.insert(*s);
                }
            }
        }
    }
    (letters, tensors, scalars)
}

/// The values in the common basis of every letter, tensor and scalar `forms` and `axes` take.
pub fn values<A: Arith>(
    ar: &mut A,
    model: &Model,
    joints: &Joints,
    forms: &[&VPoly],
    axes: &[Letter],
) -> Values<A::S> {
    let (letters, tensors, scalars) = needs(forms, axes, joints);
    let mut frames = Frames::<A> {
        joints,
        model,
        rotations: BTreeMap::new(),
    };
    let s = &model.symbols;
    let mut out = Values {
        vectors: BTreeMap::new(),
        tensors: BTreeMap::new(),
        scalars: BTreeMap::new(),
    };
    for sc in scalars {
        let v = match joints.constants.scalars.get(&sc) {
            Some(q) => ar.constant(*q),
            None => ar.scalar(sc),
        };
        out.scalars.insert(sc, v);
    }
    for l in letters {
        let sym = s.vector(l.vector());
        let local: [A::S; 3] = match joints.constants.vectors.get(&l.vector()) {
            Some(v) => v.map(|q| ar.constant(q)),
            None => [0, 1, 2].map(|i| ar.vector(l, i)),
        };
        // A moving vector (the floating base's velocity and rates) is given in the common basis.
        let value = if sym.motion == Motion::Moves || sym.angular {
            local
        } else {
            match frames.rotation(ar, sym.home) {
                Some(r) => mat_vec(ar, &r, &local),
                None => local,
            }
        };
        out.vectors.insert(l, value);
    }
    for t in tensors {
        let sym = s.tensor(t.tensor());
        let local: Mat<A::S> = match joints.constants.tensors.get(&t.tensor()) {
            Some(m) => constant_mat(ar, m),
            None => {
                [0u8, 1, 2].map(|i| [0u8, 1, 2].map(|j| ar.tensor(t.tensor(), i.min(j), i.max(j))))
            }
        };
        let value = match frames.rotation(ar, sym.home) {
            None => local,
            Some(r) => {
                // R T Rᵀ, symmetric: the upper triangle computed, the lower its mirror.
                let rt = mat_mul(ar, &r, &local);
                let mut m = local;
                for i in 0..3 {
                    for j in i..3 {
                        let p0 = ar.mul(rt[i][0], r[j][0]);
                        let p1 = ar.mul(rt[i][1], r[j][1]);
                        let p2 = ar.mul(rt[i][2], r[j][2]);
                        let s01 = ar.add(p0, p1);
                        m[i][j] = ar.add(s01, p2);
                        m[j][i] = m[i][j];
                    }
                }
                m
            }
        };
        out.tensors.insert(t, value);
    }
    // The joint letters of a form before the substitution, each once: w_J = q̇_J a_J, ...
    let (direct_letters, _, _) = direct(forms, axes);
    for l in direct_letters {
        let Some(p) = joints.substitutions.get(&l) else {
            continue;
        };
        let mut sum: Option<[A::S; 3]> = None;
        for (t, q) in &p.terms {
            let v = out.vectors[&t.word[0]];
            let mut k: Option<A::S> = (*q != Q::one()).then(|| ar.constant(*q));
            for f in &t.scalar {
                let SFactor::Sym(sc) = f else {
                    unreachable!("a substitution's scalars are joint coordinates")
                };
                let x = out.scalars[sc];
                k = Some(match k {
                    None => x,
                    Some(k) => ar.mul(k, x),
                });
            }
            let term = match k {
                None => v,
                Some(k) => v.map(|c| ar.mul(k, c)),
            };
            sum = Some(match sum {
                None => term,
                Some(s) => [0, 1, 2].map(|i| ar.add(s[i], term[i])),
            });
        }
        if let Some(v) = sum {
            out.vectors.insert(l, v);
        }
    }
    out
}

/// The inputs of a jointed form, by name, and what shape each is: the joint coordinates it
/// takes (the angles every rotation it needs turns by among them), the constants the model keeps
/// as symbols, and the floating base's motion.
pub fn input_names(
    model: &Model,
    joints: &Joints,
    forms: &[&VPoly],
    axes: &[Letter],
) -> Vec<(String, Shape)> {
    let mut rec = Recorder::default();
    values(&mut rec, model, joints, forms, axes);
    let s = &model.symbols;
    let mut out = Vec::new();
    let mut seen = BTreeSet::new();
    let mut push = |name: String, shape: Shape| {
        if seen.insert(name.clone()) {
            out.push((name, shape));
        }
    };
    let rotations = joints.rotation_names();
    for r in &rec.rotations {
        push(rotations[*r as usize].clone(), Shape::Matrix);
    }
    for sc in &rec.scalars {
        push(s.scalars[sc.0 as usize].name.clone(), Shape::Scalar);
    }
    for l in &rec.vectors {
        push(s.letter_name(*l), Shape::Vector);
    }
    for t in &rec.tensors {
        push(s.tensor(*t).name.clone(), Shape::Matrix);
    }
    out
}

/// The shape of a jointed kernel's input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A number.
    Scalar,
    /// `[x, y, z]`.
    Vector,
    /// Three rows.
    Matrix,
}

/// An arithmetic that only records which inputs are read.
#[derive(Default)]
struct Recorder {
    scalars: BTreeSet<ScalarId>,
    vectors: BTreeSet<Letter>,
    tensors: BTreeSet<TensorId>,
    rotations: BTreeSet<u32>,
}

impl Arith for Recorder {
    type S = ();
    fn constant(&mut self, _: Q) {}
    fn add(&mut self, _: (), _: ()) {}
    fn sub(&mut self, _: (), _: ()) {}
    fn mul(&mut self, _: (), _: ()) {}
    fn sin(&mut self, _: ()) {}
    fn cos(&mut self, _: ()) {}
    fn scalar(&mut self, s: ScalarId) {
        self.scalars.insert(s);
    }
    fn vector(&mut self, l: Letter, _: u8) {
        self.vectors.insert(l);
    }
    fn tensor(&mut self, t: TensorId, _: u8, _: u8) {
        self.tensors.insert(t);
    }
    fn rotation(&mut self, index: u32, _: u8, _: u8) {
        self.rotations.insert(index);
    }
}

/// The interpreter's arithmetic: `f64`, with the inputs by name.
pub struct Numeric<'a> {
    /// The model, for the inputs' names.
    pub model: &'a Model,
    /// The inputs: scalars, vectors `[x, y, z]` and matrices as rows.
    pub inputs: &'a BTreeMap<String, crate::eval::Value>,
    /// The first input that was missing or of the wrong shape, if any.
    pub missing: Option<String>,
}

impl Numeric<'_> {
    fn get(&mut self, name: &str) -> Option<crate::eval::Value> {
        let v = self.inputs.get(name).copied();
        if v.is_none() && self.missing.is_none() {
            self.missing = Some(name.to_owned());
        }
        v
    }
}

impl Arith for Numeric<'_> {
    type S = f64;
    fn constant(&mut self, q: Q) -> f64 {
        to_f64(&q)
    }
    fn add(&mut self, a: f64, b: f64) -> f64 {
        a + b
    }
    fn sub(&mut self, a: f64, b: f64) -> f64 {
        a - b
    }
    fn mul(&mut self, a: f64, b: f64) -> f64 {
        a * b
    }
    fn sin(&mut self, a: f64) -> f64 {
        a.sin()
    }
    fn cos(&mut self, a: f64) -> f64 {
        a.cos()
    }
    fn scalar(&mut self, s: ScalarId) -> f64 {
        let name = self.model.symbols.scalars[s.0 as usize].name.clone();
        match self.get(&name) {
            Some(crate::eval::Value::Scalar(x)) => x,
            _ => f64::NAN,
        }
    }
    fn vector(&mut self, l: Letter, i: u8) -> f64 {
        let name = self.model.symbols.letter_name(l);
        match self.get(&name) {
            Some(crate::eval::Value::Vector(v)) => v[i as usize],
            _ => f64::NAN,
        }
    }
    fn tensor(&mut self, t: TensorId, i: u8, j: u8) -> f64 {
        let name = self.model.symbols.tensor(t).name.clone();
        match self.get(&name) {
            Some(crate::eval::Value::Tensor(m)) => m[i as usize][j as usize],
            _ => f64::NAN,
        }
    }
    fn rotation(&mut self, index: u32, i: u8, j: u8) -> f64 {
        let names = self
            .model
            .joints
            .as_ref()
            .map(|j| j.rotation_names())
            .unwrap_or_default();
        let Some(name) = names.get(index as usize) else {
            return f64::NAN;
        };
        match self.get(name) {
            Some(crate::eval::Value::Tensor(m)) => m[i as usize][j as usize],
            _ => f64::NAN,
        }
    }
}

/// The numeric value of a jointed form and axis: axis · form, in the common basis.
pub fn project(values: &Values<f64>, axis: Letter, form: &VPoly) -> f64 {
    let assignment = crate::eval::Assignment::<f64> {
        vectors: values
            .vectors
            .iter()
            .map(|(l, v)| (*l, nalgebra::Vector3::from(*v)))
            .collect(),
        scalars: values.scalars.clone(),
        tensors: values
            .tensors
            .iter()
            .map(|(t, m)| (*t, nalgebra::Matrix3::from_fn(|i, j| m[i][j])))
            .collect(),
        recips: BTreeMap::new(),
    };
    let v = assignment.eval(form);
    let a = nalgebra::Vector3::from(values.vectors[&axis]);
    a.dot(&v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    // 1.5708 and 1.5707963 are the point: angles near π/2 as written, not π/2.
    #[allow(clippy::approx_constant)]
    #[test]
    fn quarter_turns_are_exact_and_other_angles_the_library_s() {
        assert_eq!(rpy_sin_cos(FRAC_PI_2), (1.0, 0.0));
        assert_eq!(rpy_sin_cos(-FRAC_PI_2), (-1.0, 0.0));
        assert_eq!(rpy_sin_cos(PI), (0.0, -1.0));
        assert_eq!(rpy_sin_cos(-PI), (0.0, -1.0));
        assert_eq!(rpy_sin_cos(3.0 * FRAC_PI_2), (-1.0, 0.0));
        assert_eq!(rpy_sin_cos(0.0), (0.0, 1.0));
        // π/2 written to 16 digits, two ulps from the nearest double.
        assert_eq!(
            rpy_sin_cos("1.570796326794897".parse().unwrap()),
            (1.0, 0.0)
        );
        // A tilt written as such, and any other angle, are the library's.
        for a in [1.5708, 1.5707963, 0.3, -2.0, 1e-9, 100.0] {
            assert_eq!(rpy_sin_cos(a), a.sin_cos(), "{a}");
        }
    }

    #[test]
    fn a_quarter_turn_about_x_is_the_exact_matrix() {
        let q = |x: i64| Q::from_integer(x.into());
        let m = rpy_matrix(&[to_q(FRAC_PI_2), Q::zero(), Q::zero()]);
        assert_eq!(
            m,
            [[q(1), q(0), q(0)], [q(0), q(0), q(-1)], [q(0), q(1), q(0)]]
        );
    }
}
