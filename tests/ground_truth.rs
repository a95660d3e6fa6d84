//! Every equation × mode of the paper's model against the independent numeric ground truth of
//! `support/truth.rs`: explicit rotations and vectors, differentiated by Taylor arithmetic.

#[path = "support/truth.rs"]
mod truth;

use dtilde::symbolic::{chain_model, Assignment, Model, VPoly, Value};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use std::collections::BTreeMap;
use truth::{paper_scenario, rel_err, Scenario};

const STATES: usize = 1000;
const TOLERANCE: f64 = 1e-12;

/// The form's inputs taken from a scenario, angular velocities scaled by `lambda`.
fn assignment(model: &Model, form: &VPoly, s: &Scenario, lambda: f64) -> Assignment<f64> {
    let mut named = BTreeMap::new();
    for name in model.inputs(form) {
        let v = s.inputs()[&name];
        let id = model.symbols.vector_by_name(&name);
        let scale = match id {
            Some(id) if model.symbols.vector(id).angular => lambda,
            _ => 1.0,
        };
        named.insert(name, Value::Vector((v * scale).into()));
    }
    Assignment::for_form(model, form, &named).expect("the scenario provides every input")
}

fn eval(model: &Model, form: &VPoly, s: &Scenario) -> Vector3<f64> {
    assignment(model, form, s, 1.0).eval(form)
}

type Truth = fn(&Scenario) -> Vector3<f64>;

const EQUATIONS: [(&str, Truth); 3] = [
    ("eq7", truth::truth_eq7),
    ("eq21", truth::truth_eq21),
    ("eq31", truth::truth_eq31),
];

#[test]
fn general_mode_equals_the_truth() {
    let model = Model::paper();
    let mut rng = StdRng::seed_from_u64(7);
    for (eq, truth) in EQUATIONS {
        let d = model.derive(eq, "general").unwrap();
        let mut worst: f64 = 0.0;
        for _ in 0..STATES {
            let s = paper_scenario(false, &mut rng);
            worst = worst.max(rel_err(&eval(&model, d.form(), &s), &truth(&s)));
        }
        assert!(
            worst <= TOLERANCE,
            "{eq} general: worst relative error {worst:e}"
        );
    }
}

#[test]
fn fixed_mode_equals_the_truth_with_the_manipulator_fixed() {
    let model = Model::paper();
    let mut rng = StdRng::seed_from_u64(8);
    for (eq, truth) in EQUATIONS {
        let d = model.derive(eq, "fixed").unwrap();
        let mut worst: f64 = 0.0;
        for _ in 0..STATES {
            let s = paper_scenario(true, &mut rng);
            worst = worst.max(rel_err(&eval(&model, d.form(), &s), &truth(&s)));
        }
        assert!(
            worst <= TOLERANCE,
            "{eq} fixed: worst relative error {worst:e}"
        );
    }
}

#[test]
fn fixed_mode_differs_from_the_truth_when_the_manipulator_moves() {
    // The check above must be able to fail: on free trajectories the fixed form is wrong.
    let model = Model::paper();
    let mut rng = StdRng::seed_from_u64(9);
    for (eq, truth) in EQUATIONS {
        let d = model.derive(eq, "fixed").unwrap();
        let s = paper_scenario(false, &mut rng);
        let err = rel_err(&eval(&model, d.form(), &s), &truth(&s));
        assert!(
            err > 1e-3,
            "{eq}: the fixed form matched a moving manipulator"
        );
    }
}

/// The general form scaled in the angular velocities is a polynomial of degree two in λ:
/// f(λ) = c0 + c1 λ + c2 λ². The limited form must be c0 + c1 λ, and what it neglects c2 λ².
#[test]
fn limited_mode_is_the_first_order_part_in_the_angular_velocities() {
    let model = Model::paper();
    let mut rng = StdRng::seed_from_u64(10);
    for (eq, truth) in EQUATIONS {
        let general = model.derive(eq, "general").unwrap();
        let limited = model.derive(eq, "limited").unwrap();
        let f =
            |s: &Scenario, l: f64| assignment(&model, general.form(), s, l).eval(general.form());
        let mut worst: f64 = 0.0;
        for _ in 0..STATES {
            let s = paper_scenario(false, &mut rng);
            assert!(rel_err(&f(&s, 1.0), &truth(&s)) <= TOLERANCE);
            let (f0, f1, fm1, f2) = (f(&s, 0.0), f(&s, 1.0), f(&s, -1.0), f(&s, 2.0));
            let c0 = f0;
            let c1 = (f1 - fm1) / 2.0;
            let c2 = (f1 + fm1) / 2.0 - f0;
            // Degree two exactly: the cubic remainder vanishes.
            worst = worst.max(rel_err(&f2, &(c0 + c1 * 2.0 + c2 * 4.0)));
            for lambda in [0.5, 1.0, 3.0] {
                let lim = assignment(&model, limited.form(), &s, lambda).eval(limited.form());
                worst = worst.max(rel_err(&lim, &(c0 + c1 * lambda)));
                let neglected = &limited.applied.neglected;
                let rest = assignment(&model, neglected, &s, lambda).eval(neglected);
                worst = worst.max(rel_err(&rest, &(c2 * lambda * lambda)));
            }
        }
        assert!(
            worst <= TOLERANCE,
            "{eq} limited: worst relative error {worst:e}"
        );
        assert!(
            !limited.applied.neglected.is_empty(),
            "{eq}: limited neglects nothing"
        );
    }
}

#[test]
fn n_link_chains_equal_the_truth() {
    let mut rng = StdRng::seed_from_u64(11);
    for n in 1..=6 {
        let model = Model::parse(&chain_model(n)).unwrap();
        let frames = truth::chain_frames(n);
        let vectors = truth::chain_vectors(n);
        let d = model.derive("eq21", "general").unwrap();
        let fixed = model.derive("eq21", "fixed").unwrap();
        let frozen: Vec<usize> = (2..=n + 1).collect();
        for _ in 0..100 {
            let s = Scenario::random(&frames, &vectors, &[], &mut rng);
            let err = rel_err(&eval(&model, d.form(), &s), &truth::truth_chain(&s, n));
            assert!(err <= TOLERANCE, "{n} links: relative error {err:e}");
            let mut fixed_vectors = vectors.clone();
            fixed_vectors[0].moving = false;
            let s = Scenario::random(&frames, &fixed_vectors, &frozen, &mut rng);
            let err = rel_err(&eval(&model, fixed.form(), &s), &truth::truth_chain(&s, n));
            assert!(err <= TOLERANCE, "{n} links, fixed: relative error {err:e}");
        }
    }
}
