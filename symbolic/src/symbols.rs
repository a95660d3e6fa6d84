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

/// An input atom: the `order`-th local derivative of a vector symbol in its home frame.
///
/// Packed into one integer whose order is the structural order: the class bit (angular velocities
/// before other vectors), then the declaration index, then the derivative order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Letter(u32);

/// The most vector symbols a model may declare (the width of the index in a [`Letter`]).
pub const MAX_VECTORS: usize = 1 << 22;

impl Letter {
    /// The letter d̃H^order v, for a vector symbol `v` that is (or is not) an angular velocity.
    pub fn new(vector: VectorId, angular: bool, order: u8) -> Letter {
        debug_assert!((vector.0 as usize) < MAX_VECTORS);
        let class = if angular { 0 } else { 1u32 << 31 };
        Letter(class | (vector.0 << 8) | order as u32)
    }

    /// The vector symbol differentiated.
    pub fn vector(self) -> VectorId {
        VectorId((self.0 & !(1u32 << 31)) >> 8)
    }

    /// The order of the local derivative (0 for the symbol itself).
    pub fn order(self) -> u8 {
        (self.0 & 0xff) as u8
    }

    /// Whether the symbol is an angular velocity.
    pub fn is_angular(self) -> bool {
        self.0 >> 31 == 0
    }

    /// The packed structural key (its order is the letter's order).
    pub fn key(self) -> u32 {
        self.0
    }

    /// The same symbol, `extra` orders of derivative higher; `None` past the highest order a
    /// letter can hold (255), so the order never carries into the symbol's index.
    pub fn raised(self, extra: u8) -> Option<Letter> {
        self.order()
            .checked_add(extra)
            .map(|_| Letter(self.0 + extra as u32))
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

/// The frames and symbols of a model: everything a letter needs to be named or differentiated.
#[derive(Debug, Clone, Default)]
pub struct Symbols {
    /// The frames; the root is the one without a parent.
    pub frames: Vec<Frame>,
    /// The vector symbols in declaration order (angular velocities among them).
    pub vectors: Vec<VectorSym>,
    /// The scalar symbols in declaration order.
    pub scalars: Vec<ScalarSym>,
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
            out.push(self.frame_omega(a, 1));
            a = self.parent(a);
        }
        while self.frame(b).depth > self.frame(a).depth {
            down_b.push(self.frame_omega(b, -1));
            b = self.parent(b);
        }
        while a != b {
            out.push(self.frame_omega(a, 1));
            down_b.push(self.frame_omega(b, -1));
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

    fn frame_omega(&self, f: FrameId, sign: i64) -> (Letter, i64) {
        let omega = self
            .frame(f)
            .omega
            .expect("every non-root frame has an angular velocity");
        (self.letter(omega, 0), sign)
    }

    /// The input name of a letter: `p_O1M`, `d1_p_O1M`, `d1d1_p_O1M`, `dA_v0`.
    pub fn letter_name(&self, l: Letter) -> String {
        let v = self.vector(l.vector());
        let home = &self.frame(v.home).name;
        let mut s = String::new();
        for _ in 0..l.order() {
            s.push('d');
            s.push_str(home);
        }
        if l.order() > 0 {
            s.push('_');
        }
        s.push_str(&v.name);
        s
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
            .position(|v| v.name == name)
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
        if let Some(v) = self.vector_by_name(name) {
            return Some(Ok(self.letter(v, 0)));
        }
        for (i, _) in name.match_indices('_') {
            let (prefix, sym) = (&name[..i], &name[i + 1..]);
            let Some(v) = self.vector_by_name(sym) else {
                continue;
            };
            let unit = format!("d{}", self.frame(self.vector(v).home).name);
            if prefix.is_empty() || prefix.len() % unit.len() != 0 {
                continue;
            }
            let order = prefix.len() / unit.len();
            if prefix != unit.repeat(order) || order > u8::MAX as usize {
                continue;
            }
            let l = self.letter(v, order as u8);
            return Some(if self.exists(l) { Ok(l) } else { Err(v) });
        }
        None
    }
}
