//! Frames, symbols and the letters that expressions are built from.
//!
//! A [`Letter`] is an input atom d̃H^n v: the n-th local derivative of a vector symbol v in its home
//! frame H. Letters order structurally (angular velocities first, then by declaration, then by
//! derivative order), never by creation, so that every output is the same on every run.

use crate::syntax::Motion;

/// Index of a frame in its model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FrameId(pub u32);

/// Index of a vector symbol in its model (its declaration order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VectorId(pub u32);

/// Index of a scalar symbol in its model (its declaration order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ScalarId(pub u32);

/// Index of a tensor symbol in its model (its declaration order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TensorId(pub u32);

/// A tensor atom: the `order`-th local derivative d̃H^n T of a symmetric tensor symbol in its home
/// frame. Packed as `tensor << 8 | order`, whose order is the structural order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TensorLetter(u32);

/// The most tensor symbols a model may declare.
pub const MAX_TENSORS: usize = 1 << 16;

impl TensorLetter {
    /// The atom d̃H^order T.
    pub fn new(tensor: TensorId, order: u8) -> TensorLetter {
        debug_assert!((tensor.0 as usize) < MAX_TENSORS);
        TensorLetter((tensor.0 << 8) | order as u32)
    }

    /// The tensor symbol differentiated.
    pub fn tensor(self) -> TensorId {
        TensorId(self.0 >> 8)
    }

    /// The order of the local derivative.
    pub fn order(self) -> u8 {
        (self.0 & 0xff) as u8
    }

    /// The packed structural key.
    pub fn key(self) -> u32 {
        self.0
    }

    /// The next local derivative, `None` past the highest order an atom can hold.
    pub fn raised(self) -> Option<TensorLetter> {
        self.order()
            .checked_add(1)
            .map(|_| TensorLetter(self.0 + 1))
    }
}

/// A letter of a word: an input atom d̃H^n v, or a tensor atom applied to one, `(d̃H^n T) v`.
///
/// Packed into one integer whose order is the structural order: the class (angular velocities,
/// then other vectors, then applied tensors), then the declaration index, then the derivative
/// order. An applied tensor orders by its tensor atom, then by the vector atom it is applied to.
/// Tensor atoms are applied to vector atoms only: a tensor applied to a cross product is
/// rewritten by `T (a × b) = tr(T) a × b − (T a) × b − a × (T b)` (for a symmetric `T`), so no
/// application nests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Letter(u64);

/// The most vector symbols a model may declare (the width of the index in a [`Letter`]).
pub const MAX_VECTORS: usize = 1 << 22;

const CLASS: u32 = 62;
const ANGULAR: u64 = 0;
const VECTOR: u64 = 1;
const APPLIED: u64 = 2;

impl Letter {
    /// The letter d̃H^order v, for a vector symbol `v` that is (or is not) an angular velocity.
    pub fn new(vector: VectorId, angular: bool, order: u8) -> Letter {
        debug_assert!((vector.0 as usize) < MAX_VECTORS);
        let class = if angular { ANGULAR } else { VECTOR };
        Letter((class << CLASS) | (u64::from(vector.0) << 8) | u64::from(order))
    }

    /// The tensor atom `t` applied to the vector atom `v`; `None` if `v` is itself an
    /// application.
    pub fn applied(t: TensorLetter, v: Letter) -> Option<Letter> {
        if v.is_applied() {
            return None;
        }
        let arg = ((v.0 >> CLASS) << 31) | (v.0 & 0x7fff_ffff);
        Some(Letter(
            (APPLIED << CLASS) | (u64::from(t.key()) << 32) | arg,
        ))
    }

    fn class(self) -> u64 {
        self.0 >> CLASS
    }

    /// Whether this is a tensor atom applied to a vector atom.
    pub fn is_applied(self) -> bool {
        self.class() == APPLIED
    }

    /// The tensor atom and the vector atom of an application.
    pub fn application(self) -> Option<(TensorLetter, Letter)> {
        self.is_applied().then(|| {
            let t = TensorLetter(((self.0 >> 32) & 0x3fff_ffff) as u32);
            let low = self.0 & 0xffff_ffff;
            let v = Letter(((low >> 31) << CLASS) | (low & 0x7fff_ffff));
            (t, v)
        })
    }

    /// The vector symbol differentiated (for an application, that of its vector atom).
    pub fn vector(self) -> VectorId {
        match self.application() {
            Some((_, v)) => v.vector(),
            None => VectorId(((self.0 >> 8) & 0x3fff_ffff) as u32),
        }
    }

    /// The order of the local derivative (0 for the symbol itself; for an application, that of
    /// its vector atom).
    pub fn order(self) -> u8 {
        (self.0 & 0xff) as u8
    }

    /// Whether the symbol is an angular velocity.
    pub fn is_angular(self) -> bool {
        self.class() == ANGULAR
    }

    /// The packed structural key (its order is the letter's order).
    pub fn key(self) -> u64 {
        self.0
    }

    /// The same symbol, `extra` orders of derivative higher; `None` past the highest order a
    /// letter can hold (255), so the order never carries into the symbol's index, and for an
    /// application.
    pub fn raised(self, extra: u8) -> Option<Letter> {
        if self.is_applied() {
            return None;
        }
        self.order()
            .checked_add(extra)
            .map(|_| Letter(self.0 + u64::from(extra)))
    }
}

/// A frame of the tree: its parent and its angular velocity relative to the parent.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The name as written (`A`, `0`, `1`).
    pub name: String,
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The parent frame, `None` for the root.
    pub parent: Option<FrameId>,
    /// The angular velocity symbol of this frame relative to its parent (`None` for the root).
    pub omega: Option<VectorId>,
    /// Distance from the root.
    pub depth: u32,
}

/// A vector symbol: its home frame and whether it moves there.
#[derive(Debug, Clone)]
pub struct VectorSym {
    /// The name as written (`p_CO1`, `Omega`).
    pub name: String,
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The frame its local derivatives are taken in.
    pub home: FrameId,
    /// Fixed or moving in the home frame.
    pub motion: Motion,
    /// Whether this is the angular velocity of a frame relative to its parent.
    pub angular: bool,
}

/// A constant scalar symbol (a mass).
#[derive(Debug, Clone)]
pub struct ScalarSym {
    /// The name as written.
    pub name: String,
    /// Doc comment lines.
    pub doc: Vec<String>,
}

/// A symmetric tensor symbol (an inertia tensor): its home frame and whether it moves there.
#[derive(Debug, Clone)]
pub struct TensorSym {
    /// The name as written (`I_C`).
    pub name: String,
    /// Doc comment lines.
    pub doc: Vec<String>,
    /// The frame its local derivatives are taken in.
    pub home: FrameId,
    /// Fixed or moving in the home frame.
    pub motion: Motion,
}

/// The frames and symbols of a model: everything a letter needs to be named or differentiated.
#[derive(Debug, Clone, Default)]
pub struct Symbols {
    /// The frames; the root is the one without a parent.
    pub frames: Vec<Frame>,
    /// The vector symbols in declaration order (angular velocities among them).
    pub vectors: Vec<VectorSym>,
    /// The scalar symbols in declaration order.
    pub scalars: Vec<ScalarSym>,
    /// The tensor symbols in declaration order.
    pub tensors: Vec<TensorSym>,
    /// The probe `u` of the tensor-valued quantities, if the model has any: a vector constant in
    /// the root frame that a tensor-valued quantity X is applied to, so that X u, linear in u, is
    /// a vector form ([`crate::model::Shape::Tensor`]). No name of the model refers to it.
    pub probe: Option<VectorId>,
}

impl Symbols {
    /// The frame with id `f`.
    pub fn frame(&self, f: FrameId) -> &Frame {
        &self.frames[f.0 as usize]
    }

    /// The vector symbol with id `v`.
    pub fn vector(&self, v: VectorId) -> &VectorSym {
        &self.vectors[v.0 as usize]
    }

    /// The tensor symbol with id `t`.
    pub fn tensor(&self, t: TensorId) -> &TensorSym {
        &self.tensors[t.0 as usize]
    }

    /// The input name of a tensor atom: `I_C`, `d0_I_C`.
    pub fn tensor_letter_name(&self, t: TensorLetter) -> String {
        let sym = self.tensor(t.tensor());
        derivative_name(&self.frame(sym.home).name, t.order(), &sym.name)
    }

    /// Whether a tensor atom can be nonzero: a tensor fixed in its home frame has no local
    /// derivative there.
    pub fn tensor_exists(&self, t: TensorLetter) -> bool {
        t.order() == 0 || self.tensor(t.tensor()).motion == Motion::Moves
    }

    /// The tensor symbol a name refers to.
    pub fn tensor_by_name(&self, name: &str) -> Option<TensorId> {
        self.tensors
            .iter()
            .position(|t| t.name == name)
            .map(|i| TensorId(i as u32))
    }

    /// The tensor atom an input name such as `d0_I_C` names, if it is one; `Err` with the
    /// tensor's id for a derivative of a fixed tensor.
    pub fn tensor_letter_by_name(&self, name: &str) -> Option<Result<TensorLetter, TensorId>> {
        match self.tensor_by_name(name) {
            Some(t) => Some(Ok(TensorLetter::new(t, 0))),
            None => self.tensor_derivative_by_name(name),
        }
    }

    /// The tensor atom of order 1 or more that `name` reads as (`d0_I_C`), whether or not a tensor
    /// has that name itself; `Err` with the tensor's id for a derivative of a fixed tensor.
    fn tensor_derivative_by_name(&self, name: &str) -> Option<Result<TensorLetter, TensorId>> {
        let (order, t) = self.split_derivative(name, |sym| {
            self.tensor_by_name(sym)
                .map(|t| (self.frame(self.tensor(t).home).name.clone(), t))
        })?;
        let l = TensorLetter::new(t, order);
        Some(if self.tensor_exists(l) { Ok(l) } else { Err(t) })
    }

    /// The symbol (a vector or a tensor) of which `name` is the input name of a local derivative
    /// that exists (`dB_p` for `p` moving in `B`), with that derivative's order.
    pub fn derivative_of(&self, name: &str) -> Option<(&str, u8)> {
        if let Some(Ok(l)) = self.derivative_by_name(name) {
            return Some((self.vector(l.vector()).name.as_str(), l.order()));
        }
        let t = self.tensor_derivative_by_name(name)?.ok()?;
        Some((self.tensor(t.tensor()).name.as_str(), t.order()))
    }

    /// Splits `dHdH_name` into its order and the symbol `lookup` finds for `name` (with its home
    /// frame's name).
    fn split_derivative<T: Copy>(
        &self,
        name: &str,
        lookup: impl Fn(&str) -> Option<(String, T)>,
    ) -> Option<(u8, T)> {
        for (i, _) in name.match_indices('_') {
            let (prefix, sym) = (&name[..i], &name[i + 1..]);
            let Some((home, id)) = lookup(sym) else {
                continue;
            };
            let unit = format!("d{home}");
            if prefix.is_empty() || prefix.len() % unit.len() != 0 {
                continue;
            }
            let order = prefix.len() / unit.len();
            if prefix != unit.repeat(order) || order > u8::MAX as usize {
                continue;
            }
            return Some((order as u8, id));
        }
        None
    }

    /// The letter of symbol `v` differentiated `order` times in its home frame.
    pub fn letter(&self, v: VectorId, order: u8) -> Letter {
        Letter::new(v, self.vector(v).angular, order)
    }

    /// The home frame of a letter.
    pub fn home(&self, l: Letter) -> FrameId {
        self.vector(l.vector()).home
    }

    /// Whether the letter can be nonzero at all: a vector fixed in its home frame has no local
    /// derivative there.
    pub fn exists(&self, l: Letter) -> bool {
        if let Some((t, v)) = l.application() {
            return self.tensor_exists(t) && self.exists(v);
        }
        l.order() == 0 || self.vector(l.vector()).motion == Motion::Moves
    }

    /// The angular velocity of frame `of` relative to frame `from`, as signed angular-velocity
    /// letters: the sum along the tree path, plus going down towards `of`, minus going down
    /// towards `from`.
    pub fn relative_omega(&self, of: FrameId, from: FrameId) -> Vec<(Letter, i64)> {
        let mut a = of;
        let mut b = from;
        let mut out = Vec::new();
        let mut down_b = Vec::new();
        while self.frame(a).depth > self.frame(b).depth {
            out.extend(self.frame_omega(a, 1));
            a = self.parent(a);
        }
        while self.frame(b).depth > self.frame(a).depth {
            down_b.extend(self.frame_omega(b, -1));
            b = self.parent(b);
        }
        while a != b {
            out.extend(self.frame_omega(a, 1));
            down_b.extend(self.frame_omega(b, -1));
            a = self.parent(a);
            b = self.parent(b);
        }
        out.extend(down_b);
        out.sort();
        out
    }

    fn parent(&self, f: FrameId) -> FrameId {
        self.frame(f)
            .parent
            .expect("a non-root frame deeper than another has a parent")
    }

    /// The angular velocity of frame `f` relative to its parent, signed; `None` for a frame that
    /// does not turn relative to its parent (a fixed or prismatic joint's).
    fn frame_omega(&self, f: FrameId, sign: i64) -> Option<(Letter, i64)> {
        let omega = self.frame(f).omega?;
        Some((self.letter(omega, 0), sign))
    }

    /// The input name of a letter: `p_O1M`, `d1_p_O1M`, `d1d1_p_O1M`, `dA_v0`; an application
    /// is named by its two atoms, `I_C*Omega`.
    pub fn letter_name(&self, l: Letter) -> String {
        if let Some((t, v)) = l.application() {
            return format!("{}*{}", self.tensor_letter_name(t), self.letter_name(v));
        }
        let v = self.vector(l.vector());
        derivative_name(&self.frame(v.home).name, l.order(), &v.name)
    }

    /// The frame a name refers to.
    pub fn frame_by_name(&self, name: &str) -> Option<FrameId> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .map(|i| FrameId(i as u32))
    }

    /// The vector symbol a name refers to.
    pub fn vector_by_name(&self, name: &str) -> Option<VectorId> {
        self.vectors
            .iter()
            .enumerate()
            .position(|(i, v)| v.name == name && self.probe != Some(VectorId(i as u32)))
            .map(|i| VectorId(i as u32))
    }

    /// The scalar symbol a name refers to.
    pub fn scalar_by_name(&self, name: &str) -> Option<ScalarId> {
        self.scalars
            .iter()
            .position(|v| v.name == name)
            .map(|i| ScalarId(i as u32))
    }

    /// The letter an input name such as `d1d1_p_O1M` names, if it is one. A name of a derivative
    /// of a fixed vector is reported as `Err` with the vector's id, so the caller can say why.
    pub fn letter_by_name(&self, name: &str) -> Option<Result<Letter, VectorId>> {
        match self.vector_by_name(name) {
            Some(v) => Some(Ok(self.letter(v, 0))),
            None => self.derivative_by_name(name),
        }
    }

    /// The letter of order 1 or more that `name` reads as (`d1d1_p_O1M`), whether or not a
    /// vector has that name itself; `Err` with the vector's id for a derivative of a fixed vector.
    fn derivative_by_name(&self, name: &str) -> Option<Result<Letter, VectorId>> {
        let (order, v) = self.split_derivative(name, |sym| {
            self.vector_by_name(sym)
                .map(|v| (self.frame(self.vector(v).home).name.clone(), v))
        })?;
        let l = self.letter(v, order);
        Some(if self.exists(l) { Ok(l) } else { Err(v) })
    }
}

/// `dHdH_name`: the input name of the `order`-th local derivative in frame `home`.
fn derivative_name(home: &str, order: u8, name: &str) -> String {
    let mut s = String::new();
    for _ in 0..order {
        s.push('d');
        s.push_str(home);
    }
    if order > 0 {
        s.push('_');
    }
    s.push_str(name);
    s
}
