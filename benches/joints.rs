//! Jointed-robot kernel speed, f64: `arm7` on a planar base (10 coordinates), the kernels that
//! `kernels!(urdf = ..., base = "planar")` generates in this file, beside the recursive
//! Newton-Euler written by hand (`support/hand_rnea.rs`), on one batch of random states in one
//! run, checked to agree (1e-10 relative) before anything is timed.
//!
//! Criterion measures `tau_general`, the hand RNEA, `mass_matrix` and `bias_general`; the summary
//! at the end is computed here from the medians of `ROUNDS` alternating passes of the batch (tau
//! generated, hand, mass matrix, bias, in a plain loop and then one state at a time, each state
//! through `black_box`; then the batched passes), so that a change in the machine's load affects
//! every side alike. One at a time is what a controller does, one state per tick, and the
//! comparison that counts: in a plain loop the compiler may evaluate four states at once in the
//! vector registers, a batch of its own. It also prints the op counts of the three generated
//! kernels (`JointKernel::count` under `Options::OPTIMISED`, recomputed here from the same URDF)
//! and of the hand RNEA (counted by hand from its code: see [`HAND_OPS`]). The same passes time the
//! kernels' batched forms on `WideF64x4` through the batch API on `&[JointState<f64>]`, and the
//! kernels on states already in lanes (`JointState::from_lanes`) of four and of eight f64
//! (`WideF64x4`, `WideF64x8`), each per state against the single-state kernel (checked first to
//! equal it bit for bit).
//!
//! The scaling of the derivation with the chain's length is `examples/joint_scaling.rs`.

#[path = "support/hand_rnea.rs"]
mod hand_rnea;

mod arm7 {
    dtilde_macros::kernels!(urdf = "tests/fixtures/urdf/arm7.urdf", base = "planar");
}

use criterion::{criterion_group, criterion_main, Criterion};
use dtilde_codegen::joints::JointKernel;
use dtilde_codegen::Options;
use dtilde_generated::{WideF64x4, WideF64x8};
use hand_rnea::HandChain;
use nalgebra::{SMatrix, SVector, SimdRealField, SimdValue};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// States per batch.
const BATCH: usize = 4096;
/// Timed passes of the batch per kernel, for the summary.
const ROUNDS: usize = 31;
/// The number of coordinates: base x, y, yaw, then the seven joints.
const N: usize = arm7::DOF;

const URDF: &str = "tests/fixtures/urdf/arm7.urdf";

/// The hand RNEA's arithmetic, counted from `HandChain::tau` line by line (mul, add, sin/cos),
/// each nalgebra operation at its plain cost (3×3 · 3-vector: 9 mul + 6 add; cross product:
/// 6 mul + 3 add; no zero of a constant matrix exploited, since the code does not):
///
/// - per joint, forward: `E = A + sin q B + (1 − cos q) C` 18 mul + 19 add; the origin's
///   acceleration 27 + 21; ω 12 + 9; α 21 + 15; the body's wrench (centre acceleration 18 + 15,
///   I ω 9 + 6, m a 3 + 0, I α + ω × I ω 15 + 12) 45 + 33; the moment about the origin 6 + 6:
///   129 mul + 103 add, one sin and one cos;
/// - per joint, backward: accumulate 0 + 6; τ = z · n 3 + 2; E f, E n + p × E f 24 + 18:
///   27 mul + 26 add;
/// - the base: Rᵀ(a − g) 9 + 9; its wrench 45 + 33; accumulating its force 0 + 3, its moment
///   6 + 9; R f 9 + 6:
///   69 mul + 60 add (and one negation building R), one sin and one cos.
///
/// For 7 joints: 7 × 156 + 69 = 1161 mul, 7 × 129 + 60 = 963 add, 8 sin + 8 cos.
const HAND_OPS: (usize, usize, usize) = (7 * 156 + 69, 7 * 129 + 60, 16);

/// A random state: angles and the base's x, y in [−π, π], rates and accelerations in [−2, 2].
#[derive(Clone, Copy)]
struct S {
    q: [f64; N],
    qd: [f64; N],
    qdd: [f64; N],
}

fn states(rng: &mut StdRng) -> Vec<S> {
    let mut draw =
        |lo: f64, hi: f64| -> [f64; N] { std::array::from_fn(|_| rng.random_range(lo..=hi)) };
    (0..BATCH)
        .map(|_| S {
            q: draw(-PI, PI),
            qd: draw(-2.0, 2.0),
            qdd: draw(-2.0, 2.0),
        })
        .collect()
}

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0_f64, |s, x| s.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0_f64, |d, (x, y)| d.max((x - y).abs()))
        / scale
}

fn median_ns(mut t: Vec<Duration>) -> f64 {
    t.sort();
    t[t.len() / 2].as_nanos() as f64 / BATCH as f64
}

#[inline(never)]
fn pass_tau(s: &[arm7::JointState<f64>], out: &mut [[f64; N]]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::tau_general(s).into();
    }
}

#[inline(never)]
fn pass_hand(h: &HandChain, s: &[S], out: &mut [[f64; N]]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        h.tau(&s.q, &s.qd, &s.qdd, o);
    }
}

#[inline(never)]
fn pass_bias(s: &[arm7::JointState<f64>], out: &mut [[f64; N]]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::bias_general(s).into();
    }
}

#[inline(never)]
fn pass_mass(s: &[arm7::JointState<f64>], out: &mut [nalgebra::SMatrix<f64, N, N>]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::mass_matrix(s);
    }
}

/// Each pass is a function of its own (`#[inline(never)]`), so that the bench's layout does not
/// decide how the compiler treats a kernel; inside a pass the kernel is inlined or not as the
/// compiler chooses, as in a caller's loop.
///
/// The passes above one state at a time: each state goes through `black_box`, so that the
/// compiler cannot evaluate several states at once in the vector registers, as it does with a
/// plain loop over a kernel without calls (gathering four states' inputs into the lanes of one
/// register; the disassembly of `pass_tau` shows `vgatherqpd` and `vscatterqpd`). A controller
/// that evaluates one state per tick gets this.
#[inline(never)]
fn pass_tau_one(s: &[arm7::JointState<f64>], out: &mut [[f64; N]]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::tau_general(black_box(s)).into();
    }
}

#[inline(never)]
fn pass_hand_one(h: &HandChain, s: &[S], out: &mut [[f64; N]]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        let s = black_box(s);
        h.tau(&s.q, &s.qd, &s.qdd, o);
    }
}

#[inline(never)]
fn pass_bias_one(s: &[arm7::JointState<f64>], out: &mut [[f64; N]]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::bias_general(black_box(s)).into();
    }
}

#[inline(never)]
fn pass_mass_one(s: &[arm7::JointState<f64>], out: &mut [nalgebra::SMatrix<f64, N, N>]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::mass_matrix(black_box(s));
    }
}

type Tau = nalgebra::SVector<f64, N>;
type Mass = nalgebra::SMatrix<f64, N, N>;
/// The states `L::LANES` at a time in lanes (`from_lanes`): what a caller that keeps its states
/// in lanes passes.
fn packed<L>(js: &[arm7::JointState<f64>]) -> Vec<arm7::JointState<L>>
where
    L: SimdRealField<Element = f64> + Copy,
{
    js.chunks_exact(L::LANES)
        .map(|c| arm7::JointState::from_lanes(c).expect("L::LANES states"))
        .collect()
}

#[inline(never)]
fn pass_tau_lanes<L: SimdRealField + Copy>(s: &[arm7::JointState<L>], out: &mut [SVector<L, N>]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::tau_general(s);
    }
}

#[inline(never)]
fn pass_bias_lanes<L: SimdRealField + Copy>(s: &[arm7::JointState<L>], out: &mut [SVector<L, N>]) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::bias_general(s);
    }
}

#[inline(never)]
fn pass_mass_lanes<L: SimdRealField + Copy>(
    s: &[arm7::JointState<L>],
    out: &mut [SMatrix<L, N, N>],
) {
    for (s, o) in s.iter().zip(out.iter_mut()) {
        *o = arm7::mass_matrix(s);
    }
}

/// The largest |batched − scalar| of `got` against `want`, relative to max(1, max |want|).
fn worst_of<const C: usize>(
    got: &[nalgebra::SMatrix<f64, N, C>],
    want: impl Iterator<Item = nalgebra::SMatrix<f64, N, C>>,
) -> f64 {
    // `f64::max` passes over a NaN: an output left unwritten or not a number is infinitely off.
    got.iter().zip(want).fold(0.0, |w, (g, h)| {
        if g.iter().any(|x| x.is_nan()) {
            f64::INFINITY
        } else {
            w.max(rel_err(g.as_slice(), h.as_slice()))
        }
    })
}

/// The generated kernels' op counts, from the same URDF through the same pipeline as the macro.
fn op_counts() {
    let path = format!("{}/{URDF}", env!("CARGO_MANIFEST_DIR"));
    let urdf = std::fs::read_to_string(&path).expect("the arm7 fixture");
    let text = dtilde_symbolic::urdf::model_text(&urdf, dtilde_symbolic::urdf::Base::Planar)
        .expect("arm7 imports");
    let model = dtilde_symbolic::Model::parse(&text).expect("the imported model parses");
    // The forms the macro's kernels are made of (the joint letters bound once each).
    let forms = dtilde_codegen::joints::kernel_forms(&model, "general").expect("arm7 derives");
    println!("\nop counts, arm7 on a planar base (Options::OPTIMISED): mul / add / neg / sin+cos");
    for k in JointKernel::of_forms(&model, forms, true) {
        let c = k.count(Options::OPTIMISED);
        println!(
            "  {:<14} {:>6} / {:>6} / {:>4} / {:>3}",
            k.name, c.mul, c.add, c.neg, c.trig
        );
    }
    let (mul, add, trig) = HAND_OPS;
    println!(
        "  {:<14} {mul:>6} / {add:>6} / {:>4} / {trig:>3}   (counted by hand from its code)",
        "hand RNEA tau", 1
    );
}

fn joints(c: &mut Criterion) {
    let urdf = urdf_rs::read_file(format!("{}/{URDF}", env!("CARGO_MANIFEST_DIR")))
        .expect("the arm7 fixture parses");
    let hand = HandChain::from_urdf(&urdf);
    assert_eq!(hand.n_joints() + 3, N);
    let mut rng = StdRng::seed_from_u64(4096);
    let states = states(&mut rng);
    let js: Vec<arm7::JointState<f64>> = states
        .iter()
        .map(|s| arm7::JointState::from_coordinates(&s.q, &s.qd, &s.qdd))
        .collect();

    // Agreement, on every state of the batch, before any timing.
    let mut gen = vec![[0.0; N]; BATCH];
    let mut by_hand = vec![[0.0; N]; BATCH];
    let mut bias = vec![[0.0; N]; BATCH];
    let mut mass = vec![nalgebra::SMatrix::<f64, N, N>::zeros(); BATCH];
    pass_tau(&js, &mut gen);
    pass_hand(&hand, &states, &mut by_hand);
    pass_bias(&js, &mut bias);
    pass_mass(&js, &mut mass);
    let (mut worst_tau, mut worst_split) = (0.0_f64, 0.0_f64);
    for i in 0..BATCH {
        worst_tau = worst_tau.max(rel_err(&gen[i], &by_hand[i]));
        let split = mass[i] * nalgebra::SVector::<f64, N>::from(states[i].qdd)
            + nalgebra::SVector::<f64, N>::from(bias[i]);
        worst_split = worst_split.max(rel_err(split.as_slice(), &by_hand[i]));
    }
    println!(
        "agreement over {BATCH} states: tau_general vs hand {worst_tau:e}, M qdd + bias_general vs hand {worst_split:e} (relative to max(1, max |tau|))"
    );
    assert!(
        worst_tau <= 1e-10 && worst_split <= 1e-10,
        "generated and hand RNEA disagree"
    );

    // The batched kernels on `&[JointState<f64>]`, and the kernels on states already in lanes,
    // against the scalar kernels: bit for bit (their sines and cosines are one function of the
    // scalar, `emit/trig.rs`).
    let lanes = packed::<WideF64x4>(&js);
    let lanes8 = packed::<WideF64x8>(&js);
    let mut tau_b = vec![Tau::zeros(); BATCH];
    let mut bias_b = vec![Tau::zeros(); BATCH];
    let mut mass_b = vec![Mass::zeros(); BATCH];
    let mut tau_l = vec![nalgebra::SVector::<WideF64x4, N>::zeros(); BATCH / 4];
    let mut bias_l = vec![nalgebra::SVector::<WideF64x4, N>::zeros(); BATCH / 4];
    let mut mass_l = vec![nalgebra::SMatrix::<WideF64x4, N, N>::zeros(); BATCH / 4];
    let mut tau_l8 = vec![SVector::<WideF64x8, N>::zeros(); BATCH / 8];
    let mut bias_l8 = vec![SVector::<WideF64x8, N>::zeros(); BATCH / 8];
    let mut mass_l8 = vec![SMatrix::<WideF64x8, N, N>::zeros(); BATCH / 8];
    arm7::tau_general_batch::<WideF64x4>(&js, &mut tau_b).expect("as many outputs as states");
    arm7::bias_general_batch::<WideF64x4>(&js, &mut bias_b).expect("as many outputs as states");
    arm7::mass_matrix_batch::<WideF64x4>(&js, &mut mass_b).expect("as many outputs as states");
    pass_tau_lanes(&lanes, &mut tau_l);
    pass_bias_lanes(&lanes, &mut bias_l);
    pass_mass_lanes(&lanes, &mut mass_l);
    pass_tau_lanes(&lanes8, &mut tau_l8);
    pass_bias_lanes(&lanes8, &mut bias_l8);
    pass_mass_lanes(&lanes8, &mut mass_l8);
    fn unlaned<L: SimdValue<Element = f64> + nalgebra::Scalar + Copy, const C: usize>(
        v: &[SMatrix<L, N, C>],
    ) -> Vec<SMatrix<f64, N, C>> {
        v.iter()
            .flat_map(|w| (0..L::LANES).map(move |i| w.map(|x| x.extract(i))))
            .collect()
    }
    let worst_batch = [
        worst_of(&tau_b, gen.iter().map(|t| Tau::from(*t))),
        worst_of(&bias_b, bias.iter().map(|t| Tau::from(*t))),
        worst_of(&mass_b, mass.iter().copied()),
        worst_of(&unlaned(&tau_l), gen.iter().map(|t| Tau::from(*t))),
        worst_of(&unlaned(&bias_l), bias.iter().map(|t| Tau::from(*t))),
        worst_of(&unlaned(&mass_l), mass.iter().copied()),
        worst_of(&unlaned(&tau_l8), gen.iter().map(|t| Tau::from(*t))),
        worst_of(&unlaned(&bias_l8), bias.iter().map(|t| Tau::from(*t))),
        worst_of(&unlaned(&mass_l8), mass.iter().copied()),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    println!(
        "batched (WideF64x4, WideF64x8) vs scalar kernels: {worst_batch:e} (relative to max(1, max |value|))"
    );
    assert!(worst_batch == 0.0, "batched and scalar kernels differ");

    let mut g = c.benchmark_group("arm7_planar");
    g.throughput(criterion::Throughput::Elements(BATCH as u64));
    g.bench_function("tau_general", |b| {
        b.iter(|| pass_tau(black_box(&js), &mut gen))
    });
    g.bench_function("hand_rnea", |b| {
        b.iter(|| pass_hand(&hand, black_box(&states), &mut by_hand))
    });
    g.bench_function("mass_matrix", |b| {
        b.iter(|| pass_mass(black_box(&js), &mut mass))
    });
    g.bench_function("bias_general", |b| {
        b.iter(|| pass_bias(black_box(&js), &mut bias))
    });
    g.bench_function("tau_general_batch_f64x4", |b| {
        b.iter(|| arm7::tau_general_batch::<WideF64x4>(black_box(&js), &mut tau_b))
    });
    g.bench_function("tau_general_lanes_f64x4", |b| {
        b.iter(|| pass_tau_lanes(black_box(&lanes), &mut tau_l))
    });
    g.bench_function("tau_general_lanes_f64x8", |b| {
        b.iter(|| pass_tau_lanes(black_box(&lanes8), &mut tau_l8))
    });
    g.finish();

    // tau generated, hand, mass matrix, bias: in a loop, then one state at a time.
    let mut single: [Vec<Duration>; 8] = [(); 8].map(|_| Vec::new());
    // Batched on `&[JointState<f64>]`, on lanes of four and of eight: tau_general,
    // bias_general, mass_matrix.
    let mut batched: [[Vec<Duration>; 3]; 3] = [(); 3].map(|_| [(); 3].map(|_| Vec::new()));
    for round in 0..ROUNDS {
        for (k, t_k) in single.iter_mut().enumerate() {
            let t = Instant::now();
            match k {
                0 => pass_tau(black_box(&js), &mut gen),
                1 => pass_hand(&hand, black_box(&states), &mut by_hand),
                2 => pass_mass(black_box(&js), &mut mass),
                3 => pass_bias(black_box(&js), &mut bias),
                4 => pass_tau_one(black_box(&js), &mut gen),
                5 => pass_hand_one(&hand, black_box(&states), &mut by_hand),
                6 => pass_mass_one(black_box(&js), &mut mass),
                _ => pass_bias_one(black_box(&js), &mut bias),
            }
            t_k.push(t.elapsed());
        }
        // The batched passes, the batch API, lanes of four and of eight first in turn from one
        // round to the next.
        for k in 0..9 {
            let k = (k + 3 * (round % 3)) % 9;
            let t = Instant::now();
            match k {
                0 => arm7::tau_general_batch::<WideF64x4>(black_box(&js), &mut tau_b)
                    .expect("as many outputs as states"),
                1 => arm7::bias_general_batch::<WideF64x4>(black_box(&js), &mut bias_b)
                    .expect("as many outputs as states"),
                2 => arm7::mass_matrix_batch::<WideF64x4>(black_box(&js), &mut mass_b)
                    .expect("as many outputs as states"),
                3 => pass_tau_lanes(black_box(&lanes), &mut tau_l),
                4 => pass_bias_lanes(black_box(&lanes), &mut bias_l),
                5 => pass_mass_lanes(black_box(&lanes), &mut mass_l),
                6 => pass_tau_lanes(black_box(&lanes8), &mut tau_l8),
                7 => pass_bias_lanes(black_box(&lanes8), &mut bias_l8),
                _ => pass_mass_lanes(black_box(&lanes8), &mut mass_l8),
            }
            batched[k / 3][k % 3].push(t.elapsed());
        }
    }
    black_box((&tau_b, &bias_b, &mass_b, &tau_l, &bias_l, &mass_l));
    black_box((&tau_l8, &bias_l8, &mass_l8));
    black_box((&gen, &by_hand, &mass, &bias));
    let [g_ns, h_ns, m_ns, b_ns, g1, h1, m1, b1] = single.map(median_ns);
    println!(
        "\nmedian ns per call over {ROUNDS} alternating passes of {BATCH} random states, f64,"
    );
    println!("in a plain loop and one state at a time (each state through black_box)");
    println!("                           loop   one at a time");
    println!("  tau_general (generated) {g_ns:>7.1} {g1:>10.1}");
    println!("  hand RNEA tau           {h_ns:>7.1} {h1:>10.1}");
    println!(
        "  generated / hand        {:>7.2} {:>10.2}",
        g_ns / h_ns,
        g1 / h1
    );
    println!("  mass_matrix             {m_ns:>7.1} {m1:>10.1}");
    println!("  bias_general            {b_ns:>7.1} {b1:>10.1}");
    println!(
        "\nbatched, median ns per state over the same passes; the ratios: per-state throughput against the single-state kernel one at a time (and in the loop)"
    );
    println!("  kernel           one   loop    batch (&[JointState<f64>], WideF64x4)    lanes (JointState<WideF64x4>)    lanes (JointState<WideF64x8>)");
    let [tb, tl, tl8] = batched.map(|t| t.map(median_ns));
    for (i, (name, one, looped)) in [
        ("tau_general", g1, g_ns),
        ("bias_general", b1, b_ns),
        ("mass_matrix", m1, m_ns),
    ]
    .into_iter()
    .enumerate()
    {
        println!(
            "  {name:<14} {one:>6.1} {looped:>6.1}    {:>7.1} {:>5.2}x ({:.2}x)          {:>7.1} {:>5.2}x ({:.2}x)          {:>7.1} {:>5.2}x ({:.2}x)",
            tb[i],
            one / tb[i],
            looped / tb[i],
            tl[i],
            one / tl[i],
            looped / tl[i],
            tl8[i],
            one / tl8[i],
            looped / tl8[i]
        );
    }
    op_counts();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(10)
}

criterion_group! {
    name = benches;
    config = config();
    targets = joints
}
criterion_main!(benches);
