//! Errors: in a model (with the span that caused them) and in a derivation (a named limit).

use proc_macro2::Span;
use std::fmt;

/// An error in a model's text: what is wrong and where.
#[derive(Debug, Clone)]
pub struct ModelError {
    /// What is wrong, and what was expected.
    pub message: String,
    /// Where in the model.
    pub span: Span,
}

impl ModelError {
    /// An error at `span`.
    pub fn new(span: Span, message: impl Into<String>) -> Self {
        ModelError {
            message: message.into(),
            span,
        }
    }

    /// Line (1-based) and column (1-based) of the error's start, where the span knows them.
    pub fn line_column(&self) -> (usize, usize) {
        let start = self.span.start();
        (start.line, start.column + 1)
    }

    /// The error as a `syn::Error`, for the proc macro.
    pub fn to_syn(&self) -> syn::Error {
        syn::Error::new(self.span, &self.message)
    }
}

impl From<syn::Error> for ModelError {
    fn from(e: syn::Error) -> Self {
        ModelError::new(e.span(), e.to_string())
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (line, column) = self.line_column();
        write!(f, "{line}:{column}: {}", self.message)
    }
}

impl std::error::Error for ModelError {}

/// A derivation that stopped at one of its limits.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DeriveError {
    /// The expanded form would have more terms than the term limit allows.
    #[error("term limit exceeded: an intermediate form reached {reached} terms, the limit is {limit} (a program raises it with `Model::with_term_limit`, the command line with `--term-limit`)")]
    TermLimit {
        /// The limit in force.
        limit: usize,
        /// The size that passed it.
        reached: usize,
    },
    /// A derivative of higher order than the order limit.
    #[error("derivative order limit exceeded: order {order} requested, the limit is {limit}")]
    OrderLimit {
        /// The limit in force.
        limit: u32,
        /// The order requested.
        order: u32,
    },
    /// The derivation's products took more work than the work limit allows.
    #[error("work limit exceeded: the derivation took more than {limit} units of work, pairs of terms multiplied and words rewritten (a program raises it with `Model::with_work_limit`, the command line with `--work-limit`)")]
    WorkLimit {
        /// The limit in force.
        limit: u64,
    },
    /// The steps of an explanation would write out more of the expression than the work limit
    /// allows: a step gives the whole expression, so a chain of n nested products takes n steps of
    /// about n² nodes each, and a `let` used twice in the next is written out twice.
    #[error("explanation limit exceeded: its steps would write out more than {limit} nodes of expression, counted against the work limit (a program raises it with `Model::with_work_limit`, the command line with `--work-limit`)")]
    ExplanationLimit {
        /// The limit in force.
        limit: u64,
    },
    /// Comparing two forms component by component ([`crate::equiv`]) would multiply more pairs
    /// of monomials than the work limit allows: the components of a word of n letters have about
    /// n² monomials each, so that a long word costs about n⁴ pairs.
    #[error("comparison limit exceeded: comparing two forms component by component would multiply more than {limit} pairs of monomials, counted against the work limit (a program raises it with `Model::with_work_limit`, the command line with `--work-limit`)")]
    ComparisonLimit {
        /// The limit in force.
        limit: u64,
    },
    /// A coefficient outgrew exact 128-bit rational arithmetic.
    #[error("coefficient overflow: a rational coefficient outgrew 128 bits")]
    Overflow,
    /// A tensor applied to a vector that already holds a tensor (`I (J a)`), which the canonical
    /// form does not carry.
    #[error("a tensor applied to a product with a tensor in it (`T (S a)`) is not supported")]
    NestedTensor,
    /// An operation this engine does not carry out on such forms yet, named.
    #[error("{0}")]
    Unsupported(&'static str),
    /// A sum over a body's elements that its mass, centre, inertia tensor and relative angular
    /// momentum do not determine.
    #[error("the sum over the elements of body `{body}` {problem}")]
    MassSum {
        /// The body.
        body: String,
        /// What the summand needs that the body does not give.
        problem: String,
    },
}
