//! The steps of a quantity with sums over the elements of bodies (and of a tensor-valued one,
//! which is such a sum applied to a vector): each body's element written at its centre, its
//! summand expanded by the engine and split by degree in the element, each degree reduced by
//! [`bodies::split`] (never a second computation of it), and the bodies' parts added.

use super::describe::{equation, var};
use super::{Budget, Form, Rule, Step, Tree};
use crate::arena::{Expanded, Kind};
use crate::bodies::{self, MomentRule, Split};
use crate::error::DeriveError;
use crate::model::{Derivation, Equation, Error, Model, Shape};
use crate::poly::Q;
use crate::poly::{Limits, VPoly};
use crate::render::Renderer;
use crate::symbols::FrameId;
use num_traits::One;

/// The steps up to the derived form before the mode: the quantity, then the sums reduced.
pub(super) fn steps(
    model: &Model,
    eq: &Equation,
    derived: &Derivation,
    budget: &mut Budget,
) -> Result<Vec<Step>, Error> {
    let mut steps = Vec::new();
    // A tensor's lowering writes the element's offset from the point itself: no `j` to name.
    let mut t = Tree::from_arena_sums(model, eq.expr, eq.shape != Shape::Tensor);
    let first = match eq.shape {
        Shape::Tensor => {
            let mut frames = Vec::new();
            derivative_frames(&t, &mut frames);
            Rule::Tensor(frames)
        }
        _ => Rule::Quantity,
    };
    steps.push(Step {
        rule: first,
        form: Form::Tree(t.clone()),
    });
    let mut push = |rule, next: Tree, t: &mut Tree| {
        *t = next;
        steps.push(budget.step(rule, t)?);
        Ok::<_, DeriveError>(())
    };

    let mut centres = Vec::new();
    let next = place(&t, None, &mut centres).tidy(model);
    let centres = centres
        .into_iter()
        .map(|(b, def)| (b, def.tidy(model)))
        .collect::<Vec<_>>();
    if !centres.is_empty() {
        push(Rule::Element(centres), next, &mut t)?;
    }
    let next = t.map_sums(&mut |body, summand| match summand.expand(model)? {
        Expanded::Vector(v) => Ok(Tree::MassSum {
            body,
            summand: Box::new(Tree::Poly(v)),
        }),
        Expanded::Scalar(_) => unreachable!("a summand is a vector"),
    })?;
    push(Rule::Expand, next, &mut t)?;

    let split = |body: u32, summand: &Tree| -> Result<Split, DeriveError> {
        let Tree::Poly(p) = summand else {
            unreachable!("the summands are expanded")
        };
        bodies::split(
            &model.bodies[body as usize],
            p,
            &model.symbols,
            &model.limits.fresh(),
        )
    };
    let next = t.map_sums(&mut |body, summand| {
        let parts = split(body, summand)?
            .by_degree
            .into_iter()
            .filter(|p| !p.is_empty())
            .map(|p| Tree::MassSum {
                body,
                summand: Box::new(Tree::Poly(p)),
            })
            .collect();
        Ok(Tree::Parts(parts))
    })?;
    push(Rule::Degrees, next, &mut t)?;

    // Degrees 0 and 1: the body's mass at its centre, and Σ m r = 0.
    let (mut zeroth, mut first) = (false, false);
    let next = t.map_sums(&mut |body, summand| {
        let s = split(body, summand)?;
        if !s.by_degree[2].is_empty() {
            return Ok(Tree::MassSum {
                body,
                summand: Box::new(summand.clone()),
            });
        }
        Ok(if s.by_degree[0].is_empty() {
            first = true;
            Tree::Zero(Kind::Vector)
        } else {
            zeroth = true;
            Tree::Poly(s.reduced[0].clone())
        })
    })?;
    let next = drop_zero_parts(&next);
    push(Rule::LowDegrees { zeroth, first }, next, &mut t)?;

    // Degree 2: the second moments.
    let mut rules: Vec<MomentRule> = Vec::new();
    let mut any = false;
    let next = t.map_sums(&mut |body, summand| {
        any = true;
        let s = split(body, summand)?;
        for r in s.rules {
            if !rules.contains(&r) {
                rules.push(r);
            }
        }
        Ok(Tree::Poly(s.reduced[2].clone()))
    })?;
    if any {
        rules.sort();
        push(Rule::Moments(rules), drop_zero_parts(&next), &mut t)?;
    }

    let next = merge_parts(&t, &model.limits.fresh())?;
    if next != t {
        push(Rule::BodyParts, next, &mut t)?;
    }
    let mut frames = Vec::new();
    derivative_frames(&t, &mut frames);
    steps.push(Step {
        rule: Rule::Summed {
            derivatives: frames,
            recips: !derived.full.recips().is_empty() || has_recip(&t),
        },
        form: Form::Canonical(derived.full.clone()),
    });
    Ok(steps)
}

/// `t` with the element's position `j` in each body's summand written out; `body` is the body
/// whose summand `t` is part of.
fn place(t: &Tree, body: Option<u32>, centres: &mut Vec<(u32, Tree)>) -> Tree {
    match (t, body) {
        (Tree::MassSum { body, summand }, _) => Tree::MassSum {
            body: *body,
            summand: Box::new(place(summand, Some(*body), centres)),
        },
        (Tree::Composite(name, def), Some(b)) if name == "j" => {
            if !centres.iter().any(|(c, _)| *c == b) {
                centres.push((b, (**def).clone()));
            }
            (**def).clone()
        }
        _ => t.map_children(&mut |c| place(c, body, centres)),
    }
}

/// The frames of the derivatives still in `t`, in the order met.
fn derivative_frames(t: &Tree, frames: &mut Vec<FrameId>) {
    if let Tree::Deriv { frame, .. } = t {
        if !frames.contains(frame) {
            frames.push(*frame);
        }
    }
    for c in t.children() {
        derivative_frames(c, frames);
    }
}

fn has_recip(t: &Tree) -> bool {
    t.any(&|x| matches!(x, Tree::Recip(_)) || matches!(x, Tree::Poly(p) if !p.recips().is_empty()))
}

/// Each body's parts without those that vanished; a body with none left is zero.
fn drop_zero_parts(t: &Tree) -> Tree {
    match t {
        Tree::Parts(items) => {
            let kept: Vec<Tree> = items
                .iter()
                .filter(|x| !matches!(x, Tree::Zero(_)))
                .cloned()
                .collect();
            if kept.is_empty() {
                Tree::Zero(Kind::Vector)
            } else {
                Tree::Parts(kept)
            }
        }
        Tree::Sum(items) => {
            let kept: Vec<_> = items
                .iter()
                .map(|(q, x)| (*q, drop_zero_parts(x)))
                .filter(|(_, x)| !matches!(x, Tree::Zero(_)))
                .collect();
            super::tree::sum(kept, Kind::Vector)
        }
        other => other.map_children(&mut drop_zero_parts),
    }
}

/// Each body's reduced parts added into one canonical form (a body of one part stays as it is).
fn merge_parts(t: &Tree, limits: &Limits) -> Result<Tree, DeriveError> {
    Ok(match t {
        Tree::Parts(items)
            if items.len() > 1 && items.iter().all(|x| matches!(x, Tree::Poly(_))) =>
        {
            let mut acc = VPoly::zero();
            for x in items {
                if let Tree::Poly(p) = x {
                    acc.add_scaled(p, &Q::one(), limits)?;
                }
            }
            Tree::Poly(acc)
        }
        other => {
            let mut failed = None;
            let out = other.map_children(&mut |c| {
                merge_parts(c, limits).unwrap_or_else(|e| {
                    failed.get_or_insert(e);
                    c.clone()
                })
            });
            if let Some(e) = failed {
                return Err(e);
            }
            out
        }
    })
}

impl Tree {
    /// The tree with every sum over a body rewritten by `f(body, summand)`, the first error
    /// ending it.
    fn map_sums(
        &self,
        f: &mut dyn FnMut(u32, &Tree) -> Result<Tree, DeriveError>,
    ) -> Result<Tree, DeriveError> {
        if let Tree::MassSum { body, summand } = self {
            return f(*body, summand);
        }
        let mut failed = None;
        let out = self.map_children(&mut |c| {
            c.map_sums(f).unwrap_or_else(|e| {
                failed.get_or_insert(e);
                c.clone()
            })
        });
        failed.map_or(Ok(out), Err)
    }
}

/// The statement of a rule of the sums over bodies.
pub(super) fn describe(rule: &Rule, form: &Form, r: &Renderer<'_>) -> String {
    let symbols = r.symbols();
    let body = |b: u32| r.sum_over(&r.body_name(b)).trim_end().to_string();
    match rule {
        Rule::Tensor(frames) => {
            let u = symbols
                .probe
                .map_or_else(|| "u".to_string(), |p| r.letter(symbols.letter(p, 0)));
            let root = (0..symbols.frames.len() as u32)
                .map(FrameId)
                .find(|&f| symbols.frame(f).parent.is_none())
                .map_or_else(String::new, |f| symbols.frame(f).name.clone());
            let rates = frames.iter().map(|&f| {
                let rhs = r.signed_items(
                    [
                        (Q::one(), r.derivative(f, 1, &format!("X {u}"), false)),
                        (-Q::one(), format!("X {}", r.derivative(f, 1, &u, true))),
                    ]
                    .into_iter(),
                );
                format!(
                    ", ({}) {u} = {}",
                    r.derivative(f, 1, "X", true),
                    rhs.concat()
                )
            });
            format!(
                "the quantity, as the model writes it, a tensor X shown as X {u} for any vector {u} \
                 constant in frame {root}: (X + Y) {u} = X {u} + Y {u}{}, and \
                 inertia(B… about P) {u} = Σ_B m[j] (j − P) × ({u} × (j − P))",
                rates.collect::<String>()
            )
        }
        Rule::Element(centres) => {
            let each = centres.iter().map(|(b, def)| {
                format!("{} in {}", equation(r, &var("j"), def), r.inline(&body(*b)))
            });
            format!(
                "each body's element at its centre plus its position r from there: {}",
                each.collect::<Vec<_>>().join(", ")
            )
        }
        Rule::Expand => "each body's summand expanded (the engine's canonical form)".into(),
        Rule::Degrees => "each summand split by its degree in the element's position r and its \
                          local derivatives in the body's frame: Σ m[j] f = Σ m[j] f₀ + Σ m[j] f₁ \
                          + Σ m[j] f₂"
            .into(),
        Rule::LowDegrees { zeroth, first } => {
            let mut parts = Vec::new();
            if *zeroth {
                parts.push(
                    "degree 0: Σ m[j] f₀ = m_B f₀, the body's mass at its centre".to_string(),
                );
            }
            if *first {
                parts.push(
                    "degree 1 vanishes: Σ m[j] r = 0 about the centre, and Σ m[j] d̃r = Σ m[j] d̃²r = 0 \
                     as the centre is fixed in the body's frame"
                        .to_string(),
                );
            }
            parts.join("; ")
        }
        Rule::Moments(rules) => {
            let each = rules.iter().map(|rule| match rule {
                MomentRule::Second => "Σ m[j] r rᵀ = J = ½ tr(I) E − I",
                MomentRule::Rate => "Σ m[j] r d̃rᵀ = ½ d̃J − ½ [h×]",
                MomentRule::Spin => "Σ m[j] r × d̃r = h",
                MomentRule::SpinRate => "Σ m[j] r × d̃²r = d̃h",
            });
            format!(
                "degree 2, the second moments (each term flattened first, a × (b × c) = \
                 b (a · c) − c (a · b)): {}",
                each.collect::<Vec<_>>().join(", ")
            )
        }
        Rule::BodyParts => "each body's reduced parts added".into(),
        Rule::Summed {
            derivatives,
            recips,
        } => {
            let mut what = vec!["the bodies' parts added".to_string()];
            if !derivatives.is_empty() {
                let ds: Vec<String> = derivatives
                    .iter()
                    .map(|&f| r.derivative(f, 1, "", true))
                    .collect();
                what.push(format!(
                    "the derivatives {} of the reduced form carried out by the transport theorem",
                    ds.join(", ")
                ));
            }
            if *recips {
                what.push(
                    "the reciprocals of sums of masses normalized (μ (m_a + m_b + …) = 1)".into(),
                );
            }
            let n = match form {
                Form::Canonical(p) => p.len(),
                Form::Tree(_) => 0,
            };
            format!("{}, like terms collected: {n} terms", what.join(", "))
        }
        _ => unreachable!("only the rules of sums over bodies are described here"),
    }
}
