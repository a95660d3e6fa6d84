//! The proc macro's expansion, as an ordinary function over `proc_macro2` tokens so that it is
//! tested without a compiler: `kernels!(file = "model.dtl")`, `kernels!(file = "...", naive)`,
//! `kernels!(urdf = "robot.urdf", base = "planar")` (a URDF imported as `dtilde import` does), or
//! `kernels! { frame A; ... }` with the model inline.

use crate::emit::model_kernels;
use dtilde_symbolic::{Model, ModelError};
use proc_macro2::TokenStream;
use quote::quote;
use syn::parse::{Parse, ParseStream};
use syn::{LitStr, Token};

/// Where the model comes from.
enum Source {
    File {
        path: LitStr,
        naive: bool,
        /// For a URDF, its base (`fixed`, `planar`, `floating`) and where that was written.
        urdf: Option<(String, proc_macro2::Span)>,
    },
    Inline(TokenStream),
}

impl Parse for Source {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let fork = input.fork();
        let key = fork
            .parse::<syn::Ident>()
            .ok()
            .filter(|_| fork.peek(Token![=]));
        let Some(key) = key.filter(|k| k == "file" || k == "urdf") else {
            return Ok(Source::Inline(input.parse()?));
        };
        input.parse::<syn::Ident>()?;
        input.parse::<Token![=]>()?;
        let path: LitStr = input.parse()?;
        let is_urdf = key == "urdf";
        let mut naive = false;
        let mut base = ("planar".to_owned(), path.span());
        while input.parse::<Option<Token![,]>>()?.is_some() {
            if input.is_empty() {
                break;
            }
            let opt: syn::Ident = input.parse()?;
            if opt == "naive" && !is_urdf {
                naive = true;
            } else if opt == "base" && is_urdf {
                input.parse::<Token![=]>()?;
                let value: LitStr = input.parse()?;
                base = (value.value(), value.span());
            } else {
                let only = if is_urdf {
                    "`base = \"fixed\" | \"planar\" | \"floating\"`"
                } else {
                    "`naive`"
                };
                return Err(syn::Error::new(
                    opt.span(),
                    format!("unknown option `{opt}`: the only option is {only}"),
                ));
            }
        }
        if !input.is_empty() {
            return Err(input.error("expected `,` and an option, or the end of the macro input"));
        }
        Ok(Source::File {
            path,
            naive,
            urdf: is_urdf.then_some(base),
        })
    }
}

/// Expands `kernels!(...)`: the kernels of every equation × mode, or `compile_error!`s whose
/// spans point into the model (inline: at the offending token, or at the name of an equation whose
/// kernel cannot be emitted) or at the file's path (with the line and column).
pub fn expand(input: TokenStream) -> TokenStream {
    match try_expand(input) {
        Ok(tokens) => tokens,
        Err(e) => e.to_compile_error(),
    }
}

fn try_expand(input: TokenStream) -> syn::Result<TokenStream> {
    match syn::parse2::<Source>(input)? {
        Source::Inline(tokens) => {
            // The model's first token: where an error of no equation (a jointed model's kernels)
            // is reported, in the model rather than at the macro's call site.
            let first = tokens.clone().into_iter().next().map(|t| t.span());
            let model = Model::parse_tokens(tokens).map_err(|e| e.to_syn())?;
            // A kernel that cannot be emitted is an error at its equation's name.
            model_kernels(&model, false).map_err(|e| {
                let span = e
                    .span
                    .or(first)
                    .unwrap_or_else(proc_macro2::Span::call_site);
                syn::Error::new(span, e.error.to_string())
            })
        }
        Source::File { path, naive, urdf } => {
            let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
            let full = std::path::Path::new(&dir).join(path.value());
            let text = std::fs::read_to_string(&full).map_err(|e| {
                syn::Error::new(
                    path.span(),
                    format!(
                        "cannot read {} `{}`: {e}",
                        if urdf.is_some() { "URDF" } else { "model" },
                        full.display()
                    ),
                )
            })?;
            let imported = urdf.is_some();
            let text = match urdf {
                None => text,
                Some((base, span)) => {
                    let base: dtilde_symbolic::urdf::Base =
                        base.parse().map_err(|e| syn::Error::new(span, e))?;
                    dtilde_symbolic::urdf::model_text(&text, base).map_err(|e| {
                        syn::Error::new(path.span(), format!("{}: {e}", path.value()))
                    })?
                }
            };
            // An error in the file is reported at the path, as `path:line:column: message`; in
            // a URDF's, at the line and column of the model that `dtilde import` writes of it.
            let at_path = |at: Option<(usize, usize)>, message: &str| {
                let whose = if imported { " imported, its model" } else { "" };
                let at = at.map_or(String::new(), |(line, column)| format!("{line}:{column}:"));
                syn::Error::new(
                    path.span(),
                    format!("{}{whose}:{at} {message}", path.value()),
                )
            };
            let model = Model::parse(&text).map_err(|e| match located_parse_error(&text, &e) {
                Some((at, message)) => at_path(Some(at), &message),
                None => at_path(None, &e.message),
            })?;
            let kernels = model_kernels(&model, naive).map_err(|e| {
                let at = e.equation.as_deref().and_then(|name| {
                    on_fallback(|| {
                        let model = Model::parse(&text).ok()?;
                        let eq = model.equations.iter().find(|q| q.name == name)?;
                        let start = eq.span.start();
                        Some((start.line, start.column + 1))
                    })
                });
                at_path(at, &e.error.to_string())
            })?;
            // Depending on the file makes a change to it rebuild the kernels.
            let full = full.to_string_lossy().into_owned();
            Ok(quote! {
                const _: &str = include_str!(#full);
                #kernels
            })
        }
    }
}

/// `f` on proc-macro2's own lexer, whose spans are the lines and columns of the text it reads: an
/// error's position in a model file.
///
/// Inside a proc macro, a text parsed into tokens takes the compiler's lexer, which gives every
/// token the call site's span: an error's line and column would be those of the `kernels!`
/// invocation. So the macro's own parse and emission find the error, and `f` parses the text
/// again with the fallback lexer (`fallback::force`, a switch of the whole process, undone on
/// every path out) to find where it is. Nothing of that parse leaves but what `f` returns (and
/// the text, in proc-macro2's map of its sources). It runs only once an error has been found.
fn on_fallback<R>(f: impl FnOnce() -> R) -> R {
    /// Back to the compiler's tokens when dropped, on every path out.
    struct Fallback;
    impl Drop for Fallback {
        fn drop(&mut self) {
            proc_macro2::fallback::unforce();
        }
    }
    proc_macro2::fallback::force();
    let _fallback = Fallback;
    f()
}

/// The position and message of `found`, the compiler's parse's error, as the fallback parse finds
/// it. The message is the same where that parse finds the same error; a text the fallback lexer
/// cannot read either is a lexical error, which the compiler's lexer names at the call site (its
/// message read there, not in the file), so the fallback's message is taken. Otherwise `None`:
/// the two lexers differ (the compiler's normalises identifiers to NFC, so `pé` written two ways
/// is one name to it and two to the other), and the fallback's error is not the compiler's.
fn located_parse_error(text: &str, found: &ModelError) -> Option<((usize, usize), String)> {
    on_fallback(|| {
        let lexes = text.parse::<TokenStream>().is_ok();
        match Model::parse(text) {
            Err(e) if !lexes || e.message == found.message => Some((e.line_column(), e.message)),
            _ => None,
        }
    })
}
