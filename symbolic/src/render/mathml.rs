//! MathML Core markup for the paper's notation: the elements that [`super::Renderer`] assembles.
//!
//! Letters are identifiers (`<mi>`, italic when a single Latin letter, as in the paper), digits
//! numbers (`<mn>`), so `p_CO1` becomes p with the subscript C O 1, as LaTeX's `\bar p_{CO1}`.

/// An identifier; upper-case Greek is upright, as in LaTeX.
pub(super) fn ident(s: &str) -> String {
    let upright_greek = s.chars().count() == 1 && s.chars().all(|c| ('Α'..='Ω').contains(&c));
    if upright_greek {
        format!("<mi mathvariant=\"normal\">{s}</mi>")
    } else {
        format!("<mi>{s}</mi>")
    }
}

/// A subscript written as text (`CO1`, `0`, `A`): letters one identifier each, digit runs numbers.
pub(super) fn subscript(s: &str) -> String {
    let mut parts = Vec::new();
    let mut digits = String::new();
    for c in s.chars() {
        if c.is_ascii_digit() {
            digits.push(c);
            continue;
        }
        if !digits.is_empty() {
            parts.push(format!("<mn>{}</mn>", std::mem::take(&mut digits)));
        }
        parts.push(ident(&c.to_string()));
    }
    if !digits.is_empty() {
        parts.push(format!("<mn>{digits}</mn>"));
    }
    row(parts)
}

/// One element, or several in an `<mrow>`.
pub(super) fn row(mut parts: Vec<String>) -> String {
    if parts.len() == 1 {
        parts.pop().expect("one part")
    } else {
        format!("<mrow>{}</mrow>", parts.concat())
    }
}

/// `base` with a bar over it: a vector in the paper's notation.
pub(super) fn bar(base: &str) -> String {
    format!("<mover accent=\"true\">{base}<mo>&#xAF;</mo></mover>")
}

/// `base` with an optional subscript and superscript.
pub(super) fn scripts(base: &str, sub: Option<&str>, sup: Option<&str>) -> String {
    match (sub, sup) {
        (None, None) => base.to_string(),
        (Some(b), None) => format!("<msub>{base}{b}</msub>"),
        (None, Some(p)) => format!("<msup>{base}{p}</msup>"),
        (Some(b), Some(p)) => format!("<msubsup>{base}{b}{p}</msubsup>"),
    }
}

/// The derivative operator's numerator and denominator, `d̃ₖⁿ` (or `dⁿ` in the inertial frame,
/// `frame` = `None`) over `dtⁿ`.
pub(super) fn operator(frame: Option<&str>, order: u32) -> (String, String) {
    let pow = (order > 1).then(|| format!("<mn>{order}</mn>"));
    let d = match frame {
        Some(f) => scripts(
            "<mover accent=\"true\"><mi>d</mi><mo>&#x2DC;</mo></mover>",
            Some(&subscript(f)),
            pow.as_deref(),
        ),
        None => scripts("<mi>d</mi>", None, pow.as_deref()),
    };
    let dt = format!(
        "<mrow><mi>d</mi>{}</mrow>",
        scripts("<mi>t</mi>", None, pow.as_deref())
    );
    (d, dt)
}

/// An operator token.
pub(super) fn op(s: &str) -> String {
    format!("<mo>{s}</mo>")
}

/// A binary operator token, spaced as one wherever it stands.
pub(super) fn infix(s: &str) -> String {
    format!("<mo form=\"infix\">{s}</mo>")
}

/// A number token.
pub(super) fn num(s: &str) -> String {
    format!("<mn>{s}</mn>")
}
