//! The compiled kernels of `dtilde-generated` against the interpreter and the independent ground
//! truth, in f64, in f32 and with dual numbers.

#[path = "support/dual.rs"]
mod dual;
#[path = "support/truth.rs"]
mod truth;

use dtilde::symbolic::{Assignment, Model, Value};
use dtilde_generated::{eval, Kernel, KERNELS};
use nalgebra::Vector3;
use num_dual::Dual64;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use truth::{paper_scenario, rel_err, Scenario};

const STATES: usize = 1000;

fn truth_of(equation: &str, s: &Scenario) -> Vector3<f64> {
    match equation {
        "eq7" => truth::truth_eq7(s),
        "eq21" => truth::truth_eq21(s),
        "eq31" => truth::truth_eq31(s),
        other => panic!("no truth for {other}"),
    }
}

/// The kinematic kernels, whose inputs are vectors of the truth's scenarios; the dynamics
/// kernels are checked in tests/dynamics.rs against point clouds.
fn kinematic() -> impl Iterator<Item = &'static Kernel> {
    KERNELS
        .iter()
        .filter(|k| ["eq7", "eq21", "eq31"].contains(&k.equation))
}

fn inputs<T: nalgebra::RealField + Copy>(
    k: &Kernel,
    s: &Scenario,
    convert: impl Fn(f64) -> T,
) -> Vec<Vector3<T>> {
    k.vector_inputs
        .iter()
        .map(|n| s.inputs()[*n].map(&convert))
        .collect()
}

/// The truth on trajectories the mode describes: the general and limited forms on free ones
/// (limited is compared with the interpreter there, and with the truth through the λ check of
/// tests/ground_truth.rs), the fixed form on a fixed manipulator.
fn scenario(k: &Kernel, rng: &mut StdRng) -> Scenario {
    paper_scenario(k.mode == "fixed", rng)
}

#[test]
fn every_paper_kernel_is_compiled() {
    let model = Model::paper();
    let mut names: Vec<(String, String)> = KERNELS
        .iter()
        .map(|k| (k.equation.to_string(), k.mode.to_string()))
        .collect();
    names.sort();
    let mut expected = Vec::new();
    for eq in &model.equations {
        for mode in &model.modes {
            expected.push((eq.name.clone(), mode.name.clone()));
        }
    }
    expected.sort();
    assert_eq!(names, expected);
}

#[test]
fn f64_kernels_equal_the_interpreter_and_the_truth() {
    let model = Model::paper();
    let mut rng = StdRng::seed_from_u64(21);
    for k in kinematic() {
        let d = model.derive(k.equation, k.mode).unwrap();
        assert_eq!(k.vector_inputs.to_vec(), model.inputs(d.form()));
        let (mut vs_interp, mut vs_truth) = (0.0f64, 0.0f64);
        for _ in 0..STATES {
            let s = scenario(k, &mut rng);
            let got = eval::<f64>(k.equation, k.mode, &inputs(k, &s, |x| x), &[], &[]).unwrap();
            let named: BTreeMap<String, Value> = k
                .vector_inputs
                .iter()
                .map(|n| (n.to_string(), Value::Vector(s.inputs()[*n].into())))
                .collect();
            let interp = Assignment::for_form(&model, d.form(), &named)
                .unwrap()
                .eval(d.form());
            vs_interp = vs_interp.max(rel_err(&got, &interp));
            if k.mode != "limited" {
                vs_truth = vs_truth.max(rel_err(&got, &truth_of(k.equation, &s)));
            }
        }
        assert!(
            vs_interp <= 1e-12,
            "{} {}: vs interpreter {vs_interp:e}",
            k.equation,
            k.mode
        );
        assert!(
            vs_truth <= 1e-12,
            "{} {}: vs truth {vs_truth:e}",
            k.equation,
            k.mode
        );
    }
}

/// The limited kernels against the truth by λ-scaling: the general kernel (equal to the truth) with
/// every angular velocity scaled by λ is c0 + c1 λ + c2 λ²; the limited kernel must be c0 + c1 λ,
/// and its companion's neglected part c2 λ² (shown here for eq7, whose companion is called by
/// name: the table holds the plain kernels).
#[test]
fn limited_kernels_are_the_first_order_part_of_the_general_kernels() {
    let angular = ["Omega", "w1", "w2", "w3", "w4"];
    let mut rng = StdRng::seed_from_u64(22);
    for k in kinematic().filter(|k| k.mode == "limited") {
        let general = KERNELS
            .iter()
            .find(|g| g.equation == k.equation && g.mode == "general")
            .unwrap();
        let mut worst = 0.0f64;
        for _ in 0..STATES {
            let s = paper_scenario(false, &mut rng);
            let run = |kernel: &Kernel, lambda: f64| {
                let x: Vec<Vector3<f64>> = kernel
                    .vector_inputs
                    .iter()
                    .map(|n| s.inputs()[*n] * if angular.contains(n) { lambda } else { 1.0 })
                    .collect();
                eval::<f64>(kernel.equation, kernel.mode, &x, &[], &[]).unwrap()
            };
            assert!(rel_err(&run(general, 1.0), &truth_of(k.equation, &s)) <= 1e-12);
            let (f0, f1, fm1) = (run(general, 0.0), run(general, 1.0), run(general, -1.0));
            let (c0, c1) = (f0, (f1 - fm1) / 2.0);
            for lambda in [0.5, 1.0, 2.0] {
                worst = worst.max(rel_err(&run(k, lambda), &(c0 + c1 * lambda)));
            }
        }
        assert!(worst <= 1e-12, "{} limited: {worst:e}", k.equation);
    }
    for _ in 0..STATES {
        let s = paper_scenario(false, &mut rng);
        let v = |n: &str| s.inputs()[n];
        let args = (v("Omega"), v("d0_Omega"), v("w1"), v("d1_w1"));
        let p = (v("p_CO1"), v("p_O1M"), v("d1_p_O1M"), v("d1d1_p_O1M"));
        let (kept, neglected) = dtilde_generated::eq7_limited_with_neglected(
            args.0, args.1, args.2, args.3, p.0, p.1, p.2, p.3,
        );
        assert!(rel_err(&(kept + neglected), &truth::truth_eq7(&s)) <= 1e-12);
        let only =
            dtilde_generated::eq7_limited(args.0, args.1, args.2, args.3, p.0, p.1, p.2, p.3);
        assert_eq!(only, kept);
    }
}

/// f32: the kernels do at most a few hundred operations on inputs of order one, so the rounding
/// error is a few hundred times f32's epsilon (1.2e-7) in the worst case; 1e-4 relative to
/// max(|truth|, 1) leaves room for that and still catches any wrong term (whose size is of
/// order one).
#[test]
fn f32_kernels_equal_the_truth_within_single_precision() {
    let mut rng = StdRng::seed_from_u64(23);
    for k in kinematic().filter(|k| k.mode != "limited") {
        let mut worst = 0.0f64;
        for _ in 0..STATES {
            let s = scenario(k, &mut rng);
            let got =
                eval::<f32>(k.equation, k.mode, &inputs(k, &s, |x| x as f32), &[], &[]).unwrap();
            worst = worst.max(rel_err(&got.map(f64::from), &truth_of(k.equation, &s)));
        }
        assert!(
            worst <= 1e-4,
            "{} {}: f32 error {worst:e}",
            k.equation,
            k.mode
        );
    }
}

/// Dual numbers: the kernel's derivative along a random direction of its inputs equals a central
/// finite difference of the f64 kernel.
#[test]
fn dual_number_derivatives_equal_finite_differences() {
    let mut rng = StdRng::seed_from_u64(24);
    let h = 1e-6;
    for k in kinematic() {
        for _ in 0..50 {
            let s = scenario(k, &mut rng);
            let x = inputs(k, &s, |x| x);
            let dir: Vec<Vector3<f64>> = x
                .iter()
                .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)))
                .collect();
            let dual: Vec<Vector3<Dual64>> = x
                .iter()
                .zip(&dir)
                .map(|(v, d)| Vector3::from_fn(|i, _| Dual64::new(v[i], d[i])))
                .collect();
            let got = eval::<Dual64>(k.equation, k.mode, &dual, &[], &[]).unwrap();
            let shifted = |t: f64| {
                let y: Vec<Vector3<f64>> = x.iter().zip(&dir).map(|(v, d)| v + d * t).collect();
                eval::<f64>(k.equation, k.mode, &y, &[], &[]).unwrap()
            };
            let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
            let derivative = got.map(|c| c.eps);
            let f = eval::<f64>(k.equation, k.mode, &x, &[], &[]).unwrap();
            dual::assert_real_part_is_the_value(got.map(|c| c.re), f, false);
            assert!(
                rel_err(&derivative, &fd) <= 1e-6,
                "{} {}: dual {derivative:?} vs finite difference {fd:?}",
                k.equation,
                k.mode
            );
        }
    }
}
