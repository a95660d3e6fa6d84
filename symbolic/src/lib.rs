//! # dtilde-symbolic
//!
//! The engine of dtilde: frames as a tree with relative angular velocities, vector symbols with a
//! home frame, a hash-consed expression arena, local derivatives seen from any frame (the transport
//! theorem), a canonical form for vector polynomials (antisymmetry and the Jacobi identity), modes
//! (zero assumptions and degree truncation), exact equivalence by component polynomials,
//! rendering in Unicode, ASCII and LaTeX, and the model language that states all of it.
//!
//! ```
//! use dtilde_symbolic::{Format, Model, Renderer};
//!
//! let model = Model::paper();
//! let d = model.derive("eq7", "limited").unwrap();
//! let text = Renderer::new(&model, Format::Ascii).display(d.form());
//! assert!(text.contains("d1d1_p_O1M"));
//! ```
#![warn(missing_docs)]

pub mod arena;
pub mod audit;
pub mod bodies;
mod chain;
mod collect;
pub mod derive;
pub mod equiv;
pub mod error;
pub mod eval;
pub mod explain;
pub mod joints;
pub mod mode;
pub mod model;
pub mod parse;
pub mod poly;
pub mod recip;
pub mod render;
pub mod symbols;
pub mod syntax;
pub mod tensor;
pub mod terms;
pub mod urdf;

pub use arena::{Arena, Expanded, ExprId};
pub use chain::chain_model;
pub use error::{DeriveError, ModelError};
pub use eval::{Assignment, InputError, Value};
pub use mode::Mode;
pub use model::{Derivation, Error, Model, Printed, PrintedForm};
pub use poly::{Limits, VPoly, Q};
pub use render::{Format, Renderer};

/// The paper's model: its frames, vectors, modes and the equations (7), (21) and (31), written
/// once in the model language. The CLI, the tests and the kernels all read this text.
pub const PAPER_MODEL: &str = include_str!("../models/paper.dtl");

/// The paper's printed forms of (7)-(31), transcribed as printed, mistakes included, with the few
/// symbols and equations they need beyond [`PAPER_MODEL`]: read together with it
/// ([`Model::paper_printed`]), they are what `dtilde audit` compares with the derived forms.
pub const PAPER_PRINTED: &str = include_str!("../models/paper_printed.dtl");
