//! eq21 for N links: canonical terms, derivation time, peak heap and the kernel's op counts.
//!
//! ```text
//! cargo run --release --example chain_counts               # N = 1, 2, 4, 8, 16, 32, 64
//! cargo run --release --example chain_counts -- 8 16       # chosen N
//! cargo run --release --example chain_counts -- --json 8   # one JSON object a line
//! ```
//! Times are the fastest of several runs, in CPU time of the running thread: on a machine shared
//! with other builds, wall-clock time measures the others' load more than this work. `derive` is `Model::derive` of the general form; `kernel` is the whole pipeline
//! to the optimised kernel program (derivation, factoring, both CSEs, folding), which is what
//! `benches/peer/compare.sh` sets against sympy's derivation and `cse`. The peak heap is the
//! most bytes live at once during one derivation, counted by this binary's allocator.

use dtilde::symbolic::{chain_model, Model};
use dtilde_codegen::{Kernel, OpCount, Options};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
#[path = "support/timing.rs"]
mod timing;
use std::time::Duration;
use timing::fastest;

/// The system allocator, counting the bytes live and the most live since the last reset.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded to the system allocator unchanged; only counters are added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        PEAK.fetch_max(live, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn ops(c: OpCount) -> String {
    format!("{}/{}/{}", c.mul, c.add, c.neg)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    let mut ns: Vec<usize> = args
        .iter()
        .filter(|a| *a != "--json")
        .map(|a| {
            a.parse()
                .expect("each argument is a number of links or --json")
        })
        .collect();
    if ns.is_empty() {
        ns = vec![1, 2, 4, 8, 16, 32, 64];
    }
    if !json {
        println!("| N | terms | derive | peak heap | kernel | general mul/add/neg (total) | limited mul/add/neg |");
        println!("|---|---|---|---|---|---|---|");
    }
    for n in ns {
        let model = Model::parse(&chain_model(n)).expect("the chain model parses");
        let derive = || model.derive("eq21", "general").expect("eq21 derives");
        let base = LIVE.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        let terms = derive().full.len();
        let peak = PEAK.load(Ordering::Relaxed) - base;
        let derive_time = fastest(derive);
        let kernel = |mode| {
            Kernel::new(&model, "eq21", mode)
                .expect("eq21 makes a kernel")
                .count(Options::OPTIMISED)
        };
        let kernel_time = fastest(|| kernel("general"));
        let (general, limited) = (kernel("general"), kernel("limited"));
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        if json {
            println!(
                "{{\"n\":{n},\"terms\":{terms},\"derive_ms\":{},\"kernel_ms\":{},\"peak_heap_bytes\":{peak},\
                 \"mul\":{},\"add\":{},\"neg\":{},\"total\":{}}}",
                ms(derive_time),
                ms(kernel_time),
                general.mul,
                general.add,
                general.neg,
                general.total()
            );
        } else {
            println!(
                "| {n} | {terms} | {:.3} ms | {:.1} MB | {:.3} ms | {} ({}) | {} |",
                ms(derive_time),
                peak as f64 / 1e6,
                ms(kernel_time),
                ops(general),
                general.total(),
                ops(limited)
            );
        }
    }
}
