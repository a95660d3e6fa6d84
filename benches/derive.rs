//! Derivation cost: the paper's equations in every mode (the kinematics, then the dynamics), and
//! eq21 generalised to N links.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use dtilde::symbolic::{chain_model, Model};
use std::hint::black_box;

fn paper(c: &mut Criterion) {
    let model = Model::paper();
    c.bench_function("paper/parse_model", |b| {
        b.iter(|| Model::parse(black_box(dtilde::symbolic::PAPER_MODEL)).unwrap())
    });
    c.bench_function("paper/derive_all_equations_all_modes", |b| {
        b.iter(|| {
            for eq in ["eq7", "eq21", "eq31"] {
                for mode in ["general", "fixed", "limited"] {
                    black_box(model.derive(eq, mode).unwrap());
                }
            }
        })
    });
    // The dynamics (SPEC section 8): the mass sums reduced to masses, centres and tensors, each
    // mode a derivation of its own (as `Model::derive` does it, the full form expanded each time).
    let mut group = c.benchmark_group("paper_dynamics");
    group
        .sample_size(20)
        .measurement_time(std::time::Duration::from_secs(3));
    group.bench_function("derive_all_equations_all_modes", |b| {
        b.iter(|| {
            for eq in ["eq16", "eq24", "eq32"] {
                for mode in ["general", "fixed", "limited"] {
                    black_box(model.derive(eq, mode).unwrap());
                }
            }
        })
    });
    // As the kernels are generated: every mode of an equation from one expansion.
    group.bench_function("derive_all_equations_all_modes_one_expansion_each", |b| {
        b.iter(|| {
            for eq in ["eq16", "eq24", "eq32"] {
                black_box(
                    model
                        .derive_modes(eq, &["general", "fixed", "limited"])
                        .unwrap(),
                );
            }
        })
    });
    for eq in ["eq16", "eq24", "eq32"] {
        group.bench_function(format!("derive_{eq}_general"), |b| {
            b.iter(|| black_box(model.derive(eq, "general").unwrap()))
        });
    }
    group.finish();
}

fn chain(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain_eq21_general");
    group.sample_size(10);
    for n in [1usize, 2, 4, 8, 16, 32, 64] {
        let model = Model::parse(&chain_model(n)).unwrap();
        let terms = model.derive("eq21", "general").unwrap().form().len();
        eprintln!("chain n = {n}: {terms} terms in the general form");
        group.bench_with_input(BenchmarkId::from_parameter(n), &model, |b, m| {
            b.iter(|| black_box(m.derive("eq21", "general").unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, paper, chain);
criterion_main!(benches);
