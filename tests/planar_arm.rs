//! A user's own mechanism, not the paper's: a two-link arm on a turning base, written in the
//! model language inline, turned into kernels by `dtilde_macros::kernels!`, and every kernel
//! checked against the independent numeric truth of `support/truth.rs`.
//!
//! What it proves:
//! - The macro accepts a model it has never seen (frame names such as `L1`, vectors named after
//!   another mechanism) and emits a kernel for each equation × mode, a `_with_neglected`
//!   companion for the truncating mode, the `KERNELS` table and the `eval` dispatcher; their
//!   inputs are the ones the engine names, in the order the table lists.
//! - `acc_general` (the end effector's acceleration) and `vel_general` (its velocity) equal the
//!   world derivatives of the explicit trajectories in 1000 random states, to a relative error of
//!   1e-12, called directly and through `eval`.
//! - `acc_still` and `vel_still` (joints zeroed) equal the truth when the joints are frozen, and
//!   differ from it when they turn.
//! - `slow` (`small W, q1, q2 degree 2`) keeps exactly the part of degree below two in the
//!   angular velocities: with `W`, `q1`, `q2` scaled by λ the general kernel is
//!   c0 + c1 λ + c2 λ², the slow kernel is c0 + c1 λ, and the companion's second value is
//!   c2 λ². All vectors are fixed in their links, so the acceleration has no part linear in the
//!   angular velocities (c1 = 0: that needs a moving vector, 2 ω × d̃p) and the velocity no
//!   quadratic part (c2 = 0); the test checks both, so each coefficient is seen non-zero once.

#[path = "support/truth.rs"]
mod truth;

use dtilde::symbolic::Model;
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use truth::{rel_err, FrameSpec, Scenario, VectorSpec};

/// Emits the kernels of the model given to it, and keeps its text as `MODEL`, so that the test
/// can ask the engine which inputs each kernel takes.
macro_rules! mechanism {
    ($($model:tt)*) => {
        dtilde_macros::kernels! { $($model)* }

        /// The model's text, as the macro read it.
        const MODEL: &str = stringify!($($model)*);
    };
}

mechanism! {
    /// The inertial frame.
    frame A;
    /// The base, turning about its own axis.
    frame B in A turns W;
    /// The first link, turning in the base at the shoulder O1.
    frame L1 in B turns q1;
    /// The second link, turning in the first at the elbow O2.
    frame L2 in L1 turns q2;
    /// From the base's centre to the shoulder, from the shoulder to the elbow, from the elbow to
    /// the end effector E: each a rigid part of its frame.
    vector p_BO1 fixed in B;
    vector p_O1O2 fixed in L1;
    vector p_O2E fixed in L2;
    /// The joints hold still; only the base turns.
    mode still { zero q1, q2; }
    /// The base and the joints turn slowly: terms of degree two in their rates drop.
    mode slow { small W, q1, q2 degree 2; }
    /// The end effector's acceleration relative to the base's centre, seen from the inertial
    /// frame.
    derive acc = dd[A](p_BO1 + p_O1O2 + p_O2E);
    /// Its velocity.
    derive vel = d[A](p_BO1 + p_O1O2 + p_O2E);
}

// A caller's own items named like the batched kernels' private helpers, beside `kernels!`: the
// helpers live in a module of their own, so this file compiling is the test.
#[allow(dead_code)]
fn pack() {}
#[allow(dead_code)]
fn pack_vector() {}
#[allow(dead_code)]
fn pack_matrix() {}
#[allow(dead_code)]
fn unpack() {}
#[allow(dead_code)]
fn unpack_matrix() {}

const STATES: usize = 1000;
const TOLERANCE: f64 = 1e-12;

/// Frame indices in [`frames`].
const L1: usize = 2;
const L2: usize = 3;

/// The mechanism's frames, as the truth draws them.
fn frames() -> Vec<FrameSpec> {
    vec![
        FrameSpec::root("A"),
        FrameSpec::child("B", 0, "W"),
        FrameSpec::child("L1", 1, "q1"),
        FrameSpec::child("L2", L1, "q2"),
    ]
}

/// The mechanism's vectors, each fixed in its home frame.
fn vectors() -> Vec<VectorSpec> {
    vec![
        VectorSpec::new("p_BO1", 1, false),
        VectorSpec::new("p_O1O2", L1, false),
        VectorSpec::new("p_O2E", L2, false),
    ]
}

/// A random state; the joints frozen if `still`.
fn scenario(still: bool, rng: &mut StdRng) -> Scenario {
    let frozen: &[usize] = if still { &[L1, L2] } else { &[] };
    Scenario::random(&frames(), &vectors(), frozen, rng)
}

/// The `n`-th world derivative of the end effector's position relative to the base's centre.
fn truth(s: &Scenario, n: usize) -> Vector3<f64> {
    vectors()
        .iter()
        .map(|v| s.world_derivative(&v.name, n))
        .sum()
}

/// A scenario's inputs, the angular velocities `W`, `q1`, `q2` scaled by `lambda`.
struct Inputs<'s> {
    scenario: &'s Scenario,
    lambda: f64,
}

impl Inputs<'_> {
    fn get(&self, name: &str) -> Vector3<f64> {
        let value = self.scenario.inputs()[name];
        if ["W", "q1", "q2"].contains(&name) {
            value * self.lambda
        } else {
            value
        }
    }
}

/// `kernel(inputs.get("a"), inputs.get("b"), ...)` and the names `["a", "b", ...]` it was called
/// with, to check against the inputs the kernel takes.
macro_rules! call {
    ($kernel:ident($inputs:expr; $($name:ident),*)) => {
        ($kernel($($inputs.get(stringify!($name))),*), vec![$(stringify!($name)),*])
    };
}

/// The vector inputs of the kernel of `equation` under `mode`, from the generated table.
fn table_inputs(equation: &str, mode: &str) -> &'static [&'static str] {
    KERNELS
        .iter()
        .find(|k| k.equation == equation && k.mode == mode)
        .unwrap_or_else(|| panic!("no kernel {equation} {mode}"))
        .vector_inputs
}

/// The kernel of `equation` under `mode` through the generated dispatcher.
fn dispatched(equation: &str, mode: &str, inputs: &Inputs) -> Vector3<f64> {
    let vectors: Vec<Vector3<f64>> = table_inputs(equation, mode)
        .iter()
        .map(|name| inputs.get(name))
        .collect();
    eval::<f64>(equation, mode, &vectors, &[], &[]).expect("the table's inputs fit its kernel")
}

/// One kernel called directly.
struct Call {
    equation: &'static str,
    mode: &'static str,
    value: Vector3<f64>,
    /// The inputs it was called with, by name.
    names: Vec<&'static str>,
}

/// Every kernel called directly.
fn direct_calls(i: &Inputs) -> Vec<Call> {
    let call = |equation, mode, (value, names)| Call {
        equation,
        mode,
        value,
        names,
    };
    vec![
        call(
            "acc",
            "general",
            call!(acc_general(i; W, dB_W, q1, dL1_q1, q2, dL2_q2, p_BO1, p_O1O2, p_O2E)),
        ),
        call(
            "acc",
            "still",
            call!(acc_still(i; W, dB_W, p_BO1, p_O1O2, p_O2E)),
        ),
        call(
            "acc",
            "slow",
            call!(acc_slow(i; dB_W, dL1_q1, dL2_q2, p_BO1, p_O1O2, p_O2E)),
        ),
        call(
            "vel",
            "general",
            call!(vel_general(i; W, q1, q2, p_BO1, p_O1O2, p_O2E)),
        ),
        call("vel", "still", call!(vel_still(i; W, p_BO1, p_O1O2, p_O2E))),
        call(
            "vel",
            "slow",
            call!(vel_slow(i; W, q1, q2, p_BO1, p_O1O2, p_O2E)),
        ),
    ]
}

/// A slow kernel's companion, called directly.
struct Companion {
    kept: Vector3<f64>,
    neglected: Vector3<f64>,
    /// The inputs it was called with, by name.
    names: Vec<&'static str>,
}

/// The companions of `acc_slow` and `vel_slow`, in that order.
fn companions(i: &Inputs) -> [Companion; 2] {
    let ((kept, neglected), names) =
        call!(acc_slow_with_neglected(i; W, dB_W, q1, dL1_q1, q2, dL2_q2, p_BO1, p_O1O2, p_O2E));
    let acc = Companion {
        kept,
        neglected,
        names,
    };
    let ((kept, neglected), names) =
        call!(vel_slow_with_neglected(i; W, q1, q2, p_BO1, p_O1O2, p_O2E));
    let vel = Companion {
        kept,
        neglected,
        names,
    };
    [acc, vel]
}

#[test]
fn the_macro_emits_every_kernel_with_the_engines_inputs() {
    let model = Model::parse(MODEL).expect("the model the macro read parses as text too");
    let mut rng = StdRng::seed_from_u64(1);
    let s = scenario(false, &mut rng);
    let inputs = Inputs {
        scenario: &s,
        lambda: 1.0,
    };
    let calls = direct_calls(&inputs);
    let listed: Vec<(&str, &str)> = KERNELS.iter().map(|k| (k.equation, k.mode)).collect();
    let called: Vec<(&str, &str)> = calls.iter().map(|c| (c.equation, c.mode)).collect();
    assert_eq!(listed, called, "one kernel per equation × mode, in order");
    assert!(KERNELS.iter().all(|k| k.scalar_inputs.is_empty()));
    for c in &calls {
        let (equation, mode) = (c.equation, c.mode);
        assert_eq!(table_inputs(equation, mode), c.names, "{equation} {mode}");
        let kernel = dtilde_codegen::Kernel::new(&model, equation, mode).unwrap();
        let engine: Vec<&str> = kernel.inputs.iter().map(|i| i.name.as_str()).collect();
        assert_eq!(engine, c.names, "{equation} {mode}");
        // The direct call and the dispatcher run the same kernel.
        let through_eval = dispatched(equation, mode, &inputs);
        assert_eq!(c.value, through_eval, "{equation} {mode}");
    }
    for (equation, companion) in ["acc", "vel"].into_iter().zip(companions(&inputs)) {
        let kernel = dtilde_codegen::Kernel::new(&model, equation, "slow").unwrap();
        let engine: Vec<&str> = kernel
            .companion_inputs
            .iter()
            .map(|i| i.name.as_str())
            .collect();
        assert_eq!(engine, companion.names, "{equation}_slow_with_neglected");
    }
}

#[test]
fn the_general_kernels_equal_the_truth() {
    let mut rng = StdRng::seed_from_u64(2);
    let mut worst: f64 = 0.0;
    for _ in 0..STATES {
        let s = scenario(false, &mut rng);
        let inputs = Inputs {
            scenario: &s,
            lambda: 1.0,
        };
        let (acc, _) =
            call!(acc_general(inputs; W, dB_W, q1, dL1_q1, q2, dL2_q2, p_BO1, p_O1O2, p_O2E));
        let (vel, _) = call!(vel_general(inputs; W, q1, q2, p_BO1, p_O1O2, p_O2E));
        for (equation, direct, expected) in [("acc", acc, truth(&s, 2)), ("vel", vel, truth(&s, 1))]
        {
            worst = worst.max(rel_err(&direct, &expected));
            let through_eval = dispatched(equation, "general", &inputs);
            worst = worst.max(rel_err(&through_eval, &expected));
        }
    }
    assert!(worst <= TOLERANCE, "worst relative error {worst:e}");
}

#[test]
fn the_still_kernels_equal_the_truth_on_frozen_joints() {
    let mut rng = StdRng::seed_from_u64(3);
    let (mut worst, mut least_moving): (f64, f64) = (0.0, f64::INFINITY);
    for _ in 0..STATES {
        let frozen = scenario(true, &mut rng);
        let moving = scenario(false, &mut rng);
        for (equation, order) in [("acc", 2), ("vel", 1)] {
            let on = |s| {
                let inputs = Inputs {
                    scenario: s,
                    lambda: 1.0,
                };
                dispatched(equation, "still", &inputs)
            };
            worst = worst.max(rel_err(&on(&frozen), &truth(&frozen, order)));
            least_moving = least_moving.min(rel_err(&on(&moving), &truth(&moving, order)));
        }
        let inputs = Inputs {
            scenario: &frozen,
            lambda: 1.0,
        };
        let (acc, _) = call!(acc_still(inputs; W, dB_W, p_BO1, p_O1O2, p_O2E));
        let (vel, _) = call!(vel_still(inputs; W, p_BO1, p_O1O2, p_O2E));
        worst = worst.max(rel_err(&acc, &truth(&frozen, 2)));
        worst = worst.max(rel_err(&vel, &truth(&frozen, 1)));
    }
    assert!(worst <= TOLERANCE, "worst relative error {worst:e}");
    // The check has teeth: with the joints turning, the still kernels are wrong.
    assert!(
        least_moving > 1e-6,
        "least error on moving joints {least_moving:e}"
    );
}

/// The general kernel of `equation` at a scaling `lambda` of the angular velocities.
fn general(equation: &str, s: &Scenario, lambda: f64) -> Vector3<f64> {
    dispatched(
        equation,
        "general",
        &Inputs {
            scenario: s,
            lambda,
        },
    )
}

#[test]
fn the_slow_kernels_keep_the_part_below_degree_two() {
    let mut rng = StdRng::seed_from_u64(4);
    let mut worst: f64 = 0.0;
    let (mut c1_acc, mut c2_acc, mut c1_vel, mut c2_vel) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..STATES {
        let s = scenario(false, &mut rng);
        for (index, equation) in ["acc", "vel"].into_iter().enumerate() {
            // The coefficients of the general kernel in λ, from λ = 0, 1, -1.
            let (g0, g1, gm1) = (
                general(equation, &s, 0.0),
                general(equation, &s, 1.0),
                general(equation, &s, -1.0),
            );
            let (c0, c1, c2) = (g0, (g1 - gm1) / 2.0, (g1 + gm1) / 2.0 - g0);
            if equation == "acc" {
                (c1_acc, c2_acc) = (c1_acc.max(c1.norm()), c2_acc.max(c2.norm()));
            } else {
                (c1_vel, c2_vel) = (c1_vel.max(c1.norm()), c2_vel.max(c2.norm()));
            }
            for lambda in [0.5, 2.0, -3.0] {
                let inputs = Inputs {
                    scenario: &s,
                    lambda,
                };
                let quadratic = c0 + c1 * lambda + c2 * (lambda * lambda);
                let linear = c0 + c1 * lambda;
                // The general kernel is quadratic in λ: the fit predicts it elsewhere.
                worst = worst.max(rel_err(&general(equation, &s, lambda), &quadratic));
                worst = worst.max(rel_err(&dispatched(equation, "slow", &inputs), &linear));
                let companion = &companions(&inputs)[index];
                worst = worst.max(rel_err(&companion.kept, &linear));
                let quadratic_part = c2 * (lambda * lambda);
                worst = worst.max(rel_err(&companion.neglected, &quadratic_part));
            }
        }
    }
    assert!(worst <= TOLERANCE, "worst relative error {worst:e}");
    // Fixed vectors: the acceleration has no linear part, the velocity no quadratic one.
    assert!(c1_acc <= 1e-12 && c2_vel <= 1e-12, "{c1_acc:e} {c2_vel:e}");
    assert!(c2_acc > 1e-3 && c1_vel > 1e-3, "{c2_acc:e} {c1_vel:e}");
}

/// Inputs named like the kernels' temporaries (`t0`, `t1`, ...): the temporaries take other
/// names, so each input is read as itself. Before, `let t0: T = …` shadowed the scalar input
/// `t0`, and the kernel compiled and computed another value.
mod named_like_temporaries {
    dtilde_macros::kernels! {
        frame A;
        frame B in A turns W;
        vector p fixed in B;
        vector t2 fixed in B;
        scalar t0, t1;
        derive e = t1 * dd[A](p) + t0 * p + t1 * (W ^ t2);
    }

    #[test]
    fn each_input_is_read_as_itself() {
        use nalgebra::Vector3;
        let (w, db_w) = (Vector3::new(0.3, -1.2, 0.7), Vector3::new(-0.4, 0.9, 1.1));
        let (p, t2) = (Vector3::new(1.5, 0.2, -0.8), Vector3::new(-0.6, 1.3, 0.4));
        let (t0, t1) = (2.5, -1.75);
        let got: Vector3<f64> = EGeneralState {
            w,
            db_w,
            p,
            t2,
            t0,
            t1,
        }
        .eval();
        // d²p/dt² seen from A for p fixed in B: d̃W × p + W × (W × p).
        let want = t1 * (db_w.cross(&p) + w.cross(&w.cross(&p))) + t0 * p + t1 * w.cross(&t2);
        assert!((got - want).norm() <= 1e-12 * want.norm(), "{got} {want}");
    }
}
