//! Self-checks of the point-cloud dynamics truth in `support/clouds.rs`.
//!
//! Each check can fail: the literal sums against the momentum route, both against plain-`f64`
//! finite differences of the same trajectories, and all of it against closed forms written by
//! hand for bodies simple enough to solve on paper. One check reduces the published inputs to the
//! outputs by the Newton-Euler laws; it computes nothing the truth publishes, it only confirms
//! that the inputs are complete and mean what SPEC section 8 says.

#[path = "support/truth.rs"]
mod truth;

#[path = "support/clouds.rs"]
mod clouds;

use clouds::{rel_err_tensor, CloudSpec, DynScenario, LinkSpec, Options};
use nalgebra::{Matrix3, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use std::ops::{Add, Mul, Sub};
use truth::rel_err;

/// Agreement of two exact routes (rounding only).
const EXACT: f64 = 1e-12;
/// Agreement with central finite differences.
const FD: f64 = 1e-6;

/// The option sets the checks cycle through.
fn option_sets(points: std::ops::RangeInclusive<usize>) -> Vec<Options> {
    let mut out = Vec::new();
    for fixed_manipulator in [false, true] {
        for moving_platform in [true, false] {
            for manipulator_fraction in [None, Some(0.1)] {
                out.push(Options {
                    fixed_manipulator,
                    moving_platform,
                    points: points.clone(),
                    manipulator_fraction,
                });
            }
        }
    }
    out
}

/// `count` random scenarios, `N` cycling through `1..=6` and the options through every set.
fn scenarios(seed: u64, count: usize, points: std::ops::RangeInclusive<usize>) -> Vec<DynScenario> {
    let mut rng = StdRng::seed_from_u64(seed);
    let sets = option_sets(points);
    (0..count)
        .map(|i| DynScenario::random(1 + i % 6, &sets[(i / 6) % sets.len()], &mut rng))
        .collect()
}

/// `d^n f / dt^n` at 0 by central differences, Richardson-extrapolated (error `O(h^4)`).
fn fd<V>(f: impl Fn(f64) -> V, n: usize) -> V
where
    V: Copy + Add<Output = V> + Sub<Output = V> + Mul<f64, Output = V>,
{
    let h = [0.0, 1e-3, 2e-3][n];
    let central = |h: f64| match n {
        1 => (f(h) - f(-h)) * (0.5 / h),
        2 => (f(h) - f(0.0) * 2.0 + f(-h)) * (1.0 / (h * h)),
        _ => unreachable!("finite differences only up to order 2"),
    };
    (central(h / 2.0) * 4.0 - central(h)) * (1.0 / 3.0)
}

/// `w` with `[w]x` the antisymmetric part of `m`.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5
}

fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    w.cross_matrix()
}

/// The inertia tensor `Σ m (|p|² E − p pᵀ)` of points about `about`, plain `f64`, written out
/// element by element (not the module's trace form).
fn inertia_about(points: &[(f64, Vector3<f64>)], about: &Vector3<f64>) -> Matrix3<f64> {
    let mut out = Matrix3::zeros();
    for (m, x) in points {
        let p = x - about;
        for i in 0..3 {
            for j in 0..3 {
                let delta = if i == j { p.norm_squared() } else { 0.0 };
                out[(i, j)] += m * (delta - p[i] * p[j]);
            }
        }
    }
    out
}

fn centre_of(points: &[(f64, Vector3<f64>)]) -> Vector3<f64> {
    let mass: f64 = points.iter().map(|(m, _)| m).sum();
    points.iter().map(|(m, x)| x * *m).sum::<Vector3<f64>>() / mass
}

fn all_points(s: &DynScenario, t: f64) -> Vec<(f64, Vector3<f64>)> {
    s.points_at(t).into_iter().flatten().collect()
}

fn link_points(s: &DynScenario, t: f64) -> Vec<(f64, Vector3<f64>)> {
    s.points_at(t).into_iter().skip(1).flatten().collect()
}

#[test]
fn literal_sums_equal_momentum_derivatives() {
    let mut worst: f64 = 0.0;
    for s in scenarios(1, 200, 10..=1000) {
        worst = worst.max(rel_err(&s.momentum.d_p, &s.eq16));
        worst = worst.max(rel_err(&s.momentum.d_h_o, &s.eq24));
        worst = worst.max(rel_err(&s.momentum.eq32_by_momentum, &s.eq32));
    }
    assert!(worst <= EXACT, "worst relative error {worst:e}");
}

#[test]
fn the_moment_about_o1_needs_the_term_of_its_motion() {
    // O1 moves and is no centre of mass: dH_O1/dt alone is not the moment, so the check above
    // would catch a momentum route that forgot v_O1 × P_M.
    for s in scenarios(2, 24, 10..=40) {
        let err = rel_err(&s.momentum.d_h_o1, &s.eq32);
        assert!(err > 1e-3, "dH_O1/dt alone matched eq32 ({err:e})");
    }
}

#[test]
fn inputs_and_derived_centres_agree_with_the_points() {
    for s in scenarios(3, 48, 10..=200) {
        let pts = s.points_at(0.0);
        let c = s.origin_at(0, 0.0);
        let m: f64 = pts.iter().flatten().map(|(m, _)| m).sum();
        assert!((s.derived("m").scalar() - m).abs() <= EXACT * m);
        let m_c: f64 = pts[0].iter().map(|(m, _)| m).sum();
        assert!((s.input("m_C").scalar() - m_c).abs() <= EXACT * m_c);
        let mut m_m = 0.0;
        // O from the bodies' own masses and centres, then Σ m p_Oi = 0 about it.
        let mut first = c * m_c;
        for (k, body) in pts.iter().enumerate().skip(1) {
            let m_k: f64 = body.iter().map(|(m, _)| m).sum();
            m_m += m_k;
            assert!((s.input(&format!("m_{k}")).scalar() - m_k).abs() <= EXACT * m_k);
            let g = s.origin_at(k, 0.0) + s.input(&format!("p_O{k}G{k}")).vector();
            assert!(rel_err(&centre_of(body), &g) <= EXACT);
            first += g * m_k;
        }
        assert!((s.derived("m_M").scalar() - m_m).abs() <= EXACT * m_m);
        let o = c + s.derived("p_CO").vector();
        assert!(rel_err(&(first / m), &o) <= EXACT);
        let moment: Vector3<f64> = pts.iter().flatten().map(|(m, x)| (x - o) * *m).sum();
        let scale: f64 = pts.iter().flatten().map(|(m, x)| m * (x - o).norm()).sum();
        assert!(moment.norm() <= EXACT * scale, "Σ m p_Oi = {moment}");
        // The other derived vectors are differences of the same points.
        let o1 = s.origin_at(1, 0.0);
        let mm = centre_of(&link_points(&s, 0.0));
        assert!(rel_err(&s.derived("p_OC").vector(), &(c - o)) <= EXACT);
        assert!(rel_err(&s.derived("p_OO1").vector(), &(o1 - o)) <= EXACT);
        assert!(rel_err(&s.derived("p_O1M").vector(), &(mm - o1)) <= EXACT);
        assert!(rel_err(&s.derived("p_CM").vector(), &(mm - c)) <= EXACT);
        assert!(rel_err(&s.derived("p_OM").vector(), &(mm - o)) <= EXACT);
        assert!(rel_err(&s.input("p_CO1").vector(), &(o1 - c)) <= EXACT);
        for k in 1..s.n_links {
            let offset = s.origin_at(k + 1, 0.0) - s.origin_at(k, 0.0);
            assert!(rel_err(&s.input(&format!("p_O{k}O{}", k + 1)).vector(), &offset) <= EXACT);
        }
        // The tensors about the bodies' centres, by the element-wise formula.
        assert!(rel_err_tensor(&s.input("I_C").tensor(), &inertia_about(&pts[0], &c)) <= EXACT);
        for (k, body) in pts.iter().enumerate().skip(1) {
            let g = centre_of(body);
            let i_k = s.input(&format!("I_{k}")).tensor();
            assert!(rel_err_tensor(&i_k, &inertia_about(body, &g)) <= EXACT);
        }
        assert!(rel_err_tensor(&s.inertia_o, &inertia_about(&all_points(&s, 0.0), &o)) <= EXACT);
    }
}

#[test]
fn input_names_are_exactly_the_spec_ones() {
    let mut rng = StdRng::seed_from_u64(4);
    for n in 1..=6 {
        let s = DynScenario::random(
            n,
            &Options {
                points: 10..=20,
                ..Options::default()
            },
            &mut rng,
        );
        let mut expected: Vec<String> = [
            "m_C", "I_C", "d0_I_C", "h_C", "d0_h_C", "p_CO1", "Omega", "d0_Omega", "dA_vC",
        ]
        .map(String::from)
        .to_vec();
        for k in 1..=n {
            for name in ["m_{k}", "I_{k}", "p_O{k}G{k}", "w{k}", "d{k}_w{k}"] {
                expected.push(name.replace("{k}", &k.to_string()));
            }
        }
        for k in 1..n {
            expected.push(format!("p_O{k}O{}", k + 1));
        }
        expected.sort();
        let names: Vec<String> = s.inputs.keys().cloned().collect();
        assert_eq!(names, expected, "{n} links");
        let derived: Vec<&str> = s.derived.keys().map(String::as_str).collect();
        assert_eq!(
            derived,
            ["m", "m_M", "p_CM", "p_CO", "p_O1M", "p_OC", "p_OM", "p_OO1"]
        );
    }
}

/// Symmetric to rounding relative to `scale`, the size of the tensor `t` is (or is a rate of).
fn assert_symmetric(t: &Matrix3<f64>, scale: f64, what: &str) {
    let asym = (t - t.transpose()).norm();
    assert!(
        asym <= 1e-14 * scale.max(1.0),
        "{what} is not symmetric: {asym:e} of {scale:e}"
    );
}

#[test]
fn tensors_are_symmetric_and_positive_definite() {
    for s in scenarios(5, 48, 10..=200) {
        let mut tensors = vec![("I_C".to_owned(), s.input("I_C").tensor())];
        for k in 1..=s.n_links {
            tensors.push((format!("I_{k}"), s.input(&format!("I_{k}")).tensor()));
        }
        tensors.push(("inertia_O".to_owned(), s.inertia_o));
        for (name, t) in &tensors {
            assert_symmetric(t, t.norm(), name);
            // Principal moments positive and obeying the triangle inequality.
            let mut l: Vec<f64> = t.symmetric_eigen().eigenvalues.iter().copied().collect();
            l.sort_by(f64::total_cmp);
            assert!(l[0] > 0.0, "{name} is not positive definite: {l:?}");
            assert!(l[0] + l[1] >= l[2] * (1.0 - 1e-12), "{name}: {l:?}");
        }
        // The rates are symmetric to the rounding of the tensors they are rates of.
        let i_c = s.input("I_C").tensor().norm();
        assert_symmetric(&s.input("d0_I_C").tensor(), i_c, "d0_I_C");
        assert_symmetric(&s.d0_inertia_o, s.inertia_o.norm(), "d0_inertia_O");
    }
}

#[test]
fn the_moving_platform_keeps_its_centre_at_c() {
    let options = Options {
        points: 10..=100,
        ..Options::default()
    };
    let mut rng = StdRng::seed_from_u64(6);
    for n in 1..=4 {
        let s = DynScenario::random(n, &options, &mut rng);
        // Exactly: the mass-weighted mean of every coefficient of the frame-0 trajectories.
        for i in 0..3 {
            for k in 0..4 {
                let sum: f64 = s.spec.platform.iter().map(|(m, c)| m * c[i][k]).sum();
                let scale: f64 = s.spec.platform.iter().map(|(m, c)| m * c[i][k].abs()).sum();
                assert!(
                    sum.abs() <= 1e-14 * scale,
                    "coefficient {k} of component {i}"
                );
                assert!(scale > 0.0, "the platform's points move");
            }
        }
        for t in [-0.4, 0.0, 0.3, 0.7] {
            // In plain f64: the platform's centre is C, and Σ m d̃0 p_Ci = 0.
            let platform = |t: f64| s.points_at(t).swap_remove(0);
            assert!(rel_err(&centre_of(&platform(t)), &s.origin_at(0, t)) <= EXACT);
            let seen_from_0 = |h: f64| {
                let r = s.rotation_at(0, t + h).transpose();
                let c = s.origin_at(0, t + h);
                platform(t + h)
                    .iter()
                    .map(|(m, x)| r * (x - c) * *m)
                    .sum::<Vector3<f64>>()
            };
            let rate = s.rotation_at(0, t) * fd(seen_from_0, 1);
            let scale: f64 = s.input("m_C").scalar();
            assert!(rate.norm() <= FD * scale, "Σ m d̃0 p_Ci = {rate} at t = {t}");
        }
        // And the platform does move in frame 0.
        assert!(s.input("h_C").vector().norm() > 1e-3);
        assert!(s.input("d0_I_C").tensor().norm() > 1e-3);
    }
}

#[test]
fn a_rigid_platform_has_no_relative_motion() {
    let options = Options {
        moving_platform: false,
        points: 10..=100,
        ..Options::default()
    };
    let mut rng = StdRng::seed_from_u64(7);
    let s = DynScenario::random(3, &options, &mut rng);
    assert_eq!(s.input("d0_I_C").tensor(), Matrix3::zeros());
    assert_eq!(s.input("h_C").vector(), Vector3::zeros());
    assert_eq!(s.input("d0_h_C").vector(), Vector3::zeros());
}

#[test]
fn a_fixed_manipulator_has_frozen_links() {
    let mut rng = StdRng::seed_from_u64(8);
    for moving_platform in [true, false] {
        let options = Options {
            fixed_manipulator: true,
            moving_platform,
            points: 10..=100,
            manipulator_fraction: None,
        };
        for n in 1..=4 {
            let s = DynScenario::random(n, &options, &mut rng);
            for k in 1..=n {
                assert_eq!(s.input(&format!("w{k}")).vector(), Vector3::zeros());
                assert_eq!(s.input(&format!("d{k}_w{k}")).vector(), Vector3::zeros());
                // The orientation relative to the parent is the same at every t.
                let rel = |t: f64| s.rotation_at(k - 1, t).transpose() * s.rotation_at(k, t);
                for t in [-0.5, 0.4, 1.0] {
                    assert!((rel(t) - rel(0.0)).norm() <= 1e-13);
                }
            }
            assert!(s.input("Omega").vector().norm() > 0.0, "the platform turns");
            // With the links fixed in frame 0 and C fixed there, O is fixed in frame 0 and the
            // system's tensor changes in frame 0 only as the platform's own points move.
            assert!(
                rel_err_tensor(&s.d0_inertia_o, &s.input("d0_I_C").tensor()) <= EXACT,
                "d0_inertia_O {} vs d0_I_C {}",
                s.d0_inertia_o,
                s.input("d0_I_C").tensor()
            );
            if !moving_platform {
                assert!(s.d0_inertia_o.norm() <= 1e-12 * s.inertia_o.norm());
            }
        }
    }
    // A free manipulator does change the tensor in frame 0 beyond d0_I_C.
    let s = DynScenario::random(2, &Options::default(), &mut rng);
    assert!(rel_err_tensor(&s.d0_inertia_o, &s.input("d0_I_C").tensor()) > 1e-3);
}

#[test]
fn options_shape_the_scenario() {
    let mut rng = StdRng::seed_from_u64(9);
    let options = Options {
        points: 10..=30,
        manipulator_fraction: Some(0.1),
        ..Options::default()
    };
    for n in 1..=6 {
        let spec = CloudSpec::random(n, &options, &mut rng);
        assert_eq!(spec.links.len(), n);
        assert_eq!(spec.angles.len(), n + 1);
        assert_eq!(spec.offsets.len(), n);
        for count in
            std::iter::once(spec.platform.len()).chain(spec.links.iter().map(|l| l.points.len()))
        {
            assert!((10..=30).contains(&count), "{count} points");
        }
        let s = DynScenario::from_spec(&spec);
        let m_c = s.input("m_C").scalar();
        assert!((1.0..=10.0).contains(&m_c));
        let m_m: f64 = (1..=n).map(|k| s.input(&format!("m_{k}")).scalar()).sum();
        assert!(
            (m_m - 0.1 * m_c).abs() <= 1e-12 * m_c,
            "m_M = {m_m}, m_C = {m_c}"
        );
    }
    // The same seed draws the same scenario; another seed another.
    let draw =
        |seed: u64| DynScenario::random(3, &Options::default(), &mut StdRng::seed_from_u64(seed));
    let (a, b, c) = (draw(10), draw(10), draw(11));
    assert_eq!(a.spec, b.spec);
    assert_eq!(a.eq24, b.eq24);
    assert_ne!(a.spec, c.spec);
}

#[test]
fn outputs_and_inputs_match_finite_differences() {
    for s in scenarios(12, 24, 10..=40) {
        let n = s.n_links;
        let r0 = s.rotation_at(0, 0.0);
        let centre_at = |t: f64| centre_of(&all_points(&s, t));
        // Each point's acceleration by `fd`, the five instants it needs evaluated once.
        let accelerations = |pts: &dyn Fn(f64) -> Vec<(f64, Vector3<f64>)>| -> Vec<Vector3<f64>> {
            let at = [-2e-3, -1e-3, 0.0, 1e-3, 2e-3].map(pts);
            (0..at[0].len())
                .map(|i| fd(|h| at[((h / 1e-3).round() + 2.0) as usize][i].1, 2))
                .collect()
        };

        // eq16 and eq24 from each point's acceleration.
        let all = |t: f64| all_points(&s, t);
        let a_all = accelerations(&all);
        let (pts0, o) = (all(0.0), centre_at(0.0));
        let eq16: Vector3<f64> = pts0.iter().zip(&a_all).map(|((m, _), a)| a * *m).sum();
        assert!(rel_err(&eq16, &s.eq16) <= FD, "eq16");
        let eq24: Vector3<f64> = pts0
            .iter()
            .zip(&a_all)
            .map(|((m, x), a)| (x - o).cross(a) * *m)
            .sum();
        assert!(rel_err(&eq24, &s.eq24) <= FD, "eq24");

        // eq24 again, as the rate of H_O(t), velocities themselves by differences.
        let h_o = |t: f64| {
            let o = centre_at(t);
            let pts = all(t);
            let (before, after) = (all(t - 1e-4), all(t + 1e-4));
            pts.iter()
                .zip(before.iter().zip(&after))
                .map(|((m, x), ((_, xb), (_, xa)))| (x - o).cross(&((xa - xb) / 2e-4)) * *m)
                .sum::<Vector3<f64>>()
        };
        assert!(rel_err(&fd(h_o, 1), &s.eq24) <= FD, "eq24 by dH_O/dt");

        // eq32 over the link points.
        let links = |t: f64| link_points(&s, t);
        let a_links = accelerations(&links);
        let o1 = s.origin_at(1, 0.0);
        let eq32: Vector3<f64> = links(0.0)
            .iter()
            .zip(&a_links)
            .map(|((m, x), a)| (x - o1).cross(a) * *m)
            .sum();
        assert!(rel_err(&eq32, &s.eq32) <= FD, "eq32");

        // The system's tensor and its rate seen from frame 0.
        let inertia_at = |t: f64| inertia_about(&all(t), &centre_at(t));
        assert!(
            rel_err_tensor(&inertia_at(0.0), &s.inertia_o) <= EXACT,
            "inertia_O"
        );
        let seen = |t: f64| {
            let r = s.rotation_at(0, t);
            r.transpose() * inertia_at(t) * r
        };
        let d0 = r0 * fd(seen, 1) * r0.transpose();
        assert!(rel_err_tensor(&d0, &s.d0_inertia_o) <= FD, "d0_inertia_O");

        // The platform's tensor, relative angular momentum and their rates, from frame-0
        // coordinates obtained by rotating the world points back.
        let frame0 = |t: f64| -> Vec<(f64, Vector3<f64>)> {
            let (r, c) = (s.rotation_at(0, t).transpose(), s.origin_at(0, t));
            s.points_at(t)
                .swap_remove(0)
                .into_iter()
                .map(|(m, x)| (m, r * (x - c)))
                .collect()
        };
        let i_c_seen = |t: f64| inertia_about(&frame0(t), &Vector3::zeros());
        let d0_i_c = r0 * fd(i_c_seen, 1) * r0.transpose();
        assert!(
            rel_err_tensor(&d0_i_c, &s.input("d0_I_C").tensor()) <= FD,
            "d0_I_C"
        );
        let h_c_seen = |t: f64| {
            let (q, b, a) = (frame0(t), frame0(t - 1e-4), frame0(t + 1e-4));
            q.iter()
                .zip(b.iter().zip(&a))
                .map(|((m, q), ((_, qb), (_, qa)))| q.cross(&((qa - qb) / 2e-4)) * *m)
                .sum::<Vector3<f64>>()
        };
        assert!(
            rel_err(&(r0 * h_c_seen(0.0)), &s.input("h_C").vector()) <= FD,
            "h_C"
        );
        assert!(
            rel_err(&(r0 * fd(h_c_seen, 1)), &s.input("d0_h_C").vector()) <= FD,
            "d0_h_C"
        );

        // The state: angular velocities from the rotations, their rates seen from their frames.
        let omega_at = |k: usize, t: f64| -> Vector3<f64> {
            let r_k = |h: f64| s.rotation_at(k, t + h);
            if k == 0 {
                return vee(&(fd(r_k, 1) * r_k(0.0).transpose()));
            }
            let parent = s.rotation_at(k - 1, t);
            let rel = |h: f64| s.rotation_at(k - 1, t + h).transpose() * r_k(h);
            parent * vee(&(fd(rel, 1) * rel(0.0).transpose()))
        };
        for k in 0..=n {
            let (name, rate) = if k == 0 {
                ("Omega".to_owned(), "d0_Omega".to_owned())
            } else {
                (format!("w{k}"), format!("d{k}_w{k}"))
            };
            assert!(
                rel_err(&omega_at(k, 0.0), &s.input(&name).vector()) <= FD,
                "{name}"
            );
            let seen = |t: f64| s.rotation_at(k, t).transpose() * omega_at(k, t);
            let local = s.rotation_at(k, 0.0) * fd(seen, 1);
            assert!(rel_err(&local, &s.input(&rate).vector()) <= FD, "{rate}");
        }
        let a_c = fd(|t| s.origin_at(0, t), 2);
        assert!(rel_err(&a_c, &s.input("dA_vC").vector()) <= FD, "dA_vC");
    }
}

/// `α × u + ω × (ω × u)`: the second world derivative of a vector `u` fixed in a frame turning
/// with `ω`, `α = dω/dt`.
fn fixed_vector_acceleration(
    alpha: &Vector3<f64>,
    omega: &Vector3<f64>,
    u: &Vector3<f64>,
) -> Vector3<f64> {
    alpha.cross(u) + omega.cross(&omega.cross(u))
}

/// `m (|p|² E − p pᵀ)` and its rate for `dp = ṗ`.
fn point_tensor(m: f64, p: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * p.norm_squared() - p * p.transpose()) * m
}

fn point_tensor_rate(m: f64, p: &Vector3<f64>, dp: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * (2.0 * p.dot(dp)) - dp * p.transpose() - p * dp.transpose()) * m
}

/// Not a source of any published value: reduces the published inputs to the outputs by the
/// Newton-Euler laws (rigid links, the transport theorem, the parallel-axis theorem, and SPEC
/// section 8's platform terms), confirming the inputs are complete and consistent with the
/// literal sums.
#[test]
fn inputs_reduce_to_the_outputs_by_newton_euler() {
    let mut worst: f64 = 0.0;
    for s in scenarios(13, 96, 10..=100) {
        let n = s.n_links;
        let v = |name: &str| s.input(name).vector();
        let t = |name: &str| s.input(name).tensor();
        let m_c = s.input("m_C").scalar();
        let (omega0, alpha0) = (v("Omega"), v("d0_Omega"));
        // Per link: absolute ω, α, relative-to-frame-0 ω, position of Ok and Gk (from C), the
        // rate of Ok and Gk seen from frame 0, and their world accelerations.
        let (mut omega, mut alpha, mut omega_rel) = (omega0, alpha0, Vector3::zeros());
        let (mut o_k, mut d0_o_k) = (v("p_CO1"), Vector3::zeros());
        let mut a_o_k = v("dA_vC") + fixed_vector_acceleration(&alpha0, &omega0, &v("p_CO1"));
        let (mut m, mut first, mut d0_first) = (m_c, Vector3::zeros(), Vector3::zeros());
        let mut links = Vec::new();
        for k in 1..=n {
            let w = v(&format!("w{k}"));
            omega += w;
            omega_rel += w;
            alpha += v(&format!("d{k}_w{k}")) + omega.cross(&w);
            let (m_k, i_k, g) = (
                s.input(&format!("m_{k}")).scalar(),
                t(&format!("I_{k}")),
                v(&format!("p_O{k}G{k}")),
            );
            let pos = o_k + g;
            let d0_pos = d0_o_k + omega_rel.cross(&g);
            let acc = a_o_k + fixed_vector_acceleration(&alpha, &omega, &g);
            m += m_k;
            first += pos * m_k;
            d0_first += d0_pos * m_k;
            links.push((m_k, i_k, pos, d0_pos, acc, omega, alpha, omega_rel));
            if k < n {
                let u = v(&format!("p_O{k}O{}", k + 1));
                o_k += u;
                d0_o_k += omega_rel.cross(&u);
                a_o_k += fixed_vector_acceleration(&alpha, &omega, &u);
            }
        }
        let (p_co, d0_p_co) = (first / m, d0_first / m);
        let a_c = v("dA_vC");
        let i_c = t("I_C");
        let mut eq16 = a_c * m_c;
        let mut eq24 = (-p_co).cross(&a_c) * m_c
            + t("d0_I_C") * omega0
            + i_c * alpha0
            + omega0.cross(&(i_c * omega0))
            + v("d0_h_C")
            + omega0.cross(&v("h_C"));
        let mut eq32 = Vector3::zeros();
        let mut inertia = i_c + point_tensor(m_c, &p_co);
        let mut d0_inertia = t("d0_I_C") + point_tensor_rate(m_c, &p_co, &d0_p_co);
        let p_co1 = v("p_CO1");
        for (m_k, i_k, pos, d0_pos, acc, omega, alpha, omega_rel) in links {
            let own = i_k * alpha + omega.cross(&(i_k * omega));
            eq16 += acc * m_k;
            eq24 += (pos - p_co).cross(&acc) * m_k + own;
            eq32 += (pos - p_co1).cross(&acc) * m_k + own;
            inertia += i_k + point_tensor(m_k, &(pos - p_co));
            let turn = skew(&omega_rel);
            d0_inertia += turn * i_k - i_k * turn
                + point_tensor_rate(m_k, &(pos - p_co), &(d0_pos - d0_p_co));
        }
        worst = worst.max(rel_err(&eq16, &s.eq16));
        worst = worst.max(rel_err(&eq24, &s.eq24));
        worst = worst.max(rel_err(&eq32, &s.eq32));
        worst = worst.max(rel_err_tensor(&inertia, &s.inertia_o));
        worst = worst.max(rel_err_tensor(&d0_inertia, &s.d0_inertia_o));
    }
    assert!(worst <= EXACT, "worst relative error {worst:e}");
}

// Closed forms: bodies simple enough to solve by hand, each built point by point.

/// A cubic that is `c0 + c1 t + c2 t²`.
fn quadratic(c0: f64, c1: f64, c2: f64) -> [f64; 4] {
    [c0, c1, c2, 0.0]
}

const STILL: [[f64; 4]; 3] = [[0.0; 4]; 3];

fn constant3(v: [f64; 3]) -> [[f64; 4]; 3] {
    v.map(|x| [x, 0.0, 0.0, 0.0])
}

/// One link of a single point mass at its joint.
fn point_link(m: f64, at: Vector3<f64>) -> LinkSpec {
    LinkSpec {
        centre: at,
        points: vec![(m, Vector3::zeros())],
    }
}

#[test]
fn a_tilted_dumbbell_needs_a_moment_and_no_force() {
    // Two masses μ at ±L (sin θ, 0, cos θ) spinning about z at the constant rate ω: at t = 0 the
    // moment about the centre is 2 μ ω² L² sin θ cos θ (0, −1, 0), the force zero. A point mass
    // on the spin axis (the manipulator, at O1) neither accelerates nor adds a moment.
    let (mu, l, theta, omega, h) = (1.5, 0.8, 0.6_f64, 1.3, 0.7);
    let r = [l * theta.sin(), 0.0, l * theta.cos()];
    let spec = CloudSpec {
        angles: vec![[[0.0, omega, 0.0, 0.0], [0.0; 4], [0.0; 4]], STILL],
        r_c: constant3([1.0, -2.0, 0.5]),
        offsets: vec![Vector3::new(0.0, 0.0, h)],
        platform: vec![(mu, constant3(r)), (mu, constant3(r.map(|x| -x)))],
        links: vec![point_link(2.0, Vector3::zeros())],
    };
    let s = DynScenario::from_spec(&spec);
    let expected = Vector3::new(
        0.0,
        -2.0 * mu * omega * omega * l * l * theta.sin() * theta.cos(),
        0.0,
    );
    assert!(rel_err(&s.eq24, &expected) <= EXACT, "{}", s.eq24);
    assert!(s.eq16.norm() <= EXACT);
    assert!(s.eq32.norm() <= EXACT);
    assert!(rel_err(&s.momentum.d_h_o, &expected) <= EXACT);
    // I_C of the dumbbell: 2 μ L² (cos² θ, 1, sin² θ) on the diagonal, −2 μ L² sin θ cos θ in xz.
    let k = 2.0 * mu * l * l;
    let (sn, cs) = (theta.sin(), theta.cos());
    let i_c = Matrix3::new(
        k * cs * cs,
        0.0,
        -k * sn * cs,
        0.0,
        k,
        0.0,
        -k * sn * cs,
        0.0,
        k * sn * sn,
    );
    assert!(rel_err_tensor(&s.input("I_C").tensor(), &i_c) <= EXACT);
    assert!(rel_err(&s.input("Omega").vector(), &Vector3::new(0.0, 0.0, omega)) <= EXACT);
}

#[test]
fn a_box_spinning_about_a_principal_axis_needs_no_moment() {
    // Eight equal masses at the corners of a box, spinning about z at a constant rate while C
    // moves at a constant velocity; a point mass on the axis as the manipulator. M = 0, F = 0.
    let (a, b, c) = (0.9, 0.4, 0.6);
    let mut platform = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                platform.push((0.75, constant3([sx * a, sy * b, sz * c])));
            }
        }
    }
    let spec = CloudSpec {
        angles: vec![[[0.3, 2.1, 0.0, 0.0], [0.0; 4], [0.0; 4]], STILL],
        r_c: [
            [1.0, 0.5, 0.0, 0.0],
            [0.0, -0.3, 0.0, 0.0],
            [2.0, 0.2, 0.0, 0.0],
        ],
        offsets: vec![Vector3::new(0.0, 0.0, -1.1)],
        platform,
        links: vec![point_link(1.2, Vector3::zeros())],
    };
    let s = DynScenario::from_spec(&spec);
    assert!(s.eq24.norm() <= EXACT, "{}", s.eq24);
    assert!(s.eq16.norm() <= EXACT, "{}", s.eq16);
    assert!(s.momentum.d_h_o.norm() <= EXACT);
    // Spinning about z changes nothing seen from the platform.
    assert!(s.d0_inertia_o.norm() <= EXACT);
}

#[test]
fn a_point_on_a_turning_rod_feels_centripetal_and_tangential_force() {
    // The platform is still: two masses μ at ±z. Link 1 turns about z relative to it with angle
    // ω t + α t² / 2 and carries one mass m1 at distance r from O1 = C. At t = 0 the point's
    // acceleration is (−ω² r, α r, 0): the force m1 (−ω² r, α r, 0), the moment about O1
    // m1 r² α z, and about the system's centre (m_C m1 / m) r² α z (the reduced mass).
    let (mu, m1, r, omega, alpha) = (2.0, 0.5, 1.3, 1.7, -0.8);
    let spec = CloudSpec {
        angles: vec![
            STILL,
            [quadratic(0.0, omega, alpha / 2.0), [0.0; 4], [0.0; 4]],
        ],
        r_c: constant3([0.2, 0.1, -0.4]),
        offsets: vec![Vector3::zeros()],
        platform: vec![
            (mu, constant3([0.0, 0.0, 1.0])),
            (mu, constant3([0.0, 0.0, -1.0])),
        ],
        links: vec![point_link(m1, Vector3::new(r, 0.0, 0.0))],
    };
    let s = DynScenario::from_spec(&spec);
    let (m_c, m) = (2.0 * mu, 2.0 * mu + m1);
    let reduced = m_c * m1 / m;
    assert!(
        rel_err(
            &s.eq16,
            &Vector3::new(-m1 * omega * omega * r, m1 * alpha * r, 0.0)
        ) <= EXACT
    );
    assert!(rel_err(&s.eq32, &Vector3::new(0.0, 0.0, m1 * r * r * alpha)) <= EXACT);
    assert!(rel_err(&s.eq24, &Vector3::new(0.0, 0.0, reduced * r * r * alpha)) <= EXACT);
    assert!(rel_err(&s.input("w1").vector(), &Vector3::new(0.0, 0.0, omega)) <= EXACT);
    assert!(rel_err(&s.input("d1_w1").vector(), &Vector3::new(0.0, 0.0, alpha)) <= EXACT);
    // About O: I_xx = m_C (the masses at ±z), I_yy = m_C + μ* r², I_zz = μ* r², no products;
    // seen from the still platform the orbiting point makes I_xy fall at the rate μ* r² ω.
    let inertia =
        Matrix3::from_diagonal(&Vector3::new(m_c, m_c + reduced * r * r, reduced * r * r));
    assert!(
        rel_err_tensor(&s.inertia_o, &inertia) <= EXACT,
        "{}",
        s.inertia_o
    );
    let rate = -reduced * r * r * omega;
    let d0 = Matrix3::new(0.0, rate, 0.0, rate, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert!(
        rel_err_tensor(&s.d0_inertia_o, &d0) <= EXACT,
        "{}",
        s.d0_inertia_o
    );
}

#[test]
fn a_tracked_chassis_carries_relative_angular_momentum() {
    // The platform frame is still; two of its masses μ run along x at ±(v t + a t² / 2, d, 0).
    // About C: h_C = −2 μ d v z, d̃0 h_C = −2 μ d a z, d̃0 I_C = −2 μ v d (x yᵀ + y xᵀ); the
    // moment about O is that of the pair, −2 μ d a z, the force zero (opposite accelerations).
    let (mu, v, acc, d) = (1.25, 0.9, 0.4, 0.6);
    let spec = CloudSpec {
        angles: vec![STILL, STILL],
        r_c: constant3([0.0, 0.0, 0.0]),
        offsets: vec![Vector3::new(0.0, 0.0, 1.0)],
        platform: vec![
            (
                mu,
                [quadratic(0.0, v, acc / 2.0), [d, 0.0, 0.0, 0.0], [0.0; 4]],
            ),
            (
                mu,
                [
                    quadratic(0.0, -v, -acc / 2.0),
                    [-d, 0.0, 0.0, 0.0],
                    [0.0; 4],
                ],
            ),
        ],
        links: vec![point_link(3.0, Vector3::zeros())],
    };
    let s = DynScenario::from_spec(&spec);
    let z = Vector3::z();
    assert!(rel_err(&s.input("h_C").vector(), &(z * (-2.0 * mu * d * v))) <= EXACT);
    assert!(rel_err(&s.input("d0_h_C").vector(), &(z * (-2.0 * mu * d * acc))) <= EXACT);
    let k = -2.0 * mu * v * d;
    let d0_i_c = Matrix3::new(0.0, k, 0.0, k, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert!(rel_err_tensor(&s.input("d0_I_C").tensor(), &d0_i_c) <= EXACT);
    assert!(
        rel_err(&s.eq24, &(z * (-2.0 * mu * d * acc))) <= EXACT,
        "{}",
        s.eq24
    );
    assert!(s.eq16.norm() <= EXACT);
}
