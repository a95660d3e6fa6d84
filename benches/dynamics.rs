//! Dynamics kernel speed, f64: eq16, eq24 and eq32 of `dtilde-generated` in every mode beside
//! the recursive Newton-Euler form a person writes with nalgebra (`support/hand_dynamics.rs`,
//! independent of the engine), on one batch of random states in one run, checked to agree before
//! they are timed; and the operation counts of both sides (the kernel's from its `KERNELS` entry,
//! the hand-written form's counted by running it once on `support/count.rs`'s counting scalar).
//!
//! Criterion measures each; the summary table at the end is computed here from the medians of
//! `ROUNDS` alternating passes of the batch per kernel (generated, hand, generated, ...), so that
//! a change in the load of the machine affects both sides alike (as `kernels.rs` does). The same
//! rounds time the batch API, `{kernel}_batch::<WideF64x4>` on the kernel's own state structs,
//! and the kernel on those states already in lanes (`{Kernel}State::<L>::from_lanes`, as a
//! caller that keeps its states in lanes holds them), four f64 a lane in `WideF64x4` and eight
//! in `WideF64x8` (each checked first to be the kernel on each state bit for bit), per state
//! against the kernel one state at a time.

#[path = "support/count.rs"]
mod count;
#[path = "support/hand_dynamics.rs"]
mod hand_dynamics;

use count::{Counted, Ops};
use criterion::{criterion_group, criterion_main, Criterion};
use dtilde_generated as k;
use dtilde_generated::{WideF64x4, WideF64x8};
use hand_dynamics::State;
use nalgebra::{Matrix3, SimdValue, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::{Duration, Instant};

type V = Vector3<f64>;
type W = Vector3<WideF64x4>;
type W8 = Vector3<WideF64x8>;
type S = State<f64>;

/// States per batch: a state of every input is about 1 KB, so that the batch stays in L2.
const BATCH: usize = 512;
/// Timed passes of the batch per kernel and side, for the summary table.
const ROUNDS: usize = 201;
/// The first states of the batch passed over again and again (`BATCH / HOT` passes a sample),
/// which with their structs in lanes (about 1 KiB a state each) stay in the first-level data
/// cache: what their table times is arithmetic, not the bandwidth of the second-level cache.
const HOT: usize = 16;
/// The largest relative difference |g − h| / |h| allowed between the two sides.
const TOLERANCE: f64 = 1e-12;

/// One side of a comparison: a kernel on one state, inlined into every pass that calls it. A
/// closure or function item passed as `impl Fn` is called through its own function (a function
/// item's through the `Fn::call` shim), into which the kernel is inlined, and the inliner may
/// leave that out of line, on one side and not the other; a statically called
/// `#[inline(always)]` method is inlined wherever it is called, and the kernels and hand forms
/// inside it are `#[inline(always)]` too. The disassembly of every pass holds no call
/// (`docs/performance-history.md`, "Both sides inlined").
trait Side: Copy {
    fn eval(self, s: &S) -> V;
}

/// One kernel of `dtilde-generated` (called positionally with the state's fields) and its
/// hand-written form, on f64 and on the counting scalar.
struct Case<G, H> {
    equation: &'static str,
    mode: &'static str,
    generated: G,
    hand: H,
    /// The states in the kernel's own struct and in lanes of it (built once, not timed), and
    /// the passes over them.
    batch: fn(&[S], &'static k::Kernel) -> Batched,
    counted: fn(&State<Counted>) -> Vector3<Counted>,
}

/// A pass over states built beforehand, into `out`.
type Pass<O> = Box<dyn Fn(&mut [O])>;

/// The passes over states already in the kernel's own struct.
struct Batched {
    /// `{kernel}_batch::<WideF64x4>` on the structs, and `::<WideF64x8>`.
    batch: Pass<V>,
    batch8: Pass<V>,
    /// The kernel (`eval`) on the structs in `WideF64x4` lanes, and in `WideF64x8` lanes.
    lanes: Pass<W>,
    lanes8: Pass<W8>,
}

/// A kernel's case: the kernel called with the state's fields in its order, the hand-written
/// form of the same name, each a [`Side`].
macro_rules! case {
    ($eq:literal, $mode:literal, $name:ident, $state:ident, $batch:ident;
     $($field:ident $([$i:literal])?)*) => {
        Case {
            equation: $eq,
            mode: $mode,
            generated: {
                #[derive(Clone, Copy)]
                struct Generated;
                impl Side for Generated {
                    #[inline(always)]
                    fn eval(self, s: &S) -> V {
                        k::$name($(s.$field$([$i])?),*)
                    }
                }
                Generated
            },
            hand: {
                #[derive(Clone, Copy)]
                struct Hand;
                impl Side for Hand {
                    #[inline(always)]
                    fn eval(self, s: &S) -> V {
                        hand_dynamics::$name::<f64>(s)
                    }
                }
                Hand
            },
            batch: |states: &[S], kernel: &'static k::Kernel| {
                let structs: Vec<k::$state<f64>> = states
                    .iter()
                    .map(|s| {
                        let vectors: Vec<V> =
                            kernel.vector_inputs.iter().map(|n| s.vector(n)).collect();
                        let scalars: Vec<f64> =
                            kernel.scalar_inputs.iter().map(|n| s.scalar(n)).collect();
                        let tensors: Vec<Matrix3<f64>> =
                            kernel.tensor_inputs.iter().map(|n| s.tensor(n)).collect();
                        k::$state::from_inputs(&vectors, &scalars, &tensors)
                            .expect("the kernel's inputs")
                    })
                    .collect();
                let lanes: Vec<k::$state<WideF64x4>> = structs
                    .chunks_exact(4)
                    .map(|c| k::$state::from_lanes(c).expect("four states"))
                    .collect();
                let lanes8: Vec<k::$state<WideF64x8>> = structs
                    .chunks_exact(8)
                    .map(|c| k::$state::from_lanes(c).expect("eight states"))
                    .collect();
                let structs = std::rc::Rc::new(structs);
                let structs8 = std::rc::Rc::clone(&structs);
                Batched {
                    batch: Box::new(move |out: &mut [V]| {
                        k::$batch::<WideF64x4>(black_box(&structs[..]), out)
                            .expect("as many outputs as states")
                    }),
                    batch8: Box::new(move |out: &mut [V]| {
                        k::$batch::<WideF64x8>(black_box(&structs8[..]), out)
                            .expect("as many outputs as states")
                    }),
                    lanes: Box::new(move |out: &mut [W]| {
                        for (s, o) in black_box(&lanes).iter().zip(out.iter_mut()) {
                            *o = s.eval();
                        }
                    }),
                    lanes8: Box::new(move |out: &mut [W8]| {
                        for (s, o) in black_box(&lanes8).iter().zip(out.iter_mut()) {
                            *o = s.eval();
                        }
                    }),
                }
            },
            counted: hand_dynamics::$name::<Counted>,
        }
    };
}

fn vector(rng: &mut StdRng) -> V {
    V::from_fn(|_, _| rng.random_range(-1.0..1.0))
}

fn symmetric(rng: &mut StdRng) -> Matrix3<f64> {
    let a = Matrix3::from_fn(|_, _| rng.random_range(-1.0..1.0));
    (a + a.transpose()) * 0.5
}

/// A random state: vector components and tensor elements (symmetric) uniform in [-1, 1],
/// masses in [0.5, 2].
fn random(rng: &mut StdRng) -> S {
    State {
        omega: vector(rng),
        d0_omega: vector(rng),
        w: std::array::from_fn(|_| vector(rng)),
        dw: std::array::from_fn(|_| vector(rng)),
        p_co1: vector(rng),
        joint: std::array::from_fn(|_| vector(rng)),
        centre: std::array::from_fn(|_| vector(rng)),
        da_vc: vector(rng),
        h_c: vector(rng),
        d0_h_c: vector(rng),
        m_c: rng.random_range(0.5..2.0),
        m: std::array::from_fn(|_| rng.random_range(0.5..2.0)),
        i_c: symmetric(rng),
        d0_i_c: symmetric(rng),
        i: std::array::from_fn(|_| symmetric(rng)),
    }
}

/// One pass of `f` over the batch, written to `out` so that nothing is optimised away.
#[inline(never)]
fn pass(f: impl Side, states: &[S], out: &mut [V]) {
    for (s, o) in states.iter().zip(out.iter_mut()) {
        *o = f.eval(s);
    }
}

/// One pass of `f` over the batch, one state at a time: each state goes through `black_box`, so
/// that the compiler cannot evaluate several states at once in the lanes of a vector register
/// (which it does in `pass`'s loop for some kernels, or their hand forms).
#[inline(never)]
fn pass_one(f: impl Side, states: &[S], out: &mut [V]) {
    for (s, o) in states.iter().zip(out.iter_mut()) {
        *o = f.eval(black_box(s));
    }
}

/// How long `f` takes.
fn elapsed(f: impl FnOnce()) -> Duration {
    let t = Instant::now();
    f();
    t.elapsed()
}

fn median_ns(mut samples: Vec<Duration>) -> f64 {
    samples.sort();
    samples[samples.len() / 2].as_secs_f64() * 1e9 / BATCH as f64
}

/// A row of the summary table.
struct Row {
    name: String,
    generated: f64,
    hand: f64,
    /// The same, one state at a time (`pass_one`).
    generated_one: f64,
    hand_one: f64,
    /// The generated kernel on states in `WideF64x4` lanes, and in `WideF64x8` lanes, per state.
    lanes: f64,
    lanes8: f64,
    /// The batch API on the states, per state, on `WideF64x4` and on `WideF64x8`.
    batch: f64,
    batch8: f64,
    /// The kernel one state at a time and on lanes of four and of eight, on the `HOT` states.
    hot_one: f64,
    hot_lanes: f64,
    hot_lanes8: f64,
    /// The largest relative difference between the two sides over the batch.
    worst: f64,
    kernel_ops: Ops,
    hand_ops: Ops,
}

fn compare<G, H>(c: &mut Criterion, case: Case<G, H>, states: &[S]) -> Row
where
    G: Side,
    H: Side,
{
    let name = format!("{}_{}", case.equation, case.mode);
    let kernel = k::KERNELS
        .iter()
        .find(|k| k.equation == case.equation && k.mode == case.mode)
        .unwrap_or_else(|| panic!("{name}: no such kernel in dtilde-generated"));
    // The positional call must take the state's fields in the kernel's order: the dispatch
    // table, given the inputs by name, computes the same, bit for bit.
    for s in &states[..16] {
        let vectors: Vec<V> = kernel.vector_inputs.iter().map(|n| s.vector(n)).collect();
        let scalars: Vec<f64> = kernel.scalar_inputs.iter().map(|n| s.scalar(n)).collect();
        let tensors: Vec<Matrix3<f64>> = kernel.tensor_inputs.iter().map(|n| s.tensor(n)).collect();
        let by_name = (kernel.eval)(&vectors, &scalars, &tensors)
            .and_then(k::Output::vector)
            .expect("the kernel's inputs");
        assert!(
            by_name == case.generated.eval(s),
            "{name}: the bench calls the kernel with its inputs out of order"
        );
    }
    let worst = states
        .iter()
        .map(|s| {
            let (g, h) = (case.generated.eval(s), case.hand.eval(s));
            (g - h).norm() / h.norm().max(f64::MIN_POSITIVE)
        })
        .fold(0.0, f64::max);
    assert!(
        worst <= TOLERANCE,
        "{name}: the generated kernel and the hand-written Newton-Euler form differ by {worst:e} \
         (relative) on the random states, more than {TOLERANCE:e}"
    );
    // Through the batch API and on lanes, bit for bit the kernel on each state.
    let passes = (case.batch)(states, kernel);
    let mut batch_out = vec![V::zeros(); states.len()];
    let mut lane_out = vec![W::zeros(); states.len() / 4];
    let mut lane8_out = vec![W8::zeros(); states.len() / 8];
    let mut batch8_out = vec![V::zeros(); states.len()];
    (passes.batch)(&mut batch_out);
    (passes.batch8)(&mut batch8_out);
    (passes.lanes)(&mut lane_out);
    (passes.lanes8)(&mut lane8_out);
    for (i, s) in states.iter().enumerate() {
        let one = case.generated.eval(s);
        assert!(
            batch_out[i] == one && batch8_out[i] == one,
            "{name}: the batch API's output {i} is not the kernel on state {i}"
        );
        assert!(
            lane_out[i / 4].map(|x| x.extract(i % 4)) == one,
            "{name}: lane {} of the kernel on WideF64x4 lanes is not the kernel on state {i}",
            i % 4
        );
        assert!(
            lane8_out[i / 8].map(|x| x.extract(i % 8)) == one,
            "{name}: lane {} of the kernel on WideF64x8 lanes is not the kernel on state {i}",
            i % 8
        );
    }
    let (counted, hand_ops) = count::count(|| (case.counted)(&states[0].map(Counted)));
    assert!(
        counted.map(|x| x.0) == case.hand.eval(&states[0]),
        "{name}: the counted hand-written form computes something else"
    );
    let mut out = vec![V::zeros(); BATCH];
    let mut g = c.benchmark_group(&name);
    g.throughput(criterion::Throughput::Elements(BATCH as u64));
    g.bench_function("generated", |b| {
        b.iter(|| pass(case.generated, black_box(states), &mut out))
    });
    g.bench_function("hand", |b| {
        b.iter(|| pass(case.hand, black_box(states), &mut out))
    });
    g.finish();
    let (mut gen, mut hand) = (Vec::new(), Vec::new());
    let (mut gen_one, mut hand_one) = (Vec::new(), Vec::new());
    let (mut lanes, mut lanes8) = (Vec::new(), Vec::new());
    let (mut batch, mut batch8) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        gen.push(elapsed(|| {
            pass(case.generated, black_box(states), &mut out)
        }));
        hand.push(elapsed(|| pass(case.hand, black_box(states), &mut out)));
        gen_one.push(elapsed(|| {
            pass_one(case.generated, black_box(states), &mut out)
        }));
        hand_one.push(elapsed(|| pass_one(case.hand, black_box(states), &mut out)));
        lanes.push(elapsed(|| (passes.lanes)(&mut lane_out)));
        lanes8.push(elapsed(|| (passes.lanes8)(&mut lane8_out)));
        batch.push(elapsed(|| (passes.batch)(&mut batch_out)));
        batch8.push(elapsed(|| (passes.batch8)(&mut batch8_out)));
    }
    let hot = &states[..HOT];
    let hot_passes = (case.batch)(hot, kernel);
    let (mut hot_one, mut hot_lanes, mut hot_lanes8) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        hot_one.push(elapsed(|| {
            for _ in 0..BATCH / HOT {
                pass_one(case.generated, black_box(hot), &mut out[..HOT])
            }
        }));
        hot_lanes.push(elapsed(|| {
            for _ in 0..BATCH / HOT {
                (hot_passes.lanes)(&mut lane_out[..HOT / 4])
            }
        }));
        hot_lanes8.push(elapsed(|| {
            for _ in 0..BATCH / HOT {
                (hot_passes.lanes8)(&mut lane8_out[..HOT / 8])
            }
        }));
    }
    black_box(&batch_out);
    black_box(&batch8_out);
    black_box(&out);
    black_box(&lane_out);
    black_box(&lane8_out);
    let o = kernel.ops;
    Row {
        name,
        generated: median_ns(gen),
        hand: median_ns(hand),
        generated_one: median_ns(gen_one),
        hand_one: median_ns(hand_one),
        lanes: median_ns(lanes),
        lanes8: median_ns(lanes8),
        batch: median_ns(batch),
        batch8: median_ns(batch8),
        hot_one: median_ns(hot_one),
        hot_lanes: median_ns(hot_lanes),
        hot_lanes8: median_ns(hot_lanes8),
        worst,
        kernel_ops: Ops {
            mul: o.mul,
            add: o.add,
            neg: o.neg,
        },
        hand_ops,
    }
}

fn versus_hand(c: &mut Criterion) -> Vec<Row> {
    let mut rng = StdRng::seed_from_u64(24);
    let states: Vec<S> = (0..BATCH).map(|_| random(&mut rng)).collect();
    let st = &states;
    vec![
        compare(
            c,
            case!("eq16", "general", eq16_general, Eq16GeneralState, eq16_general_batch;
                omega d0_omega w[0] dw[0] w[1] dw[1] w[2] dw[2] w[3] dw[3] p_co1 joint[0] joint[1]
                joint[2] centre[0] centre[1] centre[2] centre[3] da_vc m_c m[0] m[1] m[2] m[3]),
            st,
        ),
        compare(
            c,
            case!("eq16", "fixed", eq16_fixed, Eq16FixedState, eq16_fixed_batch;
                omega d0_omega p_co1 joint[0] joint[1] joint[2] centre[0] centre[1] centre[2]
                centre[3] da_vc m_c m[0] m[1] m[2] m[3]),
            st,
        ),
        compare(
            c,
            case!("eq16", "limited", eq16_limited, Eq16LimitedState, eq16_limited_batch;
                d0_omega dw[0] dw[1] dw[2] dw[3] p_co1 joint[0] joint[1] joint[2] centre[0]
                centre[1] centre[2] centre[3] da_vc m_c m[0] m[1] m[2] m[3]),
            st,
        ),
        compare(
            c,
            case!("eq24", "general", eq24_general, Eq24GeneralState, eq24_general_batch;
                omega d0_omega w[0] dw[0] w[1] dw[1] w[2] dw[2] w[3] dw[3] p_co1 joint[0] joint[1]
                joint[2] h_c d0_h_c centre[0] centre[1] centre[2] centre[3] i_c d0_i_c i[0] i[1]
                i[2] i[3] m_c m[0] m[1] m[2] m[3]),
            st,
        ),
        compare(
            c,
            case!("eq24", "fixed", eq24_fixed, Eq24FixedState, eq24_fixed_batch;
                omega d0_omega p_co1 joint[0] joint[1] joint[2] h_c d0_h_c centre[0] centre[1]
                centre[2] centre[3] i_c d0_i_c i[0] i[1] i[2] i[3] m_c m[0] m[1] m[2] m[3]),
            st,
        ),
        compare(
            c,
            case!("eq24", "limited", eq24_limited, Eq24LimitedState, eq24_limited_batch;
                omega d0_omega dw[0] dw[1] dw[2] dw[3] p_co1 joint[0] joint[1] joint[2] h_c d0_h_c
                centre[0] centre[1] centre[2] centre[3] i_c d0_i_c i[0] i[1] i[2] i[3] m_c m[0]
                m[1] m[2] m[3]),
            st,
        ),
        compare(
            c,
            case!("eq32", "general", eq32_general, Eq32GeneralState, eq32_general_batch;
                omega d0_omega w[0] dw[0] w[1] dw[1] w[2] dw[2] w[3] dw[3] p_co1 joint[0] joint[1]
                joint[2] centre[0] centre[1] centre[2] centre[3] da_vc i[0] i[1] i[2] i[3] m[0]
                m[1] m[2] m[3]),
            st,
        ),
        compare(
            c,
            case!("eq32", "fixed", eq32_fixed, Eq32FixedState, eq32_fixed_batch;
                omega d0_omega p_co1 joint[0] joint[1] joint[2] centre[0] centre[1] centre[2]
                centre[3] da_vc i[0] i[1] i[2] i[3] m[0] m[1] m[2] m[3]),
            st,
        ),
        compare(
            c,
            case!("eq32", "limited", eq32_limited, Eq32LimitedState, eq32_limited_batch;
                d0_omega dw[0] dw[1] dw[2] dw[3] p_co1 joint[0] joint[1] joint[2] centre[0]
                centre[1] centre[2] centre[3] da_vc i[0] i[1] i[2] i[3] m[0] m[1] m[2] m[3]),
            st,
        ),
    ]
}

fn dynamics(c: &mut Criterion) {
    let rows = versus_hand(c);
    println!(
        "\nmedian ns per call over {ROUNDS} alternating passes of {BATCH} random states, f64;"
    );
    println!("one at a time: the same, each state through black_box (no evaluating four at once);");
    println!(
        "operations mul/add/neg: the kernel's (KERNELS[..].ops), the hand-written form's (counted)"
    );
    println!(
        "batch, batch8: {{kernel}}_batch::<WideF64x4> and ::<WideF64x8> on \
         &[{{Kernel}}State<f64>]; lanes, lanes8: the \
         kernel on those states already in WideF64x4 and WideF64x8 lanes (from_lanes); each in \
         ns per state, and its per-state throughput against the kernel one state at a time"
    );
    println!(
        "{:<16} {:>10} {:>10} {:>15} {:>10} {:>10} {:>7} {:>16} {:>16} {:>10} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
        "kernel",
        "generated",
        "hand",
        "generated/hand",
        "one: gen.",
        "one: hand",
        "ratio",
        "kernel ops",
        "hand ops",
        "worst",
        "batch",
        "ratio",
        "batch8",
        "ratio",
        "lanes",
        "ratio",
        "lanes8",
        "ratio"
    );
    for r in &rows {
        println!(
            "{:<16} {:>10.1} {:>10.1} {:>15.2} {:>10.1} {:>10.1} {:>7.2} {:>16} {:>16} {:>10.1e} {:>7.1} {:>6.2}x {:>7.1} {:>6.2}x {:>7.1} {:>6.2}x {:>7.1} {:>6.2}x",
            r.name,
            r.generated,
            r.hand,
            r.generated / r.hand,
            r.generated_one,
            r.hand_one,
            r.generated_one / r.hand_one,
            r.kernel_ops.to_string(),
            r.hand_ops.to_string(),
            r.worst,
            r.batch,
            r.generated_one / r.batch,
            r.batch8,
            r.generated_one / r.batch8,
            r.lanes,
            r.generated_one / r.lanes,
            r.lanes8,
            r.generated_one / r.lanes8
        );
    }
    println!(
        "\nthe first {HOT} states, passed over {} times a sample (in the first-level cache), \
         ns per state: the kernel one state at a time, and on the same states in lanes",
        BATCH / HOT
    );
    println!(
        "{:<16} {:>10} {:>8} {:>7} {:>8} {:>7}",
        "kernel", "one: gen.", "lanes", "ratio", "lanes8", "ratio"
    );
    for r in &rows {
        println!(
            "{:<16} {:>10.2} {:>8.2} {:>6.2}x {:>8.2} {:>6.2}x",
            r.name,
            r.hot_one,
            r.hot_lanes,
            r.hot_one / r.hot_lanes,
            r.hot_lanes8,
            r.hot_one / r.hot_lanes8
        );
    }
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20)
}

criterion_group! {
    name = benches;
    config = config();
    targets = dynamics
}
criterion_main!(benches);
