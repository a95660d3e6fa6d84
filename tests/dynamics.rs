//! The paper's equations of motion (eq16, eq24, eq32), reduced by the engine to masses, centres and
//! inertia tensors, against the independent truth of `support/clouds.rs`: bodies made as clouds of
//! point masses on explicit trajectories, their literal sums over the points, and the derivatives
//! of their momenta.
//!
//! What it proves: for 1000 random clouds per equation × mode, the interpreter of the derived form
//! and the compiled kernel of `dtilde-generated` equal the literal sums over the points (relative
//! error <= 1e-12); `fixed` on clouds whose manipulator is fixed, and not on others; `limited` by
//! scaling every angular velocity by λ (the general form is c0 + c1 λ + c2 λ², the limited form
//! c0 + c1 λ and its neglected part c2 λ²); and the momentum route (dP/dt, dH_O/dt,
//! dH_O1/dt + v_O1 × P_M) equals the same forms. The tensor-valued inertia_O and d0_inertia_O
//! equal the clouds' inertia tensor about O and its local derivative in frame 0, in every mode.
//! The paper's printed (24)-(26) and (32) as whole equations, against the same sums: which side
//! of each difference the audit finds is right.

#[path = "support/clouds.rs"]
mod clouds;
#[path = "support/dual.rs"]
mod dual;
#[path = "support/stack.rs"]
mod stack;
#[path = "support/truth.rs"]
mod truth;

use clouds::{DynScenario, Input, Options};
use dtilde::symbolic::{Assignment, Model, VPoly, Value};
use nalgebra::{Matrix3, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use std::collections::BTreeMap;

const STATES: usize = 1000;
const TOLERANCE: f64 = 1e-12;
const EQUATIONS: [&str; 3] = ["eq16", "eq24", "eq32"];

fn rel_err(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1.0)
}

/// A cloud's values by input name, angular velocities scaled by `lambda`.
fn named(model: &Model, form: &VPoly, s: &DynScenario, lambda: f64) -> BTreeMap<String, Value> {
    let mut out = BTreeMap::new();
    for name in model.inputs(form) {
        let angular = model
            .symbols
            .vector_by_name(&name)
            .is_some_and(|v| model.symbols.vector(v).angular);
        let value = match s.input(&name) {
            Input::Scalar(x) => Value::Scalar(x),
            Input::Vector(v) => Value::Vector((v * if angular { lambda } else { 1.0 }).into()),
            Input::Tensor(t) => {
                Value::Tensor(std::array::from_fn(|i| std::array::from_fn(|j| t[(i, j)])))
            }
        };
        out.insert(name, value);
    }
    out
}

fn interpret(model: &Model, form: &VPoly, s: &DynScenario, lambda: f64) -> Vector3<f64> {
    let named = named(model, form, s, lambda);
    Assignment::for_form(model, form, &named)
        .expect("the cloud provides every input")
        .eval(form)
}

/// The compiled kernel of `dtilde-generated`, called through its dispatch table.
fn compiled(equation: &str, mode: &str, s: &DynScenario) -> Vector3<f64> {
    kernel_output(equation, mode, s)
        .vector()
        .expect("a vector-valued kernel")
}

/// What the compiled kernel of `equation` under `mode` returns on a cloud's inputs.
fn kernel_output(equation: &str, mode: &str, s: &DynScenario) -> dtilde_generated::Output<f64> {
    let k = dtilde_generated::KERNELS
        .iter()
        .find(|k| k.equation == equation && k.mode == mode)
        .expect("every equation × mode has a kernel");
    let vectors: Vec<Vector3<f64>> = k
        .vector_inputs
        .iter()
        .map(|n| s.input(n).vector())
        .collect();
    let scalars: Vec<f64> = k
        .scalar_inputs
        .iter()
        .map(|n| s.input(n).scalar())
        .collect();
    let tensors: Vec<Matrix3<f64>> = k
        .tensor_inputs
        .iter()
        .map(|n| s.input(n).tensor())
        .collect();
    (k.eval)(&vectors, &scalars, &tensors).expect("the inputs fit the kernel")
}

fn truth_of(equation: &str, s: &DynScenario) -> Vector3<f64> {
    match equation {
        "eq16" => s.eq16,
        "eq24" => s.eq24,
        _ => s.eq32,
    }
}

fn options(fixed_manipulator: bool) -> Options {
    Options {
        fixed_manipulator,
        moving_platform: true,
        points: 10..=1000,
        manipulator_fraction: None,
    }
}

/// The clouds every test reads, drawn once: the cost is in the points.
fn clouds(seed: u64, fixed_manipulator: bool) -> Vec<DynScenario> {
    let mut rng = StdRng::seed_from_u64(seed);
    let o = options(fixed_manipulator);
    (0..STATES)
        .map(|i| {
            // Every tenth cloud has up to 1000 points a body; the others up to 50, to keep the
            // run short: the sums are exact either way.
            let o = if i % 10 == 0 {
                o.clone()
            } else {
                Options {
                    points: 10..=50,
                    ..o.clone()
                }
            };
            DynScenario::random(4, &o, &mut rng)
        })
        .collect()
}

#[test]
fn every_equation_equals_the_sums_over_the_points() {
    let model = Model::paper();
    let free = clouds(16, false);
    let fixed = clouds(17, true);
    for eq in EQUATIONS {
        for (mode, clouds) in [("general", &free), ("fixed", &fixed)] {
            let d = model.derive(eq, mode).unwrap();
            let (mut interpreted, mut kernel) = (0.0f64, 0.0f64);
            for s in clouds {
                let truth = truth_of(eq, s);
                interpreted =
                    interpreted.max(rel_err(&interpret(&model, d.form(), s, 1.0), &truth));
                kernel = kernel.max(rel_err(&compiled(eq, mode, s), &truth));
            }
            assert!(
                interpreted <= TOLERANCE && kernel <= TOLERANCE,
                "{eq} {mode}: worst relative error {interpreted:e} (interpreter), {kernel:e} (kernel)"
            );
        }
        // The fixed form must be able to fail: with the manipulator moving it is wrong.
        let fixed_form = model.derive(eq, "fixed").unwrap();
        let s = &free[1];
        assert!(
            rel_err(
                &interpret(&model, fixed_form.form(), s, 1.0),
                &truth_of(eq, s)
            ) > 1e-3,
            "{eq}: the fixed form matched a moving manipulator"
        );
    }
}

const TENSORS: [&str; 2] = ["inertia_O", "d0_inertia_O"];

fn tensor_truth(equation: &str, s: &DynScenario) -> Matrix3<f64> {
    match equation {
        "inertia_O" => s.inertia_o,
        _ => s.d0_inertia_o,
    }
}

fn rel_err_tensor(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1.0)
}

fn interpret_tensor(model: &Model, form: &VPoly, s: &DynScenario) -> Matrix3<f64> {
    let named = named(model, form, s, 1.0);
    let probe = model
        .symbols
        .probe
        .expect("the model has tensor-valued quantities");
    Assignment::for_form(model, form, &named)
        .expect("the cloud provides every input")
        .eval_tensor(form, model.symbols.letter(probe, 0))
}

/// inertia_O and d0_inertia_O against the clouds' tensors about O (Σ m (|r|² E − r rᵀ) over the
/// points, and its local derivative in frame 0 from the points' trajectories), interpreter and
/// kernel, in every mode: `limited` keeps everything, since the tensor is of degree 0 in the
/// angular velocities and its local derivative of degree 1. The kernels' tensors are symmetric
/// exactly.
#[test]
fn inertia_tensors_equal_the_sums_over_the_points() {
    let model = Model::paper();
    let free = clouds(26, false);
    let fixed = clouds(27, true);
    for eq in TENSORS {
        for (mode, clouds) in [("general", &free), ("limited", &free), ("fixed", &fixed)] {
            let d = model.derive(eq, mode).unwrap();
            assert!(d.applied.neglected.is_empty(), "{eq} {mode} neglects terms");
            let (mut interpreted, mut kernel, mut asymmetry) = (0.0f64, 0.0f64, 0.0f64);
            for s in clouds {
                let truth = tensor_truth(eq, s);
                interpreted = interpreted.max(rel_err_tensor(
                    &interpret_tensor(&model, d.form(), s),
                    &truth,
                ));
                let k = kernel_output(eq, mode, s)
                    .tensor()
                    .expect("a tensor-valued kernel");
                kernel = kernel.max(rel_err_tensor(&k, &truth));
                // Symmetric exactly: the kernel computes each entry above the diagonal once.
                asymmetry = asymmetry.max((k - k.transpose()).amax());
            }
            assert!(
                interpreted <= TOLERANCE && kernel <= TOLERANCE && asymmetry == 0.0,
                "{eq} {mode}: worst relative error {interpreted:e} (interpreter), {kernel:e} \
                 (kernel), asymmetry {asymmetry:e}"
            );
        }
    }
    // The arm's motion is in d0_inertia_O: without it (fixed) the form is wrong on moving arms,
    // and the tensor itself changes with the arm's pose.
    let fixed_form = model.derive("d0_inertia_O", "fixed").unwrap();
    let s = &free[1];
    assert!(
        rel_err_tensor(
            &interpret_tensor(&model, fixed_form.form(), s),
            &s.d0_inertia_o
        ) > 1e-3,
        "d0_inertia_O fixed matched a moving arm"
    );
}

#[test]
fn eval_of_an_inertia_tensor_prints_its_rows() {
    let model = Model::paper();
    let mut rng = StdRng::seed_from_u64(28);
    let s = DynScenario::random(4, &options(false), &mut rng);
    for eq in TENSORS {
        let state = json_state(&model, eq, &s).to_string();
        for extra in [&[][..], &["--interpret"][..]] {
            let args = [&["eval", eq][..], extra].concat();
            let (code, out, err) = dtilde(&args, &state);
            assert_eq!(code, Some(0), "{args:?}: {err}");
            let rows: Vec<Vec<f64>> = serde_json::from_str(&out).unwrap();
            assert!(
                rows.len() == 3 && rows.iter().all(|r| r.len() == 3),
                "{out}"
            );
            let got = Matrix3::from_fn(|i, j| rows[i][j]);
            let err = rel_err_tensor(&got, &tensor_truth(eq, &s));
            assert!(err <= 1e-11, "{args:?}: relative error {err:e}");
        }
    }
}

#[test]
fn the_momentum_route_agrees() {
    let model = Model::paper();
    let forms: Vec<VPoly> = EQUATIONS
        .iter()
        .map(|eq| model.derive(eq, "general").unwrap().applied.kept)
        .collect();
    let mut rng = StdRng::seed_from_u64(18);
    for _ in 0..200 {
        let s = DynScenario::random(4, &options(false), &mut rng);
        let m = s.momentum;
        for (form, by_momentum) in forms.iter().zip([m.d_p, m.d_h_o, m.eq32_by_momentum]) {
            let err = rel_err(&interpret(&model, form, &s, 1.0), &by_momentum);
            assert!(err <= 1e-11, "momentum route: relative error {err:e}");
        }
        // O1 moves and is no centre of mass: dH_O1/dt alone is not the moment.
        let err = rel_err(&interpret(&model, &forms[2], &s, 1.0), &m.d_h_o1);
        assert!(err > 1e-6, "dH_O1/dt alone matched eq32");
    }
}

/// f(λ) = c0 + c1 λ + c2 λ² for the general form with every angular velocity scaled by λ; the
/// limited form is c0 + c1 λ, its neglected part c2 λ², and the kernel equals the interpreter.
#[test]
fn limited_mode_is_the_first_order_part_in_the_angular_velocities() {
    let model = Model::paper();
    let clouds = clouds(19, false);
    for eq in EQUATIONS {
        let general = model.derive(eq, "general").unwrap();
        let limited = model.derive(eq, "limited").unwrap();
        let neglected = &limited.applied.neglected;
        assert!(!neglected.is_empty(), "{eq}: limited neglects nothing");
        let mut worst: f64 = 0.0;
        for s in &clouds {
            let f = |l: f64| interpret(&model, general.form(), s, l);
            let (f0, f1, fm1, f2) = (f(0.0), f(1.0), f(-1.0), f(2.0));
            let (c0, c1, c2) = (f0, (f1 - fm1) / 2.0, (f1 + fm1) / 2.0 - f0);
            let scale = f1.norm().max(1.0);
            worst = worst.max((f2 - (c0 + c1 * 2.0 + c2 * 4.0)).norm() / scale);
            for lambda in [0.5, 1.0, 3.0] {
                let kept = interpret(&model, limited.form(), s, lambda);
                worst = worst.max((kept - (c0 + c1 * lambda)).norm() / scale);
                let rest = interpret(&model, neglected, s, lambda);
                worst = worst.max((rest - c2 * lambda * lambda).norm() / scale);
            }
            let kernel = compiled(eq, "limited", s);
            worst = worst.max(rel_err(&kernel, &interpret(&model, limited.form(), s, 1.0)));
        }
        assert!(
            worst <= TOLERANCE,
            "{eq} limited: worst relative error {worst:e}"
        );
    }
}

/// The paper's printed (24), (25), (26) and (32) as whole equations (`paper_printed.dtl`), their
/// sums over the elementary masses reduced by the engine, against the literal sums over the
/// points: this decides which side of each difference the audit finds is right.
/// - (24) and (25) (on fixed manipulators) are the moment about O, as the audit says they match.
/// - (26) is the moment about O to first order in the angular velocities, but keeps part of the
///   second: scaled by λ, its coefficients of λ⁰ and λ¹ are those of the general form (which
///   equals the sums), its coefficient of λ² is not, and not zero either.
/// - (32) falls short of Σⱼ mⱼ p_O1j × aⱼ by m_M p_O1M × (d̃₀Ω × p_CO1 + Ω × (Ω × p_OO1)), that
///   vector computed here with nalgebra from the clouds' own centres (p_O1M, p_OO1, m_M).
#[test]
fn the_printed_whole_equations_against_the_sums_over_the_points() {
    use dtilde::symbolic::PrintedForm;
    let model = Model::paper_printed();
    let printed = |label: &str| -> VPoly {
        let p = model
            .printed
            .iter()
            .find(|p| p.label == label)
            .unwrap_or_else(|| panic!("no {label}"));
        let PrintedForm::Form(id) = p.form else {
            panic!("{label} is ill-formed")
        };
        model.expand(id).unwrap()
    };
    let (p24, p25, p26, p32) = (
        printed("(24) whole"),
        printed("(25) whole"),
        printed("(26) whole"),
        printed("(32) whole"),
    );
    let general = model.derive("eq24", "general").unwrap();
    let mut rng = StdRng::seed_from_u64(26);
    let small = |fixed_manipulator| Options {
        points: 10..=50,
        ..options(fixed_manipulator)
    };
    let (mut worst, mut second_order, mut missing) = (0.0f64, f64::INFINITY, f64::INFINITY);
    for _ in 0..100 {
        let s = DynScenario::random(4, &small(false), &mut rng);
        worst = worst.max(rel_err(&interpret(&model, &p24, &s, 1.0), &s.eq24));

        let coefficients = |form: &VPoly| {
            let f = |l: f64| interpret(&model, form, &s, l);
            let (f0, f1, fm1) = (f(0.0), f(1.0), f(-1.0));
            (f0, (f1 - fm1) / 2.0, (f1 + fm1) / 2.0 - f0)
        };
        let (c0, c1, c2) = coefficients(general.form());
        let (d0, d1, d2) = coefficients(&p26);
        let scale = s.eq24.norm().max(1.0);
        worst = worst.max((d0 - c0).norm() / scale);
        worst = worst.max((d1 - c1).norm() / scale);
        second_order = second_order
            .min((d2 - c2).norm() / scale)
            .min(d2.norm() / scale);

        let vector = |name: &str| s.input(name).vector();
        let derived = |name: &str| s.derived(name).vector();
        let (omega, p_co1) = (vector("Omega"), vector("p_CO1"));
        let lacking = derived("p_O1M").cross(
            &(vector("d0_Omega").cross(&p_co1) + omega.cross(&omega.cross(&derived("p_OO1")))),
        ) * s.derived("m_M").scalar();
        let shortfall = s.eq32 - interpret(&model, &p32, &s, 1.0);
        worst = worst.max((shortfall - lacking).norm() / s.eq32.norm().max(1.0));
        missing = missing.min(lacking.norm() / s.eq32.norm().max(1.0));

        let s = DynScenario::random(4, &small(true), &mut rng);
        worst = worst.max(rel_err(&interpret(&model, &p25, &s, 1.0), &s.eq24));
    }
    assert!(worst <= TOLERANCE, "worst relative error {worst:e}");
    assert!(
        second_order > 1e-6,
        "(26)'s second order is the general form's: {second_order:e}"
    );
    assert!(
        missing > 1e-6,
        "the vector (32) lacks vanished: {missing:e}"
    );
}

/// A cloud's inputs of `equation` as eval's JSON: vectors `[x, y, z]`, tensors as rows, masses.
fn json_state(model: &Model, equation: &str, s: &DynScenario) -> serde_json::Value {
    let d = model.derive(equation, "general").unwrap();
    let mut map = serde_json::Map::new();
    for name in model.inputs(d.form()) {
        let value = match s.input(&name) {
            Input::Scalar(x) => serde_json::json!(x),
            Input::Vector(v) => serde_json::json!([v.x, v.y, v.z]),
            Input::Tensor(t) => {
                // Symmetric to rounding (R D Rᵀ): eval asks for symmetry to 1e-9.
                let t = (t + t.transpose()) / 2.0;
                serde_json::json!([
                    [t[(0, 0)], t[(0, 1)], t[(0, 2)]],
                    [t[(1, 0)], t[(1, 1)], t[(1, 2)]],
                    [t[(2, 0)], t[(2, 1)], t[(2, 2)]]
                ])
            }
        };
        map.insert(name, value);
    }
    serde_json::Value::Object(map)
}

fn dtilde(args: &[&str], stdin: &str) -> (Option<i32>, String, String) {
    use std::io::Write;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_dtilde"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let text = |b: Vec<u8>| String::from_utf8(b).unwrap();
    (out.status.code(), text(out.stdout), text(out.stderr))
}

#[test]
fn eval_of_a_point_cloud_equals_the_literal_sum_over_its_points() {
    let model = Model::paper();
    let mut rng = StdRng::seed_from_u64(20);
    let s = DynScenario::random(4, &options(false), &mut rng);
    for eq in EQUATIONS {
        let state = json_state(&model, eq, &s).to_string();
        for extra in [&[][..], &["--interpret"][..]] {
            let args = [&["eval", eq][..], extra].concat();
            let (code, out, err) = dtilde(&args, &state);
            assert_eq!(code, Some(0), "{args:?}: {err}");
            let v: Vec<f64> = serde_json::from_str(&out).unwrap();
            let got = Vector3::new(v[0], v[1], v[2]);
            let err = rel_err(&got, &truth_of(eq, &s));
            assert!(err <= 1e-11, "{args:?}: relative error {err:e}");
        }
    }
}

#[test]
fn bad_bodies_input_ends_with_status_2_and_names_the_input() {
    let model = Model::paper();
    let mut rng = StdRng::seed_from_u64(21);
    let s = DynScenario::random(4, &options(false), &mut rng);
    let state = json_state(&model, "eq24", &s);
    let with = |name: &str, value: serde_json::Value| {
        let mut v = state.clone();
        v[name] = value;
        v.to_string()
    };
    let cases = [
        (
            with("I_1", serde_json::json!([[1, 2, 0], [0, 1, 0], [0, 0, 1]])),
            "input `I_1`: a tensor must be symmetric",
        ),
        (
            with("I_2", serde_json::json!([[1, 0], [0, 1]])),
            "input `I_2`: a tensor needs 3 rows of 3 numbers",
        ),
        (
            with("I_3", serde_json::json!([[1, 0, 0], [0, 1, 0]])),
            "input `I_3`: a tensor needs 3 rows of 3 numbers",
        ),
        (
            with("I_C", serde_json::json!([1, 0, 0])),
            "input `I_C` must be a tensor",
        ),
        (
            with(
                "Omega",
                serde_json::json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
            ),
            "input `Omega` must be a vector",
        ),
        (
            with("m_2", serde_json::json!(0)),
            "input `m_2`: a mass must be positive",
        ),
        (
            with("m_C", serde_json::json!(-3.5)),
            "input `m_C`: a mass must be positive",
        ),
    ];
    for (input, fragment) in cases {
        for extra in [&[][..], &["--interpret"][..]] {
            let args = [&["eval", "eq24"][..], extra].concat();
            let (code, _, err) = dtilde(&args, &input);
            assert_eq!(code, Some(2), "{fragment}: {err}");
            assert!(err.contains(fragment), "{fragment}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        }
    }
}

/// The kernel's inputs of `equation` under `mode`, converted to `T`.
type Inputs<T> = (Vec<Vector3<T>>, Vec<T>, Vec<Matrix3<T>>);

fn kernel_inputs<T: nalgebra::RealField + Copy>(
    equation: &str,
    mode: &str,
    s: &DynScenario,
    convert: impl Fn(f64) -> T + Copy,
) -> Inputs<T> {
    let k = dtilde_generated::KERNELS
        .iter()
        .find(|k| k.equation == equation && k.mode == mode)
        .expect("every equation × mode has a kernel");
    (
        k.vector_inputs
            .iter()
            .map(|n| s.input(n).vector().map(convert))
            .collect(),
        k.scalar_inputs
            .iter()
            .map(|n| convert(s.input(n).scalar()))
            .collect(),
        k.tensor_inputs
            .iter()
            .map(|n| s.input(n).tensor().map(convert))
            .collect(),
    )
}

/// f32: eq24's kernel does about 9000 operations, so its rounding error is up to a few thousand
/// times f32's epsilon (1.2e-7); 1e-3 relative to max(|truth|, 1) leaves room for that and still
/// catches any wrong term.
#[test]
fn f32_kernels_equal_the_sums_within_single_precision() {
    let clouds = clouds(22, false);
    for eq in EQUATIONS {
        let mut worst = 0.0f64;
        for s in clouds.iter().take(200) {
            let (v, m, t) = kernel_inputs(eq, "general", s, |x| x as f32);
            let got = dtilde_generated::eval::<f32>(eq, "general", &v, &m, &t).unwrap();
            worst = worst.max(rel_err(&got.map(f64::from), &truth_of(eq, s)));
        }
        assert!(worst <= 1e-3, "{eq}: f32 error {worst:e}");
    }
}

/// Dual numbers: the kernel's derivative along a random direction of every input (vectors,
/// masses and tensors) equals a central finite difference of the f64 kernel.
#[test]
fn dual_number_derivatives_equal_finite_differences() {
    use num_dual::Dual64;
    use rand::Rng;
    let clouds = clouds(23, false);
    let mut rng = StdRng::seed_from_u64(24);
    let h = 1e-6;
    for eq in EQUATIONS {
        for s in clouds.iter().take(20) {
            let (v, m, t) = kernel_inputs(eq, "general", s, |x| x);
            let mut r = || rng.random_range(-1.0..1.0);
            let dv: Vec<Vector3<f64>> = v.iter().map(|_| Vector3::from_fn(|_, _| r())).collect();
            let dm: Vec<f64> = m.iter().map(|_| r()).collect();
            let dt: Vec<Matrix3<f64>> = t
                .iter()
                .map(|_| {
                    let a = Matrix3::from_fn(|_, _| r());
                    a + a.transpose()
                })
                .collect();
            let shifted = |e: f64| {
                let v: Vec<_> = v.iter().zip(&dv).map(|(x, d)| x + d * e).collect();
                let m: Vec<_> = m.iter().zip(&dm).map(|(x, d)| x + d * e).collect();
                let t: Vec<_> = t.iter().zip(&dt).map(|(x, d)| x + d * e).collect();
                dtilde_generated::eval::<f64>(eq, "general", &v, &m, &t).unwrap()
            };
            let dual_v: Vec<Vector3<Dual64>> = v
                .iter()
                .zip(&dv)
                .map(|(x, d)| Vector3::from_fn(|i, _| Dual64::new(x[i], d[i])))
                .collect();
            let dual_m: Vec<Dual64> = m
                .iter()
                .zip(&dm)
                .map(|(x, d)| Dual64::new(*x, *d))
                .collect();
            let dual_t: Vec<Matrix3<Dual64>> = t
                .iter()
                .zip(&dt)
                .map(|(x, d)| Matrix3::from_fn(|i, j| Dual64::new(x[(i, j)], d[(i, j)])))
                .collect();
            let got =
                dtilde_generated::eval::<Dual64>(eq, "general", &dual_v, &dual_m, &dual_t).unwrap();
            let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
            let derivative = got.map(|c| c.eps);
            dual::assert_real_part_is_the_value(got.map(|c| c.re), shifted(0.0), eq == "eq24");
            assert!(
                (derivative - fd).norm() <= 1e-5 * fd.norm().max(1.0),
                "{eq}: dual {derivative:?} vs finite difference {fd:?}"
            );
        }
    }
}

/// The batched dynamics kernels on four and on eight f64 lanes (10 states: full chunks and a
/// tail at each width) equal the scalar kernels, state by state, exactly.
#[test]
fn batched_kernels_equal_the_scalar_kernels_lane_by_lane() {
    // A debug build keeps each temporary of a kernel in its frame, 64 bytes each on eight f64
    // lanes: these checks overflow a test thread's 2 MiB of stack and pass in 4 MiB. They run in
    // a thread with a main thread's 8 MiB.
    stack::with_main_stack(batched_lane_by_lane);
}

fn batched_lane_by_lane() {
    use dtilde_generated as k;
    let clouds = clouds(25, false);
    macro_rules! check {
        ($eq:literal, $state:ident, $batch:ident) => {
            check!($eq, $state, $batch, Vector3::repeat(f64::NAN))
        };
        // Every output starts as NaN, so that one the batch leaves unwritten fails.
        ($eq:literal, $state:ident, $batch:ident, $unwritten:expr) => {{
            let states: Vec<k::$state<f64>> = clouds
                .iter()
                .take(10)
                .map(|s| {
                    let (v, m, t) = kernel_inputs($eq, "general", s, |x| x);
                    k::$state::from_inputs(&v, &m, &t).expect("the kernel's inputs")
                })
                .collect();
            let mut out = vec![$unwritten; states.len()];
            k::$batch::<k::WideF64x4>(&states, &mut out).unwrap();
            for (s, o) in states.iter().zip(&out) {
                assert_eq!(*o, s.eval(), "{}", $eq);
            }
            let mut out = vec![$unwritten; states.len()];
            k::$batch::<k::WideF64x8>(&states, &mut out).unwrap();
            for (s, o) in states.iter().zip(&out) {
                assert_eq!(*o, s.eval(), "{}: WideF64x8", $eq);
            }
        }};
    }
    check!("eq16", Eq16GeneralState, eq16_general_batch);
    check!("eq24", Eq24GeneralState, eq24_general_batch);
    check!("eq32", Eq32GeneralState, eq32_general_batch);
    check!(
        "inertia_O",
        InertiaOGeneralState,
        inertia_o_general_batch,
        Matrix3::repeat(f64::NAN)
    );
    check!(
        "d0_inertia_O",
        D0InertiaOGeneralState,
        d0_inertia_o_general_batch,
        Matrix3::repeat(f64::NAN)
    );
}
