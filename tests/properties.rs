//! Property tests of the engine: random expressions, built with the arena's constructors, checked
//! against evaluations that share nothing with the engine's rewrites.
//!
//! 1. `simplification_keeps_the_value`: the canonical expansion of a derivative-free expression
//!    (antisymmetry, the Jacobi basis, dot and triple products, rational coefficients) has the
//!    value of the tree as written, evaluated directly with nalgebra (10,000 cases).
//! 2. `every_rewrite_keeps_the_value_with_derivatives`: with local derivatives in any frame of a
//!    branching frame tree, the canonical expansion (transport theorem, product rule, then
//!    simplification) has the value of the independent truth of `support/truth.rs`: explicit
//!    rotations, and local derivatives from their definition on Taylor series (2,000 cases;
//!    `branching_model_is_the_truths_tree` checks that both describe the same frames and
//!    vectors).
//! 3. `exact_equivalence_agrees_with_the_canonical_form`: the component polynomials of the tree
//!    as written equal those of its canonical form, and two expressions of different value are
//!    never judged equivalent (2,000 cases, each a pair).
//! 4. `derivations_are_deterministic`: the paper model, parsed and derived twice and in two
//!    threads, renders byte for byte the same for every equation × mode.
//! 5. `term_limit_stops_a_blow_up`: a derivation too big for its term limit stops with an
//!    error that names the limit, without hanging or panicking.
//! 6. `tensor_expressions_keep_their_value`: symmetric tensor atoms (fixed in a frame, or moving
//!    with their local derivative in their home frame an atom too) applied to vectors and to cross
//!    products, with cross products, sums, scalar multiples (dot products included) and local
//!    derivatives seen from any frame of the branching tree: the canonical form the engine builds
//!    (`tensor::apply`'s identity T (a × b) = tr(T) a × b − (T a) × b − a × (T b), the derivative
//!    of an applied tensor, the Jacobi basis), evaluated by the interpreter, has the value of an
//!    independent truth: the scenario's explicit rotations, each tensor's components in its home
//!    frame random symmetric cubics in t, taken to the world as R C Rᵀ, every node evaluated on
//!    Taylor series (2,000 cases). The arena has no node for a tensor (a model's tensors enter
//!    its equations through sums over bodies), so these trees are built with the engine's
//!    operations on canonical polynomials, and a failure shows the tree with `T(x)` for an
//!    application.
//!
//! Failing cases are shrunk and reported with the expression in the model language, so a
//! reproduction can be pasted into a model file as `derive bug = …;`
//! (`reported_expressions_parse_to_the_same_form` checks that the text is the expression).
//! Nothing is written to the source tree on failure (`failure_persistence: None`).

#[path = "support/truth.rs"]
mod truth;

use dtilde::symbolic::arena::{Arena, Kind};
use dtilde::symbolic::derive::Differentiator;
use dtilde::symbolic::poly::{SFactor, SPoly};
use dtilde::symbolic::symbols::{FrameId, Letter, ScalarId, TensorId, TensorLetter, VectorId};
use dtilde::symbolic::syntax::Motion;
use dtilde::symbolic::tensor;
use dtilde::symbolic::{
    chain_model, equiv, Assignment, DeriveError, ExprId, Format, Limits, Model, Renderer, VPoly,
    Value, PAPER_MODEL, Q,
};
use nalgebra::Vector3;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::strategy::Union;
use proptest::test_runner::{TestCaseResult, TestRunner};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;
use truth::{FrameSpec, Scenario, TExpr, TMat3, TVec3, Taylor, VectorSpec};

/// A small model for the derivative-free properties: few letters, so that drawn expressions
/// repeat them and the simplifications (a × a = 0, Jacobi, a · (a × b) = 0) have work to do.
const SMALL_MODEL: &str = "
frame A;
frame B in A turns w;
vector a moves in A;
vector b, c fixed in B;
scalar m, k;
";

/// A branching tree of frames (`P` carries a chain `L1`, `L2` and a branch `B1`), with moving and
/// fixed vectors at home in each frame and two constant scalars.
const BRANCHING_MODEL: &str = "
frame A;
frame P in A turns wP;
frame L1 in P turns w1;
frame L2 in L1 turns w2;
frame B1 in P turns wB;
vector r moves in A;
vector p moves in P;
vector q fixed in P;
vector l moves in L1;
vector s fixed in L2;
vector u moves in L2;
vector b fixed in B1;
vector c moves in B1;
scalar m, k;
";

/// The frames of [`BRANCHING_MODEL`] as the truth knows them, indexed in declaration order.
fn branching_frames() -> Vec<FrameSpec> {
    vec![
        FrameSpec::root("A"),
        FrameSpec::child("P", 0, "wP"),
        FrameSpec::child("L1", 1, "w1"),
        FrameSpec::child("L2", 2, "w2"),
        FrameSpec::child("B1", 1, "wB"),
    ]
}

/// The vectors of [`BRANCHING_MODEL`] as the truth knows them: name, home frame, moving.
fn branching_vectors() -> Vec<VectorSpec> {
    [
        ("r", 0, true),
        ("p", 1, true),
        ("q", 1, false),
        ("l", 2, true),
        ("s", 3, false),
        ("u", 3, true),
        ("b", 4, false),
        ("c", 4, true),
    ]
    .map(|(name, home, moving)| VectorSpec::new(name, home, moving))
    .to_vec()
}

/// Relative agreement between the engine and a reference.
///
/// Each side rounds every operation to about 1e-16 of the magnitudes it goes through, over at
/// most a few hundred operations (the truth's Taylor arithmetic has no step size, so it is exact
/// up to rounding too). The scale passed with a comparison bounds those magnitudes: the sum of
/// the canonical terms' values and, for the direct evaluation, the product of its operands'
/// sizes; it is never taken below 1, so values that cancel to nearly zero are judged
/// absolutely. Rounding thus stays below about 1e-13 of the scale, and 1e-9 leaves four orders
/// of margin for it, while a wrong rewrite (a sign, a coefficient, a dropped or extra term)
/// moves the value by a whole term, which inputs of order one keep far above 1e-9 of the scale.
const TOLERANCE: f64 = 1e-9;

fn close(engine: &Vector3<f64>, reference: &Vector3<f64>, scale: f64) -> bool {
    (engine - reference).norm() <= TOLERANCE * scale.max(reference.norm()).max(1.0)
}

/// The test runner's configuration: a fixed number of cases, no regression files.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Runs `test` on `cases` values of `strategy`; a failure panics with the shrunk input.
fn run<S: Strategy>(cases: u32, strategy: S, test: impl Fn(S::Value) -> TestCaseResult) {
    if let Err(e) = TestRunner::new(config(cases)).run(&strategy, test) {
        panic!("{e}");
    }
}

// ---------------------------------------------------------------------------------------------
// Drawn expressions

/// An expression as drawn, before it is built in an arena. Letters, scalars and frames are
/// indices into the tables of a [`Fixture`]; the grammar keeps every node kind-correct.
#[derive(Debug, Clone)]
enum Tree {
    Letter(usize),
    Scalar(usize),
    /// `numerator / denominator`.
    Constant(i64, i64),
    Sum(Vec<Tree>),
    /// A scalar times a scalar or a vector, the scalar on either side.
    Product(Box<Tree>, Box<Tree>),
    Cross(Box<Tree>, Box<Tree>),
    Dot(Box<Tree>, Box<Tree>),
    Local {
        frame: usize,
        order: u32,
        expr: Box<Tree>,
    },
}

impl Tree {
    /// Whether some local derivative in the tree is seen from a frame other than the root.
    fn has_derivative_off_the_root(&self) -> bool {
        match self {
            Tree::Letter(_) | Tree::Scalar(_) | Tree::Constant(..) => false,
            Tree::Sum(items) => items.iter().any(Tree::has_derivative_off_the_root),
            Tree::Product(a, b) | Tree::Cross(a, b) | Tree::Dot(a, b) => {
                a.has_derivative_off_the_root() || b.has_derivative_off_the_root()
            }
            Tree::Local { frame, expr, .. } => *frame != 0 || expr.has_derivative_off_the_root(),
        }
    }
}

/// How big a drawn expression may grow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Budget {
    /// Operator nesting; a leaf has depth 0.
    depth: u32,
    /// The most letters in one term of the expansion, the transport terms of derivatives
    /// included (each order of derivative may add an angular velocity).
    degree: u32,
    /// The most orders of local derivative nested along one path.
    orders: u32,
}

impl Budget {
    fn inner(self, degree: u32, orders: u32) -> Budget {
        Budget {
            depth: self.depth - 1,
            degree,
            orders,
        }
    }
}

/// The numerators of drawn constants: zero is left out, it would only prune the tree.
const NUMERATORS: [i64; 6] = [-3, -2, -1, 1, 2, 3];

/// Strategies for kind-correct trees over a fixture's tables, one per kind and budget.
struct Grammar {
    letters: usize,
    scalars: usize,
    frames: usize,
    memo: RefCell<HashMap<(Kind, Budget), BoxedStrategy<Tree>>>,
}

fn boxed(t: Tree) -> Box<Tree> {
    Box::new(t)
}

impl Grammar {
    /// A vector expression within `b` (its degree is at least 1).
    fn vector(&self, b: Budget) -> BoxedStrategy<Tree> {
        self.memoized(Kind::Vector, b, || {
            let letter = (0..self.letters).prop_map(Tree::Letter).boxed();
            if b.depth == 0 {
                return letter;
            }
            let same = self.vector(b.inner(b.degree, b.orders));
            let products = (0..b.degree).map(|d| {
                let s = self.scalar(b.inner(d, b.orders));
                product(s, self.vector(b.inner(b.degree - d, b.orders)))
            });
            let crosses = (1..b.degree).map(|d| {
                let x = self.vector(b.inner(d, b.orders));
                let y = self.vector(b.inner(b.degree - d, b.orders));
                (x, y)
                    .prop_map(|(x, y)| Tree::Cross(boxed(x), boxed(y)))
                    .boxed()
            });
            let locals = (1..=b.orders).filter(|&o| o < b.degree).map(|order| {
                let inner = self.vector(b.inner(b.degree - order, b.orders - order));
                self.local(order, inner)
            });
            let arms = [
                family(1, [letter]),
                family(2, [vec(same, 1..=3).prop_map(Tree::Sum).boxed()]),
                family(1, products),
                family(3, crosses),
                family(2, locals),
            ];
            Union::new_weighted(arms.into_iter().flatten().collect()).boxed()
        })
    }

    /// A scalar expression within `b` (a degree of 0 or 1 allows only constants and symbols).
    fn scalar(&self, b: Budget) -> BoxedStrategy<Tree> {
        self.memoized(Kind::Scalar, b, || {
            let leaf = prop_oneof![
                (0..self.scalars).prop_map(Tree::Scalar),
                (prop::sample::select(&NUMERATORS[..]), 1i64..=3)
                    .prop_map(|(n, d)| Tree::Constant(n, d)),
            ]
            .boxed();
            if b.depth == 0 {
                return leaf;
            }
            let same = self.scalar(b.inner(b.degree, b.orders));
            let products = (0..=b.degree).map(|d| {
                let s = self.scalar(b.inner(d, b.orders));
                product(s, self.scalar(b.inner(b.degree - d, b.orders)))
            });
            let dots = (1..b.degree).map(|d| {
                let x = self.vector(b.inner(d, b.orders));
                let y = self.vector(b.inner(b.degree - d, b.orders));
                (x, y)
                    .prop_map(|(x, y)| Tree::Dot(boxed(x), boxed(y)))
                    .boxed()
            });
            // A scalar with letters has degree 2 at least.
            let locals = (1..=b.orders).filter(|&o| o + 2 <= b.degree).map(|order| {
                let inner = self.scalar(b.inner(b.degree - order, b.orders - order));
                self.local(order, inner)
            });
            let arms = [
                family(2, [leaf]),
                family(1, [vec(same, 1..=3).prop_map(Tree::Sum).boxed()]),
                family(1, products),
                family(3, dots),
                family(1, locals),
            ];
            Union::new_weighted(arms.into_iter().flatten().collect()).boxed()
        })
    }

    fn local(&self, order: u32, inner: BoxedStrategy<Tree>) -> BoxedStrategy<Tree> {
        (0..self.frames, inner)
            .prop_map(move |(frame, expr)| Tree::Local {
                frame,
                order,
                expr: boxed(expr),
            })
            .boxed()
    }

    fn memoized(
        &self,
        kind: Kind,
        b: Budget,
        make: impl FnOnce() -> BoxedStrategy<Tree>,
    ) -> BoxedStrategy<Tree> {
        if let Some(s) = self.memo.borrow().get(&(kind, b)) {
            return s.clone();
        }
        let s = make();
        self.memo.borrow_mut().insert((kind, b), s.clone());
        s
    }
}

/// One weighted arm that draws uniformly among `alternatives` (the ways to split a budget), or
/// none if the budget allows none.
fn family(
    weight: u32,
    alternatives: impl IntoIterator<Item = BoxedStrategy<Tree>>,
) -> Option<(u32, BoxedStrategy<Tree>)> {
    let alternatives: Vec<_> = alternatives.into_iter().collect();
    (!alternatives.is_empty()).then(|| (weight, Union::new(alternatives).boxed()))
}

/// `s * x` or `x * s`, either order.
fn product(scalar: BoxedStrategy<Tree>, other: BoxedStrategy<Tree>) -> BoxedStrategy<Tree> {
    (scalar, other, any::<bool>())
        .prop_map(|(s, x, scalar_first)| {
            if scalar_first {
                Tree::Product(boxed(s), boxed(x))
            } else {
                Tree::Product(boxed(x), boxed(s))
            }
        })
        .boxed()
}

// ---------------------------------------------------------------------------------------------
// A model and the tables drawn trees index

/// A parsed model with the letters a drawn leaf may be: every vector and angular velocity and,
/// for those that move in their home frame, its first local derivative there.
struct Fixture {
    model: Model,
    letters: Vec<Letter>,
}

impl Fixture {
    fn parse(text: &str) -> Fixture {
        let model = Model::parse(text).unwrap_or_else(|e| panic!("the test model: {e}"));
        let symbols = &model.symbols;
        let letters = (0..symbols.vectors.len() as u32)
            .flat_map(|v| [0, 1].map(|order| symbols.letter(VectorId(v), order)))
            .filter(|&l| symbols.exists(l))
            .collect();
        Fixture { model, letters }
    }

    fn grammar(&self) -> Grammar {
        Grammar {
            letters: self.letters.len(),
            scalars: self.model.symbols.scalars.len(),
            frames: self.model.symbols.frames.len(),
            memo: RefCell::default(),
        }
    }

    /// The tree built in a copy of the model: the copy, the tree's id and its canonical
    /// expansion.
    fn expand(&self, tree: &Tree) -> (Model, ExprId, VPoly) {
        let mut model = self.model.clone();
        let id = build(tree, &mut model.arena, &self.letters);
        let form = model
            .expand(id)
            .expect("small expressions stay within the limits");
        (model, id, form)
    }

    /// A canonical form in ASCII, one sum.
    fn render(&self, form: &VPoly) -> String {
        Renderer::new(&self.model, Format::Ascii).canonical(form)
    }

    /// The tree in the model language.
    fn source(&self, tree: &Tree) -> String {
        let symbols = &self.model.symbols;
        let go = |t: &Tree| self.source(t);
        match tree {
            Tree::Letter(i) => symbols.letter_name(self.letters[*i]),
            Tree::Scalar(i) => symbols.scalars[*i].name.clone(),
            Tree::Constant(n, d) => format!("({n}/{d})"),
            Tree::Sum(items) => {
                format!("({})", items.iter().map(go).collect::<Vec<_>>().join(" + "))
            }
            Tree::Product(a, b) => format!("({} * {})", go(a), go(b)),
            Tree::Cross(a, b) => format!("({} ^ {})", go(a), go(b)),
            Tree::Dot(a, b) => format!("dot({}, {})", go(a), go(b)),
            Tree::Local { frame, order, expr } => {
                format!("d[{}; {order}]({})", symbols.frames[*frame].name, go(expr))
            }
        }
    }

    /// The engine's value of a canonical form at named inputs, and the sum of its terms'
    /// magnitudes (the scale of its rounding).
    fn engine_value(&self, form: &VPoly, value: impl Fn(&str) -> Value) -> (Vector3<f64>, f64) {
        let named = self
            .model
            .inputs(form)
            .into_iter()
            .map(|name| {
                let v = value(&name);
                (name, v)
            })
            .collect();
        let assignment = Assignment::for_form(&self.model, form, &named)
            .unwrap_or_else(|e| panic!("inputs of the form: {e}"));
        let scale = form
            .terms
            .iter()
            .map(|(t, q)| {
                let term = VPoly {
                    terms: [(t.clone(), *q)].into_iter().collect(),
                };
                assignment.eval(&term).norm()
            })
            .sum();
        (assignment.eval(form), scale)
    }
}

fn build(tree: &Tree, arena: &mut Arena, letters: &[Letter]) -> ExprId {
    let mut go = |t: &Tree| build(t, arena, letters);
    let id = match tree {
        Tree::Letter(i) => return arena.letter(letters[*i]),
        Tree::Scalar(i) => return arena.scalar(ScalarId(*i as u32)),
        Tree::Constant(n, d) => return arena.constant(Q::new(*n as i128, *d as i128)),
        Tree::Sum(items) => {
            let items = items.iter().map(go).collect();
            arena.sum(items)
        }
        Tree::Product(a, b) => {
            let (a, b) = (go(a), go(b));
            arena.mul(a, b)
        }
        Tree::Cross(a, b) => {
            let (a, b) = (go(a), go(b));
            arena.cross(a, b)
        }
        Tree::Dot(a, b) => {
            let (a, b) = (go(a), go(b));
            arena.dot(a, b)
        }
        Tree::Local { frame, order, expr } => {
            let e = go(expr);
            return arena.deriv(FrameId(*frame as u32), *order, e);
        }
    };
    id.expect("the grammar draws kind-correct trees")
}

// ---------------------------------------------------------------------------------------------
// The direct evaluation of a derivative-free tree

/// Values for every letter and scalar of a fixture, by table index.
#[derive(Debug, Clone)]
struct Point {
    letters: Vec<Vector3<f64>>,
    scalars: Vec<f64>,
}

impl Point {
    fn strategy(fx: &Fixture) -> impl Strategy<Value = Point> {
        let vector = prop::array::uniform3(-1.0..1.0f64).prop_map(Vector3::from);
        (
            vec(vector, fx.letters.len()),
            vec(-2.0..2.0f64, fx.model.symbols.scalars.len()),
        )
            .prop_map(|(letters, scalars)| Point { letters, scalars })
    }

    /// The value of an input name of the fixture's model.
    fn named(&self, fx: &Fixture, name: &str) -> Value {
        let symbols = &fx.model.symbols;
        if let Some(s) = symbols.scalar_by_name(name) {
            return Value::Scalar(self.scalars[s.0 as usize]);
        }
        let i = fx
            .letters
            .iter()
            .position(|&l| symbols.letter_name(l) == name)
            .unwrap_or_else(|| panic!("`{name}` is not a letter of the tables"));
        Value::Vector(self.letters[i].into())
    }
}

/// A scalar or a vector.
#[derive(Debug, Clone, Copy)]
enum Num {
    Scalar(f64),
    Vector(Vector3<f64>),
}

impl Num {
    fn vector(self) -> Vector3<f64> {
        match self {
            Num::Vector(v) => v,
            Num::Scalar(_) => unreachable!("kind-correct trees"),
        }
    }
}

/// The tree's value computed as written with nalgebra, and a bound on the magnitudes the
/// computation went through (the scale of its rounding).
fn evaluate(tree: &Tree, point: &Point) -> (Num, f64) {
    let go = |t: &Tree| evaluate(t, point);
    match tree {
        Tree::Letter(i) => (Num::Vector(point.letters[*i]), point.letters[*i].norm()),
        Tree::Scalar(i) => (Num::Scalar(point.scalars[*i]), point.scalars[*i].abs()),
        Tree::Constant(n, d) => {
            let q = *n as f64 / *d as f64;
            (Num::Scalar(q), q.abs())
        }
        Tree::Sum(items) => {
            let mut parts = items.iter().map(go);
            let first = parts.next().expect("a sum has an operand");
            parts.fold(first, |(acc, bound), (x, b)| {
                let sum = match (acc, x) {
                    (Num::Scalar(a), Num::Scalar(x)) => Num::Scalar(a + x),
                    (Num::Vector(a), Num::Vector(x)) => Num::Vector(a + x),
                    _ => unreachable!("kind-correct trees"),
                };
                (sum, bound + b)
            })
        }
        Tree::Product(a, b) => {
            let ((a, ba), (b, bb)) = (go(a), go(b));
            let value = match (a, b) {
                (Num::Scalar(s), Num::Vector(v)) | (Num::Vector(v), Num::Scalar(s)) => {
                    Num::Vector(v * s)
                }
                (Num::Scalar(s), Num::Scalar(x)) => Num::Scalar(s * x),
                _ => unreachable!("kind-correct trees"),
            };
            (value, ba * bb)
        }
        Tree::Cross(a, b) => {
            let ((a, ba), (b, bb)) = (go(a), go(b));
            (Num::Vector(a.vector().cross(&b.vector())), ba * bb)
        }
        Tree::Dot(a, b) => {
            let ((a, ba), (b, bb)) = (go(a), go(b));
            (Num::Scalar(a.vector().dot(&b.vector())), ba * bb)
        }
        Tree::Local { .. } => unreachable!("derivative-free trees only"),
    }
}

/// The budget of the derivative-free properties: depth 4, terms of up to five letters (past
/// degree three, where the Jacobi basis of the canonical form stops being exact).
const WITHOUT_DERIVATIVES: Budget = Budget {
    depth: 4,
    degree: 5,
    orders: 0,
};

// ---------------------------------------------------------------------------------------------
// 1. Simplification keeps the value

#[test]
fn simplification_keeps_the_value() {
    const CASES: u32 = 10_000;
    let fx = Fixture::parse(SMALL_MODEL);
    let trees = fx.grammar().vector(WITHOUT_DERIVATIVES);
    run(CASES, (trees, Point::strategy(&fx)), |(tree, point)| {
        let (_, _, form) = fx.expand(&tree);
        let (direct, bound) = evaluate(&tree, &point);
        let direct = direct.vector();
        let (engine, scale) = fx.engine_value(&form, |name| point.named(&fx, name));
        prop_assert!(
            close(&engine, &direct, bound.max(scale)),
            "derive bug = {};\nengine {engine:?}, direct {direct:?}\ncanonical {}",
            fx.source(&tree),
            fx.render(&form)
        );
        Ok(())
    });
}

// ---------------------------------------------------------------------------------------------
// 2. Every rewrite keeps the value, with derivatives, against the truth

/// The truth's expression for a drawn tree: a letter d̃H^n v is the `n`-th local derivative in
/// `H` of the world vector `v`, a scalar symbol its value.
fn truth_expr(tree: &Tree, fx: &Fixture, masses: &[f64]) -> TExpr {
    let go = |t: &Tree| Box::new(truth_expr(t, fx, masses));
    match tree {
        Tree::Letter(i) => {
            let l = fx.letters[*i];
            let sym = fx.model.symbols.vector(l.vector());
            let v = TExpr::Vector(sym.name.clone());
            match l.order() {
                0 => v,
                n => TExpr::Local {
                    frame: sym.home.0 as usize,
                    order: n.into(),
                    expr: Box::new(v),
                },
            }
        }
        Tree::Scalar(i) => TExpr::Constant(masses[*i]),
        Tree::Constant(n, d) => TExpr::Constant(*n as f64 / *d as f64),
        Tree::Sum(items) => TExpr::Sum(items.iter().map(|t| *go(t)).collect()),
        Tree::Product(a, b) => TExpr::Product(go(a), go(b)),
        Tree::Cross(a, b) => TExpr::Cross(go(a), go(b)),
        Tree::Dot(a, b) => TExpr::Dot(go(a), go(b)),
        Tree::Local { frame, order, expr } => TExpr::Local {
            frame: *frame,
            order: *order as usize,
            expr: go(expr),
        },
    }
}

/// Derivatives up to a total order of 2 on letters of order up to 1: the engine's inputs stay
/// within the three local orders the truth publishes.
const WITH_DERIVATIVES: Budget = Budget {
    depth: 4,
    degree: 4,
    orders: 2,
};

#[test]
fn branching_model_is_the_truths_tree() {
    let model = Model::parse(BRANCHING_MODEL).expect("the branching model parses");
    let frames: Vec<FrameSpec> = model
        .symbols
        .frames
        .iter()
        .map(|f| match (f.parent, f.omega) {
            (Some(p), Some(w)) => {
                FrameSpec::child(&f.name, p.0 as usize, &model.symbols.vector(w).name)
            }
            _ => FrameSpec::root(&f.name),
        })
        .collect();
    assert_eq!(frames, branching_frames());
    let vectors: Vec<VectorSpec> = model
        .symbols
        .vectors
        .iter()
        .filter(|v| !v.angular)
        .map(|v| VectorSpec::new(&v.name, v.home.0 as usize, v.motion == Motion::Moves))
        .collect();
    assert_eq!(vectors, branching_vectors());
}

#[test]
fn every_rewrite_keeps_the_value_with_derivatives() {
    const CASES: u32 = 2_000;
    let fx = Fixture::parse(BRANCHING_MODEL);
    let (frames, vectors) = (branching_frames(), branching_vectors());
    let trees = fx.grammar().vector(WITH_DERIVATIVES);
    let masses = vec(-2.0..2.0f64, fx.model.symbols.scalars.len());
    let off_the_root = Cell::new(0u32);
    run(
        CASES,
        (trees, any::<u64>(), masses),
        |(tree, seed, masses)| {
            let scenario =
                Scenario::random(&frames, &vectors, &[], &mut StdRng::seed_from_u64(seed));
            let (model, _, form) = fx.expand(&tree);
            let (engine, scale) =
                fx.engine_value(&form, |name| match model.symbols.scalar_by_name(name) {
                    Some(s) => Value::Scalar(masses[s.0 as usize]),
                    None => Value::Vector(scenario.inputs()[name].into()),
                });
            let truth = scenario
                .eval_series(&truth_expr(&tree, &fx, &masses))
                .value();
            prop_assert!(
                close(&engine, &truth, scale),
                "derive bug = {};\nengine {engine:?}, truth {truth:?}\ncanonical {}",
                fx.source(&tree),
                fx.render(&form)
            );
            off_the_root.set(off_the_root.get() + u32::from(tree.has_derivative_off_the_root()));
            Ok(())
        },
    );
    assert!(
        off_the_root.get() >= CASES / 4,
        "only {} of {CASES} cases had a derivative seen from a frame other than the root",
        off_the_root.get()
    );
}

// ---------------------------------------------------------------------------------------------
// 3. Exact equivalence agrees with the canonical form

/// Terms of up to four letters, still past degree three: the component polynomials are
/// multiplied out monomial by monomial, and at degree five that alone took longer than the rest
/// of this file together.
const FOR_EQUIVALENCE: Budget = Budget {
    degree: 4,
    ..WITHOUT_DERIVATIVES
};

#[test]
fn exact_equivalence_agrees_with_the_canonical_form() {
    const CASES: u32 = 2_000;
    let fx = Fixture::parse(SMALL_MODEL);
    let trees = fx.grammar().vector(FOR_EQUIVALENCE);
    let different = Cell::new(0u32);
    run(
        CASES,
        (trees.clone(), trees, Point::strategy(&fx)),
        |(x, y, point)| {
            let (model, id, form) = fx.expand(&x);
            let as_written = equiv::expr_components(&model, id).expect("no derivatives to expand");
            prop_assert!(
                as_written == equiv::components(&form, &Limits::default()).unwrap(),
                "derive bug = {};\ncanonical {}",
                fx.source(&x),
                fx.render(&form)
            );

            let (_, _, other) = fx.expand(&y);
            let ((vx, bx), (vy, by)) = (evaluate(&x, &point), evaluate(&y, &point));
            if !close(&vx.vector(), &vy.vector(), bx.max(by)) {
                different.set(different.get() + 1);
                prop_assert!(
                    !equiv::equivalent(&form, &other, &Limits::default()).unwrap(),
                    "judged equivalent, but of different value:\nderive x = {};\nderive y = {};",
                    fx.source(&x),
                    fx.source(&y)
                );
            }
            Ok(())
        },
    );
    assert!(
        different.get() >= CASES / 2,
        "only {} of {CASES} pairs differed in value",
        different.get()
    );
}

// ---------------------------------------------------------------------------------------------
// 4. Determinism

/// Every equation × mode of a fresh parse of the paper model, rendered canonically (one term a
/// line) and for display, in Unicode and LaTeX.
fn paper_renderings() -> Vec<String> {
    let model = Model::parse(PAPER_MODEL).expect("the paper model parses");
    let mut out = Vec::new();
    for eq in &model.equations {
        for mode in &model.modes {
            let d = model
                .derive(&eq.name, &mode.name)
                .unwrap_or_else(|e| panic!("{} {}: {e}", eq.name, mode.name));
            for format in [Format::Unicode, Format::Latex] {
                let renderer = Renderer::new(&model, format);
                out.push(format!("{} under {} in {format:?}:", eq.name, mode.name));
                out.extend(renderer.canonical_lines(d.form()));
                out.push(renderer.display(d.form()));
            }
        }
    }
    out
}

#[test]
fn derivations_are_deterministic() {
    let first = paper_renderings();
    assert!(first.len() > 20, "the paper model renders: {first:?}");
    assert_eq!(
        first,
        paper_renderings(),
        "a second parse in the same thread"
    );
    let [a, b] = std::thread::scope(|s| {
        let threads = [s.spawn(paper_renderings), s.spawn(paper_renderings)];
        threads.map(|t| t.join().expect("rendering in a thread"))
    });
    assert_eq!(first, a, "a parse in another thread");
    assert_eq!(first, b, "a parse in a third thread, at the same time");
}

// ---------------------------------------------------------------------------------------------
// 5. The term limit

#[test]
fn term_limit_stops_a_blow_up() {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let model = Model::parse(&chain_model(12)).expect("the chain model parses");
        let result = model.with_term_limit(50).derive("eq21", "general");
        // The receiver may have given up waiting; then nobody needs the result.
        let _ = tx.send(result.map(|d| d.full.len()).map_err(|e| e.to_string()));
    });
    let message = match rx.recv_timeout(Duration::from_secs(30)) {
        Ok(Ok(terms)) => panic!("eq21 of 12 links fit in 50 terms: {terms}"),
        Ok(Err(message)) => message,
        Err(RecvTimeoutError::Timeout) => panic!("the derivation hung past its term limit"),
        Err(RecvTimeoutError::Disconnected) => panic!("the derivation panicked"),
    };
    assert!(
        message.contains("term limit") && message.contains("50"),
        "the error should name the term limit of 50: {message}"
    );
}

// ---------------------------------------------------------------------------------------------
// 6. Tensor expressions against the truth

/// The tensors added to [`BRANCHING_MODEL`]'s frames and vectors: symmetric tensors fixed in a
/// link, moving in the platform (an inertia tensor whose elements move), moving at the end of
/// the chain and fixed on the branch. Name, home frame (an index into [`branching_frames`]),
/// moving.
const TENSORS: [(&str, usize, bool); 4] = [
    ("I", 2, false),
    ("J", 1, true),
    ("K", 3, true),
    ("G", 4, false),
];

/// [`BRANCHING_MODEL`] with the [`TENSORS`].
fn tensor_model() -> String {
    let frames = branching_frames();
    let mut text = BRANCHING_MODEL.to_owned();
    for (name, home, moving) in TENSORS {
        let motion = if moving { "moves" } else { "fixed" };
        text.push_str(&format!(
            "tensor {name} {motion} in {};\n",
            frames[home].name
        ));
    }
    text
}

/// A vector expression with tensors, as drawn. Vector atoms index the fixture's letters, tensor
/// atoms its table of tensor atoms (each tensor, and the first local derivative in its home
/// frame of a moving one). A tensor is applied to a tensor-free operand only (the canonical form
/// carries no `T (S a)`); everything else may hold tensors.
#[derive(Debug, Clone)]
enum TTree {
    Letter(usize),
    /// A tensor atom applied to a vector expression.
    Apply(usize, Box<TTree>),
    /// A scalar times a vector.
    Scaled(Factor, Box<TTree>),
    Sum(Vec<TTree>),
    Cross(Box<TTree>, Box<TTree>),
    Local {
        frame: usize,
        order: u32,
        expr: Box<TTree>,
    },
}

/// A scalar factor of a [`TTree`].
#[derive(Debug, Clone)]
enum Factor {
    /// `numerator / denominator`.
    Constant(i64, i64),
    Scalar(usize),
    Dot(Box<TTree>, Box<TTree>),
}

impl TTree {
    /// Whether some local derivative differentiates an applied tensor.
    fn differentiates_a_tensor(&self) -> bool {
        match self {
            TTree::Letter(_) => false,
            TTree::Apply(_, x) => x.differentiates_a_tensor(),
            TTree::Scaled(f, x) => f.differentiates_a_tensor() || x.differentiates_a_tensor(),
            TTree::Sum(items) => items.iter().any(TTree::differentiates_a_tensor),
            TTree::Cross(a, b) => a.differentiates_a_tensor() || b.differentiates_a_tensor(),
            TTree::Local { expr, .. } => expr.has_tensor() || expr.differentiates_a_tensor(),
        }
    }

    /// Whether a tensor is applied somewhere in the tree.
    fn has_tensor(&self) -> bool {
        match self {
            TTree::Letter(_) => false,
            TTree::Apply(..) => true,
            TTree::Scaled(f, x) => f.has_tensor() || x.has_tensor(),
            TTree::Sum(items) => items.iter().any(TTree::has_tensor),
            TTree::Cross(a, b) => a.has_tensor() || b.has_tensor(),
            TTree::Local { expr, .. } => expr.has_tensor(),
        }
    }

    /// Whether a tensor is applied to a cross product (directly, or through a sum or a scalar).
    fn applies_a_tensor_to_a_cross_product(&self) -> bool {
        fn crosses(t: &TTree) -> bool {
            match t {
                TTree::Cross(..) => true,
                TTree::Scaled(_, x) => crosses(x),
                TTree::Sum(items) => items.iter().any(crosses),
                _ => false,
            }
        }
        match self {
            TTree::Letter(_) => false,
            TTree::Apply(_, x) => crosses(x) || x.applies_a_tensor_to_a_cross_product(),
            TTree::Scaled(f, x) => {
                matches!(f, Factor::Dot(a, b) if a.applies_a_tensor_to_a_cross_product() || b.applies_a_tensor_to_a_cross_product())
                    || x.applies_a_tensor_to_a_cross_product()
            }
            TTree::Sum(items) => items.iter().any(TTree::applies_a_tensor_to_a_cross_product),
            TTree::Cross(a, b) => {
                a.applies_a_tensor_to_a_cross_product() || b.applies_a_tensor_to_a_cross_product()
            }
            TTree::Local { expr, .. } => expr.applies_a_tensor_to_a_cross_product(),
        }
    }
}

impl Factor {
    fn has_tensor(&self) -> bool {
        matches!(self, Factor::Dot(a, b) if a.has_tensor() || b.has_tensor())
    }

    fn differentiates_a_tensor(&self) -> bool {
        matches!(self, Factor::Dot(a, b) if a.differentiates_a_tensor() || b.differentiates_a_tensor())
    }
}

/// How big a drawn tensor expression may grow: a [`Budget`], and whether tensors may be applied
/// (not inside the operand of an application).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct TBudget {
    budget: Budget,
    tensors: bool,
}

impl TBudget {
    fn inner(self, degree: u32, orders: u32) -> TBudget {
        TBudget {
            budget: self.budget.inner(degree, orders),
            ..self
        }
    }
}

/// Strategies for [`TTree`]s over a tensor fixture's tables.
struct TensorGrammar {
    letters: usize,
    tensors: usize,
    scalars: usize,
    frames: usize,
    vectors: RefCell<HashMap<TBudget, BoxedStrategy<TTree>>>,
    factors: RefCell<HashMap<TBudget, BoxedStrategy<Factor>>>,
}

impl TensorGrammar {
    /// A vector expression within `b`; an applied tensor atom counts as one letter, as it is
    /// one in the canonical form.
    fn vector(&self, b: TBudget) -> BoxedStrategy<TTree> {
        if let Some(s) = self.vectors.borrow().get(&b) {
            return s.clone();
        }
        let s = self.make_vector(b);
        self.vectors.borrow_mut().insert(b, s.clone());
        s
    }

    fn make_vector(&self, b: TBudget) -> BoxedStrategy<TTree> {
        let letter = (0..self.letters).prop_map(TTree::Letter).boxed();
        let (degree, orders) = (b.budget.degree, b.budget.orders);
        if b.budget.depth == 0 {
            return letter;
        }
        let same = self.vector(b.inner(degree, orders));
        let applied = b.tensors.then(|| {
            let operand = TBudget {
                tensors: false,
                ..b.inner(degree, orders)
            };
            (0..self.tensors, self.vector(operand))
                .prop_map(|(t, x)| TTree::Apply(t, boxed_t(x)))
                .boxed()
        });
        let scaled = (0..degree).map(|d| {
            (
                self.factor(b.inner(d, orders)),
                self.vector(b.inner(degree - d, orders)),
            )
                .prop_map(|(f, x)| TTree::Scaled(f, boxed_t(x)))
                .boxed()
        });
        let crosses = (1..degree).map(|d| {
            (
                self.vector(b.inner(d, orders)),
                self.vector(b.inner(degree - d, orders)),
            )
                .prop_map(|(x, y)| TTree::Cross(boxed_t(x), boxed_t(y)))
                .boxed()
        });
        let frames = self.frames;
        let locals = (1..=orders).filter(|&o| o < degree).map(|order| {
            (
                0..frames,
                self.vector(b.inner(degree - order, orders - order)),
            )
                .prop_map(move |(frame, expr)| TTree::Local {
                    frame,
                    order,
                    expr: boxed_t(expr),
                })
                .boxed()
        });
        let arms = [
            tfamily(1, [letter]),
            tfamily(3, applied),
            tfamily(2, [vec(same, 1..=3).prop_map(TTree::Sum).boxed()]),
            tfamily(1, scaled),
            tfamily(3, crosses),
            tfamily(3, locals),
        ];
        Union::new_weighted(arms.into_iter().flatten().collect()).boxed()
    }

    /// A scalar factor of degree `b.degree`: a constant or a symbol (degree 0), or a dot product
    /// (degree 2 or more), whose operands may hold tensors even inside an application.
    fn factor(&self, b: TBudget) -> BoxedStrategy<Factor> {
        if let Some(s) = self.factors.borrow().get(&b) {
            return s.clone();
        }
        let degree = b.budget.degree;
        let leaf = prop_oneof![
            (0..self.scalars).prop_map(Factor::Scalar),
            (prop::sample::select(&NUMERATORS[..]), 1i64..=3)
                .prop_map(|(n, d)| Factor::Constant(n, d)),
        ]
        .boxed();
        let s = if degree < 2 || b.budget.depth == 0 {
            leaf
        } else {
            let b = TBudget { tensors: true, ..b };
            let dots: Vec<_> = (1..degree)
                .map(|d| {
                    let (x, y) = (
                        self.vector(b.inner(d, b.budget.orders)),
                        self.vector(b.inner(degree - d, b.budget.orders)),
                    );
                    (x, y)
                        .prop_map(|(x, y)| Factor::Dot(boxed_t(x), boxed_t(y)))
                        .boxed()
                })
                .collect();
            Union::new_weighted(vec![(1, leaf), (2, Union::new(dots).boxed())]).boxed()
        };
        self.factors.borrow_mut().insert(b, s.clone());
        s
    }
}

fn boxed_t(t: TTree) -> Box<TTree> {
    Box::new(t)
}

/// [`family`] for tensor trees.
fn tfamily(
    weight: u32,
    alternatives: impl IntoIterator<Item = BoxedStrategy<TTree>>,
) -> Option<(u32, BoxedStrategy<TTree>)> {
    let alternatives: Vec<_> = alternatives.into_iter().collect();
    (!alternatives.is_empty()).then(|| (weight, Union::new(alternatives).boxed()))
}

/// The tensor model, its vector atoms and its tensor atoms.
struct TensorFixture {
    fx: Fixture,
    tensors: Vec<TensorLetter>,
}

impl TensorFixture {
    fn new() -> TensorFixture {
        let fx = Fixture::parse(&tensor_model());
        let symbols = &fx.model.symbols;
        let tensors = (0..symbols.tensors.len() as u32)
            .flat_map(|t| [0, 1].map(|order| TensorLetter::new(TensorId(t), order)))
            .filter(|&t| symbols.tensor_exists(t))
            .collect();
        TensorFixture { fx, tensors }
    }

    fn grammar(&self) -> TensorGrammar {
        let symbols = &self.fx.model.symbols;
        TensorGrammar {
            letters: self.fx.letters.len(),
            tensors: self.tensors.len(),
            scalars: symbols.scalars.len(),
            frames: symbols.frames.len(),
            vectors: RefCell::default(),
            factors: RefCell::default(),
        }
    }

    /// The engine's canonical form of a tree: each node by the engine's own operation on
    /// canonical polynomials (`tensor::apply`, the cross product, the differentiator).
    fn engine(&self, tree: &TTree, d: &Differentiator, lim: &Limits) -> VPoly {
        let ok =
            |r: Result<VPoly, DeriveError>| r.expect("small expressions stay within the limits");
        match tree {
            TTree::Letter(i) => VPoly::letter(self.fx.letters[*i]),
            TTree::Apply(t, x) => ok(tensor::apply(
                self.tensors[*t],
                &self.engine(x, d, lim),
                lim,
            )),
            TTree::Scaled(f, x) => ok(self
                .engine(x, d, lim)
                .scale(&self.engine_factor(f, d, lim), lim)),
            TTree::Sum(items) => {
                let mut out = VPoly::zero();
                for item in items {
                    out.add_scaled(&self.engine(item, d, lim), &Q::from(1), lim)
                        .expect("small expressions stay within the limits");
                }
                out
            }
            TTree::Cross(a, b) => ok(self.engine(a, d, lim).cross(&self.engine(b, d, lim), lim)),
            TTree::Local { frame, order, expr } => {
                let mut p = self.engine(expr, d, lim);
                for _ in 0..*order {
                    p = ok(d.vector(&p, FrameId(*frame as u32)));
                }
                p
            }
        }
    }

    fn engine_factor(&self, f: &Factor, d: &Differentiator, lim: &Limits) -> SPoly {
        match f {
            Factor::Constant(n, k) => SPoly::constant(Q::new(*n as i128, *k as i128)),
            Factor::Scalar(i) => SPoly::factor(SFactor::Sym(ScalarId(*i as u32))),
            Factor::Dot(a, b) => self
                .engine(a, d, lim)
                .dot(&self.engine(b, d, lim), lim)
                .expect("small expressions stay within the limits"),
        }
    }

    /// The tree as text: the model language's operators, `T(x)` for an application (which the
    /// model language does not write: tensors enter it through sums over bodies).
    fn source(&self, tree: &TTree) -> String {
        let symbols = &self.fx.model.symbols;
        let go = |t: &TTree| self.source(t);
        match tree {
            TTree::Letter(i) => symbols.letter_name(self.fx.letters[*i]),
            TTree::Apply(t, x) => format!(
                "{}({})",
                symbols.tensor_letter_name(self.tensors[*t]),
                go(x)
            ),
            TTree::Scaled(f, x) => {
                let f = match f {
                    Factor::Constant(n, d) => format!("({n}/{d})"),
                    Factor::Scalar(i) => symbols.scalars[*i].name.clone(),
                    Factor::Dot(a, b) => format!("dot({}, {})", go(a), go(b)),
                };
                format!("({f} * {})", go(x))
            }
            TTree::Sum(items) => {
                format!("({})", items.iter().map(go).collect::<Vec<_>>().join(" + "))
            }
            TTree::Cross(a, b) => format!("({} ^ {})", go(a), go(b)),
            TTree::Local { frame, order, expr } => {
                format!("d[{}; {order}]({})", symbols.frames[*frame].name, go(expr))
            }
        }
    }
}

/// The truth of a tensor expression: the scenario's explicit rotations and vectors, and each
/// tensor's components in its home frame as random symmetric cubics in `t`, taken to the world
/// basis as `R_H(t) C(t) R_H(t)^T`; every node evaluated on Taylor series, local derivatives
/// from their definition `R_F d/dt (R_F^T x)`. Nothing of the engine's rules.
struct TensorTruth<'a> {
    tf: &'a TensorFixture,
    scenario: &'a Scenario,
    /// Per tensor symbol, its components in its home frame.
    components: Vec<[[Taylor; 3]; 3]>,
    masses: &'a [f64],
}

impl<'a> TensorTruth<'a> {
    fn random(
        tf: &'a TensorFixture,
        scenario: &'a Scenario,
        masses: &'a [f64],
        rng: &mut StdRng,
    ) -> TensorTruth<'a> {
        let components = TENSORS
            .iter()
            .map(|&(_, _, moving)| {
                // The upper triangle, row by row, mirrored.
                let [xx, xy, xz, yy, yz, zz] = [(); 6].map(|()| {
                    let mut k = [rng.random_range(-1.0..=1.0), 0.0, 0.0, 0.0];
                    if moving {
                        for x in &mut k[1..] {
                            *x = rng.random_range(-1.0..=1.0);
                        }
                    }
                    Taylor::from_coeffs(&k)
                });
                [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]
            })
            .collect();
        TensorTruth {
            tf,
            scenario,
            components,
            masses,
        }
    }

    /// The world series of a tensor atom d̃H^n T: `R_H (d^n C / dt^n) R_H^T`.
    fn tensor(&self, t: TensorLetter) -> TMat3 {
        let i = t.tensor().0 as usize;
        let c = self.components[i]
            .map(|row| row.map(|x| (0..t.order()).fold(x, |x, _| x.derivative())));
        let r = self.scenario.rotation_series(TENSORS[i].1);
        *r * TMat3(c) * r.transpose()
    }

    /// The interpreter's value of a tensor atom: the tensor series at `t = 0`, as rows.
    fn tensor_value(&self, t: TensorLetter) -> Value {
        let m = self.tensor(t).value();
        Value::Tensor(std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])))
    }

    fn vector(&self, tree: &TTree) -> TVec3 {
        match tree {
            TTree::Letter(i) => {
                self.scenario
                    .eval_series(&truth_expr(&Tree::Letter(*i), &self.tf.fx, self.masses))
            }
            TTree::Apply(t, x) => self.tensor(self.tf.tensors[*t]) * self.vector(x),
            TTree::Scaled(f, x) => self.vector(x).scale(self.factor(f)),
            TTree::Sum(items) => {
                let mut values = items.iter().map(|t| self.vector(t));
                let first = values.next().expect("a sum has an operand");
                values.fold(first, |a, b| a + b)
            }
            TTree::Cross(a, b) => self.vector(a).cross(&self.vector(b)),
            TTree::Local { frame, order, expr } => {
                let r = self.scenario.rotation_series(*frame);
                let seen =
                    (0..*order).fold(r.transpose() * self.vector(expr), |x, _| x.derivative());
                *r * seen
            }
        }
    }

    fn factor(&self, f: &Factor) -> Taylor {
        match f {
            Factor::Constant(n, d) => Taylor::constant(*n as f64 / *d as f64),
            Factor::Scalar(i) => Taylor::constant(self.masses[*i]),
            Factor::Dot(a, b) => self.vector(a).dot(&self.vector(b)),
        }
    }
}

/// Tensor expressions of depth 5 (an application takes a level), terms of up to four letters,
/// derivatives up to a total order of 2.
const WITH_TENSORS: TBudget = TBudget {
    budget: Budget {
        depth: 5,
        ..WITH_DERIVATIVES
    },
    tensors: true,
};

impl TensorFixture {
    /// Checks one tree against the truth of the scenario drawn from `seed`, with `masses` the
    /// values of the scalar symbols.
    fn check(&self, tree: &TTree, seed: u64, masses: &[f64]) -> TestCaseResult {
        let mut rng = StdRng::seed_from_u64(seed);
        let scenario = Scenario::random(&branching_frames(), &branching_vectors(), &[], &mut rng);
        let truth = TensorTruth::random(self, &scenario, masses, &mut rng);
        let model = &self.fx.model;
        let limits = Limits::default();
        let differentiator = Differentiator::new(&model.symbols, limits.clone());
        let form = self.engine(tree, &differentiator, &limits);
        let (engine, scale) = self.fx.engine_value(&form, |name| {
            if let Some(s) = model.symbols.scalar_by_name(name) {
                return Value::Scalar(masses[s.0 as usize]);
            }
            match model.symbols.tensor_letter_by_name(name) {
                Some(Ok(t)) => truth.tensor_value(t),
                Some(Err(_)) => panic!("`{name}` is the derivative of a fixed tensor"),
                None => Value::Vector(scenario.inputs()[name].into()),
            }
        });
        let expected = truth.vector(tree).value();
        prop_assert!(
            close(&engine, &expected, scale),
            "{}\nengine {engine:?}, truth {expected:?}\ncanonical {}",
            self.source(tree),
            self.fx.render(&form)
        );
        Ok(())
    }
}

#[test]
fn tensor_expressions_keep_their_value() {
    const CASES: u32 = 2_000;
    let tf = TensorFixture::new();
    let trees = tf.grammar().vector(WITH_TENSORS);
    let masses = vec(-2.0..2.0f64, tf.fx.model.symbols.scalars.len());
    let [with_tensor, derived_tensor, crossed] = [(); 3].map(|()| Cell::new(0u32));
    run(
        CASES,
        (trees, any::<u64>(), masses),
        |(tree, seed, masses)| {
            tf.check(&tree, seed, &masses)?;
            for (count, yes) in [
                (&with_tensor, tree.has_tensor()),
                (&derived_tensor, tree.differentiates_a_tensor()),
                (&crossed, tree.applies_a_tensor_to_a_cross_product()),
            ] {
                count.set(count.get() + u32::from(yes));
            }
            Ok(())
        },
    );
    for (what, count) in [
        ("applied a tensor", &with_tensor),
        ("differentiated an applied tensor", &derived_tensor),
        ("applied a tensor to a cross product", &crossed),
    ] {
        assert!(
            count.get() >= CASES / 4,
            "only {} of {CASES} cases {what}",
            count.get()
        );
    }
}

/// The case the property found first: d/dt (I v) seen from A, with v at home in another frame
/// than I, takes I (ω × v) = tr(I) ω × v − (I ω) × v − ω × (I v) from v's transport, and the
/// derivative of a polynomial once dropped the trace, the scalar factor of a letter's derivative.
#[test]
fn the_derivative_of_an_applied_tensor_keeps_its_trace() {
    let tf = TensorFixture::new();
    let symbols = &tf.fx.model.symbols;
    let w2 = symbols.vector_by_name("w2").expect("w2");
    let v = tf
        .fx
        .letters
        .iter()
        .position(|&l| l == symbols.letter(w2, 1))
        .expect("dL2_w2 is a letter of the fixture");
    let i = tf
        .tensors
        .iter()
        .position(|&t| symbols.tensor_letter_name(t) == "I")
        .expect("I is a tensor atom of the fixture");
    let tree = TTree::Local {
        frame: 0,
        order: 1,
        expr: boxed_t(TTree::Apply(i, boxed_t(TTree::Letter(v)))),
    };
    for seed in 0..16 {
        if let Err(e) = tf.check(&tree, seed, &[0.0, 0.0]) {
            panic!("seed {seed}: {e}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The reports

/// What a failure reports as `derive bug = …;` is the expression that failed: its model-language
/// text, parsed as an equation of the same model, derives to the same canonical form.
#[test]
fn reported_expressions_parse_to_the_same_form() {
    let fx = Fixture::parse(BRANCHING_MODEL);
    let trees = fx.grammar().vector(WITH_DERIVATIVES);
    run(500, trees, |tree| {
        let (_, _, form) = fx.expand(&tree);
        let text = format!("{BRANCHING_MODEL}derive bug = {};\n", fx.source(&tree));
        let model = Model::parse(&text).unwrap_or_else(|e| panic!("{e} in\n{text}"));
        let derived = model.derive("bug", "general").expect("within the limits");
        prop_assert!(derived.full == form, "{text}");
        Ok(())
    });
}
