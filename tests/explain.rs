//! `dtilde explain`: every step keeps the value of the one before it (the mode's steps excepted,
//! which are checked against what the mode assumes), the last step is the form `show` prints,
//! and the derivation of eq7 is guarded by snapshots in every mode, that of eq16 (a sum over
//! bodies) in `fixed`.

use dtilde::cli::{explain, show};
use dtilde::symbolic::bodies;
use dtilde::symbolic::explain::{explain as steps_of, Form, Rule, Tree};
use dtilde::symbolic::mode::degree;
use dtilde::symbolic::recip;
use dtilde::symbolic::{chain_model, Assignment, Expanded, Format, Model, VPoly, Q};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const EQUATIONS: [&str; 3] = ["eq7", "eq21", "eq31"];
const MODES: [&str; 3] = ["general", "fixed", "limited"];
const POINTS: usize = 20;
/// The quantities with sums over bodies, the last two tensor-valued.
const SUMS: [&str; 5] = ["eq16", "eq24", "eq32", "inertia_O", "d0_inertia_O"];

/// The value of each step: an intermediate form through the engine's expansion (a sum over a
/// body by the engine's reduction), its reciprocals of masses normalized, a canonical form as
/// it is.
fn values(model: &Model, equation: &str, mode: &str) -> Vec<(Rule, VPoly)> {
    let explanation = steps_of(model, equation, mode).unwrap();
    let value = |form: &Form| match form {
        Form::Tree(t) => match t.expand(model).unwrap() {
            Expanded::Vector(v) => {
                recip::normalize(&v, &model.recips.recips, &model.limits).unwrap()
            }
            Expanded::Scalar(_) => panic!("{equation}: a step became a scalar"),
        },
        Form::Canonical(p) => p.clone(),
    };
    explanation
        .steps
        .iter()
        .map(|s| (s.rule.clone(), value(&s.form)))
        .collect()
}

/// Random inputs for every letter of `forms`, positive masses, and the reciprocals of their
/// sums.
fn random_point(model: &Model, rng: &mut StdRng, forms: &[&VPoly]) -> Assignment<f64> {
    let mut a = Assignment::default();
    for form in forms {
        for l in form.letters() {
            let mut c = || rng.random_range(-2.0..2.0);
            a.vectors.entry(l).or_insert(Vector3::new(c(), c(), c()));
        }
        for s in model.input_scalars(form) {
            a.scalars.entry(s).or_insert(rng.random_range(0.5..3.0));
        }
        for r in form.recips() {
            let masses = &model.recips.recips[r as usize].masses;
            let sum: f64 = masses.iter().map(|m| a.scalars[m]).sum();
            a.recips.insert(r, 1.0 / sum);
        }
    }
    a
}

fn assert_close(a: Vector3<f64>, b: Vector3<f64>, what: &str) {
    let scale = 1.0 + a.norm().max(b.norm());
    assert!((a - b).norm() <= 1e-12 * scale, "{what}: {a:?} != {b:?}");
}

fn check_values(model: &Model, equation: &str, mode: &str, rng: &mut StdRng) {
    let derived = model.derive(equation, mode).unwrap();
    let steps = values(model, equation, mode);
    let collected = steps
        .iter()
        .position(|(r, _)| matches!(r, Rule::Collect | Rule::Summed { .. }))
        .expect("a collect step");
    // Up to the collected terms, every step is the same value, numerically and exactly.
    for pair in steps[..=collected].windows(2) {
        let ((_, before), (rule, after)) = (&pair[0], &pair[1]);
        for _ in 0..POINTS {
            let point = random_point(model, rng, &[before, after]);
            let what = format!("{equation} [{mode}] at {rule:?}");
            assert_close(point.eval(before), point.eval(after), &what);
        }
        assert_eq!(before, after, "{equation} [{mode}] at {rule:?}");
    }
    assert_eq!(steps[collected].1, derived.full);
    // After it, the mode: zeroes substituted, then the truncation drops exactly what it names.
    let mode_model = model.mode(mode).unwrap();
    let mut previous = &derived.full;
    for (rule, form) in &steps[collected + 1..] {
        match rule {
            Rule::Zero { letters, .. } => {
                for _ in 0..POINTS {
                    let mut point = random_point(model, rng, &[previous]);
                    point.vectors.retain(|l, _| !mode_model.zeroes(*l));
                    assert_close(point.eval(previous), point.eval(form), "zeroes substituted");
                }
                assert!(letters.iter().all(|&l| mode_model.zeroes(l)));
            }
            Rule::Truncate {
                dropped,
                truncations,
                ..
            } => {
                let mut sum = form.clone();
                sum.add_scaled(dropped, &Q::from(1), &model.limits).unwrap();
                assert_eq!(&sum, previous, "kept + dropped is the form before");
                for t in dropped.terms.keys() {
                    assert!(truncations.iter().any(|tr| degree(t, tr) >= tr.degree));
                }
            }
            other => panic!("{equation} [{mode}]: {other:?} after the collected terms"),
        }
        previous = form;
    }
    assert_eq!(previous, derived.form());
}

#[test]
fn every_step_keeps_the_value() {
    let mut rng = StdRng::seed_from_u64(7);
    let model = Model::paper();
    for eq in EQUATIONS {
        for mode in MODES {
            check_values(&model, eq, mode, &mut rng);
        }
    }
    let chain = Model::parse(&chain_model(3)).unwrap();
    for mode in ["general", "limited"] {
        check_values(&chain, "eq21", mode, &mut rng);
    }
}

#[test]
fn the_last_step_is_the_form_show_prints() {
    let model = Model::paper();
    for format in [Format::Unicode, Format::Latex, Format::Ascii] {
        for eq in EQUATIONS {
            for mode in MODES {
                let shown = show(&model, eq, mode, format).unwrap();
                let explained = explain(&model, eq, mode, format).unwrap();
                let form = shown.lines().nth(1).unwrap();
                let last = explained.lines().last().unwrap().trim_start();
                assert_eq!(last, form, "{eq} [{mode}] {format:?}");
                assert_eq!(shown.lines().next(), explained.lines().next());
            }
        }
    }
}

#[test]
fn explain_reports_unknown_names() {
    let model = Model::paper();
    let err = explain(&model, "eq8", "general", Format::Unicode).unwrap_err();
    assert!(err.to_string().contains("unknown equation `eq8`"), "{err}");
    let err = explain(&model, "eq7", "slow", Format::Unicode).unwrap_err();
    assert!(err.to_string().contains("unknown mode `slow`"), "{err}");
}

#[test]
fn eq7_step_by_step() {
    let model = Model::paper();
    for mode in MODES {
        let text = explain(&model, "eq7", mode, Format::Unicode).unwrap();
        insta::assert_snapshot!(format!("explain_eq7_{mode}_unicode"), text);
    }
}

#[test]
fn every_step_of_a_sum_over_bodies_keeps_the_value() {
    let mut rng = StdRng::seed_from_u64(11);
    let model = Model::paper();
    for eq in SUMS {
        check_values(&model, eq, "fixed", &mut rng);
    }
    for mode in ["general", "limited"] {
        check_values(&model, "eq16", mode, &mut rng);
        check_values(&model, "eq32", mode, &mut rng);
    }
}

/// The sums over bodies of a tree, with their coefficients, where the tree is a linear
/// combination of them (`None` where a derivative or another operation stands around them).
fn sums(t: &Tree) -> Option<Vec<(Q, u32, VPoly)>> {
    match t {
        Tree::MassSum { body, summand } => match &**summand {
            Tree::Poly(p) => Some(vec![(Q::from(1), *body, p.clone())]),
            _ => None,
        },
        Tree::Sum(items) => {
            let mut out = Vec::new();
            for (q, x) in items {
                for (r, b, p) in sums(x)? {
                    out.push((*q * r, b, p));
                }
            }
            Some(out)
        }
        _ => None,
    }
}

/// Each body's expanded summand is exactly the sum of its parts by degree; where the quantity
/// is a linear combination of the sums, their reduced parts add up to `derive`'s form.
#[test]
fn the_degree_parts_add_up_to_the_summand_and_the_reductions_to_the_derived_form() {
    let model = Model::paper();
    for eq in SUMS {
        let explanation = steps_of(&model, eq, "fixed").unwrap();
        let expanded = explanation
            .steps
            .iter()
            .find(|s| s.rule == Rule::Expand)
            .expect("an expansion step");
        let Form::Tree(t) = &expanded.form else {
            panic!("{eq}: the expanded summands are a tree")
        };
        let mut every = Vec::new();
        collect_sums(t, &mut every);
        assert!(!every.is_empty(), "{eq}: sums over bodies");
        let mut total = VPoly::zero();
        for (body, summand) in &every {
            let b = &model.bodies[*body as usize];
            let split = bodies::split(b, summand, &model.symbols, &model.limits).unwrap();
            let mut parts = VPoly::zero();
            for p in &split.by_degree {
                parts.add_scaled(p, &Q::from(1), &model.limits).unwrap();
            }
            assert_eq!(&parts, summand, "{eq}: the degree parts of {}", b.name);
            assert!(split.reduced[1].is_empty(), "{eq}: degree 1 vanishes");
            let reduced = bodies::reduce(b, summand, &model.symbols, &model.limits).unwrap();
            let mut both = split.reduced[0].clone();
            both.add_scaled(&split.reduced[2], &Q::from(1), &model.limits)
                .unwrap();
            assert_eq!(both, reduced, "{eq}: the reduced parts of {}", b.name);
        }
        if let Some(linear) = sums(t) {
            for (q, body, summand) in linear {
                let b = &model.bodies[body as usize];
                let reduced = bodies::reduce(b, &summand, &model.symbols, &model.limits).unwrap();
                total.add_scaled(&reduced, &q, &model.limits).unwrap();
            }
            let total = recip::normalize(&total, &model.recips.recips, &model.limits).unwrap();
            assert_eq!(total, model.derive(eq, "fixed").unwrap().full, "{eq}");
        } else {
            assert_eq!(
                eq, "d0_inertia_O",
                "only the derivative is not a combination of sums"
            );
        }
    }
}

fn collect_sums(t: &Tree, out: &mut Vec<(u32, VPoly)>) {
    match t {
        Tree::MassSum { body, summand } => {
            if let Tree::Poly(p) = &**summand {
                out.push((*body, p.clone()));
            }
        }
        other => other
            .children()
            .into_iter()
            .for_each(|c| collect_sums(c, out)),
    }
}

#[test]
fn a_sum_over_bodies_ends_on_the_form_show_prints() {
    let model = Model::paper();
    for eq in SUMS {
        let shown = show(&model, eq, "fixed", Format::Unicode).unwrap();
        let explained = explain(&model, eq, "fixed", Format::Unicode).unwrap();
        let last = explained.lines().last().unwrap().trim_start();
        let form = shown.lines().find(|l| l.starts_with("= ")).unwrap();
        assert_eq!(last, form, "{eq}");
    }
}

#[test]
fn eq16_step_by_step() {
    let model = Model::paper();
    let text = explain(&model, "eq16", "fixed", Format::Unicode).unwrap();
    insta::assert_snapshot!("explain_eq16_fixed_unicode", text);
}

/// A model of `n` lets after a frame turning with `w` (p and q move in it): `c0 = p`, then `let c{i} = {next(i)}`,
/// and `derive e = {quantity}` of the last.
fn chain_of_lets(n: usize, next: impl Fn(usize) -> String, quantity: &str) -> Model {
    let lets: String = (1..n)
        .map(|i| format!("let c{i} = {};\n", next(i)))
        .collect();
    let last = format!("c{}", n - 1);
    let text = format!(
        "frame A;\nframe B in A turns w;\nvector p moves in B;\nvector q moves in B;\nlet c0 = p;\n{lets}derive e = {};",
        quantity.replace("LAST", &last)
    );
    Model::parse(&text).unwrap_or_else(|e| panic!("{e}"))
}

/// Whether `err` is the explanation's limit, with the message that says how to raise it.
fn is_explanation_limit(err: &impl std::fmt::Display) -> bool {
    let err = err.to_string();
    err.starts_with("explanation limit exceeded: its steps would write out more than ")
        && err.ends_with(
            "nodes of expression, counted against the work limit (a program raises it with \
             `Model::with_work_limit`, the command line with `--work-limit`)",
        )
}

/// The steps of an explanation write the whole expression out each time, which the engine never
/// does: 40 `let`s, each using the one before twice, derive at once (40 canonical terms, shared
/// in the arena) but written out are a tree of about 2⁴⁰ nodes. `explain` stops at its limit,
/// counted before the tree is built, where it took all of the machine's memory; the report, which
/// shows the quantity with each `let` by its name, is written, where it took all of its time.
#[test]
fn an_explanation_that_would_blow_up_stops_at_its_limit() {
    let doubling = chain_of_lets(40, |i| format!("c{0} + w ^ c{0}", i - 1), "LAST");
    assert_eq!(doubling.derive("e", "general").unwrap().full.len(), 40);
    let err = steps_of(&doubling, "e", "general").unwrap_err();
    assert!(is_explanation_limit(&err), "{err}");
    let page = dtilde::cli::report_page(&doubling).unwrap();
    assert!(page.contains("<section id=\"e\">"), "the report shows e");

    // Each `let` used once, but as a product of a sum of three: one canonical term (w × … × p,
    // the q's cancel) and 3⁴⁰ products multiplied out, counted before they are built.
    let tripling = chain_of_lets(40, |i| format!("(w + q - q) ^ c{}", i - 1), "LAST");
    assert_eq!(tripling.derive("e", "general").unwrap().full.len(), 1);
    let err = steps_of(&tripling, "e", "general").unwrap_err();
    assert!(is_explanation_limit(&err), "{err}");

    // 300 `let`s in a chain: the step that writes them out holds each definition with the
    // `let`s in it by name (it held each inside the next, 45,000 nodes for these 300).
    let chain = chain_of_lets(300, |i| format!("w ^ c{}", i - 1), "LAST");
    let steps = steps_of(&chain, "e", "general").unwrap();
    let Rule::Composites(definitions) = &steps.steps[1].rule else {
        panic!(
            "the second step writes the lets out: {:?}",
            steps.steps[1].rule
        )
    };
    assert_eq!(definitions.len(), 299);
    // c0 = p, the others w × c: a cross product, a letter, and the composite with its
    // placeholder.
    for (name, d) in definitions {
        let size = if name == "c0" { 1 } else { 4 };
        assert_eq!(d.size(), size, "{name}");
    }

    // A chain of 60 nested products: 60 product rules, each step about 60² nodes long. Below
    // the nodes its steps write, the derivation alone still finishes.
    let nested = chain_of_lets(60, |i| format!("w ^ c{}", i - 1), "d[A](LAST)");
    let lowered = nested.clone().with_work_limit(100_000);
    assert!(lowered.derive("e", "general").is_ok());
    let err = steps_of(&lowered, "e", "general").unwrap_err();
    assert!(is_explanation_limit(&err), "{err}");
    assert!(err.to_string().contains(" 100000 nodes "), "{err}");
    let steps = steps_of(&nested, "e", "general").unwrap();
    assert!(steps.steps.len() > 60, "{} steps", steps.steps.len());
}

/// A scalar `let` inside a sum over a body is a scalar: the steps took it for a vector, and the
/// explanation panicked on a sum of a scalar and a dot product.
#[test]
fn a_scalar_let_is_explained_as_a_scalar() {
    let model = Model::parse(
        "frame A;\nframe B in A turns w;\nvector p moves in B;\nvector c fixed in B;\n\
         scalar m;\ntensor I fixed in B;\nbody K in B { mass m; at c; inertia I; }\n\
         let s = dot(p, w);\nderive e = sum j in (K) { m_j * ((s + dot(w, w)) * j) };",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let text = explain(&model, "e", "general", Format::Unicode).unwrap();
    assert!(text.contains("= m (w · w) c + m (w · p) c"), "{text}");
}
