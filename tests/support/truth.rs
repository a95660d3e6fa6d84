//! Independent numeric ground truth for the local-derivative kinematics.
//!
//! Nothing here reasons symbolically or uses the transport theorem. A [`Scenario`] draws
//! explicit trajectories — every frame's orientation relative to its parent is
//! `Rz(a(t)) Ry(b(t)) Rx(c(t))` with random cubic angles, every vector has random constant or
//! cubic components in its home frame — and carries them as truncated Taylor series in `t`
//! around `t = 0`. Products of truncated series are exact up to the truncation order, so every
//! derivative read off at `t = 0` is exact up to rounding; no step size is involved.
//!
//! Naming follows the project's notation: for a vector `v` at home in frame `H`, `dH_v` is its
//! first local derivative in `H` (the rate of change seen from `H`), `dHdH_v` the second, and so
//! on; everything is expressed in the world (root) basis.
//!
//! The `tests` module at the bottom proves the Taylor route against plain `f64` evaluations
//! (central finite differences) and against closed forms that share no code with it.

#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::ops::{Add, Mul, Neg, Sub};

/// Highest power of `t` kept in every series.
///
/// The deepest use inside a scenario is the third local derivative of an angular velocity:
/// one order is spent differentiating the rotation to get `w`, three more on the local
/// derivative, so 4 would do. 6 leaves room for world derivatives of vectors up to order 6.
pub const ORDER: usize = 6;

/// How many local-derivative orders [`Scenario::inputs`] publishes (`dH_v`, `dHdH_v`, `dHdHdH_v`).
pub const LOCAL_ORDERS: usize = 3;

/// A power series in `t` truncated after `t^ORDER`.
///
/// Coefficient `k` is `f^(k)(0) / k!`. Differentiating shifts the coefficients down and loses
/// the top one, so the series also records up to which coefficient it is still exact; reading
/// a derivative beyond that panics instead of silently returning a truncation artefact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Taylor {
    c: [f64; ORDER + 1],
    /// Coefficients `0..=exact` are exact.
    exact: usize,
}

impl Taylor {
    /// The constant `x`.
    pub fn constant(x: f64) -> Self {
        Self::from_coeffs(&[x])
    }

    /// The series of `t0 + t`, i.e. time itself expanded around `t0`.
    pub fn time(t0: f64) -> Self {
        Self::from_coeffs(&[t0, 1.0])
    }

    /// The polynomial `coeffs[0] + coeffs[1] t + ...`; it is exact at every order kept.
    pub fn from_coeffs(coeffs: &[f64]) -> Self {
        assert!(coeffs.len() <= ORDER + 1, "polynomial degree exceeds ORDER");
        let mut c = [0.0; ORDER + 1];
        c[..coeffs.len()].copy_from_slice(coeffs);
        Self { c, exact: ORDER }
    }

    /// Coefficient of `t^k`.
    pub fn coeff(&self, k: usize) -> f64 {
        self.c[k]
    }

    /// The value at `t = 0`.
    pub fn value(&self) -> f64 {
        self.c[0]
    }

    /// `d/dt` of the series; exact through one order less.
    pub fn derivative(&self) -> Self {
        assert!(
            self.exact >= 1,
            "differentiated beyond the exact orders of the series"
        );
        let mut c = [0.0; ORDER + 1];
        for (k, ck) in c.iter_mut().enumerate().take(ORDER) {
            *ck = (k + 1) as f64 * self.c[k + 1];
        }
        Self {
            c,
            exact: self.exact - 1,
        }
    }

    /// `f^(n)(0)`.
    pub fn nth_derivative(&self, n: usize) -> f64 {
        (0..n).fold(*self, |f, _| f.derivative()).value()
    }

    /// `(sin f, cos f)` by the recurrences that follow from `s' = c f'` and `c' = -s f'`:
    /// `k s_k = sum_j j f_j c_(k-j)` and `k c_k = -sum_j j f_j s_(k-j)`.
    pub fn sin_cos(&self) -> (Self, Self) {
        let mut s = [0.0; ORDER + 1];
        let mut c = [0.0; ORDER + 1];
        (s[0], c[0]) = self.c[0].sin_cos();
        for k in 1..=ORDER {
            let (mut sk, mut ck) = (0.0, 0.0);
            for j in 1..=k {
                let jf = j as f64 * self.c[j];
                sk += jf * c[k - j];
                ck -= jf * s[k - j];
            }
            s[k] = sk / k as f64;
            c[k] = ck / k as f64;
        }
        let exact = self.exact;
        (Self { c: s, exact }, Self { c, exact })
    }

    /// `sin f`.
    pub fn sin(&self) -> Self {
        self.sin_cos().0
    }

    /// `cos f`.
    pub fn cos(&self) -> Self {
        self.sin_cos().1
    }
}

impl Add for Taylor {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        Self {
            c: std::array::from_fn(|k| self.c[k] + rhs.c[k]),
            exact: self.exact.min(rhs.exact),
        }
    }
}

impl Sub for Taylor {
    type Output = Self;
    fn sub(self, rhs: Self) -> Self {
        self + (-rhs)
    }
}

impl Neg for Taylor {
    type Output = Self;
    fn neg(self) -> Self {
        self * -1.0
    }
}

impl Mul<f64> for Taylor {
    type Output = Self;
    fn mul(self, rhs: f64) -> Self {
        Self {
            c: self.c.map(|ck| ck * rhs),
            exact: self.exact,
        }
    }
}

impl Mul for Taylor {
    type Output = Self;
    /// Cauchy product; coefficient `k` only needs coefficients `<= k`, so nothing kept is lost.
    fn mul(self, rhs: Self) -> Self {
        Self {
            c: std::array::from_fn(|k| (0..=k).map(|j| self.c[j] * rhs.c[k - j]).sum()),
            exact: self.exact.min(rhs.exact),
        }
    }
}

/// A 3-vector of series: a time-dependent vector's components.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TVec3(pub [Taylor; 3]);

impl TVec3 {
    /// Component-wise `d/dt`.
    pub fn derivative(&self) -> Self {
        Self(self.0.map(|x| x.derivative()))
    }

    /// The value at `t = 0`.
    pub fn value(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.0[i].value())
    }

    /// Component-wise `d^n/dt^n` at `t = 0`.
    pub fn nth_derivative(&self, n: usize) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.0[i].nth_derivative(n))
    }
}

impl Add for TVec3 {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        Self(std::array::from_fn(|i| self.0[i] + rhs.0[i]))
    }
}

/// A 3x3 matrix of series (row-major): a time-dependent rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TMat3(pub [[Taylor; 3]; 3]);

impl TMat3 {
    /// The identity matrix.
    pub fn identity() -> Self {
        Self(std::array::from_fn(|i| {
            std::array::from_fn(|j| Taylor::constant(if i == j { 1.0 } else { 0.0 }))
        }))
    }

    /// Rotation about the axis `axis` (0 = x, 1 = y, 2 = z) by `angle`.
    fn axis_rotation(axis: usize, angle: Taylor) -> Self {
        let (s, c) = angle.sin_cos();
        // The plane of the rotation, in the right-handed cyclic order (y, z), (z, x), (x, y).
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut m = Self::identity();
        m.0[i][i] = c;
        m.0[j][j] = c;
        m.0[i][j] = -s;
        m.0[j][i] = s;
        m
    }

    /// `Rx(angle)`.
    pub fn rot_x(angle: Taylor) -> Self {
        Self::axis_rotation(0, angle)
    }

    /// `Ry(angle)`.
    pub fn rot_y(angle: Taylor) -> Self {
        Self::axis_rotation(1, angle)
    }

    /// `Rz(angle)`.
    pub fn rot_z(angle: Taylor) -> Self {
        Self::axis_rotation(2, angle)
    }

    /// The transpose.
    pub fn transpose(&self) -> Self {
        Self(std::array::from_fn(|i| {
            std::array::from_fn(|j| self.0[j][i])
        }))
    }

    /// Element-wise `d/dt`.
    pub fn derivative(&self) -> Self {
        Self(self.0.map(|row| row.map(|x| x.derivative())))
    }

    /// The value at `t = 0`.
    pub fn value(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.0[i][j].value())
    }

    /// `vee` of the antisymmetric part: the `w` with `[w]x = (S - S^T) / 2`.
    ///
    /// `dR/dt R^T` is skew only up to rounding; averaging both off-diagonal entries keeps that
    /// rounding symmetric instead of favouring one triangle.
    pub fn vee(&self) -> TVec3 {
        let m = &self.0;
        TVec3([
            (m[2][1] - m[1][2]) * 0.5,
            (m[0][2] - m[2][0]) * 0.5,
            (m[1][0] - m[0][1]) * 0.5,
        ])
    }
}

impl Mul for TMat3 {
    type Output = Self;
    fn mul(self, rhs: Self) -> Self {
        Self(std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                self.0[i][0] * rhs.0[0][j] + self.0[i][1] * rhs.0[1][j] + self.0[i][2] * rhs.0[2][j]
            })
        }))
    }
}

impl Mul<TVec3> for TMat3 {
    type Output = TVec3;
    fn mul(self, rhs: TVec3) -> TVec3 {
        TVec3(std::array::from_fn(|i| {
            self.0[i][0] * rhs.0[0] + self.0[i][1] * rhs.0[1] + self.0[i][2] * rhs.0[2]
        }))
    }
}

/// A cubic `c0 + c1 t + c2 t^2 + c3 t^3`: one random angle or vector component.
#[derive(Clone, Copy, Debug)]
struct Cubic([f64; 4]);

impl Cubic {
    /// Constant term in `[-constant_range, constant_range]`; the others in `[-1, 1]` when
    /// `moving`, exactly zero otherwise (so a frozen or fixed quantity is exactly constant).
    fn random(rng: &mut impl Rng, moving: bool, constant_range: f64) -> Self {
        let mut c = [0.0; 4];
        c[0] = rng.random_range(-constant_range..=constant_range);
        if moving {
            for ck in &mut c[1..] {
                *ck = rng.random_range(-1.0..=1.0);
            }
        }
        Self(c)
    }

    fn random3(rng: &mut impl Rng, moving: bool, constant_range: f64) -> [Self; 3] {
        [(); 3].map(|()| Self::random(rng, moving, constant_range))
    }

    fn series(&self) -> Taylor {
        Taylor::from_coeffs(&self.0)
    }
}

/// One frame of the tree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FrameSpec {
    /// The frame's name as it appears in derivative names (`"A"`, `"0"`, `"1"`).
    pub name: String,
    /// Index of the parent frame; `None` only for the root, which must be frame 0.
    pub parent: Option<usize>,
    /// Name of the angular velocity of this frame relative to its parent; unused for the root.
    pub omega: String,
}

impl FrameSpec {
    /// The root (inertial) frame.
    pub fn root(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            parent: None,
            omega: String::new(),
        }
    }

    /// A frame turning with angular velocity `omega` relative to frame `parent`.
    pub fn child(name: &str, parent: usize, omega: &str) -> Self {
        Self {
            name: name.to_owned(),
            parent: Some(parent),
            omega: omega.to_owned(),
        }
    }
}

/// One vector of the scenario.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VectorSpec {
    pub name: String,
    /// Index of the home frame, in which the components are given.
    pub home: usize,
    /// Whether the components in the home frame change with time.
    pub moving: bool,
}

impl VectorSpec {
    pub fn new(name: &str, home: usize, moving: bool) -> Self {
        Self {
            name: name.to_owned(),
            home,
            moving,
        }
    }
}

/// The name of the `n`-th local derivative of `name` in `frame`: `d1d1_p_O1M` for
/// `(frame "1", n = 2, "p_O1M")`.
pub fn local_name(frame: &str, n: usize, name: &str) -> String {
    format!("{}_{name}", format!("d{frame}").repeat(n))
}

/// Random trajectories of a frame tree and its vectors, as Taylor series around `t = 0`.
#[derive(Clone, Debug)]
pub struct Scenario {
    frames: Vec<FrameSpec>,
    vectors: Vec<VectorSpec>,
    /// `[a, b, c]` of `R_rel = Rz(a) Ry(b) Rx(c)` per frame; `None` for the root.
    angles: Vec<Option<[Cubic; 3]>>,
    /// Components of each vector in its home frame.
    components: Vec<[Cubic; 3]>,
    /// World orientation `R_k(t)` of each frame.
    rotations: Vec<TMat3>,
    /// World-basis series of every vector and every relative angular velocity, by name.
    world: BTreeMap<String, TVec3>,
    inputs: BTreeMap<String, Vector3<f64>>,
}

impl Scenario {
    /// Random trajectories; `frozen` lists non-root frames whose rotation relative to the parent
    /// is constant in time (their angular velocity and its derivatives are exactly zero).
    ///
    /// Frame 0 must be the root and every parent must come before its children. Frame, vector
    /// and angular-velocity names must be unique.
    pub fn random(
        frames: &[FrameSpec],
        vectors: &[VectorSpec],
        frozen: &[usize],
        rng: &mut impl Rng,
    ) -> Scenario {
        assert!(
            frames.first().is_some_and(|f| f.parent.is_none()),
            "frame 0 must be the root"
        );
        for (k, f) in frames.iter().enumerate().skip(1) {
            let parent = f.parent.expect("only frame 0 may be a root");
            assert!(parent < k, "frame {} must come after its parent", f.name);
        }
        for &k in frozen {
            assert!(
                (1..frames.len()).contains(&k),
                "frozen frame {k} is not a non-root frame"
            );
        }
        for v in vectors {
            assert!(
                v.home < frames.len(),
                "vector {} has no home frame {}",
                v.name,
                v.home
            );
        }
        let mut names: Vec<&str> = vectors.iter().map(|v| v.name.as_str()).collect();
        names.extend(frames.iter().skip(1).map(|f| f.omega.as_str()));
        let mut frame_names: Vec<&str> = frames.iter().map(|f| f.name.as_str()).collect();
        for list in [&mut names, &mut frame_names] {
            let count = list.len();
            list.sort_unstable();
            list.dedup();
            assert_eq!(list.len(), count, "names must be unique");
        }

        let mut angles = Vec::with_capacity(frames.len());
        let mut rotations: Vec<TMat3> = Vec::with_capacity(frames.len());
        let mut world = BTreeMap::new();
        for (k, f) in frames.iter().enumerate() {
            let Some(parent) = f.parent else {
                angles.push(None);
                rotations.push(TMat3::identity());
                continue;
            };
            let abc = Cubic::random3(rng, !frozen.contains(&k), PI);
            let [a, b, c] = abc.map(|x| x.series());
            let rel = TMat3::rot_z(a) * TMat3::rot_y(b) * TMat3::rot_x(c);
            // Spatial angular velocity of the relative rotation (in the parent basis), then
            // taken to the world basis; the unit tests confirm these add up along the tree.
            let w = rotations[parent] * (rel.derivative() * rel.transpose()).vee();
            world.insert(f.omega.clone(), w);
            rotations.push(rotations[parent] * rel);
            angles.push(Some(abc));
        }

        let mut components = Vec::with_capacity(vectors.len());
        for v in vectors {
            let c = Cubic::random3(rng, v.moving, 1.0);
            world.insert(
                v.name.clone(),
                rotations[v.home] * TVec3(c.map(|x| x.series())),
            );
            components.push(c);
        }

        let mut s = Scenario {
            frames: frames.to_vec(),
            vectors: vectors.to_vec(),
            angles,
            components,
            rotations,
            world,
            inputs: BTreeMap::new(),
        };
        s.inputs = s.compute_inputs();
        s
    }

    fn compute_inputs(&self) -> BTreeMap<String, Vector3<f64>> {
        let mut inputs = BTreeMap::new();
        for (v, c) in self.vectors.iter().zip(&self.components) {
            inputs.insert(v.name.clone(), self.world[&v.name].value());
            // Straight from the components in the home frame, R_H(0) c^(n)(0): a fixed vector's
            // local derivatives are then exactly zero, not rounding noise from R_H^T R_H.
            let r0 = self.rotation(v.home);
            let home = &self.frames[v.home].name;
            let mut d = TVec3(c.map(|x| x.series()));
            for n in 1..=LOCAL_ORDERS {
                d = d.derivative();
                inputs.insert(local_name(home, n, &v.name), r0 * d.value());
            }
        }
        for (k, f) in self.frames.iter().enumerate().skip(1) {
            inputs.insert(f.omega.clone(), self.world[&f.omega].value());
            // An angular velocity's home is the frame it belongs to.
            for n in 1..=LOCAL_ORDERS {
                inputs.insert(
                    local_name(&f.name, n, &f.omega),
                    self.local_derivative(&f.omega, k, n),
                );
            }
        }
        inputs
    }

    /// The inputs at `t = 0`, every vector in the world (root) basis: for each vector `v` at
    /// home in `H`, `v` and its local derivatives `dH_v`, `dHdH_v`, `dHdHdH_v`; for each
    /// non-root frame `k` turning with `w` relative to its parent, `w` and `dk_w`, `dkdk_w`,
    /// `dkdkdk_w`.
    pub fn inputs(&self) -> &BTreeMap<String, Vector3<f64>> {
        &self.inputs
    }

    /// Index of the frame called `name`.
    pub fn frame_index(&self, name: &str) -> usize {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .unwrap_or_else(|| panic!("no frame {name}"))
    }

    /// World orientation `R_k(0)` of frame `k`: its columns are the frame's axes in the world.
    pub fn rotation(&self, k: usize) -> Matrix3<f64> {
        self.rotations[k].value()
    }

    /// World orientation `R_k(t)` of frame `k` as series: what a tensor at home in `k` needs to
    /// be taken to the world basis (`R_k T_k R_k^T`).
    pub fn rotation_series(&self, k: usize) -> &TMat3 {
        &self.rotations[k]
    }

    fn series(&self, name: &str) -> &TVec3 {
        self.world
            .get(name)
            .unwrap_or_else(|| panic!("no vector or angular velocity {name}"))
    }

    /// `d^n/dt^n` at `t = 0` of the world vector (or angular velocity) `name`, seen from the
    /// root frame: the plain time derivative of its world components.
    pub fn world_derivative(&self, name: &str, n: usize) -> Vector3<f64> {
        self.series(name).nth_derivative(n)
    }

    /// The `n`-th local derivative at `t = 0` of `name` seen from frame `frame`, in the world
    /// basis: `R_f(0) d^n/dt^n (R_f(t)^T x(t))`, from the series of the whole product.
    pub fn local_derivative(&self, name: &str, frame: usize, n: usize) -> Vector3<f64> {
        let r = &self.rotations[frame];
        r.value() * (r.transpose() * *self.series(name)).nth_derivative(n)
    }
}

/// The frames of a mobile platform with an `n`-link manipulator: `A` (inertial), `0` turning
/// `Omega` in `A`, and `1..=n`, frame `k` turning `wk` in frame `k-1`.
///
/// Indices: `A` is 0, frame `"k"` is `k + 1`.
pub fn chain_frames(n: usize) -> Vec<FrameSpec> {
    let mut frames = vec![FrameSpec::root("A"), FrameSpec::child("0", 0, "Omega")];
    for k in 1..=n {
        frames.push(FrameSpec::child(&k.to_string(), k, &format!("w{k}")));
    }
    frames
}

/// The vectors of the chain from the platform origin to the end effector `j`: `p_OO1` moving in
/// `0`, `p_O{k}O{k+1}` fixed in `k` for `k = 1..n-1`, and `p_O{n}j` fixed in `n`.
pub fn chain_vectors(n: usize) -> Vec<VectorSpec> {
    let mut vectors = vec![VectorSpec::new("p_OO1", 1, true)];
    for k in 1..n {
        vectors.push(VectorSpec::new(&format!("p_O{k}O{}", k + 1), k + 1, false));
    }
    vectors.push(VectorSpec::new(&format!("p_O{n}j"), n + 1, false));
    vectors
}

/// Second world derivative of the sum of the chain vectors: the acceleration of the end
/// effector relative to the platform origin, seen from `A`.
pub fn truth_chain(s: &Scenario, n: usize) -> Vector3<f64> {
    let names: Vec<String> = chain_vectors(n).into_iter().map(|v| v.name).collect();
    second_derivative_of_sum(s, names.iter().map(String::as_str))
}

/// The frames of the paper: `A`, `0` (`Omega`), `1` .. `4` (`w1` .. `w4`); see [`chain_frames`].
pub fn paper_frames() -> Vec<FrameSpec> {
    chain_frames(4)
}

/// The vectors of the paper, with their homes in [`paper_frames`] indexing.
pub fn paper_vectors() -> Vec<VectorSpec> {
    const A: usize = 0;
    const F0: usize = 1;
    const F1: usize = 2;
    const F2: usize = 3;
    const F3: usize = 4;
    const F4: usize = 5;
    vec![
        VectorSpec::new("p_CO1", F0, false),
        VectorSpec::new("p_O1M", F1, true),
        VectorSpec::new("p_OO1", F0, true),
        VectorSpec::new("p_OC", F0, true),
        VectorSpec::new("p_O1O2", F1, false),
        VectorSpec::new("p_O2O3", F2, false),
        VectorSpec::new("p_O3O4", F3, false),
        VectorSpec::new("p_O4j", F4, false),
        VectorSpec::new("p_O1j", F1, true),
        VectorSpec::new("v0", A, true),
    ]
}

/// A random paper scenario. With `fixed_manipulator`, frames `1..4` are frozen relative to
/// their parents, every vector at home in them is fixed there, and `p_OO1` and `p_OC` are fixed
/// in `0` (the system centre of mass does not move in the platform).
pub fn paper_scenario(fixed_manipulator: bool, rng: &mut impl Rng) -> Scenario {
    let frames = paper_frames();
    let mut vectors = paper_vectors();
    let frozen: Vec<usize> = if fixed_manipulator {
        (2..frames.len()).collect()
    } else {
        Vec::new()
    };
    for v in &mut vectors {
        if frozen.contains(&v.home) || (fixed_manipulator && ["p_OO1", "p_OC"].contains(&&*v.name))
        {
            v.moving = false;
        }
    }
    Scenario::random(&frames, &vectors, &frozen, rng)
}

fn second_derivative_of_sum<'a>(
    s: &Scenario,
    names: impl IntoIterator<Item = &'a str>,
) -> Vector3<f64> {
    names
        .into_iter()
        .map(|name| s.world_derivative(name, 2))
        .sum()
}

/// Eq. (7): `d^2/dt^2 (p_CO1 + p_O1M)` in the world.
pub fn truth_eq7(s: &Scenario) -> Vector3<f64> {
    second_derivative_of_sum(s, ["p_CO1", "p_O1M"])
}

/// Eq. (21): `d^2/dt^2 (p_OO1 + p_O1O2 + p_O2O3 + p_O3O4 + p_O4j)` in the world.
pub fn truth_eq21(s: &Scenario) -> Vector3<f64> {
    second_derivative_of_sum(s, ["p_OO1", "p_O1O2", "p_O2O3", "p_O3O4", "p_O4j"])
}

/// Eq. (31): `dA_v0 + d^2/dt^2 (p_OC + p_CO1 + p_O1j)` in the world.
pub fn truth_eq31(s: &Scenario) -> Vector3<f64> {
    s.inputs()["dA_v0"] + second_derivative_of_sum(s, ["p_OC", "p_CO1", "p_O1j"])
}

/// `|a - b| / max(|b|, 1)`, with `b` the reference.
///
/// Relative error where the reference is large, absolute error where it is small: the
/// quantities here are of order one by construction, and some are exactly or nearly zero (a
/// frozen frame's `w`, a fixed manipulator's terms), where a pure relative error would divide
/// rounding noise by almost nothing and fail a correct result.
pub fn rel_err(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1.0)
}

impl TVec3 {
    /// `self × rhs`, component by component.
    pub fn cross(&self, rhs: &TVec3) -> TVec3 {
        let (a, b) = (&self.0, &rhs.0);
        TVec3([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }

    /// `self · rhs`.
    pub fn dot(&self, rhs: &TVec3) -> Taylor {
        self.0[0] * rhs.0[0] + self.0[1] * rhs.0[1] + self.0[2] * rhs.0[2]
    }

    /// `s · self` for a scalar series `s`.
    pub fn scale(&self, s: Taylor) -> TVec3 {
        TVec3(self.0.map(|x| s * x))
    }
}

/// A vector or scalar expression over the trajectories of a [`Scenario`], for
/// [`Scenario::eval_series`]. It has nothing of the engine: no letters, no canonical form, no
/// transport theorem, only the world series of the scenario's vectors and the definition of a
/// local derivative.
#[derive(Clone, Debug, PartialEq)]
pub enum TExpr {
    /// A vector or a relative angular velocity of the scenario, by name.
    Vector(String),
    /// A constant scalar.
    Constant(f64),
    /// A sum of operands of one kind (at least one).
    Sum(Vec<TExpr>),
    /// A product of two operands, at least one of them a scalar.
    Product(Box<TExpr>, Box<TExpr>),
    /// The cross product of two vectors.
    Cross(Box<TExpr>, Box<TExpr>),
    /// The dot product of two vectors.
    Dot(Box<TExpr>, Box<TExpr>),
    /// The `order`-th local derivative seen from frame `frame` (an index into the scenario's
    /// frames); a scalar's is its plain time derivative.
    Local {
        /// The frame the derivative is seen from.
        frame: usize,
        /// How many times to differentiate.
        order: usize,
        /// What is differentiated.
        expr: Box<TExpr>,
    },
}

/// The value of a [`TExpr`] as series in `t`: a vector (world basis) or a scalar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TValue {
    /// A time-dependent vector in the world basis.
    Vector(TVec3),
    /// A time-dependent scalar.
    Scalar(Taylor),
}

impl Scenario {
    /// The series of a vector expression, in the world basis; panics on a scalar one.
    ///
    /// A local derivative seen from frame `F` is computed from its definition,
    /// `R_F(t) d/dt (R_F(t)^T e(t))`, on the series of the whole operand: the components seen
    /// from `F` are differentiated and taken back to the world basis.
    pub fn eval_series(&self, e: &TExpr) -> TVec3 {
        match self.eval_value(e) {
            TValue::Vector(v) => v,
            TValue::Scalar(_) => panic!("eval_series of a scalar expression: {e:?}"),
        }
    }

    /// The series of a vector or scalar expression; see [`Scenario::eval_series`].
    pub fn eval_value(&self, e: &TExpr) -> TValue {
        match e {
            TExpr::Vector(name) => TValue::Vector(*self.series(name)),
            TExpr::Constant(x) => TValue::Scalar(Taylor::constant(*x)),
            TExpr::Sum(items) => {
                let mut values = items.iter().map(|i| self.eval_value(i));
                let first = values.next().expect("a sum has at least one operand");
                values.fold(first, |acc, v| match (acc, v) {
                    (TValue::Vector(a), TValue::Vector(b)) => TValue::Vector(a + b),
                    (TValue::Scalar(a), TValue::Scalar(b)) => TValue::Scalar(a + b),
                    _ => panic!("a sum of a vector and a scalar: {e:?}"),
                })
            }
            TExpr::Product(a, b) => match (self.eval_value(a), self.eval_value(b)) {
                (TValue::Scalar(s), TValue::Vector(v)) | (TValue::Vector(v), TValue::Scalar(s)) => {
                    TValue::Vector(v.scale(s))
                }
                (TValue::Scalar(s), TValue::Scalar(x)) => TValue::Scalar(s * x),
                _ => panic!("a product of two vectors: {e:?}"),
            },
            TExpr::Cross(a, b) => TValue::Vector(self.eval_series(a).cross(&self.eval_series(b))),
            TExpr::Dot(a, b) => TValue::Scalar(self.eval_series(a).dot(&self.eval_series(b))),
            TExpr::Local { frame, order, expr } => match self.eval_value(expr) {
                TValue::Vector(v) => {
                    let r = &self.rotations[*frame];
                    let seen = (0..*order).fold(r.transpose() * v, |x, _| x.derivative());
                    TValue::Vector(*r * seen)
                }
                TValue::Scalar(s) => TValue::Scalar((0..*order).fold(s, |x, _| x.derivative())),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use rand::rngs::StdRng;
    use rand::SeedableRng;

    const TOL: f64 = 1e-6;

    /// Reproducible scenarios: several seeds per check.
    fn rngs() -> impl Iterator<Item = StdRng> {
        (0..16).map(StdRng::seed_from_u64)
    }

    /// Every scenario shape the checks run on.
    fn scenarios() -> Vec<Scenario> {
        let mut out = Vec::new();
        for mut rng in rngs() {
            out.push(paper_scenario(false, &mut rng));
            out.push(paper_scenario(true, &mut rng));
            out.push(Scenario::random(
                &chain_frames(6),
                &chain_vectors(6),
                &[],
                &mut rng,
            ));
            // A branching tree with a frozen frame, to exercise more than chains.
            let frames = vec![
                FrameSpec::root("A"),
                FrameSpec::child("0", 0, "Omega"),
                FrameSpec::child("1", 1, "w1"),
                FrameSpec::child("2", 1, "w2"),
                FrameSpec::child("3", 3, "w3"),
            ];
            let vectors = vec![
                VectorSpec::new("a", 2, true),
                VectorSpec::new("b", 4, true),
                VectorSpec::new("c", 3, false),
                VectorSpec::new("v0", 0, true),
            ];
            out.push(Scenario::random(&frames, &vectors, &[3], &mut rng));
        }
        out
    }

    // Plain f64 evaluation of the same trajectories, sharing no code with the Taylor route:
    // nalgebra's rotations, f64 sin/cos, and Horner evaluation of the cubics.

    impl Cubic {
        fn eval(&self, t: f64) -> f64 {
            self.0.iter().rev().fold(0.0, |acc, c| acc * t + c)
        }

        fn eval_rate(&self, t: f64) -> f64 {
            self.0[1] + 2.0 * self.0[2] * t + 3.0 * self.0[3] * t * t
        }
    }

    fn parent_and_angles(s: &Scenario, k: usize) -> (usize, [Cubic; 3]) {
        (s.frames[k].parent.unwrap(), s.angles[k].unwrap())
    }

    /// `R_k(t)`; nalgebra's `from_euler_angles(roll, pitch, yaw)` is `Rz(yaw) Ry(pitch) Rx(roll)`.
    fn rotation_at(s: &Scenario, k: usize, t: f64) -> Matrix3<f64> {
        if k == 0 {
            return Matrix3::identity();
        }
        let (p, [a, b, c]) = parent_and_angles(s, k);
        rotation_at(s, p, t)
            * Rotation3::from_euler_angles(c.eval(t), b.eval(t), a.eval(t)).into_inner()
    }

    fn vector_index(s: &Scenario, name: &str) -> usize {
        s.vectors.iter().position(|v| v.name == name).unwrap()
    }

    fn world_vector_at(s: &Scenario, i: usize, t: f64) -> Vector3<f64> {
        let [x, y, z] = s.components[i];
        rotation_at(s, s.vectors[i].home, t) * Vector3::new(x.eval(t), y.eval(t), z.eval(t))
    }

    /// Relative angular velocity of frame `k` in the world basis from the Euler-angle rates:
    /// for `R = Rz(a) Ry(b) Rx(c)`, `dR R^T = [a' ez + b' Rz ey + c' Rz Ry ex]x`.
    fn omega_at(s: &Scenario, k: usize, t: f64) -> Vector3<f64> {
        let (p, [a, b, c]) = parent_and_angles(s, k);
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), a.eval(t));
        let rzy = rz * Rotation3::from_axis_angle(&Vector3::y_axis(), b.eval(t));
        rotation_at(s, p, t)
            * (Vector3::z() * a.eval_rate(t)
                + rz * Vector3::y() * b.eval_rate(t)
                + rzy * Vector3::x() * c.eval_rate(t))
    }

    /// `d^n f / dt^n` at 0 by central differences, Richardson-extrapolated (the central
    /// formulas' error is even in `h`) so the error is `O(h^4)`.
    fn fd<V>(f: impl Fn(f64) -> V, n: usize) -> V
    where
        V: Copy + Add<Output = V> + Sub<Output = V> + Mul<f64, Output = V>,
    {
        // Larger steps for higher orders keep rounding (~ eps / h^n) below the truncation error.
        let h = [0.0, 1e-3, 2e-3, 5e-3][n];
        let central = |h: f64| match n {
            1 => (f(h) - f(-h)) * (0.5 / h),
            2 => (f(h) - f(0.0) * 2.0 + f(-h)) * (1.0 / (h * h)),
            3 => (f(2.0 * h) - f(h) * 2.0 + f(-h) * 2.0 - f(-2.0 * h)) * (0.5 / h.powi(3)),
            _ => unreachable!("finite differences only up to order 3"),
        };
        (central(h / 2.0) * 4.0 - central(h)) * (1.0 / 3.0)
    }

    /// The path from the root to frame `k`, root excluded.
    fn path(s: &Scenario, mut k: usize) -> Vec<usize> {
        let mut out = Vec::new();
        while let Some(p) = s.frames[k].parent {
            out.push(k);
            k = p;
        }
        out
    }

    /// World angular velocity of frame `k` as the sum of the relative inputs along its path.
    fn omega_sum(s: &Scenario, k: usize) -> Vector3<f64> {
        path(s, k)
            .into_iter()
            .map(|j| s.inputs()[&s.frames[j].omega])
            .sum()
    }

    fn factorial(n: usize) -> f64 {
        (1..=n).map(|k| k as f64).product()
    }

    #[test]
    fn sin_cos_match_known_series_at_several_points() {
        for t0 in [0.0, 0.3, -1.2, 2.5] {
            let (s, c) = Taylor::time(t0).sin_cos();
            for k in 0..=ORDER {
                // sin^(k)(t0) = sin(t0 + k pi/2), cos^(k)(t0) = cos(t0 + k pi/2).
                let phase = t0 + k as f64 * PI / 2.0;
                assert!((s.coeff(k) - phase.sin() / factorial(k)).abs() < 1e-15);
                assert!((c.coeff(k) - phase.cos() / factorial(k)).abs() < 1e-15);
            }
            // d/dt sin = cos and d/dt cos = -sin, through every order the derivative keeps.
            let (ds, dc) = (s.derivative(), c.derivative());
            for k in 0..ORDER {
                assert!((ds.coeff(k) - c.coeff(k)).abs() < 1e-15);
                assert!((dc.coeff(k) + s.coeff(k)).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn product_is_the_truncated_polynomial_product() {
        let p = Taylor::from_coeffs(&[1.0, 2.0, -1.0, 0.5]);
        let q = Taylor::from_coeffs(&[-2.0, 0.0, 3.0, 1.0]);
        // (1 + 2t - t^2 + t^3/2)(-2 + 3t^2 + t^3), expanded by hand; the t^6 term is 1/2.
        let expected = [-2.0, -4.0, 5.0, 6.0, -1.0, 0.5, 0.5];
        let pq = p * q;
        for (k, e) in expected.iter().enumerate() {
            assert_eq!(pq.coeff(k), *e, "coefficient {k}");
        }
    }

    #[test]
    fn composite_series_match_finite_differences_at_several_points() {
        let p = [0.7, -0.4, 0.9, 0.2];
        let q = [-1.1, 0.6, -0.3, 0.8];
        let poly = |c: &[f64; 4], t: f64| c.iter().rev().fold(0.0, |acc, ck| acc * t + ck);
        let f = |t: f64| (poly(&p, t)).sin() * (poly(&q, t)).cos() + poly(&p, t) * poly(&q, t);
        for t0 in [0.0, 0.4, -0.8] {
            // The polynomials re-expanded around t0 by composing with the series of t0 + t.
            let t = Taylor::time(t0);
            let series = |c: &[f64; 4]| {
                c.iter().rev().fold(Taylor::constant(0.0), |acc, &ck| {
                    acc * t + Taylor::constant(ck)
                })
            };
            let (ps, qs) = (series(&p), series(&q));
            let fs = ps.sin() * qs.cos() + ps * qs;
            assert!((fs.value() - f(t0)).abs() < 1e-14);
            for n in 1..=3 {
                let numeric = fd(|h| f(t0 + h), n);
                let exact = fs.nth_derivative(n);
                assert!(
                    (exact - numeric).abs() < TOL * exact.abs().max(1.0),
                    "n = {n}, t0 = {t0}"
                );
            }
        }
    }

    #[test]
    #[should_panic(expected = "beyond the exact orders")]
    fn differentiating_past_the_truncation_panics() {
        Taylor::time(0.0).nth_derivative(ORDER + 1);
    }

    #[test]
    fn world_derivatives_match_finite_differences() {
        for s in scenarios() {
            for (i, v) in s.vectors.iter().enumerate() {
                assert!(rel_err(&s.inputs()[&v.name], &world_vector_at(&s, i, 0.0)) < 1e-14);
                for n in 1..=3 {
                    let numeric = fd(|t| world_vector_at(&s, i, t), n);
                    let exact = s.world_derivative(&v.name, n);
                    assert!(rel_err(&exact, &numeric) < TOL, "{} n = {n}", v.name);
                }
            }
        }
    }

    #[test]
    fn vector_local_derivatives_match_finite_differences() {
        for s in scenarios() {
            for (i, v) in s.vectors.iter().enumerate() {
                let h = v.home;
                let r0 = rotation_at(&s, h, 0.0);
                let in_home =
                    |t: f64| rotation_at(&s, h, t).transpose() * world_vector_at(&s, i, t);
                for n in 1..=LOCAL_ORDERS {
                    let input = s.inputs()[&local_name(&s.frames[h].name, n, &v.name)];
                    assert!(rel_err(&input, &(r0 * fd(in_home, n))) < TOL);
                    // The general series route through R_H^T v agrees with the direct one.
                    assert!(rel_err(&input, &s.local_derivative(&v.name, h, n)) < 1e-12);
                }
            }
        }
    }

    #[test]
    fn angular_velocity_matches_euler_rates_and_finite_differences() {
        for s in scenarios() {
            for (k, f) in s.frames.iter().enumerate().skip(1) {
                let w = s.inputs()[&f.omega];
                assert!(rel_err(&w, &omega_at(&s, k, 0.0)) < 1e-13, "{}", f.omega);
                let r0 = rotation_at(&s, k, 0.0);
                for n in 1..=LOCAL_ORDERS {
                    let in_own = |t: f64| rotation_at(&s, k, t).transpose() * omega_at(&s, k, t);
                    let input = s.inputs()[&local_name(&f.name, n, &f.omega)];
                    assert!(
                        rel_err(&input, &(r0 * fd(in_own, n))) < TOL,
                        "{} n = {n}",
                        f.omega
                    );
                }
            }
        }
    }

    #[test]
    fn world_angular_velocity_is_the_sum_along_the_path() {
        for s in scenarios() {
            for k in 1..s.frames.len() {
                let r = &s.rotations[k];
                let taylor = (r.derivative() * r.transpose()).vee().value();
                assert!(rel_err(&taylor, &omega_sum(&s, k)) < 1e-13);
                // The same from f64 rotations alone: vee(dR/dt R^T) by a central difference.
                let dr = fd(|t| rotation_at(&s, k, t), 1) * rotation_at(&s, k, 0.0).transpose();
                let numeric = Vector3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
                assert!(rel_err(&numeric, &omega_sum(&s, k)) < TOL);
            }
        }
    }

    #[test]
    fn angular_velocity_rate_is_the_same_from_parent_and_own_frame() {
        for s in scenarios() {
            for (k, f) in s.frames.iter().enumerate().skip(1) {
                let p = f.parent.unwrap();
                let from_parent = s.local_derivative(&f.omega, p, 1);
                let from_own = s.local_derivative(&f.omega, k, 1);
                assert!(rel_err(&from_parent, &from_own) < 1e-12, "{}", f.omega);
            }
        }
    }

    /// Not used to compute anything: confirms the published local derivatives and angular
    /// velocities are mutually consistent with the premise the engine builds on,
    /// `dA v = dH v + w_H x v`.
    #[test]
    fn inputs_obey_the_transport_theorem() {
        for s in scenarios() {
            for v in &s.vectors {
                let local = s.inputs()[&local_name(&s.frames[v.home].name, 1, &v.name)];
                let transported = local + omega_sum(&s, v.home).cross(&s.inputs()[&v.name]);
                assert!(rel_err(&s.world_derivative(&v.name, 1), &transported) < 1e-12);
            }
        }
    }

    #[test]
    fn frozen_frames_and_fixed_vectors_have_exactly_zero_rates() {
        let mut rng = StdRng::seed_from_u64(7);
        let s = paper_scenario(true, &mut rng);
        let zero = Vector3::zeros();
        for f in &s.frames[2..] {
            assert_eq!(s.inputs()[&f.omega], zero);
            for n in 1..=LOCAL_ORDERS {
                assert_eq!(s.inputs()[&local_name(&f.name, n, &f.omega)], zero);
            }
        }
        // The platform still turns.
        assert!(s.inputs()["Omega"].norm() > 0.0);
        for v in s.vectors.iter().filter(|v| !v.moving) {
            for n in 1..=LOCAL_ORDERS {
                assert_eq!(
                    s.inputs()[&local_name(&s.frames[v.home].name, n, &v.name)],
                    zero
                );
            }
        }
        let fixed: Vec<&str> = s
            .vectors
            .iter()
            .filter(|v| !v.moving)
            .map(|v| &*v.name)
            .collect();
        for name in ["p_CO1", "p_O1M", "p_OO1", "p_OC", "p_O4j", "p_O1j"] {
            assert!(fixed.contains(&name), "{name} should be fixed");
        }
        assert!(!fixed.contains(&"v0"));
    }

    #[test]
    fn paper_truths_match_finite_differences() {
        for mut rng in rngs() {
            for fixed in [false, true] {
                let s = paper_scenario(fixed, &mut rng);
                let sum_fd = |names: &[&str]| {
                    let idx: Vec<usize> = names.iter().map(|n| vector_index(&s, n)).collect();
                    fd(|t| idx.iter().map(|&i| world_vector_at(&s, i, t)).sum(), 2)
                };
                let eq7 = sum_fd(&["p_CO1", "p_O1M"]);
                let eq21 = sum_fd(&["p_OO1", "p_O1O2", "p_O2O3", "p_O3O4", "p_O4j"]);
                let v0 = vector_index(&s, "v0");
                let eq31 =
                    fd(|t| world_vector_at(&s, v0, t), 1) + sum_fd(&["p_OC", "p_CO1", "p_O1j"]);
                assert!(rel_err(&truth_eq7(&s), &eq7) < TOL);
                assert!(rel_err(&truth_eq21(&s), &eq21) < TOL);
                assert!(rel_err(&truth_eq31(&s), &eq31) < TOL);
                assert_eq!(truth_eq21(&s), truth_chain(&s, 4));
            }
        }
    }

    #[test]
    fn chain_names_and_truth() {
        let frames = chain_frames(3);
        let names: Vec<(&str, &str)> = frames.iter().map(|f| (&*f.name, &*f.omega)).collect();
        assert_eq!(
            names,
            [
                ("A", ""),
                ("0", "Omega"),
                ("1", "w1"),
                ("2", "w2"),
                ("3", "w3")
            ]
        );
        let vectors: Vec<String> = chain_vectors(3).into_iter().map(|v| v.name).collect();
        assert_eq!(vectors, ["p_OO1", "p_O1O2", "p_O2O3", "p_O3j"]);
        assert_eq!(paper_frames(), chain_frames(4));
        assert_eq!(local_name("1", 2, "p_O1M"), "d1d1_p_O1M");
        for mut rng in rngs() {
            for n in 1..=6 {
                let s = Scenario::random(&chain_frames(n), &chain_vectors(n), &[], &mut rng);
                let idx: Vec<usize> = (0..n + 1).collect();
                let numeric = fd(|t| idx.iter().map(|&i| world_vector_at(&s, i, t)).sum(), 2);
                assert!(rel_err(&truth_chain(&s, n), &numeric) < TOL, "n = {n}");
            }
        }
    }

    #[test]
    fn inputs_have_every_expected_name() {
        let mut rng = StdRng::seed_from_u64(3);
        let s = paper_scenario(false, &mut rng);
        for name in [
            "p_O1M",
            "d1_p_O1M",
            "d1d1_p_O1M",
            "d1d1d1_p_O1M",
            "d0d0_p_OO1",
            "dA_v0",
            "Omega",
            "d0_Omega",
            "d0d0_Omega",
            "w4",
            "d4_w4",
            "d4d4_w4",
        ] {
            assert!(s.inputs().contains_key(name), "{name}");
        }
        // Frames are found by name for the general local derivative.
        assert_eq!(s.rotation(s.frame_index("A")), Matrix3::identity());
        let from_one = s.local_derivative("p_O1M", s.frame_index("1"), 2);
        assert!(rel_err(&from_one, &s.inputs()["d1d1_p_O1M"]) < 1e-12);
        // Ten vectors and five angular velocities, each with three local derivatives.
        assert_eq!(s.inputs().len(), (10 + 5) * (1 + LOCAL_ORDERS));
    }

    /// The world series of the vector `name` at `t`, from the f64 route.
    fn world_at(s: &Scenario, name: &str, t: f64) -> Vector3<f64> {
        world_vector_at(s, vector_index(s, name), t)
    }

    #[test]
    fn expression_local_derivatives_match_finite_differences() {
        for s in scenarios() {
            let [a, b, c] = [0, 1, 2].map(|i| s.vectors[i].name.clone());
            // (a . b) (b x c) - c / 2, seen from every frame, first and second order.
            let texpr = TExpr::Sum(vec![
                TExpr::Product(
                    Box::new(TExpr::Dot(
                        Box::new(TExpr::Vector(a.clone())),
                        Box::new(TExpr::Vector(b.clone())),
                    )),
                    Box::new(TExpr::Cross(
                        Box::new(TExpr::Vector(b.clone())),
                        Box::new(TExpr::Vector(c.clone())),
                    )),
                ),
                TExpr::Product(
                    Box::new(TExpr::Constant(-0.5)),
                    Box::new(TExpr::Vector(c.clone())),
                ),
            ]);
            let at = |t: f64| {
                let (a, b, c) = (
                    world_at(&s, &a, t),
                    world_at(&s, &b, t),
                    world_at(&s, &c, t),
                );
                b.cross(&c) * a.dot(&b) - c * 0.5
            };
            assert!(rel_err(&s.eval_series(&texpr).value(), &at(0.0)) < 1e-13);
            for f in 0..s.frames.len() {
                let r0 = rotation_at(&s, f, 0.0);
                for n in 1..=2 {
                    let local = TExpr::Local {
                        frame: f,
                        order: n,
                        expr: Box::new(texpr.clone()),
                    };
                    let seen = |t: f64| rotation_at(&s, f, t).transpose() * at(t);
                    let numeric = r0 * fd(seen, n);
                    assert!(
                        rel_err(&s.eval_series(&local).value(), &numeric) < TOL,
                        "frame {f}, n = {n}"
                    );
                }
            }
        }
    }

    #[test]
    fn nested_local_derivatives_match_finite_differences() {
        for s in scenarios() {
            let v = s.vectors[0].name.clone();
            for outer in 0..s.frames.len() {
                for inner in 0..s.frames.len() {
                    let texpr = TExpr::Local {
                        frame: outer,
                        order: 1,
                        expr: Box::new(TExpr::Local {
                            frame: inner,
                            order: 1,
                            expr: Box::new(TExpr::Vector(v.clone())),
                        }),
                    };
                    // The inner derivative by a central difference at each t, then the outer.
                    let inner_at = |t: f64| {
                        let seen = |h: f64| {
                            rotation_at(&s, inner, t + h).transpose() * world_at(&s, &v, t + h)
                        };
                        rotation_at(&s, inner, t) * fd(seen, 1)
                    };
                    let seen = |t: f64| rotation_at(&s, outer, t).transpose() * inner_at(t);
                    let numeric = rotation_at(&s, outer, 0.0) * fd(seen, 1);
                    assert!(
                        rel_err(&s.eval_series(&texpr).value(), &numeric) < TOL,
                        "d[{outer}](d[{inner}]({v}))"
                    );
                }
            }
        }
    }

    #[test]
    fn scalar_expressions_differentiate_plainly_in_every_frame() {
        let mut rng = StdRng::seed_from_u64(11);
        let s = paper_scenario(false, &mut rng);
        let dot = TExpr::Dot(
            Box::new(TExpr::Vector("p_O1M".into())),
            Box::new(TExpr::Vector("Omega".into())),
        );
        let plain = s.eval_value(&dot);
        for f in 0..s.frames.len() {
            let local = TExpr::Local {
                frame: f,
                order: 2,
                expr: Box::new(dot.clone()),
            };
            let TValue::Scalar(plain) = plain else {
                panic!("a dot product is a scalar")
            };
            assert_eq!(
                s.eval_value(&local),
                TValue::Scalar(plain.derivative().derivative())
            );
        }
    }

    #[test]
    fn rel_err_is_relative_above_one_and_absolute_below() {
        let b = Vector3::new(10.0, 0.0, 0.0);
        assert_eq!(rel_err(&Vector3::new(11.0, 0.0, 0.0), &b), 0.1);
        let small = Vector3::new(1e-3, 0.0, 0.0);
        assert_eq!(rel_err(&Vector3::zeros(), &small), 1e-3);
    }
}
