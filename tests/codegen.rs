//! The emitted kernels: their source and operation counts (snapshots), and the counts against the
//! hand-derived compact forms of `codegen/models/hand.dtl`, each proved equal to its derived form.

use dtilde::cli::emit;
use dtilde::symbolic::{equiv, Model, PAPER_MODEL};
use dtilde_codegen::kernel::written_count;
use dtilde_codegen::{Kernel, Options, STAGES};

const HAND: &str = include_str!("../codegen/models/hand.dtl");

fn paper_with_hand_forms() -> Model {
    Model::parse(&format!("{PAPER_MODEL}\n{HAND}")).unwrap()
}

fn kernels() -> Vec<(&'static str, &'static str)> {
    let mut out = Vec::new();
    for eq in ["eq7", "eq21", "eq31"] {
        for mode in ["general", "fixed", "limited"] {
            out.push((eq, mode));
        }
    }
    out
}

#[test]
fn every_kernel_costs_no_more_than_its_hand_derived_form() {
    let model = paper_with_hand_forms();
    for (eq, mode) in kernels() {
        let k = Kernel::new(&model, eq, mode).unwrap();
        let hand = model.equation(&format!("hand_{eq}_{mode}")).unwrap();
        let expanded = model.expand(hand.expr).unwrap();
        assert!(
            equiv::equivalent(&expanded, &k.kept),
            "hand_{eq}_{mode} is not the derived form"
        );
        let h = written_count(&model, hand.expr).unwrap();
        let o = k.count(Options::OPTIMISED);
        assert!(
            o.mul <= h.mul && o.add <= h.add && o.neg <= h.neg,
            "{eq} {mode}: optimised {o:?}, hand-derived {h:?}"
        );
    }
}

#[test]
fn operation_counts() {
    let model = paper_with_hand_forms();
    let mut table = String::from("kernel | naive | optimised | hand-derived (mul/add/neg)\n");
    let mut stages = String::new();
    for (eq, mode) in kernels() {
        let k = Kernel::new(&model, eq, mode).unwrap();
        let hand = model.equation(&format!("hand_{eq}_{mode}")).unwrap();
        let f = |c: dtilde_codegen::OpCount| format!("{}/{}/{}", c.mul, c.add, c.neg);
        table.push_str(&format!(
            "{eq}_{mode} | {} | {} | {}\n",
            f(k.count(Options::NAIVE)),
            f(k.count(Options::OPTIMISED)),
            f(written_count(&model, hand.expr).unwrap())
        ));
        stages.push_str(&format!("{eq}_{mode}:"));
        for (_, o) in STAGES {
            stages.push_str(&format!(" {}", f(k.count(o))));
        }
        stages.push('\n');
    }
    insta::assert_snapshot!("op_counts", format!("{table}\nper pass:\n{stages}"));
}

#[test]
fn emitted_source() {
    let model = Model::paper();
    for (eq, mode) in kernels() {
        let source = emit(&model, eq, mode, false, false).unwrap();
        insta::assert_snapshot!(format!("emit_{eq}_{mode}"), source);
    }
    let naive = emit(&model, "eq7", "general", true, false).unwrap();
    insta::assert_snapshot!("emit_eq7_general_naive", naive);
}

#[test]
fn emitted_counts_match_the_compiled_table() {
    let model = Model::paper();
    for k in dtilde_generated::KERNELS {
        let counts = emit(&model, k.equation, k.mode, false, true).unwrap();
        let expected = format!(
            "{{\"add\":{},\"mul\":{},\"neg\":{}}}\n",
            k.ops.add, k.ops.mul, k.ops.neg
        );
        assert_eq!(counts, expected);
        let naive = emit(&model, k.equation, k.mode, true, true).unwrap();
        assert!(naive.contains(&format!("\"mul\":{}", k.naive_ops.mul)));
    }
}
