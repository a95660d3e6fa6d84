//! The audit of the paper's printed forms and the term-by-term diff of two models.
//!
//! What it proves:
//! - The audit's text and JSON for the paper (snapshots) are what the engine computes now.
//! - Each verdict is computed, not stored: a printed form changed in a test-local copy of the
//!   printed forms changes its verdict and its lacking and excess terms (matches ↔ differs,
//!   ill-formed, a reading that differs), and a mode's form that is the general form says so.
//! - The whole equations with their sums over bodies: (24) and (25) match eq24, (26) differs only
//!   by terms the limited mode drops, (32) matches once m_M p_O1M × (d̃₀Ω × p_CO1 + Ω × (Ω × p_OO1))
//!   is added, and the Σⱼ of (24) read with link 4's chain for every link differs.
//! - `diff` reports a change of physics: a vector made to move adds exactly its new terms; a
//!   reordering of declarations (other letters, other canonical words) changes nothing; a vector
//!   moved to another frame trades its derivatives.
//! - Bad input (a missing file, an unknown equation or mode, a printed form of an unknown
//!   equation) ends with exit status 2 and one line on stderr.

use dtilde::cli::{run, Cli};
use dtilde::symbolic::audit::{audit_labelled, Finding, Note, Verdict};
use dtilde::symbolic::{Format, Model, Renderer, PAPER_MODEL, PAPER_PRINTED};
use std::path::PathBuf;
use std::process::Command;

fn cli(args: &[&str]) -> Result<String, String> {
    let cli = <Cli as clap::Parser>::try_parse_from(
        std::iter::once("dtilde").chain(args.iter().copied()),
    )
    .map_err(|e| e.to_string())?;
    run(&cli).map_err(|e| e.to_string())
}

/// A file in this test's scratch directory.
fn scratch(name: &str, text: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// `PAPER_PRINTED` with `old` (which must occur once) replaced by `new`.
fn printed_with(old: &str, new: &str) -> String {
    assert_eq!(PAPER_PRINTED.matches(old).count(), 1, "{old:?}");
    PAPER_PRINTED.replace(old, new)
}

/// The audit of the paper's model read with `printed`, and the finding for `label` of `equation`
/// (only the forms of that label are audited: the others' equations are not derived).
fn finding(printed: &str, label: &str, equation: &str) -> (Model, Finding) {
    let model =
        Model::parse_sources(&[PAPER_MODEL, printed]).unwrap_or_else(|(i, e)| panic!("{i}: {e}"));
    let f = audit_labelled(&model, |l| l == label)
        .unwrap()
        .into_iter()
        .find(|f| {
            let p = &model.printed[f.index];
            p.label == label && p.equation == equation
        })
        .unwrap_or_else(|| panic!("no {label} of {equation}"));
    (model, f)
}

fn terms(model: &Model, p: &dtilde::symbolic::VPoly) -> Vec<String> {
    Renderer::new(model, Format::Ascii).canonical_lines(p)
}

#[test]
fn the_audit_of_the_paper_as_text() {
    insta::assert_snapshot!("audit_text", cli(&["audit"]).unwrap());
}

#[test]
fn the_audit_of_the_paper_as_json() {
    let text = cli(&["audit", "--format", "json"]).unwrap();
    let rows: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), Model::paper_printed().printed.len());
    for row in rows {
        for key in [
            "equation", "printed", "derived", "verdict", "missing", "extra",
        ] {
            assert!(row.get(key).is_some(), "{key} missing in {row}");
        }
    }
    insta::assert_snapshot!("audit_json", text);
}

#[test]
fn a_form_that_matches_differs_once_a_term_is_dropped() {
    let (_, f) = finding(PAPER_PRINTED, "(7)", "eq7");
    assert_eq!(f.verdict, Verdict::Matches);
    let (model, f) = finding(
        &printed_with(
            "+ w1 ^ (Omega ^ p_O1M) + w1 ^ (w1 ^ p_O1M);",
            "+ w1 ^ (Omega ^ p_O1M) + 2 * (w1 ^ (w1 ^ p_O1M)) + w1 ^ p_CO1;",
        ),
        "(7)",
        "eq7",
    );
    assert_eq!(f.verdict, Verdict::Differs);
    let c = f.comparison.unwrap();
    assert!(terms(&model, &c.missing).is_empty());
    assert_eq!(terms(&model, &c.extra), ["w1 x p_CO1", "w1 x (w1 x p_O1M)"]);
}

#[test]
fn a_form_that_differs_matches_once_mended() {
    let (model, f) = finding(PAPER_PRINTED, "(22)", "eq22");
    assert_eq!(f.verdict, Verdict::Differs);
    assert_eq!(
        terms(&model, &f.comparison.unwrap().extra),
        ["Omega x d0_p_OO1"]
    );
    // The printed Ω × d̃₀p_Oi read as Ω × d̃₀p_O1i.
    let mended = printed_with(
        "+ Omega ^ d0_p_OO1 + Omega ^ d[0](p_Oi)",
        "+ Omega ^ d0_p_OO1 + Omega ^ d0_p_O1i",
    );
    let (_, f) = finding(&mended, "(22)", "eq22");
    assert_eq!(f.verdict, Verdict::Matches);
}

#[test]
fn ill_formed_forms_and_their_readings() {
    let (_, f) = finding(PAPER_PRINTED, "(12)", "eq3");
    assert_eq!(f.verdict, Verdict::IllFormed);
    assert!(f.comparison.unwrap().matches);
    // The reading with the term left as Ω × p_CM: the reading now differs.
    let changed = printed_with(
        "        + Omega ^ (Omega ^ p_CM)\n        + (Omega ^ w1) ^ p_O1M",
        "        + Omega ^ p_CM\n        + (Omega ^ w1) ^ p_O1M",
    );
    let (model, f) = finding(&changed, "(12)", "eq3");
    assert_eq!(f.verdict, Verdict::IllFormed);
    let c = f.comparison.unwrap();
    assert!(!c.matches);
    assert_eq!(terms(&model, &c.missing).len(), 2);
    assert_eq!(
        terms(&model, &c.extra),
        ["m_M Omega x p_CO1", "m_M Omega x p_O1M"]
    );
    // Without a reading there is nothing to compare; as a form it gets a verdict of its own.
    let (_, f) = finding(
        &printed_with(
            "reading m_M * (\n        d0_Omega ^ p_CO1",
            "; printed \"(12')\" of eq3 in general = m_M * (\n        d0_Omega ^ p_CO1",
        ),
        "(12)",
        "eq3",
    );
    assert_eq!(f.verdict, Verdict::IllFormed);
    assert!(f.comparison.is_none());
    let (_, f) = finding(
        &printed_with(
            "reading m_M * (\n        d0_Omega ^ p_CO1",
            "; printed \"(12')\" of eq3 in general = m_M * (\n        d0_Omega ^ p_CO1",
        ),
        "(12')",
        "eq3",
    );
    assert_eq!(f.verdict, Verdict::Matches);
}

#[test]
fn a_mode_form_that_keeps_what_the_mode_drops() {
    // (7) stated as the limited form: it keeps the four terms the limited mode neglects.
    let extra = "printed \"(7) as (9)\" of eq7 in limited = dd[A](p_CM);\n";
    let (model, f) = finding(&format!("{PAPER_PRINTED}{extra}"), "(7) as (9)", "eq7");
    assert_eq!(f.verdict, Verdict::Differs);
    let c = f.comparison.unwrap();
    assert_eq!(c.extra.len(), 4);
    assert!(c.missing.is_zero());
    let kept = c.notes.iter().find_map(|n| match n {
        Note::KeepsTruncated { terms, neglected } => Some((terms, *neglected)),
        _ => None,
    });
    let (kept, neglected) = kept.expect("a KeepsTruncated note");
    assert_eq!(
        (terms(&model, kept), neglected),
        (terms(&model, &c.extra), 4)
    );
    assert!(c.notes.iter().any(|n| matches!(n, Note::GeneralForm)));
    // Under the fixed mode it writes atoms the mode makes zero, and matches without them.
    let extra = "printed \"(7) as (8)\" of eq7 in fixed = dd[A](p_CM) + w1 ^ p_CO1;\n";
    let (model, f) = finding(&format!("{PAPER_PRINTED}{extra}"), "(7) as (8)", "eq7");
    assert_eq!(f.verdict, Verdict::Matches);
    let atoms = f
        .comparison
        .unwrap()
        .notes
        .into_iter()
        .find_map(|n| match n {
            Note::Vanish(atoms) => Some(atoms),
            _ => None,
        });
    let r = Renderer::new(&model, Format::Ascii);
    let atoms: Vec<String> = atoms.unwrap().iter().map(|&l| r.letter(l)).collect();
    assert_eq!(atoms, ["w1"]);
}

#[test]
fn the_brackets_of_one_sum_lacking_the_same_vector_are_noted() {
    let common = |printed: &str| {
        let (_, f) = finding(printed, "(24)", "eq22");
        f.comparison
            .unwrap()
            .notes
            .iter()
            .any(|n| matches!(n, Note::Common { .. }))
    };
    assert!(common(PAPER_PRINTED));
    // Mend the Σⱼ bracket alone and the two no longer lack the same vector.
    let mended = printed_with(
        "printed \"(24)\" of eq21 in general =\n    d[0](w4 ^ p_O4j)",
        "printed \"(24)\" of eq21 in general =\n    d0d0_p_OO1 + Omega ^ d0_p_OO1 + d[0](w4 ^ p_O4j)",
    );
    assert!(!common(&mended));
    assert_eq!(finding(&mended, "(24)", "eq21").1.verdict, Verdict::Matches);
}

#[test]
fn the_whole_equations_with_their_sums_over_bodies() {
    let model = Model::paper_printed();
    let whole = ["(24) whole", "(25) whole", "(26) whole", "(32) whole"];
    let findings = audit_labelled(&model, |l| whole.contains(&l)).unwrap();
    assert_eq!(findings.len(), 4);
    let of = |label: &str| {
        let f = findings
            .iter()
            .find(|f| model.printed[f.index].label == label)
            .unwrap_or_else(|| panic!("no {label}"));
        (f.verdict, f.comparison.as_ref().unwrap())
    };
    for label in ["(24) whole", "(25) whole"] {
        assert_eq!(of(label).0, Verdict::Matches, "{label}");
    }
    // (26) keeps terms the limited mode drops, and nothing else differs.
    let (verdict, c) = of("(26) whole");
    assert_eq!(verdict, Verdict::Differs);
    assert!(c.missing.is_zero());
    let dropped = c.notes.iter().find_map(|n| match n {
        Note::KeepsTruncated { terms, .. } => Some(terms),
        _ => None,
    });
    assert_eq!(dropped.expect("a KeepsTruncated note").len(), c.extra.len());
    assert_eq!(of("(32) whole").0, Verdict::Differs);

    // (32) lacks m_M p_O1M × (d̃₀Ω × p_CO1 + Ω × (Ω × p_OO1)) and nothing else.
    let end = "+ d[A](Omega) ^ (j - p_CO1) + Omega ^ d[A](j - p_CO1))) };";
    let mended = printed_with(
        end,
        &format!(
            "{} + m_arm * (p_O1M_arm ^ (d0_Omega ^ p_CO1 + {}));",
            end.trim_end_matches(';'),
            "Omega ^ (Omega ^ (p_OC_bodies + p_CO1))"
        ),
    );
    assert_eq!(
        finding(&mended, "(32) whole", "eq32").1.verdict,
        Verdict::Matches
    );

    // Σⱼ read literally, link 4's chain for the elements of every link: it differs, with terms
    // of frames an element of links 1-3 does not turn with, such as (I₁ d̃₂w₂).
    let literal = "printed \"(24) link 4's chain\" of eq24 in general =
        sum j in (L1, L2, L3, L4) { (j - p_CO) ^ (m_j * (
            d[0](w4 ^ (j - p_CO1 - p_O1O2 - p_O2O3 - p_O3O4))
            + Omega ^ (w4 ^ (j - p_CO1 - p_O1O2 - p_O2O3 - p_O3O4))
            + d[0](w3 ^ (j - p_CO1 - p_O1O2 - p_O2O3))
            + Omega ^ (w3 ^ (j - p_CO1 - p_O1O2 - p_O2O3))
            + d[0](w2 ^ (j - p_CO1 - p_O1O2)) + Omega ^ (w2 ^ (j - p_CO1 - p_O1O2))
            + d[0](w1 ^ (j - p_CO1)) + Omega ^ (w1 ^ (j - p_CO1))
            + d[0](Omega ^ (j - p_CO)) + Omega ^ (Omega ^ (j - p_CO)))) }
        + sum i in (C) { (i - p_CO) ^ (m_i * (
            dd[0](i - p_CO1) + Omega ^ d[0](i - p_CO1)
            + d[0](Omega ^ (i - p_CO)) + Omega ^ (Omega ^ (i - p_CO)))) };\n";
    let (model, f) = finding(
        &format!("{PAPER_PRINTED}{literal}"),
        "(24) link 4's chain",
        "eq24",
    );
    assert_eq!(f.verdict, Verdict::Differs);
    let extra =
        Renderer::new(&model, Format::Unicode).canonical_lines(&f.comparison.unwrap().extra);
    assert!(extra.iter().any(|t| t == "(I₁ d̃₂w₂)"), "{extra:?}");
}

#[test]
fn audit_reads_printed_forms_from_a_file() {
    let path = scratch(
        "printed_mutated.dtl",
        &printed_with(
            "printed \"(8)\" of eq7 in fixed = d0_Omega ^ p_CM",
            "printed \"(8)\" of eq7 in fixed = d0_Omega ^ p_CO1",
        ),
    );
    let text = cli(&["audit", "--printed", path.to_str().unwrap()]).unwrap();
    assert!(
        text.contains("(8) of eq7 in fixed: differs\n  lacks d̃₀Ω × p_O1M\n"),
        "{text}"
    );
}

const MOVED: (&str, &str) = ("vector p_CO1 fixed in 0;", "vector p_CO1 moves in 0;");

fn paper_with((old, new): (&str, &str)) -> String {
    assert_eq!(PAPER_MODEL.matches(old).count(), 1, "{old:?}");
    PAPER_MODEL.replace(old, new)
}

#[test]
fn diff_of_a_vector_made_to_move() {
    let new = scratch("moved.dtl", &paper_with(MOVED));
    let text = cli(&["diff", "symbolic/models/paper.dtl", new.to_str().unwrap()]).unwrap();
    let text = text.replace(new.to_str().unwrap(), "moved.dtl");
    insta::assert_snapshot!("diff_p_co1_moves", text);
    let one = cli(&[
        "diff",
        "symbolic/models/paper.dtl",
        new.to_str().unwrap(),
        "eq7",
        "--mode",
        "fixed",
    ])
    .unwrap();
    assert!(one.ends_with("eq7 [fixed]: 2 terms appear, 0 vanish, 0 change coefficient\n  + d̃₀²p_CO1\n  + 2 Ω × d̃₀p_CO1\n1 of 1 forms changed\n"), "{one}");
}

#[test]
fn diff_sees_physics_not_declaration_order() {
    // Declared the other way round, the letters and canonical words differ; the physics does not.
    let swapped = paper_with((
        "vector p_CO1 fixed in 0;\n/// From O_1 to the manipulator's centre of mass M, which moves with the links.\nvector p_O1M moves in 1;",
        "vector p_O1M moves in 1;\nvector p_CO1 fixed in 0;",
    ));
    let new = scratch("swapped.dtl", &swapped);
    let text = cli(&["diff", "symbolic/models/paper.dtl", new.to_str().unwrap()]).unwrap();
    assert!(text.ends_with("0 of 24 forms changed\n"), "{text}");
    // p_O1M moved to the platform frame: its derivatives are other atoms now.
    let new = scratch(
        "o1m_in_0.dtl",
        &paper_with(("vector p_O1M moves in 1;", "vector p_O1M moves in 0;")),
    );
    let text = cli(&[
        "diff",
        "symbolic/models/paper.dtl",
        new.to_str().unwrap(),
        "eq7",
        "--mode",
        "fixed",
    ])
    .unwrap();
    // Fixed in the mode, p_O1M has no derivatives wherever it lives.
    assert!(text.contains("eq7 [fixed]: unchanged, 4 terms\n"), "{text}");
    let text = cli(&[
        "diff",
        "symbolic/models/paper.dtl",
        new.to_str().unwrap(),
        "eq7",
        "--mode",
        "general",
    ])
    .unwrap();
    let expected = "eq7 [general]: 2 terms appear, 6 vanish, 0 change coefficient\n  \
        + d̃₀²p_O1M\n  + 2 Ω × d̃₀p_O1M\n  - d̃₁²p_O1M\n  - 2 Ω × d̃₁p_O1M\n  - 2 w₁ × d̃₁p_O1M\n  \
        - d̃₁w₁ × p_O1M\n  - 2 Ω × (w₁ × p_O1M)\n  - w₁ × (w₁ × p_O1M)\n";
    assert!(text.contains(expected), "{text}");
}

/// An equation that is a vector in one model and a tensor in the other is said to change kind,
/// one line for each mode, where its terms were listed, the tensor's with the probe u that
/// shows it (`+ −tr(I) W × u_probe`).
#[test]
fn diff_of_an_equation_that_changes_kind() {
    let header = "frame A;\nframe 0 in A turns W;\nframe 1 in 0 turns u;\nvector p moves in 1;\n";
    let old = scratch(
        "kind_vector.dtl",
        &format!("{header}mode z {{ zero u; }}\nderive e = d[A; 2](p);\n"),
    );
    let new = scratch(
        "kind_tensor.dtl",
        &format!("{header}tensor I fixed in 1;\nmode y {{ zero W; }}\nderive e = d[A](I);\n"),
    );
    let text = cli(&["diff", old.to_str().unwrap(), new.to_str().unwrap()]).unwrap();
    let body = text.split_once('\n').unwrap().1.split_once('\n').unwrap().1;
    assert_eq!(
        body,
        "e [general]: changes kind, a vector in the old model (8 terms), a tensor in the new \
         (6 terms)\n\
         e [z]: changes kind, a vector in the old model (4 terms), a tensor in the new (no mode \
         `z`)\n\
         e [y]: changes kind, a vector in the old model (no mode `y`), a tensor in the new \
         (3 terms)\n\
         3 of 3 forms changed\n"
    );
}

/// A term with a negative coefficient that appears or vanishes is written in parentheses after
/// its marker, `+ (−2 q)`, not `+ −2 q`, which reads as two signs.
#[test]
fn diff_of_a_term_with_a_negative_coefficient() {
    let header = "frame A;\nvector p, q moves in A;\n";
    let old = scratch("negative_old.dtl", &format!("{header}derive e = p;\n"));
    let new = scratch(
        "negative_new.dtl",
        &format!("{header}derive e = p - 2 * q + dd[A](q);\n"),
    );
    let text = cli(&["diff", old.to_str().unwrap(), new.to_str().unwrap()]).unwrap();
    assert!(
        text.ends_with(
            "e [general]: 2 terms appear, 0 vanish, 0 change coefficient\n  \
             + (−2 q)\n  + d²q/dt²\n1 of 1 forms changed\n"
        ),
        "{text}"
    );
    let back = cli(&["diff", new.to_str().unwrap(), old.to_str().unwrap()]).unwrap();
    assert!(back.contains("  - (−2 q)\n"), "{back}");
}

/// Runs the binary and returns its exit status and stderr.
fn status(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dtilde"))
        .args(args)
        .output()
        .unwrap();
    (out.status.code(), String::from_utf8(out.stderr).unwrap())
}

#[test]
fn bad_input_ends_with_status_2_and_one_line() {
    let paper = "symbolic/models/paper.dtl";
    let unknown_eq = scratch(
        "unknown_eq.dtl",
        "printed \"(7)\" of eq77 in general = p_CO1;\n",
    );
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["diff", "no/such/old.dtl", paper],
            "cannot read model no/such/old.dtl",
        ),
        (
            vec!["diff", paper, "no/such/new.dtl"],
            "cannot read model no/such/new.dtl",
        ),
        (
            vec!["diff", paper, paper, "eq9"],
            "unknown equation `eq9` (the models have: eq7, eq21, eq31, eq16, eq24, eq32, inertia_O, d0_inertia_O)",
        ),
        (
            vec!["diff", paper, paper, "--mode", "slow"],
            "unknown mode `slow`",
        ),
        (
            vec!["audit", "--printed", "no/such/printed.dtl"],
            "cannot read printed forms no/such/printed.dtl",
        ),
        (vec!["audit", "--format", "yaml"], "invalid value 'yaml'"),
    ];
    let unknown = format!("{}:1:18: unknown equation `eq77`", unknown_eq.display());
    let mut cases = cases;
    cases.push((
        vec!["audit", "--printed", unknown_eq.to_str().unwrap()],
        &unknown,
    ));
    for (args, fragment) in cases {
        let (code, err) = status(&args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(fragment), "{args:?}: {err}");
        // Usage errors are clap's, several lines long; the commands' own errors are one line.
        if !err.starts_with("error:") {
            assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        }
    }
}

#[test]
fn printed_forms_are_checked_where_they_are_written() {
    let base = "frame A;\nvector p moves in A;\nscalar k;\nderive e = dd[A](p);\n";
    let cases: &[(&str, &str, usize, usize)] = &[
        (
            "printed \"\" of e in general = p;",
            "the label of a printed form must not be empty",
            1,
            9,
        ),
        (
            "printed \"(1)\" of f in general = p;",
            "unknown equation `f` (the model has: e)",
            1,
            18,
        ),
        (
            "printed \"(1)\" of e in slow = p;",
            "unknown mode `slow` (the model has: general)",
            1,
            23,
        ),
        (
            "printed \"(1)\" of e in general = k;",
            "printed form \"(1)\" must be a vector, this is a scalar",
            1,
            33,
        ),
        (
            "printed \"(1)\" of e in general ill_formed \"\";",
            "printed form \"(1)\" is ill-formed, so say why",
            1,
            9,
        ),
        (
            "printed \"(1)\" of e in general ill_formed \"x\" reading dot(p, p);",
            "must be a vector",
            1,
            54,
        ),
        (
            "printed \"(1)\" of e in general = q;",
            "unknown name `q`",
            1,
            33,
        ),
        (
            "printed \"(1)\" of e in general = p;\nprinted \"(1)\" of e in general = p;",
            "duplicate printed form \"(1)\" of `e` in `general`",
            2,
            9,
        ),
    ];
    for &(printed, message, line, column) in cases {
        let (at, e) = Model::parse_sources(&[base, printed]).unwrap_err();
        assert_eq!(at, 1, "{printed:?}: {e}");
        assert!(e.message.contains(message), "{printed:?}: {e}");
        assert_eq!(e.line_column(), (line, column), "{printed:?}: {e}");
    }
    // An error in the first text is the first text's, even with printed forms after it.
    let (at, e) = Model::parse_sources(&[
        "frame A;\nvector p fixed in B;",
        "printed \"\" of e in g = p;",
    ])
    .unwrap_err();
    assert_eq!((at, e.line_column()), (0, (2, 19)));
    // A form may name an equation and a mode declared after it; one label may serve two equations.
    let later = "printed \"(1)\" of e in slow = p;\nprinted \"(1)\" of f in slow = p;\n\
                 mode slow { small p degree 2; }\nderive f = p;";
    let model = Model::parse_sources(&[base, later]).unwrap();
    assert_eq!(model.printed.len(), 2);
    // A scalar composite, which no display folds, is no panic.
    let model = Model::parse(
        "frame A;\nvector p moves in A;\nscalar m;\nlet k = 2 * m;\nderive e = k * p;",
    )
    .unwrap();
    assert_eq!(
        Renderer::new(&model, Format::Ascii).display(model.derive("e", "general").unwrap().form()),
        "2 m p"
    );
}

/// A chain of `n` cross products `w × (w × (… × p))`, derived, and printed with `+ q` so that
/// the printed and derived forms differ and are compared component by component.
fn cross_chain_printed(n: usize) -> String {
    let mut text = String::from(
        "frame A;\nframe B in A turns w;\nvector p moves in B;\nvector q moves in B;\n",
    );
    text.push_str("let c0 = p;\n");
    for i in 1..n {
        text.push_str(&format!("let c{i} = w ^ c{};\n", i - 1));
    }
    text.push_str(&format!(
        "derive e = c{last};\nprinted \"(1)\" of e in general = c{last} + q;\n",
        last = n - 1
    ));
    text
}

#[test]
fn a_comparison_that_would_blow_up_stops_at_its_limit() {
    use dtilde::symbolic::{DeriveError, Error};
    // The derivation of a 60-deep chain is cheap; comparing its components is not (each has
    // about n² monomials, about n⁴ pairs multiplied in all), and took 0.04 s at 40 links, 12 s
    // at 160, 37 s at 200, with no limit.
    let model = Model::parse(&cross_chain_printed(60))
        .unwrap()
        .with_work_limit(50_000);
    model
        .derive("e", "general")
        .expect("the derivation is within the limit");
    match audit_labelled(&model, |_| true) {
        Err(Error::Derive(DeriveError::ComparisonLimit { limit: 50_000 })) => {}
        other => panic!("expected the comparison limit, got {other:?}"),
    }
    // Within the default limit the same audit finds the excess q.
    let model = Model::parse(&cross_chain_printed(60)).unwrap();
    let findings = audit_labelled(&model, |_| true).unwrap();
    assert_eq!(findings[0].verdict, Verdict::Differs);
    let c = findings[0].comparison.as_ref().unwrap();
    assert_eq!(terms(&model, &c.extra), ["q"]);
    // And the command line names the limit and how to raise it.
    let path = scratch("cross_chain_60.dtl", &cross_chain_printed(60));
    let (code, stderr) = status(&[
        "--model",
        path.to_str().unwrap(),
        "--work-limit",
        "50000",
        "audit",
    ]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.starts_with("dtilde: comparison limit exceeded") && stderr.contains("--work-limit"),
        "{stderr}"
    );
}

#[test]
fn components_past_128_bits_are_an_error_not_a_wrong_verdict() {
    use dtilde::symbolic::{DeriveError, Error};
    // Each canonical coefficient is 2¹²⁶; the components of (p · q) w and (w · q) p share the
    // monomial p₀ q₀ w₀, whose coefficient 2¹²⁷ no i128 holds. The derived and printed forms
    // differ, so the audit compares components: that addition overflowed (a panic in a debug
    // build, a wrapped coefficient in a release build).
    let text = "frame A;\nframe B in A turns w;\nvector p moves in B;\nvector q moves in B;\n\
        let k = 4611686018427387904 * (4611686018427387904 * (4 * (dot(p, q) * w)));\n\
        let h = 4611686018427387904 * (4611686018427387904 * (4 * (dot(w, q) * p)));\n\
        derive e = k + h;\nprinted \"(1)\" of e in general = h;\n";
    let model = Model::parse(text).unwrap();
    model
        .derive("e", "general")
        .expect("the canonical form holds");
    match audit_labelled(&model, |_| true) {
        Err(Error::Derive(DeriveError::Overflow)) => {}
        other => panic!("expected an overflow, got {other:?}"),
    }
}
