//! The `dtilde` binary held to the CLI contract of SPEC section 6, run as a user runs it
//! (`CARGO_BIN_EXE_dtilde`, inputs piped to standard input or written to a temporary file).
//!
//! What it proves:
//! - `list` names eq7, eq21 and eq31, each with the modes general, fixed and limited.
//! - `show` works in Unicode, ASCII and LaTeX for every equation × mode, and what it prints is
//!   fully expanded: every derivative shown is the derivative of one input symbol, never of a
//!   group (`d0(…)`, `d̃₀(…)`, `\tilde d_0 \left(…\right)`) nor of a composite (`dA_p_CM`); all
//!   three formats show the same terms with the same number of derivatives in each; and the
//!   limited form of eq21 has no term of degree two in the angular velocities.
//! - `inputs` prints one JSON array: SPEC section 3's inputs for the general mode; for the fixed
//!   mode those less every input the still manipulator zeroes; for the limited mode the general
//!   ones, except where an angular velocity only ever enters at degree two (eq21).
//! - `eval`, interpreted (`--interpret`, from standard input and from `--input FILE`) and
//!   compiled, prints one JSON array of three finite numbers, bit for bit what the same engine
//!   computes in-process (full precision), equal to the independent ground truth of
//!   `support/truth.rs` within 1e-12 for general and fixed (on trajectories with the manipulator
//!   fixed); the limited result is the part of degree zero and one in the angular velocities of
//!   the general result.
//! - Bad input of every kind ends with exit status 2, one line on standard error that names the
//!   problem, nothing on standard output, and no panic.
//! - `--model FILE` with a model of our own (a two-link arm on a turning, sliding base) works
//!   with `list`, `show`, `inputs` and `eval`, scalar inputs included.

#[path = "support/truth.rs"]
mod truth;

use dtilde::cli::{eval_compiled, eval_interpreted};
use dtilde::symbolic::Model;
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::json;
use std::collections::BTreeSet;
use std::io::{ErrorKind, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use truth::{paper_scenario, rel_err, FrameSpec, Scenario, VectorSpec};

const EQUATIONS: [&str; 3] = ["eq7", "eq21", "eq31"];
/// The dynamics equations, whose inputs are bodies: tests/dynamics.rs runs them.
const DYNAMICS: [&str; 3] = ["eq16", "eq24", "eq32"];
/// The tensor-valued quantities of the paper's model.
const TENSORS: [&str; 2] = ["inertia_O", "d0_inertia_O"];
const MODES: [&str; 3] = ["general", "fixed", "limited"];
/// Random states per equation × mode.
const STATES: usize = 5;
const TOLERANCE: f64 = 1e-12;

type Truth = fn(&Scenario) -> Vector3<f64>;

const TRUTHS: [(&str, Truth); 3] = [
    ("eq7", truth::truth_eq7),
    ("eq21", truth::truth_eq21),
    ("eq31", truth::truth_eq31),
];

// ---------------------------------------------------------------------------------------------
// Running the binary.

/// What one run of the binary did.
#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// A file under the system's temporary directory, with a name no other test or process uses,
/// removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    /// A path that is unique to this process and call; the file is created only by `new`.
    fn unique_path(name: &str) -> PathBuf {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        std::env::temp_dir().join(format!("dtilde-cli-{}-{n}-{name}", std::process::id()))
    }

    fn new(name: &str, contents: &str) -> TempFile {
        let path = Self::unique_path(name);
        std::fs::write(&path, contents).expect("the temporary file is written");
        TempFile(path)
    }

    fn arg(&self) -> String {
        self.0.display().to_string()
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Where `eval` reads its input from.
#[derive(Debug, Clone, Copy)]
enum Source {
    Stdin,
    File,
}

/// How `eval` computes: the symbolic form (`--interpret`) or the compiled kernel (the default,
/// for the paper's model only).
#[derive(Debug, Clone, Copy)]
enum Engine {
    Interpreter,
    Kernel,
}

/// A model the binary is run on: the paper's (no `--model`), or one from a file.
struct Subject {
    model: Model,
    file: Option<TempFile>,
}

impl Subject {
    fn paper() -> Subject {
        Subject {
            model: Model::paper(),
            file: None,
        }
    }

    fn from_text(text: &str) -> Subject {
        Subject {
            model: Model::parse(text).unwrap_or_else(|e| panic!("the test model is valid: {e}")),
            file: Some(TempFile::new("model.dtl", text)),
        }
    }

    /// Runs `dtilde [--model FILE] ARGS` with `stdin` piped to it.
    fn run(&self, args: &[&str], stdin: &str) -> Run {
        let mut command = Command::new(env!("CARGO_BIN_EXE_dtilde"));
        if let Some(file) = &self.file {
            command.arg("--model").arg(&file.0);
        }
        let mut child = command
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary starts");
        let mut pipe = child.stdin.take().expect("standard input is piped");
        match pipe.write_all(stdin.as_bytes()) {
            // A command that does not read its input may exit before it is written.
            Err(e) if e.kind() != ErrorKind::BrokenPipe => panic!("writing standard input: {e}"),
            _ => drop(pipe),
        }
        let out = child.wait_with_output().expect("the binary ends");
        Run {
            code: out.status.code(),
            stdout: String::from_utf8(out.stdout).expect("standard output is UTF-8"),
            stderr: String::from_utf8(out.stderr).expect("standard error is UTF-8"),
        }
    }

    /// Runs a command that must succeed silently on standard error; returns its output.
    fn ok(&self, args: &[&str], stdin: &str) -> String {
        let run = self.run(args, stdin);
        assert!(
            run.code == Some(0) && run.stderr.is_empty(),
            "dtilde {args:?} failed: {run:?}"
        );
        run.stdout
    }

    /// `inputs EQ --mode M`, checked to be one JSON array of distinct names.
    fn inputs(&self, equation: &str, mode: &str) -> Vec<String> {
        let out = self.ok(&["inputs", equation, "--mode", mode], "");
        let names: Vec<String> = serde_json::from_str(single_line(&out))
            .unwrap_or_else(|e| panic!("inputs {equation} {mode}: not a JSON array ({e}): {out}"));
        let distinct: BTreeSet<&String> = names.iter().collect();
        assert_eq!(
            distinct.len(),
            names.len(),
            "repeated input names: {names:?}"
        );
        names
    }

    /// `eval EQ --mode M` on `input` by `engine`: checks that it prints one JSON array of three
    /// finite numbers that are bit for bit what the same engine computes in-process, and returns
    /// them.
    fn eval(
        &self,
        engine: Engine,
        equation: &str,
        mode: &str,
        input: &str,
        source: Source,
    ) -> Vector3<f64> {
        let mut args = vec!["eval", equation, "--mode", mode];
        if let Engine::Interpreter = engine {
            args.push("--interpret");
        }
        let file = matches!(source, Source::File).then(|| TempFile::new("input.json", input));
        let path = file.as_ref().map(TempFile::arg);
        let stdin = match &path {
            Some(path) => {
                args.extend(["--input", path]);
                ""
            }
            None => input,
        };
        let out = self.ok(&args, stdin);
        let line = single_line(&out);
        let json: Vec<serde_json::Value> = serde_json::from_str(line)
            .unwrap_or_else(|e| panic!("eval printed no JSON array ({e}): {out}"));
        assert_eq!(json.len(), 3, "eval printed {line}");
        assert!(
            json.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)),
            "eval printed {line}"
        );
        // Parsed with the standard library, which rounds correctly, to see every printed bit.
        let printed: Vec<f64> = line[1..line.len() - 1]
            .split(',')
            .map(|x| x.trim().parse().expect("a number"))
            .collect();
        let expected = match engine {
            Engine::Interpreter => eval_interpreted(&self.model, equation, mode, input),
            Engine::Kernel => eval_compiled(&self.model, equation, mode, input),
        }
        .unwrap_or_else(|e| panic!("the input is valid: {e}"));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&printed),
            bits(&expected.flat()),
            "eval {equation} {mode} by {engine:?} printed {line}, in-process {expected:?}"
        );
        Vector3::from_column_slice(&printed)
    }
}

/// The text of output that must be exactly one line.
fn single_line(out: &str) -> &str {
    match out.strip_suffix('\n') {
        Some(line) if !line.contains('\n') => line,
        _ => panic!("expected one line, got {out:?}"),
    }
}

/// What is wrong with a run that had to reject bad input, if anything: it must end with exit
/// status 2, print nothing on standard output and exactly one line on standard error that
/// carries every one of `words`, and not panic.
fn rejection_problem(run: &Run, words: &[&str]) -> Option<String> {
    let lines = run.stderr.lines().count();
    let problem = if run.stderr.contains("panicked") {
        "it panicked".to_owned()
    } else if run.code != Some(2) {
        format!("exit status {:?}, not 2", run.code)
    } else if !run.stdout.is_empty() {
        "it printed on standard output".to_owned()
    } else if lines != 1 || !run.stderr.ends_with('\n') {
        format!("{lines} lines on standard error, not one")
    } else if let Some(word) = words.iter().find(|w| !run.stderr.contains(*w)) {
        format!("the message does not say `{word}`")
    } else {
        return None;
    };
    Some(format!("{problem}: {run:?}"))
}

/// Runs every case and fails with the list of those that were not rejected properly.
fn assert_rejected(subject: &Subject, cases: &[BadInput]) {
    let wrong: Vec<String> = cases
        .iter()
        .filter_map(|case| {
            let args: Vec<&str> = case.args.iter().map(String::as_str).collect();
            let words: Vec<&str> = case.words.iter().map(String::as_str).collect();
            rejection_problem(&subject.run(&args, &case.stdin), &words)
                .map(|p| format!("{}: {p}", case.what))
        })
        .collect();
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// A run that must be rejected.
struct BadInput {
    /// What is wrong with it.
    what: &'static str,
    args: Vec<String>,
    stdin: String,
    /// Words the one line on standard error must carry.
    words: Vec<String>,
}

impl BadInput {
    fn new(what: &'static str, args: &[&str], stdin: &str, words: &[&str]) -> Self {
        let owned = |texts: &[&str]| texts.iter().map(|t| t.to_string()).collect();
        BadInput {
            what,
            args: owned(args),
            stdin: stdin.to_owned(),
            words: owned(words),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Inputs as JSON.

/// A JSON object of inputs.
type Object = serde_json::Map<String, serde_json::Value>;

fn vector(v: &Vector3<f64>) -> serde_json::Value {
    json!([v.x, v.y, v.z])
}

/// The object of exactly `names`, each taken from the scenario, the angular velocities of the
/// model (not their derivatives) scaled by `lambda`.
fn scenario_object(model: &Model, names: &[String], s: &Scenario, lambda: f64) -> Object {
    names
        .iter()
        .map(|name| {
            let angular = model
                .symbols
                .vector_by_name(name)
                .is_some_and(|v| model.symbols.vector(v).angular);
            let scale = if angular { lambda } else { 1.0 };
            let value = s.inputs().get(name).unwrap_or_else(|| panic!("no {name}"));
            (name.clone(), vector(&(value * scale)))
        })
        .collect()
}

/// [`scenario_object`] as JSON text.
fn scenario_input(model: &Model, names: &[String], s: &Scenario, lambda: f64) -> String {
    serde_json::Value::Object(scenario_object(model, names, s, lambda)).to_string()
}

/// A valid input of the paper's eq7 under the general mode, with `edit` applied to it.
fn eq7_input(edit: impl FnOnce(&mut Object)) -> String {
    let names = Subject::paper().inputs("eq7", "general");
    let s = paper_scenario(false, &mut StdRng::seed_from_u64(1));
    let mut object = scenario_object(&Model::paper(), &names, &s, 1.0);
    edit(&mut object);
    serde_json::Value::Object(object).to_string()
}

/// Names written as in SPEC section 3's table, separated by spaces.
fn name_set(text: &str) -> BTreeSet<String> {
    text.split_whitespace().map(String::from).collect()
}

// ---------------------------------------------------------------------------------------------
// Reading `show`.

/// What `show` printed: the grouped form and the canonical terms.
struct Shown {
    grouped: String,
    terms: Vec<String>,
}

/// Splits `show`'s output, checking its layout: a header `EQ [MODE] title`, `= grouped form`,
/// `terms: N` (with what the mode neglects), then the N canonical terms indented.
fn read_show(text: &str, equation: &str, mode: &str) -> Shown {
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines.len() >= 3, "show printed {text}");
    assert!(
        lines[0].starts_with(&format!("{equation} [{mode}]")),
        "{text}"
    );
    let grouped = lines[1]
        .strip_prefix("= ")
        .expect("the grouped form")
        .to_owned();
    let count: usize = lines[2]
        .strip_prefix("terms: ")
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no term count in {text}"));
    let terms: Vec<String> = lines[3..]
        .iter()
        .map(|l| l.strip_prefix("  ").expect("an indented term").to_owned())
        .collect();
    assert_eq!(terms.len(), count, "{text}");
    Shown { grouped, terms }
}

/// Why `line` (Unicode or ASCII) shows an unexpanded derivative, if it does. A derivative of a
/// group has the shape of a call, `d0(`, `d̃₀(`, `d(…)/dt`: in a word of the line `(` may only
/// come first. A bare operator (`d/dt`, `d̃₀` on its own) is the other shape.
fn derivative_of_group(line: &str) -> Option<String> {
    // The letters of `d/dt` and `d̃_…`, the combining tilde, and super- and subscript digits.
    let is_operator_part = |c: char| {
        matches!(c, 'd' | 't' | '/' | '_' | '\u{303}')
            || ('\u{2070}'..='\u{209f}').contains(&c)
            || c == '\u{b2}'
            || c == '\u{b3}'
            || c == '\u{b9}'
    };
    line.split_whitespace().find_map(|word| {
        let body = word.trim_start_matches('(');
        let operator =
            body.starts_with('d') && body.trim_end_matches(')').chars().all(is_operator_part);
        (body.contains('(') || body.contains(")/") || operator)
            .then(|| format!("`{word}` in {line}"))
    })
}

/// The `\frac{numerator}{denominator}` of a LaTeX line, braces matched.
fn latex_fracs(line: &str) -> Vec<(String, String)> {
    let group = |s: &str| -> Option<(String, usize)> {
        let mut depth = 0;
        for (i, c) in s.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 1 => return Some((s[1..i].to_owned(), i + 1)),
                '}' => depth -= 1,
                _ if depth == 0 => return None,
                _ => {}
            }
        }
        None
    };
    line.match_indices("\\frac")
        .filter_map(|(at, frac)| {
            let rest = &line[at + frac.len()..];
            let (numerator, used) = group(rest)?;
            let (denominator, _) = group(&rest[used..])?;
            Some((numerator, denominator))
        })
        .collect()
}

/// The derivatives of a LaTeX line (fractions over `dt`), or why one of them is not the
/// derivative of a single symbol: its numerator must be the operator and one `\bar` symbol.
fn latex_derivatives(line: &str) -> Result<usize, String> {
    let derivatives: Vec<String> = latex_fracs(line)
        .into_iter()
        .filter(|(_, den)| den.starts_with("dt"))
        .map(|(num, _)| num)
        .collect();
    for num in &derivatives {
        let single = num.matches("\\bar").count() == 1
            && ["\\left", "\\times", "\\cdot", "+", "-"]
                .iter()
                .all(|op| !num.contains(op));
        if !single || !(num.starts_with("\\tilde d") || num.starts_with('d')) {
            return Err(format!("the derivative of `{num}` in {line}"));
        }
    }
    let inside: usize = derivatives
        .iter()
        .map(|n| n.matches("\\tilde").count())
        .sum();
    if line.matches("\\tilde").count() != inside {
        return Err(format!(
            "a local derivative outside a fraction over dt in {line}"
        ));
    }
    Ok(derivatives.len())
}

/// The names of an ASCII line (not the cross product ` x `), and whether one is immediately
/// applied to `(`.
fn ascii_words(line: &str) -> (Vec<&str>, bool) {
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let words = line
        .split(|c: char| !is_ident(c))
        .filter(|w| w.starts_with(|c: char| c.is_ascii_alphabetic()) && *w != "x")
        .collect();
    let call = line
        .char_indices()
        .any(|(i, c)| c == '(' && line[..i].ends_with(is_ident));
    (words, call)
}

/// Why an ASCII line shows an unexpanded derivative, if it does: a call (`d0(`, `d[A](`), or a
/// name that is not `known` (`dA_p_CM`, the derivative of a composite).
fn ascii_problem(line: &str, known: impl Fn(&str) -> bool) -> Option<String> {
    let (words, call) = ascii_words(line);
    if call || line.contains('[') {
        return Some(format!("a call in {line}"));
    }
    let unknown = words.into_iter().find(|w| !known(w))?;
    Some(format!("`{unknown}` is no input of the form, in {line}"))
}

/// Checks `show EQ --mode M` of `subject` in every format: the layout, the same terms in each,
/// and no unexpanded derivative in any. In ASCII every name must be one of the form's inputs
/// (in the grouped form, or a composite the display folds back): a derivative of a sum or a
/// product would show as a name that is no input. Returns the ASCII canonical terms.
fn check_show(subject: &Subject, equation: &str, mode: &str) -> Vec<String> {
    let model = &subject.model;
    let inputs: BTreeSet<String> = subject.inputs(equation, mode).into_iter().collect();
    let composites: BTreeSet<&str> = model.composites.iter().map(|c| c.name.as_str()).collect();
    let shown = |format: &str| {
        let text = subject.ok(&["show", equation, "--mode", mode, "--format", format], "");
        read_show(&text, equation, mode)
    };
    let (unicode, ascii, latex) = (shown("unicode"), shown("ascii"), shown("latex"));
    let context = format!("show {equation} --mode {mode}");
    assert_eq!(unicode.terms.len(), ascii.terms.len(), "{context}");
    assert_eq!(latex.terms.len(), ascii.terms.len(), "{context}");

    let known = |word: &str| inputs.contains(word) || composites.contains(word);
    assert_eq!(ascii_problem(&ascii.grouped, known), None, "{context}");
    for term in &ascii.terms {
        assert_eq!(
            ascii_problem(term, |w| inputs.contains(w)),
            None,
            "{context}"
        );
    }
    for line in std::iter::once(&unicode.grouped).chain(&unicode.terms) {
        assert_eq!(derivative_of_group(line), None, "{context}");
    }
    assert_eq!(derivative_of_group(&ascii.grouped), None, "{context}");
    latex_derivatives(&latex.grouped).unwrap_or_else(|e| panic!("{context}: {e}"));

    // Term by term, every format shows the same number of derivatives.
    for ((u, a), l) in unicode.terms.iter().zip(&ascii.terms).zip(&latex.terms) {
        let (words, _) = ascii_words(a);
        let in_ascii = words
            .iter()
            .filter(|w| matches!(model.symbols.letter_by_name(w), Some(Ok(l)) if l.order() > 0))
            .count();
        let in_unicode = u.matches('\u{303}').count() + u.matches("/dt").count();
        let in_latex = latex_derivatives(l).unwrap_or_else(|e| panic!("{context}: {e}"));
        assert_eq!(
            (in_unicode, in_latex),
            (in_ascii, in_ascii),
            "{context}: {u} | {a} | {l}"
        );
    }
    ascii.terms
}

/// The checks above must be able to fail: each catches the shapes an unexpanded derivative
/// would take in its format, and passes the forms `show` prints.
#[test]
fn the_checks_of_show_catch_unexpanded_derivatives() {
    let known = |w: &str| ["Omega", "w1", "d0_Omega", "p_CM", "v0"].contains(&w);
    for line in [
        "d0(Omega x w1)",
        "d0 (Omega x w1)",
        "dA_p_CM",
        "dd[A](p_CM)",
    ] {
        assert!(ascii_problem(line, known).is_some(), "{line}");
    }
    assert_eq!(
        ascii_problem("d0_Omega x p_CM + 2 Omega x (w1 x p_CM)", known),
        None
    );

    for line in [
        "d̃₀(Ω × w₁)",
        "d̃₀ (Ω × w₁)",
        "d̃₀² (p_CM)",
        "d(p_CM)/dt",
        "d/dt (p_CM)",
    ] {
        assert!(derivative_of_group(line).is_some(), "{line}");
    }
    let fine = "d̃₀²p_OO1 + 2 (Ω + w₁) × d̃₁p_O1M − d²v₀/dt² + Ω × (Ω × p_CM)";
    assert_eq!(derivative_of_group(fine), None);

    for line in [
        "\\frac{\\tilde d_0 \\left(\\bar\\Omega \\times \\bar w_1\\right)}{dt}",
        "\\frac{\\tilde d_0}{dt} \\left(\\bar p_{CM}\\right)",
        "\\frac{d}{dt} \\bar p_{CM}",
        "\\tilde d_0 \\bar p_{CM}",
    ] {
        assert!(latex_derivatives(line).is_err(), "{line}");
    }
    let fine = "\\frac{\\tilde d_0^2 \\bar p_{OO1}}{dt^2} + \\frac{1}{2} \\frac{d \\bar v_0}{dt}";
    assert_eq!(latex_derivatives(fine), Ok(2));
}

/// The degree of an ASCII canonical term in the model's angular velocities (not their
/// derivatives).
fn angular_degree(model: &Model, term: &str) -> usize {
    ascii_words(term)
        .0
        .iter()
        .filter(|w| {
            model
                .symbols
                .vector_by_name(w)
                .is_some_and(|v| model.symbols.vector(v).angular)
        })
        .count()
}

// ---------------------------------------------------------------------------------------------
// The paper's model.

#[test]
fn list_names_every_equation_with_its_modes() {
    let out = Subject::paper().ok(&["list"], "");
    let rows: Vec<Vec<&str>> = out.lines().map(|l| l.split('\t').collect()).collect();
    let names: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(
        names,
        [&EQUATIONS[..], &DYNAMICS[..], &TENSORS[..]].concat(),
        "{out}"
    );
    for row in &rows {
        assert_eq!(row.get(1), Some(&"general,fixed,limited"), "{out}");
        assert!(row.get(2).is_some_and(|title| !title.is_empty()), "{out}");
    }
}

#[test]
fn show_prints_every_equation_and_mode_expanded_in_every_format() {
    let paper = Subject::paper();
    for equation in EQUATIONS {
        for mode in MODES {
            check_show(&paper, equation, mode);
        }
    }
    // The defaults: mode general, format unicode.
    assert_eq!(
        paper.ok(&["show", "eq7"], ""),
        paper.ok(
            &["show", "eq7", "--mode", "general", "--format", "unicode"],
            ""
        )
    );
}

/// The limited mode applies to the fully expanded form: no product of two angular velocities is
/// left in any term (in general there are such terms, so the check can fail).
#[test]
fn show_eq21_limited_keeps_no_product_of_angular_velocities() {
    let paper = Subject::paper();
    let degree = |mode| -> Vec<usize> {
        let terms = check_show(&paper, "eq21", mode);
        terms
            .iter()
            .map(|t| angular_degree(&paper.model, t))
            .collect()
    };
    let limited = degree("limited");
    assert!(limited.iter().all(|&d| d <= 1), "{limited:?}");
    assert!(degree("general").contains(&2));
    let text = paper.ok(&["show", "eq21", "--mode", "limited"], "");
    assert!(text.contains("(the mode neglects "), "{text}");
}

/// The inputs of SPEC section 3's table for the general mode.
const GENERAL_INPUTS: [(&str, &str); 3] = [
    (
        "eq7",
        "Omega d0_Omega w1 d1_w1 p_CO1 p_O1M d1_p_O1M d1d1_p_O1M",
    ),
    (
        "eq21",
        "Omega d0_Omega w1 w2 w3 w4 d1_w1 d2_w2 d3_w3 d4_w4 \
         p_OO1 d0_p_OO1 d0d0_p_OO1 p_O1O2 p_O2O3 p_O3O4 p_O4j",
    ),
    (
        "eq31",
        "dA_v0 p_OC d0_p_OC d0d0_p_OC p_CO1 Omega d0_Omega w1 d1_w1 p_O1j d1_p_O1j d1d1_p_O1j",
    ),
];

fn general_inputs(equation: &str) -> BTreeSet<String> {
    let (_, inputs) = GENERAL_INPUTS
        .iter()
        .find(|(e, _)| *e == equation)
        .expect("one of the paper's equations");
    name_set(inputs)
}

#[test]
fn inputs_of_the_general_mode_are_those_of_the_spec() {
    let paper = Subject::paper();
    for equation in EQUATIONS {
        let names: BTreeSet<String> = paper.inputs(equation, "general").into_iter().collect();
        assert_eq!(names, general_inputs(equation), "{equation}");
    }
    assert_eq!(
        paper.ok(&["inputs", "eq7"], ""),
        paper.ok(&["inputs", "eq7", "--mode", "general"], "")
    );
}

/// In the fixed mode no joint turns and nothing moves in its home frame but the platform itself:
/// the inputs are the general ones less every joint rate and every local derivative of a
/// manipulator vector, or of the vectors to the system's centre of mass.
#[test]
fn inputs_of_the_fixed_mode_leave_out_what_the_still_manipulator_zeroes() {
    let zeroed = name_set(
        "w1 w2 w3 w4 d1_w1 d2_w2 d3_w3 d4_w4 d1_p_O1M d1d1_p_O1M d1_p_O1j d1d1_p_O1j \
         d0_p_OO1 d0d0_p_OO1 d0_p_OC d0d0_p_OC",
    );
    let paper = Subject::paper();
    for equation in EQUATIONS {
        let names: BTreeSet<String> = paper.inputs(equation, "fixed").into_iter().collect();
        let expected: BTreeSet<String> = general_inputs(equation)
            .difference(&zeroed)
            .cloned()
            .collect();
        assert_eq!(names, expected, "{equation}");
    }
}

/// The limited mode drops terms, not assumptions, so it takes the general inputs, except an
/// input that only appears in dropped terms. That happens in eq21: every vector after O1 is
/// fixed in its link, so a joint rate wk enters only through Ω × wk and wk × (… × p), of
/// degree two; eq21's limited form takes no w1..w4 (but still their derivatives).
#[test]
fn inputs_of_the_limited_mode_are_the_general_ones_less_degree_two_only_inputs() {
    let paper = Subject::paper();
    for equation in EQUATIONS {
        let names: BTreeSet<String> = paper.inputs(equation, "limited").into_iter().collect();
        let general = general_inputs(equation);
        let missing: Vec<&String> = general.difference(&names).collect();
        println!("{equation} limited takes {names:?}; of the general inputs it lacks {missing:?}");
        assert!(names.is_subset(&general), "{equation}: {names:?}");
        let expected_missing: &[&str] = match equation {
            "eq21" => &["w1", "w2", "w3", "w4"],
            _ => &[],
        };
        assert_eq!(missing, expected_missing, "{equation}");
    }
}

/// The interpreter from standard input and from a file, and the compiled kernel, against the
/// truth.
#[test]
fn eval_of_general_and_fixed_equals_the_truth() {
    let paper = Subject::paper();
    let mut rng = StdRng::seed_from_u64(6);
    for (equation, truth) in TRUTHS {
        for mode in ["general", "fixed"] {
            let names = paper.inputs(equation, mode);
            for _ in 0..STATES {
                let s = paper_scenario(mode == "fixed", &mut rng);
                let input = scenario_input(&paper.model, &names, &s, 1.0);
                let eval = |engine, source| paper.eval(engine, equation, mode, &input, source);
                let interpreted = eval(Engine::Interpreter, Source::Stdin);
                let from_file = eval(Engine::Interpreter, Source::File);
                assert_eq!(interpreted, from_file, "{equation} {mode}");
                for (engine, v) in [
                    (Engine::Interpreter, interpreted),
                    (Engine::Kernel, eval(Engine::Kernel, Source::Stdin)),
                ] {
                    let err = rel_err(&v, &truth(&s));
                    assert!(
                        err <= TOLERANCE,
                        "{equation} {mode} by {engine:?}: error {err:e}"
                    );
                }
            }
        }
    }
}

/// With the angular velocities scaled by λ the general result is f(λ) = c0 + c1 λ + c2 λ²; the
/// limited one must be c0 + c1 = f(0) + (f(1) − f(−1)) / 2, every value from the binary, and
/// f(1) the truth.
#[test]
fn eval_of_limited_is_the_first_order_part_of_general() {
    let paper = Subject::paper();
    let mut rng = StdRng::seed_from_u64(7);
    for (equation, truth) in TRUTHS {
        let general = paper.inputs(equation, "general");
        let limited = paper.inputs(equation, "limited");
        for state in 0..STATES {
            let s = paper_scenario(false, &mut rng);
            let source = [Source::Stdin, Source::File][state % 2];
            let f = |lambda| {
                let input = scenario_input(&paper.model, &general, &s, lambda);
                paper.eval(Engine::Interpreter, equation, "general", &input, source)
            };
            let (f0, f1, fm1) = (f(0.0), f(1.0), f(-1.0));
            assert!(rel_err(&f1, &truth(&s)) <= TOLERANCE, "{equation} general");
            let input = scenario_input(&paper.model, &limited, &s, 1.0);
            let first_order = f0 + (f1 - fm1) / 2.0;
            for engine in [Engine::Interpreter, Engine::Kernel] {
                let got = paper.eval(engine, equation, "limited", &input, source);
                let err = rel_err(&got, &first_order);
                assert!(
                    err <= TOLERANCE,
                    "{equation} limited by {engine:?}: error {err:e}"
                );
            }
        }
    }
}

#[test]
#[rustfmt::skip]
fn bad_input_is_rejected_with_one_line_that_names_it() {
    let valid = eq7_input(|_| {});
    let with = |name: &str, value: serde_json::Value| eq7_input(|m| { m.insert(name.to_owned(), value); });
    let without = |name: &str| eq7_input(|m| { m.remove(name); });
    let eval = ["eval", "eq7", "--interpret"];
    let missing = TempFile::unique_path("missing.json").display().to_string();
    let syntax_file = TempFile::new("syntax.dtl", "frame A;\nframe B in A turns w\nvector p fixed in B;\n");
    let frame_file = TempFile::new("frame.dtl", "frame A;\nvector p fixed in B;\n");
    let (syntax, frame) = (syntax_file.arg(), frame_file.arg());
    let cases = [
        BadInput::new("malformed JSON", &eval, "{\"Omega\": [1, 2, 3]", &["malformed JSON"]),
        BadInput::new("empty input", &eval, "", &["malformed JSON"]),
        BadInput::new("two values", &eval, &format!("{valid} {{}}"), &["malformed JSON"]),
        BadInput::new("an array", &eval, "[[1, 2, 3]]", &["JSON object"]),
        BadInput::new("a number", &eval, "42", &["JSON object"]),
        BadInput::new("a missing input", &eval, &without("d1_w1"), &["missing", "`d1_w1`"]),
        BadInput::new("an unknown input", &eval, &with("p_XY", json!([0, 0, 0])), &["unknown input", "`p_XY`"]),
        BadInput::new("a name given twice", &eval, &valid.replacen('{', "{\"Omega\": [5, 5, 5], ", 1), &["`Omega`", "twice"]),
        BadInput::new("a vector of 2", &eval, &with("Omega", json!([1, 2])), &["`Omega`", "3 components"]),
        BadInput::new("a vector of 4", &eval, &with("p_CO1", json!([1, 2, 3, 4])), &["`p_CO1`", "3 components"]),
        BadInput::new("a string for a number", &eval, &with("w1", json!([1, "2", 3])), &["`w1`", "number"]),
        BadInput::new("null for a number", &eval, &with("w1", json!([1, null, 3])), &["`w1`", "number"]),
        BadInput::new("a scalar for a vector", &eval, &with("Omega", json!(1.5)), &["`Omega`", "vector"]),
        BadInput::new("an unknown equation to eval", &["eval", "eq99", "--interpret"], &valid, &["unknown equation", "`eq99`"]),
        BadInput::new("an unknown equation to show", &["show", "eq99"], "", &["`eq99`"]),
        BadInput::new("an unknown equation to inputs", &["inputs", "eq99"], "", &["`eq99`"]),
        BadInput::new("an unknown mode to eval", &["eval", "eq7", "--mode", "x", "--interpret"], &valid, &["unknown mode", "`x`"]),
        BadInput::new("an unknown mode to show", &["show", "eq7", "--mode", "x"], "", &["`x`"]),
        BadInput::new("an unknown mode to inputs", &["inputs", "eq7", "--mode", "x"], "", &["`x`"]),
        BadInput::new("a missing --input file", &["eval", "eq7", "--interpret", "--input", &missing], "", &["cannot read input", &missing]),
        BadInput::new("a missing --model file", &["--model", &missing, "list"], "", &["cannot read model", &missing]),
        BadInput::new("a model with a syntax error", &["--model", &syntax, "list"], "", &[&format!("{syntax}:3:1: "), "expected `;`"]),
        BadInput::new("a model with an unknown frame", &["--model", &frame, "list"], "", &[&format!("{frame}:2:19: "), "unknown frame `B`"]),
    ];
    assert_rejected(&Subject::paper(), &cases);
}

/// JSON has no infinity, so `1e999` is either rejected by the JSON parser ("number out of
/// range") or read as an infinity that the input check rejects ("not a finite number").
#[test]
fn a_non_finite_number_is_rejected() {
    let paper = Subject::paper();
    for number in ["1e999", "-1e999"] {
        let input = eq7_input(|m| {
            m.insert("Omega".into(), json!([12345.0, 0, 0]));
        })
        .replace("12345.0", number);
        let run = paper.run(&["eval", "eq7", "--interpret"], &input);
        assert_eq!(rejection_problem(&run, &[]), None, "{number}");
        let named = ["finite", "out of range"]
            .iter()
            .any(|w| run.stderr.contains(w));
        assert!(named, "{number}: {}", run.stderr);
    }
}

/// Usage errors (found while reading the arguments) are bad input too: SPEC section 6 asks for
/// exit status 2 and one line on standard error, as for every other.
#[test]
#[rustfmt::skip]
fn usage_errors_are_rejected_with_one_line_too() {
    let cases = [
        BadInput::new("an unknown format", &["show", "eq7", "--format", "html"], "", &["html"]),
        BadInput::new("an unknown subcommand", &["frobnicate"], "", &["frobnicate"]),
        BadInput::new("a missing equation", &["show"], "", &["EQUATION"]),
    ];
    assert_rejected(&Subject::paper(), &cases);
}

/// Finite inputs whose result overflows: neither engine may pass off a non-finite result as a
/// JSON array (`[null, null, null]`) with success.
#[test]
fn a_result_that_overflows_is_an_error() {
    let big = eq7_input(|m| {
        m.insert("Omega".into(), json!([1e200, 1e200, -1e200]));
    });
    for args in [&["eval", "eq7", "--interpret"][..], &["eval", "eq7"]] {
        let run = Subject::paper().run(args, &big);
        let clean = !run.stderr.contains("panicked") && run.stdout.is_empty();
        assert!(
            clean && run.code.is_some_and(|c| c != 0) && run.stderr.lines().count() == 1,
            "{args:?}: {run:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// A model of our own.

/// A two-link arm on a base that turns in the inertial frame and slides in it.
const ARM: &str = "\
// A two-link arm on a turning, sliding base.
/// The inertial frame.
frame A;
/// The base, turning in A.
frame B in A turns W;
/// The first link, turning on the base.
frame L1 in B turns q1;
/// The second link, turning on the first.
frame L2 in L1 turns q2;
/// From the shoulder to the elbow, and from the elbow to the tip.
vector r1 fixed in L1;
vector r2 fixed in L2;
/// From a point of A to the shoulder, which slides in the base.
vector s moves in B;
/// A gain.
scalar k;
/// From the point of A to the tip.
let tip = s + r1 + r2;
/// The links do not turn.
mode still { zero q1, q2; }
/// The angular velocities are small.
mode slow { small W, q1, q2 degree 2; }
/// The acceleration of the tip, seen from A.
derive acc = dd[A](tip);
/// Half the gain times the velocity of the elbow seen from A, plus the forearm.
derive mix = k * d[A](r1) / 2 + r2;
";

/// Random trajectories of the arm, the links frozen on their parents if `still`.
fn arm_scenario(still: bool, rng: &mut StdRng) -> Scenario {
    let frames = [
        FrameSpec::root("A"),
        FrameSpec::child("B", 0, "W"),
        FrameSpec::child("L1", 1, "q1"),
        FrameSpec::child("L2", 2, "q2"),
    ];
    let vectors = [
        VectorSpec::new("r1", 2, false),
        VectorSpec::new("r2", 3, false),
        VectorSpec::new("s", 1, true),
    ];
    let frozen: &[usize] = if still { &[2, 3] } else { &[] };
    Scenario::random(&frames, &vectors, frozen, rng)
}

#[test]
fn a_model_of_our_own_lists_shows_and_names_its_inputs() {
    let arm = Subject::from_text(ARM);
    assert_eq!(
        arm.ok(&["list"], ""),
        "acc\tgeneral,still,slow\tThe acceleration of the tip, seen from A.\n\
         mix\tgeneral,still,slow\tHalf the gain times the velocity of the elbow seen from A, \
         plus the forearm.\n"
    );

    for equation in ["acc", "mix"] {
        for mode in ["general", "still", "slow"] {
            let terms = check_show(&arm, equation, mode);
            if mode == "slow" {
                let degrees: Vec<usize> = terms
                    .iter()
                    .map(|t| angular_degree(&arm.model, t))
                    .collect();
                assert!(
                    degrees.iter().all(|&d| d <= 1),
                    "{equation} slow: {terms:?}"
                );
            }
        }
    }

    let inputs =
        |equation, mode| -> BTreeSet<String> { arm.inputs(equation, mode).into_iter().collect() };
    let general = name_set("W dB_W q1 dL1_q1 q2 dL2_q2 r1 r2 s dB_s dBdB_s");
    assert_eq!(inputs("acc", "general"), general);
    assert_eq!(
        inputs("acc", "still"),
        &general - &name_set("q1 dL1_q1 q2 dL2_q2")
    );
    // r1 and r2 are fixed in the links, so q1 and q2 enter acc only at degree two.
    assert_eq!(inputs("acc", "slow"), &general - &name_set("q1 q2"));
    assert_eq!(inputs("mix", "general"), name_set("W q1 r1 r2 k"));
}

#[test]
fn a_model_of_our_own_evaluates_to_the_truth() {
    let arm = Subject::from_text(ARM);
    let mut rng = StdRng::seed_from_u64(8);
    for state in 0..STATES {
        let source = [Source::Stdin, Source::File][state % 2];
        for (mode, still) in [("general", false), ("still", true)] {
            let s = arm_scenario(still, &mut rng);
            let input = scenario_input(&arm.model, &arm.inputs("acc", mode), &s, 1.0);
            let got = arm.eval(Engine::Interpreter, "acc", mode, &input, source);
            let truth: Vector3<f64> = ["s", "r1", "r2"]
                .iter()
                .map(|v| s.world_derivative(v, 2))
                .sum();
            let err = rel_err(&got, &truth);
            assert!(err <= TOLERANCE, "acc {mode}: relative error {err:e}");
        }
        // A scalar input, k, a number among the vectors.
        let s = arm_scenario(false, &mut rng);
        let k: f64 = rng.random_range(-2.0..2.0);
        let mut object = scenario_object(
            &arm.model,
            &["W", "q1", "r1", "r2"].map(String::from),
            &s,
            1.0,
        );
        object.insert("k".into(), json!(k));
        let input = serde_json::Value::Object(object).to_string();
        let got = arm.eval(Engine::Interpreter, "mix", "general", &input, source);
        let truth = s.world_derivative("r1", 1) * (k / 2.0) + s.inputs()["r2"];
        let err = rel_err(&got, &truth);
        assert!(err <= TOLERANCE, "mix: relative error {err:e}");
    }
}

#[test]
#[rustfmt::skip]
fn a_model_of_our_own_rejects_bad_input() {
    let no_k = json!({"W": [0, 0, 1], "q1": [0, 0, 1], "r1": [1, 0, 0], "r2": [1, 0, 0]});
    let mut vector_k = no_k.clone();
    vector_k["k"] = json!([1, 2, 3]);
    let (no_k, vector_k) = (no_k.to_string(), vector_k.to_string());
    let eval = ["eval", "mix", "--interpret"];
    let cases = [
        BadInput::new("a vector for a scalar", &eval, &vector_k, &["`k`", "number"]),
        BadInput::new("a missing scalar", &eval, &no_k, &["missing", "`k`"]),
        BadInput::new("no compiled kernel", &["eval", "mix"], &vector_k, &["compiled kernels", "--interpret"]),
        BadInput::new("the paper's equation", &["show", "eq7"], "", &["`eq7`", "acc, mix"]),
        BadInput::new("the paper's mode", &["inputs", "acc", "--mode", "fixed"], "", &["`fixed`"]),
    ];
    assert_rejected(&Subject::from_text(ARM), &cases);
}

/// A derivation past a limit given on the command line stops with an error that names the
/// limit and the option that raises it; with the option raised, the same command succeeds and
/// prints what it prints without it. The limits hold for every command that derives.
#[test]
fn derivation_limits_are_options_of_the_command_line() {
    let paper = Subject::paper();
    let show = paper.run(&["show", "eq21"], "");
    assert_eq!(show.code, Some(0), "{show:?}");
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &["show", "eq21", "--term-limit", "20"],
            &["term limit", "20", "--term-limit"],
        ),
        (
            &["--work-limit", "100", "show", "eq21"],
            &["work limit", "100", "--work-limit"],
        ),
        (
            &["audit", "--term-limit", "20"],
            &["term limit", "--term-limit"],
        ),
        (
            &["explain", "eq21", "--work-limit", "100"],
            &["work limit", "--work-limit"],
        ),
        (
            &["emit", "eq21", "--counts", "--term-limit", "20"],
            &["term limit", "--term-limit"],
        ),
    ];
    for (args, words) in cases {
        let run = paper.run(args, "");
        if let Some(problem) = rejection_problem(&run, words) {
            panic!("{args:?}: {problem}");
        }
    }
    let raised = paper.run(
        &[
            "show",
            "eq21",
            "--term-limit",
            "100000",
            "--work-limit",
            "100000000",
        ],
        "",
    );
    assert_eq!(raised.code, Some(0), "{raised:?}");
    assert_eq!(raised.stdout, show.stdout);
}

/// A reader that stops early (`dtilde show eq24 | head`) closes the pipe: the binary ends with
/// success and says nothing, where `print!` panicked with a backtrace on standard error.
#[test]
fn a_closed_standard_output_is_no_error() {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_dtilde"))
        .args(["show", "eq24", "--mode", "general"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let mut stdout = child.stdout.take().expect("standard output is piped");
    // The form is 260 KiB, more than a pipe holds, so the write is under way when it closes.
    let mut first = [0u8; 16];
    stdout.read_exact(&mut first).expect("the first bytes");
    drop(stdout);
    let out = child.wait_with_output().expect("the binary ends");
    let stderr = String::from_utf8(out.stderr).expect("standard error is UTF-8");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert_eq!(stderr, "");
}

// ---------------------------------------------------------------------------------------------
// Texts and messages.

/// A spherical joint between two links: in mode `fixed` nothing moves, and its quantities take
/// no inputs.
const SPHERICAL: &str = "frame A;\nframe 0 in A fixed;\n\
    frame c in 0 spherical s { origin o_s; rpy [0.2, 0, 0]; }\n\
    vector o_s = [0.1, 0, 0] fixed in 0;\nscalar m_b = 1;\nvector c_b = [0, 0, 0] fixed in 0;\n\
    tensor I_b = [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]] fixed in 0;\nscalar m_c = 2;\n\
    vector c_c = [0.1, 0.2, 0] fixed in c;\n\
    tensor I_c = [[0.1, 0.01, 0], [0.01, 0.12, 0], [0, 0, 0.13]] fixed in c;\n\
    body b in 0 { mass m_b; at c_b; inertia I_b; }\n\
    body c in c { mass m_c; at o_s + c_c; inertia I_c; }\nmode fixed { zero w_s; }\n";

/// An input given to a quantity that takes none is named, and so is the empty list, where the
/// message listed nothing after "takes:".
#[test]
fn an_input_of_a_quantity_that_takes_none_is_named_so() {
    // `R_s`, of the model's state, is left unread in a mode that reads nothing; a name of no
    // input is an error that says the quantity takes none.
    let rotation = r#"{"R_s": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}"#;
    let subject = Subject::from_text(SPHERICAL);
    subject.ok(&["eval", "tau", "--mode", "fixed"], rotation);
    let run = subject.run(&["eval", "tau", "--mode", "fixed"], r#"{"R_t": 1}"#);
    if let Some(problem) = rejection_problem(
        &run,
        &["unknown input `R_t`", "this quantity takes no inputs"],
    ) {
        panic!("{problem}");
    }
}

/// A mode named by a Rust keyword makes kernels whose names are not the keyword: `e_type`,
/// `ETypeState`.
#[test]
fn emit_in_a_mode_named_by_a_keyword() {
    let model = "frame A;\nframe B in A turns W;\nvector p fixed in B;\nmode type { zero W; }\n\
                 derive e = dd[A](p);\n";
    let out = Subject::from_text(model).ok(&["emit", "e", "--mode", "type"], "");
    assert!(out.contains("pub fn e_type"), "{out}");
    assert!(out.contains("pub struct ETypeState"), "{out}");
}

/// A tensor-valued quantity: the derivative of a tensor fixed in a turning frame.
const TENSOR_MODEL: &str = "frame A;\nframe 0 in A turns W;\nframe 1 in 0 turns u;\n\
    vector p moves in 1;\ntensor I fixed in 1;\nderive e = d[A](I);\n";

/// `show --format ascii` prints ASCII only: the line that says what a tensor's form means
/// (its columns X e1, X e2, X e3), and a jointed model's projections on the joints' axes.
#[test]
fn show_in_ascii_is_ascii() {
    let tensor = Subject::from_text(TENSOR_MODEL);
    let out = tensor.ok(&["show", "e", "--format", "ascii"], "");
    assert!(out.contains("its columns are X e1, X e2, X e3"), "{out}");
    assert!(out.is_ascii(), "{out}");
    let unicode = tensor.ok(&["show", "e"], "");
    assert!(
        unicode.contains("its columns are X e₁, X e₂, X e₃"),
        "{unicode}"
    );
    let jointed = Subject::from_text(SPHERICAL);
    for quantity in ["tau", "bias", "mass_matrix"] {
        let out = jointed.ok(&["show", quantity, "--format", "ascii"], "");
        assert!(out.is_ascii(), "{quantity}: {out}");
        assert!(out.contains("e_x . ("), "{quantity}: {out}");
    }
}

/// `diff` and `import` take their models as arguments: `--model` is an error that says so,
/// whatever the file holds, where it was read and its errors reported as theirs.
#[test]
fn model_is_rejected_by_the_commands_it_does_not_apply_to() {
    // An empty file, no model at all: what it holds is not what the commands are about.
    let empty = Subject {
        model: Model::paper(),
        file: Some(TempFile::new("empty.dtl", "")),
    };
    let cases = [
        BadInput::new(
            "diff with --model",
            &[
                "diff",
                "symbolic/models/paper.dtl",
                "symbolic/models/paper.dtl",
            ],
            "",
            &[
                "`--model` does not apply to `diff`",
                "its two models as arguments",
            ],
        ),
        BadInput::new(
            "import with --model",
            &["import", "tests/fixtures/urdf/arm7.urdf"],
            "",
            &["`--model` does not apply to `import`"],
        ),
    ];
    assert_rejected(&empty, &cases);
}

/// The help names no fixed list of equations: every command takes any equation `dtilde list`
/// names, the paper's or a model file's.
#[test]
fn the_help_of_a_command_that_takes_an_equation_names_none_in_particular() {
    for command in ["show", "explain", "inputs", "eval", "emit"] {
        let help = Subject::paper().ok(&[command, "--help"], "");
        assert!(!help.contains("`eq7`, `eq21`, `eq31`"), "{command}: {help}");
        assert!(help.contains("`dtilde list`"), "{command}: {help}");
    }
}
