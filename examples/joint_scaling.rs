//! How the jointed-model derivation scales with the chain: serial chains of N revolute joints on
//! a planar base, the time to derive the kernels' forms (`kernel_forms`), the terms of `tau` and the op
//! count of its optimised kernel, per joint.
//!
//! ```text
//! cargo run --release --example joint_scaling                  # N = 2, 4, 8, 16, 32
//! cargo run --release --example joint_scaling -- 3 5 --limit 30  # chosen N, 30 s budget
//! ```
//! The chain: a 10 kg root link, then N links of 0.2 m whose joint axes alternate z, y, x, each
//! link with its centre off the axis and a non-diagonal inertia. Each derivation runs on its own
//! thread; the first that takes longer than the budget (default 60 s) or stops at one of the
//! engine's named limits (`Error::Derive`: term, order or work limit) ends the run, reported.
//! Times are wall-clock (`std::time::Instant`).

use dtilde_codegen::joints::JointKernel;
use dtilde_codegen::Options;
use dtilde_symbolic::urdf::{model_text, Base};
use dtilde_symbolic::{Error, Model};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The URDF of a serial chain of `n` revolute joints.
fn chain_urdf(n: usize) -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n");
    s.push_str(
        "  <link name=\"base_link\"><inertial><origin xyz=\"0 0 0.05\" rpy=\"0 0 0\"/>\
         <mass value=\"10\"/><inertia ixx=\"0.3\" ixy=\"0.01\" ixz=\"-0.02\" iyy=\"0.4\" \
         iyz=\"0.015\" izz=\"0.5\"/></inertial></link>\n",
    );
    let axes = ["0 0 1", "0 1 0", "1 0 0"];
    for i in 1..=n {
        let parent = if i == 1 {
            "base_link".to_owned()
        } else {
            format!("link{}", i - 1)
        };
        let mass = 2.0 / (1.0 + 0.1 * i as f64);
        let k = 0.001 * (1.0 + 0.05 * i as f64);
        s.push_str(&format!(
            "  <link name=\"link{i}\"><inertial><origin xyz=\"0.01 -0.005 0.1\" rpy=\"0 0 0\"/>\
             <mass value=\"{mass}\"/><inertia ixx=\"{ixx}\" ixy=\"{ixy}\" ixz=\"{ixz}\" \
             iyy=\"{iyy}\" iyz=\"{iyz}\" izz=\"{izz}\"/></inertial></link>\n",
            ixx = 10.0 * k,
            ixy = 0.4 * k,
            ixz = -0.3 * k,
            iyy = 11.0 * k,
            iyz = 0.2 * k,
            izz = 4.0 * k,
        ));
        let origin = if i == 1 { "0 0 0.1" } else { "0 0 0.2" };
        s.push_str(&format!(
            "  <joint name=\"j{i}\" type=\"revolute\"><parent link=\"{parent}\"/>\
             <child link=\"link{i}\"/><origin xyz=\"{origin}\" rpy=\"0 0 0\"/>\
             <axis xyz=\"{axis}\"/><limit lower=\"-3\" upper=\"3\" effort=\"10\" \
             velocity=\"2\"/></joint>\n",
            axis = axes[(i - 1) % 3],
        ));
    }
    s.push_str("</robot>\n");
    s
}

/// What one chain gave.
enum Outcome {
    Done {
        derive: Duration,
        terms: usize,
        count: dtilde_codegen::OpCount,
        count_time: Duration,
    },
    Failed(Duration, Error),
}

fn run(n: usize) -> Outcome {
    let urdf = chain_urdf(n);
    let start = Instant::now();
    let text = model_text(&urdf, Base::Planar).expect("the chain imports");
    let model = Model::parse(&text).expect("the imported chain parses");
    // The forms the kernels are made of (what the macro emits), derived from one expansion.
    let forms = match dtilde_codegen::joints::kernel_forms(&model, "general") {
        Ok(f) => f,
        Err(e) => return Outcome::Failed(start.elapsed(), Error::Unsupported(e.0)),
    };
    let derive = start.elapsed();
    let start = Instant::now();
    let kernels = JointKernel::of_forms(&model, forms, false);
    let tau = &kernels[0];
    let terms = tau.parts.iter().map(|(_, f)| f.len()).sum();
    let count = tau.count(Options::OPTIMISED);
    Outcome::Done {
        derive,
        terms,
        count,
        count_time: start.elapsed(),
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut ns = Vec::new();
    let mut limit = Duration::from_secs(60);
    while let Some(a) = args.next() {
        if a == "--limit" {
            let s: f64 = args
                .next()
                .and_then(|s| s.parse().ok())
                .expect("--limit SECONDS");
            limit = Duration::from_secs_f64(s);
        } else {
            ns.push(a.parse::<usize>().expect("a chain length"));
        }
    }
    if ns.is_empty() {
        ns = vec![2, 4, 8, 16, 32];
    }
    println!(
        "{:>3} {:>11} {:>9} {:>8} {:>8} {:>5} {:>11} {:>11} {:>10}",
        "N", "derive", "terms", "mul", "add", "trig", "mul/joint", "add/joint", "count"
    );
    for n in ns {
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(run(n));
        });
        match rx.recv_timeout(limit) {
            Ok(Outcome::Done {
                derive,
                terms,
                count,
                count_time,
            }) => {
                println!(
                    "{n:>3} {:>9.3} s {terms:>9} {:>8} {:>8} {:>5} {:>11.1} {:>11.1} {:>8.3} s",
                    derive.as_secs_f64(),
                    count.mul,
                    count.add,
                    count.trig,
                    count.mul as f64 / n as f64,
                    count.add as f64 / n as f64,
                    count_time.as_secs_f64(),
                );
            }
            Ok(Outcome::Failed(t, e)) => {
                let which = match &e {
                    Error::Derive(d) => format!("a named limit (Error::Derive): {d}"),
                    other => format!("an error: {other}"),
                };
                println!("{n:>3} stopped after {:.3} s at {which}", t.as_secs_f64());
                return;
            }
            Err(_) => {
                println!(
                    "{n:>3} stopped: the derivation (or its op count) took more than {:.0} s",
                    limit.as_secs_f64()
                );
                // The derivation's thread is still running: end the process, not just the loop.
                std::process::exit(0);
            }
        }
    }
}
