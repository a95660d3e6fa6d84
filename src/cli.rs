//! The commands of `dtilde`, each returning the text it prints.

mod audit;
mod diff;

use clap::{Parser, Subcommand};
use dtilde_symbolic::{Assignment, Format, Model, Renderer, Value};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::PathBuf;

mod explain;
mod import;
pub mod joints;
pub mod plots;
mod report;
pub use explain::explain;
pub use import::import;
pub use report::{page as report_page, report};

/// Symbolic dynamics of a mobile robot with a manipulator: inspect and evaluate derived terms.
#[derive(Debug, Parser)]
#[command(name = "dtilde", version)]
pub struct Cli {
    /// A model file to use instead of the paper's model (not with `diff`, which takes its two
    /// models as arguments, nor `import`, which writes one).
    #[arg(long, global = true, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The limits a derivation stops at.
    #[command(flatten)]
    pub limits: LimitArgs,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// One command of the CLI.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// A static HTML report of every equation × mode, its mathematics in MathML: DIR/index.html.
    Report {
        /// The directory to write index.html to.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// The derivation of an equation as numbered steps: each rule and the expression after it.
    Explain {
        /// The equation: any that `dtilde list` names.
        equation: String,
        /// The mode.
        #[arg(long, default_value = "general")]
        mode: String,
        /// The notation: unicode, ascii or latex.
        #[arg(long, default_value = "unicode")]
        format: Format,
    },
    /// The equations and their modes.
    List,
    /// An equation fully expanded and simplified under a mode.
    Show {
        /// The equation: any that `dtilde list` names.
        equation: String,
        /// The mode.
        #[arg(long, default_value = "general")]
        mode: String,
        /// The notation: unicode, ascii or latex.
        #[arg(long, default_value = "unicode")]
        format: Format,
    },
    /// The input names the equation's kernel takes under a mode, as a JSON array.
    Inputs {
        /// The equation: any that `dtilde list` names.
        equation: String,
        /// The mode.
        #[arg(long, default_value = "general")]
        mode: String,
    },
    /// Evaluates an equation on inputs given as one JSON object.
    Eval {
        /// The equation: any that `dtilde list` names.
        equation: String,
        /// The mode.
        #[arg(long, default_value = "general")]
        mode: String,
        /// The JSON file of inputs (standard input without it).
        #[arg(long, value_name = "FILE")]
        input: Option<PathBuf>,
        /// Evaluate the symbolic form instead of the compiled kernel (compiled kernels exist
        /// for the paper's model only: a model file needs this).
        #[arg(long)]
        interpret: bool,
    },
    /// The Rust source of an equation's kernel under a mode.
    Emit {
        /// The equation: any that `dtilde list` names.
        equation: String,
        /// The mode.
        #[arg(long, default_value = "general")]
        mode: String,
        /// The naive term-by-term form instead of the optimised one.
        #[arg(long)]
        naive: bool,
        /// Print the operation count as JSON instead of the source.
        #[arg(long)]
        counts: bool,
    },
    /// The printed forms (the paper's, or a model file's own) against the derived ones: the
    /// verdicts, the differing terms.
    Audit {
        /// text, or json: an array of objects (equation, printed, derived, verdict, missing, extra).
        #[arg(long, value_enum, default_value = "text")]
        format: audit::AuditFormat,
        /// Printed forms to read together with the model, instead of the paper's.
        #[arg(long, value_name = "FILE")]
        printed: Option<PathBuf>,
    },
    /// Two model files compared term by term: the derived terms that appear, vanish or change.
    Diff {
        /// The old model file.
        old: PathBuf,
        /// The new model file.
        new: PathBuf,
        /// One equation only (every equation of either model by default).
        equation: Option<String>,
        /// One mode only (every mode of either model by default).
        #[arg(long)]
        mode: Option<String>,
    },
    /// A URDF robot written as a jointed model file (docs/joints-language.md).
    Import {
        /// The URDF file.
        urdf: PathBuf,
        /// How the root link is attached to the world: fixed, planar or floating.
        #[arg(long, default_value = "planar")]
        base: String,
        /// The acceleration of gravity in the world frame, written as the model's `gravity`
        /// (such as 0,0,-9.81); without it tau has no gravity.
        #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
        gravity: Option<String>,
    },
}

/// The limits at which a derivation stops with an error naming the limit, for a model that
/// needs more than the defaults (a long chain of links, say).
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct LimitArgs {
    /// The most terms an intermediate form may have [default: 1000000].
    #[arg(long, global = true, value_name = "N")]
    pub term_limit: Option<usize>,
    /// The most units of work (pairs of terms multiplied, words rewritten) one derivation may
    /// do [default: 20000000].
    #[arg(long, global = true, value_name = "N")]
    pub work_limit: Option<u64>,
}

impl LimitArgs {
    /// `model` with the limits given on the command line, the others as they were.
    pub fn apply(&self, mut model: Model) -> Model {
        if let Some(n) = self.term_limit {
            model.limits.term_limit = n;
        }
        if let Some(n) = self.work_limit {
            model.limits.work_limit = n;
        }
        model
    }
}

/// An error of a command: one line that names the problem.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct CliError(pub String);

impl CliError {
    fn new(e: impl std::fmt::Display) -> Self {
        CliError(e.to_string())
    }
}

/// Loads the model the arguments name: a file, or the paper's.
pub fn load_model(path: Option<&std::path::Path>) -> Result<Model, CliError> {
    match path {
        None => Ok(Model::paper()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| CliError(format!("cannot read model {}: {e}", p.display())))?;
            Model::parse(&text).map_err(|e| CliError(format!("{}:{e}", p.display())))
        }
    }
}

/// The error of `--model` given to a command that takes no model file.
fn not_applicable(command: &str, why: &str) -> CliError {
    CliError(format!("`--model` does not apply to `{command}`: {why}"))
}

/// Runs one command and returns what it prints.
pub fn run(cli: &Cli) -> Result<String, CliError> {
    // The commands that read their models themselves, or none.
    match &cli.command {
        Command::Report { out } => return report(cli.model.as_deref(), out, cli.limits),
        Command::Audit { format, printed } => {
            return audit::run(
                cli.model.as_deref(),
                printed.as_deref(),
                *format,
                cli.limits,
            )
        }
        // Read and checked, the file would only fail a command that never uses it.
        Command::Diff { .. } if cli.model.is_some() => {
            return Err(not_applicable(
                "diff",
                "it takes its two models as arguments",
            ))
        }
        Command::Import { .. } if cli.model.is_some() => {
            return Err(not_applicable(
                "import",
                "it reads a URDF file and writes a model",
            ))
        }
        Command::Diff {
            old,
            new,
            equation,
            mode,
        } => return diff::run(old, new, equation.as_deref(), mode.as_deref(), cli.limits),
        Command::Import {
            urdf,
            base,
            gravity,
        } => return import(urdf, base, gravity.as_deref()),
        _ => {}
    }
    let model = cli.limits.apply(load_model(cli.model.as_deref())?);
    match &cli.command {
        Command::Report { .. }
        | Command::Audit { .. }
        | Command::Diff { .. }
        | Command::Import { .. } => unreachable!("each has returned above"),
        Command::Explain {
            equation,
            mode,
            format,
        } => explain(&model, equation, mode, *format),
        Command::List => Ok(list(&model)),
        Command::Show {
            equation,
            mode,
            format,
        } if model.is_joint_space(equation) => joints::show(&model, equation, mode, *format),
        Command::Show {
            equation,
            mode,
            format,
        } => show(&model, equation, mode, *format),
        Command::Inputs { equation, mode } if model.is_joint_space(equation) => {
            joints::inputs(&model, equation, mode)
        }
        Command::Inputs { equation, mode } => inputs(&model, equation, mode),
        Command::Eval {
            equation,
            mode,
            input,
            interpret,
        } => {
            let text = match input {
                Some(p) => std::fs::read_to_string(p)
                    .map_err(|e| CliError(format!("cannot read input {}: {e}", p.display())))?,
                None => {
                    let mut s = String::new();
                    std::io::stdin()
                        .read_to_string(&mut s)
                        .map_err(|e| CliError(format!("cannot read standard input: {e}")))?;
                    s
                }
            };
            if model.is_joint_space(equation) {
                // A jointed model file's kernels are generated at build time
                // (`kernels!(urdf = ...)`); here its forms are evaluated by the interpreter.
                let v = joints::eval(&model, equation, mode, &text)?;
                return Ok(format!("{}\n", v.json()));
            }
            let v = if *interpret {
                eval_interpreted(&model, equation, mode, &text)?
            } else if cli.model.is_some() {
                return Err(CliError(
                    "compiled kernels exist for the paper's model only: add --interpret to evaluate a model file".into(),
                ));
            } else {
                eval_compiled(&model, equation, mode, &text)?
            };
            Ok(format!("{}\n", finite(v)?.json()))
        }
        Command::Emit {
            equation,
            mode,
            naive,
            counts,
        } => emit(&model, equation, mode, *naive, *counts),
    }
}

/// `dtilde list`: every equation with its title and modes.
pub fn list(model: &Model) -> String {
    let modes: Vec<&str> = model.modes.iter().map(|m| m.name.as_str()).collect();
    let mut out = String::new();
    for eq in &model.equations {
        let title = eq.doc.first().map(String::as_str).unwrap_or("");
        out.push_str(&format!("{}\t{}\t{}\n", eq.name, modes.join(","), title));
    }
    if model.joints.is_some() {
        for (name, title) in [
            (
                "tau",
                "the generalised forces: the base's first, then one per moving joint",
            ),
            (
                "mass_matrix",
                "M(q): the coefficients of the accelerations in tau",
            ),
            ("bias", "h(q, q̇): tau with every acceleration zero"),
        ] {
            out.push_str(&format!("{name}\t{}\t{title}\n", modes.join(",")));
        }
    }
    out
}

/// The first line of `show` and `explain`: the equation, its mode and its title.
fn heading(model: &Model, equation: &str, mode: &str) -> Result<String, CliError> {
    let eq = model.equation(equation).map_err(CliError::new)?;
    let title = eq.doc.first().map(String::as_str).unwrap_or_default();
    Ok(format!("{} [{mode}] {title}\n", eq.name))
}

/// `dtilde show`: the expanded, simplified form, grouped, then every canonical term a line.
pub fn show(model: &Model, equation: &str, mode: &str, format: Format) -> Result<String, CliError> {
    let d = model.derive(equation, mode).map_err(CliError::new)?;
    let r = Renderer::new(model, format);
    let mut out = heading(model, &d.equation, &d.mode)?;
    let tensor = model
        .equation(equation)
        .is_ok_and(|e| e.shape == dtilde_symbolic::model::Shape::Tensor);
    if let Some(probe) = model.symbols.probe.filter(|_| tensor) {
        let columns = match format {
            Format::Ascii => "X e1, X e2, X e3",
            _ => "X e₁, X e₂, X e₃",
        };
        out.push_str(&format!(
            "a tensor X, shown as X {0} for any vector {0}: its columns are {columns}\n",
            r.letter(model.symbols.letter(probe, 0))
        ));
    }
    out.push_str(&format!("= {}\n", r.display(d.form())));
    out.push_str(&format!("terms: {}", d.form().len()));
    if !d.applied.neglected.is_empty() {
        out.push_str(&format!(
            " (the mode neglects {})",
            d.applied.neglected.len()
        ));
    }
    out.push('\n');
    for line in r.canonical_lines(d.form()) {
        out.push_str(&format!("  {line}\n"));
    }
    Ok(out)
}

/// `dtilde inputs`: the input names, as a JSON array.
pub fn inputs(model: &Model, equation: &str, mode: &str) -> Result<String, CliError> {
    let d = model.derive(equation, mode).map_err(CliError::new)?;
    let names = model.inputs(d.form());
    Ok(format!("{}\n", serde_json::Value::from(names)))
}

/// Parses `eval`'s input object: vectors as `[x, y, z]`, scalars as numbers, all finite.
pub fn parse_inputs(text: &str) -> Result<BTreeMap<String, Value>, CliError> {
    parse_inputs_with(text, &[])
}

/// Parses `eval`'s input object, with `rotations` the names of matrices that are rotations, not
/// symmetric tensors (a floating base's `base_R`).
pub fn parse_inputs_with(
    text: &str,
    rotations: &[&str],
) -> Result<BTreeMap<String, Value>, CliError> {
    let json: serde_json::Value =
        serde_json::from_str(text).map_err(|e| CliError(format!("malformed JSON input: {e}")))?;
    let serde_json::Value::Object(map) = json else {
        return Err(CliError(
            "the input must be one JSON object of name: value".into(),
        ));
    };
    // serde_json keeps the last of two values of a name; an input given twice is an error.
    if let Ok(Names(Some(name))) = serde_json::from_str(text) {
        return Err(CliError(format!("input `{name}` is given twice")));
    }
    let number = |name: &str, v: &serde_json::Value| -> Result<f64, CliError> {
        let x = v
            .as_f64()
            .ok_or_else(|| CliError(format!("input `{name}`: expected a number, found {v}")))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(CliError(format!(
                "input `{name}`: {v} is not a finite number"
            )))
        }
    };
    let mut out = BTreeMap::new();
    for (name, v) in &map {
        let value = match v {
            serde_json::Value::Array(items) if items.first().is_some_and(|r| r.is_array()) => {
                Value::Tensor(tensor(
                    name,
                    items,
                    &number,
                    !rotations.contains(&name.as_str()),
                )?)
            }
            serde_json::Value::Array(items) => {
                if items.len() != 3 {
                    return Err(CliError(format!(
                        "input `{name}`: a vector needs 3 components, found {}",
                        items.len()
                    )));
                }
                let mut c = [0.0; 3];
                for (slot, item) in c.iter_mut().zip(items) {
                    *slot = number(name, item)?;
                }
                Value::Vector(c)
            }
            _ => Value::Scalar(number(name, v)?),
        };
        out.insert(name.clone(), value);
    }
    Ok(out)
}

/// The first name that a JSON object gives twice, if any.
struct Names(Option<String>);

impl<'de> serde::Deserialize<'de> for Names {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Names;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Names, A::Error> {
                let mut seen = std::collections::BTreeSet::new();
                let mut twice = None;
                while let Some((name, serde::de::IgnoredAny)) = map.next_entry::<String, _>()? {
                    if !seen.insert(name.clone()) && twice.is_none() {
                        twice = Some(name);
                    }
                }
                Ok(Names(twice))
            }
        }
        d.deserialize_map(Visitor)
    }
}

/// A tensor input: 3 rows of 3 numbers, symmetric to within 1e-9 of its largest entry.
fn tensor(
    name: &str,
    rows: &[serde_json::Value],
    number: &dyn Fn(&str, &serde_json::Value) -> Result<f64, CliError>,
    symmetric: bool,
) -> Result<[[f64; 3]; 3], CliError> {
    let shape = || {
        CliError(format!(
            "input `{name}`: a tensor needs 3 rows of 3 numbers, [[x, y, z], [..], [..]]"
        ))
    };
    if rows.len() != 3 {
        return Err(shape());
    }
    let mut m = [[0.0; 3]; 3];
    for (row, value) in m.iter_mut().zip(rows) {
        let items = value
            .as_array()
            .filter(|r| r.len() == 3)
            .ok_or_else(shape)?;
        for (slot, item) in row.iter_mut().zip(items) {
            *slot = number(name, item)?;
        }
    }
    let largest = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    for (i, j) in [(0, 1), (0, 2), (1, 2)].into_iter().filter(|_| symmetric) {
        if (m[i][j] - m[j][i]).abs() > 1e-9 * largest {
            return Err(CliError(format!(
                "input `{name}`: a tensor must be symmetric, but entries ({i}, {j}) and ({j}, {i}) are {} and {}",
                m[i][j], m[j][i]
            )));
        }
    }
    Ok(m)
}

/// The value `eval` prints: a vector, or a tensor as its rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Evaluated {
    /// A vector quantity.
    Vector([f64; 3]),
    /// A tensor-valued quantity, row by row, in the common basis.
    Tensor([[f64; 3]; 3]),
}

impl Evaluated {
    /// The numbers, a tensor's row by row.
    pub fn flat(&self) -> Vec<f64> {
        match self {
            Evaluated::Vector(v) => v.to_vec(),
            Evaluated::Tensor(rows) => rows.iter().flatten().copied().collect(),
        }
    }

    /// As JSON with full precision (shortest round trip): an array, or an array of rows.
    pub fn json(&self) -> String {
        match self {
            Evaluated::Vector(v) => json_vector(*v),
            Evaluated::Tensor(rows) => {
                let rows: Vec<String> = rows.iter().map(|r| json_vector(*r)).collect();
                format!("[{}]", rows.join(","))
            }
        }
    }

    fn from_matrix(m: &nalgebra::Matrix3<f64>) -> Self {
        Evaluated::Tensor(std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])))
    }
}

/// `dtilde eval --interpret`: the symbolic form evaluated on the given inputs.
pub fn eval_interpreted(
    model: &Model,
    equation: &str,
    mode: &str,
    text: &str,
) -> Result<Evaluated, CliError> {
    let (d, _, assignment) = checked_inputs(model, equation, mode, text)?;
    let tensor = model
        .equation(equation)
        .is_ok_and(|e| e.shape == dtilde_symbolic::model::Shape::Tensor);
    match model.symbols.probe.filter(|_| tensor) {
        Some(probe) => {
            let u = model.symbols.letter(probe, 0);
            Ok(Evaluated::from_matrix(&assignment.eval_tensor(d.form(), u)))
        }
        None => {
            let v = assignment.eval(d.form());
            Ok(Evaluated::Vector([v.x, v.y, v.z]))
        }
    }
}

/// The derivation `eval` runs, its named inputs, and their assignment to the form's letters.
type Checked = (
    dtilde_symbolic::Derivation,
    BTreeMap<String, Value>,
    Assignment<f64>,
);

/// The derivation `eval` runs and its inputs, parsed and checked against the form: a missing,
/// unknown or misshapen input is named the same way by both engines.
fn checked_inputs(
    model: &Model,
    equation: &str,
    mode: &str,
    text: &str,
) -> Result<Checked, CliError> {
    let d = model.derive(equation, mode).map_err(CliError::new)?;
    let named = parse_inputs(text)?;
    for m in model.masses() {
        let name = &model.symbols.scalars[m.0 as usize].name;
        if let Some(Value::Scalar(x)) = named.get(name) {
            if *x <= 0.0 {
                return Err(CliError(format!(
                    "input `{name}`: a mass must be positive, found {x}"
                )));
            }
        }
    }
    let assignment = Assignment::for_form(model, d.form(), &named).map_err(CliError::new)?;
    Ok((d, named, assignment))
}

/// A vector as a JSON array with full precision (shortest round trip).
pub fn json_vector(v: [f64; 3]) -> String {
    serde_json::Value::from(v.to_vec()).to_string()
}

/// A result that overflowed is an error, not `null`s in the output.
fn finite(v: Evaluated) -> Result<Evaluated, CliError> {
    all_finite(&v.flat())?;
    Ok(v)
}

/// An error unless every number of a result is finite.
pub(crate) fn all_finite(numbers: &[f64]) -> Result<(), CliError> {
    if numbers.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(CliError(
            "the result is not finite: an input is too large for f64 arithmetic".into(),
        ))
    }
}

/// `dtilde eval` (compiled): the kernel of `dtilde-generated` on the given inputs.
pub fn eval_compiled(
    model: &Model,
    equation: &str,
    mode: &str,
    text: &str,
) -> Result<Evaluated, CliError> {
    let (d, named, _) = checked_inputs(model, equation, mode, text)?;
    let kernel = dtilde_generated::KERNELS
        .iter()
        .find(|k| k.equation == d.equation && k.mode == d.mode)
        .ok_or_else(|| CliError(format!("no compiled kernel for {equation} [{mode}]")))?;
    let vectors: Vec<nalgebra::Vector3<f64>> = kernel
        .vector_inputs
        .iter()
        .map(|n| match named.get(*n) {
            Some(Value::Vector(v)) => Ok(nalgebra::Vector3::from(*v)),
            _ => Err(CliError(format!("input `{n}` must be a vector [x, y, z]"))),
        })
        .collect::<Result<_, _>>()?;
    let scalars: Vec<f64> = kernel
        .scalar_inputs
        .iter()
        .map(|n| match named.get(*n) {
            Some(Value::Scalar(x)) => Ok(*x),
            _ => Err(CliError(format!("input `{n}` must be a number"))),
        })
        .collect::<Result<_, _>>()?;
    let tensors: Vec<nalgebra::Matrix3<f64>> = kernel
        .tensor_inputs
        .iter()
        .map(|n| match named.get(*n) {
            Some(Value::Tensor(rows)) => Ok(nalgebra::Matrix3::from_fn(|i, j| rows[i][j])),
            _ => Err(CliError(format!(
                "input `{n}` must be a tensor [[x, y, z], ...]"
            ))),
        })
        .collect::<Result<_, _>>()?;
    let v = (kernel.eval)(&vectors, &scalars, &tensors).ok_or_else(|| {
        CliError(format!(
            "the kernel of {equation} [{mode}] rejected its inputs"
        ))
    })?;
    Ok(match v {
        dtilde_generated::Output::Vector(v) => Evaluated::Vector([v.x, v.y, v.z]),
        dtilde_generated::Output::Tensor(m) => Evaluated::from_matrix(&m),
    })
}

/// `dtilde emit`: the kernel's Rust source, formatted, or its operation count as JSON.
pub fn emit(
    model: &Model,
    equation: &str,
    mode: &str,
    naive: bool,
    counts: bool,
) -> Result<String, CliError> {
    if model.is_joint_space(equation) {
        if naive && !counts {
            return Err(CliError(format!(
                "`--naive` emits the vector equations' naive source only; for `{equation}` it \
                 takes `--counts` (the naive form's operation count)"
            )));
        }
        let options = if naive {
            dtilde_codegen::Options::NAIVE
        } else {
            dtilde_codegen::Options::OPTIMISED
        };
        if counts {
            let c = dtilde_codegen::joints::joint_kernel_count(model, equation, mode, options)
                .map_err(CliError::new)?;
            return Ok(format!(
                "{}\n",
                serde_json::json!({"mul": c.mul, "add": c.add, "neg": c.neg, "trig": c.trig})
            ));
        }
        let (tokens, _) = dtilde_codegen::joints::joint_kernel(model, equation, mode, options)
            .map_err(CliError::new)?;
        return dtilde_codegen::pretty(tokens).map_err(CliError::new);
    }
    use dtilde_codegen::{emit, Kernel, Options};
    let k = Kernel::new(model, equation, mode).map_err(CliError::new)?;
    let options = if naive {
        Options::NAIVE
    } else {
        Options::OPTIMISED
    };
    if counts {
        let c = if naive {
            k.count(options)
        } else {
            k.emitted_count()
        };
        return Ok(format!(
            "{}\n",
            serde_json::json!({"mul": c.mul, "add": c.add, "neg": c.neg})
        ));
    }
    let (name, doc) = if naive {
        (
            format!("{}_naive", k.name),
            format!("The naive term-by-term form of `{}`.", k.name),
        )
    } else {
        (k.name.clone(), k.doc())
    };
    let mut tokens = emit::function(&k, &name, options, &doc);
    if !naive {
        if k.has_companion() {
            tokens.extend(emit::companion(&k));
        }
        tokens.extend(dtilde_codegen::state::state(&k));
        tokens.extend(dtilde_codegen::batch::batch(&k));
    }
    emit::pretty(tokens).map_err(CliError::new)
}
