//! Tensor-valued expressions: a tensor atom, `inertia(B… about P)`, their sums, scalar multiples
//! and local derivatives, lowered by what they do to a vector.
//!
//! A tensor-valued expression X is never a node of the arena. It is lowered applied to a vector
//! expression v, as the vector expression X v, by the rules
//!
//! - T v for a tensor atom T (an [`Node::Apply`](crate::arena::Node::Apply));
//! - Σ_B Σⱼ mⱼ (pⱼ − P) × (v × (pⱼ − P)) for `inertia(B… about P)`, which the mass sums reduce to
//!   the bodies' tensors and their parallel-axis terms;
//! - (X + Y) v = X v + Y v and (s X) v = s (X v);
//! - (d̃F X) v = d̃F (X v) − X (d̃F v), the product rule read backwards, so that a derivative of
//!   any order, in any frame, of any tensor-valued expression is exact.
//!
//! `T * v` in the model applies one to a vector; `derive NAME = X;` of a tensor-valued X derives
//! X u for the model's probe u, a vector constant in the root frame ([`Shape::Tensor`]): the
//! tensor's columns are X u at u = e₁, e₂, e₃.

use super::{Binding, Lowering, Shape};
use crate::arena::{ExprId, Kind};
use crate::error::ModelError;
use crate::poly::Q;
use crate::symbols::{FrameId, TensorLetter, VectorId, VectorSym};
use crate::syntax::{self, ExprKind, Motion, Name};

/// How many tensor-valued `let`s may be lowered inside one another: each is lowered again where it
/// is applied, recursively.
const MAX_TENSOR_LETS: usize = 256;

impl Lowering {
    /// What an expression is, without lowering it: a tensor-valued expression is one that has a
    /// tensor in it that no vector is applied to.
    pub(super) fn shape(&self, e: &syntax::Expr) -> Shape {
        match &e.kind {
            ExprKind::Name(n) => match self.bindings.get(&n.text) {
                Some(Binding::Tensor(_) | Binding::TensorLet(_)) => Shape::Tensor,
                Some(Binding::Scalar(_)) => Shape::Scalar,
                Some(Binding::Composite(id)) => match self.arena.kind(*id) {
                    Kind::Vector => Shape::Vector,
                    Kind::Scalar => Shape::Scalar,
                },
                None if self.symbols.tensor_letter_by_name(&n.text).is_some() => Shape::Tensor,
                // Atoms, and names lowering reports as unknown.
                None => Shape::Vector,
            },
            ExprKind::Int(_) | ExprKind::Dot(..) | ExprKind::Mass(_) => Shape::Scalar,
            ExprKind::Cross(..) | ExprKind::Centre(_) | ExprKind::Sum { .. } => Shape::Vector,
            ExprKind::Inertia { .. } => Shape::Tensor,
            ExprKind::Neg(a) | ExprKind::Div(a, _) | ExprKind::Deriv { expr: a, .. } => {
                self.shape(a)
            }
            ExprKind::Add(a, b) | ExprKind::Sub(a, b) => match (self.shape(a), self.shape(b)) {
                (Shape::Tensor, _) | (_, Shape::Tensor) => Shape::Tensor,
                (a, _) => a,
            },
            ExprKind::Mul(a, b) => match (self.shape(a), self.shape(b)) {
                (Shape::Tensor, Shape::Vector) | (Shape::Vector, Shape::Tensor) => Shape::Vector,
                (Shape::Tensor, _) | (_, Shape::Tensor) => Shape::Tensor,
                (Shape::Vector, _) | (_, Shape::Vector) => Shape::Vector,
                (Shape::Scalar, Shape::Scalar) => Shape::Scalar,
            },
        }
    }

    /// The probe of the model's tensor-valued quantities, declared the first time one is.
    pub(super) fn probe(&mut self) -> VectorId {
        if let Some(p) = self.symbols.probe {
            return p;
        }
        let id = VectorId(self.symbols.vectors.len() as u32);
        self.symbols.vectors.push(VectorSym {
            name: "u".into(),
            doc: vec!["any vector, constant in the root frame: a tensor X is shown as X u".into()],
            home: FrameId(self.root_frame()),
            motion: Motion::Fixed,
            angular: false,
        });
        self.symbols.probe = Some(id);
        id
    }

    fn root_frame(&self) -> u32 {
        self.symbols
            .frames
            .iter()
            .position(|f| f.parent.is_none())
            .expect("lowering checked the frames first: there is a root") as u32
    }

    /// `T * v` of the model: the tensor-valued `tensor` applied to the vector expression `arg`.
    pub(super) fn applied(
        &mut self,
        tensor: &syntax::Expr,
        arg: &syntax::Expr,
        order: u32,
    ) -> Result<ExprId, ModelError> {
        let v = self.expr(arg, order)?;
        if self.arena.kind(v) != Kind::Vector {
            return Err(ModelError::new(
                arg.span,
                "a tensor applies to a vector, this is a scalar",
            ));
        }
        self.tensor_expr(tensor, v, order)
    }

    /// The tensor-valued expression `e` applied to the vector expression `arg`, as a vector
    /// expression; `order` is the derivative order around it.
    pub(super) fn tensor_expr(
        &mut self,
        e: &syntax::Expr,
        arg: ExprId,
        order: u32,
    ) -> Result<ExprId, ModelError> {
        let id = self.tensor_expr_node(e, arg, order)?;
        self.bounded(id, e.span)
    }

    fn tensor_expr_node(
        &mut self,
        e: &syntax::Expr,
        arg: ExprId,
        order: u32,
    ) -> Result<ExprId, ModelError> {
        let kind_err = |k: crate::arena::KindError| ModelError::new(e.span, k.0);
        Ok(match &e.kind {
            ExprKind::Name(n) => match self.bindings.get(&n.text) {
                Some(Binding::Tensor(id)) => {
                    let t = TensorLetter::new(crate::symbols::TensorId(*id), 0);
                    self.apply_atom(n, t, arg, order)?
                }
                Some(&Binding::TensorLet(i)) => self.tensor_let(n, i, arg, order)?,
                _ => match self.symbols.tensor_letter_by_name(&n.text) {
                    Some(Ok(t)) => self.apply_atom(n, t, arg, order)?,
                    Some(Err(t)) => {
                        let sym = self.symbols.tensor(t);
                        return Err(ModelError::new(
                            n.span,
                            format!(
                                "`{}` is fixed in frame {}: it has no local derivative there",
                                sym.name,
                                self.symbols.frame(sym.home).name
                            ),
                        ));
                    }
                    None => return Err(self.not_a_tensor(e)),
                },
            },
            ExprKind::Inertia { bodies, about } => self.inertia(e, bodies, about, arg, order)?,
            ExprKind::Neg(a) => {
                let a = self.tensor_expr(a, arg, order)?;
                let minus = self.arena.constant(Q::from(-1));
                self.arena.mul(minus, a).map_err(kind_err)?
            }
            ExprKind::Add(a, b) | ExprKind::Sub(a, b) => {
                for side in [a, b] {
                    if self.shape(side) != Shape::Tensor {
                        return Err(ModelError::new(
                            side.span,
                            "a tensor can only be added to a tensor: this is not one",
                        ));
                    }
                }
                let a = self.tensor_expr(a, arg, order)?;
                let mut b = self.tensor_expr(b, arg, order)?;
                if matches!(e.kind, ExprKind::Sub(..)) {
                    let minus = self.arena.constant(Q::from(-1));
                    b = self.arena.mul(minus, b).map_err(kind_err)?;
                }
                self.arena.sum(vec![a, b]).map_err(kind_err)?
            }
            ExprKind::Mul(a, b) => {
                let (t, s) = match (self.shape(a), self.shape(b)) {
                    (Shape::Tensor, Shape::Scalar) => (a, b),
                    (Shape::Scalar, Shape::Tensor) => (b, a),
                    _ => {
                        return Err(ModelError::new(
                            e.span,
                            "the product of two tensors is not supported: a tensor is scaled by a scalar or applied to a vector",
                        ))
                    }
                };
                let s = self.expr(s, order)?;
                let x = self.tensor_expr(t, arg, order)?;
                self.arena.mul(s, x).map_err(kind_err)?
            }
            ExprKind::Div(a, b) => {
                let inv = self.reciprocal(b)?;
                let x = self.tensor_expr(a, arg, order)?;
                self.arena.mul(inv, x).map_err(kind_err)?
            }
            ExprKind::Deriv {
                frame,
                order: n,
                expr,
            } => {
                let (f, _) = self.derivative_frame(e, frame, order, *n)?;
                self.tensor_derivative(expr, f, *n, arg, order)?
            }
            _ => return Err(self.not_a_tensor(e)),
        })
    }

    /// The tensor-valued `let` with index `i`, named by `n`, applied to `arg`: outside a sum over
    /// bodies lowered once for each argument and order, since `let`s built on each other are used
    /// many times over, and at most [`MAX_TENSOR_LETS`] of them inside one another. Inside a sum
    /// it is lowered at each use: there its names may mean the element of the body at hand (the
    /// `j` and `m_j` of `sum j in (…)`), and what a sum does not allow (`inertia`, another sum)
    /// must be found, so a lowering from outside the sum, or for another body, is not reused.
    fn tensor_let(
        &mut self,
        n: &Name,
        i: usize,
        arg: ExprId,
        order: u32,
    ) -> Result<ExprId, ModelError> {
        let memo = !self.in_sum;
        if let Some(&id) = self.tensor_memo.get(&(i, arg, order)).filter(|_| memo) {
            return Ok(id);
        }
        if self.tensor_let_depth == MAX_TENSOR_LETS {
            return Err(ModelError::new(
                n.span,
                format!(
                    "tensor `let`s nested too deeply (limit {MAX_TENSOR_LETS}, one inside another) at `{}`: write it with fewer `let`s built on each other",
                    n.text
                ),
            ));
        }
        let value = self.tensor_lets[i].clone();
        self.tensor_let_depth += 1;
        let id = self.tensor_expr(&value, arg, order);
        self.tensor_let_depth -= 1;
        let id = id?;
        if memo {
            self.tensor_memo.insert((i, arg, order), id);
        }
        Ok(id)
    }

    /// (d̃F)ⁿ X applied to `arg`: d̃F((d̃F)ⁿ⁻¹ X v) − (d̃F)ⁿ⁻¹ X (d̃F v).
    fn tensor_derivative(
        &mut self,
        x: &syntax::Expr,
        frame: FrameId,
        n: u32,
        arg: ExprId,
        order: u32,
    ) -> Result<ExprId, ModelError> {
        if n == 0 {
            return self.tensor_expr(x, arg, order);
        }
        let kind_err = |k: crate::arena::KindError| ModelError::new(x.span, k.0);
        let applied = self.tensor_derivative(x, frame, n - 1, arg, order + 1)?;
        let outer = self.arena.deriv(frame, 1, applied);
        let darg = self.arena.deriv(frame, 1, arg);
        let inner = self.tensor_derivative(x, frame, n - 1, darg, order + 1)?;
        let minus = self.arena.constant(Q::from(-1));
        let inner = self.arena.mul(minus, inner).map_err(kind_err)?;
        self.arena.sum(vec![outer, inner]).map_err(kind_err)
    }

    fn apply_atom(
        &mut self,
        n: &syntax::Name,
        t: TensorLetter,
        arg: ExprId,
        order: u32,
    ) -> Result<ExprId, ModelError> {
        self.check_order(n, u32::from(t.order()) + order)?;
        // The canonical form holds a tensor applied to a letter, not to a vector with a tensor
        // applied in it: said here, at the tensor's name, not when a derivation meets it.
        if self
            .arena
            .any(arg, |node| matches!(node, crate::arena::Node::Apply { .. }))
        {
            return Err(ModelError::new(
                n.span,
                format!(
                    "`{}` is applied to a vector in which a tensor is applied (`T (S a)`): the \
                     canonical form holds a tensor applied to a vector letter only",
                    n.text
                ),
            ));
        }
        self.arena
            .apply(t, arg)
            .map_err(|k| ModelError::new(n.span, k.0))
    }

    /// `inertia(B… about P)` applied to `arg`: Σ_B Σⱼ mⱼ (pⱼ − P) × (arg × (pⱼ − P)).
    fn inertia(
        &mut self,
        e: &syntax::Expr,
        bodies: &[syntax::Name],
        about: &Option<Box<syntax::Expr>>,
        arg: ExprId,
        order: u32,
    ) -> Result<ExprId, ModelError> {
        if self.in_sum {
            return Err(ModelError::new(
                e.span,
                "`inertia` inside a `sum` over bodies is not supported: it is a sum over bodies itself",
            ));
        }
        let kind_err = |k: crate::arena::KindError| ModelError::new(e.span, k.0);
        let ids = self.body_ids(bodies)?;
        let point = match about {
            Some(p) => {
                let id = self.expr(p, order)?;
                if self.arena.kind(id) != Kind::Vector {
                    return Err(ModelError::new(
                        p.span,
                        "`inertia(… about P)` needs the point's position, a vector: this is a scalar",
                    ));
                }
                let minus = self.arena.constant(Q::from(-1));
                Some(self.arena.mul(minus, id).map_err(kind_err)?)
            }
            None => None,
        };
        let mut parts = Vec::new();
        for i in ids {
            let body = self.bodies[i].clone();
            let r = self.arena.letter(self.symbols.letter(body.element, 0));
            let mut offset = vec![r];
            offset.extend(body.at);
            offset.extend(point);
            let d = self.arena.sum(offset).map_err(kind_err)?;
            let inner = self.arena.cross(arg, d).map_err(kind_err)?;
            let moment = self.arena.cross(d, inner).map_err(kind_err)?;
            let m = self.arena.scalar(body.element_mass);
            let summand = self.arena.mul(m, moment).map_err(kind_err)?;
            parts.push(self.arena.mass_sum(i as u32, summand).map_err(kind_err)?);
        }
        self.arena.sum(parts).map_err(kind_err)
    }

    fn not_a_tensor(&self, e: &syntax::Expr) -> ModelError {
        let what = match self.shape(e) {
            Shape::Scalar => "a scalar",
            _ => "a vector",
        };
        ModelError::new(
            e.span,
            format!("a tensor is expected here, and this is {what}"),
        )
    }
}

#[cfg(test)]
mod tests {
    use crate::eval::Assignment;
    use crate::model::{Model, Shape};
    use nalgebra::{Matrix3, Vector3};

    const MODEL: &str = "\
frame A;
frame 0 in A turns Omega;
frame 1 in 0 turns w1;
tensor I fixed in 1;
tensor J moves in 0;
vector a moves in 1;
scalar k;
derive rate = d[0](I);
derive still = d[1](I);
derive second = dd[A](I);
derive moving = d[A](J);
derive mixed = d[A](d[1](2 * J + k * I)) * a;
";

    /// [w×] X − X [w×].
    fn commutator(w: &Vector3<f64>, x: &Matrix3<f64>) -> Matrix3<f64> {
        w.cross_matrix() * x - x * w.cross_matrix()
    }

    /// Each quantity on one state against d/dt X = d̃H X + [ω×] X − X [ω×], written with
    /// nalgebra.
    #[test]
    fn derivatives_of_tensors_equal_the_commutator_formulas() {
        let model = Model::parse(MODEL).unwrap();
        let probe = model.symbols.letter(model.symbols.probe.unwrap(), 0);
        let sym = |x: [f64; 6]| Matrix3::new(x[0], x[1], x[2], x[1], x[3], x[4], x[2], x[4], x[5]);
        let i = sym([2.0, 0.3, -0.2, 1.5, 0.1, 1.1]);
        let j = sym([1.0, -0.4, 0.2, 0.7, 0.5, 2.1]);
        let dj = sym([0.3, 0.1, -0.6, 0.2, 0.4, -0.1]);
        let ddj = sym([-0.2, 0.5, 0.1, 0.3, -0.7, 0.6]);
        let omega = Vector3::new(0.3, -0.5, 0.8);
        let d_omega = Vector3::new(0.1, 0.4, -0.2);
        let w1 = Vector3::new(-0.6, 0.2, 0.9);
        let d_w1 = Vector3::new(0.5, -0.3, 0.2);
        let a = Vector3::new(0.4, 1.2, -0.7);
        let k = 1.7;
        let letter = |name: &str| model.symbols.letter_by_name(name).unwrap().unwrap();
        let tensor = |name: &str| model.symbols.tensor_letter_by_name(name).unwrap().unwrap();
        let mut x = Assignment::<f64>::default();
        for (n, v) in [
            ("Omega", omega),
            ("d0_Omega", d_omega),
            ("w1", w1),
            ("d1_w1", d_w1),
            ("a", a),
        ] {
            x.vectors.insert(letter(n), v);
        }
        for (n, t) in [("I", i), ("J", j), ("d0_J", dj), ("d0d0_J", ddj)] {
            x.tensors.insert(tensor(n), t);
        }
        x.scalars
            .insert(model.symbols.scalar_by_name("k").unwrap(), k);
        // Seen from A, frame 1 turns with w = Ω + w1, at the rate Ω' + w1' + Ω × w1.
        let w = omega + w1;
        let dw = d_omega + d_w1 + omega.cross(&w1);
        let d_a_i = commutator(&w, &i);
        let second = commutator(&dw, &i) + commutator(&w, &d_a_i);
        // Seen from 1, J (at home in 0) changes at d̃0 J − [w1×] J + J [w1×].
        let d1 = |t: &Matrix3<f64>, dt: &Matrix3<f64>| dt - commutator(&w1, t);
        let y = 2.0 * d1(&j, &dj);
        let d1_y = 2.0 * (d1(&dj, &ddj) - commutator(&d_w1, &j) - commutator(&w1, &d1(&j, &dj)));
        let tensors = [
            ("rate", commutator(&w1, &i)),
            ("still", Matrix3::zeros()),
            ("second", second),
            ("moving", dj + commutator(&omega, &j)),
        ];
        for (eq, want) in tensors {
            assert_eq!(model.equation(eq).unwrap().shape, Shape::Tensor);
            let form = model.derive(eq, "general").unwrap().applied.kept;
            let got = x.eval_tensor(&form, probe);
            assert!((got - want).norm() <= 1e-12, "{eq}: {got} vs {want}");
        }
        assert_eq!(model.equation("mixed").unwrap().shape, Shape::Vector);
        let form = model.derive("mixed", "general").unwrap().applied.kept;
        let want = (d1_y + commutator(&w, &y)) * a;
        assert!((x.eval(&form) - want).norm() <= 1e-12, "mixed");
    }

    #[test]
    fn tensors_where_vectors_must_be_are_errors() {
        let base = "frame A; frame 0 in A turns Omega; tensor I fixed in 0; vector a fixed in 0;";
        for (text, fragment) in [
            ("derive x = I ^ a;", "`I` is a tensor: apply it to a vector"),
            ("derive x = a * I;", "write `T * v`"),
            (
                "derive x = I + a;",
                "a tensor can only be added to a tensor",
            ),
            (
                "derive x = I * I;",
                "the product of two tensors is not supported",
            ),
            ("derive x = d0_I;", "`I` is fixed in frame 0"),
            (
                "let J = 2 * I; derive x = J ^ a;",
                "`J` is a tensor: apply it",
            ),
            ("derive x = inertia(B);", "unknown body `B`"),
        ] {
            let err = Model::parse(&format!("{base} {text}")).unwrap_err();
            assert!(err.to_string().contains(fragment), "{text}: {err}");
        }
    }
}
