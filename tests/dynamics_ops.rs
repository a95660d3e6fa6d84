//! The dynamics kernels of `dtilde-generated` against the recursive Newton-Euler forms a person
//! writes with nalgebra (`benches/support/hand_dynamics.rs`, which `benches/dynamics.rs` times
//! beside them): in every kind of operation (multiplications, additions, negations), each kernel
//! does at most what its hand form does, the hand form's counted by running it once on the
//! counting scalar of `benches/support/count.rs` (a division counts as a multiplication, a
//! subtraction as an addition), the kernel's from its `KERNELS` entry. The counted form is
//! checked to compute what the kernel computes, so that the count is of the same quantity.

#[allow(dead_code)]
#[path = "../benches/support/count.rs"]
mod count;
#[allow(dead_code)]
#[path = "../benches/support/hand_dynamics.rs"]
mod hand_dynamics;

use count::{Counted, Ops};
use dtilde_generated::KERNELS;
use hand_dynamics::State;
use nalgebra::{Matrix3, Vector3};

/// A state with every input distinct, the inertias positive definite, and no value 1 (the
/// counting scalar leaves a product by 1 out, as a person would not write it).
fn state() -> State<f64> {
    let mut n = 0.0;
    let mut v = || {
        n += 1.0;
        Vector3::new(0.1 * n + 0.013, 0.2 - 0.031 * n, 0.05 * n * n - 0.4)
    };
    let mut inertia = {
        let mut k = 0.0;
        move || {
            k += 1.0;
            Matrix3::new(
                2.0 + k,
                0.1,
                0.2 * k + 0.01,
                0.1,
                3.0 + k,
                0.05,
                0.2 * k + 0.01,
                0.05,
                4.0 + k,
            )
        }
    };
    State {
        omega: v(),
        d0_omega: v(),
        w: [v(), v(), v(), v()],
        dw: [v(), v(), v(), v()],
        p_co1: v(),
        joint: [v(), v(), v()],
        centre: [v(), v(), v(), v()],
        da_vc: v(),
        h_c: v(),
        d0_h_c: v(),
        m_c: 20.0,
        m: [3.0, 2.5, 1.5, 0.75],
        i_c: inertia(),
        d0_i_c: inertia(),
        i: [inertia(), inertia(), inertia(), inertia()],
    }
}

type Hand = fn(&State<Counted>) -> Vector3<Counted>;

#[test]
fn every_dynamics_kernel_does_at_most_its_hand_forms_operations_of_each_kind() {
    let hands: [(&str, &str, Hand); 9] = [
        ("eq16", "general", hand_dynamics::eq16_general::<Counted>),
        ("eq16", "fixed", hand_dynamics::eq16_fixed::<Counted>),
        ("eq16", "limited", hand_dynamics::eq16_limited::<Counted>),
        ("eq24", "general", hand_dynamics::eq24_general::<Counted>),
        ("eq24", "fixed", hand_dynamics::eq24_fixed::<Counted>),
        ("eq24", "limited", hand_dynamics::eq24_limited::<Counted>),
        ("eq32", "general", hand_dynamics::eq32_general::<Counted>),
        ("eq32", "fixed", hand_dynamics::eq32_fixed::<Counted>),
        ("eq32", "limited", hand_dynamics::eq32_limited::<Counted>),
    ];
    let s = state();
    for (equation, mode, hand) in hands {
        let kernel = KERNELS
            .iter()
            .find(|k| k.equation == equation && k.mode == mode)
            .expect("the kernel is in the table");
        let (value, hand_ops) = count::count(|| hand(&s.map(Counted)));
        let vectors: Vec<Vector3<f64>> = kernel.vector_inputs.iter().map(|n| s.vector(n)).collect();
        let scalars: Vec<f64> = kernel.scalar_inputs.iter().map(|n| s.scalar(n)).collect();
        let tensors: Vec<Matrix3<f64>> = kernel.tensor_inputs.iter().map(|n| s.tensor(n)).collect();
        let generated = (kernel.eval)(&vectors, &scalars, &tensors)
            .and_then(dtilde_generated::Output::vector)
            .expect("the kernel's inputs");
        let value = value.map(|x| x.0);
        assert!(
            (generated - value).norm() <= 1e-12 * value.norm().max(1.0),
            "{equation} {mode}: the hand form computes {value:?}, the kernel {generated:?}"
        );
        let k = Ops {
            mul: kernel.ops.mul,
            add: kernel.ops.add,
            neg: kernel.ops.neg,
        };
        assert!(
            k.mul <= hand_ops.mul && k.add <= hand_ops.add && k.neg <= hand_ops.neg,
            "{equation} {mode}: the kernel does {k}, its hand form {hand_ops}"
        );
    }
}
