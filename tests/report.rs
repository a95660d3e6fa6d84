//! `dtilde report`: the page is well-formed XHTML with its mathematics in MathML, self-contained
//! (no script, nothing fetched), a browser renders every equation's MathML, a snapshot guards the
//! HTML (each plot's SVG summarised), and the plotted values are checked.

use dtilde::cli::plots::{self, COMPONENTS};
use dtilde::cli::{eval_interpreted, inputs, report, report_page, Evaluated, LimitArgs};
use dtilde::symbolic::Model;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const XHTML: &str = "http://www.w3.org/1999/xhtml";
const MATHML: &str = "http://www.w3.org/1998/Math/MathML";

/// Every equation × mode of the model, with the page's id of its section.
fn sections(model: &Model) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    for eq in &model.equations {
        for mode in &model.modes {
            let id = format!("{}-{}", eq.name, mode.name);
            out.push((eq.name.clone(), mode.name.clone(), id));
        }
    }
    out
}

/// The part of `html` from the section with `id` to the next section of an equation × mode.
fn section<'a>(html: &'a str, id: &str) -> &'a str {
    let start = html
        .find(&format!("<section id=\"{id}\">"))
        .unwrap_or_else(|| panic!("no section {id}"));
    let rest = &html[start + 1..];
    let end = rest.find("<section id=").map_or(rest.len(), |e| e + 1);
    &html[start..start + end]
}

#[test]
fn the_page_is_well_formed_xhtml_with_mathml() {
    let model = Model::paper_printed();
    let html = report_page(&model).unwrap();
    // The page's only declaration is `<!DOCTYPE html>`, which an XML parser must be allowed.
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(&html, options).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "html");
    assert_eq!(root.tag_name().namespace(), Some(XHTML));
    let mut maths = 0;
    for node in doc.descendants().filter(|n| n.is_element()) {
        let name = node.tag_name().name();
        assert!(
            !["script", "link", "img", "iframe", "object", "embed"].contains(&name),
            "<{name}> in a self-contained page"
        );
        for a in node.attributes() {
            if ["href", "src"].contains(&a.name()) {
                assert!(
                    a.value().starts_with('#'),
                    "{}={} leaves the page",
                    a.name(),
                    a.value()
                );
            }
            assert!(
                !a.name().starts_with("on"),
                "an event handler: {}",
                a.name()
            );
        }
        if name == "math" {
            maths += 1;
            assert_eq!(node.tag_name().namespace(), Some(MATHML));
        }
    }
    for (eq, mode, id) in sections(&model) {
        let terms = model.derive(&eq, &mode).unwrap().form().len();
        let text = section(&html, &id);
        // The quantity, the grouped items and one <math> per canonical term at least.
        assert!(text.matches("<math ").count() > terms, "{id}");
    }
    assert!(maths > 0);
}

/// Every `id` of `html`, in order.
fn ids(html: &str) -> Vec<&str> {
    html.split(" id=\"")
        .skip(1)
        .map(|rest| &rest[..rest.find('"').unwrap()])
        .collect()
}

/// An equation may have any name, `plots` or `plot` in mode `inertia` too: the page's own
/// sections never share an id with an equation's (`plots` was the id of both), and every link
/// leads to the one element of its id.
#[test]
fn no_equation_shares_an_id_with_the_page_s_own_sections() {
    let model = Model::parse(
        "frame A;\nframe B in A turns W;\nvector p fixed in B;\nmode inertia { zero W; }\n\
         derive plots = dd[A](p);\nderive plot = dd[A](p);\n",
    )
    .unwrap();
    let html = report_page(&model).unwrap();
    let ids = ids(&html);
    let mut seen = std::collections::BTreeSet::new();
    for id in &ids {
        assert!(seen.insert(*id), "id {id:?} is given twice");
    }
    let links: Vec<&str> = html
        .split("href=\"#")
        .skip(1)
        .map(|rest| &rest[..rest.find('"').unwrap()])
        .collect();
    assert!(links.len() > 2, "{links:?}");
    for link in links {
        assert!(seen.contains(link), "#{link} leads nowhere");
    }
    for (_, _, id) in sections(&model) {
        assert!(seen.contains(id.as_str()), "no section {id}");
    }
}

#[test]
fn report_writes_index_html() {
    let dir = std::env::temp_dir().join(format!("dtilde-report-{}", std::process::id()));
    let said = report(None, &dir, LimitArgs::default()).unwrap();
    let path = dir.join("index.html");
    assert_eq!(said, format!("wrote {}\n", path.display()));
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        report_page(&Model::paper_printed()).unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--out` naming a file, or a path under one: an error that says so, before the page is
/// computed, and the file is left as it was.
#[test]
fn report_out_that_is_not_a_directory_is_an_error() {
    let file = std::env::temp_dir().join(format!("dtilde-report-file-{}", std::process::id()));
    std::fs::write(&file, "mine").unwrap();
    let started = std::time::Instant::now();
    let e = report(None, &file, LimitArgs::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("{}: it is not a directory", file.display())),
        "{e}"
    );
    let e = report(None, &file.join("sub"), LimitArgs::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!(
            "cannot create directory {}",
            file.join("sub").display()
        )),
        "{e}"
    );
    // Computing the page takes seconds; failing on the path does not.
    assert!(
        started.elapsed() < std::time::Duration::from_secs(5),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    std::fs::remove_file(&file).unwrap();
}

/// Each inline `<svg>…</svg>` of `html` replaced by a summary of its structure: its size, the
/// number of points of each polyline (each curve), the number of other elements, and every text
/// (titles, tick labels, axis names, keys). The pixel coordinates themselves would be thousands
/// of numbers no reader checks; the values behind them are guarded by the captions (in the
/// snapshot) and by the tests of the plotted values.
fn summarised(html: &str) -> String {
    let mut out = String::new();
    let mut rest = html;
    while let Some(start) = rest.find("<svg ") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("</svg>").expect("a closed <svg>") + start + "</svg>".len();
        let svg = &rest[start..end];
        let doc = roxmltree::Document::parse(svg).expect("the SVG is well-formed");
        let root = doc.root_element();
        let mut curves = Vec::new();
        let mut others = std::collections::BTreeMap::<&str, usize>::new();
        let mut texts = Vec::new();
        for node in root.descendants().filter(|n| n.is_element() && *n != root) {
            match node.tag_name().name() {
                "polyline" => {
                    let points = node.attribute("points").unwrap_or("");
                    match points.split_whitespace().count() {
                        // A grid line, a tick, a key's line.
                        2 => *others.entry("two-point polyline").or_default() += 1,
                        n => curves.push(n.to_string()),
                    }
                }
                "text" => texts.push(node.text().unwrap_or("").trim().to_string()),
                other => *others.entry(other).or_default() += 1,
            }
        }
        let others: Vec<String> = others.iter().map(|(k, n)| format!("{n} {k}")).collect();
        out.push_str(&format!(
            "<svg {}×{}>\ncurves of {} points\n{}\ntexts: {}\n</svg>",
            root.attribute("width").unwrap_or("?"),
            root.attribute("height").unwrap_or("?"),
            curves.join(", "),
            others.join(", "),
            texts.join(" | ")
        ));
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

#[test]
fn report_html() {
    let html = report_page(&Model::paper_printed()).unwrap();
    insta::assert_snapshot!("report_html", summarised(&html));
}

/// The inline SVGs of the page, in order.
fn svgs(html: &str) -> Vec<&str> {
    html.match_indices("<svg ")
        .map(|(start, _)| {
            let end = html[start..].find("</svg>").unwrap() + start + "</svg>".len();
            &html[start..end]
        })
        .collect()
}

#[test]
fn the_page_has_two_small_plots() {
    let html = report_page(&Model::paper_printed()).unwrap();
    let svgs = svgs(&html);
    assert_eq!(svgs.len(), 2, "the inertia tensor and the neglected part");
    assert!(html.contains("<figure id=\"report.plot-inertia\">"));
    assert!(html.contains("<figure id=\"report.plot-neglected\">"));
    for (svg, curves) in svgs.iter().zip([6, 3]) {
        assert!(svg.len() < 40_000, "an SVG of {} bytes", svg.len());
        let points: Vec<usize> = svg
            .split("<polyline")
            .skip(1)
            .map(|p| {
                let points = p.split("points=\"").nth(1).unwrap();
                points[..points.find('"').unwrap()]
                    .split_whitespace()
                    .count()
            })
            .filter(|&n| n > 2)
            .collect();
        // Curves; a polyline of two points is a grid line, a tick or a key's line.
        assert_eq!(points.len(), curves, "{points:?}");
        assert!(points.iter().sum::<usize>() <= 500, "{points:?}");
    }
}

/// The inputs of `equation` taken from `examples/states/eq24.json`, as eval's JSON.
fn eq24_state_for(model: &Model, equation: &str) -> String {
    let state: serde_json::Map<String, serde_json::Value> = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/states/eq24.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let names: Vec<String> =
        serde_json::from_str(&inputs(model, equation, "general").unwrap()).unwrap();
    let picked: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .map(|n| (n.clone(), state[n].clone()))
        .collect();
    serde_json::Value::Object(picked).to_string()
}

#[test]
fn the_inertia_tensor_is_not_diagonal_and_changes_as_the_arm_turns() {
    let model = Model::paper();
    let sweep = plots::inertia_sweep(&model, plots::SWEEP_SAMPLES).unwrap();
    let mut turned = sweep.turned.clone();
    turned.sort();
    assert_eq!(
        turned,
        ["I_2", "I_3", "I_4", "p_O2G2", "p_O2O3", "p_O3G3", "p_O3O4", "p_O4G4"]
    );
    assert_eq!(sweep.samples.len(), plots::SWEEP_SAMPLES);
    let (q0, first) = sweep.samples[0];
    let (q1, last) = *sweep.samples.last().unwrap();
    assert_eq!((q0, q1), (0.0, std::f64::consts::TAU));
    // Unturned, the sweep is `dtilde eval inertia_O --interpret` of the example state, and one
    // turn brings it back.
    let Evaluated::Tensor(rows) = eval_interpreted(
        &model,
        "inertia_O",
        "general",
        &eq24_state_for(&model, "inertia_O"),
    )
    .unwrap() else {
        panic!("inertia_O is a tensor");
    };
    for (i, row) in rows.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            assert!((first[(i, j)] - x).abs() < 1e-12, "({i}, {j})");
        }
    }
    assert!((first - last).abs().max() < 1e-12);
    for (_, m) in &sweep.samples {
        assert!((m - m.transpose()).abs().max() < 1e-12, "symmetric");
        // Not diagonal anywhere on the turn.
        let off = [m[(0, 1)], m[(0, 2)], m[(1, 2)]];
        assert!(off.iter().any(|x| x.abs() > 0.1), "{m}");
    }
    // Every entry changes as the arm turns, the off-diagonal ones by tenths of kg m².
    for (name, ij) in COMPONENTS {
        let values: Vec<f64> = sweep.component(ij).iter().map(|p| p.1).collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let least = if ij.0 == ij.1 { 0.1 } else { 0.5 };
        assert!(hi - lo > least, "{name} from {lo} to {hi}");
    }
}

#[test]
fn what_limited_neglects_is_of_second_order_in_the_angular_velocities() {
    let model = Model::paper();
    let lambdas = plots::lambdas();
    assert_eq!(lambdas.len(), 31);
    assert!((lambdas[0] - 0.01).abs() < 1e-15 && (lambdas[30] - 10.0).abs() < 1e-12);
    for eq in plots::NEGLECT_EQUATIONS {
        let ratios = plots::neglect_ratios(&model, eq, &lambdas).unwrap();
        // At λ = 1 the ratio is that of the example state as it is.
        let d = model.derive(eq, "limited").unwrap();
        let state = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("examples/states/{eq}.json")),
        )
        .unwrap();
        let named = dtilde::cli::parse_inputs(&state).unwrap();
        let part = |form: &dtilde::symbolic::VPoly| {
            let wanted = model.inputs(form);
            let given = named
                .iter()
                .filter(|(n, _)| wanted.contains(n))
                .map(|(n, v)| (n.clone(), *v))
                .collect();
            dtilde::symbolic::Assignment::for_form(&model, form, &given)
                .unwrap()
                .eval(form)
                .norm()
        };
        let at1 = part(&d.applied.neglected) / part(&d.applied.kept);
        let sample = ratios[20];
        assert!((sample.0 - 1.0).abs() < 1e-12);
        assert!(
            (sample.1 - at1).abs() <= 1e-12 * at1,
            "{eq}: {} {at1}",
            sample.1
        );
        // On these states the kept part does not change with λ (c₁ = 0, as the caption says):
        // the ratio is c₂λ²/c₀, a line of slope 2.
        let (small, large) = plots::end_slopes(&ratios);
        assert!(
            (small - 2.0).abs() < 1e-9 && (large - 2.0).abs() < 1e-9,
            "{eq}: {small} {large}"
        );
        for (l, r) in &ratios {
            assert!(
                (r / (at1 * l * l) - 1.0).abs() < 1e-9,
                "{eq} at λ = {l}: {r}"
            );
        }
    }
}

/// `chromium --dump-dom` of a file, or `None` when Chromium is not installed.
fn dump_dom(page: &Path) -> Option<String> {
    let on_path = std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("chromium").is_file()));
    if !on_path {
        return None;
    }
    let profile = page.with_file_name("chromium-profile");
    // To a file, not a pipe: the DOM is larger than a pipe holds, so a browser writing to a pipe
    // nobody reads until it exits would wait for ever.
    let dom = page.with_file_name("dom.html");
    let mut child = Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .stdout(std::fs::File::create(&dom).expect("a file for the DOM"))
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    // A browser that hangs must not hang the test suite.
    let deadline = Instant::now() + Duration::from_secs(120);
    while child.try_wait().expect("chromium runs").is_none() {
        if Instant::now() > deadline {
            child.kill().expect("chromium stops");
            panic!("chromium did not finish within two minutes");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = child.wait().expect("chromium's status");
    assert!(status.success(), "chromium failed: {status}");
    Some(std::fs::read_to_string(&dom).expect("the DOM, in UTF-8"))
}

#[test]
fn chromium_renders_every_equations_mathml_and_the_plots() {
    let model = Model::paper_printed();
    let html = report_page(&model).unwrap();
    let dir = std::env::temp_dir().join(format!("dtilde-chromium-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("index.html");
    std::fs::write(&page, &html).unwrap();
    let dom = dump_dom(&page);
    std::fs::remove_dir_all(&dir).unwrap();
    let Some(dom) = dom else {
        println!("note: `chromium` is not on PATH, so the report was not rendered in a browser");
        return;
    };
    // The plots: their SVG elements are in the browser's DOM, as many as the page has.
    let (ours, theirs) = (
        section(&html, "report.plots"),
        section(&dom, "report.plots"),
    );
    for element in ["<svg ", "<polyline ", "<text ", "<figcaption>"] {
        assert!(ours.contains(element), "the plots have no {element}");
        assert_eq!(
            theirs.matches(element).count(),
            ours.matches(element).count(),
            "plots: the browser's DOM has another number of {element}"
        );
    }
    for (_, _, id) in sections(&model) {
        let (ours, theirs) = (section(&html, &id), section(&dom, &id));
        for element in ["<math ", "<mfrac>", "<msub>", "<mover "] {
            assert_eq!(
                theirs.matches(element).count(),
                ours.matches(element).count(),
                "{id}: the browser's DOM has another number of {element}"
            );
        }
    }
}
