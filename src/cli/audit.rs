//! `dtilde audit`: the printed forms of a model against the forms the engine derives, computed on
//! every run ([`dtilde_symbolic::audit`]), as text or as JSON.

use super::CliError;
use dtilde_symbolic::audit::{self, Comparison, Finding, Note, Verdict};
use dtilde_symbolic::{Format, Model, Renderer, VPoly};
use serde_json::{json, Value};
use std::path::Path;

/// How `audit` prints its findings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AuditFormat {
    /// One finding a block, one term a line.
    Text,
    /// An array of objects with the keys equation, mode, label, printed, derived, verdict,
    /// missing, extra, notes, reason and reading.
    Json,
}

/// `dtilde audit`: reads the model (the paper's, or `model`) together with the printed forms
/// (`printed`, or the paper's own when neither file is given) and audits them.
pub fn run(
    model: Option<&Path>,
    printed: Option<&Path>,
    format: AuditFormat,
    limits: super::LimitArgs,
) -> Result<String, CliError> {
    let model = limits.apply(load(model, printed)?);
    match format {
        AuditFormat::Text => text(&model),
        AuditFormat::Json => json(&model),
    }
}

/// The model and printed forms the arguments name, read together.
pub fn load(model: Option<&Path>, printed: Option<&Path>) -> Result<Model, CliError> {
    let read = |p: &Path, what: &str| {
        std::fs::read_to_string(p)
            .map_err(|e| CliError(format!("cannot read {what} {}: {e}", p.display())))
    };
    let mut sources = vec![match model {
        Some(p) => (p.display().to_string(), read(p, "model")?),
        None => ("paper.dtl".into(), dtilde_symbolic::PAPER_MODEL.into()),
    }];
    match (model, printed) {
        (_, Some(p)) => sources.push((p.display().to_string(), read(p, "printed forms")?)),
        (None, None) => sources.push((
            "paper_printed.dtl".into(),
            dtilde_symbolic::PAPER_PRINTED.into(),
        )),
        // A model file of one's own may state its printed forms itself.
        (Some(_), None) => {}
    }
    let texts: Vec<&str> = sources.iter().map(|(_, t)| t.as_str()).collect();
    let model =
        Model::parse_sources(&texts).map_err(|(i, e)| CliError(format!("{}:{e}", sources[i].0)))?;
    if model.printed.is_empty() {
        return Err(CliError(
            "the model states no printed form to audit: add `printed` items, or --printed FILE"
                .into(),
        ));
    }
    Ok(model)
}

/// The audit as text: a block per printed form, then the tally.
pub fn text(model: &Model) -> Result<String, CliError> {
    let findings = audit::audit(model).map_err(CliError::new)?;
    let r = Renderer::new(model, Format::Unicode);
    let mut out = String::new();
    for f in &findings {
        let p = &model.printed[f.index];
        out.push_str(&format!(
            "{}: {}",
            heading(model, f.index),
            f.verdict.as_str()
        ));
        if let dtilde_symbolic::PrintedForm::IllFormed { reason, .. } = &p.form {
            out.push_str(&format!(", {reason}"));
        }
        out.push('\n');
        if let Some(c) = &f.comparison {
            if f.verdict == Verdict::IllFormed {
                out.push_str(&format!("  read as {}\n", audit::written(model, c.expr)));
                out.push_str(&format!("  the reading {}\n", verdict(c).as_str()));
            }
            comparison_lines(model, &r, c, &mut out);
        }
    }
    out.push_str(&tally(&findings));
    Ok(out)
}

/// The lines of one comparison: each lacking and excess term, then the notes.
fn comparison_lines(model: &Model, r: &Renderer, c: &Comparison, out: &mut String) {
    let dropped = c.notes.iter().find_map(|n| match n {
        Note::KeepsTruncated { terms, .. } => Some(terms),
        _ => None,
    });
    for (t, q) in &c.missing.terms {
        out.push_str(&format!("  lacks {}\n", r.term(t, q)));
    }
    for (t, q) in &c.extra.terms {
        let mark = if dropped.is_some_and(|p| p.terms.contains_key(t)) {
            ", which the mode drops"
        } else {
            ""
        };
        out.push_str(&format!("  has in excess {}{mark}\n", r.term(t, q)));
    }
    for n in &c.notes {
        out.push_str(&format!("  {}\n", note(model, r, n, false)));
    }
}

/// `LABEL of EQUATION in MODE`, as the model states the printed form.
fn heading(model: &Model, index: usize) -> String {
    let p = &model.printed[index];
    format!("{} of {} in {}", p.label, p.equation, p.mode)
}

fn verdict(c: &Comparison) -> Verdict {
    if c.matches {
        Verdict::Matches
    } else {
        Verdict::Differs
    }
}

fn count(p: &VPoly) -> String {
    match p.len() {
        1 => "1 term".into(),
        n => format!("{n} terms"),
    }
}

/// A note as a sentence; `terms` adds the terms it names (the text output lists them above).
fn note(model: &Model, r: &Renderer, n: &Note, terms: bool) -> String {
    let listed = |p: &VPoly| {
        if terms {
            format!(": {}", r.canonical(p))
        } else {
            String::new()
        }
    };
    match n {
        Note::Unexpanded(ids) => {
            let written: Vec<String> = ids.iter().map(|&id| audit::written(model, id)).collect();
            format!(
                "it leaves {} unexpanded: compared after expansion",
                written.join(", ")
            )
        }
        Note::Vanish(atoms) => {
            let atoms: Vec<String> = atoms.iter().map(|&l| r.letter(l)).collect();
            format!(
                "it writes {}, which the mode makes zero: they and their terms vanish before the comparison",
                atoms.join(", ")
            )
        }
        Note::KeepsTruncated { terms, neglected } => format!(
            "it keeps {} the mode drops{} (the mode neglects {neglected})",
            count(terms),
            listed(terms)
        ),
        Note::DropsKept(p) => format!("it drops {} the mode keeps{}", count(p), listed(p)),
        Note::GeneralForm => "it is the general form: none of the mode's assumptions holds in it".into(),
        Note::Untruncated => "with the mode's zero assumptions it is the form before the mode's truncation: the truncation is not applied".into(),
        Note::Identity => "its canonical form differs from the derived one by an identity of three dimensions; the components agree".into(),
        Note::Common { difference, others } => {
            let others: Vec<String> = others.iter().map(|&i| heading(model, i)).collect();
            format!(
                "like {}, it differs from its derived form by {} over the terms the mode keeps (derived − printed): a vector common to every mass of a sum Σ mₖ pₖ × (…) drops out of it when Σ mₖ pₖ = 0",
                others.join(", "),
                r.canonical(difference)
            )
        }
    }
}

/// How many forms got each verdict, and their readings.
fn tally(findings: &[Finding]) -> String {
    let n = |v: Verdict| findings.iter().filter(|f| f.verdict == v).count();
    let readings: Vec<&Comparison> = findings
        .iter()
        .filter(|f| f.verdict == Verdict::IllFormed)
        .filter_map(|f| f.comparison.as_ref())
        .collect();
    let read_match = readings.iter().filter(|c| c.matches).count();
    format!(
        "{} printed forms: {} match, {} differ, {} ill-formed (of their readings, {} match, {} differ)\n",
        findings.len(),
        n(Verdict::Matches),
        n(Verdict::Differs),
        n(Verdict::IllFormed),
        read_match,
        readings.len() - read_match
    )
}

/// The audit as a JSON array, one object per printed form.
pub fn json(model: &Model) -> Result<String, CliError> {
    let findings = audit::audit(model).map_err(CliError::new)?;
    let r = Renderer::new(model, Format::Unicode);
    let rows: Vec<Value> = findings
        .iter()
        .map(|f| {
            let p = &model.printed[f.index];
            let compared = |c: &Comparison| {
                json!({
                    "printed": audit::written(model, c.expr),
                    "verdict": verdict(c).as_str(),
                    "missing": r.canonical_lines(&c.missing),
                    "extra": r.canonical_lines(&c.extra),
                    "notes": c.notes.iter().map(|n| note(model, &r, n, true)).collect::<Vec<_>>(),
                })
            };
            let mut row = json!({
                "equation": p.equation,
                "mode": p.mode,
                "label": p.label,
                "derived": r.display(f.derivation.form()),
                "verdict": f.verdict.as_str(),
                "printed": Value::Null,
                "missing": [],
                "extra": [],
                "notes": [],
                "reason": Value::Null,
                "reading": Value::Null,
            });
            match (&p.form, &f.comparison) {
                (dtilde_symbolic::PrintedForm::IllFormed { reason, .. }, reading) => {
                    row["reason"] = reason.as_str().into();
                    row["reading"] = reading.as_ref().map_or(Value::Null, compared);
                }
                (_, Some(c)) => {
                    let c = compared(c);
                    for key in ["printed", "missing", "extra", "notes"] {
                        row[key] = c[key].clone();
                    }
                }
                (_, None) => {}
            }
            row
        })
        .collect();
    let mut out = serde_json::to_string_pretty(&Value::Array(rows))
        .map_err(|e| CliError(format!("cannot write JSON: {e}")))?;
    out.push('\n');
    Ok(out)
}
