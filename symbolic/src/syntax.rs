//! The syntax tree of the model language: what the parser produces and the model lowers.
//!
//! Every node keeps the [`Span`] of its source so that an error found later (an unknown frame, a
//! type mismatch) can point at the place in the model that caused it.

use proc_macro2::Span;

/// A whole model file: its items in source order.
#[derive(Debug, Clone)]
pub struct ModelAst {
    /// The items, in the order they were written.
    pub items: Vec<Item>,
}

/// A name as written: an identifier, or (for frames only) an integer literal such as `0`.
#[derive(Debug, Clone)]
pub struct Name {
    /// The text of the name (`p_CO1`, `Omega`, `0`).
    pub text: String,
    /// Where it was written.
    pub span: Span,
}

/// One top-level item.
#[derive(Debug, Clone)]
pub enum Item {
    /// `frame A;` or `frame 1 in 0 turns w1;`
    Frame(FrameDecl),
    /// `vector p_CO1 fixed in 0;` or `vector p_O1M, p_O1j moves in 1;`
    Vector(VectorDecl),
    /// `scalar m, m_M;`
    Scalar(ScalarDecl),
    /// `tensor I_C moves in 0;` or `tensor I_1 fixed in 1;`: symmetric 3×3 tensors.
    Tensor(VectorDecl),
    /// `body L1 in 1 { mass m_1; at p_CO1 + p_O1G1; inertia I_1; }`
    Body(BodyDecl),
    /// `let p_CM = p_CO1 + p_O1M;`
    Let(LetDecl),
    /// `mode fixed { zero w1; fixed p_O1M; }`
    Mode(ModeDecl),
    /// `derive eq7 = dd[A](p_CM);`
    Derive(DeriveDecl),
    /// `printed "(7)" of eq7 in general = EXPR;`: a form as a paper prints it, to be audited.
    Printed(PrintedDecl),
    /// `gravity [0, 0, -9.81] in A;`
    Gravity(GravityDecl),
}

/// `frame NAME;` (a root), `frame NAME in PARENT turns OMEGA;`, or a frame joined to its parent
/// (`frame link1 in 0 revolute j1 { origin o_j1; axis a_j1; }`, `frame 0 in A planar;`).
#[derive(Debug, Clone)]
pub struct FrameDecl {
    /// Doc comment lines (`///`), trimmed.
    pub doc: Vec<String>,
    /// The frame's name.
    pub name: Name,
    /// The parent frame and the angular velocity of this frame relative to it (`None` for a frame
    /// that does not turn relative to its parent); `None` for a root.
    pub parent: Option<(Name, Option<Name>)>,
    /// The joint to the parent, for a frame of a jointed model.
    pub joint: Option<JointDecl>,
}

/// The kinds of joint (SPEC section 9).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// About an axis fixed in both frames: w = q̇ a.
    Revolute,
    /// Along an axis: the child's origin moves by q a.
    Prismatic,
    /// Rigidly joined.
    Fixed,
    /// A ball joint: the child turns freely, with the angular velocity `w_NAME` (in the common
    /// basis) and the orientation `R_NAME` relative to the parent as inputs.
    Spherical,
    /// A mobile base on the root's x-y plane: `base_x`, `base_y`, `base_yaw`.
    Planar,
    /// A base with six degrees of freedom.
    Floating,
    /// A base rigidly the root's, with the same origin.
    FixedBase,
}

/// A decimal number as written, read exactly.
#[derive(Debug, Clone)]
pub struct Number {
    /// Its exact value.
    pub value: crate::poly::Q,
    /// Where it was written.
    pub span: Span,
}

/// The joint of a frame to its parent: `revolute j1 { origin o; rpy [r, p, y]; axis a; }`.
#[derive(Debug, Clone)]
pub struct JointDecl {
    /// What kind of joint.
    pub kind: JointKind,
    /// The kind keyword's span.
    pub kind_span: Span,
    /// The joint's name (a base has none: its joints are `base_x`, `base_y`, `base_yaw`).
    pub name: Option<Name>,
    /// From the parent's origin to the child's, a vector fixed in the parent (zero if absent).
    pub origin: Option<Name>,
    /// The child's orientation relative to the parent at q = 0, roll, pitch, yaw (R = Rz Ry Rx).
    pub rpy: Option<[Number; 3]>,
    /// The axis, a vector fixed in the child (revolute and prismatic joints).
    pub axis: Option<Name>,
}

/// The numbers of a constant: `= [x, y, z]` or `= [[..], [..], [..]]` or `= x`.
#[derive(Debug, Clone)]
pub enum Constant {
    /// A scalar's value.
    Scalar(Number),
    /// A vector's components in its home frame.
    Vector([Number; 3]),
    /// A tensor's rows in its home frame.
    Tensor(Box<[[Number; 3]; 3]>),
}

/// `gravity [x, y, z] in F;`
#[derive(Debug, Clone)]
pub struct GravityDecl {
    /// The acceleration of gravity's components.
    pub value: [Number; 3],
    /// The frame they are in (the root).
    pub frame: Name,
    /// The item's span.
    pub span: Span,
}

/// How a declared vector behaves in its home frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// `fixed in F`: constant in F, no local derivative there.
    Fixed,
    /// `moves in F`: its local derivatives in F of every order are inputs.
    Moves,
}

/// `vector NAME, NAME... (fixed|moves) in FRAME;`
#[derive(Debug, Clone)]
pub struct VectorDecl {
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The declared names (one or more).
    pub names: Vec<Name>,
    /// Fixed or moving in the home frame.
    pub motion: Motion,
    /// The keyword's span (`fixed` / `moves`).
    pub motion_span: Span,
    /// The home frame.
    pub frame: Name,
    /// Its value, for a constant declared with one (`vector o_j1 = [0, 0, 0.1] fixed in 0;`).
    pub value: Option<Constant>,
}

/// `body NAME in FRAME { mass M; (at EXPR;)? (inertia T;)? (spin H;)? }`: a rigid body attached
/// to a frame, or one whose elements move in it (its inertia tensor moves there and `spin`
/// names its angular momentum relative to the frame).
#[derive(Debug, Clone)]
pub struct BodyDecl {
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The body's name.
    pub name: Name,
    /// The frame it is attached to.
    pub frame: Name,
    /// Its mass, a scalar symbol.
    pub mass: Name,
    /// Its centre of mass, from the model's reference point (the reference point if absent).
    pub at: Option<Expr>,
    /// Its inertia tensor about its centre, a tensor symbol at home in its frame (a point mass if
    /// absent).
    pub inertia: Option<Name>,
    /// The angular momentum of its elements relative to its frame, about its centre: a vector
    /// symbol that moves in its frame (only for a body whose elements move).
    pub spin: Option<Name>,
}

/// `scalar NAME, NAME...;` constant scalar symbols (masses).
#[derive(Debug, Clone)]
pub struct ScalarDecl {
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The declared names.
    pub names: Vec<Name>,
    /// Its value, for a constant declared with one (`scalar m_1 = 1.5;`).
    pub value: Option<Constant>,
}

/// `let NAME = EXPR;` a named composite, expanded in derivations and folded back for display.
#[derive(Debug, Clone)]
pub struct LetDecl {
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The composite's name.
    pub name: Name,
    /// Its definition.
    pub value: Expr,
}

/// `mode NAME { RULE; ... }`
#[derive(Debug, Clone)]
pub struct ModeDecl {
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The mode's name.
    pub name: Name,
    /// Its assumptions, in source order.
    pub rules: Vec<Rule>,
}

/// One assumption of a mode.
#[derive(Debug, Clone)]
pub enum Rule {
    /// `zero a, d1_b;`: each named symbol or derivative atom is identically zero (so are its
    /// higher derivatives).
    Zero(Vec<Name>),
    /// `fixed p, q;`: each named vector is fixed in its home frame.
    Fixed(Vec<Name>),
    /// `small a, b degree N;`: drop every term of degree N or more in the named symbols.
    Small {
        /// The small symbols.
        names: Vec<Name>,
        /// The degree at which terms are dropped.
        degree: u32,
        /// Where the degree was written.
        degree_span: Span,
    },
}

/// `derive NAME = EXPR;`
#[derive(Debug, Clone)]
pub struct DeriveDecl {
    /// Doc comment lines: the first one is the quantity's title.
    pub doc: Vec<String>,
    /// The equation's name (`eq7`).
    pub name: Name,
    /// The quantity to derive.
    pub value: Expr,
}

/// `printed LABEL of EQUATION in MODE = EXPR;` or
/// `printed LABEL of EQUATION in MODE ill_formed REASON (reading EXPR)?;`
///
/// A form of `EQUATION` under `MODE` as a paper prints it, mistakes included, for the audit to
/// compare with the derived one.
#[derive(Debug, Clone)]
pub struct PrintedDecl {
    /// Doc comment lines: where the form is printed, and every choice of the transcription.
    pub doc: Vec<String>,
    /// The paper's label, `"(7)"`: the string's value and where it was written.
    pub label: Name,
    /// The equation it is a form of.
    pub equation: Name,
    /// The mode it is a form under.
    pub mode: Name,
    /// The form.
    pub body: PrintedBody,
}

/// What a printed form is.
#[derive(Debug, Clone)]
pub enum PrintedBody {
    /// `= EXPR`: the form as printed.
    Form(Expr),
    /// `ill_formed REASON (reading EXPR)?`: a form that no expression states (a scalar crossed with
    /// a vector, an operator with no operand), and the nearest well-formed reading where one is
    /// clear.
    IllFormed {
        /// Why it is ill-formed, as written (the string's value).
        reason: String,
        /// The nearest well-formed reading, if there is a clear one.
        reading: Option<Expr>,
    },
}

/// An expression of the model language.
#[derive(Debug, Clone)]
pub struct Expr {
    /// What kind of expression.
    pub kind: ExprKind,
    /// The span of the whole expression.
    pub span: Span,
}

/// The kinds of expression.
#[derive(Debug, Clone)]
pub enum ExprKind {
    /// A symbol, composite or atom name (`p_CO1`, `p_CM`, `d1_p_O1M`).
    Name(Name),
    /// An integer literal.
    Int(i64),
    /// `-e`
    Neg(Box<Expr>),
    /// `a + b`
    Add(Box<Expr>, Box<Expr>),
    /// `a - b`
    Sub(Box<Expr>, Box<Expr>),
    /// `a * b` (at least one side a scalar)
    Mul(Box<Expr>, Box<Expr>),
    /// `a / n` with n an integer literal
    Div(Box<Expr>, Box<Expr>),
    /// `a ^ b`, the cross product
    Cross(Box<Expr>, Box<Expr>),
    /// `dot(a, b)`
    Dot(Box<Expr>, Box<Expr>),
    /// `sum j in (B1, B2) { e }`: the sum over the elements of the bodies, in which `j` is the
    /// element's position from the reference point and `m_j` its mass.
    Sum {
        /// The element's name (`j`).
        element: Name,
        /// The bodies summed over.
        bodies: Vec<Name>,
        /// The summand.
        body: Box<Expr>,
    },
    /// `mass(B1, B2)`: the bodies' total mass.
    Mass(Vec<Name>),
    /// `centre(B1, B2)`: the bodies' centre of mass, from the reference point.
    Centre(Vec<Name>),
    /// `inertia(B1, B2)` or `inertia(B1, B2 about P)`: the bodies' inertia tensor about the
    /// reference point, or about the point at `P` from it. A tensor-valued expression.
    Inertia {
        /// The bodies.
        bodies: Vec<Name>,
        /// The point it is about, from the reference point (the reference point itself if none).
        about: Option<Box<Expr>>,
    },
    /// `d[F](e)`, `dd[F](e)` or `d[F; n](e)`: the n-th local derivative in frame F
    Deriv {
        /// The frame the derivative is seen from.
        frame: Name,
        /// The order (1 or more).
        order: u32,
        /// The differentiated expression.
        expr: Box<Expr>,
    },
}
