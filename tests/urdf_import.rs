//! `dtilde import`'s writer on the URDF fixtures of `tests/fixtures/urdf/`: the model text it
//! writes (snapshots, read by hand), and the inertia it turns by an inertial rpy checked against
//! an independent rotation (nalgebra's Euler angles, URDF's R = Rz(y) Ry(p) Rx(r)).

use dtilde_symbolic::urdf::{model_text, Base};
use nalgebra::{Matrix3, Rotation3};

fn fixture(name: &str) -> String {
    let path = format!("{}/tests/fixtures/urdf/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn paper_robot_on_a_planar_base() {
    let text = model_text(&fixture("paper_robot.urdf"), Base::Planar).unwrap();
    insta::assert_snapshot!("urdf_paper_robot_planar", text);
}

#[test]
fn arm7_on_a_fixed_base() {
    let text = model_text(&fixture("arm7.urdf"), Base::Fixed).unwrap();
    insta::assert_snapshot!("urdf_arm7_fixed", text);
}

/// The numbers of the line that starts with `head`, in order.
fn numbers(text: &str, head: &str) -> Vec<f64> {
    let line = text
        .lines()
        .find(|l| l.starts_with(head))
        .unwrap_or_else(|| panic!("no line `{head}`"));
    let value = &line[line.find('=').unwrap() + 1..line.find("fixed").unwrap()];
    value
        .split(['[', ']', ','])
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect()
}

#[test]
fn inertias_turned_by_their_rpy_are_r_i_rt() {
    let text = model_text(&fixture("arm7.urdf"), Base::Fixed).unwrap();
    // arm7's link2, link5 and link6 have inertial rpy: (rpy, the URDF's ixx ixy ixz iyy iyz izz).
    let cases = [
        (
            "link2",
            [0.1, 0.2, -0.3],
            [0.018, -0.0004, 0.0006, 0.005, 0.0007, 0.017],
        ),
        (
            "link5",
            [std::f64::consts::FRAC_PI_2, 0.0, 0.2],
            [0.005, 0.0002, -0.0001, 0.0016, 0.0002, 0.0048],
        ),
        (
            "link6",
            [0.0, -0.25, 0.4],
            [0.0022, -0.0001, 0.00015, 0.0021, 0.0001, 0.0009],
        ),
    ];
    for (link, [r, p, y], [xx, xy, xz, yy, yz, zz]) in cases {
        let given = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        let rot = Rotation3::from_euler_angles(r, p, y).into_inner();
        let want = rot * given * rot.transpose();
        let got = numbers(&text, &format!("tensor I_{link} ="));
        assert_eq!(got.len(), 9, "{link}");
        for a in 0..3 {
            for b in 0..3 {
                let diff = (got[3 * a + b] - want[(a, b)]).abs();
                assert!(
                    diff < 1e-15,
                    "{link}[{a}][{b}]: {} against {}",
                    got[3 * a + b],
                    want[(a, b)]
                );
            }
        }
        // The trace, invariant under rotation, is the URDF's.
        let trace = got[0] + got[4] + got[8];
        assert!(
            (trace - (xx + yy + zz)).abs() < 1e-15,
            "{link}: trace {trace}"
        );
    }
    // link4's axis 0 0.6 0.8 is already a unit vector.
    assert_eq!(numbers(&text, "vector a_joint4 ="), [0.0, 0.6, 0.8]);
}

/// The engine reads what the writer writes: both fixtures on every base.
#[test]
fn written_models_parse() {
    for name in ["paper_robot.urdf", "arm7.urdf"] {
        for base in [Base::Fixed, Base::Planar, Base::Floating] {
            let text = model_text(&fixture(name), base).unwrap();
            if let Err(e) = dtilde_symbolic::Model::parse(&text) {
                panic!("{name} on a {base} base does not parse: {e}\n{text}");
            }
        }
    }
}
