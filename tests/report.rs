//! `dtilde report`: the page is well-formed XHTML with its mathematics in MathML, self-contained
//! (no script, nothing fetched), a browser renders every equation's MathML, and a snapshot
//! guards the HTML.

use dtilde::cli::{report, report_page};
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

#[test]
fn report_writes_index_html() {
    let dir = std::env::temp_dir().join(format!("dtilde-report-{}", std::process::id()));
    let said = report(None, &dir).unwrap();
    let path = dir.join("index.html");
    assert_eq!(said, format!("wrote {}\n", path.display()));
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        report_page(&Model::paper_printed()).unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn report_html() {
    insta::assert_snapshot!("report_html", report_page(&Model::paper_printed()).unwrap());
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
fn chromium_renders_every_equations_mathml() {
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
