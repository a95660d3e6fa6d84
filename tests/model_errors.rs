//! The model language's rejections, through the public entry point `Model::parse`.
//!
//! What it proves:
//! - Every semantic check of lowering (`symbolic/src/model.rs`) rejects what it must with an
//!   `Err`, never a panic, whose message names the problem and whose position
//!   (`ModelError::line_column`, 1-based) is the place in the text that caused it: frames
//!   (unknown, duplicate, two roots, cycles, none), names (duplicates across vectors, angular
//!   velocities, scalars and composites; unknown names; derivative atoms of fixed vectors or in a
//!   foreign frame; a name that is also the input name of another symbol's local derivative),
//!   modes and equations (duplicates, unknown or non-vector symbols in rules),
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
//! - `let`s built on each other stop at a named depth of the expression tree, tensor-valued ones
//!   at a named nesting, and a tensor `let` used many times over is lowered once per use.
//! - Every rejection of the joints language (SPEC section 9) is an `Err` naming the construct at
//!   its token: a frame that `turns` in a jointed model, a base off the root, a joint on the root,
//!   two bases or none, a missing or unwanted axis, a clause given twice or unknown, an origin or
//!   axis that is not a vector fixed in the parent or child, a zero axis, a tensor constant that
//!   is not symmetric, a constant that `moves` or shares its value with a list, a value or
//!   `gravity` in a model without joints, gravity off the root, numbers too large or with a
//!   suffix, values of the wrong shape. Valid jointed models are accepted, with the entries of
//!   `tau` their base and joints give.

#[path = "support/stack.rs"]
mod stack;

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
        // A name that is also the input name of another symbol's local derivative, declared
        // before or after that symbol: `eval` and the kernels would take it for both.
        ("frame A;\nframe B in A turns w;\nvector p moves in B;\nvector dB_p fixed in B;", "the vector `dB_p` has the name of the local derivative of `p`, an input of the model", 4, 8),
        ("frame A;\nframe B in A turns w;\nscalar dBdB_p;\nvector p moves in B;", "the scalar `dBdB_p` has the name of the second local derivative of `p`", 3, 8),
        ("frame A;\nframe B in A turns w;\nlet dB_w = 2 * w;", "the composite `dB_w` has the name of the local derivative of `w`", 3, 5),
        ("frame A;\nframe B in A turns w;\ntensor I moves in B;\nvector dB_I fixed in B;", "the vector `dB_I` has the name of the local derivative of `I`", 4, 8),
        // One angular velocity for two frames: an article that agrees with the word after it.
        ("frame A;\nframe B in A turns W;\nframe C in B turns W;", "duplicate name: an angular velocity called `W`", 3, 20),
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
        // Below 1, or beyond what the parser reads, the error gives the range lowering accepts.
        (with_p_and_k!("derive e = d[A; 0](p);"), "the order of a derivative must be from 1 to 8 (the order limit), found `0`", 4, 17),
        (with_p_and_k!("derive e = d[A; 4294967296](p);"), "must be from 1 to 8 (the order limit), found `4294967296`", 4, 17),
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
        ("fram A;", "expected `frame`, `vector`, `scalar`, `tensor`, `body`, `let`, `mode`, `derive` or `gravity`", 1, 1),
        ("frame A;\nframe B in A turns w\nvector p fixed in B;", "expected `;` after `frame B in A turns w`", 3, 1),
        ("frame A;\nlet x = (a + b;", "unclosed `(`", 2, 9),
        (with_p_and_k!("derive e = 0.5 * p;"), "only integer literals", 4, 12),
        (with_p_and_k!("derive e = p ^ p ^ p;"), "ambiguous chain of cross products", 4, 18),
        ("frame A;\nmode m { zero; }", "expected a symbol name after `zero`, found `;`", 2, 14),
    ]);
}

/// A byte order mark, which some editors write at the start of a file, is not part of line 1:
/// every position is where it is in the same text without it, a tokenizer's error included.
#[test]
fn a_byte_order_mark_moves_no_column() {
    let texts = [
        "frame A; frame 0 in A turns W; vector p fixed in 0; derive e = q;",
        "frame A; let x = (a + b;",
        "frame A;\nderive e = q;",
    ];
    for text in texts {
        let marked = format!("\u{feff}{text}");
        let (plain, bom) = (parse(text).unwrap_err(), parse(&marked).unwrap_err());
        assert_eq!(
            (bom.to_string(), bom.line_column()),
            (plain.to_string(), plain.line_column()),
            "{marked:?}"
        );
    }
    assert_eq!(
        parse("frame A; frame 0 in A turns W; vector p fixed in 0; derive e = q;")
            .unwrap_err()
            .line_column(),
        (1, 64)
    );
    let model = parse("\u{feff}frame A;\nvector p moves in A;\nderive e = p;").unwrap();
    assert_eq!(model.equations.len(), 1);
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
        // A tensor applied to a vector in which a tensor is applied, at the outer tensor's name.
        (with_bodies!("derive e = I * (I * p);"), "`I` is applied to a vector in which a tensor is applied", 9, 12),
        (with_bodies!("let v = W ^ (J * p);\nderive e = 2 * (I * v);"), "`I` is applied to a vector in which a tensor is applied", 10, 17),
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
        (with_bodies!("derive e = sum j in (Q) { m_j * q };"), "unknown body `Q` (the model declares no body", 9, 22),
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

/// `let`s built on each other make a tree deeper than one expression can be, which every pass
/// over it walks recursively: a chain of them stops at a named depth, where the expression that
/// goes past it is written, and does not overflow the stack. Tensor-valued `let`s, lowered again
/// where they are applied, stop at a named nesting too, and a tensor `let` used twice in the next
/// one, forty times over, is lowered once per use, not 2^40 times. The limits leave room in a
/// main thread's stack of 8 MiB (the CLI's, and rustc's for the macro), not in a test thread's
/// 2 MiB, so the checks run on a thread of that size.
#[test]
fn lets_built_on_each_other_stop_at_a_named_depth() {
    stack::with_main_stack(deep_lets_stop_at_their_limits);
}

/// A model whose `e` is the derivative of `c{n - 1}`, `n` crosses of `w` around `p` (`c{i}` is
/// i + 1 deep), its `let`s from line 5 on.
fn cross_chain(header: &str, n: usize) -> String {
    let crosses: String = (1..n)
        .map(|i| format!("let c{i} = w ^ c{};\n", i - 1))
        .collect();
    format!("{header}let c0 = p;\n{crosses}derive e = d[A](c{});", n - 1)
}

fn deep_lets_stop_at_their_limits() {
    let header = "frame A;\nframe B in A turns w;\nvector p moves in B;\ntensor I fixed in B;\n";
    let text = cross_chain(header, 2000);
    // c_i is i + 1 deep: c1200, on line 5 + 1200, is the first past the limit of 1200.
    let tensors: String = (1..300)
        .map(|i| format!("let T{i} = T{} + I;\n", i - 1))
        .collect();
    let tensor_text = format!("{header}let T0 = I;\n{tensors}derive e = T299 * p;");
    // T299 down to T44 are 256 inside one another; T44's value names T43.
    assert_rejections(&[
        (
            &text,
            "expression nested too deeply with the `let`s it uses written out (limit 1200 levels)",
            1205,
            13,
        ),
        (
            &tensor_text,
            "tensor `let`s nested too deeply (limit 256, one inside another) at `T43`",
            49,
            11,
        ),
    ]);
    let doubled: String = (1..40)
        .map(|i| format!("let T{i} = T{0} + T{0};\n", i - 1))
        .collect();
    let model = parse(&format!(
        "{header}let T0 = I;\n{doubled}derive e = T39 * p;"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        ascii_terms(&model, "e"),
        BTreeSet::from(["549755813888 (I * p)".to_owned()])
    );
}

/// A chain of `let`s at the depth limit (1200 levels) derives on a thread of 512 KiB, a quarter
/// of a test thread's: the expander's recursion, a level about 7 KiB in a debug build, grows its
/// stack on the heap where it runs low, so that the named limit and not a thread's stack is what
/// stops a derivation.
#[test]
fn a_derivation_at_the_depth_limit_needs_no_large_stack() {
    let text = cross_chain(
        "frame A;\nframe B in A turns w;\nvector p moves in B;\n",
        1199,
    );
    let terms = std::thread::Builder::new()
        .stack_size(512 << 10)
        .spawn(move || {
            let model = parse(&text).unwrap_or_else(|e| panic!("{e}"));
            let d = model
                .derive("e", "general")
                .unwrap_or_else(|e| panic!("{e}"));
            d.form().len()
        })
        .expect("a thread")
        .join()
        .expect("derives");
    // d/dt of w × (w × ... p) with p moving in B and w its rate: a sum of nested products.
    assert!(terms > 0);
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

/// A prelude for the jointed cases: a root `A`, a planar base `0`, a link `L` on a revolute
/// joint `j` with the origin `o` (fixed in `0`) and the axis `a` (fixed in `L`), so that the
/// case's own line is line 6.
macro_rules! jointed {
    ($case:expr) => {
        concat!(
            "frame A;\nframe 0 in A planar;\nframe L in 0 revolute j { origin o; axis a; }\n",
            "vector o = [0, 0, 0.1] fixed in 0;\nvector a = [0, 0, 1] fixed in L;\n",
            $case
        )
    };
}

/// Every rejection of the joints language (SPEC section 9, `docs/joints-language.md`): frames
/// and bases, the clauses of a joint, what its origin and axis name, the values of constants,
/// `gravity`, numbers and the shapes of values. One case a rejected construct.
#[test]
#[rustfmt::skip]
fn jointed_models_are_rejected_where_they_are_wrong() {
    assert_rejections(&[
        // Frames and bases.
        (jointed!("frame M in L turns w;"), "frame `M` turns freely, but this is a jointed model: join it to `L` with a joint", 6, 7),
        (jointed!("frame M in L planar;"), "a base joint joins the root `A` to the base: frame `M` is in `L`", 6, 14),
        (jointed!("frame M in L fixed;"), "a base joint joins the root `A` to the base: frame `M` is in `L`", 6, 14),
        (jointed!("vector b = [1, 0, 0] fixed in M;\nframe M in A revolute k { axis b; }"), "the root `A` holds the base: write `frame M in A planar;`", 7, 14),
        (jointed!("frame B in A floating;"), "a second base `B`: `0` is the base already", 6, 7),
        ("frame A;\nframe L in M revolute j { axis a; }\nframe M in L revolute k { axis a; }\nvector a = [0, 0, 1] fixed in L;", "a jointed model needs a base: `frame 0 in A planar;`", 1, 7),
        ("frame L in M revolute j { axis a; }\nframe M in L revolute k { axis a; }\nvector a = [0, 0, 1] fixed in L;", "no root frame: every frame has a parent", 1, 7),
        // The clauses of a joint.
        (jointed!("frame M in L revolute k { origin o; }"), "joint `k` needs an axis: write `axis a;`", 6, 37),
        (jointed!("frame M in L prismatic k { }"), "joint `k` needs an axis", 6, 28),
        (jointed!("frame M in L fixed k { axis a; }"), "a fixed joint has no axis (joint `k`)", 6, 29),
        (jointed!("frame M in L revolute k { origin o; origin o; axis a; }"), "`origin` given twice in joint `k`", 6, 37),
        (jointed!("frame M in L fixed k { rpy [0, 0, 0]; rpy [0, 0, 1]; }"), "`rpy` given twice in joint `k`", 6, 39),
        (jointed!("frame M in L revolute k { axis a; axis a; }"), "`axis` given twice in joint `k`", 6, 35),
        (jointed!("frame M in L revolute k { axis a; limit 3; }"), "expected `origin`, `rpy` or `axis` in joint `k`, found `limit`", 6, 35),
        (jointed!("frame M in L revolute k { axis a; 3; }"), "expected `origin`, `rpy` or `axis` in joint `k`, found `3`", 6, 35),
        (jointed!("frame M in L revolute k { axis a }"), "expected `;` after `axis ...` in joint `k`, found `}`", 6, 34),
        (jointed!("frame M in L revolute { axis a; }"), "expected the joint's name after `revolute`", 6, 23),
        (jointed!("frame M in L revolute k;"), "expected `{` after `revolute k`, found `;`", 6, 24),
        (jointed!("frame M in L fixed k { rpy [0, 0]; }"), "`rpy` needs three numbers: expected `,`, found `]`", 6, 33),
        (jointed!("frame B in A planar { }"), "expected `;` after `frame B in ... planar`", 6, 21),
        // What a joint's origin and axis name.
        (jointed!("scalar m;\nframe M in L revolute k { axis m; }"), "the axis of joint `k`, `m`, is not a vector of the model", 7, 32),
        (jointed!("frame M in L revolute k { axis nothing; }"), "the axis of joint `k`, `nothing`, is not a vector of the model", 6, 32),
        (jointed!("tensor I fixed in L;\nvector b = [1, 0, 0] fixed in M;\nframe M in L revolute k { origin I; axis b; }"), "the origin of joint `k`, `I`, is not a vector of the model", 8, 34),
        (jointed!("vector b = [1, 0, 0] fixed in M;\nframe M in L revolute k { origin o; axis b; }"), "the origin of joint `k` must be a vector fixed in frame L: declare `o` `fixed in L`", 7, 34),
        (jointed!("vector p moves in L;\nvector b = [1, 0, 0] fixed in M;\nframe M in L revolute k { origin p; axis b; }"), "the origin of joint `k` must be a vector fixed in frame L", 8, 34),
        (jointed!("frame M in L revolute k { axis a; }"), "the axis of joint `k` must be a vector fixed in frame M: declare `a` `fixed in M`", 6, 32),
        (jointed!("vector b moves in M;\nframe M in L prismatic k { axis b; }"), "the axis of joint `k` must be a vector fixed in frame M", 7, 33),
        (jointed!("vector z = [0, 0, 0] fixed in M;\nframe M in L revolute k { axis z; }"), "the axis of joint `k` is zero", 7, 32),
        (jointed!("vector z = [0, 0, -0] fixed in M;\nframe M in L prismatic k { axis z; }"), "the axis of joint `k` is zero", 7, 33),
        (jointed!("vector b = [0, 2, 0] fixed in M;\nframe M in L revolute k { axis b; }"), "the axis of joint `k` is not a unit vector (its length is 2): write it divided by its length", 7, 32),
        (jointed!("vector b = [0.577, 0.577, 0.577] fixed in M;\nframe M in L prismatic k { axis b; }"), "the axis of joint `k` is not a unit vector (its length is 0.99", 7, 33),
        // Constants.
        (jointed!("tensor I = [[1, 2, 0], [0, 1, 0], [0, 0, 1]] fixed in L;"), "the tensor `I` is not symmetric: entry (1, 2) differs from (2, 1)", 6, 17),
        (jointed!("tensor I = [[1, 0, 0], [0, 1, 0.5], [0, 0.25, 1]] fixed in L;"), "the tensor `I` is not symmetric: entry (2, 3) differs from (3, 2)", 6, 31),
        (jointed!("vector p = [1, 0, 0] moves in L;"), "a constant is fixed in its frame: write `vector p = ... fixed in L`", 6, 22),
        (jointed!("tensor I = [[1, 0, 0], [0, 1, 0], [0, 0, 1]] moves in L;"), "a constant is fixed in its frame: write `tensor I = ... fixed in L`", 6, 46),
        (jointed!("scalar m, n = 1;"), "a value belongs to one scalar: declare `n` on its own to give it one", 6, 13),
        (jointed!("vector p, q = [1, 0, 0] fixed in L;"), "a value belongs to one vector: declare `q` on its own", 6, 13),
        ("frame A;\nscalar m = 1;", "a constant's value belongs to a jointed model", 2, 8),
        ("frame A;\nframe B in A turns w;\nvector p = [1, 0, 0] fixed in B;", "a constant's value belongs to a jointed model", 3, 8),
        ("frame A;\ntensor I = [[1, 0, 0], [0, 1, 0], [0, 0, 1]] fixed in A;", "a constant's value belongs to a jointed model", 2, 8),
        // Gravity.
        ("frame A;\ngravity [0, 0, -9.81] in A;", "`gravity` belongs to a jointed model", 2, 1),
        (jointed!("gravity [0, 0, -9.81] in L;"), "gravity is given in the root frame `A`", 6, 26),
        (jointed!("gravity [0, 0] in A;"), "`gravity` needs three numbers: expected `,`, found `]`", 6, 14),
        (jointed!("gravity [0, 0, -9.81];"), "expected `in FRAME` after `gravity [x, y, z]`, found `;`", 6, 22),
        // Numbers.
        (jointed!("scalar m = 1e400;"), "the number `1e400` is too large or too small to hold exactly", 6, 12),
        (jointed!("scalar m = 1e-400;"), "the number `1e-400` is too large or too small to hold exactly", 6, 12),
        (jointed!("scalar m = 1.0f32;"), "expected a number for the value of `m`, found `1.0f32`", 6, 12),
        (jointed!("scalar m = 2u8;"), "expected a number for the value of `m`, found `2u8`", 6, 12),
        (jointed!("scalar m = \"1\";"), "expected a number for the value of `m`, found `\"1\"`", 6, 12),
        (jointed!("scalar m = x;"), "expected a number for the value of `m`, found `x`", 6, 12),
        (jointed!("vector p = [1, 0, 1e400] fixed in L;"), "the number `1e400` is too large", 6, 19),
        // Shapes.
        (jointed!("vector p = [1, 0] fixed in L;"), "the value of `p` needs three numbers: expected `,`, found `]`", 6, 17),
        (jointed!("vector p = [1, 0, 0, 0] fixed in L;"), "expected `]` after three numbers in the value of `p`, found `0`", 6, 22),
        (jointed!("vector p = 1 fixed in L;"), "expected `[x, y, z]` for the value of `p`, found `1`", 6, 12),
        (jointed!("scalar m = [1, 0, 0];"), "expected a number for the value of `m`, found `[`", 6, 12),
        (jointed!("tensor I = [[1, 0, 0], [0, 1, 0]] fixed in L;"), "expected `,` between the rows of the value of `I`, found `]`", 6, 33),
        (jointed!("tensor I = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0]] fixed in L;"), "expected `]` after three rows in the value of `I`, found `[`", 6, 46),
        (jointed!("tensor I = [[1, 0], [0, 1], [0, 0]] fixed in L;"), "a row of the value of `I` needs three numbers: expected `,`, found `]`", 6, 18),
        (jointed!("tensor I = [1, 0, 0] fixed in L;"), "expected `[x, y, z]` for a row of the value of `I`, found `1`", 6, 13),
        (jointed!("tensor I = 1 fixed in L;"), "expected `[[..], [..], [..]]`, the rows of the value of `I`, found `1`", 6, 12),
    ]);
}

/// The valid jointed models of the language are accepted, with the entries of `tau` the base and
/// the moving joints give: a planar base with every kind of joint, numeric constants, bodies,
/// gravity and modes (the example of `docs/joints-language.md`); a floating base with symbolic
/// constants, `continuous`, and frames declared before their parents; a fixed base with negative
/// numbers and exponents; a base alone; a root not called `A`.
#[test]
fn valid_jointed_models_are_accepted() {
    const PLANAR: &str = "
/// The world frame.
frame A;
frame 0 in A planar;
frame link1 in 0 revolute j1 { origin o_j1; rpy [0, 0, 0.5]; axis a_j1; }
frame link2 in link1 prismatic j2 { origin o_j2; axis a_j2; }
frame link3 in link2 fixed j3 { origin o_j3; rpy [1.5707963267948966, 0, 0]; }
vector o_j1 = [0, 0, 0.1] fixed in 0;
vector a_j1 = [0, 0, 1] fixed in link1;
vector o_j2 = [0.5, 0, 0] fixed in link1;
vector a_j2 = [1, 0, 0] fixed in link2;
vector o_j3 = [0, 0, 0.2] fixed in link2;
scalar m_link1 = 1.5;
scalar m_link2 = 2;
vector c_link1 = [0, 0, 0.2] fixed in link1;
vector c_link2 = [0.1, 0, 0] fixed in link2;
tensor I_link1 = [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.05]] fixed in link1;
tensor I_link2 = [[0.2, 0.01, 0], [0.01, 0.2, 0], [0, 0, 1e-3]] fixed in link2;
body link1 in link1 { mass m_link1; at o_j1 + c_link1; inertia I_link1; }
body link2 in link2 { mass m_link2; at o_j1 + o_j2 + s_j2 + c_link2; inertia I_link2; }
gravity [0, 0, -9.81] in A;
/// The manipulator is fixed relative to the base.
mode fixed { zero qd_j1, qd_j2; }
mode limited { small qd_base_yaw, qd_j1 degree 2; }
";
    const FLOATING: &str = "
frame L in 0 continuous j { axis a; }
frame 0 in A floating;
frame A;
vector a fixed in L;
scalar m;
vector c fixed in L;
tensor I fixed in L;
body L in L { mass m; at c; inertia I; }
";
    const FIXED: &str = "
frame A;
frame 0 in A fixed;
frame L in 0 prismatic s { origin o; rpy [-0.5, 2e-1, 0]; axis a; }
frame T in L fixed t { }
vector o = [-1, 0, 1E-2] fixed in 0;
vector a = [0, -1, 0] fixed in L;
scalar m = 3;
body L in L { mass m; at o + s_s; }
";
    const BASE_ALONE: &str =
        "frame A;\nframe 0 in A planar;\nscalar m = 1;\nbody B in 0 { mass m; }";
    const ROOT_W: &str = "
frame W;
frame 0 in W planar;
frame L in 0 revolute j { axis a; }
vector a = [0, 0, 1] fixed in L;
scalar m = 1;
vector c = [1, 0, 0] fixed in L;
body L in L { mass m; at c; }
gravity [0, 0, -9.81] in W;
";
    let planar = ["base_x", "base_y", "base_yaw"];
    let floating = [
        "base_force_x",
        "base_force_y",
        "base_force_z",
        "base_moment_x",
        "base_moment_y",
        "base_moment_z",
    ];
    let cases: [(&str, Vec<&str>, usize); 5] = [
        (PLANAR, [&planar[..], &["j1", "j2"]].concat(), 3),
        (FLOATING, [&floating[..], &["j"]].concat(), 1),
        (FIXED, vec!["s"], 2),
        (BASE_ALONE, planar.to_vec(), 0),
        (ROOT_W, [&planar[..], &["j"]].concat(), 1),
    ];
    for (text, entries, joints) in cases {
        let model = parse(text).unwrap_or_else(|e| panic!("{text}\n{e}"));
        let table = model.joints().unwrap_or_else(|e| panic!("{text}\n{e}"));
        let labels: Vec<&str> = table.entries.iter().map(|e| e.label.as_str()).collect();
        assert_eq!(labels, entries, "{text}");
        assert_eq!(table.joints.len(), joints, "{text}");
    }
}

/// Names a jointed model gives itself, gravity and numbers: a second joint of one name is an
/// error at that name (not a clash of the generated `q_k` or `w_k` at a position in the generated
/// text); an equation `tau_J` of the user's, which the model generates itself, is one at the
/// user's name; a second `gravity` is one (not ignored); `0x10` and `0b1` are not read as 16 and
/// 1, because a number is a decimal literal.
#[test]
#[rustfmt::skip]
fn jointed_names_gravity_and_numbers_are_checked() {
    assert_rejections(&[
        (jointed!("vector b = [1, 0, 0] fixed in M;\nframe M in L prismatic k { axis b; }\nframe N in M prismatic k { axis c; }\nvector c = [1, 0, 0] fixed in N;"), "joint `k`", 8, 24),
        (jointed!("vector b = [1, 0, 0] fixed in M;\nframe M in L revolute j { axis b; }"), "joint `j`", 7, 23),
        (jointed!("scalar m;\nbody L in L { mass m; }\nderive tau_j = o;"), "`tau_j`", 8, 8),
        (jointed!("gravity [0, 0, -9.81] in A;\ngravity [0, 0, 9.81] in A;"), "a second `gravity`", 7, 1),
        (jointed!("scalar m = 0x10;"), "`0x10` is not a decimal number", 6, 12),
        (jointed!("scalar m = 0b1;"), "`0b1` is not a decimal number", 6, 12),
    ]);
}

/// A tensor `let` used inside a sum over bodies is lowered for each body, its names meaning that
/// body's element, as the tensor written out in the sum is: not the first body's lowering, nor
/// one made outside the sum, reused. So the element's name does not leak out of the sum through
/// the `let`, and what a sum does not allow is found though the `let` was lowered outside one.
#[test]
fn tensor_lets_inside_sums_are_lowered_for_each_body() {
    let header = "frame A;\nframe B in A turns w;\nscalar m, k;\ntensor I fixed in B;\n\
                  vector p, q fixed in B;\nvector v moves in A;\n\
                  body P in B { mass m; at p; }\nbody R in B { mass k; at q; }\n";
    let model = parse(&format!(
        "{header}let T = dot(j, v) * I;\n\
         derive a = sum j in (P, R) {{ m_j * (T * v) }};\n\
         derive b = sum j in (P, R) {{ m_j * ((dot(j, v) * I) * v) }};"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (ascii_terms(&model, "a"), ascii_terms(&model, "b"));
    assert_eq!(a, b);
    assert!(
        a.iter().any(|t| t.contains("p")) && a.iter().any(|t| t.contains("q")),
        "both bodies: {a:?}"
    );
    assert_rejections(&[
        (
            &format!(
                "{header}let T = dot(j, v) * I;\n\
                 derive a = sum j in (P, R) {{ m_j * (T * v) }};\nderive c = T * v;"
            ),
            "unknown name `j`",
            9,
            13,
        ),
        (
            &format!(
                "{header}let J = inertia(P);\nderive a = J * v;\n\
                 derive b = sum j in (P) {{ m_j * (J * v) }};"
            ),
            "`inertia` inside a `sum` over bodies is not supported",
            9,
            9,
        ),
    ]);
}
