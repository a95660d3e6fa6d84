//! `dtilde import ROBOT.urdf [--base fixed|planar|floating]`: a URDF robot written as a jointed
//! model (docs/joints-language.md), by [`dtilde_symbolic::urdf::model_text`].

use super::CliError;
use dtilde_symbolic::urdf::{model_text, Base};
use std::path::Path;

/// `dtilde import`: the model text of the URDF at `path` on the base named `base`.
pub fn import(path: &Path, base: &str) -> Result<String, CliError> {
    let base: Base = base.parse().map_err(CliError::new)?;
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError(format!("cannot read URDF {}: {e}", path.display())))?;
    model_text(&text, base).map_err(|e| CliError(format!("{}: {e}", path.display())))
}
