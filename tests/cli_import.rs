//! `dtilde import ROBOT.urdf [--base fixed|planar|floating]`, run as a user runs it
//! (`CARGO_BIN_EXE_dtilde`).
//!
//! What it proves: both URDF fixtures import on every base, printing on standard output what
//! `dtilde_symbolic::urdf::model_text` writes (planar by default) and nothing on standard error;
//! a malformed file, a URDF the writer rejects, a missing file and an unknown `--base` each end
//! with exit status 2, nothing on standard output and one line on standard error that names the
//! problem, and no panic; so do a link whose mass is negative or whose inertia is not finite or
//! is one no body has (principal moments that break the triangle inequality),
//! and `dtilde --model FILE eval tau` on a model with an error of the joints language, elements
//! nested 30000 deep (which aborted the process) and a `--gravity` that is not three numbers;
//! `emit tau --naive --counts` counts the naive form, while `emit tau --naive` is an error; and
//! `--gravity X,Y,Z` writes the model's gravity, under which a pendulum's tau is its closed form.

use dtilde_symbolic::urdf::{model_text, model_text_with_gravity, Base};
use std::path::PathBuf;
use std::process::Command;

/// What one run of the binary did.
#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn dtilde(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_dtilde"))
        .args(args)
        .output()
        .expect("the binary runs");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8(out.stdout).expect("standard output is UTF-8"),
        stderr: String::from_utf8(out.stderr).expect("standard error is UTF-8"),
    }
}

fn fixture(name: &str) -> String {
    format!("{}/tests/fixtures/urdf/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// A file of the given text under the temporary directory, removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str, text: &str) -> TempFile {
        let path =
            std::env::temp_dir().join(format!("dtilde-cli-import-{}-{name}", std::process::id()));
        std::fs::write(&path, text).expect("the temporary file is written");
        TempFile(path)
    }

    fn path(&self) -> &str {
        self.0.to_str().expect("a UTF-8 temporary path")
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The run failed as bad input must: status 2, one line naming every word, nothing printed.
fn assert_bad_input(run: &Run, words: &[&str]) {
    assert_eq!(run.code, Some(2), "{run:?}");
    assert!(run.stdout.is_empty(), "{run:?}");
    assert!(!run.stderr.contains("panicked"), "{run:?}");
    assert_eq!(run.stderr.lines().count(), 1, "{run:?}");
    assert!(run.stderr.ends_with('\n'), "{run:?}");
    for w in words {
        assert!(run.stderr.contains(w), "{w} not named: {run:?}");
    }
}

#[test]
fn imports_both_fixtures_on_every_base() {
    for name in ["paper_robot.urdf", "arm7.urdf"] {
        let path = fixture(name);
        let urdf = std::fs::read_to_string(&path).unwrap();
        let default = dtilde(&["import", &path]);
        assert_eq!(default.code, Some(0), "{default:?}");
        assert!(default.stderr.is_empty(), "{default:?}");
        assert_eq!(default.stdout, model_text(&urdf, Base::Planar).unwrap());
        for (flag, base) in [
            ("fixed", Base::Fixed),
            ("planar", Base::Planar),
            ("floating", Base::Floating),
        ] {
            let run = dtilde(&["import", &path, "--base", flag]);
            assert_eq!(run.code, Some(0), "{run:?}");
            assert_eq!(
                run.stdout,
                model_text(&urdf, base).unwrap(),
                "{name} --base {flag}"
            );
            assert!(run.stdout.contains(&format!("frame 0 in A {flag};")));
        }
    }
}

#[test]
fn malformed_urdf_exits_2_naming_the_problem() {
    let text = std::fs::read_to_string(fixture("arm7.urdf")).unwrap();
    let truncated = TempFile::new("truncated.urdf", &text[..text.len() / 2]);
    assert_bad_input(
        &dtilde(&["import", truncated.path()]),
        &["malformed URDF", "truncated.urdf"],
    );
    let garbage = TempFile::new("garbage.urdf", "this is not XML <<<");
    assert_bad_input(&dtilde(&["import", garbage.path()]), &["malformed URDF"]);
}

/// Elements nested 30000 deep (at the top and inside a link) exit 2 naming the limit and the
/// line, where the XML reader's recursion overflowed the stack and the process aborted.
#[test]
fn deeply_nested_urdf_exits_2_naming_the_limit() {
    let deep = format!("{}{}", "<foo>".repeat(30_000), "</foo>".repeat(30_000));
    for (name, text) in [
        (
            "deep-top.urdf",
            format!("<robot name=\"x\"><link name=\"base\"/>\n{deep}</robot>"),
        ),
        (
            "deep-link.urdf",
            format!("<robot name=\"x\">\n<link name=\"base\">{deep}</link></robot>"),
        ),
    ] {
        let file = TempFile::new(name, &text);
        assert_bad_input(
            &dtilde(&["import", file.path()]),
            &[name, "nest more than 256 deep", "line 2"],
        );
    }
}

#[test]
fn rejected_urdf_exits_2_naming_the_joint() {
    let text = r#"<robot name="r">
  <link name="a"/><link name="b"/>
  <joint name="free_joint" type="floating"><parent link="a"/><child link="b"/></joint>
</robot>"#;
    let file = TempFile::new("floating.urdf", text);
    assert_bad_input(
        &dtilde(&["import", file.path()]),
        &["`free_joint`", "floating"],
    );
}

#[test]
fn missing_file_exits_2() {
    assert_bad_input(
        &dtilde(&["import", "/nonexistent/robot.urdf"]),
        &["cannot read URDF", "/nonexistent/robot.urdf"],
    );
}

#[test]
fn unknown_base_exits_2() {
    assert_bad_input(
        &dtilde(&["import", &fixture("arm7.urdf"), "--base", "wheeled"]),
        &["`wheeled`", "fixed, planar or floating"],
    );
}

/// A URDF's inertia is six numbers, so it is symmetric by construction; what the importer checks
/// of a link's physics is that its numbers are finite, its mass is not negative, and its
/// principal moments meet the triangle inequality (the importer's unit tests try the bound).
#[test]
fn unphysical_link_exits_2_naming_the_link() {
    let link = |name: &str, mass: &str, ixx: &str| {
        format!(
            "<link name=\"{name}\"><inertial><mass value=\"{mass}\"/><inertia ixx=\"{ixx}\" \
             ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
        )
    };
    let robot = |arm: String| {
        format!(
            "<robot name=\"r\">{}{arm}<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/>\
             <child link=\"arm\"/><axis xyz=\"0 0 1\"/></joint></robot>",
            link("a", "1", "1")
        )
    };
    let negative = TempFile::new("negative-mass.urdf", &robot(link("arm", "-2", "1")));
    assert_bad_input(
        &dtilde(&["import", negative.path()]),
        &["link `arm`", "mass -2", "is negative"],
    );
    let nan = TempFile::new("nan-inertia.urdf", &robot(link("arm", "1", "nan")));
    assert_bad_input(
        &dtilde(&["import", nan.path()]),
        &["link `arm`", "not finite"],
    );
    // ixx = 3 > iyy + izz = 2: no body has it.
    let unphysical = TempFile::new("triangle.urdf", &robot(link("arm", "1", "3")));
    assert_bad_input(
        &dtilde(&["import", unphysical.path()]),
        &["link `arm`", "1.0, 1.0 and 3.0", "triangle inequality"],
    );
}

/// A model file with an error of the joints language: `eval tau` ends with exit status 2 and one
/// line that names the file, the position and the problem.
#[test]
fn jointed_model_with_an_error_exits_2_naming_it() {
    let cases = [
        (
            "no-axis.dtl",
            "frame A;\nframe 0 in A planar;\nframe L in 0 revolute j { origin o; }\n",
            "3:37: joint `j` needs an axis: write `axis a;`",
        ),
        (
            "turns.dtl",
            "frame A;\nframe 0 in A planar;\nframe L in 0 turns w;\n",
            "3:7: frame `L` turns freely, but this is a jointed model",
        ),
        (
            "asymmetric.dtl",
            "frame A;\nframe 0 in A planar;\nscalar m = 1;\n\
             tensor I = [[1, 2, 0], [0, 1, 0], [0, 0, 1]] fixed in 0;\n\
             body B in 0 { mass m; inertia I; }\n",
            "4:17: the tensor `I` is not symmetric",
        ),
    ];
    for (name, text, message) in cases {
        let file = TempFile::new(name, text);
        let run = dtilde(&["--model", file.path(), "eval", "tau"]);
        assert_bad_input(&run, &[&format!("{}:{message}", file.path())]);
    }
}

/// `emit --naive` on a joint-space quantity: with `--counts`, the naive form's count (which is
/// larger than the kernel's), not the kernel's own under another name; without it an error,
/// since only the optimised kernel is emitted.
#[test]
fn emit_naive_counts_of_a_joint_space_quantity_are_the_naive_forms() {
    let urdf = std::fs::read_to_string(fixture("paper_robot.urdf")).unwrap();
    let model = TempFile::new("naive.dtl", &model_text(&urdf, Base::Fixed).unwrap());
    let count = |naive: bool| {
        let mut args = vec!["--model", model.path(), "emit", "tau", "--counts"];
        args.extend(naive.then_some("--naive"));
        let run = dtilde(&args);
        assert_eq!(run.code, Some(0), "{run:?}");
        let c: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        c["mul"].as_u64().unwrap() + c["add"].as_u64().unwrap()
    };
    let (optimised, naive) = (count(false), count(true));
    assert!(naive > optimised, "naive {naive}, optimised {optimised}");
    assert_bad_input(
        &dtilde(&["--model", model.path(), "emit", "tau", "--naive"]),
        &["`--naive`", "`tau`", "--counts"],
    );
}

/// `explain` of a joint-space quantity names the vector equations it projects, which can be
/// explained, instead of calling it unknown; each of those equations is explained.
#[test]
fn explain_of_a_joint_space_quantity_names_its_equations() {
    let urdf = std::fs::read_to_string(fixture("paper_robot.urdf")).unwrap();
    let model = TempFile::new("explain.dtl", &model_text(&urdf, Base::Planar).unwrap());
    for quantity in ["tau", "bias", "mass_matrix"] {
        let run = dtilde(&["--model", model.path(), "explain", quantity]);
        assert_bad_input(
            &run,
            &[&format!("`{quantity}`"), "joint-space", "tau_base_force"],
        );
        assert!(!run.stderr.contains("unknown"), "{run:?}");
        let named = run
            .stderr
            .trim_end()
            .rsplit(": ")
            .next()
            .unwrap()
            .to_owned();
        for equation in named.split(", ") {
            let explained = dtilde(&["--model", model.path(), "explain", equation]);
            assert_eq!(explained.code, Some(0), "{equation}: {explained:?}");
        }
    }
}

#[test]
fn a_robot_without_coordinates_has_no_kernels_and_says_so() {
    // A fixed base and only a fixed joint: no coordinates. The kernels' state struct would have
    // no field and an unused `T` (which does not compile); `emit` says why there is no kernel.
    let urdf = TempFile::new(
        "rigid.urdf",
        r#"<robot name="rigid">
  <link name="base"/>
  <link name="tool"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="base"/><child link="tool"/></joint>
</robot>"#,
    );
    let import = dtilde(&["import", urdf.path(), "--base", "fixed"]);
    assert_eq!(import.code, Some(0), "{import:?}");
    let model = TempFile::new("rigid.dtl", &import.stdout);
    for quantity in ["tau", "bias", "mass_matrix"] {
        for counts in [&[][..], &["--counts"][..]] {
            let mut args = vec!["--model", model.path(), "emit", quantity];
            args.extend_from_slice(counts);
            assert_bad_input(&dtilde(&args), &["no coordinates", "fixed base"]);
        }
    }
    // The same robot on a planar base has the base's three.
    let import = dtilde(&["import", urdf.path(), "--base", "planar"]);
    let model = TempFile::new("rigid_planar.dtl", &import.stdout);
    let emit = dtilde(&["--model", model.path(), "emit", "tau"]);
    assert_eq!(emit.code, Some(0), "{emit:?}");
    assert!(
        emit.stdout.contains("pub const DOF: usize = 3usize;"),
        "{}",
        emit.stdout
    );
}

#[test]
fn one_state_file_serves_tau_bias_and_the_mass_matrix() {
    // As the README's workflow runs it: one JSON state of every coordinate's q, q̇ and q̈. The
    // mass matrix reads no rate and τ no base position; each leaves those unread, where they
    // were rejected as unknown inputs. A name of no coordinate is still an error.
    let import = dtilde(&["import", &fixture("arm7.urdf")]);
    let model = TempFile::new("arm7_state.dtl", &import.stdout);
    let mut state = serde_json::Map::new();
    let coordinates = ["base_x", "base_y", "base_yaw"]
        .map(String::from)
        .into_iter()
        .chain((1..=7).map(|i| format!("joint{i}")));
    for (k, c) in coordinates.enumerate() {
        for (prefix, scale) in [("q_", 0.3), ("qd_", -0.2), ("qdd_", 0.5)] {
            state.insert(format!("{prefix}{c}"), (scale * (k as f64 + 1.0)).into());
        }
    }
    let file = TempFile::new(
        "arm7_state.json",
        &serde_json::Value::from(state).to_string(),
    );
    let mut values = Vec::new();
    for quantity in ["tau", "bias", "mass_matrix"] {
        let run = dtilde(&[
            "--model",
            model.path(),
            "eval",
            quantity,
            "--input",
            file.path(),
        ]);
        assert_eq!(run.code, Some(0), "{quantity}: {run:?}");
        values.push(serde_json::from_str::<serde_json::Value>(&run.stdout).unwrap());
    }
    // τ = M q̈ + h on that state.
    let qdd: Vec<f64> = (0..10).map(|k| 0.5 * (k as f64 + 1.0)).collect();
    let number = |v: &serde_json::Value| v.as_f64().unwrap();
    let (tau, bias, mass) = (&values[0], &values[1], &values[2]);
    assert_eq!(mass.as_array().unwrap().len(), 10, "{mass}");
    for (i, row) in mass.as_array().unwrap().iter().enumerate() {
        let m_qdd: f64 = qdd
            .iter()
            .enumerate()
            .map(|(j, a)| number(&row[j]) * a)
            .sum();
        let (tau, bias) = (number(&tau[i]), number(&bias[i]));
        assert!(
            (tau - (m_qdd + bias)).abs() <= 1e-9 * (1.0 + tau.abs()),
            "{i}: {tau} {m_qdd} {bias}"
        );
    }
    let bogus = TempFile::new("arm7_bogus.json", r#"{"q_joint1": 0.1, "q_joint9": 0.2}"#);
    let run = dtilde(&[
        "--model",
        model.path(),
        "eval",
        "mass_matrix",
        "--input",
        bogus.path(),
    ]);
    assert_bad_input(&run, &["unknown input `q_joint9`"]);
}

/// A one-link pendulum: a bob of mass 2 at 0.7 below the pivot on a revolute joint about y.
const PENDULUM: &str = r#"<robot name="pendulum">
  <link name="pivot"/>
  <link name="bob">
    <inertial>
      <origin xyz="0 0 -0.7"/>
      <mass value="2"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="swing" type="revolute">
    <parent link="pivot"/><child link="bob"/><axis xyz="0 1 0"/>
  </joint>
</robot>"#;

/// `import --gravity X,Y,Z` writes the model's `gravity` line, and `eval tau` of the pendulum is
/// the closed form: the bob at r = Ry(q) (0, 0, −l), its torque about y to hold it against
/// gravity (0, 0, −g) is (r × m (0, 0, g))_y = m g l sin q, and to turn it (I_yy + m l²) q̈
/// (its centripetal acceleration is along r, and ω × Iω is zero about a principal axis); without
/// `--gravity` there is no gravity line and tau is the inertial part alone.
#[test]
fn gravity_option_writes_gravity_and_tau_is_the_pendulums() {
    let urdf = TempFile::new("pendulum.urdf", PENDULUM);
    let (m, l, iyy, g) = (2.0f64, 0.7f64, 0.03f64, 9.81f64);
    let (q, qd, qdd) = (0.4f64, 1.3f64, -0.6f64);
    let state = TempFile::new(
        "pendulum-state.json",
        &format!("{{\"q_swing\": {q}, \"qd_swing\": {qd}, \"qdd_swing\": {qdd}}}"),
    );
    for (gravity, want) in [
        (
            Some("0,0,-9.81"),
            (iyy + m * l * l) * qdd + m * g * l * q.sin(),
        ),
        (None, (iyy + m * l * l) * qdd),
    ] {
        let mut args = vec!["import", urdf.path(), "--base", "fixed"];
        args.extend(gravity.iter().flat_map(|g| ["--gravity", *g]));
        let run = dtilde(&args);
        assert_eq!(run.code, Some(0), "{run:?}");
        assert!(run.stderr.is_empty(), "{run:?}");
        let line = "gravity [0.0, 0.0, -9.81] in A;";
        assert_eq!(
            run.stdout.lines().any(|l| l == line),
            gravity.is_some(),
            "{}",
            run.stdout
        );
        let model = TempFile::new("pendulum.dtl", &run.stdout);
        let eval = dtilde(&[
            "--model",
            model.path(),
            "eval",
            "tau",
            "--input",
            state.path(),
        ]);
        assert_eq!(eval.code, Some(0), "{eval:?}");
        let tau: Vec<f64> = serde_json::from_str(&eval.stdout).unwrap();
        assert_eq!(tau.len(), 1, "{eval:?}");
        assert!(
            (tau[0] - want).abs() <= 1e-12 * want.abs(),
            "gravity {gravity:?}: tau {} against {want}",
            tau[0]
        );
    }
    // The written model is model_text_with_gravity's.
    let run = dtilde(&["import", urdf.path(), "--gravity", "-1.5,0,2e-3"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert_eq!(
        run.stdout,
        model_text_with_gravity(PENDULUM, Base::Planar, Some([-1.5, 0.0, 2e-3])).unwrap()
    );
    assert!(
        run.stdout.contains("gravity [-1.5, 0.0, 0.002] in A;"),
        "{}",
        run.stdout
    );
}

/// A `--gravity` that is not three finite numbers exits 2 naming the option and the value.
#[test]
fn bad_gravity_exits_2_naming_it() {
    let urdf = TempFile::new("pendulum-bad-gravity.urdf", PENDULUM);
    for value in ["1,2", "0,0,-9.81,1", "0,x,0", "0,0,inf", "0,0,1e-40", ""] {
        assert_bad_input(
            &dtilde(&["import", urdf.path(), "--gravity", value]),
            &["--gravity", &format!("`{value}`")],
        );
    }
}
