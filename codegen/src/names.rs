//! The Rust names a model's kernels define, so that two of them, or one and an item `kernels!`
//! defines itself, cannot be one name: an equation `a_b` in a mode `c` and an equation `a` in a
//! mode `b_c` are both `a_b_c`, and without this check the compiler reports each item defined
//! twice (the kernel, its batched form, its state struct and each of the struct's derives) at the
//! macro's call site instead of one error at the equation.

use crate::kernel::{Kernel, KernelError};
use std::collections::HashMap;

/// The items `kernels!` defines beside the kernels, and what each is.
const OWN_ITEMS: &[(&str, &str)] = &[
    ("OpCount", "the operation counts' type"),
    ("Kernel", "the kernel table's entry type"),
    ("KERNELS", "the kernel table"),
    ("Output", "the dispatch's output type"),
    ("eval", "the dispatch by name"),
    ("eval_tensor", "the tensor kernels' dispatch by name"),
    ("LengthMismatch", "the batched forms' error"),
    ("__dtilde_lanes", "the batched forms' helpers"),
];

/// The names taken so far, each with what it names.
pub struct Names {
    taken: HashMap<String, String>,
}

impl Default for Names {
    fn default() -> Self {
        Names::new()
    }
}

impl Names {
    /// The names of `kernels!`'s own items, taken.
    pub fn new() -> Names {
        let taken = OWN_ITEMS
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
    pub fn take(&mut self, k: &Kernel<'_>, naive: bool) -> Result<(), KernelError> {
        let mut items = vec![
            (k.name.clone(), "kernel"),
            (format!("{}_batch", k.name), "batched form"),
            (
                crate::state::state_name(&k.name).to_string(),
                "state struct",
            ),
        ];
        if k.has_companion() {
            items.push((format!("{}_with_neglected", k.name), "companion"));
        }
        if naive {
            items.push((format!("{}_naive", k.name), "naive form"));
        }
        let whose = |what: &str| format!("the {what} of `{}` in mode `{}`", k.equation, k.mode);
        for (name, what) in items {
            if let Some(other) = self.taken.get(&name) {
                return Err(KernelError(format!(
                    "`{name}`, {}, is already {other}: rename the equation or the mode",
                    whose(what)
                )));
            }
            self.taken.insert(name, whose(what));
        }
        Ok(())
    }
}
