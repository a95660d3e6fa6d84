//! Jointed models (SPEC section 9): frames joined by revolute, prismatic and fixed joints on a
//! planar, floating or fixed base, in joint coordinates.
//!
//! A jointed model is an ordinary model and three tables:
//! - **Desugaring** ([`desugar`]): each joint becomes what the engine already knows. A revolute
//!   joint J turns its frame with an angular velocity `w_J`; a prismatic one slides its frame's
//!   origin by a vector `s_J` that moves in the parent; a planar base turns with `w_base_yaw` and
//!   its origin has the velocity `v_base`; a floating base turns with `Omega` and has `base_v`.
//!   Every entry of `tau` is a vector equation of the model (`tau_J`: the moment about the
//!   joint's centre, or for a prismatic joint the force, of everything outboard; `tau_base_force`
//!   and `tau_base_moment`), so it is expanded, reduced over the bodies, shown, explained and
//!   snapshotted like any other.
//! - **Substitution** ([`Joints::substitute`]): after the expansion, each joint letter becomes its
//!   joint coordinates: w_J = q̇_J a_J, d̃w_J = q̈_J a_J, s_J = q_J a_J (and its rates), the base's
//!   w = ψ̇ e_z, v = ẋ e_x + ẏ e_y. The canonical form then holds the scalars q, q̇, q̈, and the
//!   modes act on them: `zero qd_J` zeroes the joint's rate and acceleration, `small qd_J`
//!   counts the degree in its rate.
//! - **Projection** ([`JointForms`]): `tau` is each entry's axis · its equation's form; the mass
//!   matrix is the coefficient of each acceleration in it, read exactly off the canonical form;
//!   the bias is the form with every acceleration zero.
//!
//! What turns these forms into numbers (the rotations from the joint angles) is
//! [`coordinates`].

pub mod coordinates;

use crate::error::ModelError;
use crate::mode::Mode;
use crate::model::{Error, Model};
use crate::poly::{smallvec, SFactor, SPoly, Term, VPoly, Q};
use crate::symbols::{FrameId, Letter, ScalarId, VectorId};
use crate::syntax::{Constant, FrameDecl, Item, JointKind, ModelAst, Name, Number};
use num_traits::{One, ToPrimitive, Zero};
use proc_macro2::Span;
use std::collections::{BTreeMap, BTreeSet};

/// How far a constant joint axis's length may be from 1: the rounding of an axis normalised and
/// written with a dozen digits or more, not an axis of another length.
const AXIS_TOLERANCE: f64 = 1e-9;

/// The bases a jointed model can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseKind {
    /// Rigidly the root's.
    Fixed,
    /// On the root's x-y plane: `base_x`, `base_y`, `base_yaw`.
    Planar,
    /// Six degrees of freedom: `base_R`, `base_v`, `dA_base_v`, `Omega`, `d0_Omega`.
    Floating,
}

/// One joint of the tree, by its child frame.
#[derive(Debug, Clone)]
pub struct Joint {
    /// The joint's name (`j1`).
    pub name: String,
    /// What kind of joint (never a base kind).
    pub kind: JointKind,
    /// The child frame it moves.
    pub child: FrameId,
    /// The parent frame.
    pub parent: FrameId,
    /// The origin vector (fixed in the parent), if any.
    pub origin: Option<VectorId>,
    /// The axis (fixed in the child), for revolute and prismatic joints.
    pub axis: Option<VectorId>,
    /// The child's orientation relative to the parent at q = 0, roll, pitch, yaw.
    pub rpy: [Q; 3],
    /// Its position, rate and acceleration (moving joints only).
    pub coordinates: Option<[ScalarId; 3]>,
}

/// What a generalised acceleration is, for the columns of the mass matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Acceleration {
    /// A scalar joint acceleration `qdd_J`.
    Scalar(ScalarId),
    /// A component of a vector acceleration in the common basis (the floating base's).
    Component(Letter, u8),
}

/// One entry of `tau`: a generalised force.
#[derive(Debug, Clone)]
pub struct Entry {
    /// What it is the force of (`base_x`, `j1`, `base_moment_z`).
    pub label: String,
    /// The vector equation it projects, `None` if nothing is outboard (the entry is zero).
    pub equation: Option<String>,
    /// The direction it is projected on: a joint's axis, or a unit vector of the common basis.
    pub axis: Letter,
    /// Its generalised acceleration.
    pub acceleration: Acceleration,
    /// The same acceleration before the substitution: the joint letter it is a part of and what
    /// that letter is per unit of it (d̃w_J: a_J; the planar base's d̃v: e_x for `base_x`).
    pub letter: (Letter, VPoly),
}

/// A jointed model's tables.
#[derive(Debug, Clone)]
pub struct Joints {
    /// The base.
    pub base: BaseKind,
    /// The base's frame (the root's one child).
    pub base_frame: FrameId,
    /// The joints below the base, in declaration order.
    pub joints: Vec<Joint>,
    /// The entries of `tau`, the base's first.
    pub entries: Vec<Entry>,
    /// Each joint letter and what it becomes in joint coordinates.
    pub substitutions: BTreeMap<Letter, VPoly>,
    /// The constants' values in their home frames.
    pub constants: Constants,
    /// The unit vectors e_x, e_y, e_z of the common basis.
    pub units: [VectorId; 3],
    /// The floating base's orientation input `base_R`, if floating.
    pub floating: bool,
}

/// The values of the constants of a model, in their home frames.
#[derive(Debug, Clone, Default)]
pub struct Constants {
    /// Vectors.
    pub vectors: BTreeMap<VectorId, [Q; 3]>,
    /// Scalars.
    pub scalars: BTreeMap<ScalarId, Q>,
    /// Tensors, as rows.
    pub tensors: BTreeMap<crate::symbols::TensorId, [[Q; 3]; 3]>,
}

/// What [`desugar`] leaves for [`resolve`]: the joints by name, before there are ids.
#[derive(Debug, Clone)]
pub struct Plan {
    base: BaseKind,
    base_frame: String,
    joints: Vec<PlannedJoint>,
    entries: Vec<(String, Option<String>, String, PlannedAcc)>,
}

#[derive(Debug, Clone)]
struct PlannedJoint {
    name: String,
    kind: JointKind,
    child: String,
    parent: String,
    origin: Option<Name>,
    axis: Option<Name>,
    rpy: [Q; 3],
}

#[derive(Debug, Clone)]
enum PlannedAcc {
    Scalar(String),
    Component(String, u8),
}

/// The names of a moving joint's coordinates.
pub fn coordinate_names(joint: &str) -> [String; 3] {
    [
        format!("q_{joint}"),
        format!("qd_{joint}"),
        format!("qdd_{joint}"),
    ]
}

fn numbers(values: &[Number; 3]) -> [Q; 3] {
    [values[0].value, values[1].value, values[2].value]
}

fn error(span: Span, message: impl Into<String>) -> ModelError {
    ModelError::new(span, message.into())
}

/// Rewrites a jointed model into the frames, symbols and equations the engine lowers, and plans
/// its tables; a model without joints is returned as it is, with no plan.
pub fn desugar(ast: &ModelAst) -> Result<(ModelAst, Option<Plan>), ModelError> {
    let frames: Vec<&FrameDecl> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Frame(f) => Some(f),
            _ => None,
        })
        .collect();
    let gravities: Vec<&crate::syntax::GravityDecl> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Gravity(g) => Some(g),
            _ => None,
        })
        .collect();
    if let [_, second, ..] = gravities[..] {
        return Err(error(second.span, "a second `gravity`: a model has one"));
    }
    let gravity = gravities.first().copied();
    if frames.iter().all(|f| f.joint.is_none()) {
        if let Some(g) = gravity {
            return Err(error(
                g.span,
                "`gravity` belongs to a jointed model: join the frames to their parents with joints",
            ));
        }
        return Ok((ast.clone(), None));
    }
    let Some(root) = frames.iter().find(|f| f.parent.is_none()) else {
        return Err(error(
            frames[0].name.span,
            "no root frame: every frame has a parent",
        ));
    };
    let root_name = root.name.text.clone();
    let mut base: Option<(BaseKind, String)> = None;
    let mut joints = Vec::new();
    // By name, for a model of thousands of frames.
    let frame_names: BTreeSet<&str> = frames.iter().map(|g| g.name.text.as_str()).collect();
    let mut joint_names: BTreeSet<String> = BTreeSet::new();
    for f in &frames {
        let Some((parent, _)) = &f.parent else {
            continue;
        };
        if !frame_names.contains(parent.text.as_str()) {
            let declared: Vec<&str> = frames.iter().map(|g| g.name.text.as_str()).collect();
            return Err(error(
                parent.span,
                format!(
                    "unknown frame `{}` (declared frames: {})",
                    parent.text,
                    declared.join(", ")
                ),
            ));
        }
        let Some(joint) = &f.joint else {
            return Err(error(
                f.name.span,
                format!(
                    "frame `{}` turns freely, but this is a jointed model: join it to `{}` with a joint (`revolute`, `prismatic`, `fixed`)",
                    f.name.text, parent.text
                ),
            ));
        };
        let kind = match joint.kind {
            JointKind::Planar => Some(BaseKind::Planar),
            JointKind::Floating => Some(BaseKind::Floating),
            JointKind::FixedBase => Some(BaseKind::Fixed),
            _ => None,
        };
        let on_root = parent.text == root_name;
        match (kind, on_root) {
            (Some(kind), true) => {
                if let Some((_, other)) = &base {
                    return Err(error(
                        f.name.span,
                        format!("a second base `{}`: `{other}` is the base already", f.name.text),
                    ));
                }
                base = Some((kind, f.name.text.clone()));
            }
            (Some(_), false) => {
                return Err(error(
                    joint.kind_span,
                    format!(
                        "a base joint joins the root `{root_name}` to the base: frame `{}` is in `{}`",
                        f.name.text, parent.text
                    ),
                ))
            }
            (None, true) => {
                return Err(error(
                    joint.kind_span,
                    format!(
                        "the root `{root_name}` holds the base: write `frame {} in {root_name} planar;` (or `floating`, `fixed`) and join the links to it",
                        f.name.text
                    ),
                ))
            }
            (None, false) => {
                let name = joint.name.clone().expect("a joint below the base has a name");
                if !joint_names.insert(name.text.clone())
                    || matches!(name.text.as_str(), "base_x" | "base_y" | "base_yaw")
                {
                    return Err(error(name.span, format!("duplicate joint `{}`", name.text)));
                }
                joints.push(PlannedJoint {
                    name: name.text,
                    kind: joint.kind,
                    child: f.name.text.clone(),
                    parent: parent.text.clone(),
                    origin: joint.origin.clone(),
                    axis: joint.axis.clone(),
                    rpy: joint.rpy.as_ref().map_or([Q::zero(); 3], numbers),
                });
            }
        }
    }
    let Some((base_kind, base_frame)) = base else {
        return Err(error(
            root.name.span,
            format!("a jointed model needs a base: `frame 0 in {root_name} planar;` (or `floating`, `fixed`)"),
        ));
    };
    if let Some(g) = gravity {
        if g.frame.text != root_name {
            return Err(error(
                g.frame.span,
                format!("gravity is given in the root frame `{root_name}`"),
            ));
        }
    }
    let mut items: Vec<Item> = Vec::with_capacity(ast.items.len());
    for item in &ast.items {
        match item {
            Item::Frame(f) => {
                let mut f = f.clone();
                if let (Some((parent, omega)), Some(joint)) = (&mut f.parent, &f.joint) {
                    let turns = match joint.kind {
                        JointKind::Revolute | JointKind::Spherical => {
                            Some(format!("w_{}", joint.name.as_ref().unwrap().text))
                        }
                        JointKind::Planar => Some("w_base_yaw".to_owned()),
                        JointKind::Floating => Some("Omega".to_owned()),
                        _ => None,
                    };
                    *omega = turns.map(|text| Name {
                        text,
                        span: joint.kind_span,
                    });
                    let _ = parent;
                }
                items.push(Item::Frame(f));
            }
            Item::Gravity(_) => {}
            other => items.push(other.clone()),
        }
    }
    // The generated declarations, as model text: the joint coordinates, the slides, the base's
    // velocity, the unit vectors, gravity, and one equation per entry of `tau`.
    let mut text = String::new();
    let mut entries = Vec::new();
    let unit = |c: usize| ["e_x", "e_y", "e_z"][c];
    text.push_str(&format!(
        "/// The unit vectors of the common basis (the root frame {root_name}).\n\
         vector e_x = [1, 0, 0] fixed in {root_name};\n\
         vector e_y = [0, 1, 0] fixed in {root_name};\n\
         vector e_z = [0, 0, 1] fixed in {root_name};\n"
    ));
    let coordinates = |text: &mut String, joint: &str, what: &str| {
        let [q, qd, qdd] = coordinate_names(joint);
        text.push_str(&format!(
            "/// The position of {what}.\nscalar {q};\n/// The rate of {what}.\nscalar {qd};\n/// The acceleration of {what}.\nscalar {qdd};\n"
        ));
    };
    let base_origin_acc = match base_kind {
        BaseKind::Fixed => String::new(),
        BaseKind::Planar => {
            for (joint, what) in [
                ("base_x", "the base along x"),
                ("base_y", "the base along y"),
                ("base_yaw", "the base about z (its yaw)"),
            ] {
                coordinates(&mut text, joint, what);
            }
            text.push_str(&format!(
                "/// The velocity of the base's origin O_B in {root_name}: qd_base_x e_x + qd_base_y e_y.\nvector v_base moves in {root_name};\n"
            ));
            format!("d[{root_name}](v_base) + ")
        }
        BaseKind::Floating => {
            text.push_str(&format!(
                "/// The velocity of the base's origin O_B in {root_name}.\nvector base_v moves in {root_name};\n"
            ));
            format!("d[{root_name}](base_v) + ")
        }
    };
    let gravity_term = match gravity {
        Some(g) => {
            let [x, y, z] = numbers(&g.value);
            text.push_str(&format!(
                "/// The acceleration of gravity.\nvector g = [{}, {}, {}] fixed in {root_name};\n",
                decimal_text(&x),
                decimal_text(&y),
                decimal_text(&z)
            ));
            " - g"
        }
        None => "",
    };
    for j in &joints {
        let what = format!("joint {}", j.name);
        match j.kind {
            JointKind::Revolute => coordinates(&mut text, &j.name, &what),
            JointKind::Prismatic => {
                coordinates(&mut text, &j.name, &what);
                text.push_str(&format!(
                    "/// The slide of joint {0}: q_{0} a_{0}, from its origin to frame {1}'s.\nvector s_{0} moves in {2};\n",
                    j.name, j.child, j.parent
                ));
            }
            _ => {}
        }
    }
    // Bodies by frame, and each frame's origin from O_B as a sum of names.
    let bodies: Vec<(String, String)> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Body(b) => Some((b.name.text.clone(), b.frame.text.clone())),
            _ => None,
        })
        .collect();
    let parent_of = |frame: &str| joints.iter().find(|j| j.child == frame);
    let below = |frame: &str, of: &str| {
        let mut f = frame.to_owned();
        loop {
            if f == of {
                return true;
            }
            match parent_of(&f) {
                Some(j) => f = j.parent.clone(),
                None => return false,
            }
        }
    };
    let origin_of = |frame: &str| {
        let mut parts = Vec::new();
        let mut f = frame.to_owned();
        while let Some(j) = parent_of(&f) {
            if j.kind == JointKind::Prismatic {
                parts.push(format!("s_{}", j.name));
            }
            if let Some(o) = &j.origin {
                parts.push(o.text.clone());
            }
            f = j.parent.clone();
        }
        parts.reverse();
        parts
    };
    let j = element_name(ast);
    let acc = format!("{base_origin_acc}dd[{root_name}]({j}){gravity_term}");
    let equation = |text: &mut String,
                    name: &str,
                    doc: &str,
                    outboard: &[String],
                    about: &[String],
                    moment: bool| {
        if outboard.is_empty() {
            return None;
        }
        let summand = if !moment {
            format!("m_{j} * ({acc})")
        } else if about.is_empty() {
            format!("{j} ^ (m_{j} * ({acc}))")
        } else {
            format!("({j} - ({})) ^ (m_{j} * ({acc}))", about.join(" + "))
        };
        text.push_str(&format!(
            "/// {doc}\nderive {name} = sum {j} in ({}) {{ {summand} }};\n",
            outboard.join(", ")
        ));
        Some(name.to_owned())
    };
    let all: Vec<String> = bodies.iter().map(|(b, _)| b.clone()).collect();
    match base_kind {
        BaseKind::Fixed => {}
        BaseKind::Planar | BaseKind::Floating => {
            let force = equation(
                &mut text,
                "tau_base_force",
                "The force on the whole robot: the rate of change of its momentum.",
                &all,
                &[],
                false,
            );
            let moment = equation(
                &mut text,
                "tau_base_moment",
                "The moment about the base's origin O_B on the whole robot.",
                &all,
                &[],
                true,
            );
            if base_kind == BaseKind::Planar {
                for (label, eq, c) in [
                    ("base_x", &force, 0),
                    ("base_y", &force, 1),
                    ("base_yaw", &moment, 2),
                ] {
                    entries.push((
                        label.to_owned(),
                        eq.clone(),
                        unit(c).to_owned(),
                        PlannedAcc::Scalar(format!("qdd_{label}")),
                    ));
                }
            } else {
                for c in 0..3u8 {
                    let l = format!("base_force_{}", ["x", "y", "z"][c as usize]);
                    entries.push((
                        l,
                        force.clone(),
                        unit(c as usize).to_owned(),
                        PlannedAcc::Component(format!("d{root_name}_base_v"), c),
                    ));
                }
                for c in 0..3u8 {
                    let l = format!("base_moment_{}", ["x", "y", "z"][c as usize]);
                    entries.push((
                        l,
                        moment.clone(),
                        unit(c as usize).to_owned(),
                        PlannedAcc::Component(format!("d{base_frame}_Omega"), c),
                    ));
                }
            }
        }
    }
    for j in &joints {
        if !matches!(
            j.kind,
            JointKind::Revolute | JointKind::Prismatic | JointKind::Spherical
        ) {
            continue;
        }
        let outboard: Vec<String> = bodies
            .iter()
            .filter(|(_, f)| below(f, &j.child))
            .map(|(b, _)| b.clone())
            .collect();
        let moment = j.kind != JointKind::Prismatic;
        let doc = if moment {
            format!(
                "The moment about joint {}'s centre on everything outboard of it.",
                j.name
            )
        } else {
            format!("The force on everything outboard of joint {}.", j.name)
        };
        let eq = equation(
            &mut text,
            &format!("tau_{}", j.name),
            &doc,
            &outboard,
            &origin_of(&j.child),
            moment,
        );
        if j.kind == JointKind::Spherical {
            // The moment's three components in the common basis, and the three of the angular
            // acceleration d̃w_J as the generalised accelerations.
            for (c, axis) in ["x", "y", "z"].iter().enumerate() {
                entries.push((
                    format!("{}_{axis}", j.name),
                    eq.clone(),
                    unit(c).to_owned(),
                    PlannedAcc::Component(format!("d{}_w_{}", j.child, j.name), c as u8),
                ));
            }
            continue;
        }
        let axis = j
            .axis
            .as_ref()
            .expect("a moving joint has an axis")
            .text
            .clone();
        entries.push((
            j.name.clone(),
            eq,
            axis,
            PlannedAcc::Scalar(format!("qdd_{}", j.name)),
        ));
    }
    let generated = crate::parse::parse_model(&text).map_err(|e| {
        error(
            Span::call_site(),
            format!("the joints' generated model is invalid: {e}"),
        )
    })?;
    reserved(ast, &generated)?;
    // Declarations first (before the user's bodies and equations use them), equations last.
    let (decls, derives): (Vec<Item>, Vec<Item>) = generated
        .items
        .into_iter()
        .partition(|i| !matches!(i, Item::Derive(_)));
    let first_use = items
        .iter()
        .position(|i| !matches!(i, Item::Frame(_)))
        .unwrap_or(items.len());
    items.splice(first_use..first_use, decls);
    items.extend(derives);
    Ok((
        ModelAst { items },
        Some(Plan {
            base: base_kind,
            base_frame,
            joints,
            entries,
        }),
    ))
}

/// The element of the sums over bodies that the joints' equations are written with: `j`, unless
/// the model names `j` or `m_j` itself (a URDF link `j` has the mass `m_j`), and then the first of
/// `j_1`, `j_2`, ... that the model leaves free with its mass `m_j_1`, `m_j_2`, .... The names the
/// joints generate (`q_J`, `s_J`, `e_x`, `g`, `v_base`, ...) are none of these.
fn element_name(ast: &ModelAst) -> String {
    let taken: BTreeSet<&str> = ast
        .items
        .iter()
        .flat_map(|item| match item {
            Item::Vector(v) | Item::Tensor(v) => v.names.iter().collect::<Vec<_>>(),
            Item::Scalar(v) => v.names.iter().collect(),
            Item::Let(l) => vec![&l.name],
            _ => Vec::new(),
        })
        .map(|n| n.text.as_str())
        .collect();
    let free =
        |e: &String| !taken.contains(e.as_str()) && !taken.contains(format!("m_{e}").as_str());
    std::iter::once("j".to_owned())
        .chain((1..).map(|n| format!("j_{n}")))
        .find(free)
        .expect("a model has finitely many names")
}

/// The names a jointed model generates are its own: a declaration or equation of the model
/// with one of them is an error at the model's name, saying what the name is for.
fn reserved(ast: &ModelAst, generated: &ModelAst) -> Result<(), ModelError> {
    let mut names: BTreeMap<String, String> = BTreeMap::new();
    for item in &generated.items {
        let (list, what): (Vec<&Name>, &str) = match item {
            Item::Vector(v) => (v.names.iter().collect(), "vector"),
            Item::Scalar(v) => (v.names.iter().collect(), "joint coordinate"),
            Item::Derive(d) => (vec![&d.name], "equation"),
            _ => continue,
        };
        for n in list {
            let doc = match item {
                Item::Vector(v) => v.doc.first().cloned(),
                Item::Scalar(v) => v.doc.first().cloned(),
                Item::Derive(d) => d.doc.first().cloned(),
                _ => None,
            }
            .unwrap_or_default();
            names.insert(n.text.clone(), format!("{what}: {doc}"));
        }
    }
    let clash = |n: &Name| -> Result<(), ModelError> {
        match names.get(&n.text) {
            Some(what) => Err(error(
                n.span,
                format!(
                    "`{}` is a name a jointed model gives itself (the {}): choose another",
                    n.text,
                    what.trim_end_matches('.')
                ),
            )),
            None => Ok(()),
        }
    };
    for item in &ast.items {
        match item {
            Item::Vector(v) | Item::Tensor(v) => v.names.iter().try_for_each(clash)?,
            Item::Scalar(v) => v.names.iter().try_for_each(clash)?,
            Item::Let(l) => clash(&l.name)?,
            Item::Derive(d) => clash(&d.name)?,
            _ => {}
        }
    }
    Ok(())
}

/// A number as model text.
fn decimal_text(q: &Q) -> String {
    if q.is_integer() {
        q.numer().to_string()
    } else {
        format!("{:?}", *q.numer() as f64 / *q.denom() as f64)
    }
}

/// The tables of a lowered jointed model: the plan's names resolved to ids, and the substitution
/// of each joint letter.
pub fn resolve(plan: Plan, model: &Model, constants: Constants) -> Result<Joints, ModelError> {
    let s = &model.symbols;
    let frame = |name: &str| s.frame_by_name(name).expect("a planned frame exists");
    let scalar = |name: &str| s.scalar_by_name(name).expect("a generated scalar exists");
    let vector = |name: &str| s.vector_by_name(name).expect("a generated vector exists");
    let units = [vector("e_x"), vector("e_y"), vector("e_z")];
    let unit = |c: usize| VPoly::letter(s.letter(units[c], 0));
    let scaled = |p: VPoly, by: ScalarId| -> VPoly {
        let mut out = VPoly::zero();
        for (t, q) in p.terms {
            let mut scalar = t.scalar.clone();
            scalar.push(SFactor::Sym(by));
            scalar.sort();
            out.terms.insert(
                Term {
                    scalar,
                    word: t.word,
                },
                q,
            );
        }
        out
    };
    let mut substitutions = BTreeMap::new();
    let mut joints = Vec::new();
    for j in plan.joints {
        let child = frame(&j.child);
        let look = |n: &Option<Name>,
                    home: FrameId,
                    what: &str|
         -> Result<Option<VectorId>, ModelError> {
            let Some(n) = n else { return Ok(None) };
            let Some(v) = s.vector_by_name(&n.text) else {
                return Err(error(
                    n.span,
                    format!(
                        "the {what} of joint `{}`, `{}`, is not a vector of the model",
                        j.name, n.text
                    ),
                ));
            };
            let sym = s.vector(v);
            if sym.home != home || sym.motion != crate::syntax::Motion::Fixed {
                return Err(error(
                    n.span,
                    format!(
                        "the {what} of joint `{}` must be a vector fixed in frame {}: declare `{}` `fixed in {}`",
                        j.name,
                        s.frame(home).name,
                        n.text,
                        s.frame(home).name
                    ),
                ));
            }
            Ok(Some(v))
        };
        let parent = frame(&j.parent);
        let origin = look(&j.origin, parent, "origin")?;
        let axis = look(&j.axis, child, "axis")?;
        let coordinates = matches!(j.kind, JointKind::Revolute | JointKind::Prismatic).then(|| {
            let [q, qd, qdd] = coordinate_names(&j.name);
            [scalar(&q), scalar(&qd), scalar(&qdd)]
        });
        if let (Some(a), Some(c)) = (axis, coordinates) {
            if let Some(value) = constants.vectors.get(&a) {
                if value.iter().all(|x| x.is_zero()) {
                    return Err(error(
                        j.axis.as_ref().unwrap().span,
                        format!("the axis of joint `{}` is zero", j.name),
                    ));
                }
                // The rotation about the axis and the slide along it are q a only for a unit a:
                // a longer axis turned the frame by no rotation at all.
                let length = value
                    .iter()
                    .map(|x| {
                        let (n, d) = (x.numer().to_f64(), x.denom().to_f64());
                        (n.unwrap_or(f64::NAN) / d.unwrap_or(f64::NAN)).powi(2)
                    })
                    .sum::<f64>()
                    .sqrt();
                if (length - 1.0).abs() > AXIS_TOLERANCE || length.is_nan() {
                    return Err(error(
                        j.axis.as_ref().unwrap().span,
                        format!(
                            "the axis of joint `{}` is not a unit vector (its length is {length}): \
                             write it divided by its length",
                            j.name
                        ),
                    ));
                }
            }
            let a = VPoly::letter(s.letter(a, 0));
            let moving = match j.kind {
                JointKind::Revolute => vector(&format!("w_{}", j.name)),
                _ => vector(&format!("s_{}", j.name)),
            };
            let orders: &[(u8, ScalarId)] = match j.kind {
                JointKind::Revolute => &[(0, c[1]), (1, c[2])],
                _ => &[(0, c[0]), (1, c[1]), (2, c[2])],
            };
            for &(order, by) in orders {
                substitutions.insert(s.letter(moving, order), scaled(a.clone(), by));
            }
        }
        joints.push(Joint {
            name: j.name,
            kind: j.kind,
            child,
            parent,
            origin,
            axis,
            rpy: j.rpy,
            coordinates,
        });
    }
    if plan.base == BaseKind::Planar {
        let c = |n: &str| coordinate_names(n).map(|x| scalar(&x));
        let (x, y, yaw) = (c("base_x"), c("base_y"), c("base_yaw"));
        let w = vector("w_base_yaw");
        substitutions.insert(s.letter(w, 0), scaled(unit(2), yaw[1]));
        substitutions.insert(s.letter(w, 1), scaled(unit(2), yaw[2]));
        let v = vector("v_base");
        for (order, rate) in [(0u8, 1usize), (1, 2)] {
            let mut p = scaled(unit(0), x[rate]);
            p.terms.extend(scaled(unit(1), y[rate]).terms);
            substitutions.insert(s.letter(v, order), p);
        }
    }
    let raw = |acc: &Acceleration| -> (Letter, VPoly) {
        match *acc {
            Acceleration::Component(l, c) => (l, unit(c as usize)),
            Acceleration::Scalar(q) => substitutions
                .iter()
                .find_map(|(l, p)| {
                    let mut coefficient = VPoly::zero();
                    for (t, x) in &p.terms {
                        if let Some(i) = t.scalar.iter().position(|f| *f == SFactor::Sym(q)) {
                            let mut scalar = t.scalar.clone();
                            scalar.remove(i);
                            coefficient.terms.insert(
                                Term {
                                    scalar,
                                    word: t.word.clone(),
                                },
                                *x,
                            );
                        }
                    }
                    (!coefficient.is_zero()).then_some((*l, coefficient))
                })
                .expect("every scalar acceleration is in a joint letter's substitution"),
        }
    };
    let mut entries = Vec::new();
    for (label, equation, axis, acc) in plan.entries {
        let acceleration = match acc {
            PlannedAcc::Scalar(n) => Acceleration::Scalar(scalar(&n)),
            PlannedAcc::Component(n, c) => {
                let l = match s.letter_by_name(&n) {
                    Some(Ok(l)) => l,
                    _ => unreachable!("a floating base's accelerations are letters"),
                };
                Acceleration::Component(l, c)
            }
        };
        entries.push(Entry {
            label,
            equation,
            axis: s.letter(vector(&axis), 0),
            letter: raw(&acceleration),
            acceleration,
        });
    }
    Ok(Joints {
        base: plan.base,
        base_frame: frame(&plan.base_frame),
        joints,
        entries,
        substitutions,
        constants,
        units,
        floating: plan.base == BaseKind::Floating,
    })
}

impl Joints {
    /// The rotation inputs, by index: a floating base's `base_R`, then each spherical joint's
    /// `R_J` (its child's orientation relative to the parent, after the origin's rpy), as rows.
    pub fn rotation_names(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.floating {
            out.push("base_R".to_owned());
        }
        for j in &self.joints {
            if j.kind == JointKind::Spherical {
                out.push(format!("R_{}", j.name));
            }
        }
        out
    }

    /// The form in joint coordinates: every joint letter replaced by what it is (q̇ a, ...). A
    /// joint letter the table does not hold (a derivative beyond the accelerations) is an error.
    pub fn substitute(&self, form: &VPoly, model: &Model) -> Result<VPoly, Error> {
        self.substitute_in(form, model, true)
    }

    /// The form with the table's letters replaced and every other letter kept, those of the same
    /// joints included: a table of one acceleration letter, whose coefficient may hold the
    /// joint's other letters (a prismatic joint's s_J in the lever arm of its own s̈_J).
    fn substitute_only(&self, form: &VPoly, model: &Model) -> Result<VPoly, Error> {
        self.substitute_in(form, model, false)
    }

    /// [`Joints::substitute`] (`every_joint_letter`: a letter of a joint's vector that the table
    /// lacks is an error) or [`Joints::substitute_only`].
    fn substitute_in(
        &self,
        form: &VPoly,
        model: &Model,
        every_joint_letter: bool,
    ) -> Result<VPoly, Error> {
        let joint_vectors: BTreeSet<VectorId> =
            self.substitutions.keys().map(|l| l.vector()).collect();
        let moving = |atom: Letter| {
            if every_joint_letter {
                joint_vectors.contains(&atom.vector())
            } else {
                self.substitutions.contains_key(&atom)
            }
        };
        let limits = &model.limits;
        let letter = |l: Letter| -> Result<Option<VPoly>, Error> {
            let (tensor, atom) = match l.application() {
                Some((t, v)) => (Some(t), v),
                None => (None, l),
            };
            if !moving(atom) {
                return Ok(None);
            }
            let Some(p) = self.substitutions.get(&atom) else {
                return Err(Error::Unsupported(format!(
                    "`{}` is a derivative of a joint's motion beyond its acceleration",
                    model.symbols.letter_name(atom)
                )));
            };
            let Some(t) = tensor else {
                return Ok(Some(p.clone()));
            };
            let mut out = VPoly::zero();
            for (term, q) in &p.terms {
                let [v] = term.word[..] else {
                    unreachable!("a substitution is of single letters")
                };
                let applied = Letter::applied(t, v).expect("an axis can carry a tensor");
                out.terms.insert(
                    Term {
                        scalar: term.scalar.clone(),
                        word: smallvec![applied],
                    },
                    *q,
                );
            }
            Ok(Some(out))
        };
        let mut out = crate::poly::VSum::default();
        for (term, q) in &form.terms {
            let touched = term
                .word
                .iter()
                .any(|l| moving(l.application().map_or(*l, |(_, v)| v)))
                || term.scalar.iter().any(|f| {
                    let mut ls = BTreeSet::new();
                    crate::poly::factor_letters(f, &mut ls);
                    ls.iter()
                        .any(|l| moving(l.application().map_or(*l, |(_, v)| v)))
                });
            if !touched {
                out.add_term(term, *q, limits)?;
                continue;
            }
            let as_poly = |l: Letter| -> Result<VPoly, Error> {
                Ok(letter(l)?.unwrap_or_else(|| VPoly::letter(l)))
            };
            let mut it = term.word.iter().rev();
            let mut v = as_poly(*it.next().expect("a term has a word"))?;
            for &l in it {
                v = as_poly(l)?.cross(&v, limits)?;
            }
            let mut s = SPoly::constant(*q);
            for f in &term.scalar {
                let factor = match *f {
                    SFactor::Dot(a, b) => as_poly(a)?.dot(&as_poly(b)?, limits)?,
                    SFactor::Triple(a, b, c) => {
                        as_poly(a)?.dot(&as_poly(b)?.cross(&as_poly(c)?, limits)?, limits)?
                    }
                    other => SPoly::factor(other),
                };
                s = s.mul(&factor, limits)?;
            }
            out.add(&v.scale(&s, limits)?, &Q::one(), limits)?;
        }
        Ok(out.finish())
    }

    /// The scalar acceleration symbols (each moving joint's `qdd`, the planar base's).
    pub fn scalar_accelerations(&self) -> BTreeSet<ScalarId> {
        self.entries
            .iter()
            .filter_map(|e| match e.acceleration {
                Acceleration::Scalar(s) => Some(s),
                Acceleration::Component(..) => None,
            })
            .collect()
    }

    /// The vector acceleration letters (a floating base's).
    pub fn vector_accelerations(&self) -> BTreeSet<Letter> {
        self.entries
            .iter()
            .filter_map(|e| match e.acceleration {
                Acceleration::Component(l, _) => Some(l),
                Acceleration::Scalar(_) => None,
            })
            .collect()
    }

    /// The terms of `form` without any acceleration: the bias part.
    pub fn without_accelerations(&self, form: &VPoly) -> VPoly {
        let scalars = self.scalar_accelerations();
        let letters = self.vector_accelerations();
        VPoly {
            terms: form
                .terms
                .iter()
                .filter(|(t, _)| !has_any(t, &scalars, &letters))
                .map(|(t, q)| (t.clone(), *q))
                .collect(),
        }
    }

    /// The coefficient of acceleration `acc` in `form` (which is affine in the accelerations):
    /// for a scalar, its terms with the factor taken out; for a component of a vector, the terms
    /// in that vector with it replaced by the unit vector.
    pub fn coefficient(
        &self,
        form: &VPoly,
        acc: Acceleration,
        model: &Model,
    ) -> Result<VPoly, Error> {
        match acc {
            Acceleration::Scalar(s) => {
                let mut out = VPoly::zero();
                for (t, q) in &form.terms {
                    if let Some(i) = t.scalar.iter().position(|f| *f == SFactor::Sym(s)) {
                        let mut scalar = t.scalar.clone();
                        scalar.remove(i);
                        out.terms.insert(
                            Term {
                                scalar,
                                word: t.word.clone(),
                            },
                            *q,
                        );
                    }
                }
                Ok(out)
            }
            Acceleration::Component(l, c) => {
                let unit = model.symbols.letter(self.units[c as usize], 0);
                let mut table = Joints {
                    substitutions: BTreeMap::new(),
                    ..self.clone()
                };
                table.substitutions.insert(l, VPoly::letter(unit));
                let only: VPoly = VPoly {
                    terms: form
                        .terms
                        .iter()
                        .filter(|(t, _)| has_any(t, &BTreeSet::new(), &BTreeSet::from([l])))
                        .map(|(t, q)| (t.clone(), *q))
                        .collect(),
                };
                table.substitute_only(&only, model)
            }
        }
    }
}

fn has_any(t: &Term, scalars: &BTreeSet<ScalarId>, letters: &BTreeSet<Letter>) -> bool {
    let atom = |l: &Letter| l.application().map_or(*l, |(_, v)| v);
    t.word.iter().any(|l| letters.contains(&atom(l)))
        || t.scalar.iter().any(|f| match f {
            SFactor::Sym(s) => scalars.contains(s),
            other => {
                let mut ls = BTreeSet::new();
                crate::poly::factor_letters(other, &mut ls);
                ls.iter().any(|l| letters.contains(&atom(l)))
            }
        })
}

/// The constants' values of a syntax tree, resolved to the lowered model's ids; a tensor that is
/// not symmetric is an error naming it.
pub fn constants(ast: &ModelAst, model: &Model) -> Result<Constants, ModelError> {
    let mut out = Constants::default();
    let s = &model.symbols;
    for item in &ast.items {
        match item {
            Item::Vector(v) => {
                if let Some(Constant::Vector(x)) = &v.value {
                    let id = s.vector_by_name(&v.names[0].text).expect("declared");
                    out.vectors.insert(id, numbers(x));
                }
            }
            Item::Scalar(d) => {
                if let Some(Constant::Scalar(x)) = &d.value {
                    out.scalars.insert(
                        s.scalar_by_name(&d.names[0].text).expect("declared"),
                        x.value,
                    );
                }
            }
            Item::Tensor(t) => {
                if let Some(Constant::Tensor(rows)) = &t.value {
                    let m = [numbers(&rows[0]), numbers(&rows[1]), numbers(&rows[2])];
                    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
                        if m[i][j] != m[j][i] {
                            return Err(error(
                                rows[i][j].span,
                                format!(
                                    "the tensor `{}` is not symmetric: entry ({}, {}) differs from ({}, {})",
                                    t.names[0].text,
                                    i + 1,
                                    j + 1,
                                    j + 1,
                                    i + 1
                                ),
                            ));
                        }
                    }
                    out.tensors
                        .insert(s.tensor_by_name(&t.names[0].text).expect("declared"), m);
                }
            }
            _ => {}
        }
    }
    Ok(out)
}

/// The `tau`, `mass_matrix` and `bias` of a jointed model under one mode, as forms: each entry's
/// axis and the vector form it projects.
#[derive(Debug, Clone)]
pub struct JointForms {
    /// The mode.
    pub mode: String,
    /// Each entry of `tau`: its axis and its form (zero where nothing is outboard).
    pub tau: Vec<(Letter, VPoly)>,
    /// Each entry of `bias`: `tau` with every acceleration zero.
    pub bias: Vec<(Letter, VPoly)>,
    /// The upper triangle of the mass matrix, row by row: entry (i, j) for j >= i, the coefficient
    /// of acceleration j in entry i. The lower triangle is its mirror: symmetric by construction.
    pub mass_matrix: Vec<Vec<(Letter, VPoly)>>,
}

impl JointForms {
    /// Every form, for the inputs they take together.
    pub fn forms(&self) -> Vec<&VPoly> {
        let mut out: Vec<&VPoly> = self.tau.iter().map(|(_, f)| f).collect();
        out.extend(self.bias.iter().map(|(_, f)| f));
        out.extend(self.mass_matrix.iter().flatten().map(|(_, f)| f));
        out
    }

    /// The axes the forms are projected on.
    pub fn axes(&self) -> Vec<Letter> {
        self.tau.iter().map(|(a, _)| *a).collect()
    }
}

/// Each joint equation's expansion (`raw`) and that expansion in joint coordinates (`full`,
/// what [`Model::derive`] applies a mode to), each computed the first time a mode asks for it:
/// neither depends on the mode, so [`Model::joint_forms_by_mode`] expands each equation once
/// where a mode at a time expanded it once a mode (and once more for the mass matrix).
#[derive(Default)]
struct JointExpansions {
    raw: BTreeMap<String, VPoly>,
    full: BTreeMap<String, VPoly>,
}

impl JointExpansions {
    fn raw(&mut self, model: &Model, eq: &str) -> Result<&VPoly, Error> {
        if !self.raw.contains_key(eq) {
            let expanded = model.expand(model.equation(eq)?.expr)?;
            self.raw.insert(eq.to_owned(), expanded);
        }
        Ok(&self.raw[eq])
    }

    fn full(&mut self, model: &Model, eq: &str) -> Result<&VPoly, Error> {
        if !self.full.contains_key(eq) {
            let raw = self.raw(model, eq)?.clone();
            let full = model.joints()?.substitute(&raw, model)?;
            self.full.insert(eq.to_owned(), full);
        }
        Ok(&self.full[eq])
    }
}

impl Model {
    /// The joint tables of a jointed model; an error for a model without joints.
    pub fn joints(&self) -> Result<&Joints, Error> {
        self.joints.as_ref().ok_or_else(|| {
            Error::Unsupported(
                "this model has no joints: `tau`, `mass_matrix` and `bias` belong to a jointed model (SPEC section 9)".into(),
            )
        })
    }

    /// Whether `name` is one of a jointed model's joint-space quantities.
    pub fn is_joint_space(&self, name: &str) -> bool {
        self.joints.is_some() && matches!(name, "tau" | "mass_matrix" | "bias")
    }

    /// `tau`, `mass_matrix` and `bias` under `mode`, from one expansion of each entry's equation.
    pub fn joint_forms(&self, mode: &str) -> Result<JointForms, Error> {
        self.joint_forms_with(mode, &mut JointExpansions::default())
    }

    /// `tau`, `mass_matrix` and `bias` of every mode, in the model's order, as the kernels take
    /// them: for each mode [`Model::joint_letter_forms`] where the mode can be said of the joint
    /// letters, else [`Model::joint_forms`]. Each equation is expanded once for all the modes
    /// (the expansion, and its substitution into joint coordinates, do not depend on the mode).
    pub fn joint_forms_by_mode(&self) -> Result<Vec<JointForms>, Error> {
        self.every_mode(|m, expansions| {
            match self.joint_letter_forms_with(&m.name, expansions)? {
                Some(forms) => Ok(forms),
                None => self.joint_forms_with(&m.name, expansions),
            }
        })
    }

    /// [`Model::joint_forms`] of every mode, in the model's order, each equation expanded and
    /// substituted once for all of them.
    pub fn joint_forms_of_every_mode(&self) -> Result<Vec<JointForms>, Error> {
        self.every_mode(|m, expansions| self.joint_forms_with(&m.name, expansions))
    }

    /// `forms` of every mode, in the model's order, sharing one [`JointExpansions`].
    fn every_mode(
        &self,
        mut forms: impl FnMut(&Mode, &mut JointExpansions) -> Result<JointForms, Error>,
    ) -> Result<Vec<JointForms>, Error> {
        let mut expansions = JointExpansions::default();
        self.modes
            .iter()
            .map(|m| forms(m, &mut expansions))
            .collect()
    }

    fn joint_forms_with(
        &self,
        mode: &str,
        expansions: &mut JointExpansions,
    ) -> Result<JointForms, Error> {
        let joints = self.joints()?;
        let m = self.mode(mode)?;
        let mut derived: BTreeMap<&str, VPoly> = BTreeMap::new();
        for e in &joints.entries {
            if let Some(eq) = &e.equation {
                if !derived.contains_key(eq.as_str()) {
                    // `derive(eq, mode)`'s form: the mode applied to the full expansion.
                    derived.insert(eq, m.apply(expansions.full(self, eq)?).kept);
                }
            }
        }
        let form_of = |e: &Entry| {
            e.equation
                .as_ref()
                .map_or_else(VPoly::zero, |q| derived[q.as_str()].clone())
        };
        let tau: Vec<(Letter, VPoly)> = joints
            .entries
            .iter()
            .map(|e| (e.axis, form_of(e)))
            .collect();
        let bias = tau
            .iter()
            .map(|(a, f)| (*a, joints.without_accelerations(f)))
            .collect();
        // The mass matrix is the same in every mode, since the modes act on rates: it is read off
        // the general form, where no mode has zeroed an acceleration.
        let general: Vec<VPoly> = if mode == "general" {
            tau.iter().map(|(_, f)| f.clone()).collect()
        } else {
            let general_mode = self.mode("general")?;
            let mut general: BTreeMap<&str, VPoly> = BTreeMap::new();
            for eq in derived.keys() {
                general.insert(eq, general_mode.apply(expansions.full(self, eq)?).kept);
            }
            joints
                .entries
                .iter()
                .map(|e| {
                    e.equation
                        .as_ref()
                        .map_or_else(VPoly::zero, |q| general[q.as_str()].clone())
                })
                .collect()
        };
        let mut mass_matrix = Vec::with_capacity(tau.len());
        for (i, ((a, _), f)) in tau.iter().zip(&general).enumerate() {
            let mut row = Vec::with_capacity(tau.len() - i);
            for e in &joints.entries[i..] {
                row.push((*a, joints.coefficient(f, e.acceleration, self)?));
            }
            mass_matrix.push(row);
        }
        Ok(JointForms {
            mode: mode.to_owned(),
            tau,
            bias,
            mass_matrix,
        })
    }
}

impl Joints {
    /// A mode on joint coordinates as a mode on the joint letters, so that it can act on a form
    /// before the substitution: zeroing every scalar of a letter's substitution zeroes the
    /// letter, and a small scalar that is one letter's whole substitution (q̇_J of w_J = q̇_J a_J)
    /// makes that letter small. `None` where that cannot be said of letters (a planar base's
    /// x zeroed without its y).
    pub fn letter_mode(&self, mode: &Mode) -> Option<Mode> {
        let mut out = Mode {
            zero_scalars: BTreeSet::new(),
            truncations: Vec::new(),
            ..mode.clone()
        };
        let joint_scalars: BTreeSet<ScalarId> = self
            .substitutions
            .values()
            .flat_map(|p| p.scalar_symbols())
            .collect();
        for s in &mode.zero_scalars {
            if !joint_scalars.contains(s) {
                out.zero_scalars.insert(*s);
            }
        }
        let mut zeroed: BTreeMap<VectorId, Vec<(u8, bool)>> = BTreeMap::new();
        for (l, p) in &self.substitutions {
            let all = p.terms.keys().all(|t| {
                t.scalar
                    .iter()
                    .any(|f| matches!(f, SFactor::Sym(s) if mode.zero_scalars.contains(s)))
            });
            let any = p.terms.keys().any(|t| {
                t.scalar
                    .iter()
                    .any(|f| matches!(f, SFactor::Sym(s) if mode.zero_scalars.contains(s)))
            });
            if any && !all {
                return None;
            }
            zeroed.entry(l.vector()).or_default().push((l.order(), all));
        }
        for (v, mut orders) in zeroed {
            orders.sort();
            // Zero from the first zeroed order on, and every order after it zeroed too.
            if let Some(i) = orders.iter().position(|&(_, z)| z) {
                if orders[i..].iter().any(|&(_, z)| !z) {
                    return None;
                }
                let from = out.zero_from.entry(v).or_insert(orders[i].0);
                *from = (*from).min(orders[i].0);
            }
        }
        for tr in &mode.truncations {
            let mut t = crate::mode::Truncation {
                scalars: BTreeSet::new(),
                ..tr.clone()
            };
            for s in &tr.scalars {
                if !joint_scalars.contains(s) {
                    t.scalars.insert(*s);
                    continue;
                }
                let mut found = false;
                for (l, p) in &self.substitutions {
                    let mentions = p.scalar_symbols().contains(s);
                    if !mentions {
                        continue;
                    }
                    let whole =
                        p.len() == 1 && p.terms.keys().all(|t| t.scalar == [SFactor::Sym(*s)]);
                    if !whole {
                        return None;
                    }
                    t.letters.insert(*l);
                    found = true;
                }
                if !found {
                    return None;
                }
            }
            out.truncations.push(t);
        }
        Some(out)
    }

    /// The terms of a form before the substitution without any acceleration letter.
    fn without_acceleration_letters(&self, form: &VPoly) -> VPoly {
        let letters: BTreeSet<Letter> = self.entries.iter().map(|e| e.letter.0).collect();
        VPoly {
            terms: form
                .terms
                .iter()
                .filter(|(t, _)| !has_any(t, &BTreeSet::new(), &letters))
                .map(|(t, q)| (t.clone(), *q))
                .collect(),
        }
    }

    /// The coefficient of an entry's acceleration in a form before the substitution: the terms
    /// in its letter, the letter replaced by what it is per unit of the acceleration.
    fn letter_coefficient(
        &self,
        form: &VPoly,
        entry: &Entry,
        model: &Model,
    ) -> Result<VPoly, Error> {
        let (l, per_unit) = &entry.letter;
        let only = VPoly {
            terms: form
                .terms
                .iter()
                .filter(|(t, _)| has_any(t, &BTreeSet::new(), &BTreeSet::from([*l])))
                .map(|(t, q)| (t.clone(), *q))
                .collect(),
        };
        let mut table = Joints {
            substitutions: BTreeMap::new(),
            ..self.clone()
        };
        table.substitutions.insert(*l, per_unit.clone());
        table.substitute_only(&only, model)
    }
}

impl Model {
    /// `tau`, `mass_matrix` and `bias` under `mode` before the substitution, in the joint letters
    /// (w_J, d̃w_J, s_J, ...), for the kernels, which compute those letters from the joint
    /// coordinates once each: the same values as [`Model::joint_forms`], from forms in which the
    /// angular velocities are still the sums the expansion collected. `None` where the mode
    /// cannot be said of the letters ([`Joints::letter_mode`]).
    pub fn joint_letter_forms(&self, mode: &str) -> Result<Option<JointForms>, Error> {
        self.joint_letter_forms_with(mode, &mut JointExpansions::default())
    }

    fn joint_letter_forms_with(
        &self,
        mode: &str,
        expansions: &mut JointExpansions,
    ) -> Result<Option<JointForms>, Error> {
        let joints = self.joints()?;
        let m = self.mode(mode)?;
        let (Some(letter_mode), Some(general)) =
            (joints.letter_mode(m), joints.letter_mode(&Mode::general()))
        else {
            return Ok(None);
        };
        let mut raw: BTreeMap<&str, VPoly> = BTreeMap::new();
        for e in &joints.entries {
            if let Some(eq) = &e.equation {
                if !raw.contains_key(eq.as_str()) {
                    raw.insert(eq, expansions.raw(self, eq)?.clone());
                }
            }
        }
        let form_of = |e: &Entry, mode: &Mode| {
            e.equation
                .as_ref()
                .map_or_else(VPoly::zero, |q| mode.apply(&raw[q.as_str()]).kept)
        };
        let tau: Vec<(Letter, VPoly)> = joints
            .entries
            .iter()
            .map(|e| (e.axis, form_of(e, &letter_mode)))
            .collect();
        let bias = tau
            .iter()
            .map(|(a, f)| (*a, joints.without_acceleration_letters(f)))
            .collect();
        let mut mass_matrix = Vec::with_capacity(tau.len());
        for (i, e) in joints.entries.iter().enumerate() {
            let f = form_of(e, &general);
            let mut row = Vec::with_capacity(tau.len() - i);
            for other in &joints.entries[i..] {
                row.push((e.axis, joints.letter_coefficient(&f, other, self)?));
            }
            mass_matrix.push(row);
        }
        Ok(Some(JointForms {
            mode: mode.to_owned(),
            tau,
            bias,
            mass_matrix,
        }))
    }
}

/// Whether a scalar name is a joint rate `qd_J` of the model, and its acceleration's name.
pub fn acceleration_of(rate: &str) -> Option<String> {
    rate.strip_prefix("qd_").map(|j| format!("qdd_{j}"))
}
