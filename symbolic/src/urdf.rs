//! URDF import: a URDF robot written as a jointed model (docs/joints-language.md, SPEC section 9).
//!
//! [`model_text`] reads a URDF with `urdf-rs` (no XML parser of our own), checks that its links
//! form one tree that the jointed model language can hold, and writes the model text:
//!
//! - `frame A;`, the world, and the root link as frame `0` on the chosen [`Base`];
//! - one frame per link below the root, in the URDF's order of joints (the order of `tau`), but a
//!   parent's always before its children's, with its joint clause: `origin`, `rpy` where the joint's is nonzero, and `axis`
//!   for a moving joint (a `continuous` joint is `revolute`);
//! - the link constants as numbers, each with a doc comment saying what it is: the joint's origin
//!   `o_JOINT` (in the parent's frame) and axis `a_JOINT` (normalised, in the child's), the link's
//!   mass `m_LINK`, centre `c_LINK` (from the link's origin, in its frame) and inertia `I_LINK`
//!   (about the centre, in the link frame);
//! - one `body` per link with a mass that moves (or the root), with the massive links rigidly on
//!   it by fixed joints lumped in: their mass summed, their centre the centre of the masses, their
//!   inertias turned into its frame by the fixed joints' rotations and moved to that centre by
//!   the parallel-axis theorem, as numbers (a link without `<inertial>`, or of mass zero, is
//!   massless and adds nothing); a link on a fixed joint is so no body of its own, which would add
//!   to every entry inboard of it. The body's `at` is the sum of the joint origins (and the
//!   slides `s_JOINT` of prismatic joints) from the root down to the link, plus its centre;
//! - the modes `fixed` (every joint of the manipulator still) and `limited` (the angular rates
//!   small, kept to degree one), where the model has a moving joint.
//!
//! Names become identifiers by SPEC section 9: every character that is not an ASCII letter, digit
//! or underscore becomes `_`, and two names that then collide are an error naming both; so is an
//! identifier that is empty or starts with a digit, a joint named as a planar base's joint, and
//! on a planar or floating base a joint `base_force` or `base_moment` (its `tau_J` is the base's).
//!
//! The numbers the URDF gives are written as it gives them (Rust's shortest round-trip form of
//! the `f64` it reads, which the model language reads exactly as a decimal). The numbers
//! computed here, a normalised axis (each component rounded once, so that `1 1 0` is the double
//! nearest 1/√2) and an inertia tensor turned into the link frame by its inertial origin's rpy
//! (I_link = R I Rᵀ, R = Rz(y) Ry(p) Rx(r)), are written the same way, as the `f64` computed to
//! its last bit (rounded to 15 digits, 1/√2 was 0.707106781186547 and |a|² 1 − 2e-15); only
//! an axis's components below 1e-12 of its largest, and an inertia's entries off the diagonal
//! below 1e-12 of √(I_aa I_bb), are written as zero, so that the noise of floating point (a
//! quarter turn's cosine, 6e-17) does not show; a computed number with more than 38 digits after
//! the point is rounded to 38, and one past 1e38 (a lumped body's) is an error naming the link.
//! The scan before urdf-rs ends a DOCTYPE at its first `>`, as urdf-rs's reader does.
//! A number of the URDF that the model language cannot read exactly (it needs at most 38 digits
//! after the point and 38 before it: `1e-40`, `1e308` or `1.2345678901234567e-23` cannot) is an
//! error naming the link or joint and the number, not a model that does not parse.
//!
//! A link's inertial is checked for physics too: its numbers are finite, its mass is not
//! negative, its inertia is zero where its mass is (a massless link's inertia is not written, and
//! would be lost), and its inertia is one that a distribution of mass has (its principal moments meet
//! the triangle inequality, within 1e-3 of their sum, twice the rounding of numbers written to
//! four digits; which makes them nonnegative too, within as much: with a negative one M(q) may
//! not be positive definite); the error names the link and its moments.
//!
//! Before urdf-rs reads the text, one pass without recursion ([`scan`]) bounds it by
//! [`MAX_URDF_BYTES`] and the nesting of its elements by [`MAX_DEPTH`] (urdf-rs's XML reader
//! recurses once a level, and 30000 levels overflowed the stack), and checks what urdf-rs reads of
//! each link and joint (its name, type, parent and child, the numbers of its origins, axis, mass
//! and inertia), so that a malformed one is an error naming the line and the link or joint; what
//! only urdf-rs finds keeps its message, without serde's `custom:`.
//!
//! Nothing here panics: every input either gives a model or a [`UrdfError`] that names the
//! problem (the joint or links at fault).

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::fmt::{self, Write as _};
use std::str::FromStr;

use urdf_rs::{Joint, JointType, Link, Robot};

/// How the root link is attached to the world frame `A`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Base {
    /// Rigidly `A`'s, with the same origin: no degrees of freedom.
    Fixed,
    /// Moves in `A`'s x-y plane: the joints `base_x`, `base_y` and `base_yaw` (about `A`'s z).
    Planar,
    /// Free in space: `base_p`, `base_R`, `base_v`, `dA_base_v`, `Omega`, `d0_Omega`.
    Floating,
}

impl Base {
    /// The keyword of the base in the model language.
    fn keyword(self) -> &'static str {
        match self {
            Base::Fixed => "fixed",
            Base::Planar => "planar",
            Base::Floating => "floating",
        }
    }
}

impl FromStr for Base {
    type Err = UrdfError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "fixed" => Ok(Base::Fixed),
            "planar" => Ok(Base::Planar),
            "floating" => Ok(Base::Floating),
            other => Err(UrdfError::new(format!(
                "unknown base `{}`: expected fixed, planar or floating",
                shown(other)
            ))),
        }
    }
}

impl fmt::Display for Base {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.keyword())
    }
}

/// Why a URDF cannot be imported: one line that names the problem.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UrdfError {
    message: String,
}

impl UrdfError {
    fn new(message: impl Into<String>) -> Self {
        // One line, whatever the message it wraps (urdf-rs's may span several).
        let message: String = message.into();
        UrdfError {
            message: message.split_whitespace().collect::<Vec<_>>().join(" "),
        }
    }

    /// The message.
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for UrdfError {}

/// The joints of a planar base, whose names a joint of the URDF must not take.
const PLANAR_JOINTS: [&str; 3] = ["base_x", "base_y", "base_yaw"];

/// The names a joint `J` of the URDF must not take on a planar or floating base: its entry of
/// `tau`, `tau_J`, would be the base's `tau_base_force` or `tau_base_moment`.
const BASE_ENTRIES: [&str; 2] = ["base_force", "base_moment"];

/// The most bytes a URDF may have: 64 MiB, a hundred times a large robot's (the URDF holds no
/// meshes, only their file names). urdf-rs holds the whole tree of the file at once, twice, and a
/// 24 MB file of unknown elements took 7 s and 2 GB.
pub const MAX_URDF_BYTES: usize = 64 << 20;

/// The deepest the URDF's elements may nest, `<robot>` the first level: far past a robot's
/// (`<robot>`, `<link>`, `<visual>`, `<geometry>`, `<mesh>`: five). urdf-rs's XML reader and
/// writer recurse once a level, and 30000 levels overflowed the stack, which aborts the process.
pub const MAX_DEPTH: usize = 256;

/// A start tag of the URDF's text as [`scan`] reads it: its name, its attributes as written
/// (entities not decoded), the line it is on, and its parent among the tags kept.
struct Tag<'a> {
    /// The element's name.
    name: &'a str,
    /// Its attributes, name and value.
    attributes: Vec<(&'a str, &'a str)>,
    /// The line of its `<`, from 1.
    line: usize,
    /// Its parent's index among the tags kept (`None` for the root).
    parent: Option<usize>,
    /// Whether its element ends in the text (`/>` or its end tag): what a truncated file's
    /// element lacks is not said to be missing.
    closed: bool,
}

impl Tag<'_> {
    /// The value of an attribute.
    fn get(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(n, _)| *n == name)
            .map(|&(_, v)| v)
    }
}

/// The start tags of what urdf-rs reads (the root, its `<link>`s and `<joint>`s, and their
/// elements two levels down), read in one pass without recursion, which also bounds the nesting
/// of every element by [`MAX_DEPTH`] and the text by [`MAX_URDF_BYTES`].
///
/// It is not an XML parser: it finds tags, skipping comments, CDATA, processing instructions and
/// a DOCTYPE. What it cannot read past (a comment, tag or declaration never closed, a `<` that
/// starts none) is malformed XML, and an error at its line: the rest is never handed to urdf-rs
/// unchecked.
fn scan(text: &str) -> Result<Vec<Tag<'_>>, UrdfError> {
    if text.len() > MAX_URDF_BYTES {
        return Err(UrdfError::new(format!(
            "the URDF is {} bytes, more than the {} MiB (MAX_URDF_BYTES) that `dtilde import` reads",
            text.len(),
            MAX_URDF_BYTES >> 20
        )));
    }
    let bytes = text.as_bytes();
    let mut tags: Vec<Tag> = Vec::new();
    // The open elements, each with its index among the tags kept.
    let mut open: Vec<Option<usize>> = Vec::new();
    let (mut at, mut line, mut counted) = (0, 1, 0);
    while let Some(found) = text[at..].find('<') {
        at += found;
        line += bytes[counted..at].iter().filter(|&&b| b == b'\n').count();
        counted = at;
        let rest = &text[at..];
        let skip = [("<!--", "-->"), ("<![CDATA[", "]]>"), ("<?", "?>")]
            .into_iter()
            .find(|(start, _)| rest.starts_with(start));
        let unread = |what: &str| {
            UrdfError::new(format!(
                "malformed URDF, line {line}: {what} that does not end (no `{}` after it)",
                match what {
                    "a comment" => "-->",
                    "a CDATA section" => "]]>",
                    "a processing instruction" => "?>",
                    _ => ">",
                }
            ))
        };
        if let Some((start, end)) = skip {
            let what = match start {
                "<!--" => "a comment",
                "<?" => "a processing instruction",
                _ => "a CDATA section",
            };
            match rest[start.len()..].find(end) {
                Some(e) => at += start.len() + e + end.len(),
                None => return Err(unread(what)),
            }
            continue;
        }
        if rest.starts_with("<!") {
            // A DOCTYPE, to its first `>`, as urdf-rs reads it.
            match declaration_end(rest) {
                Some(e) => at += e,
                None => return Err(unread("a declaration (`<!`)")),
            }
            continue;
        }
        if let Some(close) = rest.strip_prefix("</") {
            match close.find('>') {
                Some(e) => at += 2 + e + 1,
                None => return Err(unread("an end tag")),
            }
            if let Some(Some(closed)) = open.pop() {
                tags[closed].closed = true;
            }
            continue;
        }
        let Some((name, attributes, length, empty)) = start_tag(rest) else {
            return Err(UrdfError::new(format!(
                "malformed URDF, line {line}: a `<` that starts no tag this can read (an \
                 attribute's value is in quotes, `a=\"1\"`; a `<` in text is written `&lt;`)"
            )));
        };
        if open.len() + 1 > MAX_DEPTH {
            return Err(UrdfError::new(format!(
                "the URDF's elements nest more than {MAX_DEPTH} deep (MAX_DEPTH) at line {line}, \
                 `<{}>`: no robot needs that many levels",
                shown(name)
            )));
        }
        // Kept: the root, its links and joints, and their elements two levels down.
        let parent = open.last().copied().flatten();
        let kept = match open.len() {
            0 => true,
            1 => parent.is_some() && matches!(name, "link" | "joint"),
            2 | 3 => parent.is_some(),
            _ => false,
        };
        let index = kept.then(|| {
            tags.push(Tag {
                name,
                attributes,
                line,
                parent,
                closed: empty,
            });
            tags.len() - 1
        });
        if !empty {
            open.push(index);
        }
        at += length;
    }
    Ok(tags)
}

/// The length of a `<!...>` declaration up to its first `>`: where urdf-rs's XML reader
/// (RustyXML) ends it, whatever brackets, quotes or comments it holds. Read further (past an
/// internal subset's `]>`), the scan would pass over what that reader takes for elements.
fn declaration_end(rest: &str) -> Option<usize> {
    rest.find('>').map(|e| e + 1)
}

/// A start tag at the start of `rest` (after its `<`): its name, its attributes, its length
/// and whether it is empty (`/>`); `None` where it is not one.
#[allow(clippy::type_complexity)]
fn start_tag(rest: &str) -> Option<(&str, Vec<(&str, &str)>, usize, bool)> {
    let is_space = |c: char| matches!(c, ' ' | '\t' | '\n' | '\r');
    let name_end = rest[1..]
        .find(|c: char| is_space(c) || c == '/' || c == '>')
        .map(|e| e + 1)?;
    let name = &rest[1..name_end];
    if name.is_empty() {
        return None;
    }
    let mut attributes = Vec::new();
    let mut at = name_end;
    loop {
        at += rest[at..].len() - rest[at..].trim_start_matches(is_space).len();
        let here = &rest[at..];
        if here.starts_with("/>") {
            return Some((name, attributes, at + 2, true));
        }
        if here.starts_with('>') {
            return Some((name, attributes, at + 1, false));
        }
        let equals = here.find('=')?;
        let attribute = here[..equals].trim_end_matches(is_space);
        if attribute.is_empty() || attribute.contains(|c: char| is_space(c) || "<>/\"'".contains(c))
        {
            return None;
        }
        let after = here[equals + 1..].trim_start_matches(is_space);
        let quote = after.chars().next().filter(|c| matches!(c, '"' | '\''))?;
        let value_len = after[1..].find(quote)?;
        attributes.push((attribute, &after[1..1 + value_len]));
        at = rest.len() - after.len() + 1 + value_len + 1;
    }
}

/// The joint types of URDF, as urdf-rs reads them.
const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// An error of a malformed element that urdf-rs reads, naming the line, the link or joint, and
/// the problem: the attributes that urdf-rs reads as numbers are numbers (three for a vector:
/// urdf-rs dropped the words from `0.1 abc 0 5` and read three numbers), the inertia has its
/// six, and the links and joints their names, types, parents and children. What it does not
/// check urdf-rs does.
fn check_tags(tags: &[Tag]) -> Result<(), UrdfError> {
    // Each tag's depth (the root's 1), its link or joint (itself or its ancestor at depth 2),
    // and the names of its children.
    let mut depth: Vec<usize> = Vec::with_capacity(tags.len());
    let mut owner: Vec<usize> = Vec::with_capacity(tags.len());
    let mut children: Vec<Vec<&str>> = vec![Vec::new(); tags.len()];
    for (i, tag) in tags.iter().enumerate() {
        let d = tag.parent.map_or(1, |p| depth[p] + 1);
        depth.push(d);
        owner.push(match tag.parent {
            Some(p) if d > 2 => owner[p],
            _ => i,
        });
        if let Some(p) = tag.parent {
            children[p].push(tag.name);
        }
    }
    for (i, tag) in tags.iter().enumerate() {
        let o = &tags[owner[i]];
        let malformed = |problem: String| {
            let whose = match o.get("name") {
                Some(name) => format!("{} `{}`", o.name, shown(name)),
                None => format!("a {}", o.name),
            };
            UrdfError::new(format!(
                "malformed URDF, line {}: {whose}: {problem}",
                tag.line
            ))
        };
        let require = |attribute: &str| {
            tag.get(attribute)
                .ok_or_else(|| malformed(format!("its {} has no `{attribute}`", tag.name)))
        };
        let number = |attribute: &str| {
            let v = require(attribute)?;
            if v.contains('&') || v.trim().parse::<f64>().is_ok() {
                return Ok(());
            }
            Err(malformed(format!(
                "its {}'s {attribute} `{}` is not a number",
                tag.name,
                shown(v)
            )))
        };
        let vector = |attribute: &str| {
            let Some(v) = tag.get(attribute) else {
                return Ok(());
            };
            let words: Vec<&str> = v.split_whitespace().collect();
            if v.contains('&')
                || (words.len() == 3 && words.iter().all(|w| w.parse::<f64>().is_ok()))
            {
                return Ok(());
            }
            Err(malformed(format!(
                "its {}'s {attribute} `{}` is not three numbers separated by spaces",
                tag.name,
                shown(v)
            )))
        };
        let has = |child: &str| children[i].contains(&child);
        let parent = tag.parent.map_or("", |p| tags[p].name);
        match (tag.name, depth[i], parent, o.name) {
            ("link" | "joint", 2, _, _) => {
                if tag.get("name").is_none() {
                    return Err(malformed(format!(
                        "it has no `name`, which every {} needs",
                        tag.name
                    )));
                }
                if tag.name == "joint" {
                    let Some(t) = tag.get("type") else {
                        return Err(malformed("it has no `type`".to_owned()));
                    };
                    if !JOINT_TYPES.contains(&t) {
                        return Err(malformed(format!(
                            "its type `{}` is not one of URDF's: {}",
                            shown(t),
                            JOINT_TYPES.join(", ")
                        )));
                    }
                    for role in ["parent", "child"] {
                        if tag.closed && !has(role) {
                            return Err(malformed(format!("it has no `<{role} link=\"...\"/>`")));
                        }
                    }
                }
            }
            ("inertial", 3, _, "link") => {
                for needed in ["mass", "inertia"] {
                    if tag.closed && !has(needed) {
                        return Err(malformed(format!("its inertial has no `<{needed}>`")));
                    }
                }
            }
            ("origin", 3, _, "joint")
            | ("origin", 4, "inertial" | "visual" | "collision", "link") => {
                vector("xyz")?;
                vector("rpy")?;
            }
            ("axis", 3, _, "joint") => {
                require("xyz")?;
                vector("xyz")?;
            }
            ("parent" | "child", 3, _, "joint") => {
                require("link")?;
            }
            ("mass", 4, "inertial", "link") => number("value")?,
            ("inertia", 4, "inertial", "link") => {
                for moment in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                    if tag.get(moment).is_none() {
                        return Err(malformed(format!(
                            "its inertia has no `{moment}`: an inertia has ixx, ixy, ixz, iyy, \
                             iyz and izz"
                        )));
                    }
                    number(moment)?;
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// The model text of a URDF robot on the given base (see the module's documentation).
pub fn model_text(urdf: &str, base: Base) -> Result<String, UrdfError> {
    model_text_with_gravity(urdf, base, None)
}

/// The model text of a URDF robot on the given base, with the model's `gravity` (the
/// acceleration of gravity in the world frame `A`, such as `[0, 0, -9.81]`; a URDF has none)
/// where one is given, so that tau holds the robot up against it; without one it is
/// [`model_text`]'s.
pub fn model_text_with_gravity(
    urdf: &str,
    base: Base,
    gravity: Option<[f64; 3]>,
) -> Result<String, UrdfError> {
    if let Some(g) = gravity {
        check_gravity(g)?;
    }
    check_tags(&scan(urdf)?)?;
    let robot = urdf_rs::read_from_string(urdf).map_err(|e| {
        // serde's errors of a field (`custom: missing field `velocity``) say `custom:` first.
        let e = e.to_string();
        UrdfError::new(format!(
            "malformed URDF: {}",
            e.strip_prefix("custom: ").unwrap_or(&e)
        ))
    })?;
    let tree = Tree::new(&robot, base)?;
    let bodies = tree.bodies(&robot)?;
    Ok(tree.write(&robot, base, gravity, &bodies))
}

/// An error unless each component of a gravity is finite and one the model language reads
/// exactly.
pub fn check_gravity(gravity: [f64; 3]) -> Result<(), UrdfError> {
    if let Some(x) = gravity.iter().find(|x| !x.is_finite()) {
        return Err(UrdfError::new(format!(
            "the gravity's component {x} is not finite"
        )));
    }
    match gravity
        .iter()
        .find(|x| crate::parse::decimal(&shortest(x.abs())).is_none())
    {
        None => Ok(()),
        Some(x) => Err(UrdfError::new(format!(
            "the gravity's component {} cannot be written exactly in a model, which reads a \
             number with at most 38 digits after the point and 38 before it: round it",
            shortest(*x)
        ))),
    }
}

/// A name made an identifier (SPEC section 9): every character that is not an ASCII letter,
/// digit or underscore becomes `_`.
pub fn identifier(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A URDF name as a message or a comment shows it: control characters (a newline would end a
/// comment) escaped.
fn shown(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// The links as one tree: checked, with the identifiers of every link and joint.
struct Tree {
    /// The root link's index in `robot.links`.
    root: usize,
    /// The links below the root, parents first and otherwise in the URDF's order of joints, each
    /// with the index of the joint above it.
    order: Vec<(usize, usize)>,
    /// Each link's parent link and the joint between them (`None` for the root).
    parent: Vec<Option<(usize, usize)>>,
    /// Each link's identifier.
    link_ids: Vec<String>,
    /// Each joint's identifier.
    joint_ids: Vec<String>,
}

impl Tree {
    fn new(robot: &Robot, base: Base) -> Result<Tree, UrdfError> {
        if robot.links.is_empty() {
            return Err(UrdfError::new("the URDF has no links"));
        }
        let link_ids = identifiers(robot.links.iter().map(|l| l.name.as_str()), "links")?;
        let joint_ids = identifiers(robot.joints.iter().map(|j| j.name.as_str()), "joints")?;
        for (link, id) in robot.links.iter().zip(&link_ids) {
            check_link(link, id)?;
        }
        let index: HashMap<&str, usize> = robot
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();

        // Every joint: supported, between links that exist, each link with one parent at most.
        let mut parent: Vec<Option<(usize, usize)>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<(usize, usize)>> = vec![Vec::new(); robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            check_joint(joint, &joint_ids[j], base)?;
            let find = |role: &str, link: &str| {
                index.get(link).copied().ok_or_else(|| {
                    UrdfError::new(format!(
                        "joint `{}`: its {role} link `{}` does not exist",
                        shown(&joint.name),
                        shown(link)
                    ))
                })
            };
            let p = find("parent", &joint.parent.link)?;
            let c = find("child", &joint.child.link)?;
            if p == c {
                return Err(UrdfError::new(format!(
                    "closed loop: joint `{}` joins link `{}` to itself",
                    shown(&joint.name),
                    shown(&joint.child.link)
                )));
            }
            if let Some((q, k)) = parent[c] {
                return Err(UrdfError::new(format!(
                    "link `{}` has two parents, `{}` (joint `{}`) and `{}` (joint `{}`): a closed \
                     loop, which a tree of links cannot hold",
                    shown(&robot.links[c].name),
                    shown(&robot.links[q].name),
                    shown(&robot.joints[k].name),
                    shown(&robot.links[p].name),
                    shown(&joint.name)
                )));
            }
            parent[c] = Some((p, j));
            children[p].push((c, j));
        }

        // One root, from which every link is reached.
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] => return Err(loop_error(robot, &parent, 0)),
            many => {
                let names: Vec<String> = many
                    .iter()
                    .map(|&l| format!("`{}`", shown(&robot.links[l].name)))
                    .collect();
                return Err(UrdfError::new(format!(
                    "more than one root link: {} (a URDF's links must form one tree)",
                    names.join(", ")
                )));
            }
        };
        // Parents before children, and otherwise the URDF's order of joints (the order of `tau`,
        // SPEC section 9): the first joint in that order whose parent is placed comes next.
        let mut order = Vec::with_capacity(robot.links.len() - 1);
        let mut ready: BinaryHeap<Reverse<(usize, usize)>> = children[root]
            .iter()
            .map(|&(l, j)| Reverse((j, l)))
            .collect();
        while let Some(Reverse((joint, link))) = ready.pop() {
            order.push((link, joint));
            ready.extend(children[link].iter().map(|&(l, j)| Reverse((j, l))));
        }
        if order.len() + 1 < robot.links.len() {
            let mut reached = vec![false; robot.links.len()];
            reached[root] = true;
            for &(l, _) in &order {
                reached[l] = true;
            }
            let stray = reached.iter().position(|r| !r).unwrap_or(0);
            return Err(loop_error(robot, &parent, stray));
        }
        Ok(Tree {
            root,
            order,
            parent,
            link_ids,
            joint_ids,
        })
    }

    /// The frame name of a link: the root is `0`.
    fn frame(&self, link: usize) -> &str {
        if link == self.root {
            "0"
        } else {
            &self.link_ids[link]
        }
    }

    /// The joints from the root down to a link, root first.
    fn path(&self, mut link: usize) -> Vec<usize> {
        let mut joints = Vec::new();
        while let Some((p, j)) = self.parent[link] {
            joints.push(j);
            link = p;
        }
        joints.reverse();
        joints
    }

    /// The bodies, by link: each link that moves (or the root) with the massive links rigidly
    /// on it by fixed joints, lumped into one body in its frame (the mass their sum, the centre
    /// their centre, the inertia about it by the parallel-axis theorem, each member's turned into
    /// the frame by the fixed joints' rotations); `None` for a link on a fixed joint, and for a
    /// link that carries no mass. A link on a fixed joint is so no body of its own, which would
    /// add to every entry inboard of it.
    fn lumped(&self, robot: &Robot) -> Vec<Option<Lumped>> {
        let n = robot.links.len();
        // Each link's carrier, and the rigid transform from the link's frame to the carrier's:
        // x_carrier = o + R x_link.
        let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut carrier: Vec<(usize, [[f64; 3]; 3], [f64; 3])> =
            (0..n).map(|l| (l, identity, [0.0; 3])).collect();
        for &(link, j) in &self.order {
            let joint = &robot.joints[j];
            if joint.joint_type != JointType::Fixed {
                continue;
            }
            let parent = self.parent[link].map_or(self.root, |(p, _)| p);
            let (c, r, o) = carrier[parent];
            let turned = mat_mul(&r, &rotation(joint.origin.rpy.0));
            let at = add(&o, &mat_vec(&r, &joint.origin.xyz.0));
            carrier[link] = (c, turned, at);
        }
        let mut members: Vec<Vec<(usize, Option<usize>)>> = vec![Vec::new(); n];
        for link in std::iter::once(self.root).chain(self.order.iter().map(|&(l, _)| l)) {
            if robot.links[link].inertial.mass.value != 0.0 {
                let joint = self.parent[link].map(|(_, j)| j);
                members[carrier[link].0].push((link, joint));
            }
        }
        (0..n)
            .map(|c| {
                let m = &members[c];
                if m.is_empty() {
                    return None;
                }
                if let [(only, _)] = m[..] {
                    if only == c {
                        let i = &robot.links[c].inertial;
                        return Some(Lumped {
                            mass: i.mass.value,
                            centre: i.origin.xyz.0,
                            inertia: inertia(robot, c),
                            members: vec![(c, 0)],
                        });
                    }
                }
                // Each member's mass, centre and inertia in the carrier's frame.
                let parts: Vec<(f64, [f64; 3], [[f64; 3]; 3])> = m
                    .iter()
                    .map(|&(l, _)| {
                        let (_, r, o) = carrier[l];
                        let i = &robot.links[l].inertial;
                        let centre = add(&o, &mat_vec(&r, &i.origin.xyz.0));
                        let turned = mat_mul(&mat_mul(&r, &inertia(robot, l)), &transpose(&r));
                        (i.mass.value, centre, turned)
                    })
                    .collect();
                let mass: f64 = parts.iter().map(|p| p.0).sum();
                let mut centre = [0.0; 3];
                for (k, c) in centre.iter_mut().enumerate() {
                    *c = parts.iter().map(|p| p.0 * p.1[k]).sum::<f64>() / mass;
                }
                let mut total = [[0.0; 3]; 3];
                for (pm, pc, pi) in &parts {
                    let d = [pc[0] - centre[0], pc[1] - centre[1], pc[2] - centre[2]];
                    let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    for a in 0..3 {
                        for b in 0..3 {
                            let delta = if a == b { dd } else { 0.0 };
                            total[a][b] += pi[a][b] + pm * (delta - d[a] * d[b]);
                        }
                    }
                }
                // Symmetric exactly, and the noise of floating point written as zero.
                let inertia = tidy_tensor(&std::array::from_fn(|a| {
                    std::array::from_fn(|b| total[a.min(b)][a.max(b)])
                }));
                let length = centre.iter().fold(0.0f64, |s, x| s.max(x.abs()));
                // The carrier first (a massless carrier is none of them), then the lumped links.
                let mut listed: Vec<(usize, usize)> = Vec::new();
                if m[0].0 != c {
                    listed.push((c, 0));
                }
                listed.extend(m.iter().map(|&(l, j)| (l, j.unwrap_or(0))));
                Some(Lumped {
                    mass,
                    centre: centre.map(|x| tidy(x, length)),
                    inertia,
                    members: listed,
                })
            })
            .collect()
    }

    /// The bodies ([`Tree::lumped`]), or an error unless every number of them is one the model
    /// language holds: the URDF's numbers are each checked, but a sum of their products may
    /// pass 1e38.
    fn bodies(&self, robot: &Robot) -> Result<Vec<Option<Lumped>>, UrdfError> {
        let bodies = self.lumped(robot);
        for (link, body) in bodies.iter().enumerate() {
            let Some(body) = body else { continue };
            let numbers = std::iter::once(body.mass)
                .chain(body.centre)
                .chain(body.inertia.iter().flatten().copied());
            if let Some(x) = numbers
                .into_iter()
                .find(|x| crate::parse::decimal(&number(x.abs())).is_none())
            {
                return Err(UrdfError::new(format!(
                    "link `{}`: with the links rigidly on it lumped in, its body has the number \
                     {x:e}, which a model cannot hold (at most 38 digits before the point)",
                    shown(&robot.links[link].name)
                )));
            }
        }
        Ok(bodies)
    }

    /// The model text, with the gravity given and the bodies of [`Tree::bodies`], by link.
    fn write(
        &self,
        robot: &Robot,
        base: Base,
        gravity: Option<[f64; 3]>,
        lumped: &[Option<Lumped>],
    ) -> String {
        let mut out = String::new();
        let root = &robot.links[self.root];
        let _ = writeln!(
            out,
            "// The URDF robot `{}` on a {base} base, as a jointed model: written by `dtilde import`.",
            shown(&robot.name)
        );
        out.push_str(
            "// The link constants are the URDF's numbers; each moving joint J has the inputs q_J, qd_J, qdd_J.\n\n",
        );

        // Frames.
        out.push_str("/// The world frame.\nframe A;\n");
        let base_doc = match base {
            Base::Fixed => "fixed in A, with the same origin".to_string(),
            Base::Planar => "on a planar base: the joints base_x, base_y, base_yaw".to_string(),
            Base::Floating => {
                "on a floating base: base_p, base_R, base_v, dA_base_v, Omega, d0_Omega".to_string()
            }
        };
        let _ = writeln!(
            out,
            "/// The root link `{}`, {base_doc}.\nframe 0 in A {base};",
            shown(&root.name)
        );
        for &(link, j) in &self.order {
            let joint = &robot.joints[j];
            let (kind, moving) = kind(&joint.joint_type);
            let jid = &self.joint_ids[j];
            let _ = writeln!(
                out,
                "/// The link `{}`, on the {} joint `{}` from `{}`.",
                shown(&robot.links[link].name),
                urdf_type(&joint.joint_type),
                shown(&joint.name),
                shown(&joint.parent.link)
            );
            let parent = self.parent[link].map_or(self.root, |(p, _)| p);
            let _ = write!(
                out,
                "frame {} in {} {kind} {jid} {{ origin o_{jid}; ",
                self.frame(link),
                self.frame(parent)
            );
            if joint.origin.rpy.iter().any(|&x| x != 0.0) {
                let _ = write!(out, "rpy {}; ", vector(&joint.origin.rpy.0));
            }
            if moving {
                let _ = write!(out, "axis a_{jid}; ");
            }
            out.push_str("}\n");
        }

        // Constants, link by link in tree order: the joint above it, then its inertial.
        for link in std::iter::once(self.root).chain(self.order.iter().map(|&(l, _)| l)) {
            let mut block = String::new();
            let name = shown(&robot.links[link].name);
            if let Some((p, j)) = self.parent[link] {
                let joint = &robot.joints[j];
                let jid = &self.joint_ids[j];
                let parent_name = shown(&robot.links[p].name);
                let _ = writeln!(
                    block,
                    "/// The origin of joint `{}`: from `{parent_name}`'s origin to `{name}`'s, in \
                     `{parent_name}`'s frame.\nvector o_{jid} = {} fixed in {};",
                    shown(&joint.name),
                    vector(&joint.origin.xyz.0),
                    self.frame(p)
                );
                if kind(&joint.joint_type).1 {
                    let _ = writeln!(
                        block,
                        "/// The axis of joint `{}`, a unit vector in `{name}`'s frame.\nvector \
                         a_{jid} = {} fixed in {};",
                        shown(&joint.name),
                        vector(&unit(&joint.axis.xyz.0)),
                        self.frame(link)
                    );
                }
            }
            if let Some(body) = &lumped[link] {
                let lid = &self.link_ids[link];
                let frame = self.frame(link);
                let inertial = &robot.links[link].inertial;
                let rpy = inertial.origin.rpy.0;
                let turned = if body.members.len() == 1 && rpy.iter().any(|&x| x != 0.0) {
                    format!(
                        " (the URDF's, about axes turned by its inertial rpy {}: R I R^T)",
                        vector(&rpy)
                    )
                } else {
                    String::new()
                };
                let with = if body.members.len() > 1 {
                    let others: Vec<String> = body.members[1..]
                        .iter()
                        .map(|&(l, j)| {
                            format!(
                                "`{}` (fixed joint `{}`)",
                                shown(&robot.links[l].name),
                                shown(&robot.joints[j].name)
                            )
                        })
                        .collect();
                    format!(", with {} rigidly on it lumped in", others.join(", "))
                } else {
                    String::new()
                };
                let _ = writeln!(
                    block,
                    "/// `{name}`'s mass{with}.\nscalar m_{lid} = {};\n/// `{name}`'s centre of \
                     mass{with}: from its origin, in its frame.\nvector c_{lid} = {} fixed in \
                     {frame};\n/// `{name}`'s inertia about its centre of mass{with}, in its \
                     frame{turned}.\ntensor I_{lid} = {} fixed in {frame};",
                    number(body.mass),
                    vector(&body.centre),
                    tensor(&body.inertia)
                );
            }
            if !block.is_empty() {
                out.push('\n');
                out.push_str(&block);
            }
        }

        // Bodies.
        let bodies: Vec<usize> = std::iter::once(self.root)
            .chain(self.order.iter().map(|&(l, _)| l))
            .filter(|&l| lumped[l].is_some())
            .collect();
        if !bodies.is_empty() {
            out.push('\n');
        }
        for link in bodies {
            let lid = &self.link_ids[link];
            let mut at: Vec<String> = Vec::new();
            for j in self.path(link) {
                let jid = &self.joint_ids[j];
                at.push(format!("o_{jid}"));
                if robot.joints[j].joint_type == JointType::Prismatic {
                    at.push(format!("s_{jid}"));
                }
            }
            at.push(format!("c_{lid}"));
            let _ = writeln!(
                out,
                "/// The link `{}` as a body: `at` is its centre from the root link's origin.\n\
                 body {lid} in {} {{ mass m_{lid}; at {}; inertia I_{lid}; }}",
                shown(&robot.links[link].name),
                self.frame(link),
                at.join(" + ")
            );
        }

        if let Some(g) = gravity {
            let _ = writeln!(
                out,
                "\n// The acceleration of gravity in the world frame (`dtilde import --gravity`).\n\
                 gravity {} in A;",
                vector(&g)
            );
        }

        // Modes.
        let moving: Vec<usize> = self
            .order
            .iter()
            .map(|&(_, j)| j)
            .filter(|&j| kind(&robot.joints[j].joint_type).1)
            .collect();
        if !moving.is_empty() {
            let rates: Vec<String> = moving
                .iter()
                .map(|&j| format!("qd_{}", self.joint_ids[j]))
                .collect();
            let _ = writeln!(
                out,
                "\n/// The manipulator is fixed relative to the base: every joint's rate is zero.\n\
                 mode fixed {{ zero {}; }}",
                rates.join(", ")
            );
            let mut small: Vec<String> = Vec::new();
            match base {
                Base::Planar => small.push("qd_base_yaw".into()),
                Base::Floating => small.push("Omega".into()),
                Base::Fixed => {}
            }
            small.extend(
                moving
                    .iter()
                    .filter(|&&j| robot.joints[j].joint_type != JointType::Prismatic)
                    .map(|&j| format!("qd_{}", self.joint_ids[j])),
            );
            if !small.is_empty() {
                let whose = match base {
                    Base::Planar => "the revolute joints' rates and the base's yaw rate",
                    Base::Floating => "the revolute joints' rates and the base's angular velocity",
                    Base::Fixed => "the revolute joints' rates",
                };
                let _ = writeln!(
                    out,
                    "/// Angular rates are small ({whose}): terms of degree two or more in them \
                     drop.\nmode limited {{ small {} degree 2; }}",
                    small.join(", ")
                );
            }
        }
        out
    }
}

/// A link's body with the links rigidly on it lumped in: in the link's frame, the mass, the
/// centre from the link's origin and the inertia about the centre; the links whose mass it holds,
/// the carrier first (with its joint's index, unused for the carrier).
struct Lumped {
    mass: f64,
    centre: [f64; 3],
    inertia: [[f64; 3]; 3],
    members: Vec<(usize, usize)>,
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn mat_vec(a: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

fn transpose(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| a[j][i]))
}

fn add(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| a[i] + b[i])
}

/// The identifiers of the links or the joints, checked to be distinct.
fn identifiers<'a>(
    names: impl Iterator<Item = &'a str>,
    what: &str,
) -> Result<Vec<String>, UrdfError> {
    let mut seen: HashMap<String, &str> = HashMap::new();
    let mut ids = Vec::new();
    for name in names {
        let id = identifier(name);
        if let Some(first) = seen.get(&id) {
            return Err(UrdfError::new(if *first == name {
                format!("two {what} are named `{}`", shown(name))
            } else {
                format!(
                    "the {what} `{}` and `{}` collide: both become the identifier `{id}`",
                    shown(first),
                    shown(name)
                )
            }));
        }
        seen.insert(id.clone(), name);
        ids.push(id);
    }
    Ok(ids)
}

/// A link's name can name a frame and a body, and its numbers are finite.
fn check_link(link: &Link, id: &str) -> Result<(), UrdfError> {
    let name = shown(&link.name);
    if id.is_empty() {
        return Err(UrdfError::new("a link has an empty name"));
    }
    if id.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(UrdfError::new(format!(
            "link `{name}`: its identifier `{id}` starts with a digit, so it cannot name a frame"
        )));
    }
    if id == "A" {
        return Err(UrdfError::new(format!(
            "link `{name}` collides with the world frame `A`"
        )));
    }
    let i = &link.inertial;
    let numbers = [i.mass.value, i.inertia.ixx, i.inertia.ixy, i.inertia.ixz]
        .into_iter()
        .chain([i.inertia.iyy, i.inertia.iyz, i.inertia.izz])
        .chain(i.origin.xyz.0)
        .chain(i.origin.rpy.0);
    if numbers.into_iter().any(|x| !x.is_finite()) {
        return Err(UrdfError::new(format!(
            "link `{name}`: its inertial has a number that is not finite"
        )));
    }
    if i.mass.value < 0.0 {
        return Err(UrdfError::new(format!(
            "link `{name}`: its mass {} is negative",
            number(i.mass.value)
        )));
    }
    let t = &i.inertia;
    if i.mass.value == 0.0 {
        // Massless: none of its inertial is written, so an inertia would be lost.
        let moments = [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
        if moments.iter().any(|&x| x != 0.0) {
            return Err(UrdfError::new(format!(
                "link `{name}`: its mass is zero but its inertia is not (ixx, ixy, ixz, iyy, \
                 iyz, izz = {}): a link without mass has no inertia; give it its mass, or a zero \
                 inertia, in the URDF",
                moments.map(number).join(", ")
            )));
        }
        return Ok(());
    }
    let written = [
        ("mass", i.mass.value),
        ("inertia ixx", t.ixx),
        ("inertia ixy", t.ixy),
    ]
    .into_iter()
    .chain([("inertia ixz", t.ixz), ("inertia iyy", t.iyy)])
    .chain([("inertia iyz", t.iyz), ("inertia izz", t.izz)])
    .chain(i.origin.xyz.0.map(|x| ("inertial origin xyz", x)));
    held(&format!("link `{name}`"), written)?;
    // After `held`, which bounds each number below 1e38, so that the moments' sum is finite.
    physical_inertia(&name, i)
}

/// The most a link's principal moments may break the triangle inequality, as a fraction of their
/// sum: twice what rounding each of the URDF's numbers to four significant digits can do (5e-4;
/// a disc's 0.0104, 0.0104 and 0.0208 written as 0.01041, 0.01041 and 0.02083 is 2.4e-4 past),
/// where a wrong axis, a typo or a slip of units is far past it (1, 1 and 3: 0.2).
const TRIANGLE_TOLERANCE: f64 = 1e-3;

/// The sweeps the eigenvalue iteration may take before the inertia is an error: a 3×3 tensor
/// takes a handful.
const EIGEN_SWEEPS: usize = 1000;

/// A link's inertia is one that a distribution of mass has: its principal moments (about its
/// centre of mass) meet the triangle inequality, the largest at most the sum of the other two,
/// which also makes each of them nonnegative. A point mass (all zero) and a thin rod (one moment
/// zero, the others equal) are on the bound. Past it no body has the tensor; with a negative
/// moment, the kinetic energy of a turning link, and so M(q), can be negative too.
fn physical_inertia(name: &str, inertial: &urdf_rs::Inertial) -> Result<(), UrdfError> {
    let t = &inertial.inertia;
    let tensor = nalgebra::Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let Some(eigen) = tensor.try_symmetric_eigen(f64::EPSILON, EIGEN_SWEEPS) else {
        return Err(UrdfError::new(format!(
            "link `{name}`: the principal moments of its inertia were not found in \
             {EIGEN_SWEEPS} sweeps"
        )));
    };
    let mut moments: [f64; 3] = eigen.eigenvalues.into();
    moments.sort_by(f64::total_cmp);
    let [a, b, c] = moments;
    let sum = a.abs() + b.abs() + c.abs();
    let tolerance = TRIANGLE_TOLERANCE * sum;
    if c - (a + b) <= tolerance {
        return Ok(());
    }
    // Rounded to 15 significant digits, zero below 1e-12 of the moments' sum, so that an
    // eigenvalue's last bits do not show.
    let shown = |x: f64| {
        let x = tidy(x, sum);
        number(format!("{x:.14e}").parse().unwrap_or(x))
    };
    let negative = if a < -tolerance {
        format!(
            ", and {} is negative, so that M(q) may not be positive definite",
            shown(a)
        )
    } else {
        String::new()
    };
    Err(UrdfError::new(format!(
        "link `{name}`: its inertia is not one that a body has: its principal moments {}, {} and \
         {} break the triangle inequality ({} is more than {} + {}){negative}; correct it in the \
         URDF",
        shown(a),
        shown(b),
        shown(c),
        shown(c),
        shown(a),
        shown(b)
    )))
}

/// An error unless the model language reads each of the named numbers exactly: it reads a
/// decimal as a rational of 128-bit integers (docs/joints-language.md), so that a number needs
/// at most 38 digits after the point and 38 before it.
fn held<'a>(
    whose: &str,
    numbers: impl IntoIterator<Item = (&'a str, f64)>,
) -> Result<(), UrdfError> {
    let unheld = numbers
        .into_iter()
        .find(|&(_, x)| crate::parse::decimal(&shortest(x.abs())).is_none());
    match unheld {
        None => Ok(()),
        Some((what, x)) => Err(UrdfError::new(format!(
            "{whose}: its {what} {} cannot be written exactly in a model, which reads a number \
             with at most 38 digits after the point and 38 before it: round it in the URDF",
            shortest(x)
        ))),
    }
}

/// A joint is one the language has, and its numbers are finite; a moving joint's axis is not zero.
fn check_joint(joint: &Joint, id: &str, base: Base) -> Result<(), UrdfError> {
    let name = shown(&joint.name);
    if joint.mimic.is_some() {
        return Err(UrdfError::new(format!(
            "joint `{name}` is a mimic joint, which a jointed model cannot hold (each joint has \
             coordinates of its own)"
        )));
    }
    if id.is_empty() {
        return Err(UrdfError::new(format!(
            "a joint has an empty name: the joint from link `{}` to `{}`",
            shown(&joint.parent.link),
            shown(&joint.child.link)
        )));
    }
    if id.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(UrdfError::new(format!(
            "joint `{name}`: its identifier `{id}` starts with a digit, so it cannot name a joint"
        )));
    }
    let unsupported = match joint.joint_type {
        JointType::Floating => Some("floating"),
        JointType::Planar => Some("planar"),
        JointType::Spherical => Some("spherical"),
        _ => None,
    };
    if let Some(t) = unsupported {
        return Err(UrdfError::new(format!(
            "joint `{name}` is of type {t}, which is not supported inside the tree (only \
             revolute, continuous, prismatic and fixed; a floating or planar root is `--base`)"
        )));
    }
    if base == Base::Planar && PLANAR_JOINTS.contains(&id) {
        return Err(UrdfError::new(format!(
            "joint `{name}` collides with the planar base's joint `{id}`"
        )));
    }
    if base != Base::Fixed && BASE_ENTRIES.contains(&id) {
        return Err(UrdfError::new(format!(
            "joint `{name}` collides with the {base} base: its entry of tau, `tau_{id}`, is the \
             base's"
        )));
    }
    let numbers = joint.origin.xyz.0.into_iter().chain(joint.origin.rpy.0);
    if numbers.into_iter().any(|x| !x.is_finite()) {
        return Err(UrdfError::new(format!(
            "joint `{name}`: its origin has a number that is not finite"
        )));
    }
    let origin = joint.origin.xyz.0.map(|x| ("origin xyz", x));
    let rpy = joint.origin.rpy.0.map(|x| ("origin rpy", x));
    held(&format!("joint `{name}`"), origin.into_iter().chain(rpy))?;
    if kind(&joint.joint_type).1 {
        let a = joint.axis.xyz.0;
        if a.iter().any(|x| !x.is_finite()) {
            return Err(UrdfError::new(format!(
                "joint `{name}`: its axis has a number that is not finite"
            )));
        }
        if a.iter().all(|&x| x == 0.0) {
            return Err(UrdfError::new(format!("joint `{name}` has a zero axis")));
        }
    }
    Ok(())
}

/// The error of a closed loop through `start`: the links met following the parents from it,
/// until one repeats.
fn loop_error(robot: &Robot, parent: &[Option<(usize, usize)>], start: usize) -> UrdfError {
    let mut seen = vec![false; robot.links.len()];
    let mut path = Vec::new();
    let mut link = start;
    while !seen[link] {
        seen[link] = true;
        path.push(link);
        match parent[link] {
            Some((p, _)) => link = p,
            None => break,
        }
    }
    // The loop itself: from the first visit of the repeated link on.
    let from = path.iter().position(|&l| l == link).unwrap_or(0);
    let mut names: Vec<String> = path[from..]
        .iter()
        .rev()
        .map(|&l| format!("`{}`", shown(&robot.links[l].name)))
        .collect();
    if let Some(first) = names.first().cloned() {
        names.push(first);
    }
    UrdfError::new(format!(
        "closed loop: the links {} have no root (a URDF's links must form one tree)",
        names.join(" -> ")
    ))
}

/// A joint type as the URDF names it.
fn urdf_type(t: &JointType) -> &'static str {
    match t {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

/// A joint type's keyword in the model language, and whether it moves.
fn kind(t: &JointType) -> (&'static str, bool) {
    match t {
        JointType::Revolute | JointType::Continuous => ("revolute", true),
        JointType::Prismatic => ("prismatic", true),
        // The rest were rejected by `check_joint`.
        _ => ("fixed", false),
    }
}

/// A link's inertia tensor about its centre, in the link frame: the URDF's (in the inertial
/// origin's frame) turned by its rpy, R I Rᵀ.
fn inertia(robot: &Robot, link: usize) -> [[f64; 3]; 3] {
    let i = &robot.links[link].inertial;
    let t = &i.inertia;
    let given = [
        [t.ixx, t.ixy, t.ixz],
        [t.ixy, t.iyy, t.iyz],
        [t.ixz, t.iyz, t.izz],
    ];
    let rpy = i.origin.rpy.0;
    if rpy.iter().all(|&x| x == 0.0) {
        return given;
    }
    let r = rotation(rpy);
    let mut turned = [[0.0; 3]; 3];
    for (a, row) in turned.iter_mut().enumerate() {
        for (b, entry) in row.iter_mut().enumerate() {
            // Only the upper triangle is computed, and mirrored: the result is exactly symmetric.
            let (a, b) = (a.min(b), a.max(b));
            *entry = (0..3)
                .flat_map(|k| (0..3).map(move |l| (k, l)))
                .map(|(k, l)| r[a][k] * given[k][l] * r[b][l])
                .sum();
        }
    }
    tidy_tensor(&turned)
}

/// An inertia computed in floating point with its noise written as zero: an entry off the
/// diagonal below 1e-12 of √(I_aa I_bb), the scale the two moments give it (a principal moment
/// far smaller than the others, as a rod's about its axis, is no noise, and the diagonal is kept
/// as computed).
fn tidy_tensor(t: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|a| {
        std::array::from_fn(|b| {
            if a == b {
                t[a][a]
            } else {
                tidy(t[a][b], (t[a][a] * t[b][b]).abs().sqrt())
            }
        })
    })
}

/// R = Rz(y) Ry(p) Rx(r), URDF's convention.
pub fn rotation([r, p, y]: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// A nonzero axis made a unit vector, each component a / |a| rounded once (but for a quotient
/// within about 2^-100 of halfway between two doubles): the norm is carried in two doubles, so
/// that `1 1 0` gives the double nearest 1/√2, where a / fl(|a|) was the one below it.
fn unit(a: &[f64; 3]) -> [f64; 3] {
    // Scaled by its largest component first, so that the squares neither overflow nor vanish.
    let big = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let s = a.map(|x| x / big);
    // The sum of squares as hi + lo, each square's rounding error recovered by a fused
    // multiply-add, and its square root as root + low (one Newton step on the residual).
    let (mut hi, mut lo) = (0.0f64, 0.0f64);
    for x in s {
        let square = x * x;
        let error = x.mul_add(x, -square);
        let sum = hi + square;
        // Two-sum: what the addition rounded off.
        let lost = (hi - (sum - (sum - hi))) + (square - (sum - hi));
        hi = sum;
        lo += error + lost;
    }
    let root = hi.sqrt();
    let low = ((hi - root * root) + lo - root.mul_add(root, -(root * root))) / (2.0 * root);
    s.map(|x| {
        let q = x / root;
        // x / (root + low) = q + (x − q root − q low) / root, to first order in low / root.
        let rest = (-q).mul_add(root, x) - q * low;
        tidy(q + rest / root, 1.0)
    })
}

/// A computed number as computed, but zero where it is below 1e-12 of `scale`: the noise of
/// floating point (a quarter turn's cosine, 6e-17) does not show.
fn tidy(x: f64, scale: f64) -> f64 {
    if x.abs() <= 1e-12 * scale {
        0.0
    } else {
        x
    }
}

/// A number as the model language reads it: Rust's shortest round-trip form, `-0` as `0`.
fn shortest(x: f64) -> String {
    if x == 0.0 {
        "0.0".into()
    } else {
        format!("{x:?}")
    }
}

/// A number as written in the model: its shortest round-trip form where the model language
/// holds it exactly (every number of the URDF's own, which [`held`] checks), and a computed one
/// that it does not (an inertia of about 1e-24, turned or lumped: more than 38 digits after the
/// point) rounded to 38 digits after the point, the most the language reads.
fn number(x: f64) -> String {
    let exact = shortest(x);
    if crate::parse::decimal(exact.trim_start_matches('-')).is_some() {
        return exact;
    }
    let rounded = format!("{x:.38}");
    let rounded = rounded.trim_end_matches('0');
    if rounded
        .trim_start_matches('-')
        .trim_matches(|c| c == '0' || c == '.')
        .is_empty()
    {
        "0.0".into()
    } else if let Some(whole) = rounded.strip_suffix('.') {
        format!("{whole}.0")
    } else {
        rounded.to_owned()
    }
}

fn vector(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", number(v[0]), number(v[1]), number(v[2]))
}

fn tensor(t: &[[f64; 3]; 3]) -> String {
    format!("[{}, {}, {}]", vector(&t[0]), vector(&t[1]), vector(&t[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A URDF of the given links and joints (each given as its XML).
    fn urdf(body: &str) -> String {
        format!("<?xml version=\"1.0\"?>\n<robot name=\"test\">\n{body}\n</robot>\n")
    }

    fn link(name: &str) -> String {
        format!(
            "<link name=\"{name}\"><inertial><mass value=\"1\"/>\
             <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
        )
    }

    fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
        format!(
            "<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/>\
             <child link=\"{child}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 0 1\"/></joint>"
        )
    }

    fn error(text: &str) -> String {
        match model_text(text, Base::Planar) {
            Ok(model) => panic!("accepted:\n{model}"),
            Err(e) => e.to_string(),
        }
    }

    fn assert_names(message: &str, words: &[&str]) {
        assert!(!message.contains('\n'), "{message}");
        for w in words {
            assert!(message.contains(w), "`{message}` does not name {w}");
        }
    }

    #[test]
    fn base_from_str() {
        assert_eq!("fixed".parse::<Base>(), Ok(Base::Fixed));
        assert_eq!("planar".parse::<Base>(), Ok(Base::Planar));
        assert_eq!("floating".parse::<Base>(), Ok(Base::Floating));
        let e = "wheeled".parse::<Base>().unwrap_err();
        assert_names(e.message(), &["`wheeled`", "fixed, planar or floating"]);
    }

    #[test]
    fn identifiers_replace_every_other_character() {
        assert_eq!(identifier("arm/link-1.b"), "arm_link_1_b");
        assert_eq!(identifier("élan"), "_lan");
        assert_eq!(identifier("ok_9"), "ok_9");
    }

    #[test]
    fn writes_a_two_link_arm() {
        let text = urdf(&format!(
            "{}{}{}{}{}",
            link("base"),
            link("l1"),
            link("l2"),
            joint("j1", "continuous", "base", "l1"),
            joint("j2", "prismatic", "l1", "l2")
        ));
        let model = model_text(&text, Base::Planar).unwrap();
        for line in [
            "frame A;",
            "frame 0 in A planar;",
            "frame l1 in 0 revolute j1 { origin o_j1; axis a_j1; }",
            "frame l2 in l1 prismatic j2 { origin o_j2; axis a_j2; }",
            "vector o_j1 = [0.0, 0.0, 0.1] fixed in 0;",
            "vector a_j2 = [0.0, 0.0, 1.0] fixed in l2;",
            "scalar m_l1 = 1.0;",
            "vector c_l1 = [0.0, 0.0, 0.0] fixed in l1;",
            "tensor I_l2 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] fixed in l2;",
            "body base in 0 { mass m_base; at c_base; inertia I_base; }",
            "body l1 in l1 { mass m_l1; at o_j1 + c_l1; inertia I_l1; }",
            "body l2 in l2 { mass m_l2; at o_j1 + o_j2 + s_j2 + c_l2; inertia I_l2; }",
            "mode fixed { zero qd_j1, qd_j2; }",
            "mode limited { small qd_base_yaw, qd_j1 degree 2; }",
        ] {
            assert!(model.lines().any(|l| l == line), "no `{line}` in\n{model}");
        }
        assert!(model.starts_with("// The URDF robot `test` on a planar base"));
        let fixed = model_text(&text, Base::Fixed).unwrap();
        assert!(fixed.contains("frame 0 in A fixed;"));
        assert!(fixed.contains("mode limited { small qd_j1 degree 2; }"));
        let floating = model_text(&text, Base::Floating).unwrap();
        assert!(floating.contains("frame 0 in A floating;"));
    }

    /// The engine reads what the writer writes: prismatic slides, branches, massless links, fixed
    /// joints with rpy, every base.
    #[test]
    fn written_models_parse() {
        let arm = urdf(&format!(
            "{}{}{}<link name=\"tool\"/>{}{}{}{}<joint name=\"weld\" type=\"fixed\">\
             <parent link=\"l1\"/><child link=\"tool\"/><origin xyz=\"0.1 0 0\" rpy=\"0.3 0 0\"/>\
             </joint>",
            link("base"),
            link("l1"),
            link("l2"),
            link("side"),
            joint("j1", "continuous", "base", "l1"),
            joint("j2", "prismatic", "l1", "l2"),
            joint("j3", "revolute", "base", "side")
        ));
        let still = urdf(&format!(
            "{}<link name=\"tool\"/>{}",
            link("base"),
            joint("weld", "fixed", "base", "tool")
        ));
        let slide = urdf(&format!(
            "<link name=\"rail\"/>{}{}",
            link("cart"),
            joint("s", "prismatic", "rail", "cart")
        ));
        for text in [&arm, &still, &slide] {
            for base in [Base::Fixed, Base::Planar, Base::Floating] {
                let model = model_text(text, base).unwrap();
                if let Err(e) = crate::Model::parse(&model) {
                    panic!("{base}: {e}\n{model}");
                }
            }
        }
    }

    #[test]
    fn frames_follow_the_urdf_order_of_joints_parents_first() {
        let frames = |joints: &str| {
            let text = urdf(&format!(
                "{}{}{}{}{joints}",
                link("base"),
                link("a"),
                link("a2"),
                link("b")
            ));
            let model = model_text(&text, Base::Fixed).unwrap();
            assert!(model.contains("body a2 in a2 { mass m_a2; at o_ja + o_ja2 + c_a2;"));
            model
                .lines()
                .filter_map(|l| l.strip_prefix("frame "))
                .map(|l| l.split(' ').next().unwrap_or("").to_string())
                .collect::<Vec<_>>()
        };
        let (ja, ja2, jb) = (
            joint("ja", "revolute", "base", "a"),
            joint("ja2", "revolute", "a", "a2"),
            joint("jb", "revolute", "base", "b"),
        );
        // base -> a -> a2 and base -> b: the URDF's order where it puts parents first ...
        assert_eq!(
            frames(&format!("{ja}{jb}{ja2}")),
            ["A;", "0", "a", "b", "a2"]
        );
        assert_eq!(
            frames(&format!("{ja}{ja2}{jb}")),
            ["A;", "0", "a", "a2", "b"]
        );
        // ... and a child after its parent where the URDF lists it first.
        assert_eq!(
            frames(&format!("{ja2}{jb}{ja}")),
            ["A;", "0", "b", "a", "a2"]
        );
    }

    #[test]
    fn massless_links_have_no_body_and_a_still_model_no_modes() {
        let text = urdf(
            "<link name=\"world\"/><link name=\"tool\"><inertial><mass value=\"0\"/>\
             <inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link>\
             <joint name=\"weld\" type=\"fixed\"><parent link=\"world\"/><child link=\"tool\"/>\
             <origin xyz=\"1 2 3\" rpy=\"0 0 0.5\"/></joint>",
        );
        let model = model_text(&text, Base::Planar).unwrap();
        assert!(!model.contains("body "), "{model}");
        assert!(!model.contains("mode "), "{model}");
        assert!(!model.contains("m_"), "{model}");
        assert!(
            model.contains("frame tool in 0 fixed weld { origin o_weld; rpy [0.0, 0.0, 0.5]; }"),
            "{model}"
        );
        assert!(!model.contains("a_weld"), "{model}");
    }

    /// A link of mass zero with an inertia that is not zero is an error naming the link, where
    /// its inertia was dropped without a word; with a zero inertia it is massless (above).
    #[test]
    fn rejects_a_massless_link_with_an_inertia() {
        for (ixx, ixy) in [("0.1", "0"), ("0", "-0.02")] {
            let text = urdf(&format!(
                "<link name=\"world\"/><link name=\"tool\"><inertial><mass value=\"0\"/>\
                 <inertia ixx=\"{ixx}\" ixy=\"{ixy}\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/>\
                 </inertial></link><joint name=\"weld\" type=\"fixed\"><parent link=\"world\"/>\
                 <child link=\"tool\"/></joint>"
            ));
            assert_names(&error(&text), &["link `tool`", "mass is zero", "inertia"]);
        }
    }

    #[test]
    fn axes_are_normalised_and_inertias_turned() {
        let text = urdf(
            "<link name=\"b\"/><link name=\"c\"><inertial><origin xyz=\"0.1 0 0\" \
             rpy=\"0 0 1.5707963267948966\"/><mass value=\"2\"/>\
             <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"2\" iyz=\"0\" izz=\"3\"/></inertial></link>\
             <joint name=\"j\" type=\"revolute\"><parent link=\"b\"/><child link=\"c\"/>\
             <axis xyz=\"0 3 4\"/></joint>",
        );
        let model = model_text(&text, Base::Fixed).unwrap();
        assert!(
            model.contains("vector a_j = [0.0, 0.6, 0.8] fixed in c;"),
            "{model}"
        );
        // Turned a quarter about z, the x and y moments swap.
        assert!(
            model.contains("tensor I_c = [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]"),
            "{model}"
        );
        assert!(
            model.contains("vector c_c = [0.1, 0.0, 0.0] fixed in c;"),
            "{model}"
        );
        // A joint without an origin still has its (zero) origin constant.
        assert!(
            model.contains("vector o_j = [0.0, 0.0, 0.0] fixed in 0;"),
            "{model}"
        );
        assert!(model.contains("body c in c { mass m_c; at o_j + c_c; inertia I_c; }"));
    }

    /// The numbers computed here are written as the `f64` computed, to the last bit: an axis
    /// `1 1 0` is the double nearest 1/√2 (written to 15 digits, 0.707106781186547, its |a|² was
    /// 1 − 2e-15), and an inertia turned by an rpy is R I Rᵀ as computed.
    #[test]
    fn computed_numbers_are_written_to_the_last_bit() {
        let text = urdf(
            "<link name=\"b\"/><link name=\"c\"><inertial><origin rpy=\"0 0 0.5\"/>\
             <mass value=\"2\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"2\" iyz=\"0\" izz=\"3\"/>\
             </inertial></link><joint name=\"j\" type=\"revolute\"><parent link=\"b\"/>\
             <child link=\"c\"/><axis xyz=\"1 1 0\"/></joint>",
        );
        let model = model_text(&text, Base::Fixed).unwrap();
        let numbers = |head: &str| -> Vec<f64> {
            let line = model.lines().find(|l| l.starts_with(head)).unwrap();
            let value = &line[line.find('=').unwrap() + 1..line.find("fixed").unwrap()];
            value
                .split(['[', ']', ','])
                .filter(|s| !s.trim().is_empty())
                .map(|s| s.trim().parse().unwrap())
                .collect()
        };
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert_eq!(numbers("vector a_j ="), [h, h, 0.0], "{model}");
        let r = rotation([0.0, 0.0, 0.5]);
        let given = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]];
        let turned = numbers("tensor I_c =");
        for a in 0..3 {
            for b in 0..3 {
                let (i, j) = (a.min(b), a.max(b));
                let want: f64 = (0..3)
                    .flat_map(|k| (0..3).map(move |l| (k, l)))
                    .map(|(k, l)| r[i][k] * given[k][l] * r[j][l])
                    .sum();
                let want = if want.abs() <= 1e-12 * 3.0 { 0.0 } else { want };
                assert_eq!(turned[3 * a + b], want, "[{a}][{b}] in {model}");
            }
        }
        // Unit axes: |a|² is 1 within two roundings, and what is exact stays exact.
        for axis in [
            [1.0, 1.0, 0.0],
            [1.0, 2.0, 2.0],
            [0.3, -0.2, 0.9],
            [1e-3, 0.0, 7.0],
        ] {
            let u = unit(&axis);
            let norm2: f64 = u.iter().map(|x| x * x).sum();
            assert!(
                (norm2 - 1.0).abs() <= 2.0 * f64::EPSILON,
                "{axis:?}: {norm2}"
            );
        }
        assert_eq!(unit(&[1.0, 2.0, 2.0]), [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0]);
        assert_eq!(unit(&[0.0, 0.0, -5.0]), [0.0, 0.0, -1.0]);
    }

    #[test]
    fn turned_inertia_is_r_i_rt() {
        // A general rotation against an independent product, on a full tensor.
        let rpy = [0.1, 0.2, -0.3];
        let r = rotation(rpy);
        // R is orthonormal with determinant one.
        for a in 0..3 {
            for b in 0..3 {
                let dot: f64 = (0..3).map(|k| r[a][k] * r[b][k]).sum();
                assert!((dot - f64::from(u8::from(a == b))).abs() < 1e-15);
            }
        }
        // Rx(r) alone turns y into z by r.
        let rx = rotation([0.5, 0.0, 0.0]);
        assert!((rx[2][1] - 0.5f64.sin()).abs() < 1e-16 && (rx[1][1] - 0.5f64.cos()).abs() < 1e-16);
    }

    #[test]
    fn negative_zero_and_numbers() {
        assert_eq!(number(-0.0), "0.0");
        assert_eq!(number(1e-7), "1e-7");
        assert_eq!(number(-2.0), "-2.0");
        assert_eq!(tidy(0.09999999999999999, 1.0), 0.09999999999999999);
        assert_eq!(tidy(6e-17, 1.0), 0.0);
    }

    #[test]
    fn rejects_malformed_xml() {
        let e = error("<robot name=\"x\"><link name=\"a\"></robot>");
        assert_names(&e, &["malformed URDF"]);
    }

    /// Elements nested past `MAX_DEPTH` are an error naming the limit and the line, where the
    /// XML reader's recursion overflowed the stack (30000 levels aborted the process); at the
    /// limit the file is read.
    #[test]
    fn rejects_elements_nested_too_deep() {
        let nested =
            |levels: usize| format!("{}{}", "<foo>".repeat(levels), "</foo>".repeat(levels));
        for inside_a_link in [false, true] {
            let deep = nested(30_000);
            let body = if inside_a_link {
                format!("<link name=\"base\">\n{deep}</link>")
            } else {
                format!("<link name=\"base\"/>\n{deep}")
            };
            // The URDF's <robot> is on line 2, the nesting starts on line 4.
            assert_names(
                &error(&urdf(&body)),
                &["nest more than 256 deep", "line 4", "`<foo>`"],
            );
        }
        // <robot> and <link> are two of the 256 levels.
        let at_limit = urdf(&format!(
            "<link name=\"base\">{}</link>",
            nested(MAX_DEPTH - 2)
        ));
        assert!(model_text(&at_limit, Base::Fixed).is_ok());
        let past = urdf(&format!(
            "<link name=\"base\">{}</link>",
            nested(MAX_DEPTH - 1)
        ));
        assert_names(&error(&past), &["256", "line 3"]);
        // Comments, CDATA and attribute values with `>` or `/>` in them do not nest.
        let quoted = urdf(&format!(
            "<!-- <a><b> --><link name=\"a/>b>\"><![CDATA[<c><d>]]>{}</link>",
            nested(MAX_DEPTH - 2)
        ));
        assert!(model_text(&quoted, Base::Fixed).is_ok());
        // A comment in a DOCTYPE's internal subset may hold a quote: the scan reads past it, to
        // the nesting (it had taken `'` for the start of a string and stopped there, handing the
        // rest to urdf-rs unchecked, whose reader overflowed the stack).
        let doctype = format!(
            "<?xml version=\"1.0\"?>\n<!DOCTYPE robot [\n<!-- don't -->\n<?pi it's?>\n]>\n\
             <robot name=\"r\"><link name=\"a\"/>{}</robot>",
            nested(30_000)
        );
        assert_names(&error(&doctype), &["nest more than 256 deep", "line 6"]);
        // urdf-rs's reader ends a DOCTYPE at its first `>`, and reads what follows as elements,
        // even inside brackets or quotes: so does the scan, which had read on to the `]>` or
        // past the quotes and let 30000 nested elements through there.
        let robot = format!(
            "<robot name=\"r\"><link name=\"a\"/>{}</robot>",
            nested(30_000)
        );
        for (open, close) in [
            ("<!DOCTYPE robot [<!ENTITY e \"v\">", "]>"),
            ("<!DOCTYPE robot [<!-- c -->", "]>"),
            ("<!DOCTYPE robot SYSTEM 'x>", "'>"),
        ] {
            let text = format!("<?xml version=\"1.0\"?>\n{open}\n{robot}\n{close}\n");
            assert_names(&error(&text), &["nest more than 256 deep", "line 3"]);
        }
        // What the scan cannot read past is an error at its line, never left unchecked.
        for (text, words) in [
            (
                "<link name=\"a\"/><!-- open",
                &["line 3", "a comment", "-->"][..],
            ),
            ("<link name=\"a\"/><x a=b>", &["line 3", "starts no tag"]),
            (
                "<link name=\"a\"/><?pi",
                &["line 3", "a processing instruction", "?>"],
            ),
            ("<link name=\"a\"/><![CDATA[ x", &["line 3", "CDATA", "]]>"]),
        ] {
            assert_names(&error(&urdf(text)), words);
        }
    }

    /// A computed number the model language cannot hold exactly (an inertia of about 1e-24,
    /// turned: more than 38 digits after the point) is rounded to 38 digits after the point, so
    /// that the model it writes loads.
    #[test]
    fn a_tiny_computed_number_is_written_as_the_language_holds_it() {
        let text = urdf(
            "<link name=\"a\"/><link name=\"b\"><inertial><origin xyz=\"0 0 0.1\" \
             rpy=\"0 0 0.5\"/><mass value=\"1e-20\"/><inertia ixx=\"2e-23\" ixy=\"0\" ixz=\"0\" \
             iyy=\"3e-23\" iyz=\"0\" izz=\"4e-23\"/></inertial></link><joint name=\"q1\" \
             type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/>\
             </joint>",
        );
        let model = model_text(&text, Base::Fixed).unwrap();
        let loaded = crate::Model::parse(&model).unwrap_or_else(|e| panic!("{e}\n{model}"));
        // Its off-diagonal entry, −(3 − 2) 1e-23 sin(0.5) cos(0.5), kept to 38 places.
        let want = -1e-23 * 0.5f64.sin() * 0.5f64.cos();
        let line = model.lines().find(|l| l.starts_with("tensor I_b")).unwrap();
        let entry: f64 = line
            .split([',', '['])
            .nth(3)
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        assert!((entry - want).abs() <= 1e-38, "{entry} {want}");
        assert!(loaded.joints().is_ok());
    }

    /// A lumped body's numbers: a small principal moment beside large ones is kept (a rod of two
    /// masses 1000 apart, whose moment about its axis is 2e-7 against 5e5 about the others, had
    /// it written as zero, and its mass matrix singular), and a number past 1e38 is an error
    /// naming the link, not a model that does not load.
    #[test]
    fn lumped_numbers_are_kept_and_held() {
        let point = |name: &str, mass: &str| {
            format!(
                "<link name=\"{name}\"><inertial><mass value=\"{mass}\"/><inertia ixx=\"1e-7\" \
                 ixy=\"0\" ixz=\"0\" iyy=\"1e-7\" iyz=\"0\" izz=\"1e-7\"/></inertial></link>"
            )
        };
        let rod = |mass: &str, length: &str| {
            urdf(&format!(
                "<link name=\"a\"/>{}{}<joint name=\"q\" type=\"continuous\"><parent \
                 link=\"a\"/><child link=\"b\"/><axis xyz=\"1 0 0\"/></joint><joint name=\"f\" \
                 type=\"fixed\"><parent link=\"b\"/><child link=\"c\"/><origin \
                 xyz=\"{length} 0 0\"/></joint>",
                point("b", mass),
                point("c", mass)
            ))
        };
        let model = model_text(&rod("1", "1000"), Base::Fixed).unwrap();
        let line = model.lines().find(|l| l.starts_with("tensor I_b")).unwrap();
        assert!(line.contains("[[2e-7, 0.0, 0.0]"), "{line}");
        assert_names(
            &error(&rod("1e30", "100000")),
            &["link `b`", "lumped", "5e39", "38 digits"],
        );
    }

    /// A file past `MAX_URDF_BYTES` is an error naming the limit before anything reads it.
    #[test]
    fn rejects_a_file_too_large() {
        let mut text = urdf("<link name=\"base\"/>");
        text.push_str(&" ".repeat(MAX_URDF_BYTES));
        assert_names(&error(&text), &["64 MiB", "bytes"]);
    }

    #[test]
    fn rejects_a_mimic_joint() {
        let text = urdf(&format!(
            "{}{}{}{}<joint name=\"follower\" type=\"revolute\"><parent link=\"a\"/>\
             <child link=\"c\"/><mimic joint=\"j\"/></joint>",
            link("a"),
            link("b"),
            link("c"),
            joint("j", "revolute", "a", "b")
        ));
        assert_names(&error(&text), &["`follower`", "mimic"]);
    }

    #[test]
    fn rejects_a_link_with_two_parents() {
        let text = urdf(&format!(
            "{}{}{}{}{}{}",
            link("a"),
            link("b"),
            link("c"),
            joint("j1", "revolute", "a", "b"),
            joint("j2", "revolute", "b", "c"),
            joint("j3", "revolute", "a", "c")
        ));
        assert_names(
            &error(&text),
            &["`c`", "two parents", "`b`", "`a`", "`j2`", "`j3`"],
        );
    }

    #[test]
    fn rejects_a_closed_loop() {
        // A root `r` and a loop b -> c -> b that hangs from nothing.
        let text = urdf(&format!(
            "{}{}{}{}{}",
            link("r"),
            link("b"),
            link("c"),
            joint("j1", "revolute", "b", "c"),
            joint("j2", "revolute", "c", "b")
        ));
        assert_names(&error(&text), &["closed loop", "`b`", "`c`"]);
        // Every link with a parent: no root at all.
        let text = urdf(&format!(
            "{}{}{}{}",
            link("b"),
            link("c"),
            joint("j1", "revolute", "b", "c"),
            joint("j2", "revolute", "c", "b")
        ));
        assert_names(&error(&text), &["closed loop", "`b`", "`c`"]);
        let text = urdf(&format!(
            "{}{}",
            link("b"),
            joint("j", "revolute", "b", "b")
        ));
        assert_names(&error(&text), &["closed loop", "`j`", "`b`"]);
    }

    #[test]
    fn rejects_more_than_one_root() {
        let text = urdf(&format!("{}{}{}", link("a"), link("b"), link("c")));
        assert_names(&error(&text), &["more than one root", "`a`", "`b`", "`c`"]);
    }

    #[test]
    fn rejects_unsupported_joint_types() {
        for t in ["floating", "planar", "spherical"] {
            let text = urdf(&format!(
                "{}{}{}",
                link("a"),
                link("b"),
                joint("free", t, "a", "b")
            ));
            assert_names(&error(&text), &["`free`", t]);
        }
    }

    #[test]
    fn rejects_colliding_names() {
        let text = urdf(&format!(
            "{}{}{}{}{}",
            link("a"),
            link("arm-1"),
            link("arm_1"),
            joint("j1", "revolute", "a", "arm-1"),
            joint("j2", "revolute", "a", "arm_1")
        ));
        assert_names(&error(&text), &["`arm-1`", "`arm_1`", "collide"]);
        let text = urdf(&format!(
            "{}{}{}{}{}",
            link("a"),
            link("b"),
            link("c"),
            joint("j.1", "revolute", "a", "b"),
            joint("j 1", "revolute", "a", "c")
        ));
        assert_names(&error(&text), &["`j.1`", "`j 1`", "`j_1`"]);
        let text = urdf(&format!("{}{}", link("a"), link("a")));
        assert_names(&error(&text), &["two links", "`a`"]);
        let text = urdf(&format!(
            "{}{}{}",
            link("a"),
            link("b"),
            joint("base-yaw", "revolute", "a", "b")
        ));
        assert_names(&error(&text), &["`base-yaw`", "planar base"]);
        let text = urdf(&format!(
            "{}{}{}",
            link("r"),
            link("A"),
            joint("j", "revolute", "r", "A")
        ));
        assert_names(&error(&text), &["`A`", "world frame"]);
        let text = urdf(&format!(
            "{}{}{}",
            link("r"),
            link("1st"),
            joint("j", "revolute", "r", "1st")
        ));
        assert_names(&error(&text), &["`1st`", "digit"]);
    }

    /// A joint's name is written bare after its kind (`revolute NAME { ... }`), and its entry of
    /// tau is the equation `tau_NAME`: a name that cannot be either is an error, not a model that
    /// does not parse.
    #[test]
    fn rejects_joint_names_a_model_cannot_hold() {
        for (name, words) in [
            ("2nd", &["`2nd`", "digit"][..]),
            ("", &["empty name", "from link `a` to `b`"][..]),
            ("base_force", &["`base_force`", "`tau_base_force`"][..]),
            ("base-moment", &["`base-moment`", "`tau_base_moment`"][..]),
        ] {
            let text = urdf(&format!(
                "{}{}{}",
                link("a"),
                link("b"),
                joint(name, "revolute", "a", "b")
            ));
            assert_names(&error(&text), words);
            if name.starts_with("base") {
                assert_names(
                    &model_text(&text, Base::Floating).unwrap_err().to_string(),
                    words,
                );
                let fixed =
                    model_text(&text, Base::Fixed).expect("no base entries on a fixed base");
                assert!(crate::Model::parse(&fixed).is_ok(), "{fixed}");
            }
        }
    }

    #[test]
    fn rejects_missing_links() {
        let text = urdf(&format!(
            "{}{}",
            link("a"),
            joint("j", "revolute", "a", "ghost")
        ));
        assert_names(&error(&text), &["`j`", "child link `ghost` does not exist"]);
        let text = urdf(&format!(
            "{}{}",
            link("a"),
            joint("j", "revolute", "ghost", "a")
        ));
        assert_names(
            &error(&text),
            &["`j`", "parent link `ghost` does not exist"],
        );
        assert_names(&error(&urdf("")), &["no links"]);
    }

    /// What urdf-rs reads of a link or a joint, malformed, is an error naming the element, its
    /// line and the attribute, without serde's `custom:`; so is a vector with a word in it, which
    /// urdf-rs dropped (`0.1 abc 0 5` read as three numbers).
    #[test]
    fn malformed_attributes_name_the_element_and_the_line() {
        let inertial = |mass: &str, inertia: &str| {
            format!(
                "<link name=\"b\">\n<inertial>\n<origin xyz=\"0 0 0\"/>\n{mass}\n{inertia}\n\
                 </inertial>\n</link>"
            )
        };
        let good_mass = "<mass value=\"1\"/>";
        let good_inertia = "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>";
        let joint = |inner: &str| {
            format!(
                "<link name=\"a\"/>\n<joint name=\"j\" type=\"revolute\">\n<parent link=\"a\"/>\n\
                 <child link=\"b\"/>\n{inner}\n</joint>"
            )
        };
        // The body starts on line 3: `<link name="b">` or `<link name="a"/>`.
        let cases = [
            (
                format!(
                    "{}\n{}",
                    inertial(good_mass, good_inertia),
                    joint("<origin xyz=\"0.1 abc 0\"/>")
                ),
                &[
                    "line 14",
                    "joint `j`",
                    "origin",
                    "xyz `0.1 abc 0`",
                    "three numbers",
                ][..],
            ),
            (
                format!(
                    "{}\n{}",
                    inertial(good_mass, good_inertia),
                    joint("<origin rpy=\"0.1 abc 0 5\"/>")
                ),
                &["line 14", "joint `j`", "rpy `0.1 abc 0 5`", "three numbers"][..],
            ),
            (
                format!(
                    "{}\n{}",
                    inertial(good_mass, good_inertia),
                    joint("<axis xyz=\"0,0,1\"/>")
                ),
                &["line 14", "joint `j`", "axis", "xyz `0,0,1`"][..],
            ),
            (
                format!(
                    "{}\n{}",
                    inertial(good_mass, good_inertia),
                    joint("<axis/>")
                ),
                &["line 14", "joint `j`", "axis", "no `xyz`"][..],
            ),
            (
                inertial(good_mass, "<inertia ixx=\"1\" iyy=\"1\" izz=\"1\"/>"),
                &["line 7", "link `b`", "inertia", "no `ixy`"][..],
            ),
            (
                inertial(
                    good_mass,
                    "<inertia ixx=\"1 2\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>",
                ),
                &["line 7", "link `b`", "ixx `1 2`", "not a number"][..],
            ),
            (
                inertial("<mass/>", good_inertia),
                &["line 6", "link `b`", "mass", "no `value`"][..],
            ),
            (
                inertial("<mass value=\"abc\"/>", good_inertia),
                &["line 6", "link `b`", "value `abc`", "not a number"][..],
            ),
            (
                inertial("", good_inertia),
                &["line 4", "link `b`", "inertial", "no `<mass>`"][..],
            ),
            (
                inertial(good_mass, ""),
                &["line 4", "link `b`", "inertial", "no `<inertia>`"][..],
            ),
            (
                format!("{}\n{}", link("b"), joint("").replace("revolute", "hinge")),
                &[
                    "line 5",
                    "joint `j`",
                    "type `hinge`",
                    "revolute, continuous",
                ][..],
            ),
            (
                format!(
                    "{}\n{}",
                    link("b"),
                    joint("").replace("<parent link=\"a\"/>", "")
                ),
                &["line 5", "joint `j`", "no `<parent link"][..],
            ),
            (
                format!(
                    "{}\n{}",
                    link("b"),
                    joint("").replace("<child link=\"b\"/>", "<child/>")
                ),
                &["line 7", "joint `j`", "child", "no `link`"][..],
            ),
            (
                format!("{}\n{}", link("b"), joint("").replace(" name=\"j\"", "")),
                &["line 5", "a joint", "no `name`"][..],
            ),
        ];
        for (body, words) in cases {
            let message = error(&urdf(&body));
            assert_names(&message, words);
            assert_names(&message, &["malformed URDF"]);
            assert!(!message.contains("custom"), "{message}");
        }
        // What only urdf-rs finds keeps its message, without `custom:`.
        let limit = urdf(&format!(
            "{}\n{}",
            link("b"),
            joint("<limit lower=\"-1\" upper=\"1\" effort=\"1\"/>")
        ));
        let message = error(&limit);
        assert_names(&message, &["malformed URDF", "velocity"]);
        assert!(!message.contains("custom"), "{message}");
    }

    #[test]
    fn rejects_a_zero_axis_and_bad_numbers() {
        let text = urdf(&format!(
            "{}{}<joint name=\"j\" type=\"prismatic\"><parent link=\"a\"/><child link=\"b\"/>\
             <axis xyz=\"0 0 0\"/></joint>",
            link("a"),
            link("b")
        ));
        assert_names(&error(&text), &["`j`", "zero axis"]);
        let text = urdf(&format!(
            "{}{}<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>\
             <origin xyz=\"0 nan 0\"/></joint>",
            link("a"),
            link("b")
        ));
        assert_names(&error(&text), &["`j`", "not finite"]);
        let text = urdf(
            "<link name=\"a\"><inertial><mass value=\"-1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" \
             iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>",
        );
        assert_names(&error(&text), &["`a`", "negative"]);
    }

    /// An inertia whose principal moments break the triangle inequality (so that no distribution
    /// of mass has it) is an error naming the link and its moments, and a negative one;
    /// one on the bound, a point mass or a thin rod, and one turned by an rpy, are imported.
    #[test]
    fn rejects_an_inertia_no_body_has() {
        let robot = |inertia: &str, rpy: &str| {
            urdf(&format!(
                "{}<link name=\"b\"><inertial><origin rpy=\"{rpy}\"/><mass value=\"2\"/>\
                 <inertia {inertia}/></inertial></link><joint name=\"j\" type=\"revolute\">\
                 <parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/></joint>",
                link("a")
            ))
        };
        let zero_products = |d: [&str; 3]| {
            format!(
                "ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"",
                d[0], d[1], d[2]
            )
        };
        // 3 > 1 + 1; a negative moment; 2.01 > 1 + 1, 2.5e-3 of the sum past the bound (1e-3);
        // and a tensor whose diagonal meets the inequality but whose
        // principal moments (0, 0.5 and 4, the product of inertia ixy = 2 turning the first two)
        // do not.
        let unphysical = [
            (
                zero_products(["1", "1", "3"]),
                "1.0, 1.0 and 3.0",
                "(3.0 is more than 1.0 + 1.0)",
            ),
            (
                zero_products(["1", "-0.5", "1"]),
                "-0.5, 1.0 and 1.0",
                "-0.5 is negative, so that M(q)",
            ),
            (
                zero_products(["1", "1", "2.01"]),
                "1.0, 1.0 and 2.01",
                "(2.01 is more than 1.0 + 1.0)",
            ),
            (
                "ixx=\"2\" ixy=\"2\" ixz=\"0\" iyy=\"2\" iyz=\"0\" izz=\"0.5\"".to_owned(),
                "0.0, 0.5 and 4.0",
                "(4.0 is more than 0.0 + 0.5)",
            ),
        ];
        for (inertia, moments, inequality) in unphysical {
            for rpy in ["0 0 0", "0.3 -0.2 1.1"] {
                let message = error(&robot(&inertia, rpy));
                assert_names(
                    &message,
                    &[
                        "link `b`",
                        moments,
                        "triangle inequality",
                        inequality,
                        "the URDF",
                    ],
                );
            }
        }
        let physical = [
            zero_products(["0", "0", "0"]),
            zero_products(["1", "1", "0"]),
            zero_products(["0.0104", "0.0104", "0.0208"]),
            // Rounded past the bound by 2.4e-4 and by 2.5e-4 of the sum: within the tolerance.
            zero_products(["0.01041", "0.01041", "0.02083"]),
            zero_products(["1", "1", "2.001"]),
            zero_products(["1", "1", "2"]),
            "ixx=\"2\" ixy=\"0.3\" ixz=\"-0.2\" iyy=\"1.5\" iyz=\"0.1\" izz=\"1\"".to_owned(),
        ];
        for inertia in physical {
            for rpy in ["0 0 0", "0.3 -0.2 1.1"] {
                let text = robot(&inertia, rpy);
                assert!(
                    model_text(&text, Base::Planar).is_ok(),
                    "{inertia}, rpy {rpy}"
                );
            }
        }
    }

    /// A number the model language cannot read exactly is an error naming it, not a model that
    /// does not parse.
    #[test]
    fn rejects_numbers_a_model_cannot_hold() {
        let inertial = |mass: &str, ixy: &str, xyz: &str| {
            format!(
                "<link name=\"b\"><inertial><origin xyz=\"{xyz}\"/><mass value=\"{mass}\"/>\
                 <inertia ixx=\"1\" ixy=\"{ixy}\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>\
                 </inertial></link>"
            )
        };
        let robot = |b: String, origin: &str| {
            urdf(&format!(
                "{}{b}<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/>\
                 <child link=\"b\"/><origin {origin}/><axis xyz=\"0 0 1\"/></joint>",
                link("a")
            ))
        };
        let cases = [
            (
                inertial("1e-320", "0", "0 0 0"),
                "xyz=\"0 0 0\"",
                "link `b`: its mass 1e-320",
            ),
            (
                inertial("1", "-1.2345678901234567e-23", "0 0 0"),
                "xyz=\"0 0 0\"",
                "inertia ixy -1.2345678901234567e-23",
            ),
            (
                inertial("1", "0", "0 1e39 0"),
                "xyz=\"0 0 0\"",
                "inertial origin xyz 1e39",
            ),
            (
                inertial("1", "0", "0 0 0"),
                "xyz=\"0 0 1e308\"",
                "joint `j`: its origin xyz 1e308",
            ),
            (
                inertial("1", "0", "0 0 0"),
                "rpy=\"1e-40 0 0\"",
                "joint `j`: its origin rpy 1e-40",
            ),
        ];
        for (b, origin, words) in cases {
            assert_names(&error(&robot(b, origin)), &[words, "round it"]);
        }
        // At the bounds, and a massless link's inertial, which is not written.
        let text = robot(
            inertial("1e-38", "1.2345678901234567e-22", "0 1e38 0"),
            "xyz=\"0 0 0\"",
        );
        let model = model_text(&text, Base::Planar).unwrap();
        assert!(crate::Model::parse(&model).is_ok(), "{model}");
        let massless = "<link name=\"b\"><inertial><origin xyz=\"0 1e39 0\"/><mass value=\"0\"/>\
                        <inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/>\
                        </inertial></link>";
        let text = robot(massless.to_owned(), "xyz=\"0 0 0\"");
        assert!(model_text(&text, Base::Planar).is_ok());
    }

    #[test]
    fn names_in_comments_cannot_end_the_comment() {
        let text = urdf(&format!(
            "{}<link name=\"b&#10;frame evil;\"/>{}",
            link("a"),
            joint("j", "fixed", "a", "b&#10;frame evil;")
        ));
        let model = model_text(&text, Base::Fixed).unwrap();
        assert!(
            model.contains("frame b_frame_evil_ in 0 fixed j"),
            "{model}"
        );
        assert!(
            !model.lines().any(|l| l.starts_with("frame evil")),
            "{model}"
        );
        assert!(crate::Model::parse(&model).is_ok(), "{model}");
    }

    #[test]
    fn never_panics_on_garbage_or_truncated_files() {
        let whole = urdf(&format!(
            "{}{}{}{}{}",
            link("base"),
            link("l1"),
            link("l2"),
            joint("j1", "revolute", "base", "l1"),
            joint("j2", "prismatic", "l1", "l2")
        ));
        for cut in 0..whole.len() {
            if whole.is_char_boundary(cut) {
                let _ = model_text(&whole[..cut], Base::Planar);
            }
        }
        // Bytes of a simple generator, kept printable and XML-ish.
        let alphabet = b"<>/=\" robtlinkjoagmsxyz0.1-&;#";
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..2000 {
            let len = (state % 60) as usize;
            let mut s = String::from("<robot name=\"g\">");
            for _ in 0..len {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                s.push(alphabet[(state >> 33) as usize % alphabet.len()] as char);
            }
            let _ = model_text(&s, Base::Floating);
        }
        for junk in [
            "",
            "\0",
            "<",
            "<robot>",
            "<robot/>",
            "<?xml?>",
            "\u{feff}<robot/>",
        ] {
            let _ = model_text(junk, Base::Fixed);
        }
    }
}
