//! The audit: every printed form of a model compared exactly with the form the engine derives.
//!
//! Nothing here is written down: each verdict is computed from the model every time. A printed
//! form of an equation under a mode is expanded like any expression (so a d̃ₖ(…) of a product it
//! leaves unexpanded is expanded too), the mode's zero assumptions are applied to it (under the
//! mode those atoms are zero, whatever the paper prints), and it is compared with the derived form
//! by exact equivalence, component polynomial by component polynomial ([`crate::equiv`]): the
//! canonical form alone is no judge beyond degree three. Where they differ, the canonical
//! difference says which terms the printed form lacks and which it has in excess, and the notes
//! say how that relates to the mode: terms it keeps that the mode drops, terms it drops that the
//! mode keeps, whether it is the general form after all.

use crate::arena::{ExprId, Node};
use crate::equiv;
use crate::mode::Mode;
use crate::model::{Derivation, Error, Model, PrintedForm};
use crate::poly::{Term, VPoly, Q};
use crate::render::{Format, Renderer};
use crate::symbols::{FrameId, Letter};
use num_traits::{One, Signed, Zero};
use std::collections::{BTreeMap, HashSet};

/// What the audit says of a printed form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Exactly equal to the derived form.
    Matches,
    /// Not equal to the derived form.
    Differs,
    /// No expression states it; its reading, if any, has a comparison of its own.
    IllFormed,
}

impl Verdict {
    /// The verdict as the audit prints it: `matches`, `differs`, `ill-formed`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Matches => "matches",
            Verdict::Differs => "differs",
            Verdict::IllFormed => "ill-formed",
        }
    }
}

/// One expression (a printed form, or the reading of an ill-formed one) against the derived form.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The expression, as written in the model.
    pub expr: ExprId,
    /// Its canonical expansion, before the mode.
    pub printed: VPoly,
    /// Whether it equals the derived form exactly, once the mode's zero assumptions hold.
    pub matches: bool,
    /// The terms it lacks: what must be added to it to reach the derived form.
    pub missing: VPoly,
    /// The terms it has in excess: what must be taken from it.
    pub extra: VPoly,
    /// What else the comparison found.
    pub notes: Vec<Note>,
}

/// A finding of a comparison beyond its verdict.
#[derive(Debug, Clone)]
pub enum Note {
    /// The d̃ₖ(…) of products the printed form leaves unexpanded: it is compared after expansion.
    Unexpanded(Vec<ExprId>),
    /// Atoms the printed form writes that the mode's zero assumptions make zero: it keeps terms
    /// the mode drops, and is compared without them. (Atoms that only its unexpanded derivatives
    /// bring in are not counted: under a zero assumption d̃ₖ(…) is exactly its mode's expansion,
    /// while a truncation applies to the expanded form, hidden products included.)
    Vanish(Vec<Letter>),
    /// Excess terms that the mode's truncation drops: it keeps terms the mode drops.
    KeepsTruncated {
        /// Those terms.
        terms: VPoly,
        /// How many terms the mode neglects in all.
        neglected: usize,
    },
    /// Missing terms of a form under a mode: it drops terms the mode keeps.
    DropsKept(VPoly),
    /// It equals the general form: none of its mode's assumptions is applied.
    GeneralForm,
    /// With the mode's zero assumptions it equals the mode's form before truncation: the
    /// truncation is not applied.
    Untruncated,
    /// The canonical forms differ by an identity of three dimensions; the components agree.
    Identity,
    /// The printed forms with this one's label and mode (the brackets of one sum) all differ from
    /// their derived forms by the same vector, derived − printed over the terms the mode keeps.
    Common {
        /// The common difference.
        difference: VPoly,
        /// The indices (into [`Model::printed`]) of the other forms.
        others: Vec<usize>,
    },
}

/// The audit of one printed form.
#[derive(Debug, Clone)]
pub struct Finding {
    /// Its index in [`Model::printed`].
    pub index: usize,
    /// The derived form it is compared with: its equation under its mode.
    pub derivation: Derivation,
    /// The verdict.
    pub verdict: Verdict,
    /// The comparison: of the form, or of the reading of an ill-formed form (`None` without one).
    pub comparison: Option<Comparison>,
}

/// Audits every printed form of `model`, in declaration order.
pub fn audit(model: &Model) -> Result<Vec<Finding>, Error> {
    audit_labelled(model, |_| true)
}

/// Audits the printed forms of `model` whose label `keep` accepts, in declaration order: only
/// their equations are derived. The forms of one label are kept or left together, so the notes
/// that compare the forms of one label and mode are those of [`audit`].
pub fn audit_labelled(model: &Model, keep: impl Fn(&str) -> bool) -> Result<Vec<Finding>, Error> {
    let mut derived: BTreeMap<(&str, &str), Derivation> = BTreeMap::new();
    let mut findings = Vec::with_capacity(model.printed.len());
    for (index, p) in model.printed.iter().enumerate() {
        if !keep(&p.label) {
            continue;
        }
        let key = (p.equation.as_str(), p.mode.as_str());
        if let std::collections::btree_map::Entry::Vacant(e) = derived.entry(key) {
            e.insert(model.derive(&p.equation, &p.mode)?);
        }
        let d = &derived[&key];
        let mode = model.mode(&p.mode)?;
        let (verdict, comparison) = match &p.form {
            PrintedForm::Form(id) => {
                let c = compare(model, *id, d, mode)?;
                let verdict = if c.matches {
                    Verdict::Matches
                } else {
                    Verdict::Differs
                };
                (verdict, Some(c))
            }
            PrintedForm::IllFormed { reading, .. } => {
                let c = match reading {
                    Some(id) => Some(compare(model, *id, d, mode)?),
                    None => None,
                };
                (Verdict::IllFormed, c)
            }
        };
        findings.push(Finding {
            index,
            derivation: d.clone(),
            verdict,
            comparison,
        });
    }
    common_differences(model, &mut findings)?;
    Ok(findings)
}

/// The mode's zero assumptions alone, without its truncations.
fn zero_assumptions(mode: &Mode) -> Mode {
    Mode {
        truncations: Vec::new(),
        ..mode.clone()
    }
}

/// Whether a mode assumes anything at all.
fn assumes(mode: &Mode) -> bool {
    !mode.zero_from.is_empty() || !mode.zero_scalars.is_empty() || !mode.truncations.is_empty()
}

/// `a − b`, canonical.
fn minus(model: &Model, a: &VPoly, b: &VPoly) -> Result<VPoly, Error> {
    let mut out = a.clone();
    out.add_scaled(b, &-Q::one(), &model.limits)?;
    Ok(out)
}

fn compare(model: &Model, expr: ExprId, d: &Derivation, mode: &Mode) -> Result<Comparison, Error> {
    let printed = model.expand(expr)?;
    let zeroed = zero_assumptions(mode).apply(&printed).kept;
    let derived = d.form();
    // One work budget for the comparison's component polynomials.
    let limits = model.limits.fresh();
    let matches = equiv::equivalent(&zeroed, derived, &limits)?;
    let mut notes = Vec::new();
    let unexpanded = unexpanded(model, expr);
    if !unexpanded.is_empty() {
        notes.push(Note::Unexpanded(unexpanded));
    }
    let mut vanish = Vec::new();
    letters(model, expr, &mut vanish);
    vanish.retain(|&l| mode.zeroes(l));
    if !vanish.is_empty() {
        notes.push(Note::Vanish(vanish));
    }
    let (mut missing, mut extra) = split(derived, &zeroed);
    if matches {
        if !(missing.is_zero() && extra.is_zero()) {
            notes.push(Note::Identity);
        }
        (missing, extra) = (VPoly::zero(), VPoly::zero());
    } else {
        let terms = mode.apply(&extra).neglected;
        if !terms.is_zero() {
            notes.push(Note::KeepsTruncated {
                terms,
                neglected: d.applied.neglected.len(),
            });
        }
        if assumes(mode) && !missing.is_zero() {
            notes.push(Note::DropsKept(missing.clone()));
        }
        if assumes(mode) && equiv::equivalent(&printed, &d.full, &limits)? {
            notes.push(Note::GeneralForm);
        } else if !mode.truncations.is_empty() {
            let mut before = d.applied.kept.clone();
            before.add_scaled(&d.applied.neglected, &Q::one(), &model.limits)?;
            if equiv::equivalent(&zeroed, &before, &limits)? {
                notes.push(Note::Untruncated);
            }
        }
    }
    Ok(Comparison {
        expr,
        printed,
        matches,
        missing,
        extra,
        notes,
    })
}

/// Splits the canonical difference `derived − printed` into the terms the printed form lacks and
/// those it has in excess, so that printed + missing − extra = derived. A term printed with a
/// coefficient short of the derived one in the derived one's direction is lacking by the
/// shortfall; one printed but not derived, or overshooting, is in excess.
fn split(derived: &VPoly, printed: &VPoly) -> (VPoly, VPoly) {
    let (mut missing, mut extra) = (VPoly::zero(), VPoly::zero());
    let terms: std::collections::BTreeSet<&Term> =
        derived.terms.keys().chain(printed.terms.keys()).collect();
    for t in terms {
        let d = derived.terms.get(t).copied().unwrap_or_else(Q::zero);
        let p = printed.terms.get(t).copied().unwrap_or_else(Q::zero);
        let c = d - p;
        if c.is_zero() {
            continue;
        }
        let lacking = p.is_zero() || (!d.is_zero() && c.signum() == d.signum());
        if lacking {
            missing.terms.insert(t.clone(), c);
        } else {
            extra.terms.insert(t.clone(), -c);
        }
    }
    (missing, extra)
}

/// Adds [`Note::Common`] to the forms of one label and mode (the brackets of one printed sum)
/// when all of them differ, and by the same vector over the terms the mode keeps.
fn common_differences(model: &Model, findings: &mut [Finding]) -> Result<(), Error> {
    let mut groups: BTreeMap<(&str, &str), Vec<usize>> = BTreeMap::new();
    for (i, f) in findings.iter().enumerate() {
        let p = &model.printed[f.index];
        groups
            .entry((p.label.as_str(), p.mode.as_str()))
            .or_default()
            .push(i);
    }
    for ((_, mode), members) in groups {
        if members.len() < 2 {
            continue;
        }
        let mode = model.mode(mode)?;
        let mut differences = Vec::new();
        for &i in &members {
            let f = &findings[i];
            let Some(c) = f.comparison.as_ref().filter(|c| !c.matches) else {
                break;
            };
            let zeroed = zero_assumptions(mode).apply(&c.printed).kept;
            differences.push(
                mode.apply(&minus(model, f.derivation.form(), &zeroed)?)
                    .kept,
            );
        }
        let limits = model.limits.fresh();
        let mut same = differences.len() == members.len();
        for d in &differences {
            if !same {
                break;
            }
            same = !d.is_zero() && equiv::equivalent(d, &differences[0], &limits)?;
        }
        if !same {
            continue;
        }
        for &i in &members {
            let others = members
                .iter()
                .filter(|&&j| j != i)
                .map(|&j| findings[j].index)
                .collect();
            if let Some(c) = findings[i].comparison.as_mut() {
                c.notes.push(Note::Common {
                    difference: differences[0].clone(),
                    others,
                });
            }
        }
    }
    Ok(())
}

/// Whether an expression sums over the elements of a body, or applies a tensor, anywhere: what
/// the trees of `explain` do not hold.
pub fn has_mass_sum(model: &Model, id: ExprId) -> bool {
    model.arena.any(id, |n| {
        matches!(
            n,
            Node::MassSum { .. } | Node::Recip(_) | Node::Apply { .. }
        )
    })
}

/// The atoms an expression writes, sorted, each once.
fn letters(model: &Model, id: ExprId, out: &mut Vec<Letter>) {
    for i in model.arena.under(id) {
        if let Node::Letter(l) = model.arena.node(i) {
            if let Err(at) = out.binary_search(l) {
                out.insert(at, *l);
            }
        }
    }
}

/// The outermost d̃ₖ(…) of a product in an expression (a cross, dot or scalar product inside the
/// derivative), in the order written, each once.
pub fn unexpanded(model: &Model, id: ExprId) -> Vec<ExprId> {
    // `seen`: a node walked once gives nothing new a second time (a `let` used twice).
    fn walk(model: &Model, id: ExprId, seen: &mut HashSet<ExprId>, out: &mut Vec<ExprId>) {
        if !seen.insert(id) {
            return;
        }
        match model.arena.node(id) {
            Node::Deriv { expr, .. } if has_product(model, *expr) => out.push(id),
            node => {
                let children: Vec<ExprId> = node.children().collect();
                children.into_iter().for_each(|c| walk(model, c, seen, out));
            }
        }
    }
    /// A cross, dot or scalar product (a constant multiple is none), a sum over a body or a
    /// tensor applied, anywhere in the expression.
    fn has_product(model: &Model, id: ExprId) -> bool {
        model.arena.any(id, |n| match n {
            Node::Cross(..) | Node::Dot(..) | Node::MassSum { .. } | Node::Apply { .. } => true,
            Node::Mul(s, _) => !matches!(model.arena.node(*s), Node::Const(_)),
            _ => false,
        })
    }
    let mut out = Vec::new();
    walk(model, id, &mut HashSet::new(), &mut out);
    out
}

/// An expression of the model as written (not expanded), in Unicode: composites by name,
/// derivatives in the paper's notation, d̃₀(w₄ × p_O4j), dΩ/dt. The renderer of [`crate::render`]
/// renders canonical forms only; the audit shows the printed forms as transcribed.
pub fn written(model: &Model, id: ExprId) -> String {
    Written {
        model,
        r: Renderer::new(model, Format::Unicode),
    }
    .expr(id, false)
}

struct Written<'a> {
    model: &'a Model,
    r: Renderer<'a>,
}

impl Written<'_> {
    fn composite(&self, id: ExprId) -> Option<&str> {
        let c = self.model.composites.iter().find(|c| c.expr == id)?;
        Some(&c.name)
    }

    /// `nested`: the expression is an operand, so a sum or cross product takes parentheses.
    fn expr(&self, id: ExprId, nested: bool) -> String {
        if let Some(name) = self.composite(id) {
            return self.r.symbol(name, true);
        }
        let wrap = |s: String| if nested { format!("({s})") } else { s };
        match self.model.arena.node(id) {
            Node::Letter(l) => self.r.letter(*l),
            Node::Scalar(s) => self
                .r
                .symbol(&self.model.symbols.scalars[s.0 as usize].name, false),
            Node::Const(q) => q.to_string(),
            Node::Sum(_) => {
                let mut items = Vec::new();
                self.summands(id, Q::one(), &mut items);
                let mut out = String::new();
                for (i, (q, body)) in items.into_iter().enumerate() {
                    let sign = match (i, q.is_negative()) {
                        (0, false) => "",
                        (0, true) => "−",
                        (_, false) => " + ",
                        (_, true) => " − ",
                    };
                    let k = q.abs();
                    let k = if k.is_one() {
                        String::new()
                    } else {
                        format!("{k} ")
                    };
                    out.push_str(&format!("{sign}{k}{body}"));
                }
                wrap(out)
            }
            Node::Mul(s, x) => match self.model.arena.node(*s) {
                Node::Const(q) if *q == -Q::one() => format!("−{}", self.expr(*x, true)),
                _ => format!("{} {}", self.expr(*s, true), self.expr(*x, true)),
            },
            Node::Cross(a, b) => wrap(format!("{} × {}", self.expr(*a, true), self.expr(*b, true))),
            Node::Dot(a, b) => format!("({} · {})", self.expr(*a, true), self.expr(*b, true)),
            Node::Deriv { frame, order, expr } => self.derivative(*frame, *order, *expr),
            Node::Recip(r) => {
                let masses = &self.model.recips.recips[*r as usize].masses;
                let names: Vec<String> = masses.iter().map(|&m| self.r.scalar(m)).collect();
                format!("1/({})", names.join(" + "))
            }
            Node::Apply { tensor, arg } => format!(
                "{} {}",
                self.r.tensor_letter(*tensor),
                self.expr(*arg, true)
            ),
            Node::MassSum { body, summand } => format!(
                "Σ_{} ({})",
                self.model.bodies[*body as usize].name,
                self.expr(*summand, false)
            ),
        }
    }

    /// The summands of a sum, nested sums flattened and constant multiples as coefficients.
    fn summands(&self, id: ExprId, k: Q, out: &mut Vec<(Q, String)>) {
        match self.model.arena.node(id) {
            Node::Sum(items) if self.composite(id).is_none() => {
                for &i in items {
                    self.summands(i, k, out);
                }
            }
            Node::Mul(s, x) if matches!(self.model.arena.node(*s), Node::Const(_)) => {
                let Node::Const(q) = self.model.arena.node(*s) else {
                    unreachable!("matched above")
                };
                self.summands(*x, k * *q, out);
            }
            _ => out.push((k, self.expr(id, false))),
        }
    }

    fn derivative(&self, frame: FrameId, order: u32, operand: ExprId) -> String {
        let atom = self.composite(operand).is_some()
            || matches!(self.model.arena.node(operand), Node::Letter(l) if l.order() == 0);
        let inner = self.expr(operand, false);
        Renderer::new(self.model, Format::Unicode).derivative(frame, order, &inner, atom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(printed: &str) -> Model {
        let base = "frame A; frame 0 in A turns W; vector p moves in 0; vector q fixed in 0;\n\
                    mode still { zero W; }\nmode slow { small W degree 2; }\n\
                    derive e = dd[A](p);\n";
        Model::parse_sources(&[base, printed]).unwrap_or_else(|(i, e)| panic!("{i}: {e}"))
    }

    fn only(printed: &str) -> (Model, Finding) {
        let m = model(printed);
        let mut f = audit(&m).unwrap();
        assert_eq!(f.len(), 1);
        (m, f.pop().unwrap())
    }

    fn lines(m: &Model, p: &VPoly) -> Vec<String> {
        Renderer::new(m, Format::Ascii).canonical_lines(p)
    }

    #[test]
    fn splits_the_difference_so_that_printed_plus_missing_minus_extra_is_derived() {
        // Derived: d0d0_p + 2 W x d0_p + d0_W x p + W x (W x p).
        let (m, f) =
            only("printed \"x\" of e in general = d0d0_p + 3 * (W ^ d0_p) - d0_W ^ p + W ^ q;");
        assert_eq!(f.verdict, Verdict::Differs);
        let c = f.comparison.unwrap();
        assert_eq!(lines(&m, &c.missing), ["2 d0_W x p", "W x (W x p)"]);
        assert_eq!(lines(&m, &c.extra), ["W x d0_p", "W x q"]);
    }

    #[test]
    fn a_mode_zeroes_the_printed_form_and_truncation_is_noted() {
        let (m, f) = only("printed \"z\" of e in still = d0d0_p + W ^ d0_p;");
        assert_eq!(f.verdict, Verdict::Matches);
        let c = f.comparison.unwrap();
        let w = m.symbols.letter_by_name("W").unwrap().unwrap();
        assert!(matches!(&c.notes[..], [Note::Vanish(v)] if v == &[w]));
        // W inside an unexpanded derivative is no atom the form writes.
        let (_, f) = only("printed \"z\" of e in still = d[A](d[A](p));");
        assert_eq!(f.verdict, Verdict::Matches);
        assert!(f.comparison.unwrap().notes.is_empty());

        let (m, f) = only("printed \"s\" of e in slow = dd[A](p);");
        assert_eq!(f.verdict, Verdict::Differs);
        let c = f.comparison.unwrap();
        assert_eq!(lines(&m, &c.extra), ["W x (W x p)"]);
        assert!(matches!(
            &c.notes[..],
            [Note::KeepsTruncated { neglected: 1, .. }, Note::GeneralForm]
        ));
    }

    #[test]
    fn an_audit_of_some_labels_is_the_full_audit_of_those() {
        let m = model(
            "printed \"a\" of e in general = dd[A](p);\nprinted \"b\" of e in still = p;\n\
             printed \"b\" of e in slow = p;",
        );
        let all = audit(&m).unwrap();
        let some = audit_labelled(&m, |l| l == "b").unwrap();
        let indices: Vec<usize> = some.iter().map(|f| f.index).collect();
        assert_eq!(indices, [1, 2]);
        for f in &some {
            assert_eq!(f.verdict, all[f.index].verdict);
        }
    }

    #[test]
    fn finds_unexpanded_derivatives_of_products_and_writes_them() {
        let m = model("printed \"u\" of e in general = d[0](W ^ p) + d[0](2 * p) + d[A](d[0](p));");
        let PrintedForm::Form(id) = m.printed[0].form else {
            panic!()
        };
        let found: Vec<String> = unexpanded(&m, id).iter().map(|&u| written(&m, u)).collect();
        assert_eq!(found, ["d̃₀(W × p)"]);
        assert_eq!(written(&m, id), "d̃₀(W × p) + d̃₀(2 p) + d/dt (d̃₀p)");
    }
}
