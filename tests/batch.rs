//! The state structs and the batched kernels of `dtilde-generated` against the positional scalar
//! kernels, lane by lane and bit for bit: every lane of a SIMD kernel does the scalar kernel's
//! operations in the same order, so nothing but exact equality is right.

use dtilde_generated::{self as k, eval, LengthMismatch, WideF32x8, WideF64x4, WideF64x8, KERNELS};
use nalgebra::{SimdValue, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// States per check: two full chunks of 8 lanes and a tail, so that every path runs for 1, 4 and
/// 8 lanes.
const STATES: usize = 21;

fn random_inputs(n: usize, rng: &mut StdRng) -> Vec<Vec<Vector3<f64>>> {
    (0..STATES)
        .map(|_| {
            (0..n)
                .map(|_| Vector3::from_fn(|_, _| rng.random_range(-2.0..2.0)))
                .collect()
        })
        .collect()
}

/// Checks one kernel's state struct and batched form against `eval` (the positional kernel) in
/// f64 on 1, 4 and 8 lanes and in f32 on 8 lanes; returns how many outputs were compared.
macro_rules! check {
    ($eq:literal, $mode:literal, $state:ident, $batch:ident, $rng:expr) => {{
        let entry = KERNELS
            .iter()
            .find(|e| e.equation == $eq && e.mode == $mode)
            .expect("the kernel is in the table");
        let inputs = random_inputs(entry.vector_inputs.len(), $rng);
        let scalar: Vec<Vector3<f64>> = inputs
            .iter()
            .map(|x| eval::<f64>($eq, $mode, x, &[], &[]).unwrap())
            .collect();
        let states: Vec<k::$state<f64>> = inputs
            .iter()
            .map(|x| k::$state::from_inputs(x, &[], &[]).unwrap())
            .collect();
        for (s, want) in states.iter().zip(&scalar) {
            assert_eq!(s.eval(), *want, "{} {}: state eval", $eq, $mode);
        }
        // On lanes of four and of eight f64, through the batch API and kept in lanes: each lane
        // of the kernel on them is the kernel on its state, and each lane reads back as the
        // state put there; a slice of another length is no group of lanes.
        macro_rules! on_lanes {
            ($lanes:ty, $n:literal) => {{
                let mut out = vec![Vector3::repeat(f64::NAN); STATES];
                k::$batch::<$lanes>(&states, &mut out).unwrap();
                assert_eq!(out, scalar, "{} {}: {}", $eq, $mode, stringify!($lanes));
                for (c, want) in states.chunks_exact($n).zip(scalar.chunks_exact($n)) {
                    let lanes = k::$state::<$lanes>::from_lanes(c).unwrap();
                    let out = lanes.eval();
                    for (i, (s, w)) in c.iter().zip(want).enumerate() {
                        assert_eq!(
                            lanes.lane(i),
                            Some(*s),
                            "{} {}: lane {i} of {}",
                            $eq,
                            $mode,
                            $n
                        );
                        assert_eq!(
                            SimdValue::extract(&out, i),
                            *w,
                            "{} {}: lane {i} of {}",
                            $eq,
                            $mode,
                            $n
                        );
                    }
                    assert_eq!(lanes.lane($n), None);
                    assert_eq!(k::$state::<$lanes>::from_lanes(&c[..$n - 1]), None);
                }
                assert_eq!(k::$state::<$lanes>::from_lanes(&states[..$n + 1]), None);
            }};
        }
        on_lanes!(WideF64x4, 4);
        on_lanes!(WideF64x8, 8);
        // One lane: the state itself.
        let one = k::$state::<f64>::from_lanes(&states[..1]).unwrap();
        assert_eq!(
            (one, one.lane(0), one.lane(1)),
            (states[0], Some(states[0]), None)
        );
        let mut out = vec![Vector3::repeat(f64::NAN); STATES];
        k::$batch::<f64>(&states, &mut out).unwrap();
        assert_eq!(out, scalar, "{} {}: one lane", $eq, $mode);

        let inputs32: Vec<Vec<Vector3<f32>>> = inputs
            .iter()
            .map(|x| x.iter().map(|v| v.map(|c| c as f32)).collect())
            .collect();
        let scalar32: Vec<Vector3<f32>> = inputs32
            .iter()
            .map(|x| eval::<f32>($eq, $mode, x, &[], &[]).unwrap())
            .collect();
        let states32: Vec<k::$state<f32>> = inputs32
            .iter()
            .map(|x| k::$state::from_inputs(x, &[], &[]).unwrap())
            .collect();
        let mut out32 = vec![Vector3::repeat(f32::NAN); STATES];
        k::$batch::<WideF32x8>(&states32, &mut out32).unwrap();
        assert_eq!(out32, scalar32, "{} {}: WideF32x8", $eq, $mode);
        let lanes32 = k::$state::<WideF32x8>::from_lanes(&states32[8..16]).unwrap();
        let value32 = lanes32.eval();
        for i in 0..8 {
            assert_eq!(lanes32.lane(i), Some(states32[8 + i]));
            assert_eq!(SimdValue::extract(&value32, i), scalar32[8 + i]);
        }

        assert!(k::$state::<f64>::from_inputs(&inputs[0][1..], &[], &[]).is_none());
        let mut short = vec![Vector3::zeros(); STATES - 1];
        assert_eq!(
            k::$batch::<WideF64x4>(&states, &mut short),
            Err(LengthMismatch {
                states: STATES,
                out: STATES - 1
            })
        );
        assert!(
            short.iter().all(|v| *v == Vector3::zeros()),
            "nothing written"
        );
        1usize
    }};
}

#[test]
fn batched_kernels_equal_the_scalar_kernels_lane_by_lane() {
    let mut rng = StdRng::seed_from_u64(81);
    let r = &mut rng;
    let checked = [
        check!("eq7", "general", Eq7GeneralState, eq7_general_batch, r),
        check!("eq7", "fixed", Eq7FixedState, eq7_fixed_batch, r),
        check!("eq7", "limited", Eq7LimitedState, eq7_limited_batch, r),
        check!("eq21", "general", Eq21GeneralState, eq21_general_batch, r),
        check!("eq21", "fixed", Eq21FixedState, eq21_fixed_batch, r),
        check!("eq21", "limited", Eq21LimitedState, eq21_limited_batch, r),
        check!("eq31", "general", Eq31GeneralState, eq31_general_batch, r),
        check!("eq31", "fixed", Eq31FixedState, eq31_fixed_batch, r),
        check!("eq31", "limited", Eq31LimitedState, eq31_limited_batch, r),
    ];
    // The dynamics kernels' batches are checked on point clouds in tests/dynamics.rs.
    let kinematic = KERNELS
        .iter()
        .filter(|k| ["eq7", "eq21", "eq31"].contains(&k.equation))
        .count();
    assert_eq!(
        checked.iter().sum::<usize>(),
        kinematic,
        "every kinematic kernel"
    );
}

#[test]
fn a_state_names_its_fields_as_the_kernel_does() {
    // The fields in declaration order are the kernel's inputs in order: built by name, the state
    // gives what the positional call gives.
    let v = |i: u8| Vector3::new(f64::from(i), 1.0 - f64::from(i), 0.5 * f64::from(i));
    let s = k::Eq7GeneralState {
        omega: v(1),
        d0_omega: v(2),
        w1: v(3),
        d1_w1: v(4),
        p_co1: v(5),
        p_o1m: v(6),
        d1_p_o1m: v(7),
        d1d1_p_o1m: v(8),
    };
    assert_eq!(
        s.eval(),
        k::eq7_general(v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8))
    );
    let names = KERNELS
        .iter()
        .find(|e| e.equation == "eq7" && e.mode == "general")
        .unwrap()
        .vector_inputs;
    assert_eq!(
        names,
        [
            "Omega",
            "d0_Omega",
            "w1",
            "d1_w1",
            "p_CO1",
            "p_O1M",
            "d1_p_O1M",
            "d1d1_p_O1M"
        ]
    );
    assert_eq!(
        LengthMismatch { states: 3, out: 2 }.to_string(),
        "3 states but room for 2 outputs"
    );
}
