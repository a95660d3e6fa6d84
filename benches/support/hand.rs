//! The paper's kernels as a person writes them with nalgebra, independently of the engine: the
//! compact forms with the angular velocities ωk = ω(k-1) + wk and accelerations
//! αk = α(k-1) + d̃k wk + ω(k-1) × wk of each frame, one αk × s + ωk × (ωk × s) per segment s
//! (the forms of `codegen/models/hand.dtl`). Each takes its inputs in the order of the generated
//! kernel (`dtilde inputs EQ --mode M`), as one array. Each is `#[inline(always)]`, as the
//! kernels are, so that the benches time both sides inlined into the same loop.

use nalgebra::Vector3;

type V = Vector3<f64>;

/// The acceleration of a point at `s`, fixed in a frame turning with `omega` and `alpha`.
#[inline(always)]
fn rigid(alpha: &V, omega: &V, s: &V) -> V {
    alpha.cross(s) + omega.cross(&omega.cross(s))
}

/// The acceleration of a point at `s`, moving in a frame turning with `omega` and `alpha`:
/// its local acceleration, Coriolis and the rigid part.
#[inline(always)]
fn moving(alpha: &V, omega: &V, s: &V, ds: &V, dds: &V) -> V {
    dds + 2.0 * omega.cross(ds) + rigid(alpha, omega, s)
}

/// (7): Ω, d̃0Ω, w1, d̃1w1, p_CO1, p_O1M, d̃1p_O1M, d̃1²p_O1M.
#[inline(always)]
pub fn eq7_general(a: &[V; 8]) -> V {
    let [omega, d0_omega, w1, d1_w1, p_co1, p, d1_p, d1d1_p] = a;
    let omega1 = omega + w1;
    let alpha1 = d0_omega + d1_w1 + omega.cross(w1);
    rigid(d0_omega, omega, p_co1) + moving(&alpha1, &omega1, p, d1_p, d1d1_p)
}

/// (7), the manipulator fixed: Ω, d̃0Ω, p_CO1, p_O1M.
#[inline(always)]
pub fn eq7_fixed(a: &[V; 4]) -> V {
    let [omega, d0_omega, p_co1, p_o1m] = a;
    rigid(d0_omega, omega, &(p_co1 + p_o1m))
}

/// (7), small angular velocities: as [`eq7_general`].
#[inline(always)]
pub fn eq7_limited(a: &[V; 8]) -> V {
    let [omega, d0_omega, w1, d1_w1, p_co1, p, d1_p, d1d1_p] = a;
    let omega1 = omega + w1;
    d0_omega.cross(&(p_co1 + p)) + d1d1_p + 2.0 * omega1.cross(d1_p) + d1_w1.cross(p)
}

/// (21), recursively: Ω, d̃0Ω, then wk, d̃kwk for k = 1..4, p_OO1, d̃0p_OO1, d̃0²p_OO1, p_O1O2,
/// p_O2O3, p_O3O4, p_O4j.
#[inline(always)]
pub fn eq21_general(a: &[V; 17]) -> V {
    let [omega, d0_omega, w1, d1_w1, w2, d2_w2, w3, d3_w3, w4, d4_w4, p_oo1, d0_p_oo1, d0d0_p_oo1, p_o1o2, p_o2o3, p_o3o4, p_o4j] =
        a;
    let mut acc = moving(d0_omega, omega, p_oo1, d0_p_oo1, d0d0_p_oo1);
    let (mut w, mut al) = (*omega, *d0_omega);
    for (wk, dwk, s) in [
        (w1, d1_w1, p_o1o2),
        (w2, d2_w2, p_o2o3),
        (w3, d3_w3, p_o3o4),
        (w4, d4_w4, p_o4j),
    ] {
        al += dwk + w.cross(wk);
        w += wk;
        acc += rigid(&al, &w, s);
    }
    acc
}

/// (21), the manipulator fixed: Ω, d̃0Ω, p_OO1, p_O1O2, p_O2O3, p_O3O4, p_O4j.
#[inline(always)]
pub fn eq21_fixed(a: &[V; 7]) -> V {
    let [omega, d0_omega, p_oo1, p_o1o2, p_o2o3, p_o3o4, p_o4j] = a;
    rigid(d0_omega, omega, &(p_oo1 + p_o1o2 + p_o2o3 + p_o3o4 + p_o4j))
}

/// (21), small angular velocities: Ω, d̃0Ω, d̃kwk for k = 1..4, p_OO1, d̃0p_OO1, d̃0²p_OO1, p_O1O2,
/// p_O2O3, p_O3O4, p_O4j. The angular accelerations add up link by link.
#[inline(always)]
pub fn eq21_limited(a: &[V; 13]) -> V {
    let [omega, d0_omega, d1_w1, d2_w2, d3_w3, d4_w4, p_oo1, d0_p_oo1, d0d0_p_oo1, p_o1o2, p_o2o3, p_o3o4, p_o4j] =
        a;
    let mut acc = d0d0_p_oo1 + 2.0 * omega.cross(d0_p_oo1) + d0_omega.cross(p_oo1);
    let mut beta = *d0_omega;
    for (dwk, s) in [
        (d1_w1, p_o1o2),
        (d2_w2, p_o2o3),
        (d3_w3, p_o3o4),
        (d4_w4, p_o4j),
    ] {
        beta += dwk;
        acc += beta.cross(s);
    }
    acc
}

/// (31): Ω, d̃0Ω, w1, d̃1w1, p_CO1, p_OC, d̃0p_OC, d̃0²p_OC, p_O1j, d̃1p_O1j, d̃1²p_O1j, d̃A v0.
#[inline(always)]
pub fn eq31_general(a: &[V; 12]) -> V {
    let [omega, d0_omega, w1, d1_w1, p_co1, p_oc, d0_p_oc, d0d0_p_oc, p_o1j, d1_p_o1j, d1d1_p_o1j, da_v0] =
        a;
    let omega1 = omega + w1;
    let alpha1 = d0_omega + d1_w1 + omega.cross(w1);
    da_v0
        + moving(d0_omega, omega, p_oc, d0_p_oc, d0d0_p_oc)
        + rigid(d0_omega, omega, p_co1)
        + moving(&alpha1, &omega1, p_o1j, d1_p_o1j, d1d1_p_o1j)
}

/// (31), the manipulator fixed: Ω, d̃0Ω, p_CO1, p_OC, p_O1j, d̃A v0.
#[inline(always)]
pub fn eq31_fixed(a: &[V; 6]) -> V {
    let [omega, d0_omega, p_co1, p_oc, p_o1j, da_v0] = a;
    da_v0 + rigid(d0_omega, omega, &(p_oc + p_co1 + p_o1j))
}

/// (31), small angular velocities: as [`eq31_general`].
#[inline(always)]
pub fn eq31_limited(a: &[V; 12]) -> V {
    let [omega, d0_omega, w1, d1_w1, p_co1, p_oc, d0_p_oc, d0d0_p_oc, p_o1j, d1_p_o1j, d1d1_p_o1j, da_v0] =
        a;
    let omega1 = omega + w1;
    da_v0
        + d0d0_p_oc
        + 2.0 * omega.cross(d0_p_oc)
        + d0_omega.cross(&(p_oc + p_co1))
        + d1d1_p_o1j
        + 2.0 * omega1.cross(d1_p_o1j)
        + (d0_omega + d1_w1).cross(p_o1j)
}
