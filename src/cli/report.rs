//! `dtilde report`: one static page showing every equation × mode, its mathematics in MathML.
//!
//! The page is XHTML (well-formed XML, namespaces declared), so that it reads the same as XML and
//! as HTML; it has no script and refers to nothing outside itself. Long sums are written as one
//! `<math>` element per item, so the browser can wrap a form between its terms (MathML Core has
//! no line breaking of its own). One element or item a line, so a snapshot diff stays readable.

use super::CliError;
use dtilde_codegen::{Kernel, OpCount, Options};
use dtilde_symbolic::arena::Node;
use dtilde_symbolic::audit::{self, Comparison, Finding, Note};
use dtilde_symbolic::explain::Tree;
use dtilde_symbolic::poly::Term;
use dtilde_symbolic::{ExprId, Format, Model, PrintedForm, Renderer, VPoly, Q};
use std::fmt::Write;
use std::path::Path;

const MATHML: &str = "http://www.w3.org/1998/Math/MathML";

// The ids of the page's own sections and figures. An equation's section is `EQ` and each of its
// modes' `EQ-MODE`, of identifiers, which have no `.`: so no equation can take one of these (an
// equation named `plots` had the plots' id, and `plot` in a mode `inertia` would have had the
// first figure's).
/// The section of plots.
pub(super) const PLOTS: &str = "report.plots";
/// The figure of the inertia tensor as the arm turns.
pub(super) const PLOT_INERTIA: &str = "report.plot-inertia";
/// The figure of what `limited` neglects.
pub(super) const PLOT_NEGLECTED: &str = "report.plot-neglected";
/// A jointed model's section of joint-space quantities.
const JOINT_SPACE: &str = "report.joint-space";

const STYLE: &str = "
body { font-family: 'DejaVu Sans', sans-serif; margin: 2em auto; max-width: 74em; \
padding: 0 1.5em; color: #1d1d1f; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.3em; margin-top: 2em; border-bottom: 1px solid #bbb; }
h3 { font-size: 1.05em; margin: 1.4em 0 0.4em; }
nav ul { columns: 3; }
math { font-size: 1.15em; font-family: 'STIX Two Math', 'Latin Modern Math', \
'DejaVu Math TeX Gyre', 'Cambria Math', math; }
.form { margin: 0.4em 0 0.6em 1em; padding: 0.2em 0; overflow-x: auto; overflow-y: hidden; }
.form math { margin-right: 0.25em; }
table.counts { border-collapse: collapse; margin: 0.3em 0 0.6em 1em; font-size: 0.92em; }
table.counts th, table.counts td { border: 1px solid #ccc; padding: 0.15em 0.6em; text-align: right; }
table.counts th { background: #f2f2f2; font-weight: normal; }
ol.terms { margin: 0.2em 0 0.4em 1em; columns: 2; column-gap: 3em; }
ol.terms li { margin: 0.1em 0; break-inside: avoid; }
details { margin: 0.2em 0 0.4em 1em; }
.audit { margin: 0.5em 0 0.5em 1em; padding: 0.1em 0.8em; border-left: 3px solid #ccc; }
.audit p { margin: 0.3em 0; }
p.differences { margin: 0.3em 0 0.3em 1em; line-height: 2.4; }
p.differences span { padding: 0.1em 0.35em; margin: 0 0.1em; border-radius: 0.2em; \
white-space: nowrap; }
.verdict { font-weight: bold; padding: 0 0.4em; border-radius: 0.2em; }
.matches { background: #d8f0d8; }
.differs { background: #f8dcd4; }
.ill-formed { background: #f5ecc6; }
.missing { background: #e4f4e4; }
.extra { background: #fbe6e0; }
.extra math { text-decoration: line-through; }
figure { margin: 1em 0 1.6em 1em; }
figure svg { display: block; max-width: 100%; height: auto; }
figcaption { font-size: 0.92em; max-width: 60em; margin-top: 0.4em; }
";

/// `dtilde report --out DIR`: writes the page of the model (the paper's, with its printed forms,
/// without `model`) to DIR/index.html and says where, its derivations within `limits`.
pub fn report(
    model: Option<&Path>,
    out: &Path,
    limits: super::LimitArgs,
) -> Result<String, CliError> {
    let model = limits.apply(match model {
        None => Model::paper_printed(),
        Some(_) => super::load_model(model)?,
    });
    // The directory first: a path that cannot be one fails before the page is computed.
    if out.exists() && !out.is_dir() {
        return Err(CliError(format!(
            "cannot write the report to {}: it is not a directory",
            out.display()
        )));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| CliError(format!("cannot create directory {}: {e}", out.display())))?;
    let html = page(&model)?;
    let path = out.join("index.html");
    std::fs::write(&path, html)
        .map_err(|e| CliError(format!("cannot write {}: {e}", path.display())))?;
    Ok(format!("wrote {}\n", path.display()))
}

/// The text that a page may contain as character data or an attribute value.
pub(super) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A `<math>` element around MathML content.
fn math(content: &str) -> String {
    format!("<math xmlns=\"{MATHML}\">{content}</math>")
}

/// The page of every equation × mode of `model`, with the audit of its printed forms.
pub fn page(model: &Model) -> Result<String, CliError> {
    let r = Renderer::new(model, Format::MathMl);
    let findings = audit::audit(model).map_err(CliError::new)?;
    let mut body = String::new();
    let mut nav = String::new();
    for eq in &model.equations {
        let title = eq.doc.first().map(String::as_str).unwrap_or("");
        // A sum over bodies has no tree of the step-by-step derivation: it is written as text.
        let quantity = if audit::has_mass_sum(model, eq.expr) {
            format!("<mtext>{}</mtext>", escape(&audit::written(model, eq.expr)))
        } else {
            Tree::from_arena_shown(model, eq.expr).render(&r, false)
        };
        let _ = writeln!(
            body,
            "<section id=\"{0}\">\n<h2>{0}: {1}</h2>",
            eq.name,
            escape(title)
        );
        for mode in &model.modes {
            let id = format!("{}-{}", eq.name, mode.name);
            let _ = writeln!(
                nav,
                "<li><a href=\"#{id}\">{} [{}]</a></li>",
                eq.name, mode.name
            );
            let printed: Vec<&Finding> = findings
                .iter()
                .filter(|f| {
                    let p = &model.printed[f.index];
                    p.equation == eq.name && p.mode == mode.name
                })
                .collect();
            body.push_str(&section(
                model,
                &r,
                (&eq.name, &mode.name),
                &quantity,
                &printed,
            )?);
        }
        body.push_str("</section>\n");
    }
    if model.joints.is_some() {
        let _ = writeln!(
            nav,
            "<li><a href=\"#{JOINT_SPACE}\">tau, mass_matrix, bias</a></li>"
        );
        body.push_str(&joint_space(model, &r)?);
    }
    let mut out = String::new();
    out.push_str("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n");
    out.push_str("<head>\n<meta charset=\"utf-8\"/>\n<title>dtilde report</title>\n");
    let _ = writeln!(out, "<style>{STYLE}</style>\n</head>\n<body>");
    out.push_str("<h1>dtilde: the derived forms of the model</h1>\n");
    out.push_str(
        "<p>Every equation under every mode: the form grouped for reading, its canonical terms, \
         their counts and the operation counts of its kernel, and the paper's printed forms \
         audited against it. Each form is computed from the model when the page is made.</p>\n",
    );
    let plots = super::plots::section(model)?;
    let _ = writeln!(
        out,
        "<nav>\n<ul>\n<li><a href=\"#{PLOTS}\">plots</a></li>\n{nav}</ul>\n</nav>\n{plots}{body}</body>\n</html>"
    );
    Ok(out)
}

/// A jointed model's joint-space quantities: each entry of `tau`, the axis it projects on and
/// the equation it projects, with its terms under every mode, and the mass matrix's.
fn joint_space(model: &Model, r: &Renderer<'_>) -> Result<String, CliError> {
    let joints = model.joints().map_err(CliError::new)?;
    let mut out = format!(
        "<section id=\"{JOINT_SPACE}\">\n<h2>tau, mass_matrix, bias: the joint space</h2>\n\
         <p>Each generalised force is an axis · a derived vector above (its equation); the mass \
         matrix is read off the coefficients of the accelerations, the bias is tau with every \
         acceleration zero.</p>\n<table>\n<tr><th>entry</th><th>projection</th>",
    );
    let forms = model.joint_forms_of_every_mode().map_err(CliError::new)?;
    for m in &model.modes {
        let _ = write!(
            out,
            "<th>terms of tau [{0}]</th><th>of bias [{0}]</th>",
            m.name
        );
    }
    out.push_str("</tr>\n");
    for (i, e) in joints.entries.iter().enumerate() {
        let projection = match &e.equation {
            Some(eq) => format!("{} · <a href=\"#{eq}\">{eq}</a>", math(&r.letter(e.axis))),
            None => "0 (nothing outboard)".into(),
        };
        let _ = write!(
            out,
            "<tr><td>{}</td><td>{projection}</td>",
            escape(&e.label)
        );
        for f in &forms {
            let _ = write!(
                out,
                "<td>{}</td><td>{}</td>",
                f.tau[i].1.len(),
                f.bias[i].1.len()
            );
        }
        out.push_str("</tr>\n");
    }
    let m_terms: usize = forms[0]
        .mass_matrix
        .iter()
        .flatten()
        .map(|(_, f)| f.len())
        .sum();
    let _ = writeln!(
        out,
        "</table>\n<p>The mass matrix ({0} × {0}, the same in every mode): {m_terms} terms in its upper triangle.</p>\n</section>",
        joints.entries.len()
    );
    Ok(out)
}

/// One equation under one mode.
fn section(
    model: &Model,
    r: &Renderer<'_>,
    (equation, mode): (&str, &str),
    quantity: &str,
    printed: &[&Finding],
) -> Result<String, CliError> {
    let d = model.derive(equation, mode).map_err(CliError::new)?;
    let kernel = Kernel::new(model, equation, mode).map_err(CliError::new)?;
    let mut out = format!("<section id=\"{equation}-{mode}\">\n<h3>{equation} [{mode}]</h3>\n");
    out.push_str(&form(r, Some(quantity), &r.display_items(d.form())));
    out.push_str(&counts(
        d.form().len(),
        d.applied.neglected.len(),
        kernel.emitted_count(),
        kernel.count(Options::NAIVE),
    ));
    out.push_str(&terms(r, d.form()));
    if !d.applied.neglected.is_empty() {
        let _ = writeln!(
            out,
            "<details>\n<summary>the {} terms the mode neglects</summary>",
            d.applied.neglected.len()
        );
        out.push_str(&terms(r, &d.applied.neglected));
        out.push_str("</details>\n");
    }
    for f in printed {
        out.push_str(&finding(model, r, f));
    }
    out.push_str("</section>\n");
    Ok(out)
}

/// `lhs = items` (or the items alone), one `<math>` an item so that the line can wrap between
/// terms.
fn form(r: &Renderer<'_>, lhs: Option<&str>, items: &[String]) -> String {
    let mut out = String::from("<p class=\"form\">\n");
    if let Some(lhs) = lhs {
        let _ = writeln!(out, "{}", math(&format!("{lhs}<mo>=</mo>")));
    }
    if items.is_empty() {
        let _ = writeln!(out, "{}", math(&r.display(&VPoly::zero())));
    }
    for item in items {
        let _ = writeln!(out, "{}", math(item));
    }
    out.push_str("</p>\n");
    out
}

/// The term and operation counts.
fn counts(terms: usize, neglected: usize, emitted: OpCount, naive: OpCount) -> String {
    let ops = |c: OpCount| format!("<td>{}</td><td>{}</td><td>{}</td>", c.mul, c.add, c.neg);
    format!(
        "<table class=\"counts\">\n\
         <tr><th>terms</th><th>neglected</th><th>kernel</th><th>mul</th><th>add</th><th>neg</th></tr>\n\
         <tr><td rowspan=\"2\">{terms}</td><td rowspan=\"2\">{neglected}</td><td>emitted</td>{}</tr>\n\
         <tr><td>naive</td>{}</tr>\n</table>\n",
        ops(emitted),
        ops(naive)
    )
}

/// The canonical terms of `p` as a numbered list, each in its own `<math>`.
fn terms(r: &Renderer<'_>, p: &VPoly) -> String {
    let mut out = String::from("<ol class=\"terms\">\n");
    for line in r.canonical_lines(p) {
        let _ = writeln!(out, "<li>{}</li>", math(&line));
    }
    out.push_str("</ol>\n");
    out
}

/// One printed form's audit: its verdict, the form as printed, and the terms by which it differs
/// from the derived form marked, those it lacks and those it has in excess.
fn finding(model: &Model, r: &Renderer<'_>, f: &Finding) -> String {
    let p = &model.printed[f.index];
    let verdict = f.verdict.as_str();
    let mut out = format!(
        "<div class=\"audit\">\n<p>printed {}: <span class=\"verdict {verdict}\">{verdict}</span>",
        escape(&p.label)
    );
    if let PrintedForm::IllFormed { reason, .. } = &p.form {
        let _ = write!(out, ", {}", escape(reason));
    }
    out.push_str("</p>\n");
    if let Some(c) = &f.comparison {
        if matches!(p.form, PrintedForm::IllFormed { .. }) {
            let reading = if c.matches { "matches" } else { "differs" };
            let _ = writeln!(out, "<p>its nearest reading {reading}:</p>");
        }
        out.push_str(&form(r, None, &printed_items(model, r, c.expr)));
        out.push_str(&differences(r, c));
    }
    out.push_str("</div>\n");
    out
}

/// A printed form as the items of its sum, as written. A sum over bodies, or a mass's reciprocal
/// outside the composites that name it, has no [`Tree`] (no step of a derivation takes one): a
/// summand with one is written as text, as an equation's own sum over bodies is, the others in
/// MathML, so that the page still wraps between them.
fn printed_items(model: &Model, r: &Renderer<'_>, id: ExprId) -> Vec<String> {
    if !untreed(model, id, true) {
        return Tree::from_arena_shown(model, id).render_items(r);
    }
    let mut items = Vec::new();
    summands(model, id, true, &mut items);
    items
        .iter()
        .enumerate()
        .map(|(i, &item)| {
            let body = if untreed(model, item, false) {
                format!("<mtext>{}</mtext>", escape(&audit::written(model, item)))
            } else {
                let t = Tree::from_arena_shown(model, item);
                t.render(r, matches!(t, Tree::Sum(_)))
            };
            if i == 0 {
                body
            } else {
                format!("<mo form=\"infix\">+</mo>{body}")
            }
        })
        .collect()
}

/// The summands of a sum, nested sums flattened (not those a composite names).
fn summands(model: &Model, id: ExprId, top: bool, out: &mut Vec<ExprId>) {
    let named = !top && model.composites.iter().any(|c| c.expr == id);
    match model.arena.node(id) {
        Node::Sum(items) if !named => {
            for &i in items {
                summands(model, i, false, out);
            }
        }
        _ => out.push(id),
    }
}

/// Whether an expression holds a sum over bodies or a reciprocal of masses outside the
/// composites [`Tree::from_arena`] names (`top`: the expression itself is not named).
fn untreed(model: &Model, id: ExprId, top: bool) -> bool {
    if !top && model.composites.iter().any(|c| c.expr == id) {
        return false;
    }
    match model.arena.node(id) {
        Node::MassSum { .. } | Node::Recip(_) | Node::Apply { .. } => true,
        Node::Sum(items) => items.iter().any(|&i| untreed(model, i, false)),
        Node::Mul(a, b) | Node::Cross(a, b) | Node::Dot(a, b) => {
            untreed(model, *a, false) || untreed(model, *b, false)
        }
        Node::Deriv { expr, .. } => untreed(model, *expr, false),
        Node::Letter(_) | Node::Scalar(_) | Node::Const(_) => false,
    }
}

/// Some canonical terms and their coefficients.
type Terms<'a> = Vec<(&'a Term, &'a Q)>;

/// The terms a printed form lacks and those it has in excess, each marked, as runs of terms
/// that wrap (an excess can be dozens of terms).
fn differences(r: &Renderer<'_>, c: &Comparison) -> String {
    let dropped = c.notes.iter().find_map(|n| match n {
        Note::KeepsTruncated { terms, .. } => Some(terms),
        _ => None,
    });
    let by_mode = |t: &Term| dropped.is_some_and(|p| p.terms.contains_key(t));
    let groups: [(&str, &str, Terms<'_>); 3] = [
        ("lacks", "missing", c.missing.terms.iter().collect()),
        (
            "has in excess",
            "extra",
            c.extra.terms.iter().filter(|(t, _)| !by_mode(t)).collect(),
        ),
        (
            "has in excess, terms the mode drops:",
            "extra",
            c.extra.terms.iter().filter(|(t, _)| by_mode(t)).collect(),
        ),
    ];
    let mut out = String::new();
    for (words, class, terms) in groups {
        if terms.is_empty() {
            continue;
        }
        let _ = writeln!(out, "<p class=\"differences\">{words}");
        for (t, q) in terms {
            let _ = writeln!(
                out,
                "<span class=\"{class}\">{}</span>",
                math(&r.term(t, q))
            );
        }
        out.push_str("</p>\n");
    }
    out
}
