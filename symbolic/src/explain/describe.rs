//! Each step in words and formulas: the rule stated on placeholders (d/dt (a × b) = da/dt × b +
//! a × db/dt), then what it was applied to, in the renderer's notation.

use super::{Form, Rule, Step, Tree};
use crate::arena::Kind;
use crate::poly::Q;
use crate::render::Renderer;
use crate::symbols::FrameId;
use num_traits::One;

/// A placeholder vector (`a`, `x`) in the notation of the renderer.
pub(super) fn var(name: &str) -> Tree {
    Tree::named(name, Kind::Vector)
}

fn d(frame: FrameId, order: u32, x: Tree) -> Tree {
    Tree::Deriv {
        frame,
        order,
        expr: Box::new(x),
    }
}

fn cross(a: Tree, b: Tree) -> Tree {
    Tree::Cross(Box::new(a), Box::new(b))
}

fn plus(items: Vec<Tree>) -> Tree {
    Tree::Sum(items.into_iter().map(|t| (Q::one(), t)).collect())
}

/// `lhs = rhs` as inline math.
pub(super) fn equation(r: &Renderer<'_>, lhs: &Tree, rhs: &Tree) -> String {
    r.inline(&format!(
        "{}{}{}",
        lhs.render(r, false),
        r.equals(),
        rhs.render(r, false)
    ))
}

/// Each frame's statement of a rule, joined.
fn per_frame(frames: &[FrameId], statement: impl Fn(FrameId) -> String) -> String {
    frames
        .iter()
        .map(|&f| statement(f))
        .collect::<Vec<_>>()
        .join("; ")
}

fn list(r: &Renderer<'_>, trees: impl Iterator<Item = Tree>) -> String {
    trees
        .map(|t| r.inline(&t.render(r, false)))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Step {
    /// The rule applied, stated and with what it was applied to.
    pub fn describe(&self, r: &Renderer<'_>) -> String {
        let symbols = r.symbols();
        let frame_name = |f: FrameId| symbols.frame(f).name.clone();
        let zero = || Tree::Zero(Kind::Vector);
        let (a, b, c, x) = (var("a"), var("b"), var("c"), var("x"));
        match &self.rule {
            Rule::Quantity => "the quantity, as the model writes it".into(),
            rule @ (Rule::Tensor(_)
            | Rule::Element(_)
            | Rule::Expand
            | Rule::Degrees
            | Rule::LowDegrees { .. }
            | Rule::Moments(_)
            | Rule::BodyParts
            | Rule::Summed { .. }) => super::sums::describe(rule, &self.form, r),
            Rule::Composites(defs) => {
                let defs = defs.iter().map(|(name, def)| equation(r, &var(name), def));
                format!(
                    "composites written out: {}",
                    defs.collect::<Vec<_>>().join(", ")
                )
            }
            Rule::Orders(orders) => {
                let statements = orders.iter().map(|&(f, n)| {
                    let inner = d(f, n - 1, x.clone());
                    equation(r, &d(f, n, x.clone()), &d(f, 1, inner))
                });
                format!(
                    "a derivative of order n as n derivatives of order one: {}",
                    statements.collect::<Vec<_>>().join("; ")
                )
            }
            Rule::Linearity(frames) => format!(
                "linearity: {}",
                per_frame(frames, |f| {
                    let sum = plus(vec![a.clone(), b.clone()]);
                    let rhs = plus(vec![d(f, 1, a.clone()), d(f, 1, b.clone())]);
                    equation(r, &d(f, 1, sum), &rhs)
                })
            ),
            Rule::Product(frames) => format!(
                "the product rule: {}",
                per_frame(frames, |f| {
                    let rhs = plus(vec![
                        cross(d(f, 1, a.clone()), b.clone()),
                        cross(a.clone(), d(f, 1, b.clone())),
                    ]);
                    equation(r, &d(f, 1, cross(a.clone(), b.clone())), &rhs)
                })
            ),
            Rule::Constants(constants) => {
                let root = (0..symbols.frames.len() as u32)
                    .map(FrameId)
                    .find(|&f| symbols.frame(f).parent.is_none())
                    .expect("a model has a root frame");
                let zero = Tree::Zero(Kind::Scalar);
                let each = constants
                    .iter()
                    .map(|k| equation(r, &d(root, 1, k.clone()), &zero));
                format!(
                    "constants have no derivative: {}",
                    each.collect::<Vec<_>>().join(", ")
                )
            }
            Rule::Fixed(letters) => letters
                .iter()
                .map(|&l| {
                    let home = symbols.home(l);
                    format!(
                        "{} is fixed in frame {}: {}",
                        r.inline(&r.letter(l)),
                        frame_name(home),
                        equation(r, &d(home, 1, Tree::Letter(l)), &zero())
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
            Rule::Transport {
                from,
                to,
                omega: (omega, sign),
                atoms,
            } => {
                let transport = cross(Tree::Letter(*omega), x.clone());
                let rhs = Tree::Sum(vec![
                    (Q::one(), d(*to, 1, x.clone())),
                    (Q::from(*sign as i128), transport),
                ]);
                format!(
                    "transport from frame {} to frame {}: {}, for {}",
                    frame_name(*from),
                    frame_name(*to),
                    equation(r, &d(*from, 1, x.clone()), &rhs),
                    list(r, atoms.iter().map(|&l| Tree::Letter(l)))
                )
            }
            Rule::Distribute => format!(
                "products multiplied out over sums: {}",
                equation(
                    r,
                    &cross(a.clone(), plus(vec![b.clone(), c.clone()])),
                    &plus(vec![cross(a.clone(), b.clone()), cross(a, c)])
                )
            ),
            Rule::SelfCross(squares) => {
                let each = squares
                    .iter()
                    .map(|s| equation(r, &cross(s.clone(), s.clone()), &zero()));
                format!("a × a = 0: {}", each.collect::<Vec<_>>().join(", "))
            }
            Rule::Collect => {
                let Form::Canonical(p) = &self.form else {
                    unreachable!("collected terms are a canonical form")
                };
                let antisymmetry = equation(
                    r,
                    &cross(a.clone(), b.clone()),
                    &Tree::Sum(vec![(-Q::one(), cross(b, a))]),
                );
                format!(
                    "terms collected ({antisymmetry}, the Jacobi identity, like terms added, \
                     composites folded back where exact): {} terms",
                    p.len()
                )
            }
            Rule::JointCoordinates(subs) => {
                let n = match &self.form {
                    Form::Canonical(p) => p.len(),
                    Form::Tree(_) => 0,
                };
                let each: Vec<String> = subs
                    .iter()
                    .map(|(l, p)| format!("{} = {}", r.letter(*l), r.display(p)))
                    .collect();
                format!(
                    "the joints' motion in joint coordinates ({}), like terms collected: {n} terms",
                    each.join(", ")
                )
            }
            Rule::Zero {
                mode,
                letters,
                scalars,
            } => {
                let mut each: Vec<String> = letters
                    .iter()
                    .map(|&l| equation(r, &Tree::Letter(l), &zero()))
                    .collect();
                each.extend(
                    scalars
                        .iter()
                        .map(|&s| equation(r, &Tree::Scalar(s), &Tree::Zero(Kind::Scalar))),
                );
                format!(
                    "mode {mode}, its assumptions substituted: {}",
                    each.join(", ")
                )
            }
            Rule::Truncate {
                mode,
                truncations,
                dropped,
            } => {
                let each = truncations.iter().map(|tr| {
                    let mut small: Vec<String> =
                        tr.letters.iter().map(|&l| r.inline(&r.letter(l))).collect();
                    small.extend(tr.scalars.iter().map(|&s| r.inline(&r.scalar(s))));
                    format!("of degree {} or more in {}", tr.degree, small.join(", "))
                });
                format!(
                    "mode {mode}, truncated: the {} terms {} neglected: {}",
                    dropped.len(),
                    each.collect::<Vec<_>>().join(" or "),
                    r.inline(&r.display(dropped))
                )
            }
        }
    }

    /// The expression after the step as lines: a form with sums over bodies one body (one
    /// item of its outermost sum) a line, each line after the first with the sign that joins
    /// it; any other form one line, as [`Step::expression`].
    pub fn expression_lines(&self, r: &Renderer<'_>) -> Vec<String> {
        match &self.form {
            Form::Tree(t @ Tree::Sum(_))
                if t.any(&|x| matches!(x, Tree::MassSum { .. } | Tree::Parts(_))) =>
            {
                t.render_items(r)
                    .into_iter()
                    .map(|s| s.trim_start().to_string())
                    .collect()
            }
            _ => vec![self.expression(r)],
        }
    }

    /// The expression after the step: an intermediate form as written, a canonical form as
    /// `show` displays it.
    pub fn expression(&self, r: &Renderer<'_>) -> String {
        match &self.form {
            Form::Tree(t) => t.render(r, false),
            Form::Canonical(p) => r.display(p),
        }
    }
}
