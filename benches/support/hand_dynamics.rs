//! The paper's dynamics kernels (eq16, eq24, eq32; SPEC section 8) as a person writes them with
//! nalgebra, independently of the engine: the recursive Newton-Euler form. Link by link, the
//! angular velocity ωk = ω(k-1) + wk and acceleration αk = α(k-1) + d̃k wk + ω(k-1) × wk of
//! frame k (ω0 = Ω, α0 = d̃0Ω), and the acceleration of each link's centre Gk relative to C seen
//! from A, one αk × s + ωk × (ωk × s) per segment s on the way from C (`rigid`); then
//! ΣF = Σ m a_G and the moments Σ (p × m a_G + I α + ω × (I ω)), with the platform's own
//! d̃0I_C Ω + I_C d̃0Ω + Ω × (I_C Ω) + d̃0h_C + Ω × h_C. The centres O and M are computed here from
//! the masses: the kernels derive them too, neither is an input.
//!
//! Every form takes one [`State`], every input by name (a superset of what each kernel takes),
//! vectors and tensors in the common basis. Each is generic over the scalar so that the same
//! code, run once on `count::Counted`, gives its operation count (`benches/dynamics.rs` prints
//! them beside the kernels'). Each is `#[inline(always)]`, as the kernels are, so that the bench
//! times both sides inlined into the same loop.
//!
//! The modes, by hand:
//! - `fixed` (every wk and d̃k wk zero): every frame turns with Ω and α0 = d̃0Ω, so the manipulator
//!   is one rigid body with the platform. ΣF is m a_C plus the rigid acceleration of M's first
//!   moment m_M p_CM; the moments are those of one rigid body, J α0 + Ω × (J Ω), with J the
//!   composite inertia tensor (each body's own tensor plus its point-mass term
//!   m (|r|² E − r rᵀ), the parallel-axis theorem), about O for eq24 (plus the platform's moving
//!   elements, d̃0I_C Ω + d̃0h_C + Ω × h_C) and about O1 for eq32 (plus m_M p_O1M × a_O1, O1 being
//!   no centre of mass).
//! - `limited` (terms of degree two or more in Ω, w1..w4 dropped): ωk × (ωk × s) and
//!   ω(k-1) × wk are of degree two, so each αk becomes βk = d̃0Ω + d̃1w1 + ... + d̃kwk and a
//!   centre's acceleration Σ βk × s; ωk × (I_k ωk) and Ω × (I_C Ω) drop; d̃0I_C Ω and Ω × h_C
//!   (degree one) stay. Positions, masses and tensors are of degree zero.

use crate::count::Real;
use nalgebra::{Matrix3, Scalar, Vector3};

type V<T> = Vector3<T>;
type M<T> = Matrix3<T>;

/// Every input of the dynamics kernels, by name.
#[derive(Clone, Copy, Debug)]
pub struct State<T: Scalar> {
    /// Ω, and d̃0Ω.
    pub omega: V<T>,
    pub d0_omega: V<T>,
    /// w1..w4, and d̃1w1..d̃4w4.
    pub w: [V<T>; 4],
    pub dw: [V<T>; 4],
    /// p_CO1, fixed in 0.
    pub p_co1: V<T>,
    /// p_O1O2, p_O2O3, p_O3O4, each fixed in its link's frame.
    pub joint: [V<T>; 3],
    /// p_O1G1, p_O2G2, p_O3G3, p_O4G4: from joint k to the centre of link k, fixed in frame k.
    pub centre: [V<T>; 4],
    /// d²r_C/dt², the inertial acceleration of C.
    pub da_vc: V<T>,
    /// h_C and d̃0h_C, the platform's angular momentum relative to frame 0 about C.
    pub h_c: V<T>,
    pub d0_h_c: V<T>,
    /// m_C, and m_1..m_4.
    pub m_c: T,
    pub m: [T; 4],
    /// I_C and d̃0I_C (about C), and I_1..I_4 (about G1..G4).
    pub i_c: M<T>,
    pub d0_i_c: M<T>,
    pub i: [M<T>; 4],
}

impl<T: Scalar + Copy> State<T> {
    /// The vector input of the model named `name`.
    pub fn vector(&self, name: &str) -> V<T> {
        let k = |s: &str| s.parse::<usize>().expect("an index") - 1;
        match name {
            "Omega" => self.omega,
            "d0_Omega" => self.d0_omega,
            "p_CO1" => self.p_co1,
            "dA_vC" => self.da_vc,
            "h_C" => self.h_c,
            "d0_h_C" => self.d0_h_c,
            "p_O1O2" => self.joint[0],
            "p_O2O3" => self.joint[1],
            "p_O3O4" => self.joint[2],
            _ => {
                if let Some(n) = name.strip_prefix('w') {
                    self.w[k(n)]
                } else if let Some(g) = name.strip_prefix("p_O").and_then(|r| r.split_once('G')) {
                    self.centre[k(g.1)]
                } else if let Some((_, n)) = name.split_once("_w") {
                    self.dw[k(n)]
                } else {
                    panic!("no vector input `{name}`")
                }
            }
        }
    }

    /// The scalar input named `name`.
    pub fn scalar(&self, name: &str) -> T {
        match name {
            "m_C" => self.m_c,
            _ => match name
                .strip_prefix("m_")
                .and_then(|n| n.parse::<usize>().ok())
            {
                Some(k) => self.m[k - 1],
                None => panic!("no scalar input `{name}`"),
            },
        }
    }

    /// The tensor input named `name`.
    pub fn tensor(&self, name: &str) -> M<T> {
        match name {
            "I_C" => self.i_c,
            "d0_I_C" => self.d0_i_c,
            _ => match name
                .strip_prefix("I_")
                .and_then(|n| n.parse::<usize>().ok())
            {
                Some(k) => self.i[k - 1],
                None => panic!("no tensor input `{name}`"),
            },
        }
    }

    /// Every input through `f`.
    pub fn map<U: Scalar + Copy>(&self, f: impl Fn(T) -> U + Copy) -> State<U> {
        let v = |x: &V<T>| x.map(f);
        let t = |x: &M<T>| x.map(f);
        State {
            omega: v(&self.omega),
            d0_omega: v(&self.d0_omega),
            w: self.w.each_ref().map(v),
            dw: self.dw.each_ref().map(v),
            p_co1: v(&self.p_co1),
            joint: self.joint.each_ref().map(v),
            centre: self.centre.each_ref().map(v),
            da_vc: v(&self.da_vc),
            h_c: v(&self.h_c),
            d0_h_c: v(&self.d0_h_c),
            m_c: f(self.m_c),
            m: self.m.map(f),
            i_c: t(&self.i_c),
            d0_i_c: t(&self.d0_i_c),
            i: self.i.each_ref().map(t),
        }
    }
}

/// `[e(0), e(1), e(2), e(3)]`: `e` written out once per link, in order, with `k` the link's
/// index. A closure (as for `std::array::from_fn`) would be a function of its own, which the
/// inliner leaves out of line in the larger forms, where the kernels are inlined whole.
macro_rules! links {
    ($k:ident => $e:expr) => {
        [
            {
                let $k = 0usize;
                $e
            },
            {
                let $k = 1usize;
                $e
            },
            {
                let $k = 2usize;
                $e
            },
            {
                let $k = 3usize;
                $e
            },
        ]
    };
}

/// The acceleration of a point at `s`, fixed in a frame turning with `omega` and `alpha`.
#[inline(always)]
fn rigid<T: Real>(alpha: &V<T>, omega: &V<T>, s: &V<T>) -> V<T> {
    alpha.cross(s) + omega.cross(&omega.cross(s))
}

/// The sum of one vector per link, from the first (no addition of a zero).
#[inline(always)]
fn sum<T: Real>(links: [V<T>; 4]) -> V<T> {
    let [a, b, c, d] = links;
    a + b + c + d
}

/// The system's mass m = m_C + m_1 + ... + m_4.
#[inline(always)]
fn total<T: Real>(s: &State<T>) -> T {
    s.m_c + s.m[0] + s.m[1] + s.m[2] + s.m[3]
}

/// The links' centres from O1: p_O1Gk = p_O1O2 + ... + p_OkGk.
#[inline(always)]
fn centres<T: Real>(s: &State<T>) -> [V<T>; 4] {
    let o2 = s.joint[0];
    let o3 = o2 + s.joint[1];
    let o4 = o3 + s.joint[2];
    [
        s.centre[0],
        o2 + s.centre[1],
        o3 + s.centre[2],
        o4 + s.centre[3],
    ]
}

/// From O1 to the system's centre O: m p_O1O = Σ mk p_O1Gk + m_C p_O1C, with p_O1C = −p_CO1.
/// (Any reference point serves: p_OGk = p_O1Gk − p_O1O.)
#[inline(always)]
fn centre_o<T: Real>(s: &State<T>, g: &[V<T>; 4]) -> V<T> {
    (sum(links!(k => g[k] * s.m[k])) - s.p_co1 * s.m_c) / total(s)
}

/// The inertia tensor about a point of a mass `m` at `r` from it, m (|r|² E − r rᵀ) (even in r).
#[inline(always)]
fn point_inertia<T: Real>(m: T, r: &V<T>) -> M<T> {
    let mr = r * m;
    let (xx, yy, zz) = (mr.x * r.x, mr.y * r.y, mr.z * r.z);
    let (xy, xz, yz) = (-(mr.x * r.y), -(mr.x * r.z), -(mr.y * r.z));
    M::new(yy + zz, xy, xz, xy, xx + zz, yz, xz, yz, xx + yy)
}

/// The platform's own rate of angular momentum about C:
/// d̃0I_C Ω + I_C d̃0Ω + Ω × (I_C Ω + h_C) + d̃0h_C.
#[inline(always)]
fn platform<T: Real>(s: &State<T>) -> V<T> {
    s.d0_i_c * s.omega + s.i_c * s.d0_omega + s.omega.cross(&(s.i_c * s.omega + s.h_c)) + s.d0_h_c
}

/// Link k of the recursion: its frame's ω and α, and the acceleration of its centre Gk relative
/// to C, seen from A.
#[derive(Clone, Copy)]
struct Link<T: Scalar> {
    omega: V<T>,
    alpha: V<T>,
    a: V<T>,
}

/// The recursion outwards from the platform: ωk, αk, and each centre's acceleration as its
/// joint's plus its own segment's (the joint O1's is that of p_CO1, fixed in 0).
#[inline(always)]
fn chain<T: Real>(s: &State<T>) -> [Link<T>; 4] {
    let (mut omega, mut alpha) = (s.omega, s.d0_omega);
    let mut a_joint = rigid(&alpha, &omega, &s.p_co1);
    links!(k => {
        alpha += s.dw[k] + omega.cross(&s.w[k]);
        omega += s.w[k];
        let a = a_joint + rigid(&alpha, &omega, &s.centre[k]);
        if k < 3 {
            a_joint += rigid(&alpha, &omega, &s.joint[k]);
        }
        Link { omega, alpha, a }
    })
}

/// The same recursion with small angular velocities: βk = d̃0Ω + d̃1w1 + ... + d̃kwk and the
/// centres' accelerations Σ βk × s. Each link's (βk, a_Gk).
#[inline(always)]
fn chain_limited<T: Real>(s: &State<T>) -> [(V<T>, V<T>); 4] {
    let mut beta = s.d0_omega;
    let mut a_joint = beta.cross(&s.p_co1);
    links!(k => {
        beta += s.dw[k];
        let a = a_joint + beta.cross(&s.centre[k]);
        if k < 3 {
            a_joint += beta.cross(&s.joint[k]);
        }
        (beta, a)
    })
}

/// ΣF = m_C a_C + Σ mk (a_C + a_Gk) = m a_C + Σ mk a_Gk, a_Gk relative to C.
#[inline(always)]
pub fn eq16_general<T: Real>(s: &State<T>) -> V<T> {
    let l = chain(s);
    s.da_vc * total(s) + sum(links!(k => l[k].a * s.m[k]))
}

/// ΣF, fixed: m a_C + α0 × S + Ω × (Ω × S), S = Σ mk p_CGk = m_M p_CM.
#[inline(always)]
pub fn eq16_fixed<T: Real>(s: &State<T>) -> V<T> {
    let g = centres(s);
    let m_m = s.m[0] + s.m[1] + s.m[2] + s.m[3];
    let first = sum(links!(k => g[k] * s.m[k])) + s.p_co1 * m_m;
    s.da_vc * (s.m_c + m_m) + rigid(&s.d0_omega, &s.omega, &first)
}

/// ΣF, limited: m a_C + Σ mk Σ βk × s.
#[inline(always)]
pub fn eq16_limited<T: Real>(s: &State<T>) -> V<T> {
    let l = chain_limited(s);
    s.da_vc * total(s) + sum(links!(k => l[k].1 * s.m[k]))
}

/// M_O = Σ p_OGk × mk a_Gk + Ik αk + ωk × (Ik ωk), plus the platform's own. With a_Gk relative
/// to C, the platform's centre has none (C's term m_C p_OC × a_C/C is zero), and a_C drops from
/// the sum: Σ over every body of m p_OG × a_C = (Σ m p_OG) × a_C = 0, O being the centre.
#[inline(always)]
pub fn eq24_general<T: Real>(s: &State<T>) -> V<T> {
    let l = chain(s);
    let g = centres(s);
    let o = centre_o(s, &g);
    platform(s)
        + sum(links!(k => {
            (g[k] - o).cross(&(l[k].a * s.m[k]))
                + s.i[k] * l[k].alpha
                + l[k].omega.cross(&(s.i[k] * l[k].omega))
        }))
}

/// M_O, fixed: J α0 + Ω × (J Ω + h_C) + d̃0I_C Ω + d̃0h_C, with J the system's inertia about O.
#[inline(always)]
pub fn eq24_fixed<T: Real>(s: &State<T>) -> V<T> {
    let g = centres(s);
    let o = centre_o(s, &g);
    // C is at p_OC = −(p_CO1 + p_O1O) from O; the point-mass term is even in it.
    let mut j = s.i_c + point_inertia(s.m_c, &(s.p_co1 + o));
    for (g, (m, i)) in g.iter().zip(s.m.iter().zip(&s.i)) {
        j += i + point_inertia(*m, &(g - o));
    }
    j * s.d0_omega + s.omega.cross(&(j * s.omega + s.h_c)) + s.d0_i_c * s.omega + s.d0_h_c
}

/// M_O, limited: Σ p_OGk × mk Σ βk × s + Ik βk, plus d̃0I_C Ω + I_C d̃0Ω + Ω × h_C + d̃0h_C.
#[inline(always)]
pub fn eq24_limited<T: Real>(s: &State<T>) -> V<T> {
    let l = chain_limited(s);
    let g = centres(s);
    let o = centre_o(s, &g);
    let own = s.d0_i_c * s.omega + s.i_c * s.d0_omega + s.omega.cross(&s.h_c) + s.d0_h_c;
    own + sum(links!(k => {
        (g[k] - o).cross(&(l[k].1 * s.m[k])) + s.i[k] * l[k].0
    }))
}

/// M_O1 = Σ p_O1Gk × mk (a_C + a_Gk) + Ik αk + ωk × (Ik ωk), over the links.
#[inline(always)]
pub fn eq32_general<T: Real>(s: &State<T>) -> V<T> {
    let l = chain(s);
    let g = centres(s);
    sum(links!(k => {
        g[k].cross(&((s.da_vc + l[k].a) * s.m[k]))
            + s.i[k] * l[k].alpha
            + l[k].omega.cross(&(s.i[k] * l[k].omega))
    }))
}

/// M_O1, fixed: the manipulator one rigid body turning with Ω about O1, which accelerates with
/// a_O1 = a_C + α0 × p_CO1 + Ω × (Ω × p_CO1): m_M p_O1M × a_O1 + J α0 + Ω × (J Ω), J the
/// links' inertia about O1.
#[inline(always)]
pub fn eq32_fixed<T: Real>(s: &State<T>) -> V<T> {
    let g = centres(s);
    let first = sum(links!(k => g[k] * s.m[k]));
    let mut j = s.i[0] + point_inertia(s.m[0], &g[0]);
    for (g, (m, i)) in g.iter().zip(s.m.iter().zip(&s.i)).skip(1) {
        j += i + point_inertia(*m, g);
    }
    let a_o1 = s.da_vc + rigid(&s.d0_omega, &s.omega, &s.p_co1);
    first.cross(&a_o1) + j * s.d0_omega + s.omega.cross(&(j * s.omega))
}

/// M_O1, limited: Σ p_O1Gk × mk (a_C + Σ βk × s) + Ik βk.
#[inline(always)]
pub fn eq32_limited<T: Real>(s: &State<T>) -> V<T> {
    let l = chain_limited(s);
    let g = centres(s);
    sum(links!(k => {
        g[k].cross(&((s.da_vc + l[k].1) * s.m[k])) + s.i[k] * l[k].0
    }))
}
