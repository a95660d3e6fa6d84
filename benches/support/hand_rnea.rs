//! A recursive Newton-Euler algorithm written by hand, the benchmark's baseline for jointed
//! robots: a serial chain of revolute joints on a planar base, as a person would write it for
//! speed with `nalgebra`'s `Vector3`/`Matrix3`.
//!
//! It is independent of the dtilde engine (no `dtilde_*` crate) and of the test truth
//! `tests/support/joint_truth.rs` (which works with particles and jets, not with the recursion);
//! `tests/joint_truth.rs` checks that the two agree.
//!
//! [`HandChain::from_urdf`] reads a `urdf_rs::Robot` once into flat `f64` constants: per moving
//! joint the origin's rotation `A = R_o`, the products `B = R_o [z]×` and `C = R_o [z]×²` (so
//! that the parent-to-child rotation is `E = A + sin q B + (1 − cos q) C`, Rodrigues' formula),
//! the origin's translation, the unit axis `z` and the child body's mass, centre and inertia.
//! Fixed joints are folded away at that point: a rigidly attached link's mass joins its moving
//! parent's body, and a later joint's origin is composed through it. [`HandChain::tau`] then
//! runs the usual two passes without allocating:
//! - forward, in each body's frame: `ωᵢ = Eᵢᵀ ωₚ + zᵢ q̇ᵢ`, `αᵢ = Eᵢᵀ αₚ + ωᵢ × zᵢ q̇ᵢ + zᵢ q̈ᵢ`,
//!   `aᵢ = Eᵢᵀ (aₚ + αₚ × pᵢ + ωₚ × (ωₚ × pᵢ))` (origin acceleration, gravity folded in as
//!   `a₀ = −g`), the centre's acceleration and the body's `Fᵢ = m aᶜᵢ`,
//!   `Nᵢ = I αᵢ + ωᵢ × I ωᵢ`;
//! - backward: `fᵢ = Fᵢ + Eᵢ₊₁ fᵢ₊₁`, `nᵢ = Nᵢ + cᵢ × Fᵢ + Eᵢ₊₁ nᵢ₊₁ + pᵢ₊₁ × Eᵢ₊₁ fᵢ₊₁`
//!   (moment about the body's origin), `τᵢ = zᵢ · nᵢ`.
//!
//! The output layout is the truth's planar base: the base force's x, y in A, the moment's z
//! about the root link's origin, then one torque per revolute joint in the URDF's order.

#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};

/// The most moving joints [`HandChain::tau`] keeps on its stack.
pub const MAX_JOINTS: usize = 16;

/// One rigid body of the chain (the base, or a moving link with its rigidly attached links).
#[derive(Clone, Copy, Debug)]
struct Body {
    mass: f64,
    /// The centre, from the body frame's origin, in its frame.
    centre: Vector3<f64>,
    /// The inertia about the centre, in the body's frame.
    inertia: Matrix3<f64>,
}

/// One revolute joint and the body it carries.
#[derive(Clone, Copy, Debug)]
struct Revolute {
    /// `E = a + sin q b + (1 − cos q) c`: the child's axes in the parent's frame.
    a: Matrix3<f64>,
    b: Matrix3<f64>,
    c: Matrix3<f64>,
    /// The child frame's origin, from the parent body's origin, in the parent's frame.
    origin: Vector3<f64>,
    /// The unit axis, in the child's frame.
    axis: Vector3<f64>,
    body: Body,
}

/// A serial chain of revolute joints on a planar base, as flat constants.
#[derive(Clone, Debug)]
pub struct HandChain {
    base: Body,
    joints: Vec<Revolute>,
    /// The gravity field in the world (zero: no gravity).
    pub gravity: Vector3<f64>,
}

fn rpy(rpy: &urdf_rs::Vec3) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0)
        * Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp)
        * Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr)
}

fn v3(v: &urdf_rs::Vec3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn skew(u: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -u.z, u.y, u.z, 0.0, -u.x, -u.y, u.x, 0.0)
}

impl Body {
    const EMPTY: Body = Body {
        mass: 0.0,
        centre: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// Adds a link's inertial, its frame at `(rot, pos)` in this body's frame.
    fn absorb(&mut self, inertial: &urdf_rs::Inertial, rot: &Matrix3<f64>, pos: &Vector3<f64>) {
        let m = inertial.mass.value;
        if m == 0.0 {
            return;
        }
        let i = &inertial.inertia;
        let local = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let r = rot * rpy(&inertial.origin.rpy);
        let inertia = r * local * r.transpose();
        let centre = pos + rot * v3(&inertial.origin.xyz);
        // Parallel axes: both tensors about the joint centre, then the sum.
        let total = self.mass + m;
        let joint = (self.centre * self.mass + centre * m) / total;
        let shift = |d: Vector3<f64>, m: f64| {
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
        };
        self.inertia = self.inertia
            + shift(self.centre - joint, self.mass)
            + inertia
            + shift(centre - joint, m);
        self.centre = joint;
        self.mass = total;
    }
}

impl HandChain {
    /// Builds the chain of a URDF whose joints form a single path from the root: revolute or
    /// continuous joints, and fixed ones (folded into the body before them). Panics otherwise.
    pub fn from_urdf(urdf: &urdf_rs::Robot) -> HandChain {
        let is_child = |name: &str| urdf.joints.iter().any(|j| j.child.link == name);
        let root = urdf
            .links
            .iter()
            .find(|l| !is_child(&l.name))
            .expect("a root link");
        let link = |name: &str| urdf.links.iter().find(|l| l.name == name).expect("a link");

        let mut base = Body::EMPTY;
        base.absorb(&root.inertial, &Matrix3::identity(), &Vector3::zeros());
        let mut joints: Vec<Revolute> = Vec::new();
        // The current URDF link's frame relative to the current body's frame.
        let (mut rot, mut pos) = (Matrix3::identity(), Vector3::zeros());
        let mut current = root.name.as_str();
        loop {
            let mut children = urdf.joints.iter().filter(|j| j.parent.link == current);
            let Some(j) = children.next() else { break };
            assert!(
                children.next().is_none(),
                "link `{current}`: the chain must be serial"
            );
            let o_rot = rot * rpy(&j.origin.rpy);
            let o_pos = pos + rot * v3(&j.origin.xyz);
            let child = link(&j.child.link);
            match j.joint_type {
                urdf_rs::JointType::Fixed => {
                    (rot, pos) = (o_rot, o_pos);
                    let body = joints.last_mut().map_or(&mut base, |r| &mut r.body);
                    body.absorb(&child.inertial, &rot, &pos);
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    let axis = v3(&j.axis.xyz).normalize();
                    let k = skew(&axis);
                    let mut body = Body::EMPTY;
                    body.absorb(&child.inertial, &Matrix3::identity(), &Vector3::zeros());
                    joints.push(Revolute {
                        a: o_rot,
                        b: o_rot * k,
                        c: o_rot * k * k,
                        origin: o_pos,
                        axis,
                        body,
                    });
                    (rot, pos) = (Matrix3::identity(), Vector3::zeros());
                }
                ref other => panic!(
                    "joint `{}`: {other:?} is not supported by the hand chain",
                    j.name
                ),
            }
            current = j.child.link.as_str();
        }
        assert!(
            joints.len() <= MAX_JOINTS,
            "at most {MAX_JOINTS} moving joints"
        );
        HandChain {
            base,
            joints,
            gravity: Vector3::zeros(),
        }
    }

    /// The number of revolute joints.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// The generalised forces. `q`, `qd`, `qdd` and `out` have `3 + n_joints()` entries: the
    /// base's x, y, yaw (O_B in A, yaw about A's z), then the joints; `out` gets the base force's
    /// x, y in A, the moment's z about O_B, then the joint torques.
    pub fn tau(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let n = self.joints.len();
        assert!(q.len() == n + 3 && qd.len() == n + 3 && qdd.len() == n + 3 && out.len() == n + 3);

        // The base, in its own frame: yaw about the shared z axis, O_B's acceleration minus g.
        let (sy, cy) = q[2].sin_cos();
        let r0 = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
        let mut w = Vector3::new(0.0, 0.0, qd[2]);
        let mut dw = Vector3::new(0.0, 0.0, qdd[2]);
        let mut acc = r0.tr_mul(&(Vector3::new(qdd[0], qdd[1], 0.0) - self.gravity));

        let body_wrench = |body: &Body, w: &Vector3<f64>, dw: &Vector3<f64>, acc: &Vector3<f64>| {
            let ac = acc + dw.cross(&body.centre) + w.cross(&w.cross(&body.centre));
            let iw = body.inertia * w;
            (ac * body.mass, body.inertia * dw + w.cross(&iw))
        };
        let (f0, n0) = body_wrench(&self.base, &w, &dw, &acc);

        // Forward pass: rates and accelerations outward, each body's inertial wrench.
        let mut e = [Matrix3::zeros(); MAX_JOINTS];
        let mut force = [Vector3::zeros(); MAX_JOINTS];
        let mut moment = [Vector3::zeros(); MAX_JOINTS];
        for (i, j) in self.joints.iter().enumerate() {
            let (s, c) = q[3 + i].sin_cos();
            let ei = j.a + j.b * s + j.c * (1.0 - c);
            let (rate, accel) = (qd[3 + i], qdd[3 + i]);
            acc = ei.tr_mul(&(acc + dw.cross(&j.origin) + w.cross(&w.cross(&j.origin))));
            let w_new = ei.tr_mul(&w) + j.axis * rate;
            dw = ei.tr_mul(&dw) + w_new.cross(&j.axis) * rate + j.axis * accel;
            w = w_new;
            let (f, m) = body_wrench(&j.body, &w, &dw, &acc);
            e[i] = ei;
            force[i] = f;
            moment[i] = m + j.body.centre.cross(&f);
        }

        // Backward pass: forces and moments (about each body's origin) inward.
        let mut f = Vector3::zeros();
        let mut m = Vector3::zeros();
        for i in (0..n).rev() {
            f += force[i];
            m += moment[i];
            out[3 + i] = self.joints[i].axis.dot(&m);
            let fp = e[i] * f;
            m = e[i] * m + self.joints[i].origin.cross(&fp);
            f = fp;
        }
        f += f0;
        m += n0 + self.base.centre.cross(&f0);
        let fa = r0 * f;
        out[0] = fa.x;
        out[1] = fa.y;
        out[2] = m.z;
    }
}
