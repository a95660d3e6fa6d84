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

/// A link named `j`, whose mass is the constant `m_j`: the model loads and its tau is derived,
/// where the joints' sums over bodies, written with the element `j` and its mass `m_j`, collided
/// with it ("the element's `m_j` is already a name of the model"); so do a link `j_1` beside it
/// and a hand-written `let j`.
#[test]
fn a_link_named_j_imports_into_a_model_whose_tau_derives() {
    let link = |name: &str| {
        format!(
            "<link name=\"{name}\"><inertial><origin xyz=\"0.1 0 0\"/><mass value=\"1\"/>\
             <inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>\
             </link>"
        )
    };
    let joint = |name: &str, parent: &str, child: &str| {
        format!(
            "<joint name=\"{name}\" type=\"revolute\"><parent link=\"{parent}\"/>\
             <child link=\"{child}\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 0 1\"/></joint>"
        )
    };
    let robots = [
        format!(
            "<robot name=\"t\">{}{}{}</robot>",
            link("root"),
            link("j"),
            joint("jj", "root", "j")
        ),
        format!(
            "<robot name=\"t\">{}{}{}{}{}</robot>",
            link("root"),
            link("j"),
            link("j_1"),
            joint("j1", "root", "j"),
            joint("j2", "j", "j_1")
        ),
    ];
    for urdf in &robots {
        for base in [Base::Fixed, Base::Planar, Base::Floating] {
            let text = model_text(urdf, base).unwrap();
            let model = dtilde_symbolic::Model::parse(&text)
                .unwrap_or_else(|e| panic!("{base}: {e}\n{text}"));
            let forms = model
                .joint_forms("general")
                .unwrap_or_else(|e| panic!("{base}: {e}"));
            let joints = urdf.matches("<joint").count();
            let base_entries = match base {
                Base::Fixed => 0,
                Base::Planar => 3,
                Base::Floating => 6,
            };
            assert_eq!(forms.tau.len(), base_entries + joints, "{base}");
        }
    }
    // The same in a model written by hand: a composite `j` and a scalar `m_j_1`.
    let text = model_text(&robots[0], Base::Fixed).unwrap()
        + "/// A composite named as the sums' element.\nlet j = o_jj;\n\
           /// A scalar named as the next element's mass.\nscalar m_j_1 = 2;\n";
    let model = dtilde_symbolic::Model::parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(model.joint_forms("general").unwrap().tau.len(), 1);
}
