//! The parser of the model language: model text or proc-macro tokens to a [`ModelAst`].
//!
//! Text is first split into tokens by proc-macro2, so a model file and the body of the proc macro
//! go through the same parser: `//` comments vanish in the tokenizer and `///` doc comments arrive
//! as `#[doc = "..."]` attributes. The parser is a recursive descent over syn's `ParseStream`; every
//! keyword is a contextual identifier, so `fixed` can name a mode and `d` a symbol.
//!
//! The parser must survive arbitrary input: it never panics, and since syn and the later passes
//! recurse over nested tokens and expressions, nesting is capped at 64 levels before syn sees the
//! tokens and again while expressions are built. A chain `a + b + c ...` nests too, to the left,
//! one level per operator, so an expression also has at most 1000 of them.

use crate::error::ModelError;
use crate::syntax::{
    BodyDecl, DeriveDecl, Expr, ExprKind, FrameDecl, Item, LetDecl, ModeDecl, ModelAst, Motion,
    Name, PrintedBody, PrintedDecl, Rule, ScalarDecl, VectorDecl,
};
use proc_macro2::{Delimiter, Literal, Span, TokenStream, TokenTree};
use syn::ext::IdentExt;
use syn::parse::{Parse, ParseStream, Parser};
use syn::token::{self, Token};
use syn::{Error, Ident, Lit, Token};

mod constants;
pub use constants::decimal;

/// How deeply brackets and expressions (parentheses, calls, derivatives, unary minus) may nest.
const MAX_DEPTH: usize = 64;

/// How many binary operators one expression may have: with [`MAX_DEPTH`] this bounds the depth of
/// every expression tree, which later passes (and dropping it) walk recursively.
const MAX_OPERATORS: usize = 1000;

const TOO_DEEP: &str = "expression nested too deeply (limit 64)";
const TOO_LONG: &str = "expression too long (limit 1000 operators): split it with `let`";
// The items of the mechanism first, then the one that states a paper's printed form.
const ITEM_EXPECTED: &str = "expected `frame`, `vector`, `scalar`, `tensor`, `body`, `let`, \
     `mode`, `derive` or `gravity`, or a `printed` form";
const BAD_ATTRIBUTE: &str = "unexpected attribute, only `///` doc comments are allowed";
const FRAME_EXPECTED: &str = "expected a frame name (an identifier or an integer)";
const FLOAT: &str = "only integer literals are allowed (write 1/2, not 0.5)";
const AMBIGUOUS_CROSS: &str =
    "ambiguous chain of cross products: write `a ^ (b ^ c)` or `(a ^ b) ^ c`";
const DIVISOR: &str = "`/` needs a nonzero integer literal on its right";

/// Parses a model from its source text (a model file). Spans carry line/column.
///
/// A byte order mark at the start, which some editors write, is no part of the text: the
/// tokenizer would count it as the first column of line 1.
pub fn parse_model(src: &str) -> Result<ModelAst, ModelError> {
    let src = src.strip_prefix('\u{feff}').unwrap_or(src);
    let tokens = src
        .parse::<TokenStream>()
        .map_err(|error| lex_error(src, &error))?;
    parse_model_tokens(tokens)
}

/// Parses a model from tokens (the proc macro's input).
pub fn parse_model_tokens(tokens: TokenStream) -> Result<ModelAst, ModelError> {
    check_nesting(&tokens)?;
    let end = End {
        span: last_span(&tokens),
        what: "end of input",
    };
    let parser = |input: ParseStream| model(input, end);
    Ok(parser.parse2(tokens)?)
}

/// Names the problem behind a tokenizer error: proc-macro2 only says where it gave up, so look at
/// the source there.
fn lex_error(src: &str, error: &proc_macro2::LexError) -> ModelError {
    let start = error.span().start();
    let line = start
        .line
        .checked_sub(1)
        .and_then(|line| src.split('\n').nth(line))
        .unwrap_or_default();
    let mut rest = line.chars().skip(start.column);
    let message = match (rest.next(), rest.next()) {
        (Some(open @ ('(' | '[' | '{')), _) => format!("unclosed `{open}`"),
        (Some(close @ (')' | ']' | '}')), _) => format!("unmatched `{close}`"),
        (Some('"'), _) => "invalid or unterminated string literal".to_owned(),
        (Some('/'), Some('*')) => "unterminated block comment".to_owned(),
        (Some(c), _) if c.is_ascii_graphic() => format!("invalid token starting with `{c}`"),
        (Some(c), _) => format!("unexpected character `{}`", c.escape_debug()),
        (None, _) => format!("cannot read the model: {error}"),
    };
    ModelError::new(error.span(), message)
}

/// Rejects brackets nested deeper than [`MAX_DEPTH`]: syn's token buffer recurses into every group,
/// so this walk (with its own stack) has to come first.
fn check_nesting(tokens: &TokenStream) -> Result<(), ModelError> {
    let mut stack = vec![tokens.clone().into_iter()];
    while let Some(level) = stack.last_mut() {
        match level.next() {
            Some(TokenTree::Group(group)) => {
                if stack.len() > MAX_DEPTH {
                    return Err(ModelError::new(group.span_open(), TOO_DEEP));
                }
                stack.push(group.stream().into_iter());
            }
            Some(_) => {}
            None => {
                stack.pop();
            }
        }
    }
    Ok(())
}

/// The span of the last token, where an item cut short by the end of the input is reported.
fn last_span(tokens: &TokenStream) -> Span {
    match tokens.clone().into_iter().last() {
        Some(TokenTree::Group(group)) => group.span_close(),
        Some(token) => token.span(),
        None => Span::call_site(),
    }
}

/// Where the tokens being parsed run out: the span to blame and how to name what is there.
///
/// Inside a group that is its closing delimiter; at the top level syn would blame a span with no
/// position, so the last token stands in for the end of the input.
#[derive(Clone, Copy)]
struct End {
    span: Span,
    what: &'static str,
}

impl End {
    fn of_group(delimiters: &proc_macro2::extra::DelimSpan, what: &'static str) -> Self {
        End {
            span: delimiters.close(),
            what,
        }
    }
}

/// An error at the next token: `message` (what was expected), then what was found instead.
fn mismatch(input: ParseStream, end: End, message: &str) -> Error {
    match input.cursor().token_tree() {
        Some((token, _)) => Error::new(
            input.span(),
            format!("{message}, found {}", describe(&token)),
        ),
        None => Error::new(end.span, format!("{message}, found {}", end.what)),
    }
}

/// A token as an error message shows it; a group by its opening delimiter only.
fn describe(token: &TokenTree) -> String {
    let text = match token {
        TokenTree::Group(group) => match group.delimiter() {
            Delimiter::Parenthesis => "(".to_owned(),
            Delimiter::Bracket => "[".to_owned(),
            Delimiter::Brace => "{".to_owned(),
            Delimiter::None => group.stream().to_string(),
        },
        TokenTree::Punct(punct) => punct.as_char().to_string(),
        other => other.to_string(),
    };
    format!("`{}`", one_line(&text))
}

/// A token's text fit for a one-line message: line breaks and tabs escaped, long text cut.
fn one_line(text: &str) -> String {
    const MAX: usize = 40;
    let escaped: String = text
        .chars()
        .flat_map(|c| match c {
            '\n' | '\r' | '\t' => c.escape_default().collect::<Vec<_>>(),
            c => vec![c],
        })
        .collect();
    if escaped.chars().count() > MAX {
        let cut: String = escaped.chars().take(MAX).collect();
        format!("{cut}…")
    } else {
        escaped
    }
}

/// The span from `first` to `last`, or just `first` where spans cannot be joined.
fn join(first: Span, last: Span) -> Span {
    first.join(last).unwrap_or(first)
}

/// Names as a declaration lists them, for messages: `a, b`.
fn list(names: &[Name]) -> String {
    let texts: Vec<&str> = names.iter().map(|name| name.text.as_str()).collect();
    texts.join(", ")
}

/// `item*`, up to the end of the input.
fn model(input: ParseStream, end: End) -> syn::Result<ModelAst> {
    let mut items = Vec::new();
    while !input.is_empty() {
        items.push(item(input, end)?);
    }
    Ok(ModelAst { items })
}

/// One item, with the doc comments before it.
fn item(input: ParseStream, end: End) -> syn::Result<Item> {
    let doc = doc_comments(input)?;
    if input.cursor().ident().is_none() {
        return Err(mismatch(input, end, ITEM_EXPECTED));
    }
    let keyword = input.call(Ident::parse_any)?;
    Ok(match keyword.to_string().as_str() {
        "frame" => Item::Frame(frame(input, end, doc)?),
        "vector" => Item::Vector(vector(input, end, doc, "vector")?),
        "scalar" => Item::Scalar(scalar(input, end, doc)?),
        "tensor" => Item::Tensor(vector(input, end, doc, "tensor")?),
        "gravity" => Item::Gravity(constants::gravity(input, end, keyword.span())?),
        "body" => Item::Body(body(input, end, doc)?),
        "let" => {
            let (name, value) = definition(input, end, "let")?;
            Item::Let(LetDecl { doc, name, value })
        }
        "mode" => Item::Mode(mode(input, end, doc)?),
        "derive" => {
            let (name, value) = definition(input, end, "derive")?;
            Item::Derive(DeriveDecl { doc, name, value })
        }
        "printed" => Item::Printed(printed(input, end, doc)?),
        _ => {
            return Err(Error::new(
                keyword.span(),
                format!("{ITEM_EXPECTED}, found `{keyword}`"),
            ))
        }
    })
}

/// Collects the `///` doc comments before an item, trimmed.
///
/// They are taken apart by hand rather than with `syn::Attribute::parse_outer`, which parses the
/// value of `#[name = value]` as a Rust expression with unbounded recursion.
fn doc_comments(input: ParseStream) -> syn::Result<Vec<String>> {
    let mut doc = Vec::new();
    // A `#` not followed by `[` (or `![`) is no attribute: leave it to the caller's error.
    while input.peek(Token![#]) && (input.peek2(token::Bracket) || input.peek2(Token![!])) {
        let pound: Token![#] = input.parse()?;
        // `//!` comments arrive as inner attributes, `#![doc = "..."]`.
        let inner: Option<Token![!]> = input.parse()?;
        if !input.peek(token::Bracket) {
            return Err(Error::new(pound.span, BAD_ATTRIBUTE));
        }
        let content;
        let brackets = syn::bracketed!(content in input);
        match doc_text(&content) {
            Some(text) if inner.is_none() => doc.push(text),
            _ => {
                return Err(Error::new(
                    join(pound.span, brackets.span.close()),
                    BAD_ATTRIBUTE,
                ))
            }
        }
    }
    Ok(doc)
}

/// The trimmed text of `doc = "..."`, the inside of a doc comment's attribute; `None` for anything
/// else.
fn doc_text(content: ParseStream) -> Option<String> {
    let key = content.call(Ident::parse_any).ok()?;
    content.parse::<Token![=]>().ok()?;
    let value: Literal = content.parse().ok()?;
    match Lit::new(value) {
        Lit::Str(text) if key == "doc" && content.is_empty() => {
            Some(text.value().trim().to_owned())
        }
        _ => None,
    }
}

/// `frame NAME ("in" NAME "turns" IDENT)? ";"`, after the keyword.
fn frame(input: ParseStream, end: End, doc: Vec<String>) -> syn::Result<FrameDecl> {
    let name = frame_name(input, end)?;
    if !peek_keyword(input, "in") {
        let message = format!("expected `in` or `;` after `frame {}`", name.text);
        punct::<Token![;]>(input, end, &message)?;
        return Ok(FrameDecl {
            doc,
            name,
            parent: None,
            joint: None,
        });
    }
    input.call(Ident::parse_any)?;
    let parent = frame_name(input, end)?;
    if constants::JOINT_KINDS
        .iter()
        .any(|(k, _)| peek_keyword(input, k))
    {
        let joint = constants::joint(input, end, &name)?;
        return Ok(FrameDecl {
            doc,
            name,
            parent: Some((parent, None)),
            joint: Some(joint),
        });
    }
    let message = format!(
        "expected `turns` or a joint (`revolute`, `prismatic`, `fixed`, `spherical`, `planar`, `floating`) after `frame {} in {}`",
        name.text, parent.text
    );
    keyword(input, end, "turns", &message)?;
    let omega = ident_name(
        input,
        end,
        "expected the name of the angular velocity after `turns`",
    )?;
    let message = format!(
        "expected `;` after `frame {} in {} turns {}`",
        name.text, parent.text, omega.text
    );
    punct::<Token![;]>(input, end, &message)?;
    Ok(FrameDecl {
        doc,
        name,
        parent: Some((parent, Some(omega))),
        joint: None,
    })
}

/// `vector IDENT ("," IDENT)* ("fixed" | "moves") "in" NAME ";"`, after the keyword.
fn vector(input: ParseStream, end: End, doc: Vec<String>, what: &str) -> syn::Result<VectorDecl> {
    let names = name_list(input, end, &format!("expected a {what} name"))?;
    let value = constant_of(input, end, what, &names)?;
    let motion = if peek_keyword(input, "fixed") {
        Motion::Fixed
    } else if peek_keyword(input, "moves") {
        Motion::Moves
    } else {
        let message = format!(
            "expected `,`, `fixed` or `moves` after `vector {}`",
            list(&names)
        );
        return Err(mismatch(input, end, &message));
    };
    let motion_keyword = input.call(Ident::parse_any)?;
    keyword(
        input,
        end,
        "in",
        &format!("expected `in` after `{motion_keyword}`"),
    )?;
    let frame = frame_name(input, end)?;
    let message = format!(
        "expected `;` after `{what} {} {motion_keyword} in {}`",
        list(&names),
        frame.text
    );
    punct::<Token![;]>(input, end, &message)?;
    if value.is_some() && motion == Motion::Moves {
        return Err(Error::new(
            motion_keyword.span(),
            format!(
                "a constant is fixed in its frame: write `{what} {} = ... fixed in {}`",
                names[0].text, frame.text
            ),
        ));
    }
    Ok(VectorDecl {
        doc,
        names,
        motion,
        motion_span: motion_keyword.span(),
        frame,
        value,
    })
}

/// `body IDENT "in" NAME "{" ("mass" IDENT ";" | "at" expr ";" | "inertia" IDENT ";" |
/// "spin" IDENT ";")* "}"`, after the keyword; `mass` once, the others at most once.
fn body(input: ParseStream, end: End, doc: Vec<String>) -> syn::Result<BodyDecl> {
    let name = ident_name(input, end, "expected a body name")?;
    let message = format!("expected `in` after `body {}`", name.text);
    keyword(input, end, "in", &message)?;
    let frame = frame_name(input, end)?;
    if !input.peek(token::Brace) {
        let message = format!("expected `{{` after `body {} in {}`", name.text, frame.text);
        return Err(mismatch(input, end, &message));
    }
    let content;
    let braces = syn::braced!(content in input);
    let inner = End::of_group(&braces.span, "`}`");
    let (mut mass, mut at, mut inertia, mut spin) = (None, None, None, None);
    let expected = format!(
        "expected `mass`, `at`, `inertia` or `spin` in body `{}`",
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
                format!("`{key}` given twice in body `{}`", name.text),
            )
        };
        match key.to_string().as_str() {
            "at" => {
                if at.is_some() {
                    return Err(twice());
                }
                at = Some(expr(&content, inner, 0, &mut Operators(0))?);
            }
            "mass" | "inertia" | "spin" => {
                let slot = match key.to_string().as_str() {
                    "mass" => &mut mass,
                    "inertia" => &mut inertia,
                    _ => &mut spin,
                };
                if slot.is_some() {
                    return Err(twice());
                }
                *slot = Some(ident_name(
                    &content,
                    inner,
                    &format!("expected a symbol name after `{key}`"),
                )?);
            }
            _ => return Err(Error::new(key.span(), format!("{expected}, found `{key}`"))),
        }
        let message = format!("expected `;` after `{key} ...` in body `{}`", name.text);
        punct::<Token![;]>(&content, inner, &message)?;
    }
    let mass = mass.ok_or_else(|| {
        Error::new(
            braces.span.close(),
            format!("body `{}` needs a mass: write `mass m;`", name.text),
        )
    })?;
    Ok(BodyDecl {
        doc,
        name,
        frame,
        mass,
        at,
        inertia,
        spin,
    })
}

/// `scalar IDENT ("," IDENT)* ";"`, after the keyword.
fn scalar(input: ParseStream, end: End, doc: Vec<String>) -> syn::Result<ScalarDecl> {
    let names = name_list(input, end, "expected a scalar name")?;
    let value = constant_of(input, end, "scalar", &names)?;
    let message = format!("expected `,` or `;` after `scalar {}`", list(&names));
    punct::<Token![;]>(input, end, &message)?;
    Ok(ScalarDecl { doc, names, value })
}

/// The value of a constant, `= ...`, if one is given; only one name can have a value.
fn constant_of(
    input: ParseStream,
    end: End,
    what: &str,
    names: &[Name],
) -> syn::Result<Option<crate::syntax::Constant>> {
    if input.peek(Token![=]) && names.len() > 1 {
        return Err(Error::new(
            input.span(),
            format!(
                "a value belongs to one {what}: declare `{}` on its own to give it one",
                names[names.len() - 1].text
            ),
        ));
    }
    constants::constant(input, end, what, &names[0].text)
}

/// `IDENT "=" expr ";"`, the rest of a `let` or `derive` item.
fn definition(input: ParseStream, end: End, keyword: &str) -> syn::Result<(Name, Expr)> {
    let name = ident_name(input, end, &format!("expected a name after `{keyword}`"))?;
    let message = format!("expected `=` after `{keyword} {}`", name.text);
    punct::<Token![=]>(input, end, &message)?;
    let value = expr(input, end, 0, &mut Operators(0))?;
    let message = format!("expected `;` after `{keyword} {} = ...`", name.text);
    punct::<Token![;]>(input, end, &message)?;
    Ok((name, value))
}

/// `STRING "of" IDENT "in" IDENT ("=" expr | "ill_formed" STRING ("reading" expr)?) ";"`, after
/// the keyword `printed`.
fn printed(input: ParseStream, end: End, doc: Vec<String>) -> syn::Result<PrintedDecl> {
    let label = string(
        input,
        end,
        "expected the label of the printed form, a string such as \"(7)\"",
    )?;
    let head = format!("printed \"{}\"", label.text);
    keyword(input, end, "of", &format!("expected `of` after `{head}`"))?;
    let equation = ident_name(input, end, "expected the name of an equation after `of`")?;
    let head = format!("{head} of {}", equation.text);
    keyword(input, end, "in", &format!("expected `in` after `{head}`"))?;
    let mode = ident_name(input, end, "expected the name of a mode after `in`")?;
    let head = format!("{head} in {}", mode.text);
    let body = if input.parse::<Option<Token![=]>>()?.is_some() {
        let form = expr(input, end, 0, &mut Operators(0))?;
        punct::<Token![;]>(input, end, &format!("expected `;` after `{head} = ...`"))?;
        PrintedBody::Form(form)
    } else if peek_keyword(input, "ill_formed") {
        input.call(Ident::parse_any)?;
        let reason = string(
            input,
            end,
            "expected the reason, a string, after `ill_formed`",
        )?;
        let reading = if peek_keyword(input, "reading") {
            input.call(Ident::parse_any)?;
            let reading = expr(input, end, 0, &mut Operators(0))?;
            let message = format!("expected `;` after `{head} ill_formed \"...\" reading ...`");
            punct::<Token![;]>(input, end, &message)?;
            Some(reading)
        } else {
            let message = format!("expected `reading` or `;` after `{head} ill_formed \"...\"`");
            punct::<Token![;]>(input, end, &message)?;
            None
        };
        PrintedBody::IllFormed {
            reason: reason.text,
            reading,
        }
    } else {
        let message = format!("expected `=` or `ill_formed` after `{head}`");
        return Err(mismatch(input, end, &message));
    };
    Ok(PrintedDecl {
        doc,
        label,
        equation,
        mode,
        body,
    })
}

/// A string literal without suffix, as its value and span; `message` says what something else
/// should have been.
fn string(input: ParseStream, end: End, message: &str) -> syn::Result<Name> {
    if input.cursor().literal().is_none() {
        return Err(mismatch(input, end, message));
    }
    let token: Literal = input.parse()?;
    let span = token.span();
    let text = token.to_string();
    match Lit::new(token) {
        Lit::Str(s) if s.suffix().is_empty() => Ok(Name {
            text: s.value(),
            span,
        }),
        _ => Err(Error::new(
            span,
            format!("{message}, found `{}`", one_line(&text)),
        )),
    }
}

/// `mode IDENT "{" rule* "}"`, after the keyword.
fn mode(input: ParseStream, end: End, doc: Vec<String>) -> syn::Result<ModeDecl> {
    let name = ident_name(input, end, "expected a mode name")?;
    if !input.peek(token::Brace) {
        let message = format!("expected `{{` after `mode {}`", name.text);
        return Err(mismatch(input, end, &message));
    }
    let content;
    let braces = syn::braced!(content in input);
    let inner = End::of_group(&braces.span, "`}`");
    let mut rules = Vec::new();
    while !content.is_empty() {
        rules.push(rule(&content, inner, &name)?);
    }
    Ok(ModeDecl { doc, name, rules })
}

/// One rule of the mode `mode`.
fn rule(input: ParseStream, end: End, mode: &Name) -> syn::Result<Rule> {
    if input.peek(Token![#]) {
        return Err(Error::new(
            input.span(),
            "doc comments are allowed only on items, not on the rules of a mode",
        ));
    }
    let expected = format!(
        "expected `zero`, `fixed` or `small` in mode `{}`",
        mode.text
    );
    if input.cursor().ident().is_none() {
        return Err(mismatch(input, end, &expected));
    }
    let keyword = input.call(Ident::parse_any)?;
    match keyword.to_string().as_str() {
        "zero" => Ok(Rule::Zero(rule_names(input, end, "zero")?)),
        "fixed" => Ok(Rule::Fixed(rule_names(input, end, "fixed")?)),
        "small" => small(input, end),
        _ => Err(Error::new(
            keyword.span(),
            format!("{expected}, found `{keyword}`"),
        )),
    }
}

/// `IDENT ("," IDENT)* ";"`, the rest of a `zero` or `fixed` rule.
fn rule_names(input: ParseStream, end: End, rule: &str) -> syn::Result<Vec<Name>> {
    let names = name_list(
        input,
        end,
        &format!("expected a symbol name after `{rule}`"),
    )?;
    let message = format!("expected `,` or `;` after `{rule} {}`", list(&names));
    punct::<Token![;]>(input, end, &message)?;
    Ok(names)
}

/// `IDENT ("," IDENT)* "degree" INTEGER ";"`, the rest of a `small` rule.
fn small(input: ParseStream, end: End) -> syn::Result<Rule> {
    let names = name_list(input, end, "expected a symbol name after `small`")?;
    let message = format!("expected `,` or `degree` after `small {}`", list(&names));
    keyword(input, end, "degree", &message)?;
    let (value, degree_span) = int_literal(input, end, "expected an integer after `degree`")?;
    let degree = positive(
        value,
        degree_span,
        "the degree",
        &format!("from 1 to {}", u32::MAX),
    )?;
    let message = format!(
        "expected `;` after `small {} degree {degree}`",
        list(&names)
    );
    punct::<Token![;]>(input, end, &message)?;
    Ok(Rule::Small {
        names,
        degree,
        degree_span,
    })
}

/// `IDENT ("," IDENT)*`; `message` says what a missing name should have been.
fn name_list(input: ParseStream, end: End, message: &str) -> syn::Result<Vec<Name>> {
    let mut names = vec![ident_name(input, end, message)?];
    while input.parse::<Option<Token![,]>>()?.is_some() {
        names.push(ident_name(input, end, message)?);
    }
    Ok(names)
}

/// An identifier as a name; a raw identifier `r#x` names `x`.
fn ident_name(input: ParseStream, end: End, message: &str) -> syn::Result<Name> {
    if input.cursor().ident().is_none() {
        return Err(mismatch(input, end, message));
    }
    let ident = input.call(Ident::parse_any)?;
    Ok(Name {
        text: ident.unraw().to_string(),
        span: ident.span(),
    })
}

/// A frame's name: an identifier, or an integer literal such as `0` (named by its value, so `00`
/// is `0`).
fn frame_name(input: ParseStream, end: End) -> syn::Result<Name> {
    if input.cursor().literal().is_none() {
        return ident_name(input, end, FRAME_EXPECTED);
    }
    let (value, span) = int_literal(input, end, FRAME_EXPECTED)?;
    Ok(Name {
        text: value.to_string(),
        span,
    })
}

/// An unsuffixed integer literal that fits in an `i64`; `message` says what something else should
/// have been.
fn int_literal(input: ParseStream, end: End, message: &str) -> syn::Result<(i64, Span)> {
    if input.cursor().literal().is_none() {
        return Err(mismatch(input, end, message));
    }
    let token: Literal = input.parse()?;
    let span = token.span();
    let text = token.to_string();
    match Lit::new(token) {
        Lit::Int(int) if !int.suffix().is_empty() => Err(Error::new(
            span,
            format!(
                "integer literal `{}` must not have a suffix",
                one_line(&text)
            ),
        )),
        Lit::Int(int) => int.base10_parse().map(|value| (value, span)).map_err(|_| {
            Error::new(
                span,
                format!(
                    "integer literal `{text}` is too large (the limit is {})",
                    i64::MAX
                ),
            )
        }),
        Lit::Float(_) => Err(Error::new(span, FLOAT)),
        _ => Err(Error::new(
            span,
            format!("{message}, found `{}`", one_line(&text)),
        )),
    }
}

/// `value` as a count of at least 1 (a degree or an order), `what` naming it for the error,
/// which gives `range`, the counts accepted.
fn positive(value: i64, span: Span, what: &str, range: &str) -> syn::Result<u32> {
    u32::try_from(value)
        .ok()
        .filter(|&count| count >= 1)
        .ok_or_else(|| Error::new(span, format!("{what} must be {range}, found `{value}`")))
}

/// Whether the next token is the identifier `keyword`.
fn peek_keyword(input: ParseStream, keyword: &str) -> bool {
    input
        .cursor()
        .ident()
        .is_some_and(|(ident, _)| ident == keyword)
}

/// Consumes the identifier `expected`, or fails with `message`.
fn keyword(input: ParseStream, end: End, expected: &str, message: &str) -> syn::Result<()> {
    if !peek_keyword(input, expected) {
        return Err(mismatch(input, end, message));
    }
    input.call(Ident::parse_any)?;
    Ok(())
}

/// Consumes the punctuation `T`, or fails with `message`.
fn punct<T: Parse + Token>(input: ParseStream, end: End, message: &str) -> syn::Result<T> {
    match input.parse::<Option<T>>()? {
        Some(punct) => Ok(punct),
        None => Err(mismatch(input, end, message)),
    }
}

/// Fails with `message` unless the group being parsed is used up.
fn finish(input: ParseStream, end: End, message: &str) -> syn::Result<()> {
    if input.is_empty() {
        Ok(())
    } else {
        Err(mismatch(input, end, message))
    }
}

/// The depth inside one more level of nesting, opened at `span`, if that is within the limit.
fn nested(depth: usize, span: Span) -> syn::Result<usize> {
    if depth < MAX_DEPTH {
        Ok(depth + 1)
    } else {
        Err(Error::new(span, TOO_DEEP))
    }
}

/// The binary operators of one expression so far, counted against [`MAX_OPERATORS`].
struct Operators(usize);

impl Operators {
    /// Counts the operator written at `span`.
    fn count(&mut self, span: Span) -> syn::Result<()> {
        if self.0 == MAX_OPERATORS {
            return Err(Error::new(span, TOO_LONG));
        }
        self.0 += 1;
        Ok(())
    }
}

/// The constructor of a binary expression.
type Binary = fn(Box<Expr>, Box<Expr>) -> ExprKind;

/// `lhs OP rhs`, spanning both.
fn binary(kind: Binary, lhs: Expr, rhs: Expr) -> Expr {
    Expr {
        span: join(lhs.span, rhs.span),
        kind: kind(Box::new(lhs), Box::new(rhs)),
    }
}

/// `term (("+" | "-") term)*`, left-associative.
fn expr(input: ParseStream, end: End, depth: usize, ops: &mut Operators) -> syn::Result<Expr> {
    let mut lhs = term(input, end, depth, ops)?;
    loop {
        let (kind, span): (Binary, Span) = if let Some(plus) = input.parse::<Option<Token![+]>>()? {
            (ExprKind::Add, plus.span)
        } else if let Some(minus) = input.parse::<Option<Token![-]>>()? {
            (ExprKind::Sub, minus.span)
        } else {
            return Ok(lhs);
        };
        ops.count(span)?;
        let rhs = term(input, end, depth, ops)?;
        lhs = binary(kind, lhs, rhs);
    }
}

/// `unary (("*" | "^" | "/") unary)*`, left-associative, with at most one `^`: a chain of cross
/// products reads differently to different people, so it must be parenthesized.
fn term(input: ParseStream, end: End, depth: usize, ops: &mut Operators) -> syn::Result<Expr> {
    let mut lhs = unary(input, end, depth, ops)?;
    let mut crossed = false;
    loop {
        lhs = if let Some(star) = input.parse::<Option<Token![*]>>()? {
            ops.count(star.span)?;
            let rhs = unary(input, end, depth, ops)?;
            binary(ExprKind::Mul, lhs, rhs)
        } else if let Some(caret) = input.parse::<Option<Token![^]>>()? {
            if crossed {
                return Err(Error::new(caret.span, AMBIGUOUS_CROSS));
            }
            crossed = true;
            ops.count(caret.span)?;
            let rhs = unary(input, end, depth, ops)?;
            binary(ExprKind::Cross, lhs, rhs)
        } else if let Some(slash) = input.parse::<Option<Token![/]>>()? {
            ops.count(slash.span)?;
            let rhs = divisor(input, end)?;
            binary(ExprKind::Div, lhs, rhs)
        } else {
            return Ok(lhs);
        };
    }
}

/// The right operand of `/`: a nonzero integer literal.
fn divisor(input: ParseStream, end: End) -> syn::Result<Expr> {
    let (value, span) = int_literal(input, end, DIVISOR)?;
    if value == 0 {
        return Err(Error::new(span, format!("{DIVISOR}, found `0`")));
    }
    Ok(Expr {
        kind: ExprKind::Int(value),
        span,
    })
}

/// `"-" unary | atom`
fn unary(input: ParseStream, end: End, depth: usize, ops: &mut Operators) -> syn::Result<Expr> {
    let Some(minus) = input.parse::<Option<Token![-]>>()? else {
        return atom(input, end, depth, ops);
    };
    let operand = unary(input, end, nested(depth, minus.span)?, ops)?;
    Ok(Expr {
        span: join(minus.span, operand.span),
        kind: ExprKind::Neg(Box::new(operand)),
    })
}

/// An integer, a name, a parenthesized expression, `dot(a, b)` or a derivative.
fn atom(input: ParseStream, end: End, depth: usize, ops: &mut Operators) -> syn::Result<Expr> {
    if input.peek(token::Paren) {
        let content;
        let parens = syn::parenthesized!(content in input);
        let inner = End::of_group(&parens.span, "`)`");
        let value = expr(&content, inner, nested(depth, parens.span.open())?, ops)?;
        finish(&content, inner, "expected an operator or `)`")?;
        // The parentheses belong to the expression's tokens.
        return Ok(Expr {
            kind: value.kind,
            span: parens.span.join(),
        });
    }
    if input.cursor().literal().is_some() {
        let (value, span) = int_literal(input, end, "expected an expression")?;
        return Ok(Expr {
            kind: ExprKind::Int(value),
            span,
        });
    }
    let Some((ident, rest)) = input.cursor().ident() else {
        return Err(mismatch(input, end, "expected an expression"));
    };
    // `dot` and `d`/`dd` are operators only when their brackets follow, and names otherwise.
    if ident == "dot" && rest.group(Delimiter::Parenthesis).is_some() {
        dot(input, depth, ops)
    } else if (ident == "mass" || ident == "centre") && rest.group(Delimiter::Parenthesis).is_some()
    {
        bodies_call(input)
    } else if ident == "inertia" && rest.group(Delimiter::Parenthesis).is_some() {
        inertia(input, depth, ops)
    } else if ident == "sum" && rest.ident().is_some() {
        sum(input, end, depth, ops)
    } else if (ident == "d" || ident == "dd") && rest.group(Delimiter::Bracket).is_some() {
        derivative(input, end, depth, ops)
    } else {
        let name = ident_name(input, end, "expected an expression")?;
        Ok(Expr {
            span: name.span,
            kind: ExprKind::Name(name),
        })
    }
}

/// `("mass" | "centre") "(" IDENT ("," IDENT)* ")"`, known to start with `mass (` or
/// `centre (`.
fn bodies_call(input: ParseStream) -> syn::Result<Expr> {
    let name = input.call(Ident::parse_any)?;
    let content;
    let parens = syn::parenthesized!(content in input);
    let inner = End::of_group(&parens.span, "`)`");
    let bodies = name_list(&content, inner, "expected a body name")?;
    finish(&content, inner, "expected `,` or `)` after a body name")?;
    Ok(Expr {
        kind: if name == "mass" {
            ExprKind::Mass(bodies)
        } else {
            ExprKind::Centre(bodies)
        },
        span: join(name.span(), parens.span.close()),
    })
}

/// `"inertia" "(" IDENT ("," IDENT)* ("about" expr)? ")"`, known to start with `inertia (`.
fn inertia(input: ParseStream, depth: usize, ops: &mut Operators) -> syn::Result<Expr> {
    let name = input.call(Ident::parse_any)?;
    let content;
    let parens = syn::parenthesized!(content in input);
    let inner = End::of_group(&parens.span, "`)`");
    let bodies = name_list(&content, inner, "expected a body name")?;
    let about = if peek_keyword(&content, "about") {
        content.call(Ident::parse_any)?;
        let point = expr(&content, inner, nested(depth, parens.span.open())?, ops)?;
        Some(Box::new(point))
    } else {
        None
    };
    finish(
        &content,
        inner,
        "expected `,`, `about` or `)` after a body name",
    )?;
    Ok(Expr {
        kind: ExprKind::Inertia { bodies, about },
        span: join(name.span(), parens.span.close()),
    })
}

/// `"sum" IDENT "in" "(" IDENT ("," IDENT)* ")" "{" expr "}"`, known to start with `sum IDENT`.
fn sum(input: ParseStream, end: End, depth: usize, ops: &mut Operators) -> syn::Result<Expr> {
    let sum_keyword = input.call(Ident::parse_any)?;
    let element = ident_name(input, end, "expected the element's name after `sum`")?;
    let message = format!("expected `in` after `sum {}`", element.text);
    keyword(input, end, "in", &message)?;
    if !input.peek(token::Paren) {
        let message = format!(
            "expected `(` and the bodies after `sum {} in`",
            element.text
        );
        return Err(mismatch(input, end, &message));
    }
    let content;
    let parens = syn::parenthesized!(content in input);
    let inner = End::of_group(&parens.span, "`)`");
    let bodies = name_list(&content, inner, "expected a body name")?;
    finish(&content, inner, "expected `,` or `)` after a body name")?;
    if !input.peek(token::Brace) {
        let message = format!(
            "expected `{{` and the summand after `sum {} in (...)`",
            element.text
        );
        return Err(mismatch(input, end, &message));
    }
    let content;
    let braces = syn::braced!(content in input);
    let inner = End::of_group(&braces.span, "`}`");
    let body = expr(&content, inner, nested(depth, braces.span.open())?, ops)?;
    finish(&content, inner, "expected an operator or `}`")?;
    Ok(Expr {
        kind: ExprKind::Sum {
            element,
            bodies,
            body: Box::new(body),
        },
        span: join(sum_keyword.span(), braces.span.close()),
    })
}

/// `"dot" "(" expr "," expr ")"`, known to start with `dot (`.
fn dot(input: ParseStream, depth: usize, ops: &mut Operators) -> syn::Result<Expr> {
    let keyword = input.call(Ident::parse_any)?;
    let content;
    let parens = syn::parenthesized!(content in input);
    let inner = End::of_group(&parens.span, "`)`");
    let depth = nested(depth, parens.span.open())?;
    let lhs = expr(&content, inner, depth, ops)?;
    punct::<Token![,]>(
        &content,
        inner,
        "expected `,` after the first argument of `dot`",
    )?;
    let rhs = expr(&content, inner, depth, ops)?;
    finish(
        &content,
        inner,
        "expected `)` after the second argument of `dot`",
    )?;
    Ok(Expr {
        kind: ExprKind::Dot(Box::new(lhs), Box::new(rhs)),
        span: join(keyword.span(), parens.span.close()),
    })
}

/// `"d" "[" NAME (";" INTEGER)? "]" "(" expr ")"` or `"dd" "[" NAME "]" "(" expr ")"`, known to
/// start with `d [` or `dd [`.
fn derivative(
    input: ParseStream,
    end: End,
    depth: usize,
    ops: &mut Operators,
) -> syn::Result<Expr> {
    let operator = input.call(Ident::parse_any)?;
    let content;
    let brackets = syn::bracketed!(content in input);
    let inner = End::of_group(&brackets.span, "`]`");
    let frame = frame_name(&content, inner)?;
    let order = if operator == "dd" {
        finish(&content, inner, "expected `]` after the frame of `dd[...]`")?;
        2
    } else if content.parse::<Option<Token![;]>>()?.is_some() {
        let (value, span) = int_literal(&content, inner, "expected the order of the derivative")?;
        finish(&content, inner, "expected `]` after the order of `d[...]`")?;
        // Lowering rejects an order above the limit; a count the parser cannot hold is above it
        // too, so both errors give the limit.
        let limit = crate::poly::Limits::default().order_limit;
        positive(
            value,
            span,
            "the order of a derivative",
            &format!("from 1 to {limit} (the order limit)"),
        )?
    } else {
        finish(
            &content,
            inner,
            "expected `;` or `]` after the frame of `d[...]`",
        )?;
        1
    };
    if !input.peek(token::Paren) {
        let message = format!("expected `(` after `{operator}[...]`");
        return Err(mismatch(input, end, &message));
    }
    let content;
    let parens = syn::parenthesized!(content in input);
    let inner = End::of_group(&parens.span, "`)`");
    let value = expr(&content, inner, nested(depth, parens.span.open())?, ops)?;
    finish(&content, inner, "expected an operator or `)`")?;
    Ok(Expr {
        kind: ExprKind::Deriv {
            frame,
            order,
            expr: Box::new(value),
        },
        span: join(operator.span(), parens.span.close()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: &str = "\
/// The inertial frame.
frame A;
/// The platform frame C X_C Y_C Z_C.
frame 0 in A turns Omega;
frame 1 in 0 turns w1;
frame 2 in 1 turns w2;
vector p_CO1 fixed in 0;
vector p_O1M, p_O1j moves in 1;
vector v0 moves in A;
scalar m, m_M;
let p_CM = p_CO1 + p_O1M;
mode fixed { zero w1, w2; fixed p_O1M, p_O1j; }
mode limited { small Omega, w1, w2 degree 2; }
/// d²p_CM/dt²
derive eq7 = dd[A](p_CM);
derive eq31 = d[A](v0) + d[A; 2](p_CO1 + p_O1j) + 2 * Omega ^ (w1 ^ p_O1M) - m_M * dot(p_CO1, p_O1M) * w1 / 2;
";

    /// An expression as a prefix form, to compare trees in one line.
    fn show(expr: &Expr) -> String {
        let pair = |op: &str, a: &Expr, b: &Expr| format!("({op} {} {})", show(a), show(b));
        match &expr.kind {
            ExprKind::Name(name) => name.text.clone(),
            ExprKind::Int(value) => value.to_string(),
            ExprKind::Neg(a) => format!("(- {})", show(a)),
            ExprKind::Add(a, b) => pair("+", a, b),
            ExprKind::Sub(a, b) => pair("-", a, b),
            ExprKind::Mul(a, b) => pair("*", a, b),
            ExprKind::Div(a, b) => pair("/", a, b),
            ExprKind::Cross(a, b) => pair("^", a, b),
            ExprKind::Dot(a, b) => pair("dot", a, b),
            ExprKind::Deriv { frame, order, expr } => {
                format!("(d[{}; {order}] {})", frame.text, show(expr))
            }
            ExprKind::Sum {
                element,
                bodies,
                body,
            } => format!(
                "(sum {} in {} {})",
                element.text,
                names(bodies).join(","),
                show(body)
            ),
            ExprKind::Mass(bodies) => format!("(mass {})", names(bodies).join(",")),
            ExprKind::Centre(bodies) => format!("(centre {})", names(bodies).join(",")),
            ExprKind::Inertia { bodies, about } => match about {
                Some(p) => format!("(inertia {} about {})", names(bodies).join(","), show(p)),
                None => format!("(inertia {})", names(bodies).join(",")),
            },
        }
    }

    fn names(names: &[Name]) -> Vec<&str> {
        names.iter().map(|name| name.text.as_str()).collect()
    }

    /// The value of the single `let` or `derive` in `src`, shown.
    fn value(src: &str) -> String {
        let model = parse_model(src).unwrap_or_else(|e| panic!("{src:?}: {e}"));
        match model.items.as_slice() {
            [Item::Let(LetDecl { value, .. }) | Item::Derive(DeriveDecl { value, .. })] => {
                show(value)
            }
            other => panic!("{src:?} gave {other:?}"),
        }
    }

    /// The message, line and column of the error that `src` must give.
    fn error(src: &str) -> (String, usize, usize) {
        match parse_model(src) {
            Ok(model) => panic!("{src:?} parsed: {model:?}"),
            Err(e) => {
                let (line, column) = e.line_column();
                (e.message, line, column)
            }
        }
    }

    #[test]
    fn parses_the_paper_model() {
        let model = parse_model(PAPER).unwrap();
        assert_eq!(model.items.len(), 13);

        let Item::Frame(root) = &model.items[0] else {
            panic!("{:?}", model.items[0])
        };
        assert_eq!(root.doc, ["The inertial frame."]);
        assert_eq!(root.name.text, "A");
        assert!(root.parent.is_none());
        let parents: Vec<(&str, &str, &str)> = model.items[1..4]
            .iter()
            .map(|item| match item {
                Item::Frame(FrameDecl {
                    name,
                    parent: Some((parent, Some(omega))),
                    ..
                }) => (
                    name.text.as_str(),
                    parent.text.as_str(),
                    omega.text.as_str(),
                ),
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(
            parents,
            [("0", "A", "Omega"), ("1", "0", "w1"), ("2", "1", "w2")]
        );

        let Item::Vector(vector) = &model.items[5] else {
            panic!("{:?}", model.items[5])
        };
        assert_eq!(names(&vector.names), ["p_O1M", "p_O1j"]);
        assert_eq!(vector.motion, Motion::Moves);
        assert_eq!(vector.frame.text, "1");
        assert_eq!(vector.motion_span.start().column, 20);

        let Item::Mode(fixed) = &model.items[9] else {
            panic!("{:?}", model.items[9])
        };
        assert_eq!(fixed.name.text, "fixed");
        match fixed.rules.as_slice() {
            [Rule::Zero(zero), Rule::Fixed(still)] => {
                assert_eq!(names(zero), ["w1", "w2"]);
                assert_eq!(names(still), ["p_O1M", "p_O1j"]);
            }
            other => panic!("{other:?}"),
        }
        let Item::Mode(limited) = &model.items[10] else {
            panic!("{:?}", model.items[10])
        };
        match limited.rules.as_slice() {
            [Rule::Small {
                names: small,
                degree: 2,
                ..
            }] => {
                assert_eq!(names(small), ["Omega", "w1", "w2"]);
            }
            other => panic!("{other:?}"),
        }

        let Item::Derive(eq7) = &model.items[11] else {
            panic!("{:?}", model.items[11])
        };
        assert_eq!(eq7.doc, ["d²p_CM/dt²"]);
        assert_eq!(show(&eq7.value), "(d[A; 2] p_CM)");

        let Item::Derive(eq31) = &model.items[12] else {
            panic!("{:?}", model.items[12])
        };
        assert_eq!(eq31.name.text, "eq31");
        assert_eq!(
            show(&eq31.value),
            "(- (+ (+ (d[A; 1] v0) (d[A; 2] (+ p_CO1 p_O1j))) (^ (* 2 Omega) (^ w1 p_O1M))) \
             (/ (* (* m_M (dot p_CO1 p_O1M)) w1) 2))"
        );
        // The expression spans its tokens, from `d` to the final `2`.
        let (start, end) = (eq31.value.span.start(), eq31.value.span.end());
        assert_eq!((start.line, start.column, end.line), (16, 14, 16));
        assert_eq!(&PAPER.lines().nth(15).unwrap()[end.column - 1..], "2;");
    }

    #[test]
    fn parses_tokens_like_text() {
        let tokens: TokenStream = PAPER.parse().unwrap();
        assert_eq!(parse_model_tokens(tokens).unwrap().items.len(), 13);
        let tokens: TokenStream = "frame A; frame".parse().unwrap();
        let e = parse_model_tokens(tokens).unwrap_err();
        assert_eq!(
            e.message,
            "expected a frame name (an identifier or an integer), found end of input"
        );
    }

    #[test]
    fn reads_expressions() {
        assert_eq!(value("let x = a - b - c;"), "(- (- a b) c)");
        assert_eq!(value("let x = a + b * c;"), "(+ a (* b c))");
        assert_eq!(value("let x = -a * b;"), "(* (- a) b)");
        assert_eq!(value("let x = - -a;"), "(- (- a))");
        assert_eq!(value("let x = a / 2 / 3;"), "(/ (/ a 2) 3)");
        assert_eq!(value("let x = a ^ (b ^ c);"), "(^ a (^ b c))");
        assert_eq!(value("let x = (a ^ b) ^ c;"), "(^ (^ a b) c)");
        assert_eq!(value("let x = a * b ^ c;"), "(^ (* a b) c)");
        assert_eq!(value("derive e = d[0; 3](x);"), "(d[0; 3] x)");
        assert_eq!(value("derive e = d[B](x) * 0x10;"), "(* (d[B; 1] x) 16)");
        // Without their brackets `d`, `dd` and `dot` are plain names.
        assert_eq!(value("let x = d + dd * dot;"), "(+ d (* dd dot))");
        assert_eq!(value("let x = r#fixed;"), "fixed");
        // Comments vanish.
        assert_eq!(value("let x = a /* b */ + c; // d"), "(+ a c)");
    }

    #[test]
    fn keeps_doc_comments_of_every_item() {
        let model = parse_model(
            "/// one\n///   two  \n///\nscalar m;\n/** block */ vector v moves in A;\n\
             #[doc = \"by hand\"] mode m { }",
        )
        .unwrap();
        match model.items.as_slice() {
            [Item::Scalar(scalar), Item::Vector(vector), Item::Mode(mode)] => {
                assert_eq!(scalar.doc, ["one", "two", ""]);
                assert_eq!(vector.doc, ["block"]);
                assert_eq!(mode.doc, ["by hand"]);
                assert!(mode.rules.is_empty());
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn parses_printed_forms() {
        let model = parse_model(
            "/// As printed.\nprinted \"(7)\" of eq7 in general = a ^ (b + c);\n\
             printed \"(12)\" of eq7 in r#in ill_formed \"Ω² × p\" reading a ^ (a ^ p);\n\
             printed \"(30)\" of eq31 in general ill_formed \"no operand\";",
        )
        .unwrap();
        match model.items.as_slice() {
            [Item::Printed(seven), Item::Printed(twelve), Item::Printed(thirty)] => {
                assert_eq!(seven.doc, ["As printed."]);
                assert_eq!(
                    (seven.label.text.as_str(), seven.equation.text.as_str()),
                    ("(7)", "eq7")
                );
                assert_eq!(seven.mode.text, "general");
                assert_eq!(seven.label.span.start().column, 8);
                match &seven.body {
                    PrintedBody::Form(form) => assert_eq!(show(form), "(^ a (+ b c))"),
                    other => panic!("{other:?}"),
                }
                assert_eq!(twelve.mode.text, "in");
                match &twelve.body {
                    PrintedBody::IllFormed {
                        reason,
                        reading: Some(reading),
                    } => {
                        assert_eq!(reason, "Ω² × p");
                        assert_eq!(show(reading), "(^ a (^ a p))");
                    }
                    other => panic!("{other:?}"),
                }
                assert!(matches!(
                    &thirty.body,
                    PrintedBody::IllFormed { reason, reading: None } if reason == "no operand"
                ));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn frame_names_may_be_integers() {
        let model = parse_model("frame 00 in A turns w;").unwrap();
        match model.items.as_slice() {
            [Item::Frame(frame)] => assert_eq!(frame.name.text, "0"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn reports_errors_where_they_are() {
        let expected_item = format!("{ITEM_EXPECTED}, found");
        let cases: &[(&str, &str, usize, usize)] = &[
            // Items.
            ("fram A;", &format!("{expected_item} `fram`"), 1, 1),
            ("frame A; ;", &format!("{expected_item} `;`"), 1, 10),
            ("frame A;\n42", &format!("{expected_item} `42`"), 2, 1),
            ("/// lonely", &format!("{expected_item} end of input"), 1, 10),
            ("frame A;\n#[inline]\nframe B;", BAD_ATTRIBUTE, 2, 1),
            ("//! inner\nframe A;", BAD_ATTRIBUTE, 1, 1),
            ("#[doc(x)] frame A;", BAD_ATTRIBUTE, 1, 1),
            ("frame", "expected a frame name (an identifier or an integer), found end of input", 1, 1),
            ("frame A", "expected `in` or `;` after `frame A`, found end of input", 1, 7),
            ("frame A\nframe B;", "expected `in` or `;` after `frame A`, found `frame`", 2, 1),
            ("frame 1 in 0 w1;", "expected `turns` or a joint (`revolute`, `prismatic`, `fixed`, `spherical`, `planar`, `floating`) after `frame 1 in 0`, found `w1`", 1, 14),
            ("frame 1 in 0 turns;", "expected the name of the angular velocity after `turns`, found `;`", 1, 19),
            ("frame 1 in 0 turns w1 frame", "expected `;` after `frame 1 in 0 turns w1`, found `frame`", 1, 23),
            ("frame 0.5;", FLOAT, 1, 7),
            ("frame 1u8;", "integer literal `1u8` must not have a suffix", 1, 7),
            ("vector p in A;", "expected `,`, `fixed` or `moves` after `vector p`, found `in`", 1, 10),
            ("vector p, q fixed A;", "expected `in` after `fixed`, found `A`", 1, 19),
            ("vector p moves in A", "expected `;` after `vector p moves in A`, found end of input", 1, 19),
            ("vector , p moves in A;", "expected a vector name, found `,`", 1, 8),
            ("scalar m m_M;", "expected `,` or `;` after `scalar m`, found `m_M`", 1, 10),
            ("scalar m, ;", "expected a scalar name, found `;`", 1, 11),
            ("let = a;", "expected a name after `let`, found `=`", 1, 5),
            ("let x a;", "expected `=` after `let x`, found `a`", 1, 7),
            ("let x = a b;", "expected `;` after `let x = ...`, found `b`", 1, 11),
            ("derive e = a", "expected `;` after `derive e = ...`, found end of input", 1, 12),
            // Modes.
            ("mode m zero a;", "expected `{` after `mode m`, found `zero`", 1, 8),
            ("mode m { zero a; bogus b; }", "expected `zero`, `fixed` or `small` in mode `m`, found `bogus`", 1, 18),
            ("mode m { ; }", "expected `zero`, `fixed` or `small` in mode `m`, found `;`", 1, 10),
            ("mode m { zero a }", "expected `,` or `;` after `zero a`, found `}`", 1, 17),
            ("mode m { fixed ; }", "expected a symbol name after `fixed`, found `;`", 1, 16),
            ("mode m { small a; }", "expected `,` or `degree` after `small a`, found `;`", 1, 17),
            ("mode m { small a degree; }", "expected an integer after `degree`, found `;`", 1, 24),
            ("mode m { small a degree 0; }", "the degree must be from 1 to 4294967295, found `0`", 1, 25),
            ("mode m { small a degree 2 }", "expected `;` after `small a degree 2`, found `}`", 1, 27),
            ("mode m {\n  /// why\n  zero a;\n}", "doc comments are allowed only on items, not on the rules of a mode", 2, 3),
            // Expressions.
            ("derive e = ;", "expected an expression, found `;`", 1, 12),
            ("let x = a +", "expected an expression, found end of input", 1, 11),
            ("let x = (a +);", "expected an expression, found `)`", 1, 13),
            ("let x = (a b);", "expected an operator or `)`, found `b`", 1, 12),
            ("let x = \"s\";", "expected an expression, found `\"s\"`", 1, 9),
            ("let x = a ^ b ^ c;", AMBIGUOUS_CROSS, 1, 15),
            ("let x = a ^ b * c ^ d;", AMBIGUOUS_CROSS, 1, 19),
            ("let x = a ^ -b ^ c;", AMBIGUOUS_CROSS, 1, 16),
            ("let x = a / b;", &format!("{DIVISOR}, found `b`"), 1, 13),
            ("let x = a / 0;", &format!("{DIVISOR}, found `0`"), 1, 13),
            ("let x = a / -2;", &format!("{DIVISOR}, found `-`"), 1, 13),
            ("let x = a / (2);", &format!("{DIVISOR}, found `(`"), 1, 13),
            ("let x = a / 0.5;", FLOAT, 1, 13),
            ("let x = 2.0 * a;", FLOAT, 1, 9),
            ("let x = 1e3;", FLOAT, 1, 9),
            ("let x = 1i32;", "integer literal `1i32` must not have a suffix", 1, 9),
            ("let x = 9223372036854775808;", "integer literal `9223372036854775808` is too large (the limit is 9223372036854775807)", 1, 9),
            ("let x = dot(a);", "expected `,` after the first argument of `dot`, found `)`", 1, 14),
            ("let x = dot(a, b, c);", "expected `)` after the second argument of `dot`, found `,`", 1, 17),
            ("let x = d[](a);", "expected a frame name (an identifier or an integer), found `]`", 1, 11),
            ("let x = d[A B](a);", "expected `;` or `]` after the frame of `d[...]`, found `B`", 1, 13),
            ("let x = d[A; 0](a);", "the order of a derivative must be from 1 to 8 (the order limit), found `0`", 1, 14),
            ("let x = d[A; 2 3](a);", "expected `]` after the order of `d[...]`, found `3`", 1, 16),
            ("let x = d[A;](a);", "expected the order of the derivative, found `]`", 1, 13),
            ("let x = dd[A; 2](a);", "expected `]` after the frame of `dd[...]`, found `;`", 1, 13),
            ("let x = d[A] a;", "expected `(` after `d[...]`, found `a`", 1, 14),
            ("let x = d[A]", "expected `(` after `d[...]`, found end of input", 1, 12),
            ("let x = d[A](a b);", "expected an operator or `)`, found `b`", 1, 16),
            // Printed forms.
            ("printed (7) of e in general = a;", "expected the label of the printed form, a string such as \"(7)\", found `(`", 1, 9),
            ("printed 7 of e in general = a;", "expected the label of the printed form, a string such as \"(7)\", found `7`", 1, 9),
            ("printed b\"(7)\" of e in general = a;", "expected the label of the printed form, a string such as \"(7)\", found `b\"(7)\"`", 1, 9),
            ("printed \"(7)\"x of e in general = a;", "expected the label of the printed form, a string such as \"(7)\", found `\"(7)\"x`", 1, 9),
            ("printed \"(7)\" e in general = a;", "expected `of` after `printed \"(7)\"`, found `e`", 1, 15),
            ("printed \"(7)\" of in general = a;", "expected `in` after `printed \"(7)\" of in`, found `general`", 1, 21),
            ("printed \"(7)\" of ;", "expected the name of an equation after `of`, found `;`", 1, 18),
            ("printed \"(7)\" of e general = a;", "expected `in` after `printed \"(7)\" of e`, found `general`", 1, 20),
            ("printed \"(7)\" of e in = a;", "expected the name of a mode after `in`, found `=`", 1, 23),
            ("printed \"(7)\" of e in g a;", "expected `=` or `ill_formed` after `printed \"(7)\" of e in g`, found `a`", 1, 25),
            ("printed \"(7)\" of e in g = a", "expected `;` after `printed \"(7)\" of e in g = ...`, found end of input", 1, 27),
            ("printed \"(7)\" of e in g = ;", "expected an expression, found `;`", 1, 27),
            ("printed \"(7)\" of e in g ill_formed why;", "expected the reason, a string, after `ill_formed`, found `why`", 1, 36),
            ("printed \"(7)\" of e in g ill_formed \"why\" a;", "expected `reading` or `;` after `printed \"(7)\" of e in g ill_formed \"...\"`, found `a`", 1, 42),
            ("printed \"(7)\" of e in g ill_formed \"why\" reading;", "expected an expression, found `;`", 1, 49),
            ("printed \"(7)\" of e in g ill_formed \"why\" reading a b;", "expected `;` after `printed \"(7)\" of e in g ill_formed \"...\" reading ...`, found `b`", 1, 52),
            // Text the tokenizer cannot read.
            ("let x = (a;", "unclosed `(`", 1, 9),
            ("let x = a);", "unmatched `)`", 1, 10),
            ("mode m { zero a; ]", "unmatched `]`", 1, 18),
            ("let x = a €;", "unexpected character `€`", 1, 11),
            ("let x = a \u{0};", "unexpected character `\\0`", 1, 11),
            ("let x = \"abc;", "invalid or unterminated string literal", 1, 9),
            ("frame A;\n/* never closed", "unterminated block comment", 2, 1),
            ("let x = 0x;", "invalid token starting with `0`", 1, 9),
        ];
        let wrong: Vec<String> = cases
            .iter()
            .filter(|&&(src, message, line, column)| {
                error(src) != (message.to_owned(), line, column)
            })
            .map(|&(src, ..)| format!("{src:?} gave {:?}", error(src)))
            .collect();
        assert!(wrong.is_empty(), "{wrong:#?}");
    }

    #[test]
    fn limits_nesting() {
        assert!(TOO_DEEP.contains(&format!("limit {MAX_DEPTH})")));
        let parens = |n: usize| format!("let x = {}a{};", "(".repeat(n), ")".repeat(n));
        let minus = |n: usize| format!("let x = {}a;", "-".repeat(n));
        let calls = |n: usize| format!("let x = {}a{};", "d[A](".repeat(n), ")".repeat(n));
        for deep in [parens, minus, calls] {
            assert!(parse_model(&deep(MAX_DEPTH)).is_ok());
            assert_eq!(error(&deep(MAX_DEPTH + 1)).0, TOO_DEEP);
            // Far past the limit the stack still holds.
            assert_eq!(error(&deep(100_000)).0, TOO_DEEP);
        }
        assert_eq!(error(&parens(MAX_DEPTH + 1)), (TOO_DEEP.to_owned(), 1, 73));
        assert_eq!(error(&minus(MAX_DEPTH + 1)), (TOO_DEEP.to_owned(), 1, 73));
        let mixed = format!("let x = {}a{};", "-(".repeat(40), ")".repeat(40));
        assert_eq!(error(&mixed), (TOO_DEEP.to_owned(), 1, 73));
        // Brackets outside expressions count too: syn would recurse into them.
        assert_eq!(
            error(&format!("frame {}", "{".repeat(65) + &"}".repeat(65))).0,
            TOO_DEEP
        );
    }

    #[test]
    fn limits_operators() {
        assert!(TOO_LONG.contains(&format!("limit {MAX_OPERATORS} ")));
        let sum = |n: usize| format!("let x = {}a;", "a + ".repeat(n));
        assert!(parse_model(&sum(MAX_OPERATORS)).is_ok());
        assert_eq!(
            error(&sum(MAX_OPERATORS + 1)),
            (TOO_LONG.to_owned(), 1, 4011)
        );
        // The count is per expression, across its nesting, and each item has its own.
        let nested = format!("let x = {}a * a;", "(a + a) * ".repeat(MAX_OPERATORS / 2));
        assert_eq!(error(&nested).0, TOO_LONG);
        assert!(parse_model(&sum(MAX_OPERATORS).repeat(3)).is_ok());
        // Far past the limit the stack still holds.
        assert_eq!(error(&sum(100_000)).0, TOO_LONG);
    }

    /// A fixed-seed linear congruential generator: garbage that is the same on every run.
    struct Lcg(u64);

    impl Lcg {
        fn below(&mut self, n: usize) -> usize {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 33) as usize % n
        }
    }

    /// Parses `src`, which may fail but must not panic, and checks that a failure has a position.
    fn survive(src: &str) {
        if let Err(e) = parse_model(src) {
            assert!(e.line_column().0 >= 1, "{src:?}: {e}");
            assert!(!e.message.is_empty());
        }
    }

    #[test]
    fn survives_garbage() {
        const WORDS: &[&str] = &[
            "frame",
            "vector",
            "scalar",
            "let",
            "mode",
            "derive",
            "in",
            "turns",
            "fixed",
            "moves",
            "zero",
            "small",
            "degree",
            "d",
            "dd",
            "dot",
            "A",
            "0",
            "2",
            "x",
            "(",
            ")",
            "[",
            "]",
            "{",
            "}",
            ";",
            ",",
            "=",
            "+",
            "-",
            "*",
            "^",
            "/",
            "0.5",
            "1u8",
            "///doc\n",
            "#",
            "!",
            "\"s\"",
            "99999999999999999999",
            "r#in",
            "_",
            "'a",
            "//",
            "\n",
        ];
        let mut rng = Lcg(0x5eed);
        let paper: Vec<&str> = PAPER.split_whitespace().collect();
        for _ in 0..300 {
            let len = rng.below(40);
            let bytes: Vec<u8> = (0..len)
                .map(|_| match rng.below(4) {
                    0 => rng.below(256) as u8,
                    _ => b" ()[]{};,=+-*^/#!\"'0123456789adfxyz._\n"[rng.below(38)],
                })
                .collect();
            survive(&String::from_utf8_lossy(&bytes));

            let soup: Vec<&str> = (0..rng.below(30))
                .map(|_| WORDS[rng.below(WORDS.len())])
                .collect();
            survive(&soup.join(" "));

            // The paper's model with a few words replaced or dropped.
            let mut mutated = paper.clone();
            for _ in 0..1 + rng.below(3) {
                let at = rng.below(mutated.len());
                match rng.below(2) {
                    0 => mutated[at] = WORDS[rng.below(WORDS.len())],
                    _ => {
                        mutated.remove(at);
                    }
                }
            }
            survive(&mutated.join(" "));
        }
    }
}
