//! The Rust names a model's kernels define, so that two of them, or one and an item `kernels!`
//! defines itself, cannot be one name: an equation `a_b` in a mode `c` and an equation `a` in a
//! mode `b_c` are both `a_b_c`, and without this check the compiler reports each item defined
//! twice (the kernel, its batched form, its state struct and each of the struct's derives) at the
//! macro's call site instead of one error at the equation. A jointed model's kernels are
//! `tau_MODE`, `bias_MODE` and `mass_matrix`, each with its `_batch`: modes `x` and `x_batch`
//! would define `tau_x_batch` twice.
//!
//! Functions and constants share one namespace, types and modules another; a kernel's function,
//! batched form, companion and naive form are in the first, its state struct in the second. The
//! items below are the macro's own that a kernel's names could meet.

use crate::joints::JointKernel;
use crate::kernel::{Kernel, KernelError};
use std::collections::HashMap;

/// The name of `kernel`'s batched form (`batch.rs` emits it by this name).
pub fn batch(kernel: &str) -> String {
    format!("{kernel}_batch")
}

/// The name of `kernel`'s companion, its neglected terms beside its value (`emit.rs`).
pub fn companion(kernel: &str) -> String {
    format!("{kernel}_with_neglected")
}

/// The name of `kernel`'s naive term-by-term form (`emit.rs`).
pub fn naive(kernel: &str) -> String {
    format!("{kernel}_naive")
}

/// The items `kernels!` defines beside the kernels, and what each is.
const OWN_ITEMS: &[(&str, &str)] = &[
    ("OpCount", "the operation counts' type"),
    ("Kernel", "the kernel table's entry type"),
    ("KERNELS", "the kernel table"),
    ("Output", "the dispatch's output type"),
    ("eval", "the dispatch by name"),
    ("eval_tensor", "the tensor kernels' dispatch by name"),
    ("LengthMismatch", "the batched forms' error"),
];

/// The items a jointed model's `kernels!` defines beside its kernels.
const OWN_JOINT_ITEMS: &[(&str, &str)] = &[
    ("DOF", "the number of coordinates"),
    ("COORDINATES", "the coordinates' names"),
    ("JointState", "the jointed kernels' state"),
    ("LengthMismatch", "the batched forms' error"),
];

/// The names taken so far, each with what it names.
pub struct Names {
    taken: HashMap<String, String>,
}

impl Names {
    /// The names of the items `kernels!` defines for a model of equations, taken.
    pub fn new() -> Names {
        Names::with(OWN_ITEMS)
    }

    /// The names of the items `kernels!` defines for a jointed model, taken.
    pub fn jointed() -> Names {
        Names::with(OWN_JOINT_ITEMS)
    }

    fn with(own: &[(&str, &str)]) -> Names {
        let taken = own
            .iter()
            .map(|(name, what)| {
                (
                    (*name).to_owned(),
                    format!("{what}, which `kernels!` defines"),
                )
            })
            .collect();
        Names { taken }
    }

    /// Takes the names of every item `k` defines (itself, its batched form, its state struct, its
    /// companion where its mode truncates, its naive form with `naive`); an error naming the
    /// first that is taken, and by what.
    pub fn take_kernel(&mut self, k: &Kernel<'_>, naive: bool) -> Result<(), KernelError> {
        let mut items = vec![
            (k.name.clone(), "kernel"),
            (batch(&k.name), "batched form"),
            (
                crate::state::state_name(&k.name).to_string(),
                "state struct",
            ),
        ];
        if k.has_companion() {
            items.push((companion(&k.name), "companion"));
        }
        if naive {
            items.push((self::naive(&k.name), "naive form"));
        }
        let whose = format!("of `{}` in mode `{}`", k.equation, k.mode);
        self.take(items, &whose, "the equation or the mode")
    }

    /// Takes the names of a jointed kernel and its batched form.
    pub fn take_joint_kernel(&mut self, k: &JointKernel<'_>) -> Result<(), KernelError> {
        let items = vec![(k.name.clone(), "kernel"), (batch(&k.name), "batched form")];
        let whose = format!("of `{}` in mode `{}`", k.quantity, k.mode);
        self.take(items, &whose, "the mode")
    }

    fn take(
        &mut self,
        items: Vec<(String, &str)>,
        whose: &str,
        rename: &str,
    ) -> Result<(), KernelError> {
        for (name, what) in items {
            let this = format!("the {what} {whose}");
            if let Some(other) = self.taken.get(&name) {
                return Err(KernelError(format!(
                    "`{name}`, {this}, is already {other}: rename {rename}"
                )));
            }
            self.taken.insert(name, this);
        }
        Ok(())
    }
}

impl Default for Names {
    fn default() -> Self {
        Names::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dtilde_symbolic::Model;

    /// Every kernel of `text`'s model through one `Names`: the first error, if any.
    fn first_clash(text: &str, naive: bool) -> Option<String> {
        let model = Model::parse(text).unwrap_or_else(|e| panic!("{e}"));
        let modes: Vec<&str> = model.modes.iter().map(|m| m.name.as_str()).collect();
        let mut names = Names::new();
        for eq in &model.equations {
            for d in model.derive_modes(&eq.name, &modes).unwrap() {
                let k = Kernel::from_derivation(&model, d).unwrap();
                if let Err(e) = names.take_kernel(&k, naive) {
                    return Some(e.0);
                }
            }
        }
        None
    }

    /// The first clash of `text`'s kernels names each of `words`.
    fn assert_clash(text: &str, naive: bool, words: &[&str]) {
        let e = first_clash(text, naive).unwrap_or_else(|| panic!("no clash in\n{text}"));
        for w in words {
            assert!(e.contains(w), "`{e}` does not name {w}");
        }
    }

    const HEADER: &str = "frame A;\nframe B in A turns W;\nvector p fixed in B;\n";

    #[test]
    fn distinct_names_pass() {
        let text =
            format!("{HEADER}mode still {{ zero W; }}\nderive a = dd[A](p);\nderive b = dd[A](p);");
        assert_eq!(first_clash(&text, true), None);
    }

    /// A keyword is no identifier, but a kernel's names are never the mode's or the equation's
    /// alone: mode `type` makes the kernel `e_type` and its state struct `ETypeState`.
    #[test]
    fn a_keyword_for_a_mode_or_an_equation_makes_valid_names() {
        let text = format!(
            "{HEADER}mode type {{ zero W; }}\nmode r#fn {{ zero W; }}\nderive e = dd[A](p);\n\
             derive r#struct = dd[A](p);"
        );
        assert_eq!(first_clash(&text, true), None);
        let model = Model::parse(&text).unwrap();
        let k = Kernel::new(&model, "e", "type").unwrap();
        assert_eq!(k.name, "e_type");
        assert_eq!(crate::state::state_name(&k.name).to_string(), "ETypeState");
        let k = Kernel::new(&model, "struct", "fn").unwrap();
        assert_eq!(k.name, "struct_fn");
    }

    #[test]
    fn kernels_of_one_name_clash() {
        let text = format!(
            "{HEADER}mode b_c {{ zero W; }}\nmode c {{ zero W; }}\nderive a = dd[A](p);\n\
             derive a_b = dd[A](p);"
        );
        let first = "`a_b_c`, the kernel of `a_b` in mode `c`, is already the kernel of `a` in \
                     mode `b_c`: rename the equation or the mode";
        assert_clash(&text, false, &[first]);
    }

    #[test]
    fn a_state_struct_of_one_name_clashes() {
        // `a__b_general` and `a_b_general` are distinct functions but both `ABGeneralState`.
        let text = format!("{HEADER}derive a_b = dd[A](p);\nderive a__b = dd[A](p);");
        let words = ["`ABGeneralState`, the state struct of `a__b` in mode `general`"];
        assert_clash(&text, false, &words);
    }

    #[test]
    fn a_batched_form_a_companion_or_a_naive_form_can_clash() {
        let batch = format!(
            "{HEADER}mode c {{ zero W; }}\nmode c_batch {{ zero W; }}\nderive a = dd[A](p);"
        );
        assert_clash(
            &batch,
            false,
            &["`a_c_batch`", "the batched form of `a` in mode `c`"],
        );
        let naive = format!(
            "{HEADER}mode c {{ zero W; }}\nmode c_naive {{ zero W; }}\nderive a = dd[A](p);"
        );
        assert_eq!(first_clash(&naive, false), None);
        assert_clash(
            &naive,
            true,
            &["`a_c_naive`", "the naive form of `a` in mode `c`"],
        );
        let companion = format!(
            "{HEADER}mode slow {{ small W degree 1; }}\nmode slow_with_neglected {{ zero W; }}\n\
             derive a = dd[A](p);"
        );
        let words = [
            "`a_slow_with_neglected`",
            "the companion of `a` in mode `slow`",
        ];
        assert_clash(&companion, false, &words);
    }

    #[test]
    fn an_own_item_clashes() {
        let text = format!("{HEADER}mode tensor {{ zero W; }}\nderive eval = dd[A](p);");
        let words = ["the tensor kernels' dispatch by name, which `kernels!` defines"];
        assert_clash(&text, false, &words);
    }
}
