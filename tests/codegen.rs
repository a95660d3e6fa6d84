//! The emitted kernels: the source and operation counts of every kernel of the paper, kinematic
//! (eq7, eq21, eq31) and dynamic (eq16, eq24, eq32), in every mode (snapshots), and the counts of
//! the kinematic ones against the hand-derived compact forms of `codegen/models/hand.dtl`, each
//! proved equal to its derived form (the dynamics kernels have none: their row shows `-`). A mode
//! without a doc comment is described in the kernels' rustdoc by its rules.

use dtilde::cli::emit;
use dtilde::symbolic::{equiv, Model, PAPER_MODEL};
use dtilde_codegen::kernel::written_count;
use dtilde_codegen::{Kernel, Options, STAGES};

const HAND: &str = include_str!("../codegen/models/hand.dtl");

fn paper_with_hand_forms() -> Model {
    Model::parse(&format!("{PAPER_MODEL}\n{HAND}")).unwrap()
}

const MODES: [&str; 3] = ["general", "fixed", "limited"];

/// The kinematic kernels, each with a hand-derived form in `hand.dtl`.
fn kernels() -> Vec<(&'static str, &'static str)> {
    ["eq7", "eq21", "eq31"]
        .into_iter()
        .flat_map(|eq| MODES.map(|mode| (eq, mode)))
        .collect()
}

/// The dynamics kernels (section 8), which have no hand-derived form.
fn dynamics_kernels() -> Vec<(&'static str, &'static str)> {
    ["eq16", "eq24", "eq32", "inertia_O", "d0_inertia_O"]
        .into_iter()
        .flat_map(|eq| MODES.map(|mode| (eq, mode)))
        .collect()
}

#[test]
fn every_kernel_costs_no_more_than_its_hand_derived_form() {
    let model = paper_with_hand_forms();
    for (eq, mode) in kernels() {
        let k = Kernel::new(&model, eq, mode).unwrap();
        let hand = model.equation(&format!("hand_{eq}_{mode}")).unwrap();
        let expanded = model.expand(hand.expr).unwrap();
        assert!(
            equiv::equivalent(&expanded, &k.kept, &model.limits.fresh()).unwrap(),
            "hand_{eq}_{mode} is not the derived form"
        );
        let h = written_count(&model, hand.expr).unwrap();
        let o = k.emitted_count();
        assert!(
            o.mul <= h.mul && o.add <= h.add && o.neg <= h.neg,
            "{eq} {mode}: optimised {o:?}, hand-derived {h:?}"
        );
    }
}

#[test]
fn operation_counts() {
    let model = paper_with_hand_forms();
    let f = |c: dtilde_codegen::OpCount| format!("{}/{}/{}", c.mul, c.add, c.neg);
    let mut table = String::from("kernel | naive | optimised | hand-derived (mul/add/neg)\n");
    let mut stages = String::new();
    let hand_derived = kernels().into_iter().map(|k| (k, true));
    let dynamics = dynamics_kernels().into_iter().map(|k| (k, false));
    for ((eq, mode), has_hand_form) in hand_derived.chain(dynamics) {
        let k = Kernel::new(&model, eq, mode).unwrap();
        let hand = if has_hand_form {
            let hand = model.equation(&format!("hand_{eq}_{mode}")).unwrap();
            f(written_count(&model, hand.expr).unwrap())
        } else {
            "-".to_owned()
        };
        table.push_str(&format!(
            "{eq}_{mode} | {} | {} | {hand}\n",
            f(k.count(Options::NAIVE)),
            f(k.emitted_count()),
        ));
        stages.push_str(&format!("{eq}_{mode}:"));
        for (_, o) in STAGES {
            stages.push_str(&format!(" {}", f(k.count(o))));
        }
        if k.is_structured() {
            stages.push_str(&format!(" structured {}", f(k.emitted_count())));
        }
        stages.push('\n');
    }
    insta::assert_snapshot!("op_counts", format!("{table}\nper pass:\n{stages}"));
}

#[test]
fn emitted_source() {
    let model = Model::paper();
    for (eq, mode) in kernels().into_iter().chain(dynamics_kernels()) {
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

/// The jointed kernels' operation counts for arm7 on a planar base, from the URDF through the
/// pipeline the macro runs (the joint letters bound once each): a change of the lowering or of
/// its rewritings shows here, as the paper's kernels' counts show in `op_counts`.
#[test]
fn jointed_operation_counts() {
    let urdf = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/urdf/arm7.urdf"
    ))
    .expect("the arm7 fixture");
    let text = dtilde::symbolic::urdf::model_text(&urdf, dtilde::symbolic::urdf::Base::Planar)
        .expect("arm7 imports");
    let model = Model::parse(&text).expect("the imported model parses");
    let forms = dtilde_codegen::joints::kernel_forms(&model, "general").expect("arm7 derives");
    let mut table = String::from("kernel | mul/add/neg/sin+cos\n");
    for k in dtilde_codegen::joints::JointKernel::of_forms(&model, forms, true) {
        let c = k.count(Options::OPTIMISED);
        table.push_str(&format!(
            "{} | {}/{}/{}/{}\n",
            k.name, c.mul, c.add, c.neg, c.trig
        ));
    }
    insta::assert_snapshot!("arm7_op_counts", table);
}

/// A mode without a doc comment is described in its kernels' rustdoc by its rules, not as the
/// mode without assumptions.
#[test]
fn an_undocumented_mode_is_described_by_its_rules() {
    let model = Model::parse(
        "frame A;\nframe B in A turns w;\nvector p moves in B;\nvector q moves in B;\n\
         mode still { zero w; fixed q; small p degree 2; }\nmode none { }\n\
         derive e = dd[A](p + q);",
    )
    .unwrap();
    let doc = |mode| Kernel::new(&model, "e", mode).unwrap().doc();
    assert!(
        doc("still").contains("Mode `still`: `zero w, dB_q; small p degree 2`"),
        "{}",
        doc("still")
    );
    assert!(doc("none").contains("Mode `none`: no assumption"));
    assert!(doc("general").contains("Mode `general`: no assumption"));
}
