//! # dtilde
//!
//! Symbolic Newton-Euler dynamics of a mobile robot carrying a manipulator: local derivatives
//! chained through a tree of frames, expanded and simplified under the paper's driving modes.
//!
//! This crate is the facade: it re-exports the engine ([`symbolic`]) and holds the commands of the
//! `dtilde` binary ([`cli`]), each a function from arguments to text so that tests call them
//! directly.

pub mod cli;

pub use dtilde_symbolic as symbolic;
