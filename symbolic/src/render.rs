//! Rendering in Unicode, ASCII, LaTeX and MathML, in the paper's style.
//!
//! Two views of one canonical form: [`Renderer::canonical_lines`], one canonical term a line in
//! canonical order (what snapshots guard, so one changed term is a one-line diff), and
//! [`Renderer::display`], the same terms grouped as a person writes them: composite vectors folded
//! back to their names where the fold is exact (d̃₀Ω × p_CM), and common right operands collected
//! (2 (Ω + w₁) × d̃₁p_O1M). Both come from the same canonical form.

mod mathml;

use crate::model::Model;
use crate::poly::{SFactor, Term, VPoly, Q};
use crate::symbols::{FrameId, Letter, ScalarId, Symbols, TensorLetter};
use num_traits::{One, Signed, Zero};
use std::collections::BTreeMap;

/// An output notation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Unicode, the paper's symbols: d̃₀Ω × p_CO1.
    Unicode,
    /// Plain ASCII with the input names: d0_Omega x p_CO1.
    Ascii,
    /// LaTeX in the paper's style: \frac{\tilde d_0 \bar\Omega}{dt} \times \bar p_{CO1}.
    Latex,
    /// MathML Core presentation markup in the paper's style, for a browser: the content of a
    /// `<math>` element (`<mover>` bars, `<msub>` subscripts, `<mfrac>` derivatives, `<mo>×</mo>`).
    /// Not offered on the command line, whose output is text; the HTML report uses it.
    MathMl,
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "unicode" => Ok(Format::Unicode),
            "ascii" => Ok(Format::Ascii),
            "latex" => Ok(Format::Latex),
            _ => Err(format!(
                "unknown format `{s}` (expected unicode, ascii or latex)"
            )),
        }
    }
}

const GREEK: &[(&str, &str, &str)] = &[
    ("Omega", "Ω", "\\Omega"),
    ("omega", "ω", "\\omega"),
    ("alpha", "α", "\\alpha"),
    ("beta", "β", "\\beta"),
    ("gamma", "γ", "\\gamma"),
    ("delta", "δ", "\\delta"),
    ("epsilon", "ε", "\\varepsilon"),
    ("theta", "θ", "\\theta"),
    ("lambda", "λ", "\\lambda"),
    ("mu", "μ", "\\mu"),
    ("nu", "ν", "\\nu"),
    ("rho", "ρ", "\\rho"),
    ("sigma", "σ", "\\sigma"),
    ("tau", "τ", "\\tau"),
    ("phi", "φ", "\\varphi"),
    ("psi", "ψ", "\\psi"),
    ("Phi", "Φ", "\\Phi"),
    ("Psi", "Ψ", "\\Psi"),
    ("Theta", "Θ", "\\Theta"),
    ("Lambda", "Λ", "\\Lambda"),
];

/// A name split into base and subscript: `p_CO1` → (p, CO1), `w1` → (w, 1), `Omega` → (Omega, "").
fn split_name(name: &str) -> (&str, &str) {
    if let Some((base, sub)) = name.split_once('_') {
        return (base, sub);
    }
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    if digits > 0 && digits < name.len() {
        name.split_at(name.len() - digits)
    } else {
        (name, "")
    }
}

fn subscript_digits(s: &str) -> Option<String> {
    s.chars()
        .map(|c| {
            c.to_digit(10)
                .map(|d| char::from_u32(0x2080 + d).unwrap_or(c))
        })
        .collect()
}

fn superscript(n: u32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    n.to_string()
        .chars()
        .map(|c| SUP[c.to_digit(10).unwrap_or(0) as usize])
        .collect()
}

fn latex_sub(s: &str) -> String {
    if s.chars().count() == 1 {
        format!("_{s}")
    } else {
        format!("_{{{s}}}")
    }
}

/// A display expression: what grouping produces and rendering prints.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum Disp {
    Letter(Letter),
    Named(String),
    /// A sum of coefficient · operand.
    Sum(Vec<(Q, Disp)>),
    Cross(Box<Disp>, Box<Disp>),
}

/// Renders the forms of one model.
pub struct Renderer<'a> {
    symbols: &'a Symbols,
    recips: &'a [crate::recip::Recip],
    bodies: Vec<String>,
    format: Format,
    composites: Vec<(String, Vec<(Letter, Q)>)>,
    /// Whether the model is jointed, so that `q_J`, `qd_J`, `qdd_J` are joint coordinates.
    jointed: bool,
}

impl<'a> Renderer<'a> {
    /// A renderer for `model`'s symbols in `format`.
    pub fn new(model: &'a Model, format: Format) -> Self {
        Renderer {
            symbols: &model.symbols,
            recips: &model.recips.recips,
            bodies: model.bodies.iter().map(|b| b.name.clone()).collect(),
            format,
            composites: model.linear_composites(),
            jointed: model.joints.is_some(),
        }
    }

    /// A symbol name in this notation.
    pub fn symbol(&self, name: &str, vector: bool) -> String {
        if self.format == Format::Ascii {
            return name.to_string();
        }
        let (base, sub) = split_name(name);
        let greek = GREEK.iter().find(|g| g.0 == base);
        match self.format {
            Format::Unicode => {
                let base = greek.map_or(base, |g| g.1);
                match (sub.is_empty(), subscript_digits(sub)) {
                    (true, _) => base.to_string(),
                    (false, Some(digits)) => format!("{base}{digits}"),
                    (false, None) => format!("{base}_{sub}"),
                }
            }
            Format::MathMl => {
                let base = mathml::ident(greek.map_or(base, |g| g.1));
                let base = if vector { mathml::bar(&base) } else { base };
                let sub = (!sub.is_empty()).then(|| mathml::subscript(sub));
                mathml::scripts(&base, sub.as_deref(), None)
            }
            _ => {
                let base = greek.map_or(base.to_string(), |g| g.2.to_string());
                let bar = if vector {
                    if base.starts_with('\\') {
                        format!("\\bar{base}")
                    } else {
                        format!("\\bar {base}")
                    }
                } else {
                    base
                };
                if sub.is_empty() {
                    bar
                } else {
                    format!("{bar}{}", latex_sub(sub))
                }
            }
        }
    }

    /// One letter: d̃H^n v in this notation.
    pub fn letter(&self, l: Letter) -> String {
        if let Some((t, v)) = l.application() {
            let space = match self.format {
                Format::Ascii => " * ",
                Format::Latex => "\\,",
                Format::MathMl => "<mo>&#x2062;</mo>",
                Format::Unicode => " ",
            };
            return self.paren(format!(
                "{}{space}{}",
                self.tensor_letter(t),
                self.letter(v)
            ));
        }
        if self.format == Format::Ascii {
            return self.symbols.letter_name(l);
        }
        let v = self.symbols.vector(l.vector());
        let sym = self.symbol(&v.name, true);
        match u32::from(l.order()) {
            0 => sym,
            n => self.derivative(v.home, n, &sym, true),
        }
    }

    /// One tensor atom: d̃H^n T in this notation.
    pub fn tensor_letter(&self, t: TensorLetter) -> String {
        if self.format == Format::Ascii {
            return self.symbols.tensor_letter_name(t);
        }
        let sym = self.symbols.tensor(t.tensor());
        let name = self.symbol(&sym.name, false);
        match u32::from(t.order()) {
            0 => name,
            n => self.derivative(sym.home, n, &name, true),
        }
    }

    /// The `order`-th local derivative in `frame` (d/dt in the root frame) of an operand already
    /// rendered. An `atom` operand is one symbol and is written inside the operator, as the paper
    /// does (d̃₀p_O1M, dΩ/dt); any other operand follows it in brackets (d̃₀(Ω × p), d/dt (…)).
    pub fn derivative(&self, frame: FrameId, order: u32, operand: &str, atom: bool) -> String {
        let f = self.symbols.frame(frame);
        let local = f.parent.is_some().then_some(f.name.as_str());
        let bracketed = || self.paren(operand.to_string());
        match self.format {
            // The model language's own notation, which names the frame even for the root.
            Format::Ascii => format!("{}[{}]({operand})", "d".repeat(order as usize), f.name),
            Format::Unicode => {
                let pow = if order > 1 {
                    superscript(order)
                } else {
                    String::new()
                };
                match (local, atom) {
                    (Some(name), _) => {
                        // A frame named by letters is set off by a space: d̃_B W, not d̃_BW.
                        let sub = subscript_digits(name).unwrap_or_else(|| format!("_{name} "));
                        let operand = if atom {
                            operand.to_string()
                        } else {
                            bracketed()
                        };
                        format!("d̃{sub}{pow}{operand}")
                    }
                    (None, true) => format!("d{pow}{operand}/dt{pow}"),
                    (None, false) => format!("d{pow}/dt{pow} {}", bracketed()),
                }
            }
            Format::Latex => {
                let pow = if order > 1 {
                    format!("^{order}")
                } else {
                    String::new()
                };
                let d = match local {
                    None => format!("d{pow}"),
                    Some(name) => format!("\\tilde d{}{pow}", latex_sub(name)),
                };
                if atom {
                    format!("\\frac{{{d} {operand}}}{{dt{pow}}}")
                } else {
                    format!("\\frac{{{d}}}{{dt{pow}}}{}", bracketed())
                }
            }
            Format::MathMl => {
                let (d, dt) = mathml::operator(local, order);
                if atom {
                    format!("<mfrac><mrow>{d}{operand}</mrow>{dt}</mfrac>")
                } else {
                    format!("<mrow><mfrac>{d}{dt}</mfrac>{}</mrow>", bracketed())
                }
            }
        }
    }

    /// The cross-product operator, with its spacing.
    pub(crate) fn cross_op(&self) -> String {
        match self.format {
            Format::Unicode => " × ".into(),
            Format::Ascii => " x ".into(),
            Format::Latex => " \\times ".into(),
            Format::MathMl => mathml::op("×"),
        }
    }

    /// The dot-product operator, with its spacing.
    pub(crate) fn dot_op(&self) -> String {
        match self.format {
            Format::Unicode => " · ".into(),
            Format::Ascii => " . ".into(),
            Format::Latex => " \\cdot ".into(),
            Format::MathMl => mathml::op("·"),
        }
    }

    /// The equals sign between two sides, with its spacing.
    pub(crate) fn equals(&self) -> String {
        match self.format {
            Format::MathMl => mathml::op("="),
            _ => " = ".into(),
        }
    }

    /// `s` in brackets.
    /// The reciprocals of sums of masses the model divides by.
    pub(crate) fn recips(&self) -> &[crate::recip::Recip] {
        self.recips
    }

    /// The name of the model's body `body`.
    pub(crate) fn body_name(&self, body: u32) -> String {
        self.bodies[body as usize].clone()
    }

    /// The sum over the elements of body `body`, before its summand.
    pub(crate) fn sum_over(&self, body: &str) -> String {
        match self.format {
            Format::Unicode => format!("Σ_{body} "),
            Format::Ascii => format!("sum_{body} "),
            Format::Latex => format!("\\sum_{{{body}}} "),
            Format::MathMl => format!("<msub>{}{}</msub>", mathml::op("∑"), mathml::ident(body)),
        }
    }

    pub(crate) fn paren(&self, s: String) -> String {
        match self.format {
            Format::Latex => format!("\\left({s}\\right)"),
            Format::MathMl => format!("<mrow>{}{s}{}</mrow>", mathml::op("("), mathml::op(")")),
            _ => format!("({s})"),
        }
    }

    fn factor(&self, f: &SFactor) -> String {
        let dot = self.dot_op();
        match *f {
            SFactor::Sym(s) => self.scalar(s),
            SFactor::Dot(a, b) => self.paren(format!("{}{dot}{}", self.letter(a), self.letter(b))),
            SFactor::Triple(a, b, c) => self.paren(format!(
                "{}{dot}{}",
                self.letter(a),
                self.paren(format!(
                    "{}{}{}",
                    self.letter(b),
                    self.cross_op(),
                    self.letter(c)
                ))
            )),
            SFactor::Trace(t) => {
                let tr = match self.format {
                    Format::Latex => "\\operatorname{tr}".to_string(),
                    Format::MathMl => "<mi>tr</mi>".to_string(),
                    _ => "tr".to_string(),
                };
                format!("{tr}{}", self.paren(self.tensor_letter(t)))
            }
            SFactor::Recip(r) => {
                let plus = match self.format {
                    Format::MathMl => mathml::op("+"),
                    _ => " + ".to_string(),
                };
                let sum = self.recips[r as usize]
                    .masses
                    .iter()
                    .map(|&m| self.scalar(m))
                    .collect::<Vec<_>>()
                    .join(&plus);
                match self.format {
                    Format::Latex => format!("\\frac{{1}}{{{sum}}}"),
                    Format::MathMl => format!("<mfrac><mn>1</mn><mrow>{sum}</mrow></mfrac>"),
                    Format::Unicode => format!("({sum})⁻¹"),
                    Format::Ascii => format!("1/({sum})"),
                }
            }
        }
    }

    /// A coefficient's magnitude, empty when it is one.
    fn magnitude(&self, q: &Q) -> String {
        let a = q.abs();
        if a.is_one() {
            String::new()
        } else if a.is_integer() {
            self.number(&a.to_string())
        } else if self.format == Format::Latex {
            format!("\\frac{{{}}}{{{}}}", a.numer(), a.denom())
        } else if self.format == Format::MathMl {
            let (n, d) = (a.numer().to_string(), a.denom().to_string());
            format!("<mfrac>{}{}</mfrac>", mathml::num(&n), mathml::num(&d))
        } else {
            a.to_string()
        }
    }

    /// A rational number standing alone: `2`, `−1/2`.
    pub(crate) fn rational(&self, q: &Q) -> String {
        let mag = self.magnitude(q);
        let mag = if mag.is_empty() {
            self.number("1")
        } else {
            mag
        };
        if q.is_negative() {
            format!("{}{mag}", self.minus())
        } else {
            mag
        }
    }

    /// A scalar symbol (a mass).
    pub(crate) fn scalar(&self, s: ScalarId) -> String {
        let name = &self.symbols.scalars[s.0 as usize].name;
        if self.jointed && self.format != Format::Ascii {
            // A joint coordinate: q, q̇, q̈ with the joint's name below.
            for (prefix, dots) in [("qdd_", 2), ("qd_", 1), ("q_", 0)] {
                let Some(joint) = name.strip_prefix(prefix) else {
                    continue;
                };
                return match self.format {
                    Format::Latex => {
                        let q = ["q", "\\dot{q}", "\\ddot{q}"][dots];
                        format!("{q}{}", latex_sub(&joint.replace('_', "\\_")))
                    }
                    Format::MathMl => {
                        let q = mathml::ident(["q", "q\u{307}", "q\u{308}"][dots]);
                        mathml::scripts(&q, Some(&mathml::subscript(joint)), None)
                    }
                    _ => format!("{}_{joint}", ["q", "q\u{307}", "q\u{308}"][dots]),
                };
            }
        }
        self.symbol(name, false)
    }

    /// Math within text: as it is in plain notations, delimited in LaTeX and MathML.
    pub(crate) fn inline(&self, math: &str) -> String {
        match self.format {
            Format::Latex => format!("${math}$"),
            Format::MathMl => format!("<math>{math}</math>"),
            _ => math.to_string(),
        }
    }

    /// The frames and symbols the renderer names.
    pub(crate) fn symbols(&self) -> &Symbols {
        self.symbols
    }

    /// A number written out in digits.
    pub(crate) fn number(&self, digits: &str) -> String {
        match self.format {
            Format::MathMl => mathml::num(digits),
            _ => digits.to_string(),
        }
    }

    fn minus(&self) -> String {
        match self.format {
            Format::Unicode => "−".into(),
            Format::MathMl => mathml::op("−"),
            _ => "-".into(),
        }
    }

    /// The infix operator before a later item of a sum, with its spacing.
    fn infix(&self, negative: bool) -> String {
        match (self.format, negative) {
            // Explicitly infix: an item of a long sum may stand first in a `<math>` of its own
            // (where a page wraps the sum), and a leading + or − would otherwise be a prefix sign.
            (Format::MathMl, false) => mathml::infix("+"),
            (Format::MathMl, true) => mathml::infix("−"),
            (_, false) => " + ".into(),
            (_, true) => format!(" {} ", self.minus()),
        }
    }

    fn disp(&self, d: &Disp, nested: bool) -> String {
        match d {
            Disp::Letter(l) => self.letter(*l),
            Disp::Named(n) => self.symbol(n, true),
            Disp::Sum(items) => {
                let s = self.signed_sum(items.iter().map(|(q, d)| (*q, self.disp(d, true))));
                if nested {
                    self.paren(s)
                } else {
                    s
                }
            }
            Disp::Cross(a, b) => {
                let s = format!(
                    "{}{}{}",
                    self.disp(a, true),
                    self.cross_op(),
                    self.disp(b, true)
                );
                if nested {
                    self.paren(s)
                } else {
                    s
                }
            }
        }
    }

    /// Signed items, each with the sign or operator that joins it to the ones before:
    /// `a`, ` + 2 b`, ` − c`. Concatenated they are the sum.
    pub(crate) fn signed_items(&self, items: impl Iterator<Item = (Q, String)>) -> Vec<String> {
        let mut out = Vec::new();
        for (i, (q, body)) in items.enumerate() {
            let mag = self.magnitude(&q);
            let body = if mag.is_empty() {
                body
            } else {
                format!("{mag} {body}")
            };
            out.push(match (i, q.is_negative()) {
                (0, false) => body,
                (0, true) => format!("{}{body}", self.minus()),
                (_, negative) => format!("{}{body}", self.infix(negative)),
            });
        }
        out
    }

    /// Joins signed items: `a + 2 b − c`, or `0` for none.
    pub(crate) fn signed_sum(&self, items: impl Iterator<Item = (Q, String)>) -> String {
        let out = self.signed_items(items).concat();
        if out.is_empty() {
            self.number("0")
        } else {
            out
        }
    }

    fn word(&self, word: &[Letter]) -> Disp {
        let mut it = word.iter().rev();
        let mut acc = Disp::Letter(*it.next().expect("a word has a letter"));
        for &l in it {
            acc = Disp::Cross(Box::new(Disp::Letter(l)), Box::new(acc));
        }
        acc
    }

    /// A term without its sign: magnitude, scalar factors, then the word.
    fn body(&self, scalar: &[SFactor], vector: &Disp) -> String {
        let mut parts: Vec<String> = scalar.iter().map(|f| self.factor(f)).collect();
        let nested = !parts.is_empty() && matches!(vector, Disp::Sum(_));
        parts.push(self.disp(vector, nested));
        parts.join(" ")
    }

    /// One canonical term with its sign: `2 Ω × (w₁ × p_O1M)`, `−d̃₀Ω × p_CO1`.
    pub fn term(&self, t: &Term, q: &Q) -> String {
        self.signed_sum(std::iter::once((
            *q,
            self.body(&t.scalar, &self.word(&t.word)),
        )))
    }

    /// Every canonical term, one a line, in canonical order.
    pub fn canonical_lines(&self, p: &VPoly) -> Vec<String> {
        p.terms.iter().map(|(t, q)| self.term(t, q)).collect()
    }

    /// The canonical form as one sum.
    pub fn canonical(&self, p: &VPoly) -> String {
        self.signed_sum(
            p.terms
                .iter()
                .map(|(t, q)| (*q, self.body(&t.scalar, &self.word(&t.word)))),
        )
    }

    /// The form grouped for reading: composites folded, common right operands collected.
    pub fn display(&self, p: &VPoly) -> String {
        let groups = self.group(p);
        self.signed_sum(groups.iter().map(|(q, s, d)| (*q, self.body(s, d))))
    }

    /// The items of [`Renderer::display`], each with the sign that joins it to the ones before
    /// (empty for the zero vector): where a line may break, for a page that wraps a long form.
    pub fn display_items(&self, p: &VPoly) -> Vec<String> {
        let groups = self.group(p);
        self.signed_items(groups.iter().map(|(q, s, d)| (*q, self.body(s, d))))
    }

    fn group(&self, p: &VPoly) -> Vec<(Q, Vec<SFactor>, Disp)> {
        // 1. Fold composites on the innermost operand: terms equal but for their last letter whose
        //    coefficients are in the composite's proportions become one term.
        type Key = (Vec<SFactor>, Vec<Letter>);
        let mut inner: BTreeMap<Key, (usize, Vec<(Letter, Q)>)> = BTreeMap::new();
        for (i, (t, q)) in p.terms.iter().enumerate() {
            let (last, prefix) = t.word.split_last().expect("a word has a letter");
            let e = inner
                .entry((t.scalar.clone(), prefix.to_vec()))
                .or_insert((i, Vec::new()));
            e.1.push((*last, *q));
        }
        // (first canonical index, coefficient, scalar factors, outer letters, innermost operand)
        type Item = (usize, Q, Vec<SFactor>, Vec<Letter>, Disp);
        let mut items: Vec<Item> = Vec::new();
        for ((scalar, prefix), (first, mut letters)) in inner {
            for (name, parts) in &self.composites {
                while let Some(lambda) = proportion(&letters, parts) {
                    letters.retain(|(l, _)| !parts.iter().any(|(pl, _)| pl == l));
                    items.push((
                        first,
                        lambda,
                        scalar.clone(),
                        prefix.clone(),
                        Disp::Named(name.clone()),
                    ));
                }
            }
            for (l, q) in letters {
                items.push((first, q, scalar.clone(), prefix.clone(), Disp::Letter(l)));
            }
        }
        // 2. Collect common right operands with equal coefficients: q h1 × t + q h2 × t =
        //    q (h1 + h2) × t.
        type TailKey = (Vec<SFactor>, Disp, Q);
        let mut by_tail: BTreeMap<TailKey, (usize, Vec<Disp>)> = BTreeMap::new();
        let mut out = Vec::new();
        for (first, q, scalar, prefix, innermost) in items {
            let Some((head, rest)) = prefix.split_first() else {
                out.push((first, q, scalar, innermost));
                continue;
            };
            let mut tail = innermost;
            for &l in rest.iter().rev() {
                tail = Disp::Cross(Box::new(Disp::Letter(l)), Box::new(tail));
            }
            let e = by_tail
                .entry((scalar, tail, q))
                .or_insert((first, Vec::new()));
            e.0 = e.0.min(first);
            e.1.push(Disp::Letter(*head));
        }
        for ((scalar, tail, q), (first, mut heads)) in by_tail {
            heads.sort();
            let head = if heads.len() == 1 {
                heads.pop().expect("one head")
            } else {
                Disp::Sum(heads.into_iter().map(|h| (Q::one(), h)).collect())
            };
            out.push((
                first,
                q,
                scalar,
                Disp::Cross(Box::new(head), Box::new(tail)),
            ));
        }
        out.sort_by(|a, b| (a.0, &a.3).cmp(&(b.0, &b.3)));
        out.into_iter().map(|(_, q, s, d)| (q, s, d)).collect()
    }
}

/// The λ with `letters ⊇ λ · parts` exactly on the parts' letters, if there is one.
fn proportion(letters: &[(Letter, Q)], parts: &[(Letter, Q)]) -> Option<Q> {
    let coef = |l: Letter| letters.iter().find(|(x, _)| *x == l).map(|(_, q)| *q);
    let (l0, k0) = parts.first()?;
    let lambda = coef(*l0)? / *k0;
    if lambda.is_zero() {
        return None;
    }
    parts
        .iter()
        .all(|(l, k)| coef(*l) == Some(lambda * *k))
        .then_some(lambda)
}
