//! The kernels that `kernels!(urdf = ..., base = ...)` generates at build time, against the
//! independent numeric truth `tests/support/joint_truth.rs` (point clouds and jets, no dtilde
//! crate) and against physics that needs no truth at all:
//!
//! - `arm7` on a planar base (10 coordinates), `paper_robot` on a floating base (6 + 4), and
//!   `lift` on a planar base (3 + 3: a prismatic joint between two revolute ones, whose slider's
//!   position enters the lever arms of its own acceleration);
//! - `tau_general` against the truth's τ, `tau_fixed` against the truth with the manipulator's
//!   rates and accelerations zero, `tau_limited` against c0 + c1 of the truth's τ(λ) with every
//!   small rate (the revolute joints' rates, not a prismatic joint's; a planar base's yaw rate,
//!   a floating base's Ω)
//!   scaled by λ (read off λ = 0, 1, −1);
//! - `mass_matrix` against the truth's `mass_matrix_numeric`, symmetric and positive definite,
//!   `M q̈ + bias_general = tau_general`, and ½ uᵀ M u equal to the truth's kinetic energy;
//! - the energy balance dT/dt = u · τ along a trajectory, with T = ½ uᵀ M(q) u from the kernel
//!   itself, differentiated exactly in dual numbers (no truth involved);
//! - the same kernels in `f32` and in `num_dual::Dual64` (values and a derivative).
//!
//! Every comparison is relative to the state's largest reference entry, floored at 1
//! (`|got − want| ≤ tol · max(1, max |want|)`), so that a near-zero entry is held to the scale
//! of its vector. Each test prints the worst relative error it saw (`--nocapture`).

#[path = "support/joint_truth.rs"]
mod joint_truth;
#[path = "support/stack.rs"]
mod stack;

use joint_truth::{
    fixture, kinetic_energy, mass_matrix_numeric, random_state, rates, skew, tau, Base, JointKind,
    Robot, State,
};
use nalgebra::{DMatrix, DVector, Matrix3, SimdRealField, Vector3};
use num_dual::Dual64;
use rand::rngs::StdRng;
use rand::SeedableRng;

/// Random states per check.
const STATES: usize = 1000;
/// Tolerance of an f64 kernel against the truth.
const TOL: f64 = 1e-10;

/// A state in any scalar: the coordinates (a planar base's x, y, yaw first) and, for a floating
/// base, its orientation (columns: its axes in A), angular velocity and acceleration and O_B's
/// velocity and acceleration, all in A.
#[derive(Clone, Debug)]
pub struct GState<T: nalgebra::Scalar> {
    pub q: Vec<T>,
    pub qd: Vec<T>,
    pub qdd: Vec<T>,
    pub r: Matrix3<T>,
    pub omega: Vector3<T>,
    pub domega: Vector3<T>,
    pub v: Vector3<T>,
    pub a: Vector3<T>,
}

impl<T: nalgebra::Scalar + Copy> GState<T> {
    /// The truth's state with every number mapped by `f` (a fixed or planar base's floating part
    /// is left at `f(0)`).
    fn of(s: &State, f: impl Fn(f64) -> T) -> GState<T> {
        let v3 = |v: &Vector3<f64>| v.map(&f);
        let fl = s.floating;
        let zero = Vector3::zeros();
        GState {
            q: s.q.iter().map(|x| f(*x)).collect(),
            qd: s.qd.iter().map(|x| f(*x)).collect(),
            qdd: s.qdd.iter().map(|x| f(*x)).collect(),
            r: fl.map_or(Matrix3::identity(), |fl| fl.r).map(&f),
            omega: v3(&fl.map_or(zero, |fl| fl.omega)),
            domega: v3(&fl.map_or(zero, |fl| fl.domega)),
            v: v3(&fl.map_or(zero, |fl| fl.v)),
            a: v3(&fl.map_or(zero, |fl| fl.a)),
        }
    }
}

mod arm7 {
    dtilde_macros::kernels!(urdf = "tests/fixtures/urdf/arm7.urdf", base = "planar");

    /// The kernels' state of a generic state.
    pub fn state<T: nalgebra::Scalar + Copy>(g: &crate::GState<T>) -> JointState<T> {
        let arr = |v: &[T]| -> [T; DOF] { v.try_into().expect("one entry per coordinate") };
        JointState::from_coordinates(&arr(&g.q), &arr(&g.qd), &arr(&g.qdd))
    }
}

mod lift {
    dtilde_macros::kernels!(urdf = "tests/fixtures/urdf/lift.urdf", base = "planar");

    /// The kernels' state of a generic state.
    pub fn state<T: nalgebra::Scalar + Copy>(g: &crate::GState<T>) -> JointState<T> {
        let arr = |v: &[T]| -> [T; DOF] { v.try_into().expect("one entry per coordinate") };
        JointState::from_coordinates(&arr(&g.q), &arr(&g.qd), &arr(&g.qdd))
    }
}

mod paper {
    dtilde_macros::kernels!(
        urdf = "tests/fixtures/urdf/paper_robot.urdf",
        base = "floating"
    );

    /// The kernels' state of a generic state.
    pub fn state<T: nalgebra::Scalar + Copy>(g: &crate::GState<T>) -> JointState<T> {
        JointState {
            base_r: g.r,
            q_ring_joint: g.q[0],
            qd_ring_joint: g.qd[0],
            qdd_ring_joint: g.qdd[0],
            q_shoulder: g.q[1],
            qd_shoulder: g.qd[1],
            qdd_shoulder: g.qdd[1],
            q_elbow: g.q[2],
            qd_elbow: g.qd[2],
            qdd_elbow: g.qdd[2],
            q_wrist: g.q[3],
            qd_wrist: g.qd[3],
            qdd_wrist: g.qdd[3],
            omega: g.omega,
            d0_omega: g.domega,
            da_base_v: g.a,
        }
    }
}

/// One robot's generated kernels, each monomorphised only for the scalars it is called with.
trait Kernels {
    const FIXTURE: &'static str;
    const BASE: Base;
    const DOF: usize;
    const COORDINATES: &'static [&'static str];
    fn tau_general<T: SimdRealField + Copy>(g: &GState<T>) -> Vec<T>;
    fn tau_fixed(g: &GState<f64>) -> Vec<f64>;
    fn tau_limited(g: &GState<f64>) -> Vec<f64>;
    fn bias_general(g: &GState<f64>) -> Vec<f64>;
    fn bias_fixed(g: &GState<f64>) -> Vec<f64>;
    fn bias_limited(g: &GState<f64>) -> Vec<f64>;
    fn mass_matrix<T: SimdRealField + Copy>(g: &GState<T>) -> DMatrix<T>;
}

macro_rules! kernels_of {
    ($ty:ident, $m:ident, $fixture:literal, $base:expr) => {
        struct $ty;
        impl Kernels for $ty {
            const FIXTURE: &'static str = $fixture;
            const BASE: Base = $base;
            const DOF: usize = $m::DOF;
            const COORDINATES: &'static [&'static str] = &$m::COORDINATES;
            fn tau_general<T: SimdRealField + Copy>(g: &GState<T>) -> Vec<T> {
                $m::tau_general(&$m::state(g)).iter().copied().collect()
            }
            fn tau_fixed(g: &GState<f64>) -> Vec<f64> {
                $m::tau_fixed(&$m::state(g)).iter().copied().collect()
            }
            fn tau_limited(g: &GState<f64>) -> Vec<f64> {
                $m::tau_limited(&$m::state(g)).iter().copied().collect()
            }
            fn bias_general(g: &GState<f64>) -> Vec<f64> {
                $m::bias_general(&$m::state(g)).iter().copied().collect()
            }
            fn bias_fixed(g: &GState<f64>) -> Vec<f64> {
                $m::bias_fixed(&$m::state(g)).iter().copied().collect()
            }
            fn bias_limited(g: &GState<f64>) -> Vec<f64> {
                $m::bias_limited(&$m::state(g)).iter().copied().collect()
            }
            fn mass_matrix<T: SimdRealField + Copy>(g: &GState<T>) -> DMatrix<T> {
                let m = $m::mass_matrix(&$m::state(g));
                DMatrix::from_fn($m::DOF, $m::DOF, |i, j| m[(i, j)])
            }
        }
    };
}

kernels_of!(Arm7, arm7, "arm7", Base::Planar);
kernels_of!(Paper, paper, "paper_robot", Base::Floating);
kernels_of!(Lift, lift, "lift", Base::Planar);

fn robot<K: Kernels>() -> Robot {
    Robot::from_urdf(&fixture(K::FIXTURE))
}

/// The relative error `max |got − want| / max(1, max |want|)`.
fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "lengths");
    let scale = want.iter().fold(1.0_f64, |s, x| s.max(x.abs()));
    let diff = got
        .iter()
        .zip(want)
        .fold(0.0_f64, |d, (a, b)| d.max((a - b).abs()));
    diff / scale
}

/// Asserts `rel_err(got, want) ≤ tol` and returns it.
fn check(got: &[f64], want: &[f64], tol: f64, what: &str) -> f64 {
    let e = rel_err(got, want);
    assert!(
        e <= tol,
        "{what}: relative error {e:e} > {tol:e}\n got  {got:?}\n want {want:?}"
    );
    e
}

/// The accelerations in the order of the mass matrix's columns (a floating base's `a`, `Ω̇`
/// first).
fn accelerations(base: Base, s: &State) -> Vec<f64> {
    let mut out = Vec::new();
    if let (Base::Floating, Some(f)) = (base, &s.floating) {
        out.extend(f.a.iter());
        out.extend(f.domega.iter());
    }
    out.extend(&s.qdd);
    out
}

/// The number of base coordinates among `q` (planar: 3).
fn base_coords(base: Base) -> usize {
    joint_truth::base_coords(base)
}

/// The state with the manipulator's rates and accelerations zero (the mode `fixed`).
fn manipulator_still(base: Base, s: &State) -> State {
    let mut s = s.clone();
    for i in base_coords(base)..s.q.len() {
        s.qd[i] = 0.0;
        s.qdd[i] = 0.0;
    }
    s
}

/// The state with every small rate of the mode `limited` scaled by `lambda`: the revolute
/// joints' rates (not a prismatic joint's), and a planar base's yaw rate or a floating base's
/// angular velocity `Ω` (not its velocity `v`, nor any acceleration).
fn rates_scaled(r: &Robot, base: Base, s: &State, lambda: f64) -> State {
    let mut s = s.clone();
    let joints = base_coords(base);
    if base == Base::Planar {
        s.qd[2] *= lambda;
    }
    for j in r.links.iter().filter_map(|l| l.joint.as_ref()) {
        if let (Some(c), JointKind::Revolute | JointKind::Continuous) = (j.coord, j.kind) {
            s.qd[joints + c] *= lambda;
        }
    }
    if let Some(f) = &mut s.floating {
        f.omega *= lambda;
    }
    s
}

fn states<K: Kernels>(seed: u64, n: usize) -> (Robot, Vec<State>) {
    let r = robot::<K>();
    let mut rng = StdRng::seed_from_u64(seed);
    let s = (0..n)
        .map(|_| random_state(&r, K::BASE, &mut rng))
        .collect();
    (r, s)
}

fn f64_state(s: &State) -> GState<f64> {
    GState::of(s, |x| x)
}

// ---------------------------------------------------------------------------------------------
// Against the truth
// ---------------------------------------------------------------------------------------------

fn layout<K: Kernels>() {
    let r = robot::<K>();
    assert_eq!(K::DOF, r.dofs(K::BASE));
    let base: &[&str] = match K::BASE {
        Base::Planar => &["base_x", "base_y", "base_yaw"],
        _ => &[],
    };
    let names: Vec<&str> = base
        .iter()
        .copied()
        .chain(r.joint_names.iter().map(String::as_str))
        .collect();
    let coords: Vec<&str> = K::COORDINATES.to_vec();
    if K::BASE == Base::Floating {
        assert_eq!(&coords[6..], &names[..], "the joints after the base's six");
    } else {
        assert_eq!(coords, names);
    }
}

fn tau_general_is_the_truth<K: Kernels>() {
    let (r, states) = states::<K>(1, STATES);
    let mut worst = 0.0_f64;
    for (i, s) in states.iter().enumerate() {
        let got = K::tau_general(&f64_state(s));
        let want = tau(&r, K::BASE, s, None);
        worst = worst.max(check(&got, &want, TOL, &format!("tau_general, state {i}")));
    }
    println!(
        "{}: tau_general vs truth, worst relative error {worst:e}",
        K::FIXTURE
    );
}

fn tau_fixed_is_the_truth_with_the_manipulator_still<K: Kernels>() {
    let (r, states) = states::<K>(2, STATES);
    let mut worst = 0.0_f64;
    for (i, s) in states.iter().enumerate() {
        let still = manipulator_still(K::BASE, s);
        let want = tau(&r, K::BASE, &still, None);
        // The mode reads no manipulator rate: the state's own rates must not matter.
        let got = K::tau_fixed(&f64_state(s));
        worst = worst.max(check(&got, &want, TOL, &format!("tau_fixed, state {i}")));
        let bias = K::bias_fixed(&f64_state(s));
        let want_bias = tau(
            &r,
            K::BASE,
            &joint_truth::without_accelerations(&still),
            None,
        );
        worst = worst.max(check(
            &bias,
            &want_bias,
            TOL,
            &format!("bias_fixed, state {i}"),
        ));
    }
    println!(
        "{}: tau_fixed and bias_fixed vs truth (manipulator qd = qdd = 0), worst relative error {worst:e}",
        K::FIXTURE
    );
}

fn tau_limited_is_the_truth_to_first_order<K: Kernels>() {
    let (r, states) = states::<K>(3, STATES);
    let mut worst = 0.0_f64;
    let mut c1_max = 0.0_f64;
    for (i, s) in states.iter().enumerate() {
        let at = |l: f64| tau(&r, K::BASE, &rates_scaled(&r, K::BASE, s, l), None);
        let (t0, tp, tm) = (at(0.0), at(1.0), at(-1.0));
        let want: Vec<f64> = (0..t0.len())
            .map(|k| {
                let c1 = (tp[k] - tm[k]) / 2.0;
                c1_max = c1_max.max(c1.abs());
                t0[k] + c1
            })
            .collect();
        let got = K::tau_limited(&f64_state(s));
        worst = worst.max(check(&got, &want, TOL, &format!("tau_limited, state {i}")));
        let bias = K::bias_limited(&f64_state(s));
        let zero = joint_truth::without_accelerations(s);
        let at = |l: f64| tau(&r, K::BASE, &rates_scaled(&r, K::BASE, &zero, l), None);
        let (t0, tp, tm) = (at(0.0), at(1.0), at(-1.0));
        let want_bias: Vec<f64> = (0..t0.len())
            .map(|k| t0[k] + (tp[k] - tm[k]) / 2.0)
            .collect();
        worst = worst.max(check(
            &bias,
            &want_bias,
            TOL,
            &format!("bias_limited, state {i}"),
        ));
    }
    println!(
        "{}: tau_limited and bias_limited vs truth c0 + c1, worst relative error {worst:e} (largest |c1| {c1_max:e})",
        K::FIXTURE
    );
}

fn mass_matrix_is_the_truth<K: Kernels>() {
    let (r, states) = states::<K>(4, STATES);
    let n = K::DOF;
    let (mut worst_m, mut worst_split, mut worst_t) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut min_eig = f64::INFINITY;
    for (i, s) in states.iter().enumerate() {
        let g = f64_state(s);
        let m = K::mass_matrix(&g);
        let want = mass_matrix_numeric(&r, K::BASE, s);
        worst_m = worst_m.max(check(
            m.as_slice(),
            want.as_slice(),
            TOL,
            &format!("mass_matrix, state {i}"),
        ));
        assert_eq!(m, m.transpose(), "mass_matrix, state {i}: not symmetric");
        assert!(
            m.clone().cholesky().is_some(),
            "mass_matrix, state {i}: not positive definite\n{m}"
        );
        min_eig = min_eig.min(m.clone().symmetric_eigenvalues().min());
        // tau = M q̈ + h.
        let acc = DVector::from_vec(accelerations(K::BASE, s));
        let h = DVector::from_vec(K::bias_general(&g));
        let t = K::tau_general(&g);
        let split = &m * acc + h;
        worst_split = worst_split.max(check(
            split.as_slice(),
            &t,
            TOL,
            &format!("M qdd + bias_general vs tau_general, state {i}"),
        ));
        // T = ½ uᵀ M u.
        let u = DVector::from_vec(rates(s));
        let energy = 0.5 * u.dot(&(&m * &u));
        let want_t = kinetic_energy(&r, K::BASE, s);
        worst_t = worst_t.max(check(
            &[energy],
            &[want_t],
            TOL,
            &format!("kinetic energy, state {i}"),
        ));
    }
    assert_eq!(n, K::DOF);
    println!(
        "{}: mass_matrix vs truth {worst_m:e}; M qdd + h vs tau {worst_split:e}; ½ uᵀMu vs T {worst_t:e}; smallest eigenvalue of M {min_eig:e}",
        K::FIXTURE
    );
}

// ---------------------------------------------------------------------------------------------
// The energy balance, without the truth
// ---------------------------------------------------------------------------------------------

/// dT/dt = u · τ along the trajectory through the state with its accelerations constant, where
/// T = ½ uᵀ M(q) u is the kernel's own and its time derivative is exact in dual numbers: each
/// coordinate is `q + ε q̇`, each rate `q̇ + ε q̈`; a floating base's orientation `R + ε [Ω]× R`,
/// its rates `Ω + ε Ω̇` and `v + ε a`.
fn energy_balance<K: Kernels>() {
    let (_, states) = states::<K>(5, STATES);
    let mut worst = 0.0_f64;
    for (i, s) in states.iter().enumerate() {
        let g = f64_state(s);
        let d = |x: f64, dx: f64| Dual64::new(x, dx);
        let dv = |x: &Vector3<f64>, dx: &Vector3<f64>| Vector3::from_fn(|k, _| d(x[k], dx[k]));
        let rd = skew(&g.omega) * g.r;
        let dual = GState {
            q: g.q.iter().zip(&g.qd).map(|(x, dx)| d(*x, *dx)).collect(),
            qd: g.qd.iter().zip(&g.qdd).map(|(x, dx)| d(*x, *dx)).collect(),
            qdd: g.qdd.iter().map(|x| d(*x, 0.0)).collect(),
            r: Matrix3::from_fn(|a, b| d(g.r[(a, b)], rd[(a, b)])),
            omega: dv(&g.omega, &g.domega),
            domega: dv(&g.domega, &Vector3::zeros()),
            v: dv(&g.v, &g.a),
            a: dv(&g.a, &Vector3::zeros()),
        };
        let m = K::mass_matrix(&dual);
        let mut u: Vec<Dual64> = Vec::new();
        if K::BASE == Base::Floating {
            u.extend(dual.v.iter());
            u.extend(dual.omega.iter());
        }
        u.extend(&dual.qd);
        let n = u.len();
        let mut energy = Dual64::new(0.0, 0.0);
        for a in 0..n {
            for b in 0..n {
                energy += u[a] * m[(a, b)] * u[b];
            }
        }
        let de_dt = 0.5 * energy.eps;
        let t = K::tau_general(&g);
        let rates = rates(s);
        let power: f64 = rates.iter().zip(&t).map(|(u, t)| u * t).sum();
        let scale: f64 = rates.iter().zip(&t).map(|(u, t)| (u * t).abs()).sum();
        let e = (de_dt - power).abs() / scale.max(1.0);
        assert!(
            e <= TOL,
            "energy balance, state {i}: dT/dt {de_dt} vs u·τ {power} (relative {e:e})"
        );
        worst = worst.max(e);
    }
    println!(
        "{}: energy balance dT/dt (dual numbers) vs u·τ, worst relative error {worst:e} (of Σ|u_k τ_k|, floor 1)",
        K::FIXTURE
    );
}

// ---------------------------------------------------------------------------------------------
// Other scalars
// ---------------------------------------------------------------------------------------------

fn in_f32<K: Kernels>() {
    let (_, states) = states::<K>(6, 200);
    let (mut worst_t, mut worst_m) = (0.0_f64, 0.0_f64);
    for (i, s) in states.iter().enumerate() {
        let g = f64_state(s);
        let g32 = GState::of(s, |x| x as f32);
        let t: Vec<f64> = K::tau_general(&g32).iter().map(|x| *x as f64).collect();
        worst_t = worst_t.max(check(
            &t,
            &K::tau_general(&g),
            1e-3,
            &format!("tau_general in f32, state {i}"),
        ));
        let m: Vec<f64> = K::mass_matrix(&g32).iter().map(|x| *x as f64).collect();
        worst_m = worst_m.max(check(
            &m,
            K::mass_matrix(&g).as_slice(),
            1e-3,
            &format!("mass_matrix in f32, state {i}"),
        ));
    }
    println!(
        "{}: f32 vs f64 kernels, worst relative error tau {worst_t:e}, M {worst_m:e}",
        K::FIXTURE
    );
}

fn in_dual_numbers<K: Kernels>() {
    let (_, states) = states::<K>(7, 200);
    let h = 1e-5;
    // The coordinate differentiated: a joint in the middle of the chain.
    let k = base_coords(K::BASE) + 1;
    let (mut worst_v, mut worst_d) = (0.0_f64, 0.0_f64);
    for (i, s) in states.iter().enumerate() {
        let g = f64_state(s);
        let mut dual = GState::of(s, |x| Dual64::new(x, 0.0));
        dual.q[k].eps = 1.0;
        let got = K::tau_general(&dual);
        let value: Vec<f64> = got.iter().map(|x| x.re).collect();
        let derivative: Vec<f64> = got.iter().map(|x| x.eps).collect();
        worst_v = worst_v.max(check(
            &value,
            &K::tau_general(&g),
            1e-12,
            &format!("tau_general in Dual64 (value), state {i}"),
        ));
        let shifted = |t: f64| {
            let mut g = g.clone();
            g.q[k] += t;
            K::tau_general(&g)
        };
        let (p, m) = (shifted(h), shifted(-h));
        let fd: Vec<f64> = p.iter().zip(&m).map(|(p, m)| (p - m) / (2.0 * h)).collect();
        worst_d = worst_d.max(check(
            &derivative,
            &fd,
            1e-6,
            &format!("d tau / d q[{k}] in Dual64 vs central difference, state {i}"),
        ));
    }
    println!(
        "{}: Dual64 value vs f64 {worst_v:e}; d tau/d q[{k}] vs central difference (h = {h}) {worst_d:e}",
        K::FIXTURE
    );
}

macro_rules! tests_of {
    ($m:ident, $ty:ident) => {
        mod $m {
            use super::*;
            #[test]
            fn coordinates_in_the_truth_s_order() {
                layout::<$ty>();
            }
            #[test]
            fn tau_general() {
                tau_general_is_the_truth::<$ty>();
            }
            #[test]
            fn tau_fixed() {
                tau_fixed_is_the_truth_with_the_manipulator_still::<$ty>();
            }
            #[test]
            fn tau_limited() {
                tau_limited_is_the_truth_to_first_order::<$ty>();
            }
            #[test]
            fn mass_matrix() {
                mass_matrix_is_the_truth::<$ty>();
            }
            #[test]
            fn energy_balance_in_dual_numbers() {
                energy_balance::<$ty>();
            }
            #[test]
            fn f32() {
                in_f32::<$ty>();
            }
            #[test]
            fn dual64() {
                in_dual_numbers::<$ty>();
            }
        }
    };
}

tests_of!(arm7_planar, Arm7);
tests_of!(paper_floating, Paper);
tests_of!(lift_planar, Lift);

// ---------------------------------------------------------------------------------------------
// Batched
// ---------------------------------------------------------------------------------------------

/// States per batched check: two chunks of 8 lanes and a tail, so that the 4- and 8-lane
/// kernels each run on full chunks and one short chunk (of 1 and of 5 states).
const BATCHED: usize = 21;

/// Every kernel of robot `$m` batched, bit for bit the scalar kernel: on one f64 lane (the same
/// function on the same scalar), and on `WideF64x4`, `WideF64x8` and, in f32, `WideF32x8`, each lane, those of
/// the short last call too (21 states: a tail of 1 past four, of 5 past eight), the sines and
/// cosines being the same operations on a lane as on the scalar (`emit/trig.rs`); outputs start
/// as NaN, so one left unwritten fails; with `out` of another length, shorter or longer,
/// `LengthMismatch` and nothing written.
macro_rules! batched_of {
    ($name:ident, $m:ident, $ty:ident) => {
        #[test]
        fn $name() {
            // A debug build keeps each temporary of a kernel in its frame, 64 bytes each on
            // eight f64 lanes: arm7's mass matrix can take more than a test thread's 2 MiB of
            // stack. The body runs in a thread with a main thread's 8 MiB.
            stack::with_main_stack(body);

            fn body() {
                use dtilde_generated::{WideF32x8, WideF64x4, WideF64x8};
                let (_, states) = states::<$ty>(9, BATCHED);
                let js: Vec<$m::JointState<f64>> =
                    states.iter().map(|s| $m::state(&f64_state(s))).collect();
                let js32: Vec<$m::JointState<f32>> = states
                    .iter()
                    .map(|s| $m::state(&GState::of(s, |x| x as f32)))
                    .collect();
                macro_rules! check_kernel {
                    ($kernel:ident, $batch:ident) => {{
                        let want: Vec<_> = js.iter().map($m::$kernel).collect();
                        let mut out: Vec<_> = want.iter().map(|w| w.map(|_| f64::NAN)).collect();
                        $m::$batch::<f64>(&js, &mut out).unwrap();
                        assert_eq!(out, want, "{}: one lane", stringify!($kernel));
                        out.iter_mut().for_each(|o| o.fill(f64::NAN));
                        $m::$batch::<WideF64x4>(&js, &mut out).unwrap();
                        assert_eq!(out, want, "{}: WideF64x4 lanes", stringify!($kernel));
                        out.iter_mut().for_each(|o| o.fill(f64::NAN));
                        $m::$batch::<WideF64x8>(&js, &mut out).unwrap();
                        assert_eq!(out, want, "{}: WideF64x8 lanes", stringify!($kernel));

                        let want32: Vec<_> = js32.iter().map($m::$kernel).collect();
                        let mut out32: Vec<_> =
                            want32.iter().map(|w| w.map(|_| f32::NAN)).collect();
                        $m::$batch::<WideF32x8>(&js32, &mut out32).unwrap();
                        assert_eq!(out32, want32, "{}: WideF32x8 lanes", stringify!($kernel));

                        // `out` shorter and longer than `states`: an error, nothing written; no
                        // states, no outputs: nothing to do.
                        for len in [BATCHED - 1, BATCHED + 1] {
                            let mut wrong: Vec<_> = (0..len).map(|_| out[0].map(|_| 0.0)).collect();
                            assert_eq!(
                                $m::$batch::<WideF64x4>(&js, &mut wrong),
                                Err($m::LengthMismatch {
                                    states: BATCHED,
                                    out: len
                                })
                            );
                            assert!(
                                wrong.iter().all(|w| w.iter().all(|x| *x == 0.0)),
                                "nothing written"
                            );
                        }
                        assert_eq!($m::$batch::<WideF64x4>(&js[..0], &mut out[..0]), Ok(()));

                        // States kept in lanes of four and of eight: lane i of the kernel on
                        // them is the kernel on state i, and reads back as that state.
                        macro_rules! kept {
                            ($lanes:ty, $n:literal) => {
                                for (c, w) in js.chunks_exact($n).zip(want.chunks_exact($n)) {
                                    let lanes = $m::JointState::<$lanes>::from_lanes(c).unwrap();
                                    let value = $m::$kernel(&lanes);
                                    for i in 0..$n {
                                        assert_eq!(lanes.lane(i), Some(c[i]));
                                        assert_eq!(nalgebra::SimdValue::extract(&value, i), w[i]);
                                    }
                                    assert_eq!(lanes.lane($n), None);
                                    assert_eq!($m::JointState::<$lanes>::from_lanes(&c[1..]), None);
                                }
                            };
                        }
                        kept!(WideF64x4, 4);
                        kept!(WideF64x8, 8);
                    }};
                }
                check_kernel!(tau_general, tau_general_batch);
                check_kernel!(tau_fixed, tau_fixed_batch);
                check_kernel!(tau_limited, tau_limited_batch);
                check_kernel!(bias_general, bias_general_batch);
                check_kernel!(bias_fixed, bias_fixed_batch);
                check_kernel!(bias_limited, bias_limited_batch);
                check_kernel!(mass_matrix, mass_matrix_batch);
            }
        }
    };
}

batched_of!(arm7_planar_batched, arm7, Arm7);
batched_of!(paper_floating_batched, paper, Paper);
batched_of!(lift_planar_batched, lift, Lift);

/// A spherical joint: a body turning freely about the joint's centre, with its orientation and
/// angular velocity as inputs. Its kernels take `R_s`, `w_s` and `dL_w_s` (the angular
/// acceleration, d̃_L w = d/dt w), all in the common basis but R_s, the rotation of the child
/// frame relative to its parent after the origin's rpy.
mod ball {
    dtilde_macros::kernels! {
        frame A;
        frame 0 in A fixed;
        /// The body on the ball joint `s`.
        frame L in 0 spherical s { origin o; rpy [0.3, -0.2, 0.5]; }
        vector o = [0.1, 0.2, 0.3] fixed in 0;
        vector c = [0.05, -0.1, 0.4] fixed in L;
        scalar m = 2;
        tensor I = [[0.3, 0.01, -0.02], [0.01, 0.25, 0.03], [-0.02, 0.03, 0.1]] fixed in L;
        body L in L { mass m; at o + c; inertia I; }
    }

    // The caller's own items named like the batched kernels' private helpers, beside
    // `kernels!`: the helpers live in a module of their own, so this compiling is the test.
    #[allow(dead_code)]
    fn pack_joint_state() {}
    #[allow(dead_code)]
    fn unpack_lanes() {}
    #[allow(dead_code)]
    fn pack() {}
}

/// The closed form of a rigid body turning about a fixed point O: M_O = I_O α + ω × (I_O ω), with
/// I_O = R (I + m (|c|² E − c cᵀ)) Rᵀ by the parallel-axis theorem, R the body's orientation
/// (the origin's rpy, Rz Ry Rx, then R_s). Written with nalgebra, independently of the engine.
#[test]
fn spherical_joint_matches_the_rigid_body_about_a_point() {
    use nalgebra::Rotation3;
    use rand::Rng;
    let mut rng = StdRng::seed_from_u64(17);
    let rpy = Rotation3::from_euler_angles(0.3, -0.2, 0.5);
    let c = Vector3::new(0.05, -0.1, 0.4);
    let m = 2.0;
    let i_c = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.1);
    let mut worst = 0.0f64;
    for _ in 0..STATES {
        let mut v = || Vector3::<f64>::from_fn(|_, _| rng.random_range(-2.0..2.0));
        let (axis, w, dw) = (v(), v(), v());
        let r_s = Rotation3::from_scaled_axis(axis);
        let r = (rpy * r_s).into_inner();
        let i_o = r
            * (i_c + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m)
            * r.transpose();
        let want_tau: Vector3<f64> = i_o * dw + w.cross(&(i_o * w));
        let state = ball::JointState {
            r_s: r_s.into_inner(),
            w_s: w,
            dl_w_s: dw,
        };
        let tau: nalgebra::SVector<f64, 3> = ball::tau_general(&state);
        let mass: nalgebra::SMatrix<f64, 3, 3> = ball::mass_matrix(&state);
        let bias: nalgebra::SVector<f64, 3> = ball::bias_general(&state);
        let i_o: Matrix3<f64> = i_o;
        let scale = want_tau.amax().max(1.0);
        worst = worst
            .max((Vector3::new(tau[0], tau[1], tau[2]) - want_tau).amax() / scale)
            .max((Matrix3::<f64>::from_fn(|i, j| mass[(i, j)]) - i_o).amax() / scale)
            .max((Vector3::new(bias[0], bias[1], bias[2]) - w.cross(&(i_o * w))).amax() / scale);
    }
    assert!(worst <= TOL, "worst relative error {worst:e}");
}

/// The spherical joint's batched kernels: its state has a matrix field (R_s) and vector fields
/// and no joint angle, so no sine or cosine: every lane is the scalar kernel's, bit for bit, on
/// `WideF64x4` and in f32 on `WideF32x8`, a short last call included (9 states).
#[test]
fn spherical_joint_batched_is_the_scalar_kernel_lane_by_lane() {
    use dtilde_generated::{WideF32x8, WideF64x4};
    use nalgebra::Rotation3;
    use rand::Rng;
    let mut rng = StdRng::seed_from_u64(18);
    let states: Vec<ball::JointState<f64>> = (0..9)
        .map(|_| {
            let mut v = || Vector3::<f64>::from_fn(|_, _| rng.random_range(-2.0..2.0));
            let (axis, w, dw) = (v(), v(), v());
            ball::JointState {
                r_s: Rotation3::from_scaled_axis(axis).into_inner(),
                w_s: w,
                dl_w_s: dw,
            }
        })
        .collect();
    let tau: Vec<_> = states.iter().map(ball::tau_general).collect();
    let mass: Vec<_> = states.iter().map(ball::mass_matrix).collect();
    let mut out = vec![nalgebra::SVector::<f64, 3>::repeat(f64::NAN); states.len()];
    ball::tau_general_batch::<WideF64x4>(&states, &mut out).unwrap();
    assert_eq!(out, tau);
    let mut out = vec![nalgebra::SMatrix::<f64, 3, 3>::repeat(f64::NAN); states.len()];
    ball::mass_matrix_batch::<WideF64x4>(&states, &mut out).unwrap();
    assert_eq!(out, mass);

    let states32: Vec<ball::JointState<f32>> = states
        .iter()
        .map(|s| ball::JointState {
            r_s: s.r_s.map(|x| x as f32),
            w_s: s.w_s.map(|x| x as f32),
            dl_w_s: s.dl_w_s.map(|x| x as f32),
        })
        .collect();
    let tau32: Vec<_> = states32.iter().map(ball::tau_general).collect();
    let mut out32 = vec![nalgebra::SVector::<f32, 3>::repeat(f32::NAN); states.len()];
    ball::tau_general_batch::<WideF32x8>(&states32, &mut out32).unwrap();
    assert_eq!(out32, tau32);
}

/// The sine and cosine the jointed kernels take (`__dtilde_lanes::sin_cos`, wide's polynomial
/// written over the kernel's scalar) against the library's f64 `sin` and `cos` (for f32 too, of
/// the f32 angle): the largest error in units of ε |v|, v the library's value (ε of the type, and
/// |v| taken as at least 2⁻¹⁰, since near a zero of the sine what a reduction leaves is an
/// absolute error), over angles up to ±1000 rad, ±8192, ±1e6 and ±1e8 (f32 past 8192, where its
/// own reduction stops being exact, through the f64 one, `emit/trig.rs`). Each lane of
/// `WideF64x4`, `WideF64x8` and `WideF32x8`, four and eight different angles at once, is the
/// scalar's bit for bit; the sine of −0 is −0; NaN, ±∞ and angles past the exact range (2²⁸ rad) give NaN.
#[test]
fn the_kernels_sines_and_cosines_are_the_librarys_within_two_eps() {
    use arm7::__dtilde_lanes::sin_cos;
    use dtilde_generated::{WideF32x8, WideF64x4, WideF64x8};
    use nalgebra::SimdValue;
    use rand::Rng;
    let mut rng = StdRng::seed_from_u64(90);
    let err =
        |got: f64, want: f64, eps: f64| (got - want).abs() / (want.abs().max(2f64.powi(-10)) * eps);
    let (eps64, eps32) = (f64::EPSILON, f32::EPSILON as f64);
    for range in [1000.0, 8192.0, 1e6, 1e8] {
        let (mut worst64, mut worst32) = (0.0f64, 0.0f64);
        for _ in 0..25_000 {
            let x: [f64; 8] = std::array::from_fn(|_| rng.random_range(-range..range));
            let x32 = x.map(|x| x as f32);
            let lanes64 = sin_cos(WideF64x4::from([x[0], x[1], x[2], x[3]]));
            let lanes8 = sin_cos(WideF64x8::from(x));
            let lanes32 = sin_cos(WideF32x8::from(x32));
            for (i, &x) in x.iter().enumerate() {
                let (s, c) = sin_cos(x);
                worst64 = worst64
                    .max(err(s, x.sin(), eps64))
                    .max(err(c, x.cos(), eps64));
                if i < 4 {
                    let lane = (
                        lanes64.0.extract(i).to_bits(),
                        lanes64.1.extract(i).to_bits(),
                    );
                    assert_eq!(lane, (s.to_bits(), c.to_bits()), "lane {i} of {x}");
                }
                let lane = (lanes8.0.extract(i).to_bits(), lanes8.1.extract(i).to_bits());
                assert_eq!(lane, (s.to_bits(), c.to_bits()), "lane {i} of eight, {x}");
                let (s, c) = sin_cos(x32[i]);
                let lane = (
                    lanes32.0.extract(i).to_bits(),
                    lanes32.1.extract(i).to_bits(),
                );
                assert_eq!(lane, (s.to_bits(), c.to_bits()), "lane {i} of {}", x32[i]);
                let t = x32[i] as f64;
                worst32 =
                    worst32
                        .max(err(s as f64, t.sin(), eps32))
                        .max(err(c as f64, t.cos(), eps32));
            }
        }
        println!("|x| < {range}: worst f64 {worst64:.3} eps |v|, f32 {worst32:.3} eps |v|");
        assert!(
            worst64 <= 2.0 && worst32 <= 2.0,
            "|x| < {range}: f64 {worst64}, f32 {worst32}"
        );
    }
    for x in [
        0.0,
        -0.0,
        1e-300,
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::PI,
        -3.0 * std::f64::consts::FRAC_PI_4,
    ] {
        let (s, c) = sin_cos(x);
        assert!(
            err(s, x.sin(), eps64) <= 1.0 && err(c, x.cos(), eps64) <= 1.0,
            "{x}: {s} {c}"
        );
    }
    // The sign of zero: sin(-0) = -0, as the library's.
    assert!(sin_cos(-0.0f64).0.is_sign_negative() && sin_cos(-0.0f32).0.is_sign_negative());
    assert!(sin_cos(0.0f64).0.is_sign_positive() && sin_cos(0.0f32).0.is_sign_positive());
    // Not a number, infinite, or past the range where the reduction is exact (2^28 rad; f32
    // past 8192 rad is reduced in f64): NaN, on every lane too.
    for x in [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        2.7e8,
        -3e8,
        1e20,
        1e300,
    ] {
        let (s, c) = sin_cos(x);
        assert!(s.is_nan() && c.is_nan(), "{x}: {s} {c}");
        let (s, c) = sin_cos(WideF64x4::from([0.5, x, 0.5, 0.5]));
        assert!(s.extract(1).is_nan() && c.extract(1).is_nan() && s.extract(0) == 0.5f64.sin());
        let (s, c) = sin_cos(WideF64x8::from([0.5, 0.5, 0.5, 0.5, 0.5, x, 0.5, 0.5]));
        assert!(s.extract(5).is_nan() && c.extract(5).is_nan() && s.extract(7) == sin_cos(0.5).0);
    }
    for x in [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        2.7e8,
        -3e8,
        1e30,
    ] {
        let (s, c) = sin_cos(x);
        assert!(s.is_nan() && c.is_nan(), "{x}: {s} {c}");
        let (s, c) = sin_cos(WideF32x8::from([0.5, 0.5, x, 0.5, 9000.5, 0.5, 0.5, 0.5]));
        assert!(
            s.extract(2).is_nan() && c.extract(2).is_nan() && s.extract(0) == sin_cos(0.5f32).0
        );
        assert_eq!((s.extract(4), c.extract(4)), sin_cos(9000.5f32));
    }
    // Either side of 8192 rad, where f32 goes over to the reduction in f64, and on a wheel of a
    // robot that has driven far (2^24 rad, every f32 an integer there): within 2 eps |v|.
    for x in [
        8191.5f32,
        8192.0,
        8192.001,
        -8193.0,
        1.0e5,
        16_777_216.0,
        -2.6e8,
    ] {
        let (s, c) = sin_cos(x);
        let t = x as f64;
        assert!(
            err(s as f64, t.sin(), eps32) <= 2.0 && err(c as f64, t.cos(), eps32) <= 2.0,
            "{x}: {s} {c}, the library's {} {}",
            t.sin(),
            t.cos()
        );
    }
}
