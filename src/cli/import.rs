//! `dtilde import ROBOT.urdf [--base fixed|planar|floating] [--gravity X,Y,Z]`: a URDF robot
//! written as a jointed model (docs/joints-language.md), by
//! [`dtilde_symbolic::urdf::model_text_with_gravity`].

use super::CliError;
use dtilde_symbolic::urdf::{check_gravity, model_text_with_gravity, Base};
use std::path::Path;

/// `dtilde import`: the model text of the URDF at `path` on the base named `base`, with the
/// gravity `X,Y,Z` (in the world frame) where one is given.
pub fn import(path: &Path, base: &str, gravity: Option<&str>) -> Result<String, CliError> {
    let base: Base = base.parse().map_err(CliError::new)?;
    let gravity = gravity.map(parse_gravity).transpose()?;
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError(format!("cannot read URDF {}: {e}", path.display())))?;
    model_text_with_gravity(&text, base, gravity)
        .map_err(|e| CliError(format!("{}: {e}", path.display())))
}

/// `--gravity X,Y,Z`: three finite numbers that a model reads exactly.
fn parse_gravity(value: &str) -> Result<[f64; 3], CliError> {
    let bad = |why: String| CliError(format!("`--gravity` `{value}`: {why}"));
    let numbers: Vec<f64> = value
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad("expected three numbers X,Y,Z, such as 0,0,-9.81".into()))?;
    let gravity: [f64; 3] = numbers
        .try_into()
        .map_err(|_| bad("expected three numbers X,Y,Z, such as 0,0,-9.81".into()))?;
    check_gravity(gravity).map_err(|e| bad(e.to_string()))?;
    Ok(gravity)
}
