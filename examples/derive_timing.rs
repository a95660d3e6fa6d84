//! The cost of deriving the paper's equations, for the figures of "Deriving" in `docs/performance-history.md`.
//!
//! ```text
//! cargo run --release --example derive_timing            # fastest CPU time of each job
//! valgrind --tool=callgrind target/release/examples/derive_timing --once dynamics
//! ```
//! Each job is timed as the fastest of repeated runs in CPU time of the running thread. With
//! `--once JOB` the job runs once and nothing is printed, for an instruction count under
//! callgrind, which does not depend on what else the machine is doing. The jobs:
//!
//! - `dynamics`: eq16, eq24 and eq32, every mode of each from one expansion (`derive_modes`, as
//!   the kernels are generated);
//! - `dynamics-each`: the same nine, each mode a derivation of its own (`derive`, as the CLI's
//!   `show` does it);
//! - `kinematics`: eq7, eq21 and eq31, each mode a derivation of its own;
//! - `chain32`, `chain64`: eq21 generalised to 32 or 64 links, general mode;
//! - `chain4-kernel`, `chain64-kernel`: its kernel for 4 or 64 links as `chain_counts` makes it
//!   (`Kernel::new`, the derivation included, and its count);
//! - `kernels`: the nine dynamics kernels as the macro builds them (`Kernel::new`: the
//!   derivation, the canonical program and the structured lowerings, the smallest chosen).

#[path = "support/timing.rs"]
mod timing;

use dtilde::symbolic::{chain_model, Model};

const MODES: [&str; 3] = ["general", "fixed", "limited"];

/// A named job to time.
type Job<'a> = (&'static str, Box<dyn Fn() + 'a>);

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let paper = Model::paper();
    let chain = Model::parse(&chain_model(32)).expect("the chain model parses");
    let chain4 = Model::parse(&chain_model(4)).expect("the chain model parses");
    let chain64 = Model::parse(&chain_model(64)).expect("the chain model parses");
    let chain_kernel = |model: &Model| {
        let k = dtilde_codegen::Kernel::new(model, "eq21", "general").expect("a kernel");
        std::hint::black_box(k.count(dtilde_codegen::Options::OPTIMISED));
    };
    let jobs: [Job; 8] = [
        (
            "dynamics",
            Box::new(|| {
                for eq in ["eq16", "eq24", "eq32"] {
                    std::hint::black_box(paper.derive_modes(eq, &MODES).expect("derives"));
                }
            }),
        ),
        (
            "dynamics-each",
            Box::new(|| each(&paper, ["eq16", "eq24", "eq32"])),
        ),
        (
            "kinematics",
            Box::new(|| each(&paper, ["eq7", "eq21", "eq31"])),
        ),
        (
            "chain32",
            Box::new(|| {
                std::hint::black_box(chain.derive("eq21", "general").expect("derives"));
            }),
        ),
        (
            "chain64",
            Box::new(|| {
                std::hint::black_box(chain64.derive("eq21", "general").expect("derives"));
            }),
        ),
        ("chain4-kernel", Box::new(|| chain_kernel(&chain4))),
        ("chain64-kernel", Box::new(|| chain_kernel(&chain64))),
        (
            "kernels",
            Box::new(|| {
                for eq in ["eq16", "eq24", "eq32"] {
                    for mode in MODES {
                        let k = dtilde_codegen::Kernel::new(&paper, eq, mode).expect("a kernel");
                        std::hint::black_box(k.emitted_count());
                    }
                }
            }),
        ),
    ];
    if let [flag, job] = &args[..] {
        if flag == "--once" {
            match jobs.iter().find(|(name, _)| name == job) {
                Some((_, run)) => run(),
                None => {
                    eprintln!(
                        "unknown job `{job}`: {}",
                        jobs.map(|(name, _)| name).join(", ")
                    );
                    std::process::exit(2);
                }
            }
            return;
        }
    }
    for (name, run) in &jobs {
        let best = timing::fastest(run);
        println!("{name:14} {:9.3} ms", best.as_secs_f64() * 1e3);
    }
}

/// Every mode of each equation, each a derivation of its own.
fn each(model: &Model, equations: [&str; 3]) {
    for eq in equations {
        for mode in MODES {
            std::hint::black_box(model.derive(eq, mode).expect("derives"));
        }
    }
}
