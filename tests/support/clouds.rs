//! Independent numeric ground truth for the dynamics: bodies as clouds of point masses.
//!
//! A [`DynScenario`] is a mobile platform with a chain of `N` links, every body a cloud of point
//! masses on explicit trajectories. Nothing here reasons symbolically, uses the transport
//! theorem or the parallel-axis theorem: every output is a literal sum over the points, each
//! point's position, velocity and acceleration read off its world trajectory, a truncated Taylor
//! series in `t` built with the arithmetic of `truth.rs` ([`Taylor`], [`TVec3`], [`TMat3`]).
//!
//! Frames: `A` inertial (the world basis); `0` the platform, turning relative to `A` with
//! `Omega`; `k = 1..N` the links, frame `k` turning relative to `k-1` with `wk`. Each frame's
//! orientation relative to its parent is `Rz(a(t)) Ry(b(t)) Rx(c(t))` with cubic angles. The
//! platform's origin is its centre of mass `C`, on a cubic world trajectory `r_C(t)`; `O1` is
//! `C + p_CO1` with `p_CO1` constant in frame 0, and `O(k+1) = Ok + p_OkO(k+1)` with the offset
//! constant in frame `k`.
//!
//! Bodies: the platform's points have cubic trajectories in frame-0 coordinates (constant for a
//! rigid platform), centred so that `Σ mᵢ p_Ci(t) = 0` for every `t`; link `k`'s points are
//! constant in frame-`k` coordinates, `p_OkGk + r` with `Σ m r = 0`.
//!
//! Every vector and tensor is given in the world basis at `t = 0`. [`DynScenario::points_at`]
//! evaluates the same trajectories in plain `f64` (nalgebra rotations, Horner's rule), sharing
//! no code with the series route, for finite-difference checks.
//!
//! A test binary includes this file next to `truth.rs`, both at its root:
//! `#[path = "support/truth.rs"] mod truth;` and `#[path = "support/clouds.rs"] mod clouds;`.
//! Then, for example:
//!
//! ```ignore
//! let options = clouds::Options { points: 10..=100, ..Default::default() };
//! let s = clouds::DynScenario::random(4, &options, &mut StdRng::seed_from_u64(1));
//! let m_c = s.input("m_C").scalar();
//! let i_c = s.input("I_C").tensor();
//! let expected = s.eq24; // compare with the kernel evaluated on `s.inputs`
//! ```
//!
//! The cost grows linearly with the number of points (every point carries series through
//! rotations and cross products); narrow [`Options::points`] when drawing thousands of states.
//! tests/clouds.rs holds the self-checks.

#![allow(dead_code)]

use super::truth::{TMat3, TVec3, Taylor};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::Rng;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::ops::RangeInclusive;

/// The coefficients `[c0, c1, c2, c3]` of a cubic `c0 + c1 t + c2 t² + c3 t³`.
pub type Cubic = [f64; 4];

/// Three cubics: the components of a time-dependent vector, or the Euler angles `[a, b, c]` of
/// a rotation `Rz(a) Ry(b) Rx(c)`.
pub type Cubic3 = [Cubic; 3];

/// One input of a dynamics equation, at `t = 0`, in the world basis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input {
    /// A mass.
    Scalar(f64),
    /// A vector, world components.
    Vector(Vector3<f64>),
    /// A tensor, world components (symmetric).
    Tensor(Matrix3<f64>),
}

impl Input {
    /// The mass; panics on another kind.
    pub fn scalar(&self) -> f64 {
        match self {
            Input::Scalar(x) => *x,
            other => panic!("not a scalar: {other:?}"),
        }
    }

    /// The vector; panics on another kind.
    pub fn vector(&self) -> Vector3<f64> {
        match self {
            Input::Vector(v) => *v,
            other => panic!("not a vector: {other:?}"),
        }
    }

    /// The tensor; panics on another kind.
    pub fn tensor(&self) -> Matrix3<f64> {
        match self {
            Input::Tensor(t) => *t,
            other => panic!("not a tensor: {other:?}"),
        }
    }
}

/// One rigid link: its points in frame-`k` coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// `p_OkGk` in frame-`k` coordinates: where the link's centre of mass sits.
    pub centre: Vector3<f64>,
    /// `(mass, r)` per point, `r` from `Gk` in frame-`k` coordinates. [`DynScenario::from_spec`]
    /// subtracts the mass-weighted mean of `r`, so the centre is exactly `centre`.
    pub points: Vec<(f64, Vector3<f64>)>,
}

/// Everything that defines a scenario: trajectories, geometry and points.
///
/// [`DynScenario::random`] draws one; tests may also write one by hand (closed forms).
#[derive(Clone, Debug, PartialEq)]
pub struct CloudSpec {
    /// Euler-angle cubics `[a, b, c]` per frame relative to its parent: index 0 is the platform
    /// relative to `A`, index `k` link `k` relative to `k-1`. Its length is `N + 1`.
    pub angles: Vec<Cubic3>,
    /// World components of `C`, the platform's centre of mass, as cubics.
    pub r_c: Cubic3,
    /// Joint offsets, constant in their frames: `offsets[0]` is `p_CO1` in frame-0 coordinates,
    /// `offsets[k]` is `p_OkO(k+1)` in frame-`k` coordinates (`k = 1..N-1`). Length `N`.
    pub offsets: Vec<Vector3<f64>>,
    /// `(mass, p_Ci(t))` per platform point, the trajectory in frame-0 coordinates.
    /// [`DynScenario::from_spec`] subtracts the mass-weighted mean trajectory, so the centre
    /// stays at `C` for every `t`.
    pub platform: Vec<(f64, Cubic3)>,
    /// The links `1..=N`, in order.
    pub links: Vec<LinkSpec>,
}

/// How [`DynScenario::random`] draws a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Every link frame is frozen relative to its parent: every `wk` and `dk_wk` is exactly zero
    /// (the platform still turns, and its points may still move).
    pub fixed_manipulator: bool,
    /// The platform's points move in frame 0 (a tracked chassis); otherwise they are constant.
    pub moving_platform: bool,
    /// How many points each body has, drawn uniformly per body.
    pub points: RangeInclusive<usize>,
    /// The manipulator's total mass as a fraction of the platform's (the paper's discussion:
    /// about 0.1); `None` draws every body's mass independently in `[1, 10]`.
    pub manipulator_fraction: Option<f64>,
}

impl Default for Options {
    /// A moving manipulator on a moving platform, 10 to 1000 points per body, masses in `[1, 10]`.
    fn default() -> Self {
        Options {
            fixed_manipulator: false,
            moving_platform: true,
            points: 10..=1000,
            manipulator_fraction: None,
        }
    }
}

/// The momentum route to the same outputs, independent of the literal sums of accelerations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Momentum {
    /// `dP/dt` at `t = 0`, `P(t) = Σ mᵢ vᵢ(t)` over every point, as a series differentiated.
    pub d_p: Vector3<f64>,
    /// `dH_O/dt` at `t = 0`, `H_O(t) = Σ mᵢ p_Oi(t) × vᵢ(t)` over every point, `O(t)` the centre
    /// of the points at each `t`; equal to `eq24` since `O` is the centre of mass.
    pub d_h_o: Vector3<f64>,
    /// `dH_O1/dt + v_O1 × P_M` at `t = 0`, with `H_O1(t) = Σⱼ mⱼ p_O1j(t) × vⱼ(t)` and
    /// `P_M = Σⱼ mⱼ vⱼ` over the link points: `eq32` by momentum, `O1` being no centre of mass.
    pub eq32_by_momentum: Vector3<f64>,
    /// `dH_O1/dt` alone at `t = 0`; it differs from `eq32` because `O1` moves.
    pub d_h_o1: Vector3<f64>,
}

/// A random (or hand-made) platform with an `N`-link manipulator, its inputs at `t = 0`, and
/// the dynamics outputs as literal sums over every point.
#[derive(Clone, Debug)]
pub struct DynScenario {
    /// The number of links `N`.
    pub n_links: usize,
    /// The definition, after centring (platform trajectories and link offsets have zero
    /// mass-weighted mean).
    pub spec: CloudSpec,
    /// The inputs of the dynamics equations, world basis at `t = 0`, named as in SPEC
    /// sections 2 and 8: `m_C`, `m_1`..`m_N` (scalars); `p_CO1`, `p_O1O2`..`p_O(N-1)ON`,
    /// `p_O1G1`..`p_ONGN`, `h_C`, `d0_h_C`, `Omega`, `d0_Omega`, `w1`..`wN`, `d1_w1`..`dN_wN`,
    /// `dA_vC` (vectors); `I_C`, `d0_I_C`, `I_1`..`I_N` (tensors).
    pub inputs: BTreeMap<String, Input>,
    /// Quantities the engine derives rather than takes, from the points at `t = 0`: `m`,
    /// `m_M` (scalars); `p_OC`, `p_CO`, `p_OO1`, `p_O1M`, `p_CM`, `p_OM` (vectors, world
    /// basis), `O` the centre of every point, `M` the centre of the link points.
    pub derived: BTreeMap<String, Input>,
    /// The total external force, `Σ mᵢ aᵢ` over every point.
    pub eq16: Vector3<f64>,
    /// The moment about `O`, `Σ mᵢ p_Oi × aᵢ` over every point.
    pub eq24: Vector3<f64>,
    /// The moment on the manipulator about `O1`, `Σⱼ mⱼ p_O1j × aⱼ` over the link points.
    pub eq32: Vector3<f64>,
    /// The system's inertia tensor about `O`, `Σ mᵢ (|p_Oi|² E − p_Oi p_Oiᵀ)`.
    pub inertia_o: Matrix3<f64>,
    /// Its local derivative in frame 0, `R0 · d/dt(R0ᵀ I_O(t) R0) · R0ᵀ` at `t = 0`, from the
    /// series of the literal sum `I_O(t)`.
    pub d0_inertia_o: Matrix3<f64>,
    /// The same force and moments by differentiating momenta.
    pub momentum: Momentum,
}

// Series helpers. Free functions rather than trait impls, so that they never collide with
// anything truth.rs may add.

fn tv_zero() -> TVec3 {
    tv_const(&Vector3::zeros())
}

fn tv_const(v: &Vector3<f64>) -> TVec3 {
    TVec3(std::array::from_fn(|i| Taylor::constant(v[i])))
}

fn tv_cubic(c: &Cubic3) -> TVec3 {
    TVec3(c.map(|ck| Taylor::from_coeffs(&ck)))
}

fn tv_sub(a: &TVec3, b: &TVec3) -> TVec3 {
    TVec3(std::array::from_fn(|i| a.0[i] - b.0[i]))
}

fn tv_scale(a: &TVec3, s: f64) -> TVec3 {
    TVec3(a.0.map(|x| x * s))
}

/// `R v` for a constant vector `v`: only scalar multiples of the series, no Cauchy products.
fn tm_times_const(r: &TMat3, v: &Vector3<f64>) -> TVec3 {
    TVec3(std::array::from_fn(|i| {
        r.0[i][0] * v[0] + r.0[i][1] * v[1] + r.0[i][2] * v[2]
    }))
}

fn tm_zero() -> TMat3 {
    TMat3(std::array::from_fn(|_| {
        std::array::from_fn(|_| Taylor::constant(0.0))
    }))
}

/// `acc += m p pᵀ`, the upper triangle products mirrored so the sum stays exactly symmetric.
fn add_second_moment(acc: &mut TMat3, p: &TVec3, m: f64) {
    for i in 0..3 {
        for j in i..3 {
            let x = (p.0[i] * p.0[j]) * m;
            acc.0[i][j] = acc.0[i][j] + x;
            if j != i {
                acc.0[j][i] = acc.0[j][i] + x;
            }
        }
    }
}

/// `tr(S) E − S`: the inertia tensor `Σ m (|p|² E − p pᵀ)` of the second moment `S = Σ m p pᵀ`.
fn inertia_of_second_moment(s: &TMat3) -> TMat3 {
    let tr = s.0[0][0] + s.0[1][1] + s.0[2][2];
    TMat3(std::array::from_fn(|i| {
        std::array::from_fn(|j| if i == j { tr - s.0[i][j] } else { -s.0[i][j] })
    }))
}

/// The same in plain `f64`, for values at one instant.
fn inertia_f64(points: impl IntoIterator<Item = (f64, Vector3<f64>)>) -> Matrix3<f64> {
    let mut s = Matrix3::zeros();
    for (m, p) in points {
        s += p * p.transpose() * m;
    }
    Matrix3::identity() * s.trace() - s
}

fn tm_derivative_value(m: &TMat3) -> Matrix3<f64> {
    m.derivative().value()
}

/// The relative rotation `Rz(a) Ry(b) Rx(c)` as series.
fn rotation_series(abc: &Cubic3) -> TMat3 {
    let [a, b, c] = abc.map(|x| Taylor::from_coeffs(&x));
    TMat3::rot_z(a) * TMat3::rot_y(b) * TMat3::rot_x(c)
}

fn horner(c: &Cubic, t: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, ck| acc * t + ck)
}

fn horner3(c: &Cubic3, t: f64) -> Vector3<f64> {
    Vector3::new(horner(&c[0], t), horner(&c[1], t), horner(&c[2], t))
}

/// Each point's mass times its weight in `[0.1, 1]`, scaled so the body's mass is `total`.
fn random_masses(rng: &mut impl Rng, count: usize, total: f64) -> Vec<f64> {
    let w: Vec<f64> = (0..count).map(|_| rng.random_range(0.1..=1.0)).collect();
    let sum: f64 = w.iter().sum();
    w.into_iter().map(|x| x * total / sum).collect()
}

fn random_vector(rng: &mut impl Rng, range: f64) -> Vector3<f64> {
    Vector3::from_fn(|_, _| rng.random_range(-range..=range))
}

/// A cubic with constant term in `[-constant, constant]` and, when `moving`, the other
/// coefficients in `[-1, 1]` (exactly zero otherwise).
fn random_cubic(rng: &mut impl Rng, moving: bool, constant: f64) -> Cubic {
    let mut c = [0.0; 4];
    c[0] = rng.random_range(-constant..=constant);
    if moving {
        for ck in &mut c[1..] {
            *ck = rng.random_range(-1.0..=1.0);
        }
    }
    c
}

fn random_cubic3(rng: &mut impl Rng, moving: bool, constant: f64) -> Cubic3 {
    [(); 3].map(|()| random_cubic(rng, moving, constant))
}

impl CloudSpec {
    /// A random definition with `n_links` links; see [`Options`] for what is drawn how.
    ///
    /// Angles: constant terms in `[-π, π]`, rates in `[-1, 1]`, so angular velocities are of
    /// order one. `C`'s trajectory, `p_CO1`, the joint offsets and the link centres have
    /// components of order one; platform points lie within `[-1, 1]` in frame 0 (rates in
    /// `[-1, 1]` when moving), link points within `0.5` of their centre.
    pub fn random(n_links: usize, options: &Options, rng: &mut impl Rng) -> CloudSpec {
        assert!(n_links >= 1, "a manipulator has at least one link");
        assert!(
            *options.points.start() >= 1,
            "a body has at least one point"
        );
        let mut angles = vec![random_cubic3(rng, true, PI)];
        for _ in 0..n_links {
            angles.push(random_cubic3(rng, !options.fixed_manipulator, PI));
        }
        let r_c = random_cubic3(rng, true, 1.0);
        let offsets = (0..n_links).map(|_| random_vector(rng, 1.0)).collect();

        let m_c = rng.random_range(1.0..=10.0);
        let link_masses: Vec<f64> = match options.manipulator_fraction {
            Some(f) => random_masses(rng, n_links, f * m_c),
            None => (0..n_links).map(|_| rng.random_range(1.0..=10.0)).collect(),
        };

        let count = rng.random_range(options.points.clone());
        let platform = random_masses(rng, count, m_c)
            .into_iter()
            .map(|m| (m, random_cubic3(rng, options.moving_platform, 1.0)))
            .collect();
        let links = link_masses
            .into_iter()
            .map(|total| {
                let centre = random_vector(rng, 1.0);
                let count = rng.random_range(options.points.clone());
                let points = random_masses(rng, count, total)
                    .into_iter()
                    .map(|m| (m, random_vector(rng, 0.5)))
                    .collect();
                LinkSpec { centre, points }
            })
            .collect();
        CloudSpec {
            angles,
            r_c,
            offsets,
            platform,
            links,
        }
    }

    /// The same definition with every cloud centred: the platform's mass-weighted mean
    /// trajectory (coefficient by coefficient, hence for every `t`) and each link's mean offset
    /// subtracted.
    pub fn centred(&self) -> CloudSpec {
        let mut out = self.clone();
        let m_c: f64 = self.platform.iter().map(|(m, _)| m).sum();
        let mut mean = [[0.0; 4]; 3];
        for (m, c) in &self.platform {
            for i in 0..3 {
                for k in 0..4 {
                    mean[i][k] += m * c[i][k] / m_c;
                }
            }
        }
        for (_, c) in &mut out.platform {
            for i in 0..3 {
                for k in 0..4 {
                    c[i][k] -= mean[i][k];
                }
            }
        }
        for link in &mut out.links {
            let mass: f64 = link.points.iter().map(|(m, _)| m).sum();
            let mean: Vector3<f64> = link
                .points
                .iter()
                .map(|(m, r)| r * *m)
                .sum::<Vector3<f64>>()
                / mass;
            for (_, r) in &mut link.points {
                *r -= mean;
            }
        }
        out
    }
}

impl DynScenario {
    /// A random scenario with `n_links` links, drawn by [`CloudSpec::random`] and evaluated by
    /// [`DynScenario::from_spec`].
    pub fn random(n_links: usize, options: &Options, rng: &mut impl Rng) -> DynScenario {
        DynScenario::from_spec(&CloudSpec::random(n_links, options, rng))
    }

    /// Centres the clouds of `spec` ([`CloudSpec::centred`]) and computes every input and
    /// output at `t = 0` by literal sums over the points' world trajectories (Taylor series).
    pub fn from_spec(spec: &CloudSpec) -> DynScenario {
        let n = spec.links.len();
        assert!(n >= 1, "a manipulator has at least one link");
        assert_eq!(spec.angles.len(), n + 1, "one rotation per frame 0..=N");
        assert_eq!(
            spec.offsets.len(),
            n,
            "p_CO1 and one offset per joint after O1"
        );
        assert!(!spec.platform.is_empty(), "the platform has points");
        let link_masses = spec
            .links
            .iter()
            .flat_map(|l| l.points.iter().map(|(m, _)| m));
        for m in spec.platform.iter().map(|(m, _)| m).chain(link_masses) {
            assert!(*m > 0.0 && m.is_finite(), "masses are positive");
        }
        for link in &spec.links {
            assert!(!link.points.is_empty(), "every link has points");
        }
        let spec = spec.centred();

        // Frames: world orientation R_k(t) of frame k = 0..=N, and the relative angular
        // velocities (world basis) Omega = vee(dR0 R0ᵀ), wk = R_(k-1) vee(dRel_k Rel_kᵀ).
        let mut rotations: Vec<TMat3> = Vec::with_capacity(n + 1);
        let mut omegas: Vec<TVec3> = Vec::with_capacity(n + 1);
        for (k, abc) in spec.angles.iter().enumerate() {
            let rel = rotation_series(abc);
            let spatial = (rel.derivative() * rel.transpose()).vee();
            if k == 0 {
                omegas.push(spatial);
                rotations.push(rel);
            } else {
                omegas.push(rotations[k - 1] * spatial);
                rotations.push(rotations[k - 1] * rel);
            }
        }
        let r0 = rotations[0].value();

        // Origins: C, then O1..ON.
        let mut origins = vec![tv_cubic(&spec.r_c)];
        for k in 0..n {
            let next = origins[k] + tm_times_const(&rotations[k], &spec.offsets[k]);
            origins.push(next);
        }

        // Every point's world trajectory: bodies[0] the platform, bodies[k] link k.
        let mut bodies: Vec<Vec<(f64, TVec3)>> = Vec::with_capacity(n + 1);
        bodies.push(
            spec.platform
                .iter()
                .map(|(m, c)| (*m, origins[0] + rotations[0] * tv_cubic(c)))
                .collect(),
        );
        for (k, link) in spec.links.iter().enumerate() {
            let (r, o) = (&rotations[k + 1], &origins[k + 1]);
            bodies.push(
                link.points
                    .iter()
                    .map(|(m, q)| (*m, *o + tm_times_const(r, &(link.centre + q))))
                    .collect(),
            );
        }

        let masses: Vec<f64> = bodies
            .iter()
            .map(|b| b.iter().map(|(m, _)| m).sum())
            .collect();
        let m_total: f64 = masses.iter().sum();
        let m_manipulator: f64 = masses[1..].iter().sum();
        let mut first_moment = tv_zero();
        for (m, x) in bodies.iter().flatten() {
            first_moment = first_moment + tv_scale(x, *m);
        }
        let x_o = tv_scale(&first_moment, 1.0 / m_total);
        let x_o1 = origins[1];

        // The literal sums and the momenta, one pass over every point.
        let (mut eq16, mut eq24, mut eq32) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        let (mut p, mut h_o, mut p_m, mut h_o1) = (tv_zero(), tv_zero(), tv_zero(), tv_zero());
        let mut second_o = tm_zero();
        for (b, body) in bodies.iter().enumerate() {
            for (m, x) in body {
                let v = x.derivative();
                let a = v.derivative().value();
                let p_oi = tv_sub(x, &x_o);
                eq16 += a * *m;
                eq24 += p_oi.value().cross(&a) * *m;
                p = p + tv_scale(&v, *m);
                h_o = h_o + tv_scale(&p_oi.cross(&v), *m);
                add_second_moment(&mut second_o, &p_oi, *m);
                if b > 0 {
                    let p_o1j = tv_sub(x, &x_o1);
                    eq32 += p_o1j.value().cross(&a) * *m;
                    p_m = p_m + tv_scale(&v, *m);
                    h_o1 = h_o1 + tv_scale(&p_o1j.cross(&v), *m);
                }
            }
        }
        let inertia_series = inertia_of_second_moment(&second_o);
        let inertia_o = inertia_series.value();
        let seen_from_0 = rotations[0].transpose() * inertia_series * rotations[0];
        let d0_inertia_o = r0 * tm_derivative_value(&seen_from_0) * r0.transpose();
        let d_h_o1 = h_o1.derivative().value();
        let momentum = Momentum {
            d_p: p.derivative().value(),
            d_h_o: h_o.derivative().value(),
            eq32_by_momentum: d_h_o1 + x_o1.derivative().value().cross(&p_m.value()),
            d_h_o1,
        };

        // Inputs: bodies from their points at t = 0.
        let mut inputs = BTreeMap::new();
        let mut put = |name: String, x: Input| {
            assert!(inputs.insert(name, x).is_none(), "input named twice");
        };
        let at0 = |b: &[(f64, TVec3)]| -> Vec<(f64, Vector3<f64>)> {
            b.iter().map(|(m, x)| (*m, x.value())).collect()
        };
        let centre = |pts: &[(f64, Vector3<f64>)]| -> Vector3<f64> {
            let mass: f64 = pts.iter().map(|(m, _)| m).sum();
            pts.iter().map(|(m, x)| x * *m).sum::<Vector3<f64>>() / mass
        };
        let c0 = origins[0].value();
        let platform0 = at0(&bodies[0]);
        put("m_C".into(), Input::Scalar(masses[0]));
        put(
            "I_C".into(),
            Input::Tensor(inertia_f64(platform0.iter().map(|(m, x)| (*m, x - c0)))),
        );
        // The platform seen from frame 0: the points' frame-0 coordinates q_i(t) are the
        // (centred) cubics themselves.
        let mut second_c = tm_zero();
        let mut h_c = tv_zero();
        for (m, c) in &spec.platform {
            let q = tv_cubic(c);
            add_second_moment(&mut second_c, &q, *m);
            h_c = h_c + tv_scale(&q.cross(&q.derivative()), *m);
        }
        let d0_i_c =
            r0 * tm_derivative_value(&inertia_of_second_moment(&second_c)) * r0.transpose();
        put("d0_I_C".into(), Input::Tensor(d0_i_c));
        put("h_C".into(), Input::Vector(r0 * h_c.value()));
        put(
            "d0_h_C".into(),
            Input::Vector(r0 * h_c.derivative().value()),
        );

        let mut centres = Vec::with_capacity(n);
        for k in 1..=n {
            let pts = at0(&bodies[k]);
            let g = centre(&pts);
            centres.push(g);
            put(format!("m_{k}"), Input::Scalar(masses[k]));
            put(format!("p_O{k}G{k}"), Input::Vector(g - origins[k].value()));
            put(
                format!("I_{k}"),
                Input::Tensor(inertia_f64(pts.iter().map(|(m, x)| (*m, x - g)))),
            );
        }
        put(
            "p_CO1".into(),
            Input::Vector(origins[1].value() - origins[0].value()),
        );
        for k in 1..n {
            put(
                format!("p_O{k}O{}", k + 1),
                Input::Vector(origins[k + 1].value() - origins[k].value()),
            );
        }

        // State: angular velocities and their local derivatives in their own frames.
        let local = |v: &TVec3, frame: usize| -> Vector3<f64> {
            let r = &rotations[frame];
            r.value() * (r.transpose() * *v).derivative().value()
        };
        put("Omega".into(), Input::Vector(omegas[0].value()));
        put("d0_Omega".into(), Input::Vector(local(&omegas[0], 0)));
        for (k, w) in omegas.iter().enumerate().skip(1) {
            put(format!("w{k}"), Input::Vector(w.value()));
            put(format!("d{k}_w{k}"), Input::Vector(local(w, k)));
        }
        put(
            "dA_vC".into(),
            Input::Vector(origins[0].derivative().derivative().value()),
        );

        // Derived centres, from the points.
        let o = x_o.value();
        let all_links: Vec<(f64, Vector3<f64>)> = bodies[1..].iter().flat_map(|b| at0(b)).collect();
        let mm = centre(&all_links);
        let o1 = origins[1].value();
        let mut derived = BTreeMap::new();
        derived.insert("m".to_owned(), Input::Scalar(m_total));
        derived.insert("m_M".to_owned(), Input::Scalar(m_manipulator));
        for (name, v) in [
            ("p_OC", c0 - o),
            ("p_CO", o - c0),
            ("p_OO1", o1 - o),
            ("p_O1M", mm - o1),
            ("p_CM", mm - c0),
            ("p_OM", mm - o),
        ] {
            derived.insert(name.to_owned(), Input::Vector(v));
        }

        DynScenario {
            n_links: n,
            spec,
            inputs,
            derived,
            eq16,
            eq24,
            eq32,
            inertia_o,
            d0_inertia_o,
            momentum,
        }
    }

    /// The input `name`; panics if there is none.
    pub fn input(&self, name: &str) -> Input {
        *self
            .inputs
            .get(name)
            .unwrap_or_else(|| panic!("no input {name}"))
    }

    /// The derived quantity `name` (`m`, `m_M`, `p_OC`, ...); panics if there is none.
    pub fn derived(&self, name: &str) -> Input {
        *self
            .derived
            .get(name)
            .unwrap_or_else(|| panic!("no derived quantity {name}"))
    }

    // The plain f64 route: the same definition evaluated at any t with nalgebra's rotations
    // and Horner's rule, sharing no code with the series above.

    /// World orientation of frame `frame` (0 the platform, `k` link `k`) at time `t`, plain
    /// `f64`: a product of nalgebra's `Rz(a) Ry(b) Rx(c)` along the chain.
    pub fn rotation_at(&self, frame: usize, t: f64) -> Matrix3<f64> {
        (0..=frame).fold(Matrix3::identity(), |r, k| {
            let [a, b, c] = self.spec.angles[k].map(|x| horner(&x, t));
            // from_euler_angles(roll, pitch, yaw) is Rz(yaw) Ry(pitch) Rx(roll).
            r * Rotation3::from_euler_angles(c, b, a).into_inner()
        })
    }

    /// World position at time `t` of `C` (`k = 0`) or of the joint `Ok` (`k = 1..=N`), plain
    /// `f64`.
    pub fn origin_at(&self, k: usize, t: f64) -> Vector3<f64> {
        let mut x = horner3(&self.spec.r_c, t);
        for j in 0..k {
            x += self.rotation_at(j, t) * self.spec.offsets[j];
        }
        x
    }

    /// Every point's `(mass, world position)` at time `t`, plain `f64`: `[0]` the platform's
    /// points, `[k]` link `k`'s.
    pub fn points_at(&self, t: f64) -> Vec<Vec<(f64, Vector3<f64>)>> {
        let c = self.origin_at(0, t);
        let r0 = self.rotation_at(0, t);
        let mut out = vec![self
            .spec
            .platform
            .iter()
            .map(|(m, q)| (*m, c + r0 * horner3(q, t)))
            .collect::<Vec<_>>()];
        for (k, link) in self.spec.links.iter().enumerate() {
            let (o, r) = (self.origin_at(k + 1, t), self.rotation_at(k + 1, t));
            out.push(
                link.points
                    .iter()
                    .map(|(m, q)| (*m, o + r * (link.centre + q)))
                    .collect(),
            );
        }
        out
    }
}

/// `|a - b| / max(|b|, 1)` for tensors (Frobenius norm), `b` the reference; the tensor
/// counterpart of `truth::rel_err`.
pub fn rel_err_tensor(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1.0)
}
