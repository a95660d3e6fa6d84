//! `dtilde diff OLD NEW [EQ] [--mode M]`: two models compared term by term, per equation × mode,
//! so that a change to a mechanism reads as a change of physics: the derived terms that appear,
//! vanish or change coefficient. An equation that is a vector in one model and a tensor in the
//! other changes kind, which is said in one line for each mode: the terms of a vector and of a
//! tensor's X u have nothing to compare.
//!
//! The two models' letters are different integers (a letter is its symbol's declaration index),
//! so the old form is carried over into the new model's symbols first, by name: a symbol the new
//! model lacks, or a derivative of one whose home frame changed, joins them as a symbol of its
//! own. Both forms are then canonical over the same letters and compare term by term; equality is
//! still decided by components ([`dtilde_symbolic::equiv`]).

use super::CliError;
use dtilde_symbolic::model::Shape;
use dtilde_symbolic::poly::{Limits, SFactor, SPoly, Term};
use dtilde_symbolic::symbols::{
    Frame, FrameId, Letter, ScalarId, TensorId, TensorLetter, TensorSym, VectorId, VectorSym,
};
use dtilde_symbolic::{equiv, tensor, DeriveError, Format, Model, Renderer, VPoly, Q};
use std::collections::BTreeSet;
use std::path::Path;

/// `dtilde diff`: reads both model files and compares them.
pub fn run(
    old: &Path,
    new: &Path,
    equation: Option<&str>,
    mode: Option<&str>,
    limits: super::LimitArgs,
) -> Result<String, CliError> {
    let (old_model, new_model) = (limits.apply(read(old)?), limits.apply(read(new)?));
    let mut out = format!("--- {}\n+++ {}\n", old.display(), new.display());
    out.push_str(&diff(&old_model, &new_model, equation, mode)?);
    Ok(out)
}

fn read(path: &Path) -> Result<Model, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError(format!("cannot read model {}: {e}", path.display())))?;
    Model::parse(&text).map_err(|e| CliError(format!("{}:{e}", path.display())))
}

/// Names in the order of the old model, then those only the new one has.
fn union<'a>(
    old: impl Iterator<Item = &'a str>,
    new: impl Iterator<Item = &'a str>,
) -> Vec<&'a str> {
    let mut out: Vec<&str> = old.collect();
    for n in new {
        if !out.contains(&n) {
            out.push(n);
        }
    }
    out
}

/// The term-by-term comparison of every equation × mode (or the one asked for) of two models.
pub fn diff(
    old: &Model,
    new: &Model,
    equation: Option<&str>,
    mode: Option<&str>,
) -> Result<String, CliError> {
    let equations = union(
        old.equations.iter().map(|e| e.name.as_str()),
        new.equations.iter().map(|e| e.name.as_str()),
    );
    let modes = union(
        old.modes.iter().map(|m| m.name.as_str()),
        new.modes.iter().map(|m| m.name.as_str()),
    );
    let equations = pick(&equations, equation, "equation")?;
    let modes = pick(&modes, mode, "mode")?;
    let merged = Merged::new(old, new);
    let r = Renderer::new(&merged.model, Format::Unicode);
    let (mut out, mut changed, mut forms) = (String::new(), 0, 0);
    for eq in &equations {
        let kinds = match (kind(old, eq), kind(new, eq)) {
            (Some(was), Some(is)) if was != is => Some((was, is)),
            _ => None,
        };
        for m in &modes {
            if let Some((was, is)) = kinds {
                // Terms of a vector against a tensor's X u would compare nothing alike.
                let (a, b) = (form(old, eq, m)?, form(new, eq, m)?);
                let side = |p: Option<VPoly>| match p {
                    Some(p) => terms(p.len()),
                    None => format!("no mode `{m}`"),
                };
                forms += 1;
                changed += 1;
                out.push_str(&format!(
                    "{eq} [{m}]: changes kind, {was} in the old model ({}), {is} in the new ({})\n",
                    side(a),
                    side(b)
                ));
                continue;
            }
            let a = form(old, eq, m)?
                .map(|p| merged.carry(&p))
                .transpose()
                .map_err(CliError::new)?;
            let b = form(new, eq, m)?;
            if a.is_none() && b.is_none() {
                continue;
            }
            forms += 1;
            let limits = new.limits.fresh();
            let block = block(&r, a.as_ref(), b.as_ref(), &limits).map_err(CliError::new)?;
            changed += usize::from(!block.starts_with("unchanged"));
            out.push_str(&format!("{eq} [{m}]: {block}"));
        }
    }
    out.push_str(&format!("{changed} of {forms} forms changed\n"));
    Ok(out)
}

/// Every name, or the one asked for if either model has it.
fn pick(all: &[&str], asked: Option<&str>, what: &str) -> Result<Vec<String>, CliError> {
    match asked {
        None => Ok(all.iter().map(|&n| n.to_owned()).collect()),
        Some(a) if all.contains(&a) => Ok(vec![a.to_owned()]),
        Some(a) => Err(CliError(format!(
            "unknown {what} `{a}` (the models have: {})",
            all.join(", ")
        ))),
    }
}

/// What `eq` is in `model`, `a vector` or `a tensor`, if the model has it.
fn kind(model: &Model, eq: &str) -> Option<&'static str> {
    model.equation(eq).ok().map(|e| match e.shape {
        Shape::Tensor => "a tensor",
        _ => "a vector",
    })
}

/// The derived form of `eq` under `mode`, if the model has both.
fn form(model: &Model, eq: &str, mode: &str) -> Result<Option<VPoly>, CliError> {
    if model.equation(eq).is_err() || model.mode(mode).is_err() {
        return Ok(None);
    }
    let d = model.derive(eq, mode).map_err(CliError::new)?;
    Ok(Some(d.form().clone()))
}

/// One equation × mode: its summary, then a line per term that appears (+), vanishes (-) or
/// changes coefficient (~).
fn block(
    r: &Renderer,
    old: Option<&VPoly>,
    new: Option<&VPoly>,
    limits: &Limits,
) -> Result<String, DeriveError> {
    let empty = VPoly::zero();
    let (a, b) = (old.unwrap_or(&empty), new.unwrap_or(&empty));
    match (old, new) {
        (None, Some(b)) => return Ok(lines("only in the new model", '+', b, r)),
        (Some(a), None) => return Ok(lines("only in the old model", '-', a, r)),
        _ => {}
    }
    if equiv::equivalent(a, b, limits)? {
        return Ok(format!("unchanged, {}\n", terms(b.len())));
    }
    let terms: BTreeSet<&Term> = a.terms.keys().chain(b.terms.keys()).collect();
    let (mut appear, mut vanish, mut change) = (Vec::new(), Vec::new(), Vec::new());
    for t in terms {
        match (a.terms.get(t), b.terms.get(t)) {
            (None, Some(q)) => appear.push(format!("  + {}\n", marked(r, t, q))),
            (Some(q), None) => vanish.push(format!("  - {}\n", marked(r, t, q))),
            (Some(p), Some(q)) if p != q => {
                change.push(format!("  ~ {} (was {})\n", r.term(t, q), r.term(t, p)))
            }
            _ => {}
        }
    }
    let mut out = summary(appear.len(), vanish.len(), change.len());
    for line in appear.iter().chain(&vanish).chain(&change) {
        out.push_str(line);
    }
    Ok(out)
}

/// A term as it follows a `+` or `-` marker: in parentheses when its coefficient is negative,
/// `+ (−2 q)`, where `+ −2 q` reads as two signs.
fn marked(r: &Renderer, t: &Term, q: &Q) -> String {
    let term = r.term(t, q);
    if term.starts_with(['−', '-']) {
        format!("({term})")
    } else {
        term
    }
}

/// The summary line of a block: `2 terms appear, 1 vanishes, 0 change coefficient`.
fn summary(appear: usize, vanish: usize, change: usize) -> String {
    let verb = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    format!(
        "{}, {}, {}\n",
        verb(appear, "term appears", "terms appear"),
        verb(vanish, "vanishes", "vanish"),
        verb(change, "changes coefficient", "change coefficient")
    )
}

/// `1 term`, `2 terms`.
fn terms(n: usize) -> String {
    format!("{n} term{}", if n == 1 { "" } else { "s" })
}

/// A form one model has and the other lacks: all its terms appear (`+`) or vanish (`-`).
fn lines(what: &str, sign: char, p: &VPoly, r: &Renderer) -> String {
    let mut out = format!("{what}, {}\n", terms(p.len()));
    for (t, q) in &p.terms {
        out.push_str(&format!("  {sign} {}\n", marked(r, t, q)));
    }
    out
}

/// The new model with the old one's symbols added where it lacks them: the common ground both
/// forms are written over.
struct Merged<'a> {
    old: &'a Model,
    model: Model,
    /// For each old vector: its id for order 0, and for its derivatives.
    vectors: Vec<(VectorId, VectorId)>,
    scalars: Vec<ScalarId>,
    /// For each old tensor: its id for order 0, and for its derivatives.
    tensors: Vec<(TensorId, TensorId)>,
    /// For each old reciprocal of a sum of masses, its index in the merged table.
    recips: Vec<Result<u32, String>>,
}

impl<'a> Merged<'a> {
    fn new(old: &'a Model, new: &Model) -> Merged<'a> {
        let mut model = new.clone();
        let mut vectors = Vec::new();
        for (i, v) in old.symbols.vectors.iter().enumerate() {
            // The probe of the tensor-valued quantities has no name to find it by: it is the new
            // model's probe, or one of its own.
            if old.symbols.probe == Some(dtilde_symbolic::symbols::VectorId(i as u32)) {
                let id = match model.symbols.probe {
                    Some(p) => p,
                    None => {
                        let id = add_vector(&mut model, old, v);
                        model.symbols.probe = Some(id);
                        id
                    }
                };
                vectors.push((id, id));
                continue;
            }
            let home_name = &old.symbols.frame(v.home).name;
            let same = model
                .symbols
                .vector_by_name(&v.name)
                .filter(|&id| model.symbols.vector(id).angular == v.angular);
            let same_home = same.filter(|&id| {
                model.symbols.frame(model.symbols.vector(id).home).name == *home_name
            });
            let ids = match (same, same_home) {
                (_, Some(id)) => (id, id),
                // Its derivatives were taken in another frame: they are other atoms.
                (Some(id), None) => (id, add_vector(&mut model, old, v)),
                (None, _) => {
                    let id = add_vector(&mut model, old, v);
                    (id, id)
                }
            };
            vectors.push(ids);
        }
        let scalars: Vec<ScalarId> = old
            .symbols
            .scalars
            .iter()
            .map(|s| {
                model.symbols.scalar_by_name(&s.name).unwrap_or_else(|| {
                    model.symbols.scalars.push(s.clone());
                    ScalarId(model.symbols.scalars.len() as u32 - 1)
                })
            })
            .collect();
        let mut tensors = Vec::new();
        for t in &old.symbols.tensors {
            let home_name = &old.symbols.frame(t.home).name;
            let same = model.symbols.tensor_by_name(&t.name);
            let same_home = same.filter(|&id| {
                let sym = model.symbols.tensor(id);
                model.symbols.frame(sym.home).name == *home_name && sym.motion == t.motion
            });
            let ids = match (same, same_home) {
                (_, Some(id)) => (id, id),
                (Some(id), None) => (id, add_tensor(&mut model, old, t)),
                (None, _) => {
                    let id = add_tensor(&mut model, old, t);
                    (id, id)
                }
            };
            tensors.push(ids);
        }
        let recips = old
            .recips
            .recips
            .iter()
            .map(|r| {
                let mut masses: Vec<ScalarId> =
                    r.masses.iter().map(|m| scalars[m.0 as usize]).collect();
                masses.sort();
                model.recips.intern(masses)
            })
            .collect();
        Merged {
            old,
            model,
            vectors,
            scalars,
            tensors,
            recips,
        }
    }

    fn tensor(&self, t: TensorLetter) -> TensorLetter {
        let (zero, higher) = self.tensors[t.tensor().0 as usize];
        TensorLetter::new(if t.order() == 0 { zero } else { higher }, t.order())
    }

    fn letter(&self, l: Letter) -> Result<VPoly, DeriveError> {
        if let Some((t, v)) = l.application() {
            return tensor::apply(self.tensor(t), &self.letter(v)?, &self.old.limits);
        }
        let (zero, higher) = self.vectors[l.vector().0 as usize];
        let id = if l.order() == 0 { zero } else { higher };
        Ok(VPoly::letter(self.model.symbols.letter(id, l.order())))
    }

    /// An old form, re-canonicalised over the merged letters.
    fn carry(&self, p: &VPoly) -> Result<VPoly, DeriveError> {
        let lim = &self.old.limits;
        let mut out = dtilde_symbolic::poly::VSum::default();
        for (t, q) in &p.terms {
            let mut s = SPoly::constant(Q::from(1));
            for f in &t.scalar {
                let factor = match *f {
                    SFactor::Trace(x) => SPoly::factor(SFactor::Trace(self.tensor(x))),
                    SFactor::Recip(r) => match &self.recips[r as usize] {
                        Ok(r) => SPoly::factor(SFactor::Recip(*r)),
                        Err(_) => return Err(UNSUPPORTED),
                    },
                    SFactor::Sym(x) => SPoly::factor(SFactor::Sym(self.scalars[x.0 as usize])),
                    SFactor::Dot(a, b) => self.letter(a)?.dot(&self.letter(b)?, lim)?,
                    SFactor::Triple(a, b, c) => self
                        .letter(a)?
                        .dot(&self.letter(b)?.cross(&self.letter(c)?, lim)?, lim)?,
                };
                s = s.mul(&factor, lim)?;
            }
            let mut word = t.word.iter().rev();
            let last = word.next().expect("a term's word has a letter");
            let mut v = self.letter(*last)?;
            for &l in word {
                v = self.letter(l)?.cross(&v, lim)?;
            }
            out.add(&v.scale(&s, lim)?, q, lim)?;
        }
        Ok(out.finish())
    }
}

const UNSUPPORTED: DeriveError = DeriveError::Unsupported(
    "diff cannot carry a centre of mass over to the new model: its bodies' first masses clash",
);

/// Adds an old tensor symbol to the merged model, with its home frame by name (or the root).
fn add_tensor(model: &mut Model, old: &Model, t: &TensorSym) -> TensorId {
    let frame = &old.symbols.frame(t.home).name;
    let home = model.symbols.frame_by_name(frame).unwrap_or(FrameId(0));
    model.symbols.tensors.push(TensorSym { home, ..t.clone() });
    TensorId(model.symbols.tensors.len() as u32 - 1)
}

/// Adds an old vector symbol to the merged model, with its home frame (by name, or a copy).
fn add_vector(model: &mut Model, old: &Model, v: &VectorSym) -> VectorId {
    let frame = &old.symbols.frame(v.home);
    let home = model.symbols.frame_by_name(&frame.name).unwrap_or_else(|| {
        // Only rendering reads it: a root renders d/dt, any other frame d̃ with its name.
        model.symbols.frames.push(Frame {
            parent: frame.parent.map(|_| FrameId(0)),
            omega: None,
            ..(*frame).clone()
        });
        FrameId(model.symbols.frames.len() as u32 - 1)
    });
    model.symbols.vectors.push(VectorSym { home, ..v.clone() });
    VectorId(model.symbols.vectors.len() as u32 - 1)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_summary_agrees_with_its_numbers() {
        assert_eq!(
            super::summary(2, 0, 3),
            "2 terms appear, 0 vanish, 3 change coefficient\n"
        );
        assert_eq!(
            super::summary(1, 1, 1),
            "1 term appears, 1 vanishes, 1 changes coefficient\n"
        );
        assert_eq!(super::terms(1), "1 term");
        assert_eq!(super::terms(0), "0 terms");
    }
}
