//! The joint-space quantities of a jointed model (SPEC section 9) in `show`, `inputs` and
//! `eval`: `tau`, `mass_matrix` and `bias`, each entry an axis · a derived vector form.

use super::CliError;
use dtilde_symbolic::joints::coordinates::{self, Numeric, Shape};
use dtilde_symbolic::joints::JointForms;
use dtilde_symbolic::{Format, Model, Renderer, VPoly, Value};
use std::collections::BTreeMap;

/// A joint-space value: an array (`tau`, `bias`) or a matrix as rows (`mass_matrix`).
#[derive(Debug, Clone, PartialEq)]
pub enum JointValue {
    /// One number per generalised coordinate.
    Array(Vec<f64>),
    /// n rows of n numbers.
    Matrix(Vec<Vec<f64>>),
}

impl JointValue {
    /// Every number, a matrix row by row.
    pub fn flat(&self) -> Vec<f64> {
        match self {
            JointValue::Array(v) => v.clone(),
            JointValue::Matrix(rows) => rows.iter().flatten().copied().collect(),
        }
    }

    /// As JSON with full precision: an array, or an array of rows.
    pub fn json(&self) -> String {
        match self {
            JointValue::Array(v) => serde_json::Value::from(v.clone()).to_string(),
            JointValue::Matrix(rows) => serde_json::Value::from(rows.clone()).to_string(),
        }
    }
}

fn forms(model: &Model, mode: &str) -> Result<JointForms, CliError> {
    model.joint_forms(mode).map_err(CliError::new)
}

/// The forms one quantity needs, and their axes.
fn parts<'f>(
    forms: &'f JointForms,
    quantity: &str,
) -> Vec<&'f (dtilde_symbolic::symbols::Letter, VPoly)> {
    match quantity {
        "tau" => forms.tau.iter().collect(),
        "bias" => forms.bias.iter().collect(),
        _ => forms.mass_matrix.iter().flatten().collect(),
    }
}

/// The input names of a quantity, with their shapes.
fn input_shapes(
    model: &Model,
    forms: &JointForms,
    quantity: &str,
) -> Result<Vec<(String, Shape)>, CliError> {
    let joints = model.joints().map_err(CliError::new)?;
    let parts = parts(forms, quantity);
    let f: Vec<&VPoly> = parts.iter().map(|(_, f)| f).collect();
    let axes: Vec<_> = parts.iter().map(|(a, _)| *a).collect();
    Ok(coordinates::input_names(model, joints, &f, &axes))
}

/// `dtilde inputs tau`: the names of the state, as a JSON array.
pub fn inputs(model: &Model, quantity: &str, mode: &str) -> Result<String, CliError> {
    let forms = forms(model, mode)?;
    let names: Vec<String> = input_shapes(model, &forms, quantity)?
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    Ok(format!("{}\n", serde_json::Value::from(names)))
}

/// `dtilde show tau`: each entry, what it projects and its form's terms.
pub fn show(model: &Model, quantity: &str, mode: &str, format: Format) -> Result<String, CliError> {
    let joints = model.joints().map_err(CliError::new)?;
    let forms = forms(model, mode)?;
    let r = Renderer::new(model, format);
    let title = match quantity {
        "tau" => "the generalised forces: the base's first, then one per moving joint",
        "bias" if format == Format::Ascii => {
            "the bias forces h(q, qd): tau with every acceleration zero"
        }
        "bias" => "the bias forces h(q, q̇): tau with every acceleration zero",
        _ => "the mass matrix M(q): the coefficients of the accelerations in tau (the upper triangle; the lower is its mirror)",
    };
    let mut out = format!("{quantity} [{mode}] {title}\n");
    let dot = match format {
        Format::Latex => " \\cdot ",
        Format::Ascii => " . ",
        _ => " · ",
    };
    let entry = |out: &mut String, label: String, axis, form: &VPoly| {
        out.push_str(&format!(
            "{label} = {}{dot}({})\n",
            r.letter(axis),
            r.display(form)
        ));
        out.push_str(&format!("  terms: {}\n", form.len()));
    };
    match quantity {
        "mass_matrix" => {
            for (i, row) in forms.mass_matrix.iter().enumerate() {
                for (k, (axis, form)) in row.iter().enumerate() {
                    let j = i + k;
                    let label = format!(
                        "M[{}, {}] ({}, {})",
                        i, j, joints.entries[i].label, joints.entries[j].label
                    );
                    entry(&mut out, label, *axis, form);
                }
            }
        }
        _ => {
            let list = if quantity == "tau" {
                &forms.tau
            } else {
                &forms.bias
            };
            for (i, ((axis, form), e)) in list.iter().zip(&joints.entries).enumerate() {
                let from = e.equation.as_deref().unwrap_or("nothing outboard");
                entry(
                    &mut out,
                    format!("{quantity}[{i}] ({}, of {from})", e.label),
                    *axis,
                    form,
                );
            }
        }
    }
    Ok(out)
}

/// Every input name of the model's state: each scalar coordinate's q, q̇ and q̈, and what the
/// general mode's τ reads besides (a floating base's rates, the rotations).
fn state_names(
    model: &Model,
    joints: &dtilde_symbolic::joints::Joints,
    mode: &str,
    forms_of_mode: &JointForms,
) -> Result<std::collections::BTreeSet<String>, CliError> {
    let mut names: std::collections::BTreeSet<String> = joints
        .entries
        .iter()
        .filter(|e| {
            matches!(
                e.acceleration,
                dtilde_symbolic::joints::Acceleration::Scalar(_)
            )
        })
        .flat_map(|e| dtilde_symbolic::joints::coordinate_names(&e.label))
        .collect();
    // The general mode's forms are those at hand where it is the mode asked for.
    let general;
    let general_forms = if mode == "general" {
        forms_of_mode
    } else {
        general = forms(model, "general")?;
        &general
    };
    for (name, _) in input_shapes(model, general_forms, "tau")? {
        names.insert(name);
    }
    Ok(names)
}

/// `dtilde eval tau`: the quantity on a state given as one JSON object, by the interpreter.
pub fn eval(model: &Model, quantity: &str, mode: &str, text: &str) -> Result<JointValue, CliError> {
    let joints = model.joints().map_err(CliError::new)?;
    let forms = forms(model, mode)?;
    let shapes = input_shapes(model, &forms, quantity)?;
    let rotations = joints.rotation_names();
    let rotation_refs: Vec<&str> = rotations.iter().map(String::as_str).collect();
    let named = super::parse_inputs_with(text, &rotation_refs)?;
    let expected: Vec<&str> = shapes.iter().map(|(n, _)| n.as_str()).collect();
    // One state serves every quantity: a name of the model's state that this quantity does not
    // read (a rate, for the mass matrix) is left unread; any other name is an error.
    let unread: Vec<&String> = named
        .keys()
        .filter(|n| !expected.contains(&n.as_str()))
        .collect();
    if !unread.is_empty() {
        let state = state_names(model, joints, mode, &forms)?;
        if let Some(name) = unread.into_iter().find(|n| !state.contains(*n)) {
            let takes = if expected.is_empty() {
                format!("this quantity takes no inputs in mode `{mode}`")
            } else {
                format!("this quantity takes: {}", expected.join(", "))
            };
            return Err(CliError(format!("unknown input `{name}` ({takes})")));
        }
    }
    for (name, shape) in &shapes {
        let ok = match (named.get(name), shape) {
            (None, _) => return Err(CliError(format!("missing input `{name}`"))),
            (Some(Value::Scalar(_)), Shape::Scalar) | (Some(Value::Vector(_)), Shape::Vector) => {
                true
            }
            (Some(Value::Tensor(_)), Shape::Matrix) => true,
            _ => false,
        };
        if !ok {
            let what = match shape {
                Shape::Scalar => "a number",
                Shape::Vector => "a vector [x, y, z]",
                Shape::Matrix => "a matrix, 3 rows [[x, y, z], ...]",
            };
            return Err(CliError(format!("input `{name}` must be {what}")));
        }
    }
    for name in &rotations {
        let Some(Value::Tensor(r)) = named.get(name) else {
            continue;
        };
        let m = nalgebra::Matrix3::from_fn(|i, j| r[i][j]);
        let error = (m * m.transpose() - nalgebra::Matrix3::identity())
            .abs()
            .max();
        if error > 1e-9 || m.determinant() < 0.0 {
            return Err(CliError(format!(
                "input `{name}`: a rotation must be orthonormal with determinant 1 (to within 1e-9)"
            )));
        }
    }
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
    let parts = parts(&forms, quantity);
    let f: Vec<&VPoly> = parts.iter().map(|(_, f)| f).collect();
    if f.iter().any(|form| !form.recips().is_empty()) {
        // The coordinates carry no reciprocals of sums of masses yet.
        return Err(CliError(format!(
            "`{quantity}` divides by a sum of masses (a `centre(...)` in a jointed model), which the joint coordinates do not evaluate yet"
        )));
    }
    let axes: Vec<_> = parts.iter().map(|(a, _)| *a).collect();
    let mut ar = Numeric {
        model,
        inputs: &named,
        missing: None,
    };
    let values = coordinates::values(&mut ar, model, joints, &f, &axes);
    let numbers: Vec<f64> = parts
        .iter()
        .map(|(a, form)| coordinates::project(&values, *a, form))
        .collect();
    let value = match quantity {
        "mass_matrix" => {
            let n = joints.entries.len();
            // The upper triangle, row by row, mirrored.
            let upper: Vec<(usize, usize)> =
                (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect();
            let at: BTreeMap<(usize, usize), f64> = upper.into_iter().zip(numbers).collect();
            let rows = (0..n)
                .map(|i| (0..n).map(|j| at[&(i.min(j), i.max(j))]).collect())
                .collect();
            JointValue::Matrix(rows)
        }
        _ => JointValue::Array(numbers),
    };
    super::all_finite(&value.flat())?;
    Ok(value)
}

/// The named inputs of a state, for callers that hold them already (tests, the report).
pub fn eval_named(
    model: &Model,
    quantity: &str,
    mode: &str,
    named: &BTreeMap<String, Value>,
) -> Result<JointValue, CliError> {
    let text = serde_json::Value::Object(
        named
            .iter()
            .map(|(k, v)| {
                let json = match v {
                    Value::Scalar(x) => serde_json::Value::from(*x),
                    Value::Vector(c) => serde_json::Value::from(c.to_vec()),
                    Value::Tensor(r) => serde_json::Value::from(
                        r.iter().map(|row| row.to_vec()).collect::<Vec<_>>(),
                    ),
                };
                (k.clone(), json)
            })
            .collect(),
    )
    .to_string();
    eval(model, quantity, mode, &text)
}
