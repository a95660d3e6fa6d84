//! Sums over bodies by linearity: the parts of a summand of degree 0 and 1 in the element,
//! summed once for all the bodies instead of body by body.
//!
//! A sum Σ_B Σ_{j ∈ B} m_j f(j) is split, as written and before any expansion, by the degree of
//! each part in the element's position j and in the element's mass m_j:
//!
//! * a part proportional to m_j and free of j sums to (Σ_B m_B) f₀;
//! * a part proportional to m_j and linear in j sums to f₁(Σ_B m_B p_B): Σ_{j ∈ B} m_j j = m_B p_B
//!   at every instant, and since the masses are constant and the centre is fixed in the body's
//!   frame, Σ m_j r = 0 holds for every local derivative of the element's offset r as well;
//! * the rest (degree 2 in j, and whatever is not proportional to m_j, which the reduction then
//!   rejects with the error it always gave) is reduced body by body, as before.
//!
//! The split is exact, so the canonical form is the same either way. What it saves is the
//! expansion of the parts that do not depend on the body once per body, which the reciprocal of
//! the total mass then cancels: in eq24 the system's centre sits in every body's moment, and
//! p_O × d̃²p_O was expanded five times.
//!
//! The arena keeps the sum as written (what `explain`, `audit` and the renderers read) and
//! records the split form beside it as its equivalent ([`Arena::set_equivalent`]), which the
//! expander expands in its place.
//!
//! [`body_by_body`] records a second exact form ([`Arena::set_per_body`]), which only the
//! structured lowering of the kernels reads: nothing summed across the bodies, each body's
//! summand split by degree in its element's offset r alone. Where the parts free of the body
//! are cheap, it is the smaller program: eq32's (j − p_CO1) × m_j (a_C + d²j) stays one product
//! a body, its position from O₁, where the split writes the positions from C and adds
//! −p_CO1 × Σ m_j a_j.

use crate::arena::{Arena, KindError, Node};
use crate::bodies::Body;
use crate::poly::Q;
use crate::symbols::ScalarId;
use crate::ExprId;
use num_traits::One;
use std::collections::{BTreeMap, HashMap};

/// One body's summand as `sum` lowers it.
pub(crate) struct BodySummand {
    /// The body, by its index in the model.
    pub body: u32,
    /// The node the element's position `j` was lowered to for this body.
    pub position: ExprId,
    /// The summand, lowered with `j` at `position`.
    pub summand: ExprId,
}

/// The degrees of a part: in the element's position, and in the element's mass.
type Degree = (u8, u8);

/// An expression's parts, each homogeneous in both degrees.
type Parts = BTreeMap<Degree, ExprId>;

/// Degrees above this are not split (no summand the reduction accepts comes near it).
const MAX_DEGREE: u8 = 8;

/// The equivalent of Σ_B MassSum(B, summand_B) with the parts of degree 0 and 1 in the element
/// summed over the bodies first; `None` where nothing is gained (no such part) or a part cannot
/// be split.
pub(crate) fn by_linearity(
    arena: &mut Arena,
    bodies: &[Body],
    sums: &[BodySummand],
    element_mass: ScalarId,
) -> Result<Option<ExprId>, KindError> {
    let Some(first) = sums.first() else {
        return Ok(None);
    };
    let mut split = Vec::with_capacity(sums.len());
    for s in sums {
        let mut splitter = Splitter {
            position: s.position,
            mass: element_mass,
            memo: HashMap::new(),
        };
        match splitter.parts(arena, s.summand)? {
            Some(parts) => split.push(parts),
            None => return Ok(None),
        }
    }
    let (free, linear) = (
        split[0].get(&(0, 1)).copied(),
        split[0].get(&(1, 1)).copied(),
    );
    if free.is_none() && linear.is_none() {
        return Ok(None);
    }
    let one = arena.constant(Q::one());
    let mut items = Vec::new();
    if let Some(free) = free {
        // Σ_B Σ_j m_j f₀ = (Σ_B m_B) f₀.
        let masses = sums
            .iter()
            .map(|s| arena.scalar(bodies[s.body as usize].mass))
            .collect();
        let total = arena.sum(masses)?;
        let f0 = substitute(arena, free, None, element_mass, one, &mut HashMap::new())?;
        items.push(arena.mul(total, f0)?);
    }
    if let Some(linear) = linear {
        // Σ_B Σ_j m_j f₁(j) = f₁(Σ_B m_B p_B), built as `centre` builds its sum of moments, so
        // that the two share one expansion.
        let mut moments = Vec::new();
        for s in sums {
            let body = &bodies[s.body as usize];
            if let Some(at) = body.at {
                let m = arena.scalar(body.mass);
                moments.push(arena.mul(m, at)?);
            }
        }
        if !moments.is_empty() {
            let moment = arena.sum(moments)?;
            let at = Some((first.position, moment));
            let f1 = substitute(arena, linear, at, element_mass, one, &mut HashMap::new())?;
            items.push(f1);
        }
    }
    for (s, parts) in sums.iter().zip(&split) {
        let rest: Vec<ExprId> = parts
            .iter()
            .filter(|(d, _)| !matches!(d, (0, 1) | (1, 1)))
            .map(|(_, &p)| p)
            .collect();
        if !rest.is_empty() {
            let rest = arena.sum(rest)?;
            let body = &bodies[s.body as usize];
            items.extend(body_by_degree(arena, body, s, rest, element_mass)?);
        }
    }
    if items.is_empty() {
        // Every body at the reference point and nothing else: the linear part sums to zero,
        // which the sum as written gives as well.
        return Ok(None);
    }
    Ok(Some(arena.sum(items)?))
}

/// Σ_B MassSum(B, summand_B) body by body: each body's summand at its centre times its mass, and
/// the rest of it (of degree 2 and more in the element's offset from the centre) reduced to the
/// second moments ([`body_by_degree`] on the whole summand). Where the linear split sums the
/// parts that hold no offset once for all the bodies, this form keeps each body's as written
/// (eq32's (j − p_CO1) × m_j (a_C + d²j) stays one product a body, its position from O₁).
/// `None` where no body has a centre away from the reference point or nothing is left to sum
/// (the model does not record a form that is the sum itself).
pub(crate) fn body_by_body(
    arena: &mut Arena,
    bodies: &[Body],
    sums: &[BodySummand],
    element_mass: ScalarId,
) -> Result<Option<ExprId>, KindError> {
    if !sums.iter().any(|s| bodies[s.body as usize].at.is_some()) {
        return Ok(None);
    }
    let mut items = Vec::new();
    for s in sums {
        let body = &bodies[s.body as usize];
        items.extend(body_by_degree(arena, body, s, s.summand, element_mass)?);
    }
    if items.is_empty() {
        return Ok(None);
    }
    Ok(Some(arena.sum(items)?))
}

/// What one body's `rest` (its summand's parts of degree 2 and more in the element, or the whole
/// summand for [`body_by_body`]) sums to, split by degree in the element's offset r from the
/// centre, its position being `at + r`: the part free of r and proportional to the element's
/// mass is the body's mass times the part at the centre, the part linear in r and proportional
/// to the mass sums to zero (Σ m r = 0, and so does every local derivative of it), and only the
/// rest is reduced to the second moments (or rejected, as the reduction always did). A body at
/// the reference point, or a summand that cannot be split, is reduced whole.
fn body_by_degree(
    arena: &mut Arena,
    body: &Body,
    s: &BodySummand,
    rest: ExprId,
    element_mass: ScalarId,
) -> Result<Vec<ExprId>, KindError> {
    let whole = |arena: &mut Arena| Ok(vec![arena.mass_sum(s.body, rest)?]);
    // A body at the reference point: the element's position is its offset.
    let Node::Sum(at_r) = arena.node(s.position).clone() else {
        return whole(arena);
    };
    let mut splitter = Splitter {
        position: at_r[at_r.len() - 1],
        mass: element_mass,
        memo: HashMap::new(),
    };
    let Some(parts) = splitter.parts(arena, rest)? else {
        return whole(arena);
    };
    let mut out = Vec::new();
    let mut reduced = Vec::new();
    for (d, p) in parts {
        match d {
            (0, 1) => {
                let m = arena.scalar(body.mass);
                out.push(substitute(
                    arena,
                    p,
                    None,
                    element_mass,
                    m,
                    &mut HashMap::new(),
                )?);
            }
            // Σ m r = 0, and so are the sums of its local derivatives.
            (1, 1) => {}
            _ => reduced.push(p),
        }
    }
    if !reduced.is_empty() {
        let r = arena.sum(reduced)?;
        out.push(arena.mass_sum(s.body, r)?);
    }
    Ok(out)
}

/// Splits expressions by their degrees in one body's element position and the element's mass.
struct Splitter {
    position: ExprId,
    mass: ScalarId,
    memo: HashMap<ExprId, Option<Parts>>,
}

impl Splitter {
    /// The parts of `id`, or `None` where it cannot be split.
    fn parts(&mut self, arena: &mut Arena, id: ExprId) -> Result<Option<Parts>, KindError> {
        if let Some(p) = self.memo.get(&id) {
            return Ok(p.clone());
        }
        let out = self.split(arena, id)?;
        self.memo.insert(id, out.clone());
        Ok(out)
    }

    fn split(&mut self, arena: &mut Arena, id: ExprId) -> Result<Option<Parts>, KindError> {
        if id == self.position {
            return Ok(Some(Parts::from([((1, 0), id)])));
        }
        let node = arena.node(id).clone();
        let parts = match node {
            Node::Scalar(s) if s == self.mass => Parts::from([((0, 1), id)]),
            Node::Letter(_) | Node::Scalar(_) | Node::Const(_) | Node::Recip(_) => {
                Parts::from([((0, 0), id)])
            }
            Node::MassSum { .. } => return Ok(None),
            Node::Sum(items) => {
                let mut by: BTreeMap<Degree, Vec<ExprId>> = BTreeMap::new();
                for i in items {
                    let Some(p) = self.parts(arena, i)? else {
                        return Ok(None);
                    };
                    for (d, x) in p {
                        by.entry(d).or_default().push(x);
                    }
                }
                let mut out = Parts::new();
                for (d, xs) in by {
                    let x = if xs.len() == 1 { xs[0] } else { arena.sum(xs)? };
                    out.insert(d, x);
                }
                out
            }
            Node::Mul(a, b) => return self.product(arena, a, b, Arena::mul),
            Node::Cross(a, b) => return self.product(arena, a, b, Arena::cross),
            Node::Dot(a, b) => return self.product(arena, a, b, Arena::dot),
            Node::Apply { tensor, arg } => {
                let Some(p) = self.parts(arena, arg)? else {
                    return Ok(None);
                };
                if p.keys().any(|&(j, _)| j > 0) {
                    // A tensor applied to the element's position: left to the reduction, body by
                    // body, which rejects it (as `explain` does too).
                    return Ok(None);
                }
                let mut out = Parts::new();
                for (d, x) in p {
                    out.insert(d, arena.apply(tensor, x)?);
                }
                out
            }
            Node::Deriv { frame, order, expr } => {
                let Some(p) = self.parts(arena, expr)? else {
                    return Ok(None);
                };
                p.into_iter()
                    .map(|(d, x)| (d, arena.deriv(frame, order, x)))
                    .collect()
            }
        };
        Ok(Some(parts))
    }

    /// The parts of a product, distributed over the parts of its factors.
    fn product(
        &mut self,
        arena: &mut Arena,
        a: ExprId,
        b: ExprId,
        op: fn(&mut Arena, ExprId, ExprId) -> Result<ExprId, KindError>,
    ) -> Result<Option<Parts>, KindError> {
        let (Some(pa), Some(pb)) = (self.parts(arena, a)?, self.parts(arena, b)?) else {
            return Ok(None);
        };
        let mut by: BTreeMap<Degree, Vec<ExprId>> = BTreeMap::new();
        for (&(ja, ma), &x) in &pa {
            for (&(jb, mb), &y) in &pb {
                let d = (ja + jb, ma + mb);
                if d.0 > MAX_DEGREE || d.1 > MAX_DEGREE {
                    return Ok(None);
                }
                by.entry(d).or_default().push(op(arena, x, y)?);
            }
        }
        let mut out = Parts::new();
        for (d, xs) in by {
            let x = if xs.len() == 1 { xs[0] } else { arena.sum(xs)? };
            out.insert(d, x);
        }
        Ok(Some(out))
    }
}

/// `id` with the element's mass at `to` (the constant 1, or a body's mass) and, where `at` is
/// given, the position `at.0` at `at.1`.
fn substitute(
    arena: &mut Arena,
    id: ExprId,
    at: Option<(ExprId, ExprId)>,
    mass: ScalarId,
    to: ExprId,
    memo: &mut HashMap<ExprId, ExprId>,
) -> Result<ExprId, KindError> {
    if let Some(&x) = memo.get(&id) {
        return Ok(x);
    }
    let one = (*arena.node(to) == Node::Const(Q::one())).then_some(to);
    let mut go = |arena: &mut Arena, x| substitute(arena, x, at, mass, to, memo);
    let out = match arena.node(id).clone() {
        _ if at.is_some_and(|(p, _)| p == id) => at.map_or(id, |(_, to)| to),
        Node::Scalar(s) if s == mass => to,
        Node::Letter(_) | Node::Scalar(_) | Node::Const(_) | Node::Recip(_) => id,
        Node::MassSum { body, summand } => {
            let s = go(arena, summand)?;
            arena.mass_sum(body, s)?
        }
        Node::Sum(items) => {
            let mut xs = Vec::with_capacity(items.len());
            for i in items {
                xs.push(go(arena, i)?);
            }
            arena.sum(xs)?
        }
        Node::Mul(a, b) => {
            let (a, b) = (go(arena, a)?, go(arena, b)?);
            if Some(a) == one {
                b
            } else {
                arena.mul(a, b)?
            }
        }
        Node::Cross(a, b) => {
            let (a, b) = (go(arena, a)?, go(arena, b)?);
            arena.cross(a, b)?
        }
        Node::Dot(a, b) => {
            let (a, b) = (go(arena, a)?, go(arena, b)?);
            arena.dot(a, b)?
        }
        Node::Apply { tensor, arg } => {
            let arg = go(arena, arg)?;
            arena.apply(tensor, arg)?
        }
        Node::Deriv { frame, order, expr } => {
            let e = go(arena, expr)?;
            arena.deriv(frame, order, e)
        }
    };
    memo.insert(id, out);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use crate::arena::Node;
    use crate::poly::{Limits, VPoly, Q};
    use crate::{ExprId, Model};
    use num_traits::One;

    /// The sums over bodies among `model`'s equations, each expanded as split here and body by
    /// body (the sum's own parts, which have no equivalent), both normalised by the model's
    /// reciprocals: they must be equal. Returns how many sums had a split form.
    fn split_equals_body_by_body(model: &Model) -> usize {
        let lim = Limits::default();
        let mut split = 0;
        for eq in &model.equations {
            let Node::Sum(parts) = model.arena.node(eq.expr) else {
                continue;
            };
            let sums: Vec<ExprId> = parts
                .iter()
                .copied()
                .filter(|&p| matches!(model.arena.node(p), Node::MassSum { .. }))
                .collect();
            if sums.len() != parts.len() || model.arena.resolve(eq.expr) == eq.expr {
                continue;
            }
            split += 1;
            let mut by_body = VPoly::zero();
            for p in sums {
                by_body
                    .add_scaled(&model.expand(p).unwrap(), &Q::one(), &lim)
                    .unwrap();
            }
            assert_eq!(model.expand(eq.expr).unwrap(), by_body, "{}", eq.name);
            // The body-by-body form (each body's summand at its centre times its mass, and its
            // second moments) is the same polynomial.
            let per_body = model.arena.resolve_per_body(eq.expr);
            assert_ne!(per_body, model.arena.resolve(eq.expr), "{}", eq.name);
            let per_body = model.expand(per_body).unwrap();
            let (a, b) = (
                crate::recip::normalize(&per_body, &model.recips.recips, &lim).unwrap(),
                crate::recip::normalize(&by_body, &model.recips.recips, &lim).unwrap(),
            );
            assert_eq!(a, b, "{} body by body", eq.name);
        }
        split
    }

    #[test]
    fn the_papers_sums_split_by_linearity_equal_their_sums_body_by_body() {
        // eq16, eq24 and eq32.
        assert_eq!(split_equals_body_by_body(&Model::paper()), 3);
    }

    #[test]
    fn sums_with_moving_elements_rates_in_other_frames_and_dots_split_exactly() {
        let model = Model::parse(
            "frame A; frame 1 in A turns w1; frame 2 in 1 turns w2;
             vector a fixed in 1; vector b fixed in 2; vector c moves in A;
             scalar m_1, m_2, k;
             tensor I_1 moves in 1; vector h_1 moves in 1; tensor I_2 fixed in 2;
             body B1 in 1 { mass m_1; at a; inertia I_1; spin h_1; }
             body B2 in 2 { mass m_2; at a + b; inertia I_2; }
             body P in A { mass k; }
             let g = centre(B1, B2, P);
             derive s1 = sum j in (B1, B2, P) { (j - g) ^ (m_j * dd[A](j - g)) };
             derive s2 = sum j in (B1, B2) { m_j * (dot(j, c) * d[1](j) + k * (c ^ d[2](j - c))) };
             derive s3 = sum j in (B2, B1) { m_j * (d[1](j) ^ d[2](j)) + (m_j * k) * (c ^ (w1 ^ j)) };
             derive s4 = sum j in (P, B2) { m_j * (j ^ d[A](c)) };",
        )
        .unwrap();
        assert_eq!(split_equals_body_by_body(&model), 4);
    }

    #[test]
    fn a_summand_the_reduction_rejects_is_rejected_as_before() {
        // Over a body with a centre of its own, and over one at the reference point.
        for bodies in ["B1", "P"] {
            let model = |summand: &str| {
                Model::parse(&format!(
                    "frame A; frame 1 in A turns w1; vector a fixed in 1; vector c moves in A;
                     scalar m_1, k; tensor I_1 fixed in 1;
                     body B1 in 1 {{ mass m_1; at a; inertia I_1; }}
                     body P in 1 {{ mass k; inertia I_1; }}
                     derive s = sum j in ({bodies}) {{ {summand} }};"
                ))
                .unwrap()
            };
            for (summand, problem) in [
                (
                    "m_j * c + c",
                    "proportional to the element's mass in every term",
                ),
                ("m_j * (m_j * j)", "not its square"),
                (
                    "m_j * (I_1 * j)",
                    "applies a tensor to the element's position",
                ),
                ("m_j * (dot(j, j) * j)", "moments above the second"),
            ] {
                let err = model(summand)
                    .derive("s", "general")
                    .unwrap_err()
                    .to_string();
                assert!(err.contains(problem), "{bodies} {summand}: {err}");
            }
        }
    }
}
