//! The report's plots: inline SVG drawn by plotters from values the interpreter computes.
//!
//! Two figures, each computed from the model when the page is made, on the example states of
//! `examples/states/` (compiled in, so that the report needs no file beside the binary):
//! - the system's inertia tensor about O, `inertia_O`, while link 2 and everything outboard of it
//!   turn about the z axis through O₂ ([`inertia_sweep`]);
//! - how much `limited` neglects, |neglected| / |kept|, as every angular velocity of the state is
//!   scaled by λ ([`neglect_ratios`]).
//!
//! A model without the paper's quantities, or whose inputs the example states do not fit, gets a
//! sentence saying that the plots are left out.

use super::report::{PLOTS, PLOT_INERTIA, PLOT_NEGLECTED};
use super::CliError;
use dtilde_symbolic::symbols::{FrameId, Letter, TensorLetter};
use dtilde_symbolic::{Assignment, Model, VPoly, Value};
use nalgebra::{Matrix3, Rotation3, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor;
use std::collections::BTreeMap;

/// The example state of eq16 (`examples/states/eq16.json`).
const EQ16_STATE: &str = include_str!("../../examples/states/eq16.json");
/// The example state of eq24, which has every input of `inertia_O` too.
const EQ24_STATE: &str = include_str!("../../examples/states/eq24.json");
/// The example state of eq32.
const EQ32_STATE: &str = include_str!("../../examples/states/eq32.json");

/// The quantity of the first plot.
pub const INERTIA: &str = "inertia_O";
/// The frame whose link turns in the first plot, with everything outboard of it.
pub const TURNED_FRAME: &str = "2";
/// Samples of the angle q over one turn, both ends included (5° apart).
pub const SWEEP_SAMPLES: usize = 73;
/// The equations of the second plot (each with its example state), under `limited`.
pub const NEGLECT_EQUATIONS: [&str; 3] = ["eq16", "eq24", "eq32"];
/// The mode of the second plot.
pub const NEGLECT_MODE: &str = "limited";
/// The range of the scale λ of the angular velocities, log-spaced.
pub const LAMBDA_RANGE: (f64, f64) = (0.01, 10.0);
/// Samples of λ per decade.
pub const LAMBDA_PER_DECADE: usize = 10;

/// Colours that stay apart for colour-blind readers (Okabe and Ito).
const COLOURS: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

/// An entry of a tensor: its name and (row, column).
pub type Component = (&'static str, (usize, usize));

/// The six distinct entries of a symmetric tensor.
pub const COMPONENTS: [Component; 6] = [
    ("I_xx", (0, 0)),
    ("I_yy", (1, 1)),
    ("I_zz", (2, 2)),
    ("I_xy", (0, 1)),
    ("I_xz", (0, 2)),
    ("I_yz", (1, 2)),
];

const FONT: &str = "sans-serif";

/// The example state of an equation, as eval's JSON.
fn example_state(equation: &str) -> Option<&'static str> {
    match equation {
        "eq16" => Some(EQ16_STATE),
        "eq24" | INERTIA => Some(EQ24_STATE),
        "eq32" => Some(EQ32_STATE),
        _ => None,
    }
}

/// The named values of an example state.
fn state(equation: &str) -> Result<BTreeMap<String, Value>, CliError> {
    let text = example_state(equation)
        .ok_or_else(|| CliError(format!("no example state for {equation}")))?;
    super::parse_inputs(text)
}

/// The assignment of `form`'s inputs from those of `named` that it takes.
fn assignment(
    model: &Model,
    form: &VPoly,
    named: &BTreeMap<String, Value>,
) -> Result<Assignment<f64>, CliError> {
    let wanted = model.inputs(form);
    let given: BTreeMap<String, Value> = named
        .iter()
        .filter(|(n, _)| wanted.contains(n))
        .map(|(n, v)| (n.clone(), *v))
        .collect();
    Assignment::for_form(model, form, &given).map_err(CliError::new)
}

/// Whether frame `f` is `of` or outboard of it (a descendant in the tree of frames).
fn outboard(model: &Model, mut f: FrameId, of: FrameId) -> bool {
    loop {
        if f == of {
            return true;
        }
        match model.symbols.frame(f).parent {
            Some(p) => f = p,
            None => return false,
        }
    }
}

/// The inertia tensor about O over one turn of the arm.
#[derive(Debug, Clone)]
pub struct InertiaSweep {
    /// The inputs turned: the vectors and tensors whose home frame is link 2's or outboard of
    /// it, in the order `dtilde inputs` lists them.
    pub turned: Vec<String>,
    /// The angle q (radians, 0 to 2π) and `inertia_O` there, in the common basis.
    pub samples: Vec<(f64, Matrix3<f64>)>,
}

impl InertiaSweep {
    /// One entry of the tensor (by row and column) at every sample.
    pub fn component(&self, (i, j): (usize, usize)) -> Vec<(f64, f64)> {
        self.samples.iter().map(|(q, m)| (*q, m[(i, j)])).collect()
    }
}

/// `inertia_O` evaluated by the interpreter on eq24's example state with link 2 and everything
/// outboard of it (every vector and tensor input whose home frame is 2, 3 or 4) turned by q about
/// the common basis's z axis: vectors as R v, tensors as R I Rᵀ. The vectors turned all start at
/// O₂ or beyond it, so the axis passes through O₂; in this state O₁O₂ lies along z, so it is the
/// ring's axis too and the turn is the arm slewing. `samples` angles from 0 to 2π, both included.
pub fn inertia_sweep(model: &Model, samples: usize) -> Result<InertiaSweep, CliError> {
    let d = model.derive(INERTIA, "general").map_err(CliError::new)?;
    let probe = model
        .symbols
        .probe
        .ok_or_else(|| CliError(format!("{INERTIA} is not tensor-valued")))?;
    let probe = model.symbols.letter(probe, 0);
    let link = model
        .symbols
        .frame_by_name(TURNED_FRAME)
        .ok_or_else(|| CliError(format!("no frame {TURNED_FRAME}")))?;
    let named = state(INERTIA)?;
    let turned: Vec<String> = model
        .inputs(d.form())
        .into_iter()
        .filter(|n| {
            let home = if let Some(v) = model.symbols.vector_by_name(n) {
                model.symbols.vector(v).home
            } else if let Some(t) = model.symbols.tensor_by_name(n) {
                model.symbols.tensor(t).home
            } else {
                return false;
            };
            outboard(model, home, link)
        })
        .collect();
    // The state is resolved to the form's letters once; each sample turns its copy.
    let base = assignment(model, d.form(), &named)?;
    let vectors: Vec<Letter> = base
        .vectors
        .keys()
        .filter(|l| turned.contains(&model.symbols.letter_name(**l)))
        .copied()
        .collect();
    let tensors: Vec<TensorLetter> = base
        .tensors
        .keys()
        .filter(|t| turned.contains(&model.symbols.tensor_letter_name(**t)))
        .copied()
        .collect();
    let mut out = Vec::with_capacity(samples);
    for k in 0..samples {
        let q = std::f64::consts::TAU * k as f64 / (samples.max(2) - 1) as f64;
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), q);
        let mut a = base.clone();
        for l in &vectors {
            if let Some(v) = a.vectors.get_mut(l) {
                *v = r * *v;
            }
        }
        for t in &tensors {
            if let Some(m) = a.tensors.get_mut(t) {
                *m = r.matrix() * *m * r.matrix().transpose();
            }
        }
        out.push((q, a.eval_tensor(d.form(), probe)));
    }
    Ok(InertiaSweep {
        turned,
        samples: out,
    })
}

/// The scales λ of the second plot: `LAMBDA_PER_DECADE` a decade over `LAMBDA_RANGE`, both ends
/// included.
pub fn lambdas() -> Vec<f64> {
    let (lo, hi) = (LAMBDA_RANGE.0.log10(), LAMBDA_RANGE.1.log10());
    let n = ((hi - lo) * LAMBDA_PER_DECADE as f64).round() as usize;
    (0..=n)
        .map(|k| 10f64.powf(lo + (hi - lo) * k as f64 / n as f64))
        .collect()
}

/// |neglected| / |kept| of `equation` under `limited` on its example state with every angular
/// velocity input (an input whose vector symbol is angular: Omega, w1..w4, not their
/// derivatives) scaled by λ, for each λ; both parts evaluated by the interpreter.
pub fn neglect_ratios(
    model: &Model,
    equation: &str,
    lambdas: &[f64],
) -> Result<Vec<(f64, f64)>, CliError> {
    let d = model
        .derive(equation, NEGLECT_MODE)
        .map_err(CliError::new)?;
    let named = state(equation)?;
    // Each part's state is resolved to its letters once; each λ scales its copy.
    let parts = [&d.applied.kept, &d.applied.neglected].map(|form| {
        let base = assignment(model, form, &named)?;
        let angular: Vec<Letter> = base
            .vectors
            .keys()
            .filter(|l| {
                model
                    .symbols
                    .vector_by_name(&model.symbols.letter_name(**l))
                    .is_some_and(|v| model.symbols.vector(v).angular)
            })
            .copied()
            .collect();
        Ok::<_, CliError>((form, base, angular))
    });
    let [kept, neglected] = parts;
    let (kept, neglected) = (kept?, neglected?);
    let norm = |(form, base, angular): &(&VPoly, Assignment<f64>, Vec<Letter>), lambda: f64| {
        let mut a = base.clone();
        for l in angular {
            if let Some(v) = a.vectors.get_mut(l) {
                *v *= lambda;
            }
        }
        a.eval(form).norm()
    };
    Ok(lambdas
        .iter()
        .map(|&l| (l, norm(&neglected, l) / norm(&kept, l)))
        .collect())
}

/// A drawing error of plotters as the report's error.
fn drawing<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> CliError {
    CliError(format!("cannot draw a plot: {e}"))
}

/// A range that holds `values`, widened by a tenth on each side (and by 1 if they are all equal).
fn padded(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let pad = if hi > lo { (hi - lo) / 10.0 } else { 1.0 };
    lo - pad..hi + pad
}

/// A tick label: at most three decimals, without trailing zeros.
fn decimal(v: &f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// A power of ten as 10ⁿ.
fn power_of_ten(v: &f64) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let n = v.log10().round() as i64;
    let mut out = String::from("10");
    if n < 0 {
        out.push('⁻');
    }
    for d in n.unsigned_abs().to_string().bytes() {
        out.push(DIGITS[(d - b'0') as usize]);
    }
    out
}

/// q in units of π/2, the tick labels of the first plot.
fn quarter_turns(x: &f64) -> String {
    match x.round() as i64 {
        0 => "0".into(),
        1 => "π/2".into(),
        2 => "π".into(),
        3 => "3π/2".into(),
        4 => "2π".into(),
        _ => String::new(),
    }
}

/// A key of coloured lines and names, one a row, at the top left of `area`.
fn key(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(&str, RGBColor)],
) -> Result<(), CliError> {
    let style = TextStyle::from((FONT, 16).into_font()).pos(text_anchor::Pos::new(
        text_anchor::HPos::Left,
        text_anchor::VPos::Center,
    ));
    for (k, (name, colour)) in entries.iter().enumerate() {
        let y = 60 + 26 * k as i32;
        area.draw(&PathElement::new(
            vec![(4, y), (28, y)],
            colour.stroke_width(3),
        ))
        .map_err(drawing)?;
        area.draw_text(name, &style, (34, y)).map_err(drawing)?;
    }
    Ok(())
}

/// One panel of the first plot: some components against q (in units of π/2 on the axis), with
/// their key on the right.
fn inertia_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    title: &str,
    sweep: &InertiaSweep,
    components: &[Component],
    colours: &[RGBColor],
) -> Result<(), CliError> {
    let series: Vec<Vec<(f64, f64)>> = components
        .iter()
        .map(|(_, ij)| {
            sweep
                .component(*ij)
                .into_iter()
                .map(|(q, v)| (q / std::f64::consts::FRAC_PI_2, v))
                .collect()
        })
        .collect();
    let y = padded(series.iter().flatten().map(|p| p.1));
    let (width, _) = area.dim_in_pixel();
    let (plot, right) = area.split_horizontally(width - 80);
    let mut chart = ChartBuilder::on(&plot)
        .caption(title, (FONT, 18))
        .margin(10)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..4.0, y)
        .map_err(drawing)?;
    chart
        .configure_mesh()
        .x_labels(5)
        .y_labels(6)
        .x_label_formatter(&quarter_turns)
        .y_label_formatter(&decimal)
        .x_desc("q, the angle the arm has turned (rad)")
        .y_desc("kg m²")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 15))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(drawing)?;
    for (points, colour) in series.iter().zip(colours) {
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(drawing)?;
    }
    let entries: Vec<(&str, RGBColor)> = components
        .iter()
        .zip(colours)
        .map(|((name, _), colour)| (*name, *colour))
        .collect();
    key(&right, &entries)
}

/// The first plot: the diagonal entries beside the off-diagonal ones, each on its own scale.
pub fn inertia_svg(sweep: &InertiaSweep) -> Result<String, CliError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 380)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let (left, right) = root.split_horizontally(500);
        let (diagonal, off) = COMPONENTS.split_at(3);
        let (first, second) = COLOURS.split_at(3);
        inertia_panel(&left, "diagonal entries", sweep, diagonal, first)?;
        inertia_panel(&right, "off-diagonal entries", sweep, off, second)?;
        root.present().map_err(drawing)?;
    }
    Ok(svg)
}

/// The slope of a curve on log-log axes between its first two points, and between its last two.
pub fn end_slopes(points: &[(f64, f64)]) -> (f64, f64) {
    let slope = |a: (f64, f64), b: (f64, f64)| (b.1 / a.1).ln() / (b.0 / a.0).ln();
    match points {
        [a, b, .., y, z] => (slope(*a, *b), slope(*y, *z)),
        [a, b] => (slope(*a, *b), slope(*a, *b)),
        _ => (f64::NAN, f64::NAN),
    }
}

/// The second plot: |neglected| / |kept| against λ, both axes logarithmic.
pub fn neglect_svg(curves: &[(String, Vec<(f64, f64)>)]) -> Result<String, CliError> {
    let finite = |p: &&(f64, f64)| p.1.is_finite() && p.1 > 0.0;
    let values: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.1.iter().filter(finite).map(|p| p.1))
        .collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo <= hi {
        (
            10f64.powf(lo.log10().floor()),
            10f64.powf(hi.log10().ceil()),
        )
    } else {
        (1e-6, 1.0)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 440)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("|neglected| / |kept| under limited", (FONT, 18))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(
                // A little wider than the samples, so that both ends get their labels.
                (LAMBDA_RANGE.0 * 0.98..LAMBDA_RANGE.1 * 1.02).log_scale(),
                (lo..hi).log_scale(),
            )
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .x_labels(8)
            .y_labels(12)
            .x_label_formatter(&decimal)
            .y_label_formatter(&power_of_ten)
            .x_desc("λ, the factor every angular velocity (Omega, w1..w4) is scaled by")
            .y_desc("|neglected| / |kept|")
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 15))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(drawing)?;
        if lo < 1.0 && 1.0 < hi {
            let grey = BLACK.mix(0.55);
            chart
                .draw_series(LineSeries::new(
                    [(LAMBDA_RANGE.0, 1.0), (LAMBDA_RANGE.1, 1.0)],
                    grey.stroke_width(1),
                ))
                .map_err(drawing)?
                .label("neglected = kept")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(1))
                });
        }
        for (c, (equation, points)) in curves.iter().enumerate() {
            let colour = COLOURS[c % COLOURS.len()];
            let (small, large) = end_slopes(points);
            chart
                .draw_series(LineSeries::new(
                    points.iter().filter(finite).copied(),
                    colour.stroke_width(2),
                ))
                .map_err(drawing)?
                .label(format!(
                    "{equation} [{NEGLECT_MODE}], slope {small:.2} (small λ), {large:.2} (large λ)"
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 16))
            .margin(12)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(drawing)?;
        root.present().map_err(drawing)?;
    }
    Ok(svg)
}

/// The range of a component over the sweep, for the caption.
fn range(sweep: &InertiaSweep, ij: (usize, usize)) -> (f64, f64) {
    sweep
        .component(ij)
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        })
}

/// The page's section of plots, or a sentence saying why the model has none.
pub fn section(model: &Model) -> Result<String, CliError> {
    let applies = model.equation(INERTIA).is_ok()
        && NEGLECT_EQUATIONS.iter().all(|e| model.equation(e).is_ok())
        && model.modes.iter().any(|m| m.name == NEGLECT_MODE);
    let mut out = format!("<section id=\"{PLOTS}\">\n<h2>plots</h2>\n");
    if !applies {
        out.push_str(
            "<p>No plots: they are drawn for the paper's model, its quantities inertia_O, eq16, \
             eq24, eq32, its mode limited and its example states.</p>\n",
        );
    } else {
        match figures(model) {
            Ok(f) => out.push_str(&f),
            Err(e) => out.push_str(&format!(
                "<p>No plots: the example states do not fit this model ({}).</p>\n",
                super::report::escape(&e.0)
            )),
        }
    }
    out.push_str("</section>\n");
    Ok(out)
}

/// Both figures with their captions.
fn figures(model: &Model) -> Result<String, CliError> {
    let sweep = inertia_sweep(model, SWEEP_SAMPLES)?;
    let lambdas = lambdas();
    let curves: Vec<(String, Vec<(f64, f64)>)> = NEGLECT_EQUATIONS
        .iter()
        .map(|e| Ok((e.to_string(), neglect_ratios(model, e, &lambdas)?)))
        .collect::<Result<_, CliError>>()?;
    let mut out = String::new();
    out.push_str(&format!("<figure id=\"{PLOT_INERTIA}\">\n"));
    out.push_str(&inertia_svg(&sweep)?);
    let ranges: Vec<String> = COMPONENTS
        .iter()
        .map(|(name, ij)| {
            let (a, b) = range(&sweep, *ij);
            format!("{} from {a:.3} to {b:.3}", sub(name))
        })
        .collect();
    out.push_str(&format!(
        "<figcaption>The system's inertia tensor about its centre O (<code>inertia_O</code>, \
         kg m², entries in the common basis, evaluated by the interpreter) on the example state \
         <code>examples/states/eq24.json</code> while link 2 and everything outboard of it ({}) \
         turn by q about the z axis through O₂: vectors as R v, tensors as R I Rᵀ. In this state \
         O₁O₂ lies along z, so this is the ring's axis and the arm slews round the platform. The \
         tensor is not diagonal, and every entry changes as the arm moves, O moving with it: {}. \
         An off-diagonal entry is the negated product of inertia.</figcaption>\n",
        sweep
            .turned
            .iter()
            .map(|n| format!("<code>{n}</code>"))
            .collect::<Vec<_>>()
            .join(", "),
        ranges.join("; ")
    ));
    out.push_str(&format!("</figure>\n<figure id=\"{PLOT_NEGLECTED}\">\n"));
    out.push_str(&neglect_svg(&curves)?);
    let values: Vec<String> = curves
        .iter()
        .map(|(e, c)| {
            let one = crossing(c, 1.0).map_or_else(
                || "does not reach 1 here".to_string(),
                |l| format!("reaches 1 at λ ≈ {l:.2}"),
            );
            format!(
                "{e}: {}, {}, {} ({one})",
                short(at(c, 0.1)),
                short(at(c, 1.0)),
                short(at(c, 10.0))
            )
        })
        .collect();
    out.push_str(&format!(
        "<figcaption>How much the mode <code>limited</code> neglects. On each equation's example \
         state (<code>examples/states/</code>) every angular velocity input (Omega, w1..w4; not \
         their derivatives, nor <code>dA_vC</code>) is scaled by λ, and |neglected| / |kept| is \
         plotted against λ, the two parts of <code>limited</code>'s derivation evaluated by the \
         interpreter. In λ the general form is c₀ + c₁λ + c₂λ²: <code>limited</code> keeps \
         c₀ + c₁λ and neglects c₂λ², so while c₀ ≠ 0 the ratio grows like λ², a line of slope 2 \
         on these axes (like λ only where c₁λ outweighs c₀). On these states c₁ = 0: the kept \
         parts of eq16 and eq32 have no angular velocity in them, and eq24's terms of degree 1, \
         d̃₀I_C Ω and Ω × h_C, vanish with h_C and d̃₀I_C. So each ratio is c₂λ²/c₀ over the \
         whole range (the slopes measured at both ends are in the key): the error of the \
         approximation is of second order in the angular velocities. The ratio at λ = 0.1, 1 \
         (the state as given) and 10: {}.</figcaption>\n</figure>\n",
        values.join("; ")
    ));
    Ok(out)
}

/// The value of the sample nearest to λ = `l` (on a log scale).
fn at(points: &[(f64, f64)], l: f64) -> f64 {
    points
        .iter()
        .min_by(|a, b| (a.0 / l).ln().abs().total_cmp(&(b.0 / l).ln().abs()))
        .map_or(f64::NAN, |p| p.1)
}

/// Where a curve first reaches `level`, interpolated on log-log axes.
pub fn crossing(points: &[(f64, f64)], level: f64) -> Option<f64> {
    points.windows(2).find_map(|w| {
        let ((l0, r0), (l1, r1)) = (w[0], w[1]);
        if r0 < level && r1 >= level {
            let t = (level / r0).ln() / (r1 / r0).ln();
            Some((l0.ln() + t * (l1 / l0).ln()).exp())
        } else {
            None
        }
    })
}

/// A ratio with three significant digits: 0.0300, 3.00, 300.
fn short(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let digits = (2 - x.abs().log10().floor() as i64).max(0) as usize;
    format!("{x:.digits$}")
}

/// `I_xy` as I<sub>xy</sub>.
fn sub(name: &str) -> String {
    match name.split_once('_') {
        Some((a, b)) => format!("{a}<sub>{b}</sub>"),
        None => name.to_string(),
    }
}
