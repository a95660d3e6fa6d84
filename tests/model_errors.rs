//! The model language's rejections, through the public entry point `Model::parse`.
//!
//! What it proves:
//! - Every semantic check of lowering (`symbolic/src/model.rs`) rejects what it must with an
//!   `Err`, never a panic, whose message names the problem and whose position
//!   (`ModelError::line_column`, 1-based) is the place in the text that caused it: frames
//!   (unknown, duplicate, two roots, cycles, none), names (duplicates across vectors, angular
//!   velocities, scalars and composites; unknown names; derivative atoms of fixed vectors or in a
//!   foreign frame), modes and equations (duplicates, unknown or non-vector symbols in rules),
//!   kinds (vector + scalar, vector * vector, `^` or `dot` with a scalar, deriving a scalar) and
//!   the derivative order limit of 8, nested derivatives included; printed forms (empty labels
//!   or reasons, duplicates, scalars, unknown equations or modes). A few parse errors go the
//!   same way.
//! - Every error displays as `LINE:COL: message`, on one line.
//! - The `/` checks of lowering, which the parser already guards, hold for a syntax tree built
//!   without the parser.
//! - Valid models are accepted: frames whose parents are declared later, a printed form before
//!   its equation and mode, and a derivative at exactly the order limit.
//! - The order limit holds for derivative atoms (`dAdA…_p`) as for `d[A; n](…)`.

use dtilde::symbolic::parse::parse_model;
use dtilde::symbolic::syntax::{ExprKind, Item};
use dtilde::symbolic::{Format, Model, ModelError, Renderer};
use std::collections::BTreeSet;
use std::panic::catch_unwind;

/// Parses and lowers `text`, turning a panic into a failure that names the text.
fn parse(text: &str) -> Result<Model, ModelError> {
    catch_unwind(|| Model::parse(text))
        .unwrap_or_else(|_| panic!("Model::parse panicked on {text:?}"))
}

/// What is wrong with the rejection of `text`, if anything: it must be an `Err` carrying
/// `fragment`, at `line`:`column`, displayed as `LINE:COL: message` on one line.
fn rejection_problem(text: &str, fragment: &str, line: usize, column: usize) -> Option<String> {
    let e = match parse(text) {
        Ok(_) => return Some("accepted".into()),
        Err(e) => e,
    };
    let shown = e.to_string();
    if !e.message.contains(fragment) {
        Some(format!("message {:?} lacks {fragment:?}", e.message))
    } else if e.line_column() != (line, column) {
        Some(format!(
            "at {:?}, not ({line}, {column}): {shown}",
            e.line_column()
        ))
    } else if !shown.starts_with(&format!("{line}:{column}: ")) {
        Some(format!("displayed as {shown:?}"))
    } else if shown.contains('\n') {
        Some(format!("more than one line: {shown:?}"))
    } else {
        None
    }
}

/// Checks every (model text, message fragment, line, column) and lists the cases that failed.
fn assert_rejections(cases: &[(&str, &str, usize, usize)]) {
    let wrong: Vec<String> = cases
        .iter()
        .filter_map(|&(text, fragment, line, column)| {
            rejection_problem(text, fragment, line, column).map(|p| format!("{text:?}: {p}"))
        })
        .collect();
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// A prelude for the expression cases: a frame, a moving vector `p` and a scalar `k`, so that
/// the case's own line is line 4.
macro_rules! with_p_and_k {
    ($line:literal) => {
        concat!("frame A;\nvector p moves in A;\nscalar k;\n", $line)
    };
}

/// A prelude for the printed-form cases: the prelude above and an equation `e`, so that the
/// case's own line is line 5.
macro_rules! with_equation_e {
    ($line:literal) => {
        concat!(with_p_and_k!("derive e = p;\n"), $line)
    };
}

/// A prelude with a vector `p` fixed in a frame `B`, so that the case's own line is line 4.
macro_rules! with_p_fixed_in_b {
    ($line:literal) => {
        concat!(
            "frame A;\nframe B in A turns w;\nvector p fixed in B;\n",
            $line
        )
    };
}

// The tables: (model text, a fragment of the message, line, column). One case a line.

#[test]
#[rustfmt::skip]
fn frames_are_checked() {
    assert_rejections(&[
        ("frame A;\nvector p fixed in B;", "unknown frame `B`", 2, 19),
        ("frame A;\nframe B in C turns w;", "unknown frame `C`", 2, 12),
        ("frame A;\nvector p moves in A;\nderive e = d[C](p);", "unknown frame `C`", 3, 14),
        ("frame A;\nframe A;", "duplicate frame `A`", 2, 7),
        ("frame A;\nframe B;", "a second root frame `B`", 2, 7),
        ("frame A;\nframe B in C turns u;\nframe C in B turns v;", "frame `B` is in a cycle of frames", 2, 7),
        ("frame A;\nframe B in B turns u;", "frame `B` is in a cycle of frames", 2, 7),
        ("frame B in C turns u;\nframe C in B turns v;", "no root frame", 1, 7),
        ("scalar m;", "the model declares no frame", 1, 1),
        ("", "the model declares no frame", 1, 1),
    ]);
}

#[test]
#[rustfmt::skip]
fn names_are_checked() {
    assert_rejections(&[
        ("frame A;\nvector p fixed in A;\nscalar p;", "duplicate name: a scalar called `p`", 3, 8),
        ("frame A;\nvector p, p moves in A;", "duplicate name: a vector called `p`", 2, 11),
        ("frame A;\nframe B in A turns w;\nvector w fixed in B;", "a vector called `w`", 3, 8),
        ("frame A;\nscalar w;\nframe B in A turns w;", "a scalar called `w`", 2, 8),
        ("frame A;\nvector p moves in A;\nlet p = 2 * p;", "a composite called `p`", 3, 5),
        ("frame A;\nmode m { }\nmode m { }", "duplicate mode `m`", 3, 6),
        ("frame A;\nvector p moves in A;\nmode general { fixed p; }", "mode `general` is the mode without assumptions", 3, 6),
        ("frame A;\nvector p moves in A;\nderive e = p;\nderive e = 2 * p;", "duplicate equation `e`", 4, 8),
        ("frame A;\nderive e = q;", "unknown name `q`", 2, 12),
        // A composite is known only after its `let`.
        ("frame A;\nvector p moves in A;\nlet a = b;\nlet b = p;", "unknown name `b`", 3, 9),
        (with_p_fixed_in_b!("derive e = dB_p;"), "`p` is fixed in frame B: it has no local derivative", 4, 12),
        // Derivative atoms are named after the home frame only.
        (with_p_fixed_in_b!("derive e = dA_p;"), "unknown name `dA_p`", 4, 12),
    ]);
}

#[test]
#[rustfmt::skip]
fn modes_are_checked() {
    assert_rejections(&[
        ("frame A;\nmode m { zero q; }", "mode `m` names `q`, which is not a symbol", 2, 15),
        ("frame A;\nmode m { small q degree 2; }", "mode `m` names `q`", 2, 16),
        ("frame A;\nvector p moves in A;\nlet c = p;\nmode m { zero c; }", "names `c`", 4, 15),
        (with_p_fixed_in_b!("mode m { zero dBdB_p; }"), "`p` is fixed in frame B", 4, 15),
        (with_p_and_k!("mode m { fixed k; }"), "`fixed` in mode `m` needs a vector symbol, `k`", 4, 16),
        (with_p_and_k!("mode m { fixed d_p; }"), "`fixed` in mode `m` needs a vector symbol, `d_p`", 4, 16),
    ]);
}

#[test]
#[rustfmt::skip]
fn kinds_are_checked() {
    const ADD: &str = "cannot add a vector and a scalar";
    const CROSS: &str = "`^` (cross product) needs a vector on both sides";
    const DOT: &str = "`dot` needs a vector on both sides";
    const SCALAR: &str = "`e` must derive a vector, this is a scalar";
    assert_rejections(&[
        (with_p_and_k!("derive e = p + k;"), ADD, 4, 12),
        (with_p_and_k!("let s = k - p;"), ADD, 4, 9),
        (with_p_and_k!("derive e = p - 1;"), ADD, 4, 12),
        // The error is at the subexpression that is wrong, here the parenthesized sum.
        (with_p_and_k!("derive e = 2 * (p + k);"), ADD, 4, 16),
        (with_p_and_k!("derive e = p * p;"), "`*` needs a scalar on one side", 4, 12),
        (with_p_and_k!("derive e = p ^ k;"), CROSS, 4, 12),
        (with_p_and_k!("derive e = k ^ p;"), CROSS, 4, 12),
        (with_p_and_k!("derive e = dot(k, p);"), DOT, 4, 12),
        (with_p_and_k!("derive e = dot(p, dot(p, p));"), DOT, 4, 12),
        (with_p_and_k!("derive e = dot(p, p);"), SCALAR, 4, 12),
        (with_p_and_k!("derive e = k;"), SCALAR, 4, 12),
        (with_p_and_k!("derive e = 2;"), SCALAR, 4, 12),
    ]);
}

#[test]
#[rustfmt::skip]
fn derivative_orders_are_checked() {
    const ABOVE: &str = "derivative of order 9 is above the order limit of 8";
    assert_rejections(&[
        (with_p_and_k!("derive e = d[A; 9](p);"), ABOVE, 4, 12),
        // Nested derivatives add up; the error is at the one that passes the limit.
        (with_p_and_k!("derive e = d[A; 5](d[A; 4](p));"), ABOVE, 4, 20),
        (with_p_and_k!("derive e = d[A; 7](2 * dd[A](p));"), ABOVE, 4, 24),
        (with_p_and_k!("let v = d[A; 8](d[A](p));"), ABOVE, 4, 17),
        (with_p_and_k!("derive e = d[A; 4294967295](p);"), "derivative of order 4294967295", 4, 12),
        (with_p_and_k!("derive e = p / 0;"), "`/` needs a nonzero integer literal", 4, 16),
    ]);
}

/// A printed form (`printed "(7)" of eq7 in general = …;`) names its equation and mode, which
/// may be declared after it, and states a vector.
#[test]
#[rustfmt::skip]
fn printed_forms_are_checked() {
    const SCALAR: &str = "printed form \"(1)\" must be a vector, this is a scalar";
    assert_rejections(&[
        (with_equation_e!("printed \"\" of e in general = p;"), "the label of a printed form must not be empty", 5, 9),
        (
            with_equation_e!("printed \"(1)\" of e in general = p;\nprinted \"(1)\" of e in general = 2 * p;"),
            "duplicate printed form \"(1)\" of `e` in `general`", 6, 9,
        ),
        (with_equation_e!("printed \"(1)\" of e in general ill_formed \" \";"), "is ill-formed, so say why", 5, 9),
        (with_equation_e!("printed \"(1)\" of e in general = dot(p, p);"), SCALAR, 5, 33),
        (with_equation_e!("printed \"(1)\" of e in general ill_formed \"why\" reading k;"), SCALAR, 5, 56),
        (with_equation_e!("printed \"(1)\" of f in general = p;"), "unknown equation `f`", 5, 18),
        (with_equation_e!("printed \"(1)\" of e in fixed = p;"), "unknown mode `fixed`", 5, 23),
    ]);
}

#[test]
#[rustfmt::skip]
fn parse_errors_go_the_same_way() {
    assert_rejections(&[
        ("fram A;", "expected `frame`, `vector`, `scalar`, `tensor`, `body`, `let`, `mode` or `derive`", 1, 1),
        ("frame A;\nframe B in A turns w\nvector p fixed in B;", "expected `;` after `frame B in A turns w`", 3, 1),
        ("frame A;\nlet x = (a + b;", "unclosed `(`", 2, 9),
        (with_p_and_k!("derive e = 0.5 * p;"), "only integer literals", 4, 12),
        (with_p_and_k!("derive e = p ^ p ^ p;"), "ambiguous chain of cross products", 4, 18),
        ("frame A;\nmode m { zero; }", "expected a symbol name after `zero`, found `;`", 2, 14),
    ]);
}

/// A prelude for the body cases: a turning frame, masses, a fixed and a moving tensor, a fixed,
/// a moving and an inertial vector, so that the case's own line is line 9.
macro_rules! with_bodies {
    ($case:expr) => {
        concat!(
            "frame A;\nframe B in A turns W;\nscalar m, k;\ntensor I fixed in B;\n",
            "tensor J moves in B;\nvector p fixed in B;\nvector h moves in B;\n",
            "vector q moves in A;\n",
            $case
        )
    };
}

#[test]
#[rustfmt::skip]
fn bodies_and_sums_are_checked() {
    let body = "body P in B { mass m; at p; inertia I; }\n";
    assert_rejections(&[
        (with_bodies!("body P in B { inertia I; }"), "body `P` needs a mass", 9, 26),
        (with_bodies!("body P in B { mass m; mass k; }"), "`mass` given twice in body `P`", 9, 23),
        (with_bodies!("body P in B { mass m; colour red; }"), "expected `mass`, `at`, `inertia` or `spin` in body `P`, found `colour`", 9, 23),
        (with_bodies!("body P in B { mass m }"), "expected `;` after `mass ...` in body `P`", 9, 22),
        (with_bodies!("body P in C { mass m; }"), "unknown frame `C`", 9, 11),
        (with_bodies!("body P in B { mass p; }"), "the mass of body `P` must be a scalar symbol", 9, 20),
        (with_bodies!("body P in B { mass m; inertia p; }"), "the inertia of body `P` must be a tensor symbol", 9, 31),
        (with_bodies!("tensor K fixed in A;\nbody P in B { mass m; inertia K; }"), "must be at home in its frame B", 10, 31),
        (with_bodies!("body P in B { mass m; inertia J; }"), "name their angular momentum relative to the frame with `spin h;`", 9, 6),
        (with_bodies!("body P in B { mass m; inertia I; spin h; }"), "body `P` is rigid", 9, 39),
        (with_bodies!("body P in B { mass m; inertia J; spin q; }"), "must be a vector that moves in its frame B", 9, 39),
        (with_bodies!("body P in B { mass m; at k; }"), "the centre of body `P` must be a vector", 9, 26),
        (with_bodies!("body P in B { mass m; }\nbody P in B { mass k; }"), "duplicate body `P`", 10, 6),
        (with_bodies!("body P in B { mass m; at p; }\nderive e = sum j in (Q) { m_j * q };"), "unknown body `Q`", 10, 22),
        (with_bodies!("body P in B { mass m; at p; }\nderive e = sum j in (P, P) { m_j * q };"), "body `P` is listed twice", 10, 25),
        (with_bodies!("body P in B { mass m; at p; }\nderive e = sum p in (P) { m_p * q };"), "the element's `p` is already a name of the model", 10, 16),
        (with_bodies!("body P in B { mass m; at p; }\nderive e = sum j in (P) { m_j };"), "the summand of `sum` must be a vector", 10, 12),
        (with_bodies!("body P in B { mass m; at p; }\nderive e = sum j in P { j };"), "expected `(` and the bodies after `sum j in`", 10, 21),
        (with_bodies!("body P in B { mass m; at p; }\nderive e = sum j (P) { j };"), "expected `in` after `sum j`", 10, 18),
        (with_bodies!("body P in B { mass m; }\nderive e = centre(P);"), "every one of these bodies is at the reference point", 10, 12),
        (with_bodies!("body P in B { mass m; at p; }\nderive e = I ^ p;"), "`I` is a tensor: apply it to a vector", 10, 12),
        (with_bodies!("body P in B { mass m; at p; }\nbody R in B { mass m; at p; }"), "body `R` has the mass `m` of body `P`", 10, 20),
        (with_bodies!("body P in B { mass m; at p; }\nderive e = sum j in (P) { m_j * (sum k in (P) { m_k * k } ^ j) };"), "a `sum` over bodies inside another `sum`", 10, 34),
        (&format!("{}{body}body R in B {{ mass k; at p; }}\nlet a = centre(P, R);\nlet b = centre(P);\nderive e = a + b;", with_bodies!("")), "begin with the same body", 12, 9),
    ]);
}

/// A summand a body's tensors cannot reduce stops with an error that names the body.
#[test]
fn sums_that_no_tensor_reduces_are_named_errors() {
    let cases = [
        (
            "derive e = sum j in (P) { j };",
            "must be proportional to the element's mass",
        ),
        (
            "derive e = sum j in (P) { m_j * m_j * j };",
            "not its square",
        ),
        (
            "derive e = sum j in (P) { m_j * dot(j, j) * (j ^ q) };",
            "moments above the second",
        ),
        (
            "derive e = sum j in (P) { m_j * (d[B](j) ^ (q ^ d[B](j))) };",
            "needs the moment Σ m dB_r[P] dB_r[P]ᵀ",
        ),
    ];
    for (case, fragment) in cases {
        let text = format!(
            "{}body P in B {{ mass m; at p; inertia J; spin h; }}\n{case}",
            with_bodies!("")
        );
        let model = parse(&text).unwrap_or_else(|e| panic!("{case}: {e}"));
        let err = model.derive("e", "general").unwrap_err().to_string();
        assert!(
            err.contains("body `P`") && err.contains(fragment),
            "{case}: {err}"
        );
    }
}

/// The parser only lets an integer literal other than 0 follow `/`; lowering checks it again
/// for syntax trees built otherwise (the proc macro's, a tool's). Here the tree of `p / 2` is
/// edited to divide by 0, and by `p`.
#[test]
fn division_is_checked_on_a_syntax_tree_built_without_the_parser() {
    for divisor in ["0", "p"] {
        let mut ast = parse_model(with_p_and_k!("derive e = p / 2;")).expect("valid");
        let Some(Item::Derive(derive)) = ast.items.last_mut() else {
            panic!("the last item is the derive")
        };
        let ExprKind::Div(lhs, rhs) = &mut derive.value.kind else {
            panic!("a division")
        };
        rhs.kind = if divisor == "0" {
            ExprKind::Int(0)
        } else {
            lhs.kind.clone()
        };
        let lowered = catch_unwind(|| Model::from_ast(&ast)).expect("no panic");
        let Err(e) = lowered else {
            panic!("accepted a division by {divisor}")
        };
        assert_eq!(
            e.message,
            "`/` needs a nonzero integer literal on its right"
        );
        assert_eq!(e.line_column(), (4, 16), "{divisor}: {e}");
    }
}

/// The ASCII canonical terms of `equation` under the general mode, as a set.
fn ascii_terms(model: &Model, equation: &str) -> BTreeSet<String> {
    let d = model.derive(equation, "general").expect("derives");
    Renderer::new(model, Format::Ascii)
        .canonical_lines(d.form())
        .into_iter()
        .collect()
}

#[test]
fn names_may_be_used_before_they_are_declared_where_the_language_allows() {
    const BACKWARDS: &str = r#"
frame L2 in L1 turns q2;
vector r fixed in L2;
frame L1 in B turns q1;
frame B in A turns W;
frame A;
derive e = dd[A](r);
printed "(1)" of later in still = r;
mode still { zero q1, q2; }
derive later = r;
"#;
    const FORWARDS: &str = "
frame A;
frame B in A turns W;
frame L1 in B turns q1;
frame L2 in L1 turns q2;
vector r fixed in L2;
derive e = dd[A](r);
";
    let backwards = parse(BACKWARDS).unwrap_or_else(|e| panic!("{e}"));
    let depths: Vec<(&str, u32)> = backwards
        .symbols
        .frames
        .iter()
        .map(|f| (f.name.as_str(), f.depth))
        .collect();
    assert_eq!(depths, [("L2", 3), ("L1", 2), ("B", 1), ("A", 0)]);
    let forwards = parse(FORWARDS).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ascii_terms(&backwards, "e"), ascii_terms(&forwards, "e"));
    assert_eq!(backwards.printed.len(), 1);
}

#[test]
fn a_derivative_at_the_order_limit_is_accepted() {
    let model =
        parse(with_p_and_k!("derive e = d[A; 4](d[A; 4](p));")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        ascii_terms(&model, "e"),
        BTreeSet::from(["dAdAdAdAdAdAdAdA_p".to_owned()])
    );
}

/// An input atom such as `dAdA_p` names a derivative as surely as `d[A; 2](p)` does, so the order
/// limit holds for it: an atom above the limit is rejected where it is written, and a derivative
/// of an atom never runs past the limit (the order of a letter has 8 bits: raised past 255 it
/// would become another symbol).
#[test]
fn derivative_atoms_obey_the_order_limit() {
    let nine = format!(
        "frame A;\nvector p moves in A;\nderive e = {}_p;",
        "dA".repeat(9)
    );
    let raised = format!(
        "frame A;\nvector p, q moves in A;\nderive e = d[A]({}_p);",
        "dA".repeat(255)
    );
    let derived = catch_unwind(|| {
        parse(&raised).map(|m| {
            let d = m.derive("e", "general")?;
            Ok::<_, dtilde::symbolic::Error>(m.inputs(d.form()))
        })
    });
    let problems = [
        rejection_problem(&nine, "order", 3, 12).map(|p| format!("an atom of order 9: {p}")),
        match derived {
            Err(_) => Some("d[A] of an atom of order 255 panicked".to_owned()),
            Ok(Ok(Ok(inputs))) => Some(format!(
                "d[A] of an atom of order 255 derived to a form that takes {inputs:?}"
            )),
            Ok(_) => None,
        },
    ];
    let problems: Vec<String> = problems.into_iter().flatten().collect();
    assert!(problems.is_empty(), "{problems:#?}");
}
