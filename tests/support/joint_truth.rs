//! Independent numeric ground truth for jointed robots (SPEC section 9).
//!
//! Nothing here uses the dtilde engine (no `dtilde_symbolic`, `dtilde_codegen` or `dtilde`
//! crate): it reads a URDF with `urdf-rs` and computes everything with `nalgebra` and plain
//! `f64`, by a route that shares no idea with Newton-Euler recursions either:
//!
//! - **Trajectories.** The generalised coordinates follow `q(t) = q + q̇ t + q̈ t²/2` around
//!   `t = 0`; a floating base's orientation follows `R(t)` with `Ṙ = [Ω]× R` and
//!   `R̈ = ([Ω̇]× + [Ω]×²) R`, its origin `O_B` moves with velocity `v` and acceleration `a`.
//! - **Kinematics.** Every link's pose in the world `A` is the product of the explicit URDF link
//!   transforms (origin translation, origin rotation `Rz(y) Ry(p) Rx(r)`, then the joint's
//!   rotation by Rodrigues' formula or its slide), evaluated in a second-order jet arithmetic
//!   ([`Jet`]: value, first and second time derivative). Products of jets are exact, so every
//!   point's position, velocity and acceleration is exact up to rounding; there are no finite
//!   differences and no angular-velocity bookkeeping.
//! - **Mass.** Every link with mass becomes a cloud of six point masses with the same mass,
//!   centre and inertia tensor ([`point_cloud`]), so the dynamics is that of particles only:
//!   no Euler equation, no inertia tensor is ever rotated at run time.
//! - **Generalised forces** ([`tau`]), by d'Alembert: each particle's inertial-minus-gravity
//!   force `m (p̈ − g)`, projected on the joint (the axis component of the moment about the
//!   joint's origin for a revolute joint, the axis component of the force for a prismatic
//!   one), summed over the particles outboard of the joint; the base's part is the total force
//!   and moment about `O_B`.
//!
//! [`mass_matrix_numeric`] and [`bias`] read M and h off [`tau`] (it is affine in the
//! accelerations, so the differences are exact), and [`kinetic_energy`] gives `T = ½ Σ m |ṗ|²`
//! for the energy balance `dT/dt = q̇ · τ` that `tests/joint_truth.rs` checks by finite
//! differences of `T` along a trajectory (a route independent of the accelerations).

#![allow(dead_code)]

use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};
use rand::Rng;
use std::f64::consts::PI;
use std::ops::{Add, Mul, Sub};

// ---------------------------------------------------------------------------------------------
// Second-order jets
// ---------------------------------------------------------------------------------------------

/// A quantity with its first and second time derivatives at `t = 0`: `f`, `ḟ`, `f̈`.
///
/// `T` is `f64`, `Vector3<f64>` or `Matrix3<f64>`; the product of two jets follows Leibniz'
/// rule `(ab)¨ = ä b + 2 ȧ ḃ + a b̈`, exact at every order kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet<T> {
    /// The value `f(0)`.
    pub v: T,
    /// The first derivative `ḟ(0)`.
    pub d: T,
    /// The second derivative `f̈(0)`.
    pub dd: T,
}

impl<T: Add<Output = T>> Add for Jet<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Jet {
            v: self.v + o.v,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
}

impl<T: Sub<Output = T>> Sub for Jet<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Jet {
            v: self.v - o.v,
            d: self.d - o.d,
            dd: self.dd - o.dd,
        }
    }
}

impl<A, B, C> Mul<Jet<B>> for Jet<A>
where
    A: Mul<B, Output = C> + Copy,
    B: Copy,
    C: Add<Output = C> + Mul<f64, Output = C>,
{
    type Output = Jet<C>;
    fn mul(self, o: Jet<B>) -> Jet<C> {
        Jet {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
            dd: self.dd * o.v + self.d * o.d * 2.0 + self.v * o.dd,
        }
    }
}

/// A scalar jet.
pub type JS = Jet<f64>;
/// A vector jet (components in the world `A`).
pub type JV = Jet<Vector3<f64>>;
/// A matrix jet (a rotation and its derivatives).
pub type JM = Jet<Matrix3<f64>>;

impl JS {
    /// The jet of `sin(self)`.
    pub fn sin(self) -> JS {
        let (s, c) = self.v.sin_cos();
        Jet {
            v: s,
            d: c * self.d,
            dd: c * self.dd - s * self.d * self.d,
        }
    }

    /// The jet of `cos(self)`.
    pub fn cos(self) -> JS {
        let (s, c) = self.v.sin_cos();
        Jet {
            v: c,
            d: -s * self.d,
            dd: -s * self.dd - c * self.d * self.d,
        }
    }
}

impl JV {
    /// A constant vector.
    pub fn constant(v: Vector3<f64>) -> JV {
        Jet {
            v,
            d: Vector3::zeros(),
            dd: Vector3::zeros(),
        }
    }
}

impl JM {
    /// A constant matrix.
    pub fn constant(m: Matrix3<f64>) -> JM {
        Jet {
            v: m,
            d: Matrix3::zeros(),
            dd: Matrix3::zeros(),
        }
    }
}

/// The trajectory `q + q̇ t + q̈ t²/2` as a jet at `t = 0`.
fn coordinate(q: f64, qd: f64, qdd: f64) -> JS {
    Jet {
        v: q,
        d: qd,
        dd: qdd,
    }
}

/// The cross-product matrix `[u]×`, with `[u]× w = u × w`.
pub fn skew(u: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -u.z, u.y, u.z, 0.0, -u.x, -u.y, u.x, 0.0)
}

/// The rotation by the angle jet `theta` about the unit axis `u`, by Rodrigues' formula
/// `R = 1 + sin θ [u]× + (1 − cos θ) [u]×²`.
pub fn rotation_about(u: &Vector3<f64>, theta: JS) -> JM {
    let k = skew(u);
    let k2 = k * k;
    let (s, c) = (theta.sin(), theta.cos());
    Jet {
        v: Matrix3::identity() + k * s.v + k2 * (1.0 - c.v),
        d: k * s.d - k2 * c.d,
        dd: k * s.dd - k2 * c.dd,
    }
}

/// The URDF orientation `Rz(yaw) Ry(pitch) Rx(roll)` of `rpy = [roll, pitch, yaw]`, written out.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

// ---------------------------------------------------------------------------------------------
// The robot
// ---------------------------------------------------------------------------------------------

/// A joint's type, as the URDF gives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    /// A revolute joint without limits: the same dynamics.
    Continuous,
    Prismatic,
    Fixed,
}

impl JointKind {
    /// Whether the joint has a coordinate.
    pub fn moves(self) -> bool {
        self != JointKind::Fixed
    }
}

/// The joint that joins a link to its parent.
#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// The origin's translation, from the parent link's origin, in the parent's frame.
    pub origin_xyz: Vector3<f64>,
    /// The origin's `[roll, pitch, yaw]`.
    pub origin_rpy: [f64; 3],
    /// `rpy_matrix(origin_rpy)`: the child's orientation relative to the parent at q = 0.
    pub origin_rot: Matrix3<f64>,
    /// The axis, normalised, in the child link's frame.
    pub axis: Vector3<f64>,
    /// The index of the coordinate among the moving joints (`None` for a fixed joint).
    pub coord: Option<usize>,
}

/// A link, with the joint to its parent.
#[derive(Clone, Debug)]
pub struct Link {
    pub name: String,
    /// The parent's index in [`Robot::links`] (`None` for the root).
    pub parent: Option<usize>,
    /// The joint to the parent (`None` for the root).
    pub joint: Option<Joint>,
    /// The mass (0 for a massless link).
    pub mass: f64,
    /// The inertial origin, from the link's origin in its frame.
    pub inertial_xyz: Vector3<f64>,
    /// The inertial origin's `[roll, pitch, yaw]`.
    pub inertial_rpy: [f64; 3],
    /// The inertia about the centre, in the inertial frame (as written in the URDF).
    pub inertia_urdf: Matrix3<f64>,
    /// The inertia about the centre, in the link's frame: `R I Rᵀ`, `R = rpy_matrix(inertial_rpy)`.
    pub inertia: Matrix3<f64>,
    /// The point cloud standing for the link's mass: (mass, position in the link's frame).
    pub cloud: Vec<(f64, Vector3<f64>)>,
}

/// A robot read from a URDF: its links in tree order (every parent before its children).
#[derive(Clone, Debug)]
pub struct Robot {
    pub name: String,
    pub links: Vec<Link>,
    /// The moving joints' names, by coordinate index (the URDF's order of `<joint>` elements).
    pub joint_names: Vec<String>,
}

/// The base's degrees of freedom (SPEC section 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Base {
    /// The root link is rigidly the world's, same origin.
    Fixed,
    /// `x`, `y` (O_B in A) and `yaw` about A's z: the first three coordinates.
    Planar,
    /// Any motion: the root's pose and rates in [`FloatingState`].
    Floating,
}

/// A floating base's pose and rates, all in the world `A`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloatingState {
    /// The root link's orientation (columns: its axes in A).
    pub r: Matrix3<f64>,
    /// O_B's velocity.
    pub v: Vector3<f64>,
    /// O_B's classical acceleration.
    pub a: Vector3<f64>,
    /// The root link's angular velocity.
    pub omega: Vector3<f64>,
    /// The root link's angular acceleration.
    pub domega: Vector3<f64>,
}

/// A state: coordinates, rates and accelerations.
///
/// For a planar base the first three entries are the base's x, y, yaw, then the moving joints;
/// otherwise only the joints, with a floating base's pose and rates in `floating`.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub floating: Option<FloatingState>,
}

/// The number of base coordinates among `q` (3 for planar, else 0).
pub fn base_coords(base: Base) -> usize {
    match base {
        Base::Planar => 3,
        Base::Fixed | Base::Floating => 0,
    }
}

/// The number of base entries at the start of `tau` (0, 3 or 6).
pub fn base_dofs(base: Base) -> usize {
    match base {
        Base::Fixed => 0,
        Base::Planar => 3,
        Base::Floating => 6,
    }
}

fn vec3(v: &urdf_rs::Vec3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

impl Robot {
    /// Reads the links, joints and inertials of a URDF. Panics on a joint type other than
    /// revolute, continuous, prismatic and fixed, or on a URDF that is not a tree.
    pub fn from_urdf(urdf: &urdf_rs::Robot) -> Robot {
        let is_child = |name: &str| urdf.joints.iter().any(|j| j.child.link == name);
        let roots: Vec<&urdf_rs::Link> = urdf.links.iter().filter(|l| !is_child(&l.name)).collect();
        assert_eq!(roots.len(), 1, "a URDF tree has exactly one root link");

        // Coordinates in the order of the <joint> elements, fixed joints skipped.
        let mut coords = std::collections::HashMap::new();
        let mut joint_names = Vec::new();
        for j in &urdf.joints {
            if j.joint_type != urdf_rs::JointType::Fixed {
                coords.insert(j.name.clone(), joint_names.len());
                joint_names.push(j.name.clone());
            }
        }

        let mut robot = Robot {
            name: urdf.name.clone(),
            links: Vec::new(),
            joint_names,
        };
        // Depth-first from the root; children in the order of their joints.
        let mut stack: Vec<(&str, Option<usize>, Option<&urdf_rs::Joint>)> =
            vec![(roots[0].name.as_str(), None, None)];
        while let Some((name, parent, joint)) = stack.pop() {
            let link = urdf
                .links
                .iter()
                .find(|l| l.name == name)
                .expect("joint names a link");
            let index = robot.links.len();
            robot.links.push(Self::link(link, parent, joint, &coords));
            for j in urdf.joints.iter().rev().filter(|j| j.parent.link == name) {
                stack.push((j.child.link.as_str(), Some(index), Some(j)));
            }
        }
        assert_eq!(
            robot.links.len(),
            urdf.links.len(),
            "every link is reached from the root"
        );
        robot
    }

    fn link(
        link: &urdf_rs::Link,
        parent: Option<usize>,
        joint: Option<&urdf_rs::Joint>,
        coords: &std::collections::HashMap<String, usize>,
    ) -> Link {
        let joint = joint.map(|j| {
            let kind = match j.joint_type {
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                ref other => panic!("joint `{}`: unsupported type {other:?}", j.name),
            };
            let origin_rpy = [j.origin.rpy[0], j.origin.rpy[1], j.origin.rpy[2]];
            let axis = vec3(&j.axis.xyz);
            Joint {
                name: j.name.clone(),
                kind,
                origin_xyz: vec3(&j.origin.xyz),
                origin_rpy,
                origin_rot: rpy_matrix(origin_rpy),
                axis: if kind.moves() { axis.normalize() } else { axis },
                coord: coords.get(&j.name).copied(),
            }
        });
        let inertial = &link.inertial;
        let i = &inertial.inertia;
        let inertia_urdf = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let inertial_rpy = [
            inertial.origin.rpy[0],
            inertial.origin.rpy[1],
            inertial.origin.rpy[2],
        ];
        let rot = rpy_matrix(inertial_rpy);
        let inertia = rot * inertia_urdf * rot.transpose();
        let mass = inertial.mass.value;
        let inertial_xyz = vec3(&inertial.origin.xyz);
        Link {
            name: link.name.clone(),
            parent,
            joint,
            mass,
            inertial_xyz,
            inertial_rpy,
            inertia_urdf,
            inertia,
            cloud: point_cloud(mass, &inertial_xyz, &inertia),
        }
    }

    /// The number of moving joints.
    pub fn n_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// The number of generalised coordinates (entries of `tau`) on `base`.
    pub fn dofs(&self, base: Base) -> usize {
        base_dofs(base) + self.n_joints()
    }

    /// Whether `link` is `of` or one of its descendants.
    pub fn is_outboard(&self, mut link: usize, of: usize) -> bool {
        loop {
            if link == of {
                return true;
            }
            match self.links[link].parent {
                Some(p) => link = p,
                None => return false,
            }
        }
    }

    /// A link's index by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }
}

// ---------------------------------------------------------------------------------------------
// Point clouds
// ---------------------------------------------------------------------------------------------

/// Six point masses with total mass `mass`, centre `centre` and inertia tensor `inertia` about
/// the centre: `m/6` at `centre ± dᵢ eᵢ` on the principal axes `eᵢ` of `inertia`.
///
/// A cloud's second moments about its centre along `eᵢ` are `sᵢ = (m/3) dᵢ²`, and its inertia
/// is `tr(S) 1 − S`, so `sᵢ = (Iⱼ + Iₖ − Iᵢ)/2` gives `dᵢ = √(3 sᵢ / m)`; a zero (or, by
/// rounding, slightly negative) `sᵢ` puts both points at the centre. A massless link has none.
pub fn point_cloud(
    mass: f64,
    centre: &Vector3<f64>,
    inertia: &Matrix3<f64>,
) -> Vec<(f64, Vector3<f64>)> {
    if mass <= 0.0 {
        return Vec::new();
    }
    let eig = SymmetricEigen::new(*inertia);
    let total = eig.eigenvalues.sum();
    let mut cloud = Vec::with_capacity(6);
    for i in 0..3 {
        let s = (total - 2.0 * eig.eigenvalues[i]) / 2.0;
        let d = (3.0 * s.max(0.0) / mass).sqrt();
        let e: Vector3<f64> = eig.eigenvectors.column(i).into();
        cloud.push((mass / 6.0, centre + e * d));
        cloud.push((mass / 6.0, centre - e * d));
    }
    cloud
}

/// A set of point masses' total mass, centre and inertia tensor about the centre.
pub fn cloud_tensor(cloud: &[(f64, Vector3<f64>)]) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mass: f64 = cloud.iter().map(|(m, _)| m).sum();
    let centre = cloud
        .iter()
        .fold(Vector3::zeros(), |acc, (m, p)| acc + p * *m)
        / mass;
    let inertia = cloud.iter().fold(Matrix3::zeros(), |acc, (m, p)| {
        let r = p - centre;
        acc + (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * *m
    });
    (mass, centre, inertia)
}

// ---------------------------------------------------------------------------------------------
// Kinematics
// ---------------------------------------------------------------------------------------------

/// A link frame's pose in the world as jets: orientation `R` (columns: its axes in A) and
/// origin `p` (in A).
#[derive(Clone, Copy, Debug)]
pub struct Pose {
    pub r: JM,
    pub p: JV,
}

fn check_state(robot: &Robot, base: Base, state: &State) {
    let n = base_coords(base) + robot.n_joints();
    assert_eq!(state.q.len(), n, "q has one entry per coordinate");
    assert_eq!(state.qd.len(), n, "qd has one entry per coordinate");
    assert_eq!(state.qdd.len(), n, "qdd has one entry per coordinate");
    assert_eq!(
        state.floating.is_some(),
        base == Base::Floating,
        "floating state iff floating base"
    );
}

/// The root link's pose jet.
fn base_pose(base: Base, state: &State) -> Pose {
    match base {
        Base::Fixed => Pose {
            r: JM::constant(Matrix3::identity()),
            p: JV::constant(Vector3::zeros()),
        },
        Base::Planar => {
            let c = |i: usize| coordinate(state.q[i], state.qd[i], state.qdd[i]);
            let (x, y) = (c(0), c(1));
            Pose {
                r: rotation_about(&Vector3::z(), c(2)),
                p: Jet {
                    v: Vector3::new(x.v, y.v, 0.0),
                    d: Vector3::new(x.d, y.d, 0.0),
                    dd: Vector3::new(x.dd, y.dd, 0.0),
                },
            }
        }
        Base::Floating => {
            let f = state.floating.expect("floating state");
            let w = skew(&f.omega);
            Pose {
                r: Jet {
                    v: f.r,
                    d: w * f.r,
                    dd: (skew(&f.domega) + w * w) * f.r,
                },
                // O_B's absolute position does not enter tau: put it at A's origin.
                p: Jet {
                    v: Vector3::zeros(),
                    d: f.v,
                    dd: f.a,
                },
            }
        }
    }
}

/// Every link frame's pose in the world, in the order of [`Robot::links`].
pub fn link_poses(robot: &Robot, base: Base, state: &State) -> Vec<Pose> {
    check_state(robot, base, state);
    let off = base_coords(base);
    let mut poses: Vec<Pose> = Vec::with_capacity(robot.links.len());
    for link in &robot.links {
        let pose = match (&link.joint, link.parent) {
            (Some(j), Some(parent)) => {
                let parent = poses[parent];
                // Joint origin: translate by xyz in the parent's frame, then rotate by rpy.
                let origin_rot = parent.r * JM::constant(j.origin_rot);
                let origin_p = parent.p + parent.r * JV::constant(j.origin_xyz);
                let coord = j
                    .coord
                    .map(|k| coordinate(state.q[off + k], state.qd[off + k], state.qdd[off + k]));
                match j.kind {
                    JointKind::Revolute | JointKind::Continuous => Pose {
                        r: origin_rot * rotation_about(&j.axis, coord.expect("moving joint")),
                        p: origin_p,
                    },
                    JointKind::Prismatic => {
                        let s = coord.expect("moving joint");
                        let slide = Jet {
                            v: j.axis * s.v,
                            d: j.axis * s.d,
                            dd: j.axis * s.dd,
                        };
                        Pose {
                            r: origin_rot,
                            p: origin_p + origin_rot * slide,
                        }
                    }
                    JointKind::Fixed => Pose {
                        r: origin_rot,
                        p: origin_p,
                    },
                }
            }
            _ => base_pose(base, state),
        };
        poses.push(pose);
    }
    poses
}

/// A particle of a link's cloud in the world: its link, mass and position jet.
#[derive(Clone, Copy, Debug)]
pub struct Particle {
    pub link: usize,
    pub mass: f64,
    pub p: JV,
}

/// Every particle of every cloud, with its world position, velocity and acceleration.
pub fn particles(robot: &Robot, base: Base, state: &State) -> Vec<Particle> {
    particles_at(robot, &link_poses(robot, base, state))
}

/// The particles of the links at `poses` (from [`link_poses`]).
fn particles_at(robot: &Robot, poses: &[Pose]) -> Vec<Particle> {
    let mut out = Vec::new();
    for (index, link) in robot.links.iter().enumerate() {
        let pose = poses[index];
        for (mass, r) in &link.cloud {
            out.push(Particle {
                link: index,
                mass: *mass,
                p: pose.p + pose.r * JV::constant(*r),
            });
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Dynamics
// ---------------------------------------------------------------------------------------------

/// The generalised forces (SPEC section 9): the base's part first (planar: force x, y in A and
/// the moment's z about O_B; floating: the force in A, then the moment about O_B in A), then one
/// per moving joint in coordinate order. `gravity` is the field `g` in A (`None`: no gravity).
///
/// Each particle contributes `f = m (p̈ − g)`. A revolute joint's entry is
/// `axisᴬ · Σ (p − O_joint) × f` over the particles outboard of it (its child link included),
/// `O_joint` being the child link frame's origin; a prismatic joint's is `axisᴬ · Σ f`.
pub fn tau(robot: &Robot, base: Base, state: &State, gravity: Option<Vector3<f64>>) -> Vec<f64> {
    let g = gravity.unwrap_or_else(Vector3::zeros);
    let poses = link_poses(robot, base, state);
    let parts = particles_at(robot, &poses);
    let forces: Vec<Vector3<f64>> = parts.iter().map(|pt| (pt.p.dd - g) * pt.mass).collect();

    let mut out = Vec::with_capacity(robot.dofs(base));
    let o_b = poses[0].p.v;
    let total_force = forces.iter().sum::<Vector3<f64>>();
    let total_moment = parts
        .iter()
        .zip(&forces)
        .map(|(pt, f)| (pt.p.v - o_b).cross(f))
        .sum::<Vector3<f64>>();
    match base {
        Base::Fixed => {}
        Base::Planar => out.extend([total_force.x, total_force.y, total_moment.z]),
        Base::Floating => {
            out.extend(total_force.iter());
            out.extend(total_moment.iter());
        }
    }

    let mut joints = vec![0.0; robot.n_joints()];
    for (index, link) in robot.links.iter().enumerate() {
        let Some(joint) = &link.joint else { continue };
        let Some(k) = joint.coord else { continue };
        let axis = poses[index].r.v * joint.axis;
        let origin = poses[index].p.v;
        let outboard = parts
            .iter()
            .zip(&forces)
            .filter(|(pt, _)| robot.is_outboard(pt.link, index));
        joints[k] = match joint.kind {
            JointKind::Revolute | JointKind::Continuous => axis.dot(
                &outboard
                    .map(|(pt, f)| (pt.p.v - origin).cross(f))
                    .sum::<Vector3<f64>>(),
            ),
            JointKind::Prismatic => axis.dot(&outboard.map(|(_, f)| *f).sum::<Vector3<f64>>()),
            JointKind::Fixed => unreachable!("fixed joints have no coordinate"),
        };
    }
    out.extend(joints);
    out
}

/// The kinetic energy `½ Σ m |ṗ|²` of every particle.
pub fn kinetic_energy(robot: &Robot, base: Base, state: &State) -> f64 {
    particles(robot, base, state)
        .iter()
        .map(|pt| 0.5 * pt.mass * pt.p.d.norm_squared())
        .sum()
}

/// The state with every acceleration (a floating base's `a` and `Ω̇` included) zero.
pub fn without_accelerations(state: &State) -> State {
    let mut s = state.clone();
    s.qdd.iter_mut().for_each(|x| *x = 0.0);
    if let Some(f) = &mut s.floating {
        f.a = Vector3::zeros();
        f.domega = Vector3::zeros();
    }
    s
}

/// `h(q, q̇)`: [`tau`] with every acceleration zero.
pub fn bias(robot: &Robot, base: Base, state: &State, gravity: Option<Vector3<f64>>) -> Vec<f64> {
    tau(robot, base, &without_accelerations(state), gravity)
}

/// `M(q)`, column `i` = `tau(q̈ = eᵢ) − tau(q̈ = 0)` (without gravity). The coordinates are
/// those of [`tau`]; a floating base's are its `a` (three) and `Ω̇` (three). Exact up to
/// rounding because `tau` is affine in the accelerations.
pub fn mass_matrix_numeric(robot: &Robot, base: Base, state: &State) -> DMatrix<f64> {
    let n = robot.dofs(base);
    let zero = without_accelerations(state);
    let h = tau(robot, base, &zero, None);
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n {
        let mut s = zero.clone();
        match (base, s.floating.as_mut()) {
            (Base::Floating, Some(f)) if i < 3 => f.a[i] = 1.0,
            (Base::Floating, Some(f)) if i < 6 => f.domega[i - 3] = 1.0,
            (Base::Floating, _) => s.qdd[i - 6] = 1.0,
            _ => s.qdd[i] = 1.0,
        }
        let t = tau(robot, base, &s, None);
        for r in 0..n {
            m[(r, i)] = t[r] - h[r];
        }
    }
    m
}

/// The generalised rates in the order of [`tau`]'s entries (a floating base's `v`, `Ω` first),
/// so that the power of the generalised forces is `rates · tau`.
pub fn rates(state: &State) -> Vec<f64> {
    let mut out = Vec::new();
    if let Some(f) = &state.floating {
        out.extend(f.v.iter());
        out.extend(f.omega.iter());
    }
    out.extend(&state.qd);
    out
}

/// A random state: angles (and a planar base's x, y) in [−π, π], rates and accelerations in
/// [−2, 2]; a floating base's orientation from random roll, pitch, yaw in [−π, π].
pub fn random_state<R: Rng + ?Sized>(robot: &Robot, base: Base, rng: &mut R) -> State {
    let n = base_coords(base) + robot.n_joints();
    let mut draw = |lo: f64, hi: f64, n: usize| {
        (0..n)
            .map(|_| rng.random_range(lo..=hi))
            .collect::<Vec<f64>>()
    };
    let q = draw(-PI, PI, n);
    let qd = draw(-2.0, 2.0, n);
    let qdd = draw(-2.0, 2.0, n);
    let floating = (base == Base::Floating).then(|| {
        let rpy = draw(-PI, PI, 3);
        let v3 = |v: Vec<f64>| Vector3::new(v[0], v[1], v[2]);
        FloatingState {
            r: rpy_matrix([rpy[0], rpy[1], rpy[2]]),
            v: v3(draw(-2.0, 2.0, 3)),
            a: v3(draw(-2.0, 2.0, 3)),
            omega: v3(draw(-2.0, 2.0, 3)),
            domega: v3(draw(-2.0, 2.0, 3)),
        }
    });
    State {
        q,
        qd,
        qdd,
        floating,
    }
}

/// The state `t` later along `q(t) = q + q̇ t + q̈ t²/2` (constant accelerations). Fixed and
/// planar bases only: a floating base's orientation has no closed form in general.
pub fn advance(base: Base, state: &State, t: f64) -> State {
    assert!(base != Base::Floating, "advance: fixed or planar base only");
    let q = state
        .q
        .iter()
        .zip(&state.qd)
        .zip(&state.qdd)
        .map(|((q, qd), qdd)| q + qd * t + 0.5 * qdd * t * t);
    let qd = state
        .qd
        .iter()
        .zip(&state.qdd)
        .map(|(qd, qdd)| qd + qdd * t);
    State {
        q: q.collect(),
        qd: qd.collect(),
        qdd: state.qdd.clone(),
        floating: None,
    }
}

/// Reads a URDF fixture from `tests/fixtures/urdf/NAME.urdf`.
pub fn fixture(name: &str) -> urdf_rs::Robot {
    let path = format!(
        "{}/tests/fixtures/urdf/{name}.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    urdf_rs::read_from_string(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}
