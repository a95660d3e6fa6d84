//! Fuzzing of the model language's parser and lowering, through `Model::parse`.
//!
//! What it proves, on [`TOTAL`] (at least 100,000) generated inputs per run:
//! - `Model::parse` never panics, whatever the text: arbitrary Unicode and ASCII strings, soups
//!   of the language's own tokens (keywords, names, literals, punctuation, comments, brackets
//!   balanced or not), the paper's model with random deletions, insertions, replacements and
//!   swaps of characters and of tokens, and small models built from the grammar.
//! - Every rejection is a clear error: a non-empty message on one line, at a line and column
//!   (`ModelError::line_column`, both 1-based) inside the input: line 1 to the number of lines,
//!   column 1 to one past the line's last character.
//! - Every model it accepts derives each of its equations under each of its modes, with a term
//!   limit of 10,000, without panicking: the result is a derivation or a named limit
//!   (`DeriveError`), never an unknown equation or mode.
//!
//! A failing case is reported with its input (caught with `catch_unwind`, then shrunk by
//! proptest). Every run uses the same seed unless `PROPTEST_RNG_SEED` gives another. Two bugs it
//! found have tests of their own: [`quoted_literals_keep_messages_on_one_line`] and
//! [`a_derivation_stops_quickly_at_its_limits`].
//!
//! Runtime in a debug build: about 55 s on two cores (80 s of CPU), most of it the mutated paper
//! models, a third of which are valid and derive nine times each.

use dtilde::symbolic::{DeriveError, Error, Model, ModelError, PAPER_MODEL};

/// The kinematic part of the paper's model, a model by itself, which the mutations start from:
/// a valid mutant derives every equation in every mode, and the dynamics' mass sums take too
/// long in a debug build for thousands of cases. Their items are parsed by the other strategies
/// and their errors tested one by one in tests/model_errors.rs.
fn kinematics() -> &'static str {
    PAPER_MODEL
        .split("// The dynamics")
        .next()
        .expect("split yields a first part")
}
use proptest::prelude::*;
use proptest::sample::{select, Index};
use proptest::test_runner::RngSeed;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Cases of arbitrary text.
const ARBITRARY: u32 = 40_000;
/// Cases of token soup.
const SOUP: u32 = 30_000;
/// Cases of the mutated paper model.
const MUTATED: u32 = 20_000;
/// Cases of models built from the grammar.
const GRAMMAR: u32 = 10_000;
/// Inputs per run, all strategies together.
const TOTAL: u32 = ARBITRARY + SOUP + MUTATED + GRAMMAR;
const _: () = assert!(TOTAL >= 100_000);

/// The seed of every run unless `PROPTEST_RNG_SEED` sets another: CI sees the same inputs each
/// time, and a search for new failures sets the variable.
const SEED: u64 = 0x00d7_11de;

/// `cases` cases, from [`SEED`] or the environment's seed, and no regression files: a failure
/// prints its (shrunk) input.
fn config(cases: u32) -> ProptestConfig {
    let default = ProptestConfig::default();
    let rng_seed = match default.rng_seed {
        RngSeed::Random => RngSeed::Fixed(SEED),
        seed => seed,
    };
    ProptestConfig {
        cases,
        rng_seed,
        failure_persistence: None,
        ..default
    }
}

/// The term limit of every derivation: small, so that a blow-up stops quickly at a named limit.
const TERM_LIMIT: usize = 10_000;

/// The text of a panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a non-string payload".into())
}

/// What is wrong with the handling of `src`, if anything.
fn problem(src: &str) -> Option<String> {
    match catch_unwind(|| Model::parse(src)) {
        Err(payload) => Some(format!("Model::parse panicked: {}", panic_text(&*payload))),
        Ok(Err(e)) => error_problem(src, &e),
        Ok(Ok(model)) => derivation_problem(model),
    }
}

/// What is unclear about the rejection `e` of `src`, if anything.
fn error_problem(src: &str, e: &ModelError) -> Option<String> {
    let (line, column) = e.line_column();
    let lines: Vec<&str> = src.split('\n').collect();
    if e.message.trim().is_empty() {
        return Some(format!("empty message at {line}:{column}"));
    }
    if e.message.contains('\n') {
        return Some(format!("a message of more than one line: {:?}", e.message));
    }
    let Some(text) = line.checked_sub(1).and_then(|i| lines.get(i)) else {
        return Some(format!(
            "line {line} is outside the input's {} lines: {e}",
            lines.len()
        ));
    };
    // Columns count characters, as proc-macro2 does; one past the end is the end of the line.
    let width = text.chars().count();
    if column == 0 || column > width + 1 {
        return Some(format!(
            "column {column} is outside line {line} ({width} characters): {e}"
        ));
    }
    None
}

/// What goes wrong when deriving every equation of `model` under every mode, if anything.
fn derivation_problem(model: Model) -> Option<String> {
    let model = model.with_term_limit(TERM_LIMIT);
    for equation in &model.equations {
        for mode in &model.modes {
            let (eq, m) = (&equation.name, &mode.name);
            match catch_unwind(AssertUnwindSafe(|| model.derive(eq, m))) {
                Err(payload) => {
                    return Some(format!(
                        "derive({eq:?}, {m:?}) panicked: {}",
                        panic_text(&*payload)
                    ))
                }
                Ok(Ok(_)) => {}
                Ok(Err(Error::Derive(limit))) if !limit.to_string().is_empty() => {}
                Ok(Err(other)) => return Some(format!("derive({eq:?}, {m:?}) failed: {other}")),
            }
        }
    }
    None
}

/// Runs one input as a proptest case: a problem fails the case and names the input.
fn check(src: &str) -> Result<(), TestCaseError> {
    match problem(src) {
        None => Ok(()),
        Some(p) => Err(TestCaseError::fail(format!("{p}\ninput: {src:?}"))),
    }
}

// (a) Arbitrary text.

/// Any Unicode, printable ASCII, or the characters the language is written in.
fn arbitrary_text() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<String>(),
        "[ -~\t\n]{0,120}",
        "[ ()\\[\\]{};,=+*^/#!\"'0-9adfxAB_.\n-]{0,120}",
    ]
}

// (b) Token soup.

/// The language's tokens: keywords, names, literals, punctuation and comments.
#[rustfmt::skip]
const TOKENS: &[&str] = &[
    // Items and their keywords.
    "frame", "vector", "scalar", "let", "mode", "derive", "printed", "in", "turns", "fixed",
    "moves", "zero", "small", "degree", "of", "ill_formed", "reading", "general", "tensor", "body",
    "mass", "at", "inertia", "spin", "sum", "centre",
    // Operators that are names without their brackets.
    "d", "dd", "dot",
    // Names: frames, vectors, angular velocities, scalars, derivative atoms.
    "A", "B", "0", "1", "p", "q", "w", "m", "e", "dA_p", "dB_q", "dBdB_w", "r#in", "_", "x1",
    // Literals.
    "2", "9", "00", "0.5", "1e3", "1u8", "0x10", "99999999999999999999", "\"s\"", "\"\"", "'a",
    "b\"s\"",
    // Punctuation.
    ";", ",", "=", "+", "-", "*", "^", "/", "#", "!", ".", ":", "::", "->", "<", ">", "&", "@",
    // Comments.
    "///doc\n", "//! inner\n", "// line\n", "/* block */",
];

/// Text the tokenizer rejects: single brackets, open comments, characters outside Rust's tokens.
#[rustfmt::skip]
const BREAKERS: &[&str] = &["(", ")", "[", "]", "{", "}", "/*", "*/", "\"", "€", "\u{0}", "\\", "`", "$"];

/// Soup of [`TOKENS`] in balanced groups, nested a few levels, with a rare [`BREAKERS`] token.
fn soup() -> impl Strategy<Value = String> {
    let token = prop_oneof![300 => select(TOKENS), 1 => select(BREAKERS)].prop_map(str::to_owned);
    let leaf = prop::collection::vec(token, 0..12).prop_map(|t| t.join(" "));
    let nested = leaf.prop_recursive(3, 40, 6, |inner| {
        (
            select(&[("(", ")"), ("[", "]"), ("{", "}")][..]),
            prop::collection::vec(inner, 0..6),
        )
            .prop_map(|((open, close), parts)| format!("{open} {} {close}", parts.join(" ")))
    });
    // Half the parts start as an item does, so that the parser gets past the first token.
    let start = prop_oneof![
        Just(""),
        select(&["frame A;", "frame", "vector", "derive e =", "mode m", "let"][..]),
    ];
    // The separators matter: `/` `/` is not `//`, and a newline ends a line comment.
    let separator = select(&[" ", "", "\n"][..]);
    prop::collection::vec((start, nested, separator), 0..8).prop_map(|parts| {
        parts
            .into_iter()
            .map(|(start, part, separator)| format!("{start} {part}{separator}"))
            .collect()
    })
}

// (c) The paper's model, mutated.

/// The paper's model in segments: identifier or number runs, whitespace runs, and single other
/// characters, so that joining them gives the model back.
fn segments(text: &str) -> Vec<String> {
    let class = |c: char| {
        if c.is_alphanumeric() || c == '_' {
            0
        } else if c.is_whitespace() {
            1
        } else {
            2
        }
    };
    let mut out: Vec<String> = Vec::new();
    let mut last = None;
    for c in text.chars() {
        let k = class(c);
        match out.last_mut() {
            Some(segment) if last == Some(k) && k != 2 => segment.push(c),
            _ => out.push(c.to_string()),
        }
        last = Some(k);
    }
    out
}

/// One change to the paper's model.
#[derive(Debug, Clone)]
enum Mutation {
    DeleteChar(Index),
    InsertChar(Index, char),
    SwapChars(Index, Index),
    DeleteToken(Index),
    InsertToken(Index, &'static str),
    ReplaceToken(Index, &'static str),
    SwapTokens(Index, Index),
    DuplicateToken(Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let index = any::<Index>;
    let interesting = select(
        &[
            ' ', '\n', ';', '(', ')', '[', ']', '{', '}', ',', '^', '/', '"', '#', 'd', '0', '9',
            '\u{e9}',
        ][..],
    );
    prop_oneof![
        index().prop_map(Mutation::DeleteChar),
        (index(), prop_oneof![interesting, any::<char>()])
            .prop_map(|(at, c)| Mutation::InsertChar(at, c)),
        (index(), index()).prop_map(|(a, b)| Mutation::SwapChars(a, b)),
        index().prop_map(Mutation::DeleteToken),
        (
            index(),
            prop_oneof![4 => select(TOKENS), 1 => select(BREAKERS)]
        )
            .prop_map(|(at, t)| Mutation::InsertToken(at, t)),
        (
            index(),
            prop_oneof![4 => select(TOKENS), 1 => select(BREAKERS)]
        )
            .prop_map(|(at, t)| Mutation::ReplaceToken(at, t)),
        (index(), index()).prop_map(|(a, b)| Mutation::SwapTokens(a, b)),
        index().prop_map(Mutation::DuplicateToken),
    ]
}

/// The paper's model with `mutations` applied in order.
fn mutate(paper: &[String], mutations: &[Mutation]) -> String {
    let mut tokens = paper.to_vec();
    for m in mutations {
        // Character mutations act on the text as it is after the previous ones.
        let mut chars: Vec<char> = tokens.concat().chars().collect();
        let char_change = match m {
            Mutation::DeleteChar(at) if !chars.is_empty() => {
                chars.remove(at.index(chars.len()));
                true
            }
            Mutation::InsertChar(at, c) => {
                chars.insert(at.index(chars.len() + 1), *c);
                true
            }
            Mutation::SwapChars(a, b) if !chars.is_empty() => {
                let n = chars.len();
                chars.swap(a.index(n), b.index(n));
                true
            }
            _ => false,
        };
        if char_change {
            tokens = segments(&chars.into_iter().collect::<String>());
            continue;
        }
        let n = tokens.len();
        match m {
            Mutation::DeleteToken(at) if n > 0 => {
                tokens.remove(at.index(n));
            }
            Mutation::InsertToken(at, t) => tokens.insert(at.index(n + 1), format!(" {t} ")),
            Mutation::ReplaceToken(at, t) if n > 0 => tokens[at.index(n)] = (*t).to_owned(),
            Mutation::SwapTokens(a, b) if n > 0 => tokens.swap(a.index(n), b.index(n)),
            Mutation::DuplicateToken(at) if n > 0 => {
                let at = at.index(n);
                tokens.insert(at, tokens[at].clone());
            }
            _ => {}
        }
    }
    tokens.concat()
}

// (d) Models built from the grammar, mostly valid, so that lowering and derivation run.

/// An expression over `atoms` with parenthesized operands, `*` with a scalar on its left, and
/// derivatives seen from frames A, 1 and 2, or now and then from a frame the model lacks.
fn expression(atoms: &'static [&'static str]) -> impl Strategy<Value = String> {
    let atom = prop_oneof![
        20 => select(atoms),
        1 => select(&["x", "dB_p", "dA_q", "dA_p"][..]),
    ]
    .prop_map(str::to_owned);
    atom.prop_recursive(3, 16, 2, |inner| {
        let frame = || prop_oneof![40 => select(&["A", "1", "2"][..]), 1 => Just("C")];
        let scalar = prop_oneof![
            select(&["m", "2", "-1"][..]).prop_map(str::to_owned),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("dot({a}, {b})")),
        ];
        prop_oneof![
            6 => (inner.clone(), select(&["+", "-", "^"][..]), inner.clone())
                .prop_map(|(a, op, b)| format!("({a} {op} {b})")),
            2 => (scalar, inner.clone()).prop_map(|(s, a)| format!("({s} * {a})")),
            1 => (inner.clone(), 1..4i32).prop_map(|(a, n)| format!("{a} / {n}")),
            2 => (frame(), 1..3u32, inner.clone())
                .prop_map(|(f, n, a)| format!("d[{f}; {n}]({a})")),
            2 => (frame(), inner.clone()).prop_map(|(f, a)| format!("dd[{f}]({a})")),
            1 => inner.prop_map(|a| format!("-{a}")),
        ]
    })
}

/// A model: frames A, 1 and 2 (2's parent chosen at random, now and then undeclared), vectors,
/// a scalar, a composite, a mode over names that may or may not exist, and one or two equations.
fn grammar_model() -> impl Strategy<Value = String> {
    let parent = prop_oneof![8 => select(&["A", "1"][..]), 1 => select(&["B"][..])];
    let motion = || select(&["fixed", "moves"][..]);
    let home = || select(&["A", "1", "2"][..]);
    let rule = (
        select(&["zero", "fixed", "small"][..]),
        prop_oneof![
            8 => select(&["w1", "w2", "p", "q", "m"][..]),
            1 => select(&["dA_q", "x"][..]),
        ],
    )
        .prop_map(|(rule, name)| match rule {
            "small" => format!("small {name}, w1 degree 2;"),
            _ => format!("{rule} {name};"),
        });
    (
        parent,
        (motion(), home(), motion(), home()),
        expression(&["p", "q", "w1", "w2", "d1_w1"]),
        prop::collection::vec(rule, 0..3),
        prop::collection::vec(expression(&["p", "q", "w1", "w2", "r", "d2_w2"]), 1..3),
    )
        .prop_map(|(parent, (mp, hp, mq, hq), composite, rules, equations)| {
            let mut model = format!(
                "frame A;\nframe 1 in A turns w1;\nframe 2 in {parent} turns w2;\n\
                 vector p {mp} in {hp};\nvector q {mq} in {hq};\nscalar m;\n\
                 let r = {composite};\nmode m1 {{ {} }}\n",
                rules.join(" ")
            );
            for (i, e) in equations.iter().enumerate() {
                model.push_str(&format!("derive e{i} = {e};\n"));
            }
            model
        })
}

proptest! {
    #![proptest_config(config(ARBITRARY))]
    #[test]
    fn arbitrary_text_is_rejected_clearly(src in arbitrary_text()) {
        check(&src)?;
    }
}

proptest! {
    #![proptest_config(config(SOUP))]
    #[test]
    fn token_soup_is_rejected_clearly(src in soup()) {
        check(&src)?;
    }
}

proptest! {
    #![proptest_config(config(MUTATED))]
    #[test]
    fn the_mutated_paper_model_parses_or_is_rejected_clearly(
        mutations in prop::collection::vec(mutation(), 1..5)
    ) {
        let paper = segments(kinematics());
        check(&mutate(&paper, &mutations))?;
    }
}

proptest! {
    #![proptest_config(config(GRAMMAR))]
    #[test]
    fn grammar_models_derive_or_stop_at_a_named_limit(src in grammar_model()) {
        check(&src)?;
    }
}

/// The strategies start from what they are meant to (the paper's model and a model the grammar
/// builds, both valid), and a mutation list that is empty keeps the text.
#[test]
fn the_strategies_start_from_valid_models() {
    assert_eq!(segments(PAPER_MODEL).concat(), PAPER_MODEL);
    assert_eq!(mutate(&segments(kinematics()), &[]), kinematics());
    assert_eq!(problem(kinematics()), None);
    assert_eq!(problem(PAPER_MODEL), None);
    assert!(kinematics().contains("derive eq31") && !kinematics().contains("body"));
    let model = "frame A;\nframe 1 in A turns w1;\nframe 2 in 1 turns w2;\n\
                 vector p fixed in 2;\nvector q moves in A;\nscalar m;\nlet r = p + q;\n\
                 mode m1 { zero w2; small w1, w2 degree 2; }\nderive e0 = dd[A](r);\n";
    assert!(Model::parse(model).is_ok());
    assert_eq!(problem(model), None);
}

/// The checks themselves: a position is judged against the input it came from, a derivation
/// that passes the term limit is a named limit, and a line break in a message fails.
#[test]
fn the_checks_judge_what_they_should() {
    let src = "frame A;\nvector p fixed in B;";
    let e = Model::parse(src).unwrap_err();
    assert_eq!(e.line_column(), (2, 19));
    assert_eq!(error_problem(src, &e), None);
    assert!(error_problem("frame A;", &e).is_some());
    assert!(error_problem("frame A;\nvector", &e).is_some());

    let big = "frame A;\nframe 1 in A turns w1;\nframe 2 in 1 turns w2;\nvector q moves in 2;\n\
               derive e = d[A; 7]((w2 ^ q) ^ (w1 ^ q));";
    let model = Model::parse(big).unwrap().with_term_limit(TERM_LIMIT);
    assert!(matches!(
        model.derive("e", "general"),
        Err(Error::Derive(DeriveError::TermLimit { .. }))
    ));
    assert_eq!(problem(big), None);

    // A string literal over two lines where an item should start: the message stays on one.
    let e = Model::parse("\"\n\"").unwrap_err();
    assert_eq!(error_problem("\"\n\"", &e), None, "{e}");
    let mut two_lines = e.clone();
    two_lines.message.push_str("\nand more");
    assert!(error_problem("\"\n\"", &two_lines).is_some());
}

/// Messages that quote a literal where a string or an integer should be stay on one line.
#[test]
fn quoted_literals_keep_messages_on_one_line() {
    for src in [
        "frame A;\nprinted \"(7)\n\"x of e in g = p;",
        "frame b\"\n\";",
        "frame A;\nlet x = p / \"a\nb\";",
    ] {
        assert_eq!(problem(src), None, "{src:?}");
    }
}

/// The work limit bounds the time a derivation takes. This model, found by the grammar strategy
/// (with derivatives nested deeper than it now builds), derived for 346 s in a debug build before
/// the work limit; its long words expand exponentially under the Jacobi identity. It must now
/// stop at a named limit within 60 s.
#[test]
fn a_derivation_stops_quickly_at_its_limits() {
    let src = "frame A;\nframe 1 in A turns w1;\nframe 2 in 1 turns w2;\n\
               vector p fixed in 2;\nvector q moves in 2;\nscalar m;\n\
               let r = ((d[1; 3](q) ^ d[A; 3](d[A; 2](w2))) ^ (w1 - d1_w1));\n\
               derive e0 = ((d[2; 3](d2_w2) + w2) + (dd[A](r) ^ (dot(w1, d2_w2) * d2_w2)));\n";
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::spawn(move || done.send(problem(src)));
    let result = finished.recv_timeout(std::time::Duration::from_secs(60));
    assert_eq!(result, Ok(None), "no result within 60 s");
}
