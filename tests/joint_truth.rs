//! Tests of the jointed-robot ground truth `tests/support/joint_truth.rs` and of the benchmark's
//! hand-written recursive Newton-Euler `benches/support/hand_rnea.rs`, both independent of the
//! dtilde engine and of each other.
//!
//! - the URDF fixtures parse and their inertias are physical;
//! - a link's point cloud has the link's mass, centre and inertia;
//! - the truth against closed forms: a single pendulum, a cart-pole (prismatic joint, from
//!   Lagrange's equations), a two-link planar arm (M(q), Coriolis and gravity terms, textbook
//!   formulas);
//! - the energy balance `dT/dt = q̇ · τ` (no gravity) along trajectories, `T` differentiated by
//!   finite differences (a route that never looks at an acceleration);
//! - `τ = M q̈ + h` and M symmetric positive definite for random states of both fixtures on
//!   every base;
//! - the hand RNEA against the truth on 1000 random states of arm7 on a planar base.

#[path = "../benches/support/hand_rnea.rs"]
mod hand_rnea;
#[path = "support/joint_truth.rs"]
mod joint_truth;

use joint_truth::{
    bias, cloud_tensor, fixture, kinetic_energy, mass_matrix_numeric, random_state, rates,
    rpy_matrix, tau, Base, FloatingState, Robot, State,
};
use nalgebra::{DVector, Matrix3, SymmetricEigen, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;

const FIXTURES: [&str; 2] = ["paper_robot", "arm7"];
const BASES: [Base; 3] = [Base::Fixed, Base::Planar, Base::Floating];
const G: f64 = 9.81;

fn robot(name: &str) -> Robot {
    Robot::from_urdf(&fixture(name))
}

fn robot_from_str(urdf: &str) -> Robot {
    Robot::from_urdf(&urdf_rs::read_from_string(urdf).expect("test URDF parses"))
}

/// `|a − b| ≤ tol · max(1, max |b|)`, entry by entry, with a message naming the entry.
fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(1.0_f64, |s, x| s.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * scale,
            "{what}[{i}]: {x} vs {y} (scale {scale})"
        );
    }
}

#[test]
fn fixtures_parse_with_the_expected_joints() {
    let paper = fixture("paper_robot");
    let names: Vec<&str> = paper.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["ring_joint", "shoulder", "elbow", "wrist"]);
    let arm = fixture("arm7");
    assert_eq!(arm.links.len(), 9, "base_link, link1..link7, flange");
    assert_eq!(
        arm.joints
            .iter()
            .filter(|j| j.joint_type == urdf_rs::JointType::Continuous)
            .count(),
        1
    );
    assert_eq!(
        arm.joints
            .iter()
            .filter(|j| j.joint_type == urdf_rs::JointType::Fixed)
            .count(),
        1
    );

    let r = robot("arm7");
    assert_eq!(
        r.joint_names,
        ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"]
    );
    assert_eq!(r.links[0].name, "base_link");
    let j4 = r.links[r.link_index("link4").unwrap()]
        .joint
        .as_ref()
        .unwrap();
    assert!((j4.axis - Vector3::new(0.0, 0.6, 0.8)).norm() < 1e-15);
    assert_eq!(
        robot("paper_robot").joint_names,
        ["ring_joint", "shoulder", "elbow", "wrist"]
    );
}

#[test]
fn fixture_inertias_are_physical() {
    for name in FIXTURES {
        for link in &robot(name).links {
            assert!(link.mass > 0.0, "{name}/{}: mass", link.name);
            let eig = SymmetricEigen::new(link.inertia_urdf).eigenvalues;
            let total = eig.sum();
            for i in 0..3 {
                assert!(eig[i] > 0.0, "{name}/{}: positive definite", link.name);
                assert!(
                    total - eig[i] > eig[i],
                    "{name}/{}: triangle inequality",
                    link.name
                );
            }
        }
    }
}

#[test]
fn point_cloud_has_the_links_mass_centre_and_inertia() {
    let mut worst = 0.0_f64;
    for name in FIXTURES {
        for link in &robot(name).links {
            let (m, c, i) = cloud_tensor(&link.cloud);
            assert!((m - link.mass).abs() <= 1e-14 * link.mass);
            assert!((c - link.inertial_xyz).norm() <= 1e-14);
            // Against the URDF's tensor, rotated from the inertial frame independently here.
            let r = rpy_matrix(link.inertial_rpy);
            let expected = r * link.inertia_urdf * r.transpose();
            let err = (i - expected).norm() / expected.norm();
            assert!(
                err < 1e-13,
                "{name}/{}: cloud tensor off by {err:e}",
                link.name
            );
            worst = worst.max(err);
        }
    }
    // Degenerate tensors: a rod (one principal moment zero, s_i at the edge) and a point mass.
    for inertia in [
        Matrix3::from_diagonal(&Vector3::new(0.0, 0.2, 0.2)),
        Matrix3::zeros(),
    ] {
        let cloud = joint_truth::point_cloud(2.0, &Vector3::new(0.1, 0.0, 0.0), &inertia);
        let (m, c, i) = cloud_tensor(&cloud);
        assert!((m - 2.0).abs() < 1e-15 && (c - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
        assert!((i - inertia).norm() < 1e-14, "degenerate tensor {inertia}");
    }
    println!("point clouds: worst relative tensor error {worst:.1e}");
}

/// One link on a revolute joint about y, its centre at `l` along x, off-diagonal inertia terms
/// that must not leak into the torque about y.
const PENDULUM: &str = r#"<robot name="pendulum">
  <link name="base"/>
  <link name="bob">
    <inertial>
      <origin xyz="0.7 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.01" ixy="0.002" ixz="0.001" iyy="0.04" iyz="-0.003" izz="0.045"/>
    </inertial>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="base"/>
    <child link="bob"/>
    <origin xyz="0.1 -0.2 0.3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>"#;

#[test]
fn single_pendulum_matches_its_closed_form() {
    let r = robot_from_str(PENDULUM);
    let (m, l, iyy) = (1.3, 0.7, 0.04);
    let mut rng = StdRng::seed_from_u64(1);
    let mut worst = 0.0_f64;
    for _ in 0..200 {
        let s = random_state(&r, Base::Fixed, &mut rng);
        let (q, qdd) = (s.q[0], s.qdd[0]);
        // Centre at (l cos q, ·, −l sin q) about the hinge; gravity −G along z.
        let expected = (iyy + m * l * l) * qdd - m * G * l * q.cos();
        let got = tau(&r, Base::Fixed, &s, Some(Vector3::new(0.0, 0.0, -G)))[0];
        let err = (got - expected).abs() / expected.abs().max(1.0);
        assert!(err < 1e-13, "pendulum: {got} vs {expected}");
        worst = worst.max(err);
    }
    println!("pendulum: worst relative error {worst:.1e}");
}

/// A cart on a prismatic joint along x (axis written unnormalised), carrying a pole on a
/// revolute joint about y, its centre at `l` along the pole's x.
const CART_POLE: &str = r#"<robot name="cart_pole">
  <link name="rail"/>
  <link name="cart">
    <inertial>
      <origin xyz="0.05 0.02 -0.01"/>
      <mass value="5.0"/>
      <inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.2" iyz="0.02" izz="0.25"/>
    </inertial>
  </link>
  <link name="pole">
    <inertial>
      <origin xyz="0.6 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0.0002" ixz="-0.0001" iyy="0.03" iyz="0.0003" izz="0.0305"/>
    </inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="rail"/>
    <child link="cart"/>
    <origin xyz="0 0 0.4"/>
    <axis xyz="2 0 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="hinge" type="revolute">
    <parent link="cart"/>
    <child link="pole"/>
    <origin xyz="0.05 0.02 -0.01"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>"#;

#[test]
fn cart_pole_matches_lagrange() {
    let r = robot_from_str(CART_POLE);
    let (mc, m, l, iyy) = (5.0, 0.8, 0.6, 0.03);
    let mut rng = StdRng::seed_from_u64(7);
    let mut worst = 0.0_f64;
    for _ in 0..200 {
        let s = random_state(&r, Base::Fixed, &mut rng);
        let (th, thd) = (s.q[1], s.qd[1]);
        let (xdd, thdd) = (s.qdd[0], s.qdd[1]);
        // T = ½ (M + m) ẋ² − m l sin θ ẋ θ̇ + ½ (m l² + I) θ̇², V = −m G l sin θ.
        let expected = [
            (mc + m) * xdd - m * l * th.sin() * thdd - m * l * th.cos() * thd * thd,
            -m * l * th.sin() * xdd + (m * l * l + iyy) * thdd - m * G * l * th.cos(),
        ];
        let got = tau(&r, Base::Fixed, &s, Some(Vector3::new(0.0, 0.0, -G)));
        assert_close(&got, &expected, 1e-13, "cart-pole tau");
        for k in 0..2 {
            worst = worst.max((got[k] - expected[k]).abs() / expected[k].abs().max(1.0));
        }
    }
    println!("cart-pole: worst relative error {worst:.1e}");
}

/// Two links in the xy plane, both about z: link 1 (length l1, centre lc1), link 2 (centre lc2).
const TWO_LINK: &str = r#"<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0.25 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0.0003" iyy="0.03" iyz="-0.0002" izz="0.031"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="0.2 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="-0.0001" ixz="0.0002" iyy="0.016" iyz="0.0001" izz="0.0165"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="upper"/>
    <child link="lower"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>"#;

#[test]
fn two_link_arm_matches_the_textbook() {
    let r = robot_from_str(TWO_LINK);
    let (m1, m2, l1, lc1, lc2, i1, i2) = (2.0, 1.2, 0.5, 0.25, 0.2, 0.031, 0.0165);
    let gravity = Vector3::new(0.0, -G, 0.0);
    let mut rng = StdRng::seed_from_u64(2);
    let (mut worst_m, mut worst_tau) = (0.0_f64, 0.0_f64);
    for _ in 0..200 {
        let s = random_state(&r, Base::Fixed, &mut rng);
        let (q1, q2) = (s.q[0], s.q[1]);
        let (qd1, qd2) = (s.qd[0], s.qd[1]);
        let c2 = q2.cos();
        let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        let h = m2 * l1 * lc2 * q2.sin();
        let g1 = (m1 * lc1 + m2 * l1) * G * q1.cos() + m2 * lc2 * G * (q1 + q2).cos();
        let g2 = m2 * lc2 * G * (q1 + q2).cos();
        let coriolis = [-h * (2.0 * qd1 * qd2 + qd2 * qd2), h * qd1 * qd1];

        let mm = mass_matrix_numeric(&r, Base::Fixed, &s);
        let expected_m = [m11, m12, m12, m22];
        let got_m = [mm[(0, 0)], mm[(0, 1)], mm[(1, 0)], mm[(1, 1)]];
        assert_close(&got_m, &expected_m, 1e-13, "two-link M");
        assert_close(
            &bias(&r, Base::Fixed, &s, None),
            &coriolis,
            1e-13,
            "two-link Coriolis",
        );
        let expected_tau = [
            m11 * s.qdd[0] + m12 * s.qdd[1] + coriolis[0] + g1,
            m12 * s.qdd[0] + m22 * s.qdd[1] + coriolis[1] + g2,
        ];
        let got_tau = tau(&r, Base::Fixed, &s, Some(gravity));
        assert_close(&got_tau, &expected_tau, 1e-13, "two-link tau");
        for k in 0..4 {
            worst_m = worst_m.max((got_m[k] - expected_m[k]).abs() / m11);
        }
        for k in 0..2 {
            worst_tau = worst_tau
                .max((got_tau[k] - expected_tau[k]).abs() / expected_tau[k].abs().max(1.0));
        }
    }
    println!("two-link arm: worst M error {worst_m:.1e} (relative to M11), worst tau error {worst_tau:.1e}");
}

/// The rotation by `angle` about the unit axis `u` (Rodrigues), written again here.
fn axis_angle(u: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let k = joint_truth::skew(u);
    Matrix3::identity() + k * angle.sin() + k * k * (1.0 - angle.cos())
}

/// The state at time `t` on a trajectory with constant accelerations. A floating base turns
/// about a fixed axis (the direction of its `Ω` and `Ω̇`, made parallel here) so that its
/// orientation has the closed form `Rot(u, φ(t)) R₀`.
fn on_trajectory(base: Base, s: &State, t: f64) -> State {
    if base != Base::Floating {
        return joint_truth::advance(base, s, t);
    }
    let f = s.floating.unwrap();
    let u = f.omega.normalize();
    let (w, dw) = (f.omega.norm(), f.domega.dot(&u));
    let mut out = joint_truth::advance(
        Base::Fixed,
        &State {
            floating: None,
            ..s.clone()
        },
        t,
    );
    out.floating = Some(FloatingState {
        r: axis_angle(&u, w * t + 0.5 * dw * t * t) * f.r,
        v: f.v + f.a * t,
        a: f.a,
        omega: u * (w + dw * t),
        domega: u * dw,
    });
    out
}

#[test]
fn energy_balance_along_trajectories() {
    let mut rng = StdRng::seed_from_u64(3);
    let mut worst = 0.0_f64;
    for name in FIXTURES {
        let r = robot(name);
        for base in BASES {
            for _ in 0..10 {
                let mut s = random_state(&r, base, &mut rng);
                if let Some(f) = &mut s.floating {
                    f.domega = f.omega.normalize() * f.domega.norm();
                }
                for t in [0.0, 0.37, -0.8] {
                    let at = on_trajectory(base, &s, t);
                    // dT/dt by the five-point stencil (error O(h⁴)).
                    let h = 1e-3;
                    let e = |dt: f64| kinetic_energy(&r, base, &on_trajectory(base, &s, t + dt));
                    let dt_dt = (e(-2.0 * h) - 8.0 * e(-h) + 8.0 * e(h) - e(2.0 * h)) / (12.0 * h);
                    let power: f64 = rates(&at)
                        .iter()
                        .zip(tau(&r, base, &at, None))
                        .map(|(v, f)| v * f)
                        .sum();
                    let scale = kinetic_energy(&r, base, &at).max(1.0);
                    let err = (dt_dt - power).abs() / scale;
                    assert!(
                        err < 1e-7,
                        "{name} {base:?} t={t}: dT/dt {dt_dt} vs q̇·τ {power}"
                    );
                    worst = worst.max(err);
                }
            }
        }
    }
    println!("energy balance: worst |dT/dt − q̇·τ| / max(T, 1) = {worst:.1e}");
}

#[test]
fn mass_matrix_symmetric_positive_definite_and_tau_affine() {
    let mut rng = StdRng::seed_from_u64(4);
    let gravity = Some(Vector3::new(0.0, 0.0, -G));
    let mut worst_asym = 0.0_f64;
    let mut min_eig = f64::INFINITY;
    for name in FIXTURES {
        let r = robot(name);
        for base in BASES {
            for _ in 0..50 {
                let s = random_state(&r, base, &mut rng);
                let m = mass_matrix_numeric(&r, base, &s);
                let n = r.dofs(base);
                assert_eq!(m.shape(), (n, n));
                let asym = (&m - m.transpose()).norm() / m.norm();
                assert!(asym < 1e-13, "{name} {base:?}: M asymmetric by {asym:e}");
                worst_asym = worst_asym.max(asym);
                let eig = SymmetricEigen::new((&m + m.transpose()) * 0.5).eigenvalues;
                let lo = eig.min();
                assert!(
                    lo > 0.0,
                    "{name} {base:?}: M not positive definite (eigenvalue {lo:e})"
                );
                min_eig = min_eig.min(lo);

                // tau = M · accelerations + bias, the accelerations in tau's order.
                let mut acc = Vec::new();
                if let Some(f) = &s.floating {
                    acc.extend(f.a.iter());
                    acc.extend(f.domega.iter());
                }
                acc.extend(&s.qdd);
                let affine =
                    &m * DVector::from_vec(acc) + DVector::from_vec(bias(&r, base, &s, gravity));
                assert_close(
                    &tau(&r, base, &s, gravity),
                    affine.as_slice(),
                    1e-12,
                    "tau = M qdd + h",
                );
            }
        }
    }
    println!("mass matrices: worst asymmetry {worst_asym:.1e}, smallest eigenvalue {min_eig:.2e}");
}

#[test]
fn gravity_is_a_base_acceleration() {
    // Einstein's elevator: on a floating base, gravity g is the same as accelerating O_B by −g.
    let r = robot("paper_robot");
    let g = Vector3::new(0.3, -0.5, -G);
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..20 {
        let s = random_state(&r, Base::Floating, &mut rng);
        let mut lifted = s.clone();
        lifted.floating.as_mut().unwrap().a -= g;
        assert_close(
            &tau(&r, Base::Floating, &s, Some(g)),
            &tau(&r, Base::Floating, &lifted, None),
            1e-12,
            "elevator",
        );
    }
}

#[test]
fn hand_rnea_agrees_with_the_truth_on_arm7() {
    let urdf = fixture("arm7");
    let r = Robot::from_urdf(&urdf);
    let mut chain = hand_rnea::HandChain::from_urdf(&urdf);
    assert_eq!(chain.n_joints(), r.n_joints());
    let mut rng = StdRng::seed_from_u64(6);
    let mut out = vec![0.0; 3 + chain.n_joints()];
    let mut worst = 0.0_f64;
    for k in 0..1000 {
        // Half the states without gravity, half with it.
        let gravity = (k % 2 == 1).then(|| Vector3::new(0.0, 0.0, -G));
        chain.gravity = gravity.unwrap_or_else(Vector3::zeros);
        let s = random_state(&r, Base::Planar, &mut rng);
        chain.tau(&s.q, &s.qd, &s.qdd, &mut out);
        let truth = tau(&r, Base::Planar, &s, gravity);
        let scale = truth.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for (i, (a, b)) in out.iter().zip(&truth).enumerate() {
            let err = (a - b).abs() / scale;
            assert!(err <= 1e-10, "state {k}, entry {i}: hand {a} vs truth {b}");
            worst = worst.max(err);
        }
    }
    println!("hand RNEA vs truth, arm7 planar, 1000 states: worst error {worst:.1e} (relative to max |tau|)");
}
