//! Kernel speed: the optimised kernels against their naive term-by-term forms and the
//! interpreter, on the same inputs in the same run.

use criterion::{criterion_group, criterion_main, Criterion};
use dtilde::symbolic::{Assignment, Model, Value};
use dtilde_generated as k;
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::hint::black_box;

fn v(i: usize) -> Vector3<f64> {
    let x = i as f64;
    Vector3::new(0.3 + 0.1 * x, -0.7 + 0.05 * x, 0.2 - 0.03 * x)
}

fn kernels(c: &mut Criterion) {
    let a: Vec<Vector3<f64>> = (0..17).map(v).collect();
    let mut g = c.benchmark_group("eq21_general");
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
        .map(|(i, n)| (n, Value::Vector(v(i).into())))
        .collect();
    let assignment = Assignment::for_form(&model, &form, &named).unwrap();
    g.bench_function("interpreter", |b| {
        b.iter(|| black_box(&assignment).eval(&form))
    });
    g.finish();

    let mut g = c.benchmark_group("eq7_general");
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

criterion_group!(benches, kernels);
criterion_main!(benches);
