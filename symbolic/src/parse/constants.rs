//! The parts of the model language that a jointed model adds (SPEC section 9): decimal numbers,
//! the values of constants (`= [0, 0, 0.1]`), a frame's joint to its parent, and `gravity`.
//!
//! Numbers are read exactly, as rationals: `0.1` is 1/10, so a URDF's constants keep every digit
//! it wrote, and the kernels round them once, when they are emitted.

use super::{ident_name, keyword, mismatch, punct, End};
use crate::poly::Q;
use crate::syntax::{Constant, GravityDecl, JointDecl, JointKind, Name, Number};
use proc_macro2::{Literal, Span};
use syn::ext::IdentExt;
use syn::parse::ParseStream;
use syn::token;
use syn::{Error, Ident, Lit, Token};

/// The joint keywords after `frame NAME in PARENT`, and the kinds they name.
pub(super) const JOINT_KINDS: [(&str, JointKind); 7] = [
    ("revolute", JointKind::Revolute),
    ("continuous", JointKind::Revolute),
    ("prismatic", JointKind::Prismatic),
    ("fixed", JointKind::Fixed),
    ("spherical", JointKind::Spherical),
    ("planar", JointKind::Planar),
    ("floating", JointKind::Floating),
];

/// A decimal number, optionally negative: `2`, `-0.25`, `1e-3`, `6.02E23`.
pub(super) fn number(input: ParseStream, end: End, message: &str) -> syn::Result<Number> {
    let minus: Option<Token![-]> = input.parse()?;
    if input.cursor().literal().is_none() {
        return Err(mismatch(input, end, message));
    }
    let token: Literal = input.parse()?;
    let span = minus.map_or(token.span(), |m| {
        m.span.join(token.span()).unwrap_or(token.span())
    });
    let text = token.to_string();
    if text.len() > 1
        && text.starts_with('0')
        && text[1..].starts_with(['x', 'o', 'b', 'X', 'O', 'B'])
    {
        return Err(Error::new(
            span,
            format!("{message}: `{text}` is not a decimal number"),
        ));
    }
    let digits = match Lit::new(token) {
        Lit::Int(int) if int.suffix().is_empty() => int.base10_digits().to_owned(),
        Lit::Float(float) if float.suffix().is_empty() => float.base10_digits().to_owned(),
        _ => return Err(Error::new(span, format!("{message}, found `{text}`"))),
    };
    let value = decimal(&digits).ok_or_else(|| {
        Error::new(
            span,
            format!("the number `{text}` is too large or too small to hold exactly"),
        )
    })?;
    Ok(Number {
        value: if minus.is_some() { -value } else { value },
        span,
    })
}

/// The exact value of `123.45e-6`; `None` if numerator or denominator overflow an `i128`.
pub fn decimal(text: &str) -> Option<Q> {
    let text = text.replace('_', "");
    let (mantissa, exponent) = match text.find(['e', 'E']) {
        Some(i) => (&text[..i], text[i + 1..].parse::<i32>().ok()?),
        None => (text.as_str(), 0),
    };
    let (whole, fraction) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let mut numer: i128 = 0;
    for c in whole.chars().chain(fraction.chars()) {
        numer = numer
            .checked_mul(10)?
            .checked_add(c.to_digit(10)? as i128)?;
    }
    let shift = exponent.checked_sub(fraction.len() as i32)?;
    let power = 10i128.checked_pow(shift.unsigned_abs())?;
    Some(if shift >= 0 {
        Q::from(numer.checked_mul(power)?)
    } else {
        Q::new(numer, power)
    })
}

/// `[n, n, n]`.
fn triple(input: ParseStream, end: End, what: &str) -> syn::Result<[Number; 3]> {
    if !input.peek(token::Bracket) {
        return Err(mismatch(
            input,
            end,
            &format!("expected `[x, y, z]` for {what}"),
        ));
    }
    let content;
    let brackets = syn::bracketed!(content in input);
    let inner = End {
        span: brackets.span.close(),
        what: "`]`",
    };
    let message = format!("expected a number in {what}");
    let comma = format!("{what} needs three numbers: expected `,`");
    let a = number(&content, inner, &message)?;
    punct::<Token![,]>(&content, inner, &comma)?;
    let b = number(&content, inner, &message)?;
    punct::<Token![,]>(&content, inner, &comma)?;
    let c = number(&content, inner, &message)?;
    let _: Option<Token![,]> = content.parse()?;
    if !content.is_empty() {
        return Err(mismatch(
            &content,
            inner,
            &format!("expected `]` after three numbers in {what}"),
        ));
    }
    Ok([a, b, c])
}

/// `= n` or `= [n, n, n]` or `= [[..], [..], [..]]`, after a constant's names; `None` without
/// `=`.
pub(super) fn constant(
    input: ParseStream,
    end: End,
    what: &str,
    name: &str,
) -> syn::Result<Option<Constant>> {
    if input.parse::<Option<Token![=]>>()?.is_none() {
        return Ok(None);
    }
    let of = format!("the value of `{name}`");
    Ok(Some(match what {
        "scalar" => Constant::Scalar(number(input, end, &format!("expected a number for {of}"))?),
        "vector" => Constant::Vector(triple(input, end, &of)?),
        _ => {
            if !input.peek(token::Bracket) {
                let message = format!("expected `[[..], [..], [..]]`, the rows of {of}");
                return Err(mismatch(input, end, &message));
            }
            let content;
            let brackets = syn::bracketed!(content in input);
            let inner = End {
                span: brackets.span.close(),
                what: "`]`",
            };
            let row = |content: ParseStream| triple(content, inner, &format!("a row of {of}"));
            let a = row(&content)?;
            punct::<Token![,]>(
                &content,
                inner,
                &format!("expected `,` between the rows of {of}"),
            )?;
            let b = row(&content)?;
            punct::<Token![,]>(
                &content,
                inner,
                &format!("expected `,` between the rows of {of}"),
            )?;
            let c = row(&content)?;
            let _: Option<Token![,]> = content.parse()?;
            if !content.is_empty() {
                let message = format!("expected `]` after three rows in {of}");
                return Err(mismatch(&content, inner, &message));
            }
            Constant::Tensor(Box::new([a, b, c]))
        }
    }))
}

/// The joint after `frame NAME in PARENT`, its kind keyword already peeked: `planar;`,
/// `revolute j1 { origin o; rpy [..]; axis a; }`.
pub(super) fn joint(input: ParseStream, end: End, frame: &Name) -> syn::Result<JointDecl> {
    let keyword_ident = input.call(Ident::parse_any)?;
    let word = keyword_ident.to_string();
    let mut kind = JOINT_KINDS
        .iter()
        .find(|(k, _)| *k == word)
        .map(|(_, kind)| *kind)
        .expect("the caller peeked a joint keyword");
    // `fixed;` is a base rigidly the root's; `fixed NAME { .. }` a joint.
    if kind == JointKind::Fixed && input.peek(Token![;]) {
        kind = JointKind::FixedBase;
    }
    let kind_span = keyword_ident.span();
    let mut decl = JointDecl {
        kind,
        kind_span,
        name: None,
        origin: None,
        rpy: None,
        axis: None,
    };
    if matches!(
        kind,
        JointKind::Planar | JointKind::Floating | JointKind::FixedBase
    ) {
        let message = format!("expected `;` after `frame {} in ... {word}`", frame.text);
        punct::<Token![;]>(input, end, &message)?;
        return Ok(decl);
    }
    let name = ident_name(
        input,
        end,
        &format!("expected the joint's name after `{word}`"),
    )?;
    if !input.peek(token::Brace) {
        let message = format!("expected `{{` after `{word} {}`", name.text);
        return Err(mismatch(input, end, &message));
    }
    let content;
    let braces = syn::braced!(content in input);
    let inner = End::of_group(&braces.span, "`}`");
    let expected = format!(
        "expected `origin`, `rpy` or `axis` in joint `{}`",
        name.text
    );
    while !content.is_empty() {
        if content.cursor().ident().is_none() {
            return Err(mismatch(&content, inner, &expected));
        }
        let key = content.call(Ident::parse_any)?;
        let twice = || {
            Error::new(
                key.span(),
                format!("`{key}` given twice in joint `{}`", name.text),
            )
        };
        match key.to_string().as_str() {
            "origin" | "axis" => {
                let slot = if key == "origin" {
                    &mut decl.origin
                } else {
                    &mut decl.axis
                };
                if slot.is_some() {
                    return Err(twice());
                }
                let message = format!("expected a vector name after `{key}`");
                *slot = Some(ident_name(&content, inner, &message)?);
            }
            "rpy" => {
                if decl.rpy.is_some() {
                    return Err(twice());
                }
                decl.rpy = Some(triple(&content, inner, "`rpy`")?);
            }
            _ => return Err(Error::new(key.span(), format!("{expected}, found `{key}`"))),
        }
        let message = format!("expected `;` after `{key} ...` in joint `{}`", name.text);
        punct::<Token![;]>(&content, inner, &message)?;
    }
    let needs_axis = matches!(kind, JointKind::Revolute | JointKind::Prismatic);
    match (&decl.axis, needs_axis) {
        (None, true) => {
            return Err(Error::new(
                braces.span.close(),
                format!("joint `{}` needs an axis: write `axis a;`", name.text),
            ))
        }
        (Some(axis), false) => {
            return Err(Error::new(
                axis.span,
                format!("a {word} joint has no axis (joint `{}`)", name.text),
            ))
        }
        _ => {}
    }
    decl.name = Some(name);
    Ok(decl)
}

/// `gravity [x, y, z] in F;`, after the keyword.
pub(super) fn gravity(input: ParseStream, end: End, start: Span) -> syn::Result<GravityDecl> {
    let value = triple(input, end, "`gravity`")?;
    keyword(
        input,
        end,
        "in",
        "expected `in FRAME` after `gravity [x, y, z]`",
    )?;
    let frame = super::frame_name(input, end)?;
    punct::<Token![;]>(
        input,
        end,
        "expected `;` after `gravity [x, y, z] in FRAME`",
    )?;
    Ok(GravityDecl {
        value,
        frame,
        span: start,
    })
}

#[cfg(test)]
mod tests {
    use super::decimal;
    use crate::poly::Q;

    #[test]
    fn decimals_are_exact() {
        assert_eq!(decimal("0.1"), Some(Q::new(1, 10)));
        assert_eq!(decimal("2"), Some(Q::from(2)));
        assert_eq!(decimal("1e-3"), Some(Q::new(1, 1000)));
        assert_eq!(decimal("1.5E2"), Some(Q::from(150)));
        assert_eq!(
            decimal("0.30000000000000004"),
            Some(Q::new(30000000000000004, 100000000000000000))
        );
        assert_eq!(decimal("1e400"), None);
    }
}
