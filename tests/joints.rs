//! Jointed models (SPEC section 9) against the independent numeric truth of
//! `support/joint_truth.rs` (forward kinematics in jets, point clouds, d'Alembert; nothing of the
//! engine).
//!
//! What it proves:
//! - For both URDF fixtures (arm7, paper_robot) on every base (fixed, planar, floating), the model
//!   `dtilde import` writes, interpreted, gives the truth's `tau` on random states in every mode:
//!   `general` the truth itself; `fixed` the truth with every manipulator joint's q̇ and q̈ zero
//!   (the base keeps its motion); `limited` the part of degree zero and one of the truth in the
//!   angular rates the importer names small (revolute joints' q̇ and a planar base's yaw rate; a
//!   floating base's Ω is not among them: the importer's `limited` names scalars only), read off
//!   τ(λ) = c0 + c1 λ + c2 λ² at λ = 0, ±1 as c0 + c1 = τ(0) + (τ(1) − τ(−1))/2. Each of the
//!   fixed and limited modes is checked to drop something (its truth differs from the general).
//! - `mass_matrix` is the truth's M, exactly symmetric (mirrored), positive definite, with
//!   `M q̈ + bias = tau`, and ½ q̇ᵀ M q̇ is the truth's kinetic energy (a floating base's
//!   generalised velocity: v, Ω, then the joints' q̇); in the fixed and limited modes the mass
//!   matrix is the general one and `bias` is the mode's `tau` with every acceleration zero.
//! - The same for a model written by hand with symbolic constants (a planar base, two revolute
//!   joints and a prismatic one, the only prismatic joint here: the fixtures have none), its
//!   constants given as inputs, against the truth of the same robot written as a URDF.
//! - With `gravity [0, 0, -9.81] in A;` the interpreter's `tau` and `bias` are the truth's with
//!   gravity, at rest too.
//! - The binary end to end: `import` writes `model_text`; `--model FILE inputs tau` lists exactly
//!   names the truth's state fills (all of them but the base's position and velocity); `eval tau`
//!   equals the truth; a missing input, an unknown one, a non-number and a `base_R` that is not a
//!   rotation exit 2 with one line naming the input.
//! - Snapshots of `show tau` (every mode, Unicode and LaTeX), `show mass_matrix` and `show bias`
//!   for the hand-written model (tests/snapshots/joints__hand_*.snap).
//!
//! Tolerance: an entry's error is at most `TOL · max|τ_truth| + FLOOR`, the maximum over the
//! state's entries (TOL = 1e-10, FLOOR = 1e-12; the errors seen are below 1e-4 of that bound,
//! i.e. about 1e-14 relative). The interpreter is run through the same steps as
//! `dtilde::cli::joints::eval` (forms derived once per model and mode, then `coordinates::values`
//! and `project` per state) and checked bit for bit against `eval_named` (inputs after their
//! trip through JSON) on the first state of every case.
//!
//! State counts ([`states`]): `cargo test --release --test joints` runs 1000 states per `tau`
//! case (fixture × base × mode) and 300 for the mass matrix and gravity; the dev profile
//! (opt-level 0 for the engine) runs a few, since there one arm7 derivation takes seconds and one
//! arm7 state through the interpreter about 0.3 s; `DTILDE_JOINT_STATES=N` sets every count.

#[path = "support/joint_truth.rs"]
mod joint_truth;

use dtilde::cli::joints::{eval_named, JointValue};
use dtilde_symbolic::joints::coordinates::{self, Numeric};
use dtilde_symbolic::joints::JointForms;
use dtilde_symbolic::urdf::{model_text, Base as ImportBase};
use dtilde_symbolic::{Format, Model, VPoly, Value};
use joint_truth::{
    base_coords, bias, fixture, kinetic_energy, mass_matrix_numeric, random_state, rates, tau,
    Base, JointKind, Robot, State,
};
use nalgebra::{DMatrix, DVector, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

const FIXTURES: [&str; 2] = ["arm7", "paper_robot"];
const BASES: [Base; 3] = [Base::Fixed, Base::Planar, Base::Floating];
const MODES: [&str; 3] = ["general", "fixed", "limited"];
const TOL: f64 = 1e-10;
const FLOOR: f64 = 1e-12;
/// What a number of random states is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Check {
    /// `tau` per fixture × base × mode.
    Tau,
    /// The mass matrix, bias and energy per fixture × base.
    Mass,
    /// `tau` and `bias` with gravity per fixture × base.
    Gravity,
    /// The states of a case also run through `eval_named`, which derives again each time and
    /// must agree bit for bit.
    CrossChecked,
}

/// Whether the engine is optimised (`cargo test --release`).
const OPTIMISED: bool = !cfg!(debug_assertions);

/// The random states per case: `DTILDE_JOINT_STATES` if set (every case but the cross-checks);
/// else, optimised, 1000 for `tau` and 300 for the others; else (the dev profile, opt-level 0
/// for the engine, where one arm7 state costs about 0.3 s through the interpreter and one
/// derivation of arm7 3 to 10 s) 30 and 20 for paper_robot and the hand model, 2 for arm7.
fn states(fixture: &str, check: Check) -> usize {
    let arm7 = fixture == "arm7";
    if check == Check::CrossChecked {
        return if OPTIMISED || !arm7 { 1 } else { 0 };
    }
    if let Some(n) = std::env::var("DTILDE_JOINT_STATES")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        return n;
    }
    match (OPTIMISED, check, arm7) {
        (true, Check::Tau, _) => 1000,
        (true, _, _) => 300,
        (false, _, true) => 2,
        (false, Check::Tau, false) => 30,
        (false, _, false) => 20,
    }
}

// ---------------------------------------------------------------------------------------------
// The engine's side
// ---------------------------------------------------------------------------------------------

fn import_base(base: Base) -> ImportBase {
    match base {
        Base::Fixed => ImportBase::Fixed,
        Base::Planar => ImportBase::Planar,
        Base::Floating => ImportBase::Floating,
    }
}

fn urdf_text(name: &str) -> String {
    let path = format!(
        "{}/tests/fixtures/urdf/{name}.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn imported(name: &str, base: Base) -> String {
    model_text(&urdf_text(name), import_base(base)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn parse(text: &str) -> Model {
    Model::parse(text).unwrap_or_else(|e| panic!("the model parses: {e}\n{text}"))
}

/// A model's forms in one mode, evaluated as `dtilde::cli::joints::eval` does, without deriving
/// again per state.
struct Interpreter<'m> {
    model: &'m Model,
    forms: JointForms,
    mode: String,
}

impl<'m> Interpreter<'m> {
    fn new(model: &'m Model, mode: &str) -> Self {
        let forms = model
            .joint_forms(mode)
            .unwrap_or_else(|e| panic!("joint forms in {mode}: {e}"));
        Interpreter {
            model,
            forms,
            mode: mode.into(),
        }
    }

    fn parts(&self, quantity: &str) -> Vec<&(dtilde_symbolic::symbols::Letter, VPoly)> {
        match quantity {
            "tau" => self.forms.tau.iter().collect(),
            "bias" => self.forms.bias.iter().collect(),
            "mass_matrix" => self.forms.mass_matrix.iter().flatten().collect(),
            _ => panic!("no quantity {quantity}"),
        }
    }

    /// The input names of a quantity, as `dtilde inputs` lists them.
    fn input_names(&self, quantity: &str) -> Vec<String> {
        let joints = self.model.joints().expect("a jointed model");
        let parts = self.parts(quantity);
        let f: Vec<&VPoly> = parts.iter().map(|(_, f)| f).collect();
        let axes: Vec<_> = parts.iter().map(|(a, _)| *a).collect();
        coordinates::input_names(self.model, joints, &f, &axes)
            .into_iter()
            .map(|(n, _)| n)
            .collect()
    }

    /// `tau` or `bias` as an array; `mass_matrix` row by row, the lower triangle mirrored.
    fn eval(&self, quantity: &str, named: &BTreeMap<String, Value>) -> Vec<f64> {
        let joints = self.model.joints().expect("a jointed model");
        let parts = self.parts(quantity);
        let f: Vec<&VPoly> = parts.iter().map(|(_, f)| f).collect();
        let axes: Vec<_> = parts.iter().map(|(a, _)| *a).collect();
        let mut ar = Numeric {
            model: self.model,
            inputs: named,
            missing: None,
        };
        let values = coordinates::values(&mut ar, self.model, joints, &f, &axes);
        assert_eq!(ar.missing, None, "an input is missing");
        let numbers: Vec<f64> = parts
            .iter()
            .map(|(a, form)| coordinates::project(&values, *a, form))
            .collect();
        if quantity != "mass_matrix" {
            return numbers;
        }
        let n = joints.entries.len();
        let mut upper = BTreeMap::new();
        let mut k = 0;
        for i in 0..n {
            for j in i..n {
                upper.insert((i, j), numbers[k]);
                k += 1;
            }
        }
        (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| upper[&(i.min(j), i.max(j))])
            .collect()
    }

    /// The same through `dtilde::cli::joints::eval_named`, with exactly the inputs it lists,
    /// and [`Interpreter::eval`] of the inputs as they come back from their JSON text (serde_json
    /// reads a number back to within an ulp, not always bit for bit).
    fn eval_cli(&self, quantity: &str, named: &BTreeMap<String, Value>) -> (Vec<f64>, Vec<f64>) {
        let back = through_json(named);
        (self.eval_named(quantity, named), self.eval(quantity, &back))
    }

    fn eval_named(&self, quantity: &str, named: &BTreeMap<String, Value>) -> Vec<f64> {
        let names = self.input_names(quantity);
        let only: BTreeMap<String, Value> = named
            .iter()
            .filter(|(k, _)| names.contains(k))
            .map(|(k, v)| (k.clone(), *v))
            .collect();
        match eval_named(self.model, quantity, &self.mode, &only) {
            Ok(JointValue::Array(v)) => v,
            Ok(JointValue::Matrix(rows)) => rows.into_iter().flatten().collect(),
            Err(e) => panic!("eval_named {quantity} [{}]: {e}", self.mode),
        }
    }
}

/// The inputs as they are after a trip through their JSON text.
fn through_json(named: &BTreeMap<String, Value>) -> BTreeMap<String, Value> {
    let x = |v: f64| -> f64 {
        serde_json::from_str(&serde_json::Value::from(v).to_string()).expect("a number")
    };
    named
        .iter()
        .map(|(k, v)| {
            let v = match v {
                Value::Scalar(s) => Value::Scalar(x(*s)),
                Value::Vector(c) => Value::Vector(c.map(x)),
                Value::Tensor(r) => Value::Tensor(r.map(|row| row.map(x))),
            };
            (k.clone(), v)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The truth's state, named as the engine names its inputs
// ---------------------------------------------------------------------------------------------

/// The coordinate labels of `q`, in order: a planar base's, then the moving joints'.
fn labels(robot: &Robot, base: Base) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    if base == Base::Planar {
        out.extend(["base_x", "base_y", "base_yaw"].map(String::from));
    }
    out.extend(robot.joint_names.iter().cloned());
    out
}

/// Every input a jointed model of `robot` on `base` can take, from a truth state.
fn named(robot: &Robot, base: Base, state: &State) -> BTreeMap<String, Value> {
    let mut out = BTreeMap::new();
    for (i, label) in labels(robot, base).iter().enumerate() {
        out.insert(format!("q_{label}"), Value::Scalar(state.q[i]));
        out.insert(format!("qd_{label}"), Value::Scalar(state.qd[i]));
        out.insert(format!("qdd_{label}"), Value::Scalar(state.qdd[i]));
    }
    if let Some(f) = &state.floating {
        let v = |x: &Vector3<f64>| Value::Vector([x.x, x.y, x.z]);
        let rows = [0, 1, 2].map(|i| [0, 1, 2].map(|j| f.r[(i, j)]));
        out.insert("base_R".into(), Value::Tensor(rows));
        out.insert("base_p".into(), Value::Vector([0.0; 3]));
        out.insert("base_v".into(), v(&f.v));
        out.insert("dA_base_v".into(), v(&f.a));
        out.insert("Omega".into(), v(&f.omega));
        out.insert("d0_Omega".into(), v(&f.domega));
    }
    out
}

/// The state with every manipulator joint's rate and acceleration zero.
fn manipulator_still(base: Base, state: &State) -> State {
    let mut s = state.clone();
    for i in base_coords(base)..s.q.len() {
        s.qd[i] = 0.0;
        s.qdd[i] = 0.0;
    }
    s
}

/// The indices in `qd` of the rates the importer's limited mode declares small: a planar base's
/// yaw rate and every revolute (or continuous) joint's rate; a floating base's Ω is scaled too
/// (`limited_truth`).
fn small_rates(robot: &Robot, base: Base) -> Vec<usize> {
    let off = base_coords(base);
    let mut out = Vec::new();
    if base == Base::Planar {
        out.push(2);
    }
    for link in &robot.links {
        if let Some(j) = &link.joint {
            if let (Some(k), JointKind::Revolute | JointKind::Continuous) = (j.coord, j.kind) {
                out.push(off + k);
            }
        }
    }
    out.sort();
    out
}

/// `c0 + c1` of τ(λ) = c0 + c1 λ + c2 λ², the rates at `small` scaled by λ: τ(0) + (τ(1) − τ(−1))/2.
fn limited_truth(robot: &Robot, base: Base, state: &State, small: &[usize]) -> Vec<f64> {
    let scaled = |lambda: f64| {
        let mut s = state.clone();
        for &i in small {
            s.qd[i] *= lambda;
        }
        // A floating base's angular velocity is an angular rate too (the importer's `limited`
        // names `Omega`).
        if let Some(f) = s.floating.as_mut().filter(|_| base == Base::Floating) {
            f.omega *= lambda;
        }
        tau(robot, base, &s, None)
    };
    let (t0, tp, tm) = (scaled(0.0), scaled(1.0), scaled(-1.0));
    (0..t0.len())
        .map(|i| t0[i] + 0.5 * (tp[i] - tm[i]))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Comparisons
// ---------------------------------------------------------------------------------------------

/// The worst error of `got` against `want`, in units of `max|want| · TOL + FLOOR`: at most 1
/// passes.
fn error_ratio(got: &[f64], want: &[f64]) -> (f64, usize) {
    assert_eq!(got.len(), want.len(), "lengths");
    let scale = want.iter().fold(0.0_f64, |s, x| s.max(x.abs()));
    let bound = TOL * scale + FLOOR;
    let mut worst = (0.0, 0);
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let r = (g - w).abs() / bound;
        // A NaN error counts as the worst.
        if r.is_nan() || r > worst.0 {
            worst = (r, i);
        }
    }
    worst
}

fn assert_close(got: &[f64], want: &[f64], what: &str) {
    let (ratio, i) = error_ratio(got, want);
    assert!(
        ratio <= 1.0,
        "{what}: entry {i}: {} vs truth {} (error {:e} > {:e})\n got {got:?}\nwant {want:?}",
        got[i],
        want[i],
        (got[i] - want[i]).abs(),
        TOL * want.iter().fold(0.0_f64, |s, x| s.max(x.abs())) + FLOOR
    );
}

fn robot(name: &str) -> Robot {
    Robot::from_urdf(&fixture(name))
}

// ---------------------------------------------------------------------------------------------
// 1, 2. tau in every mode; the mass matrix, the bias and the energy
// ---------------------------------------------------------------------------------------------

/// The generalised accelerations in the order of `tau`'s entries (a floating base's `a`, `Ω̇`
/// first), as `mass_matrix_numeric` takes them.
fn accelerations(state: &State) -> Vec<f64> {
    let mut out = Vec::new();
    if let Some(f) = &state.floating {
        out.extend(f.a.iter());
        out.extend(f.domega.iter());
    }
    out.extend(&state.qdd);
    out
}

/// A fixture on a base: its model derived once in every mode, then `tau` in every mode against
/// the truth, and the mass matrix, bias and energy.
fn check_case(name: &str, base: Base) {
    check_model(
        name,
        &robot(name),
        &imported(name, base),
        base,
        &BTreeMap::new(),
    );
}

/// [`check_case`] for any model of `robot` on `base`: `constants` are the inputs of the constants
/// the model keeps as symbols.
fn check_model(
    name: &str,
    robot: &Robot,
    text: &str,
    base: Base,
    constants: &BTreeMap<String, Value>,
) {
    let start = Instant::now();
    let model = parse(text);
    let small = small_rates(robot, base);
    let mut report = Vec::new();
    let seed = |k: u64| {
        let f = name
            .bytes()
            .fold(0u64, |h, b| h.wrapping_mul(31).wrapping_add(b as u64));
        let b = BASES.iter().position(|x| *x == base).unwrap() as u64;
        StdRng::seed_from_u64(k * 1000 + f % 1000 * 10 + b)
    };
    let named = |robot: &Robot, base: Base, state: &State| {
        let mut out = named(robot, base, state);
        out.extend(constants.iter().map(|(k, v)| (k.clone(), *v)));
        out
    };
    let mut interps = Vec::new();
    for (mi, mode) in MODES.iter().enumerate() {
        let t0 = Instant::now();
        let interp = Interpreter::new(&model, mode);
        let derive_time = t0.elapsed();
        let t0 = Instant::now();
        let names: BTreeSet<String> = interp.input_names("tau").into_iter().collect();
        let mut rng = seed(1 + mi as u64);
        let mut worst = 0.0_f64;
        let mut dropped = 0.0_f64;
        let n_states = states(name, Check::Tau);
        for k in 0..n_states {
            let state = random_state(robot, base, &mut rng);
            let inputs = named(robot, base, &state);
            let missing: Vec<&String> = names.iter().filter(|n| !inputs.contains_key(*n)).collect();
            assert!(missing.is_empty(), "{name}/{base:?}/{mode}: {missing:?}");
            let want = match *mode {
                "general" => tau(robot, base, &state, None),
                "fixed" => tau(robot, base, &manipulator_still(base, &state), None),
                _ => limited_truth(robot, base, &state, &small),
            };
            let got = interp.eval("tau", &inputs);
            if *mode != "general" {
                // How far the mode's truth is from the general one: the mode is not vacuous.
                let full = tau(robot, base, &state, None);
                let scale = full.iter().fold(0.0_f64, |s, x| s.max(x.abs()));
                let d = full
                    .iter()
                    .zip(&want)
                    .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
                dropped = dropped.max(d / scale);
            }
            if k < states(name, Check::CrossChecked) {
                let (cli, back) = interp.eval_cli("tau", &inputs);
                assert_eq!(cli, back, "{name}/{base:?}/{mode}: eval_named");
            }
            assert_close(&got, &want, &format!("{name}/{base:?}/{mode} state {k}"));
            worst = worst.max(error_ratio(&got, &want).0);
        }
        if *mode != "general" {
            assert!(
                dropped > 1e-3,
                "{name}/{base:?}/{mode}: the mode drops nothing ({dropped:e})"
            );
        }
        let dropped = if *mode == "general" {
            String::new()
        } else {
            format!(", the mode's truth up to {dropped:.2} max|τ| from the general")
        };
        report.push(format!(
            "{name}/{base:?}/{mode}: tau on {n_states} states, worst error {worst:.2e} of the \
             bound{dropped} (derive {derive_time:.1?}, states {:.1?})",
            t0.elapsed()
        ));
        interps.push(interp);
    }

    // The mass matrix, the bias and the energy, from the general forms.
    let general = &interps[0];
    let n = robot.dofs(base);
    let mut rng = seed(5);
    let (mut worst_m, mut worst_balance, mut worst_t) = (0.0_f64, 0.0_f64, 0.0_f64);
    let n_states = states(name, Check::Mass);
    for k in 0..n_states {
        let what = format!("{name}/{base:?} state {k}");
        let state = random_state(robot, base, &mut rng);
        let inputs = named(robot, base, &state);
        let m = general.eval("mass_matrix", &inputs);
        let h = general.eval("bias", &inputs);
        let t = general.eval("tau", &inputs);
        if k < states(name, Check::CrossChecked) {
            let (cli, back) = general.eval_cli("mass_matrix", &inputs);
            assert_eq!(cli, back, "{what}: mass_matrix by eval_named");
            let (cli, back) = general.eval_cli("bias", &inputs);
            assert_eq!(cli, back, "{what}: bias by eval_named");
        }
        assert_eq!(m.len(), n * n, "{what}: M is n×n");
        let mm = DMatrix::from_row_slice(n, n, &m);

        // The truth's M.
        let truth_m = mass_matrix_numeric(robot, base, &state);
        let truth_flat: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| truth_m[(i, j)])
            .collect();
        assert_close(&m, &truth_flat, &format!("{what}: mass_matrix"));
        worst_m = worst_m.max(error_ratio(&m, &truth_flat).0);

        // Symmetric bit for bit, positive definite.
        for i in 0..n {
            for j in 0..n {
                assert_eq!(
                    mm[(i, j)].to_bits(),
                    mm[(j, i)].to_bits(),
                    "{what}: M[{i},{j}]"
                );
            }
        }
        assert!(
            mm.clone().cholesky().is_some(),
            "{what}: M is not positive definite:\n{mm}"
        );

        // The bias is the truth's, and M q̈ + h = tau.
        assert_close(
            &h,
            &bias(robot, base, &state, None),
            &format!("{what}: bias"),
        );
        let qdd = DVector::from_vec(accelerations(&state));
        let balance: Vec<f64> = (&mm * qdd + DVector::from_vec(h.clone()))
            .iter()
            .copied()
            .collect();
        assert_close(&balance, &t, &format!("{what}: M q̈ + h = tau"));
        worst_balance = worst_balance.max(error_ratio(&balance, &t).0);

        // ½ q̇ᵀ M q̇ = T, the generalised rates a floating base's v and Ω first.
        let qd = DVector::from_vec(rates(&state));
        let energy = 0.5 * qd.dot(&(&mm * &qd));
        let truth_t = kinetic_energy(robot, base, &state);
        assert_close(&[energy], &[truth_t], &format!("{what}: ½ q̇ᵀ M q̇"));
        worst_t = worst_t.max(error_ratio(&[energy], &[truth_t]).0);

        // In the other modes: the mass matrix is the general one (the modes act on rates), the
        // bias is the mode's tau with every acceleration zero.
        if k < 3 {
            let still = named(robot, base, &joint_truth::without_accelerations(&state));
            for interp in &interps[1..] {
                let what = format!("{what} [{}]", interp.mode);
                assert_eq!(
                    interp.eval("mass_matrix", &inputs),
                    m,
                    "{what}: mass_matrix"
                );
                assert_close(
                    &interp.eval("bias", &inputs),
                    &interp.eval("tau", &still),
                    &format!("{what}: bias"),
                );
            }
        }
    }
    report.push(format!(
        "{name}/{base:?}: mass matrix on {n_states} states, worst errors: M {worst_m:.2e}, \
         M q̈ + h {worst_balance:.2e}, T {worst_t:.2e} of the bound"
    ));
    println!(
        "{}\n{name}/{base:?}: {:.1?}",
        report.join("\n"),
        start.elapsed()
    );
}

#[test]
fn arm7_fixed() {
    check_case("arm7", Base::Fixed);
}

#[test]
fn arm7_planar() {
    check_case("arm7", Base::Planar);
}

#[test]
fn arm7_floating() {
    check_case("arm7", Base::Floating);
}

#[test]
fn paper_robot_fixed() {
    check_case("paper_robot", Base::Fixed);
}

#[test]
fn paper_robot_planar() {
    check_case("paper_robot", Base::Planar);
}

#[test]
fn paper_robot_floating() {
    check_case("paper_robot", Base::Floating);
}

// ---------------------------------------------------------------------------------------------
// 3. Gravity
// ---------------------------------------------------------------------------------------------

#[test]
fn tau_with_gravity_equals_the_truth() {
    let start = Instant::now();
    let g = Vector3::new(0.0, 0.0, -9.81);
    for (fi, name) in FIXTURES.iter().enumerate() {
        let robot = robot(name);
        for (bi, base) in BASES.iter().copied().enumerate() {
            let text = format!("{}\ngravity [0, 0, -9.81] in A;\n", imported(name, base));
            let model = parse(&text);
            let interp = Interpreter::new(&model, "general");
            let mut rng = StdRng::seed_from_u64(3000 + (fi * 10 + bi) as u64);
            for k in 0..states(name, Check::Gravity) {
                let state = random_state(&robot, base, &mut rng);
                let inputs = named(&robot, base, &state);
                let what = format!("{name}/{base:?} with gravity, state {k}");
                let got = interp.eval("tau", &inputs);
                if k < states(name, Check::CrossChecked) {
                    let (cli, back) = interp.eval_cli("tau", &inputs);
                    assert_eq!(cli, back, "{what}");
                }
                assert_close(&got, &tau(&robot, base, &state, Some(g)), &what);
                // Gravity enters the bias, not the mass matrix.
                assert_close(
                    &interp.eval("bias", &inputs),
                    &bias(&robot, base, &state, Some(g)),
                    &format!("{what}: bias"),
                );
            }
            // Gravity alone: at rest, tau is the truth's static load (the base's part included).
            let mut rest = random_state(&robot, base, &mut rng);
            rest = joint_truth::without_accelerations(&rest);
            rest.qd.iter_mut().for_each(|x| *x = 0.0);
            if let Some(f) = &mut rest.floating {
                f.v = Vector3::zeros();
                f.omega = Vector3::zeros();
            }
            let got = interp.eval("tau", &named(&robot, base, &rest));
            let want = tau(&robot, base, &rest, Some(g));
            assert!(
                want.iter().any(|x| x.abs() > 1.0),
                "{name}/{base:?}: a load"
            );
            assert_close(&got, &want, &format!("{name}/{base:?} at rest"));
        }
    }
    println!("gravity: {:.1?}", start.elapsed());
}

// ---------------------------------------------------------------------------------------------
// 4. The binary end to end
// ---------------------------------------------------------------------------------------------

/// A file under the system's temporary directory with a name unique to this process and call,
/// removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str, contents: &str) -> TempFile {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("dtilde-joints-{}-{n}-{name}", std::process::id()));
        std::fs::write(&path, contents).expect("the temporary file is written");
        TempFile(path)
    }

    fn arg(&self) -> &str {
        self.0.to_str().expect("a UTF-8 path")
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dtilde"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    drop(child.stdin.take());
    let out = child.wait_with_output().expect("the binary ends");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8(out.stdout).expect("UTF-8"),
        stderr: String::from_utf8(out.stderr).expect("UTF-8"),
    }
}

fn ok(args: &[&str]) -> String {
    let r = run(args);
    assert!(
        r.code == Some(0) && r.stderr.is_empty(),
        "dtilde {args:?}: {r:?}"
    );
    r.stdout
}

/// A run that must fail as bad input: exit 2, nothing on standard output, one line on standard
/// error that names `name`.
fn bad_input(args: &[&str], name: &str) {
    let r = run(args);
    assert_eq!(r.code, Some(2), "dtilde {args:?}: {r:?}");
    assert!(r.stdout.is_empty(), "dtilde {args:?}: {r:?}");
    assert_eq!(r.stderr.lines().count(), 1, "dtilde {args:?}: {r:?}");
    assert!(!r.stderr.contains("panicked"), "dtilde {args:?}: {r:?}");
    assert!(
        r.stderr.contains(&format!("`{name}`")),
        "dtilde {args:?}: the error does not name `{name}`: {r:?}"
    );
}

fn json_of(
    named: &BTreeMap<String, Value>,
    only: &[String],
) -> serde_json::Map<String, serde_json::Value> {
    only.iter()
        .map(|k| {
            let v = match named[k] {
                Value::Scalar(x) => serde_json::json!(x),
                Value::Vector(c) => serde_json::json!(c),
                Value::Tensor(r) => serde_json::json!(r),
            };
            (k.clone(), v)
        })
        .collect()
}

fn numbers(out: &str) -> Vec<f64> {
    assert_eq!(out.lines().count(), 1, "one line: {out}");
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("a JSON array ({e}): {out}"))
}

/// `dtilde import URDF --base BASE` to a temporary model file; `--model FILE inputs tau` checked
/// to list exactly names the truth's state fills; `eval tau` on a random state against the truth.
/// Returns the model file, the inputs as JSON and the state.
fn import_and_eval(
    fixture: &str,
    base: Base,
    rng: &mut StdRng,
) -> (TempFile, serde_json::Map<String, serde_json::Value>) {
    let robot = robot(fixture);
    let keyword = format!("{base:?}").to_lowercase();
    let urdf = format!("tests/fixtures/urdf/{fixture}.urdf");
    let text = ok(&["import", &urdf, "--base", &keyword]);
    assert_eq!(text, imported(fixture, base), "the CLI writes model_text");
    let model_file = TempFile::new(&format!("{fixture}.dtl"), &text);
    let m = model_file.arg();

    let names: Vec<String> = serde_json::from_str(ok(&["--model", m, "inputs", "tau"]).trim())
        .expect("inputs prints a JSON array");
    let distinct: BTreeSet<&String> = names.iter().collect();
    assert_eq!(distinct.len(), names.len(), "{names:?}");
    let state = random_state(&robot, base, rng);
    let all = named(&robot, base, &state);
    let not_filled: Vec<&String> = names.iter().filter(|n| !all.contains_key(*n)).collect();
    assert!(not_filled.is_empty(), "{fixture}/{base:?}: {not_filled:?}");
    // What the state fills and tau does not take: the base's position (x, y; base_p) and velocity
    // do not enter the forces.
    let unused: Vec<&String> = all.keys().filter(|k| !names.contains(k)).collect();
    let expected_unused: &[&str] = match base {
        Base::Fixed => &[],
        Base::Planar => &["q_base_x", "q_base_y", "qd_base_x", "qd_base_y"],
        Base::Floating => &["base_p", "base_v"],
    };
    assert_eq!(unused, expected_unused, "{fixture}/{base:?}: {names:?}");

    let json = json_of(&all, &names);
    let input = TempFile::new(
        "state.json",
        &serde_json::Value::Object(json.clone()).to_string(),
    );
    let got = numbers(&ok(&["--model", m, "eval", "tau", "--input", input.arg()]));
    let want = tau(&robot, base, &state, None);
    assert_close(&got, &want, &format!("CLI {fixture}/{base:?}"));
    println!(
        "CLI {fixture}/{base:?}: inputs tau {names:?}; eval tau within {:.2e} of the bound",
        error_ratio(&got, &want).0
    );
    (model_file, json)
}

fn eval_bad(model: &TempFile, json: serde_json::Map<String, serde_json::Value>, name: &str) {
    let f = TempFile::new("bad.json", &serde_json::Value::Object(json).to_string());
    bad_input(
        &["--model", model.arg(), "eval", "tau", "--input", f.arg()],
        name,
    );
}

#[test]
fn binary_imports_lists_and_evaluates_arm7_on_a_planar_base() {
    let mut rng = StdRng::seed_from_u64(4000);
    let (model, json) = import_and_eval("arm7", Base::Planar, &mut rng);
    // A missing input.
    let mut missing = json.clone();
    missing.remove("qdd_joint3");
    eval_bad(&model, missing, "qdd_joint3");
    // An unknown input.
    let mut unknown = json.clone();
    unknown.insert("q_joint9".into(), serde_json::json!(0.5));
    eval_bad(&model, unknown, "q_joint9");
    // Not numbers: a string, a null.
    let mut word = json.clone();
    word.insert("qd_joint2".into(), serde_json::json!("fast"));
    eval_bad(&model, word, "qd_joint2");
    let mut null = json.clone();
    null.insert("q_joint4".into(), serde_json::Value::Null);
    eval_bad(&model, null, "q_joint4");
}

/// A floating base (paper_robot: arm7's floating model takes seconds per run at opt-level 0):
/// `eval` against the truth, and a `base_R` that is not a rotation.
#[test]
fn binary_on_a_floating_base_rejects_a_base_r_that_is_not_a_rotation() {
    let mut rng = StdRng::seed_from_u64(4001);
    let (model, json) = import_and_eval("paper_robot", Base::Floating, &mut rng);
    let rows = |m: nalgebra::Matrix3<f64>| {
        serde_json::json!([0, 1, 2].map(|i| [0, 1, 2].map(|j| m[(i, j)])))
    };
    let r: Vec<Vec<f64>> = serde_json::from_value(json["base_R"].clone()).expect("rows");
    let r = nalgebra::Matrix3::from_fn(|i, j| r[i][j]);
    let reflection = nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    let mut shear = nalgebra::Matrix3::zeros();
    shear[(0, 1)] = 0.1;
    for value in [
        rows(r * 1.01),
        rows(r * reflection),
        rows(r + shear),
        serde_json::json!([1.0, 0.0, 0.0]),
        serde_json::json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
        serde_json::json!(1.0),
    ] {
        let mut bad = json.clone();
        bad.insert("base_R".into(), value);
        eval_bad(&model, bad, "base_R");
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Snapshots of a hand-written jointed model with symbolic constants
// ---------------------------------------------------------------------------------------------

/// A planar base carrying two revolute links and a prismatic one; every constant a symbol.
const HAND: &str = r#"
frame A;
/// The base, on a planar base.
frame 0 in A planar;
frame l1 in 0 revolute j1 { origin o1; axis a1; }
frame l2 in l1 revolute j2 { origin o2; axis a2; }
frame l3 in l2 prismatic j3 { origin o3; axis a3; }

vector o1 fixed in 0;
vector o2 fixed in l1;
vector o3 fixed in l2;
vector a1 fixed in l1;
vector a2 fixed in l2;
vector a3 fixed in l3;
scalar m0, m1, m2, m3;
vector c0 fixed in 0;
vector c1 fixed in l1;
vector c2 fixed in l2;
vector c3 fixed in l3;
tensor I0 fixed in 0;
tensor I1 fixed in l1;
tensor I2 fixed in l2;
tensor I3 fixed in l3;

body b0 in 0 { mass m0; at c0; inertia I0; }
body b1 in l1 { mass m1; at o1 + c1; inertia I1; }
body b2 in l2 { mass m2; at o1 + o2 + c2; inertia I2; }
body b3 in l3 { mass m3; at o1 + o2 + o3 + s_j3 + c3; inertia I3; }

/// The manipulator is fixed relative to the base.
mode fixed { zero qd_j1, qd_j2, qd_j3; }
/// Angular rates are small: the revolute rates and the base's yaw rate.
mode limited { small qd_base_yaw, qd_j1, qd_j2 degree 2; }
"#;

/// Numbers for [`HAND`]'s constants: (mass, centre, inertia) per link, (origin, axis) per joint.
/// The axes are unit vectors; every inertia is positive definite with the triangle inequality.
const HAND_LINKS: [(&str, f64, [f64; 3], [f64; 6]); 4] = [
    // name, mass, centre, inertia ixx ixy ixz iyy iyz izz
    (
        "0",
        40.0,
        [0.05, -0.02, 0.1],
        [2.0, 0.05, -0.02, 2.5, 0.03, 3.8],
    ),
    (
        "1",
        3.0,
        [0.02, 0.01, 0.15],
        [0.05, 0.001, 0.002, 0.06, -0.003, 0.04],
    ),
    (
        "2",
        2.0,
        [0.2, 0.0, 0.01],
        [0.002, 0.0001, -0.00015, 0.027, 0.00005, 0.0275],
    ),
    (
        "3",
        1.5,
        [0.05, 0.005, -0.01],
        [0.0008, -0.00008, 0.0001, 0.0015, -0.00004, 0.0018],
    ),
];
const HAND_JOINTS: [(&str, &str, [f64; 3], [f64; 3]); 3] = [
    // number, type, origin, axis
    ("1", "revolute", [0.3, 0.1, 0.25], [0.6, 0.0, 0.8]),
    ("2", "revolute", [0.0, 0.05, 0.3], [0.0, 0.8, 0.6]),
    ("3", "prismatic", [0.4, 0.0, 0.0], [0.48, 0.6, 0.64]),
];

/// [`HAND`] as a URDF for the truth, and its constants as inputs.
fn hand_numbers() -> (String, BTreeMap<String, Value>) {
    let xyz = |v: [f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);
    let mut urdf = String::from("<robot name=\"hand\">\n");
    let mut inputs = BTreeMap::new();
    for (n, m, c, [xx, xy, xz, yy, yz, zz]) in HAND_LINKS {
        let link = if n == "0" {
            "base".to_string()
        } else {
            format!("l{n}")
        };
        urdf.push_str(&format!(
            "<link name=\"{link}\"><inertial><origin xyz=\"{}\" rpy=\"0 0 0\"/><mass value=\"{m}\"/>\
             <inertia ixx=\"{xx}\" ixy=\"{xy}\" ixz=\"{xz}\" iyy=\"{yy}\" iyz=\"{yz}\" izz=\"{zz}\"/>\
             </inertial></link>\n",
            xyz(c)
        ));
        inputs.insert(format!("m{n}"), Value::Scalar(m));
        inputs.insert(format!("c{n}"), Value::Vector(c));
        inputs.insert(
            format!("I{n}"),
            Value::Tensor([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]),
        );
    }
    for (n, kind, o, a) in HAND_JOINTS {
        let parent = if n == "1" {
            "base".to_string()
        } else {
            format!("l{}", n.parse::<u8>().unwrap() - 1)
        };
        urdf.push_str(&format!(
            "<joint name=\"j{n}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"l{n}\"/>\
             <origin xyz=\"{}\" rpy=\"0 0 0\"/><axis xyz=\"{}\"/>\
             <limit lower=\"-3.2\" upper=\"3.2\" effort=\"1\" velocity=\"1\"/></joint>\n",
            xyz(o),
            xyz(a)
        ));
        inputs.insert(format!("o{n}"), Value::Vector(o));
        inputs.insert(format!("a{n}"), Value::Vector(a));
    }
    urdf.push_str("</robot>\n");
    (urdf, inputs)
}

/// The hand-written model, its constants symbols given as inputs, against the truth on the same
/// robot written as a URDF: every mode, the mass matrix, the energy (the only case with a
/// prismatic joint: the fixtures have none).
#[test]
fn hand_written_model_with_symbolic_constants_equals_the_truth() {
    let (urdf, constants) = hand_numbers();
    let robot = Robot::from_urdf(&urdf_rs::read_from_string(&urdf).expect("the URDF parses"));
    assert_eq!(robot.joint_names, ["j1", "j2", "j3"]);
    check_model("hand", &robot, HAND, Base::Planar, &constants);
    // With gravity too.
    let model = parse(&format!("{HAND}\ngravity [0, 0, -9.81] in A;\n"));
    let interp = Interpreter::new(&model, "general");
    let mut rng = StdRng::seed_from_u64(6000);
    let g = Vector3::new(0.0, 0.0, -9.81);
    for k in 0..states("hand", Check::Gravity) {
        let state = random_state(&robot, Base::Planar, &mut rng);
        let mut inputs = named(&robot, Base::Planar, &state);
        inputs.extend(constants.clone());
        assert_close(
            &interp.eval("tau", &inputs),
            &tau(&robot, Base::Planar, &state, Some(g)),
            &format!("hand with gravity, state {k}"),
        );
    }
}

#[test]
fn snapshots_of_a_hand_written_model() {
    let model = parse(HAND);
    for mode in MODES {
        for (format, tag) in [(Format::Unicode, "unicode"), (Format::Latex, "latex")] {
            let text = dtilde::cli::joints::show(&model, "tau", mode, format)
                .unwrap_or_else(|e| panic!("show tau {mode}: {e}"));
            insta::assert_snapshot!(format!("hand_tau_{mode}_{tag}"), text);
        }
    }
    let text = dtilde::cli::joints::show(&model, "mass_matrix", "general", Format::Unicode)
        .expect("show mass_matrix");
    insta::assert_snapshot!("hand_mass_matrix_unicode", text);
    let text =
        dtilde::cli::joints::show(&model, "bias", "general", Format::Unicode).expect("show bias");
    insta::assert_snapshot!("hand_bias_general_unicode", text);
}

/// A spherical joint by the interpreter: a body turning freely about the joint's centre against
/// its closed form M_O = I_O α + ω × (I_O ω), I_O = R (I + m (|c|² E − c cᵀ)) Rᵀ (nalgebra, no
/// engine code); `tests/urdf_kernels.rs` checks its kernels the same way.
#[test]
fn spherical_joint_by_the_interpreter() {
    use nalgebra::{Matrix3, Rotation3};
    use rand::Rng;
    let model = parse(
        "frame A;\nframe 0 in A fixed;\nframe L in 0 spherical s { origin o; rpy [0.3, -0.2, 0.5]; }\n\
         vector o = [0.1, 0.2, 0.3] fixed in 0;\nvector c = [0.05, -0.1, 0.4] fixed in L;\nscalar m = 2;\n\
         tensor I = [[0.3, 0.01, -0.02], [0.01, 0.25, 0.03], [-0.02, 0.03, 0.1]] fixed in L;\n\
         body L in L { mass m; at o + c; inertia I; }\nmode still { zero w_s; }",
    );
    let rpy = Rotation3::from_euler_angles(0.3, -0.2, 0.5);
    let c = Vector3::new(0.05, -0.1, 0.4);
    let i_c = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.1);
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..20 {
        let mut v = || Vector3::<f64>::from_fn(|_, _| rng.random_range(-2.0..2.0));
        let (axis, w, dw) = (v(), v(), v());
        let r_s = Rotation3::from_scaled_axis(axis).into_inner();
        let r = rpy.into_inner() * r_s;
        let i_o: Matrix3<f64> = r
            * (i_c + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * 2.0)
            * r.transpose();
        let named: BTreeMap<String, Value> = BTreeMap::from([
            (
                "R_s".to_owned(),
                Value::Tensor(std::array::from_fn(|i| {
                    std::array::from_fn(|j| r_s[(i, j)])
                })),
            ),
            ("w_s".to_owned(), Value::Vector([w.x, w.y, w.z])),
            ("dL_w_s".to_owned(), Value::Vector([dw.x, dw.y, dw.z])),
        ]);
        let want: Vector3<f64> = i_o * dw + w.cross(&(i_o * w));
        let JointValue::Array(tau) =
            eval_named(&model, "tau", "general", &named).expect("evaluates")
        else {
            panic!("tau is an array")
        };
        assert_close(&tau, want.as_slice(), "spherical tau");
        // `zero w_s` zeroes its derivatives too: the ball at rest takes no input and needs no
        // moment.
        let JointValue::Array(tau) =
            eval_named(&model, "tau", "still", &BTreeMap::new()).expect("evaluates")
        else {
            panic!("tau is an array")
        };
        assert_eq!(tau, [0.0; 3], "spherical tau, still");
    }
}
