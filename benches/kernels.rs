//! Kernel speed, f64, on one batch of random states in one run: every generated kernel beside the
//! compact form a person writes with nalgebra (`support/hand.rs`), checked to agree before it is
//! timed; eq21 and eq7 beside their naive term-by-term forms and the interpreter.
//!
//! Criterion measures each; the summary table at the end is computed here from the medians of
//! `ROUNDS` alternating passes of the batch per kernel (generated, hand, generated, ...), so that
//! a change in the load of the machine affects both sides alike.

#[path = "support/hand.rs"]
mod hand;

use criterion::{criterion_group, criterion_main, Criterion};
use dtilde::symbolic::{Assignment, Model, Value};
use dtilde_generated as k;
use nalgebra::Vector3;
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

/// One kernel of `dtilde-generated` and its hand-written form, on the same inputs. Both are
/// static calls (closures and function items, not pointers), so that each kernel is inlined into
/// its pass over the batch as it would be in a user's loop.
struct Case<G, H> {
    name: &'static str,
    generated: G,
    hand: H,
}

/// Calls a positional kernel with the elements of an array.
macro_rules! positional {
    ($f:path; $($i:literal)*) => {
        |a: &[V; _]| $f($(a[$i]),*)
    };
}

fn states<const N: usize>(rng: &mut StdRng) -> Vec<[V; N]> {
    (0..BATCH)
        .map(|_| std::array::from_fn(|_| V::from_fn(|_, _| rng.random_range(-1.0..1.0))))
        .collect()
}

/// One pass of `f` over the batch, written to `out` so that nothing is optimised away.
#[inline(never)]
fn pass<const N: usize>(f: impl Fn(&[V; N]) -> V, states: &[[V; N]], out: &mut [V]) {
    for (s, o) in states.iter().zip(out.iter_mut()) {
        *o = f(s);
    }
}

/// The largest relative difference |g - h| / |h| between the two sides over the batch.
fn disagreement<const N: usize, G, H>(c: &Case<G, H>, states: &[[V; N]]) -> f64
where
    G: Fn(&[V; N]) -> V,
    H: Fn(&[V; N]) -> V,
{
    states
        .iter()
        .map(|s| {
            let (g, h) = ((c.generated)(s), (c.hand)(s));
            (g - h).norm() / h.norm().max(f64::MIN_POSITIVE)
        })
        .fold(0.0, f64::max)
}

fn median_ns(mut samples: Vec<Duration>) -> f64 {
    samples.sort();
    samples[samples.len() / 2].as_secs_f64() * 1e9 / BATCH as f64
}

/// A row of the summary table: median ns per call of each side.
struct Row {
    name: &'static str,
    generated: f64,
    hand: f64,
}

fn compare<const N: usize, G, H>(c: &mut Criterion, case: Case<G, H>, rng: &mut StdRng) -> Row
where
    G: Fn(&[V; N]) -> V + Copy,
    H: Fn(&[V; N]) -> V + Copy,
{
    let states = states::<N>(rng);
    let worst = disagreement(&case, &states);
    assert!(
        worst <= 1e-12,
        "{}: generated and hand-written differ by {worst:e} (relative)",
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
    g.finish();
    let (mut gen, mut hand) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        let t = Instant::now();
        pass(case.generated, black_box(&states), &mut out);
        gen.push(t.elapsed());
        let t = Instant::now();
        pass(case.hand, black_box(&states), &mut out);
        hand.push(t.elapsed());
    }
    black_box(&out);
    Row {
        name: case.name,
        generated: median_ns(gen),
        hand: median_ns(hand),
    }
}

fn versus_hand(c: &mut Criterion) -> Vec<Row> {
    let mut rng = StdRng::seed_from_u64(8);
    let r = &mut rng;
    vec![
        compare(
            c,
            Case {
                name: "eq7_general",
                generated: positional!(k::eq7_general; 0 1 2 3 4 5 6 7),
                hand: hand::eq7_general,
            },
            r,
        ),
        compare(
            c,
            Case {
                name: "eq7_fixed",
                generated: positional!(k::eq7_fixed; 0 1 2 3),
                hand: hand::eq7_fixed,
            },
            r,
        ),
        compare(
            c,
            Case {
                name: "eq7_limited",
                generated: positional!(k::eq7_limited; 0 1 2 3 4 5 6 7),
                hand: hand::eq7_limited,
            },
            r,
        ),
        compare(
            c,
            Case {
                name: "eq21_general",
                generated: positional!(k::eq21_general; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
                hand: hand::eq21_general,
            },
            r,
        ),
        compare(
            c,
            Case {
                name: "eq21_fixed",
                generated: positional!(k::eq21_fixed; 0 1 2 3 4 5 6),
                hand: hand::eq21_fixed,
            },
            r,
        ),
        compare(
            c,
            Case {
                name: "eq21_limited",
                generated: positional!(k::eq21_limited; 0 1 2 3 4 5 6 7 8 9 10 11 12),
                hand: hand::eq21_limited,
            },
            r,
        ),
        compare(
            c,
            Case {
                name: "eq31_general",
                generated: positional!(k::eq31_general; 0 1 2 3 4 5 6 7 8 9 10 11),
                hand: hand::eq31_general,
            },
            r,
        ),
        compare(
            c,
            Case {
                name: "eq31_fixed",
                generated: positional!(k::eq31_fixed; 0 1 2 3 4 5),
                hand: hand::eq31_fixed,
            },
            r,
        ),
        compare(
            c,
            Case {
                name: "eq31_limited",
                generated: positional!(k::eq31_limited; 0 1 2 3 4 5 6 7 8 9 10 11),
                hand: hand::eq31_limited,
            },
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
    println!("\nmedian ns per call over {ROUNDS} passes of {BATCH} random states, f64");
    println!(
        "{:<14} {:>10} {:>10} {:>15}",
        "kernel", "generated", "hand", "generated/hand"
    );
    for r in &rows {
        println!(
            "{:<14} {:>10.2} {:>10.2} {:>15.2}",
            r.name,
            r.generated,
            r.hand,
            r.generated / r.hand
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
