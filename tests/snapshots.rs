//! The expanded form of every equation × mode of the paper's model (kinematics and dynamics), in Unicode and LaTeX, one
//! canonical term a line, so that a change to one derived term is a one-line diff in review.

use dtilde::cli::show;
use dtilde::symbolic::{Format, Model};

fn check(format: Format, suffix: &str) {
    let model = Model::paper();
    for eq in [
        "eq7",
        "eq21",
        "eq31",
        "eq16",
        "eq24",
        "eq32",
        "inertia_O",
        "d0_inertia_O",
    ] {
        for mode in ["general", "fixed", "limited"] {
            let text = show(&model, eq, mode, format).unwrap();
            insta::assert_snapshot!(format!("{eq}_{mode}_{suffix}"), text);
        }
    }
}

#[test]
fn unicode_forms() {
    check(Format::Unicode, "unicode");
}

#[test]
fn latex_forms() {
    check(Format::Latex, "latex");
}

#[test]
fn the_n_link_generalisation_of_eq21_at_two_links() {
    let model = Model::parse(&dtilde::symbolic::chain_model(2)).unwrap();
    for mode in ["general", "limited"] {
        let text = show(&model, "eq21", mode, Format::Unicode).unwrap();
        insta::assert_snapshot!(format!("chain2_{mode}_unicode"), text);
    }
}
