//! The proc macro's model errors, as a user of `dtilde_macros::kernels!` sees them.
//!
//! What it proves: each file of `tests/ui/` invokes the macro on a model with one mistake (an
//! unknown or cyclic frame, a duplicate name, a kind mismatch, a derivative order above the limit,
//! an unexpected token, a bad option or a missing model file, a body's mass, centre, inertia or
//! spin of the wrong kind, a `sum` over bodies that is malformed or nested, a tensor used
//! directly, ...) and fails to compile with exactly one error, ours, whose span points at the
//! offending token of the model, or for a sum that no body's tensors reduce (found only when its
//! equation is derived) at the equation's name; for a model file (`tests/ui/files/`, each model
//! in `tests/ui/files/models/`, reached by a path relative to trybuild's project in the target
//! directory), at the path, with the line and column in the file. The expected output is the `.stderr` file next to it. Nothing else in
//! those files can fail: they only invoke the macro and never use a kernel.
//!
//! They live in this crate, not in the root package, because trybuild compiles them in a project
//! with the dependencies of the crate under test: here that is only the engine and codegen, not
//! the root package's CLI and test dependencies.
//!
//! Regenerate the expected output after a deliberate change of a message with
//! `TRYBUILD=overwrite cargo test -p dtilde-macros --test ui`, and read the diff.

#[test]
fn model_errors_are_reported_at_their_tokens() {
    let cases = trybuild::TestCases::new();
    cases.compile_fail("tests/ui/*.rs");
    // The model files' cases name their files by paths relative to trybuild's project, which is
    // `target/tests/trybuild/dtilde-macros` in this workspace's own target directory (the default,
    // and CI's): from another target directory those paths lead elsewhere.
    if in_the_workspace_target() {
        cases.compile_fail("tests/ui/files/*.rs");
    } else {
        eprintln!(
            "note: the cases of tests/ui/files/ run only from this workspace's target directory"
        );
    }
}

/// Whether trybuild's project is under this workspace's own `target/`: whether the target
/// directory cargo reports (`cargo metadata`, as trybuild finds its own) is that one.
fn in_the_workspace_target() -> bool {
    let own = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let Ok(out) = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
    else {
        return false;
    };
    let json = String::from_utf8_lossy(&out.stdout);
    let key = "\"target_directory\":\"";
    let Some(dir) = json
        .find(key)
        .map(|i| &json[i + key.len()..])
        .and_then(|rest| rest.split('"').next())
    else {
        return false;
    };
    match (std::path::Path::new(dir).canonicalize(), own.canonicalize()) {
        (Ok(dir), Ok(own)) => dir == own,
        _ => false,
    }
}
