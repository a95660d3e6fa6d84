//! `dtilde explain`: the derivation of an equation as numbered steps.

use super::CliError;
use dtilde_symbolic::explain::explain as derive_steps;
use dtilde_symbolic::{Format, Model, Renderer};

/// `dtilde explain`: the heading `show` prints, then each step's rule and the expression after
/// it; the last expression is the form `show` prints.
pub fn explain(
    model: &Model,
    equation: &str,
    mode: &str,
    format: Format,
) -> Result<String, CliError> {
    if model.is_joint_space(equation) {
        return Err(joint_space(model, equation));
    }
    let explanation = derive_steps(model, equation, mode).map_err(CliError::new)?;
    let r = Renderer::new(model, format);
    let mut out = super::heading(model, &explanation.equation, &explanation.mode)?;
    for (i, step) in explanation.steps.iter().enumerate() {
        let equals = if i == 0 { "" } else { "= " };
        out.push_str(&format!("({}) {}\n", i + 1, step.describe(&r)));
        // A sum over bodies a body a line, aligned under the first.
        for (k, line) in step.expression_lines(&r).iter().enumerate() {
            let lead = if k == 0 { equals } else { "  " };
            let lead = if i == 0 && k > 0 { "" } else { lead };
            out.push_str(&format!("    {lead}{line}\n"));
        }
    }
    Ok(out)
}

/// `tau`, `bias` and `mass_matrix` are projections of the vector equations `tau_J` on the joints'
/// axes, not derivations of their own: the error names the equations to explain instead.
fn joint_space(model: &Model, quantity: &str) -> CliError {
    let mut equations: Vec<&str> = model
        .joints()
        .map(|j| {
            j.entries
                .iter()
                .filter_map(|e| e.equation.as_deref())
                .collect()
        })
        .unwrap_or_default();
    equations.dedup();
    CliError(format!(
        "`{quantity}` is a joint-space quantity, projected from the vector equations of the \
         joints (one per entry of tau) on their axes; explain one of those: {}",
        equations.join(", ")
    ))
}
