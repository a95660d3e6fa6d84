//! Kernel speed, f64, on one batch of random states in one run: every generated kernel beside the
//! compact form a person writes with nalgebra (`support/hand.rs`), checked to agree before it is
//! timed, and its batched form on `WideF64x4` lanes and the kernel on states kept in lanes of four
//! and of eight f64 (`WideF64x4`, `WideF64x8`), each checked equal to it, bit for bit; eq21 and
//! eq7 beside their naive term-by-term forms and the interpreter.
//!
//! Criterion measures each; the summary tables at the end are computed here from the medians of
//! `ROUNDS` alternating passes per kernel (generated, hand, generated, ...), so that a change in
//! the load of the machine affects both sides alike. Three tables:
//!
//! - the whole batch, whose inputs and outputs (0.5 to 1.7 MiB) stream from the second- or
//!   third-level cache;
//! - the first states of it that fit in the first-level cache, passed over again and again, so
//!   that what is timed is arithmetic and not the memory's bandwidth;
//! - the same states one at a time. In a plain loop the compiler vectorises the smaller kernels
//!   (either side, or both) across states, gathering four states' components into the lanes of a
//!   vector register; a controller that evaluates one state per tick gets none of that.

#[path = "support/hand.rs"]
mod hand;

use criterion::{criterion_group, criterion_main, Criterion};
use dtilde::symbolic::{Assignment, Model, Value};
use dtilde_generated::{self as k, WideF64x4, WideF64x8};
use nalgebra::{SimdValue, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::{Duration, Instant};

type V = Vector3<f64>;

/// States per batch.
const BATCH: usize = 4096;
/// Timed passes of the batch per kernel and side, for the summary table.
const ROUNDS: usize = 301;
/// The inputs and outputs of the hot states, which stay in the first-level data cache (32 KiB
/// on this machine) while they are passed over again and again.
const HOT_BYTES: usize = 16 * 1024;

/// One side of a comparison: a kernel on one state, inlined into every pass that calls it.
///
/// A closure or function item passed as `impl Fn` is called through a function of its own (a
/// function item's `Fn::call` shim), into which the kernel is inlined, and the inliner may leave
/// that out of line, on one side and not the other. A statically called `#[inline(always)]`
/// method is inlined wherever it is called, and so, inside it, is each kernel and hand form, all
/// `#[inline(always)]` themselves (the kernels up to codegen's `ALWAYS_INLINE_OPS`, which every
/// kernel here is below). The lanes side is a closure over `State::eval`, which is `#[inline]`;
/// what shows that every pass, its too, is free of calls is the disassembly
/// (`docs/performance-history.md`, "Both sides inlined").
trait Side<const N: usize>: Copy {
    fn eval(self, a: &[V; N]) -> V;
}

/// One kernel of `dtilde-generated`, its hand-written form (each a [`Side`]), and its batched
/// form on states built from the same inputs. All are static calls, so that each kernel is
/// inlined into its pass over the batch as it would be in a user's loop.
struct Case<G, H, F, B, P, E, P8, E8> {
    name: &'static str,
    generated: G,
    hand: H,
    state: F,
    batch: B,
    /// The states four at a time, already in `WideF64x4` lanes (a caller's own SoA layout).
    packed: P,
    /// The kernel on one state of lanes.
    lanes: E,
    /// The states eight at a time in `WideF64x8` lanes, and the kernel on one of them.
    packed8: P8,
    lanes8: E8,
}

type W = Vector3<WideF64x4>;
type W8 = Vector3<WideF64x8>;

/// A kernel's case: its positional function called with the elements of an array, its state
/// struct and its batched form on `WideF64x4` lanes.
macro_rules! case {
    ($name:ident, $batch:ident, $state:ident, $hand:path; $($i:literal)*) => {
        Case {
            name: stringify!($name),
            generated: {
                #[derive(Clone, Copy)]
                struct Generated;
                impl Side<{ [$($i),*].len() }> for Generated {
                    #[inline(always)]
                    fn eval(self, a: &[V; { [$($i),*].len() }]) -> V {
                        k::$name($(a[$i]),*)
                    }
                }
                Generated
            },
            hand: {
                #[derive(Clone, Copy)]
                struct Hand;
                impl Side<{ [$($i),*].len() }> for Hand {
                    #[inline(always)]
                    fn eval(self, a: &[V; { [$($i),*].len() }]) -> V {
                        $hand(a)
                    }
                }
                Hand
            },
            state: |a: &[V; _]| k::$state::from_inputs(a, &[], &[]).expect("the kernel's inputs"),
            batch: |s: &[k::$state<f64>], out: &mut [V]| {
                k::$batch::<WideF64x4>(s, out).expect("as many outputs as states")
            },
            packed: |states: &[[V; _]]| -> Vec<k::$state<WideF64x4>> {
                states
                    .chunks_exact(4)
                    .map(|c| {
                        let lanes: Vec<W> = (0..c[0].len())
                            .map(|i| {
                                W::from_fn(|j, _| {
                                    WideF64x4::from([c[0][i][j], c[1][i][j], c[2][i][j], c[3][i][j]])
                                })
                            })
                            .collect();
                        k::$state::from_inputs(&lanes, &[], &[]).expect("the kernel's inputs")
                    })
                    .collect()
            },
            lanes: |s: &k::$state<WideF64x4>| s.eval(),
            packed8: |states: &[[V; _]]| -> Vec<k::$state<WideF64x8>> {
                states
                    .chunks_exact(8)
                    .map(|c| {
                        let one: Vec<k::$state<f64>> = c
                            .iter()
                            .map(|a| k::$state::from_inputs(a, &[], &[]).expect("the kernel's inputs"))
                            .collect();
                        k::$state::from_lanes(&one).expect("eight states")
                    })
                    .collect()
            },
            lanes8: |s: &k::$state<WideF64x8>| s.eval(),
        }
    };
}

fn states<const N: usize>(rng: &mut StdRng) -> Vec<[V; N]> {
    (0..BATCH)
        .map(|_| std::array::from_fn(|_| V::from_fn(|_, _| rng.random_range(-1.0..1.0))))
        .collect()
}

/// One pass of `f` over the batch, written to `out` so that nothing is optimised away.
#[inline(never)]
fn pass<const N: usize>(f: impl Side<N>, states: &[[V; N]], out: &mut [V]) {
    for (s, o) in states.iter().zip(out.iter_mut()) {
        *o = f.eval(s);
    }
}

/// One pass of `f` over the batch, one state at a time: each state goes through `black_box`, so
/// that the compiler cannot evaluate several states at once in the vector registers (as it does
/// with `pass`'s loop, gathering the states' components into lanes, for the smaller kernels).
#[inline(never)]
fn pass_one<const N: usize>(f: impl Side<N>, states: &[[V; N]], out: &mut [V]) {
    for (s, o) in states.iter().zip(out.iter_mut()) {
        *o = f.eval(black_box(s));
    }
}

/// One pass of `f` over states in lanes.
#[inline(never)]
fn pass_lanes<S, O>(f: impl Fn(&S) -> O, states: &[S], out: &mut [O]) {
    for (s, o) in states.iter().zip(out.iter_mut()) {
        *o = f(s);
    }
}

/// The largest relative difference |g - h| / |h| between the two sides over the batch.
fn disagreement<const N: usize>(
    generated: impl Side<N>,
    hand: impl Side<N>,
    states: &[[V; N]],
) -> f64 {
    states
        .iter()
        .map(|s| {
            let (g, h) = (generated.eval(s), hand.eval(s));
            (g - h).norm() / h.norm().max(f64::MIN_POSITIVE)
        })
        .fold(0.0, f64::max)
}

/// The median of `samples`, each the time of `evaluations` states, in ns per state.
fn median_ns(mut samples: Vec<Duration>, evaluations: usize) -> f64 {
    samples.sort();
    samples[samples.len() / 2].as_secs_f64() * 1e9 / evaluations as f64
}

/// Median ns per state of each side on one set of states.
struct Times {
    /// How many states were passed over.
    states: usize,
    /// The size of their inputs and outputs, in KiB.
    kib: f64,
    generated: f64,
    hand: f64,
    batch: f64,
    lanes: f64,
    /// The kernel on states in `WideF64x8` lanes.
    lanes8: f64,
}

/// A row of the summary tables: the kernel on the whole batch, streamed from memory, and on the
/// states of it that fit in the first-level cache.
struct Row {
    name: &'static str,
    streamed: Times,
    hot: Times,
    /// The hot states with the single-state kernels called one state at a time.
    one: Times,
}

fn compare<const N: usize, G, H, F, B, S, P, E, SL, P8, E8, SL8>(
    c: &mut Criterion,
    case: Case<G, H, F, B, P, E, P8, E8>,
    rng: &mut StdRng,
) -> Row
where
    G: Side<N>,
    H: Side<N>,
    F: Fn(&[V; N]) -> S,
    B: Fn(&[S], &mut [V]) + Copy,
    P: Fn(&[[V; N]]) -> Vec<SL>,
    E: Fn(&SL) -> W + Copy,
    P8: Fn(&[[V; N]]) -> Vec<SL8>,
    E8: Fn(&SL8) -> W8 + Copy,
{
    let states = states::<N>(rng);
    let worst = disagreement(case.generated, case.hand, &states);
    assert!(
        worst <= 1e-12,
        "{}: generated and hand-written differ by {worst:e} (relative)",
        case.name
    );
    let structs: Vec<S> = states.iter().map(&case.state).collect();
    let (mut single, mut batched) = (vec![V::zeros(); BATCH], vec![V::zeros(); BATCH]);
    pass(case.generated, &states, &mut single);
    (case.batch)(&structs, &mut batched);
    assert!(
        single == batched,
        "{}: the batched kernel differs from the scalar one",
        case.name
    );
    let packed = (case.packed)(&states);
    let mut lane_out = vec![W::zeros(); BATCH / 4];
    pass_lanes(case.lanes, &packed, &mut lane_out);
    let unpacked = lane_out
        .iter()
        .flat_map(|w| (0..4).map(move |i| w.map(|x| x.0.to_array()[i])));
    assert!(
        unpacked.eq(single.iter().copied()),
        "{}: the kernel on lanes differs from the scalar one",
        case.name
    );
    let packed8 = (case.packed8)(&states);
    let mut lane8_out = vec![W8::zeros(); BATCH / 8];
    pass_lanes(case.lanes8, &packed8, &mut lane8_out);
    let unpacked = lane8_out
        .iter()
        .flat_map(|w| (0..8).map(move |i| w.map(|x| x.extract(i))));
    assert!(
        unpacked.eq(single.iter().copied()),
        "{}: the kernel on eight lanes differs from the scalar one",
        case.name
    );
    let mut out = vec![V::zeros(); BATCH];
    let mut g = c.benchmark_group(case.name);
    g.throughput(criterion::Throughput::Elements(BATCH as u64));
    g.bench_function("generated", |b| {
        b.iter(|| pass(case.generated, black_box(&states), &mut out))
    });
    g.bench_function("hand", |b| {
        b.iter(|| pass(case.hand, black_box(&states), &mut out))
    });
    g.bench_function("batch_f64x4", |b| {
        b.iter(|| (case.batch)(black_box(&structs), &mut out))
    });
    g.bench_function("lanes_f64x4", |b| {
        b.iter(|| pass_lanes(case.lanes, black_box(&packed), &mut lane_out))
    });
    g.bench_function("lanes_f64x8", |b| {
        b.iter(|| pass_lanes(case.lanes8, black_box(&packed8), &mut lane8_out))
    });
    g.finish();
    let streamed = timed(&case, &states, &structs, (&packed, &packed8), 1, false);
    // The first states of the batch, as many as fit in `HOT_BYTES` (a multiple of 8), passed
    // over until they are about `BATCH` evaluations (`BATCH / hot` passes).
    let hot = (HOT_BYTES / (N + 1) / size_of::<V>()) / 8 * 8;
    let hot = hot.clamp(8, BATCH);
    let (states, structs) = (&states[..hot], &structs[..hot]);
    let packed = (&packed[..hot / 4], &packed8[..hot / 8]);
    Row {
        name: case.name,
        streamed,
        hot: timed(&case, states, structs, packed, BATCH / hot, false),
        // The batched forms are timed again here, so that their ratios to the single-state
        // kernel one at a time come from the same alternating samples.
        one: timed(&case, states, structs, packed, BATCH / hot, true),
    }
}

/// `pass`, or with `one_at_a_time` `pass_one`, of `f` over `states`.
fn single_pass<const N: usize>(
    one_at_a_time: bool,
    f: impl Side<N>,
    states: &[[V; N]],
    out: &mut [V],
) {
    if one_at_a_time {
        pass_one(f, black_box(states), out)
    } else {
        pass(f, black_box(states), out)
    }
}

/// How long `repeat` calls of `f` take.
fn repeated(repeat: usize, mut f: impl FnMut()) -> Duration {
    let t = Instant::now();
    for _ in 0..repeat {
        f();
    }
    t.elapsed()
}

/// The medians of `ROUNDS` alternating passes of each side over `states`, each pass repeated
/// `repeat` times, in ns per state.
#[allow(clippy::too_many_arguments)]
fn timed<const N: usize, G, H, F, B, S, P, E, SL, P8, E8, SL8>(
    case: &Case<G, H, F, B, P, E, P8, E8>,
    states: &[[V; N]],
    structs: &[S],
    (packed, packed8): (&[SL], &[SL8]),
    repeat: usize,
    one_at_a_time: bool,
) -> Times
where
    G: Side<N>,
    H: Side<N>,
    B: Fn(&[S], &mut [V]) + Copy,
    E: Fn(&SL) -> W + Copy,
    E8: Fn(&SL8) -> W8 + Copy,
{
    let mut out = vec![V::zeros(); states.len()];
    let mut lane_out = vec![W::zeros(); packed.len()];
    let mut lane8_out = vec![W8::zeros(); packed8.len()];
    let evaluations = states.len() * repeat;
    let (mut gen, mut hand, mut batch, mut lanes, mut lanes8) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        gen.push(repeated(repeat, || {
            single_pass(one_at_a_time, case.generated, states, &mut out)
        }));
        hand.push(repeated(repeat, || {
            single_pass(one_at_a_time, case.hand, states, &mut out)
        }));
        batch.push(repeated(repeat, || {
            (case.batch)(black_box(structs), &mut out)
        }));
        lanes.push(repeated(repeat, || {
            pass_lanes(case.lanes, black_box(packed), &mut lane_out)
        }));
        lanes8.push(repeated(repeat, || {
            pass_lanes(case.lanes8, black_box(packed8), &mut lane8_out)
        }));
    }
    black_box(&lane_out);
    black_box(&lane8_out);
    black_box(&out);
    Times {
        states: states.len(),
        kib: (size_of_val(states) + size_of_val(out.as_slice())) as f64 / 1024.0,
        generated: median_ns(gen, evaluations),
        hand: median_ns(hand, evaluations),
        batch: median_ns(batch, evaluations),
        lanes: median_ns(lanes, evaluations),
        lanes8: median_ns(lanes8, evaluations),
    }
}

fn versus_hand(c: &mut Criterion) -> Vec<Row> {
    let mut rng = StdRng::seed_from_u64(8);
    let r = &mut rng;
    vec![
        compare(
            c,
            case!(eq7_general, eq7_general_batch, Eq7GeneralState, hand::eq7_general; 0 1 2 3 4 5 6 7),
            r,
        ),
        compare(
            c,
            case!(eq7_fixed, eq7_fixed_batch, Eq7FixedState, hand::eq7_fixed; 0 1 2 3),
            r,
        ),
        compare(
            c,
            case!(eq7_limited, eq7_limited_batch, Eq7LimitedState, hand::eq7_limited; 0 1 2 3 4 5 6 7),
            r,
        ),
        compare(
            c,
            case!(eq21_general, eq21_general_batch, Eq21GeneralState, hand::eq21_general; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
            r,
        ),
        compare(
            c,
            case!(eq21_fixed, eq21_fixed_batch, Eq21FixedState, hand::eq21_fixed; 0 1 2 3 4 5 6),
            r,
        ),
        compare(
            c,
            case!(eq21_limited, eq21_limited_batch, Eq21LimitedState, hand::eq21_limited; 0 1 2 3 4 5 6 7 8 9 10 11 12),
            r,
        ),
        compare(
            c,
            case!(eq31_general, eq31_general_batch, Eq31GeneralState, hand::eq31_general; 0 1 2 3 4 5 6 7 8 9 10 11),
            r,
        ),
        compare(
            c,
            case!(eq31_fixed, eq31_fixed_batch, Eq31FixedState, hand::eq31_fixed; 0 1 2 3 4 5),
            r,
        ),
        compare(
            c,
            case!(eq31_limited, eq31_limited_batch, Eq31LimitedState, hand::eq31_limited; 0 1 2 3 4 5 6 7 8 9 10 11),
            r,
        ),
    ]
}
/// eq21 general and eq7 general against their naive forms, and eq21 against the interpreter.
fn versus_naive(c: &mut Criterion) {
    let a: Vec<V> = (0..17)
        .map(|i| {
            let x = i as f64;
            V::new(0.3 + 0.1 * x, -0.7 + 0.05 * x, 0.2 - 0.03 * x)
        })
        .collect();
    let mut g = c.benchmark_group("eq21_general_single");
    g.bench_function("optimised", |b| {
        b.iter(|| {
            let a = black_box(&a);
            k::eq21_general(
                a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12],
                a[13], a[14], a[15], a[16],
            )
        })
    });
    g.bench_function("naive", |b| {
        b.iter(|| {
            let a = black_box(&a);
            k::eq21_general_naive(
                a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12],
                a[13], a[14], a[15], a[16],
            )
        })
    });
    let model = Model::paper();
    let form = model.derive("eq21", "general").unwrap().applied.kept;
    let named: BTreeMap<String, Value> = model
        .inputs(&form)
        .into_iter()
        .enumerate()
        .map(|(i, n)| (n, Value::Vector(a[i].into())))
        .collect();
    let assignment = Assignment::for_form(&model, &form, &named).unwrap();
    g.bench_function("interpreter", |b| {
        b.iter(|| black_box(&assignment).eval(&form))
    });
    g.finish();

    let mut g = c.benchmark_group("eq7_general_single");
    g.bench_function("optimised", |b| {
        b.iter(|| {
            let a = black_box(&a);
            k::eq7_general(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7])
        })
    });
    g.bench_function("naive", |b| {
        b.iter(|| {
            let a = black_box(&a);
            k::eq7_general_naive(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7])
        })
    });
    g.finish();
}

fn kernels(c: &mut Criterion) {
    let rows = versus_hand(c);
    versus_naive(c);
    for (title, times) in [
        (
            format!("the batch of {BATCH} random states"),
            rows.iter().map(|r| (r.name, &r.streamed)).collect::<Vec<_>>(),
        ),
        (
            format!(
                "the batch's first states that fit in {} KiB, passed over until about {BATCH} evaluations",
                HOT_BYTES / 1024
            ),
            rows.iter().map(|r| (r.name, &r.hot)).collect(),
        ),
        (
            "the same states, the single-state kernels called one state at a time \
             (each state through black_box)"
                .to_string(),
            rows.iter().map(|r| (r.name, &r.one)).collect(),
        ),
    ] {
        table(&title, &times);
    }
}

/// One summary table: median ns per state over `ROUNDS` passes, f64.
fn table(title: &str, rows: &[(&str, &Times)]) {
    println!("\nmedian ns per state over {ROUNDS} timed samples of {title}, f64");
    println!("batch: {{kernel}}_batch::<WideF64x4> on &[State<f64>];");
    println!("lanes, lanes8: the kernel on states already in WideF64x4 and WideF64x8 lanes;");
    println!("the ratios after them: per-state throughput against the single-state kernel");
    println!(
        "{:<14} {:>7} {:>7} {:>10} {:>10} {:>15} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "kernel",
        "states",
        "KiB",
        "generated",
        "hand",
        "generated/hand",
        "batch",
        "ratio",
        "lanes",
        "ratio",
        "lanes8",
        "ratio"
    );
    for (name, t) in rows {
        println!(
            "{:<14} {:>7} {:>7.0} {:>10.2} {:>10.2} {:>15.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2}",
            name,
            t.states,
            t.kib,
            t.generated,
            t.hand,
            t.generated / t.hand,
            t.batch,
            t.generated / t.batch,
            t.lanes,
            t.generated / t.lanes,
            t.lanes8,
            t.generated / t.lanes8
        );
    }
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(1))
        .sample_size(30)
}

criterion_group! {
    name = benches;
    config = config();
    targets = kernels
}
criterion_main!(benches);
