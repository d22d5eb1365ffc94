//! Tests of the HTML report: escaping, embedded figures, self-containment, determinism.

use super::*;
use crate::{LineChart, Series, line_chart};

/// A small line chart drawn by this crate, as PNG bytes and its file.
fn chart_png(dir: &Path) -> (std::path::PathBuf, Vec<u8>) {
    let path = dir.join("chart.png");
    let chart = LineChart {
        title: "speed".into(),
        x_label: "slope (deg)".into(),
        y_label: "speed (m/s)".into(),
        series: vec![Series {
            name: "sand".into(),
            points: (0..20).map(|i| (i as f64, 20.0 - 0.5 * i as f64)).collect(),
        }],
        size: (300, 200),
    };
    line_chart(&chart, &path).expect("draw the chart");
    let bytes = std::fs::read(&path).expect("read the chart");
    (path, bytes)
}

/// The text between `<main>` and `</main>`.
fn main_part(html: &str) -> &str {
    let start = html.find("<main>\n").expect("<main>") + "<main>\n".len();
    let end = html.find("</main>").expect("</main>");
    &html[start..end]
}

/// Every `data:image/png;base64,` payload of `html`, in order.
fn data_uris(html: &str) -> Vec<&str> {
    let prefix = "src=\"data:image/png;base64,";
    html.match_indices(prefix)
        .map(|(i, _)| {
            let rest = &html[i + prefix.len()..];
            &rest[..rest.find('"').expect("closing quote")]
        })
        .collect()
}

#[test]
fn renders_each_block_as_plain_html() {
    let report = HtmlReport::new("T").section(
        Section::new("Results")
            .paragraph("a **b** `c`")
            .key_values([("seed", "7")])
            .table(
                Table::new(["case", "P (%)"])
                    .row(["one", "95 %"])
                    .row(["two"]),
            )
            .notice(NoticeLevel::Warning, "check `x`"),
    );
    let expected = "<section>\n<h2>Results</h2>\n<p>a <strong>b</strong> <code>c</code></p>\n\
        <div class=\"table-wrap\"><table class=\"kv\">\n<tbody>\n\
        <tr><th scope=\"row\">seed</th><td>7</td></tr>\n</tbody>\n</table></div>\n\
        <div class=\"table-wrap\"><table>\n\
        <thead><tr><th scope=\"col\">case</th><th scope=\"col\" class=\"num\">P (%)</th></tr></thead>\n\
        <tbody>\n<tr><td>one</td><td class=\"num\">95 %</td></tr>\n<tr><td>two</td><td></td></tr>\n\
        </tbody>\n</table></div>\n\
        <div class=\"notice warning\" role=\"note\"><strong class=\"notice-level\">Warning</strong> \
        check <code>x</code></div>\n</section>\n";
    assert_eq!(main_part(&report.to_string()), expected);
}

#[test]
fn script_in_any_text_is_inert() {
    let evil = "<script>alert('x')</script>";
    let dir = tempfile::tempdir().expect("tmp");
    let (png, _) = chart_png(dir.path());
    let report = HtmlReport::new(evil).subtitle(evil).section(
        Section::new(evil)
            .paragraph(format!("before {evil} **{evil}** `{evil}`"))
            .key_values([(evil, evil)])
            .table(Table::new([evil]).row([evil]))
            .notice(NoticeLevel::Failure, evil)
            .figure(Figure::from_png_file(&png, evil, format!("\"{evil}")).expect("fig")),
    );
    let html = report.to_string();
    // The only script element is the page's own load counter, at the end of the body.
    assert_eq!(html.matches("<script").count(), 1);
    assert_eq!(html.matches("</script>").count(), 1);
    assert!(html.contains("<script>\nwindow.addEventListener(\"load\""));
    assert!(html.contains("<p>before &lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; <strong>"));
    // The alt text cannot close its attribute.
    assert!(html.contains("alt=\"&quot;&lt;script&gt;"));
}

#[test]
fn embedded_png_decodes_to_the_same_bytes() {
    let dir = tempfile::tempdir().expect("tmp");
    let (path, bytes) = chart_png(dir.path());
    let from_file = Figure::from_png_file(&path, "a chart", "speed against slope").expect("f");
    assert_eq!(from_file.size(), (300, 200));
    let from_bytes = Figure::from_png_bytes(bytes.clone(), "same", "again").expect("b");
    let html = HtmlReport::new("figures")
        .section(Section::new("").figure(from_file).figure(from_bytes))
        .to_string();
    let uris = data_uris(&html);
    assert_eq!(uris.len(), 2);
    for uri in uris {
        assert_eq!(base64::decode(uri).as_deref(), Some(bytes.as_slice()));
    }
    assert!(html.contains("\" width=\"300\" height=\"200\" alt=\"speed against slope\">"));
    assert!(html.contains("<figcaption><strong>Figure 1.</strong> a chart</figcaption>"));
    assert!(html.contains("<figcaption><strong>Figure 2.</strong> same</figcaption>"));
    // An empty heading draws no <h2>.
    assert!(!main_part(&html).contains("<h2>"));
}

#[test]
fn refers_to_nothing_outside_the_page() {
    let dir = tempfile::tempdir().expect("tmp");
    let (path, _) = chart_png(dir.path());
    let html = HtmlReport::new("All blocks")
        .subtitle("sub")
        .section(
            Section::new("One")
                .paragraph("p")
                .key_values([("k", "v")])
                .table(Table::new(["a"]).row(["1"]))
                .notice(NoticeLevel::Info, "i")
                .figure(Figure::from_png_file(&path, "c", "a").expect("fig")),
        )
        .to_string();
    for needle in [
        "http://", "https://", "url(", "@import", "<link", "href=", "<iframe",
    ] {
        assert!(!html.contains(needle), "the page contains {needle:?}");
    }
    let srcs: Vec<_> = html.match_indices("src=").collect();
    assert_eq!(srcs.len(), 1);
    assert!(html[srcs[0].0..].starts_with("src=\"data:image/png;base64,iVBORw0KGgo"));
    // The browser is told to refuse anything else, should a link ever slip in.
    assert!(html.contains(&format!("content=\"{CSP}\"")));
    assert!(CSP.starts_with("default-src 'none'; img-src data:;"));
}

#[test]
fn same_inputs_give_the_same_bytes() {
    let dir = tempfile::tempdir().expect("tmp");
    let (path, _) = chart_png(dir.path());
    let build = || {
        HtmlReport::new("Mission").subtitle("s").section(
            Section::new("A")
                .paragraph("**x**")
                .figure(Figure::from_png_file(&path, "c", "a").expect("fig")),
        )
    };
    let (one, two) = (dir.path().join("one.html"), dir.path().join("two.html"));
    build().write(&one).expect("write one");
    build().write(&two).expect("write two");
    let bytes = std::fs::read(&one).expect("read one");
    assert_eq!(bytes, std::fs::read(&two).expect("read two"));
    assert_eq!(bytes, build().to_string().into_bytes());
    assert!(bytes.starts_with(b"<!DOCTYPE html>\n<html lang=\"en\">\n"));
    assert!(bytes.ends_with(b"</body>\n</html>\n"));
}

#[test]
fn refuses_missing_empty_foreign_and_broken_figures() {
    let dir = tempfile::tempdir().expect("tmp");
    let message = |r: Result<Figure>| match r {
        Err(VizError::Figure { figure, message }) => (figure, message),
        other => panic!("expected VizError::Figure, got {other:?}"),
    };
    let missing = dir.path().join("none.png");
    let (figure, msg) = message(Figure::from_png_file(&missing, "c", "a"));
    assert_eq!(figure, format!("`{}`", missing.display()));
    assert_eq!(msg, "the file does not exist");

    let text = dir.path().join("text.png");
    std::fs::write(&text, "not an image").expect("write");
    let (_, msg) = message(Figure::from_png_file(&text, "c", "a"));
    assert_eq!(msg, "not a PNG (it does not start with the PNG signature)");

    let (figure, msg) = message(Figure::from_png_bytes(Vec::new(), "Speed map", "a"));
    assert_eq!(figure, "captioned \"Speed map\"");
    assert_eq!(msg, "the file is empty, not a PNG");

    let (_, bytes) = chart_png(dir.path());
    let (_, msg) = message(Figure::from_png_bytes(&bytes[..8], "c", "a"));
    assert!(msg.starts_with("the PNG header does not decode"), "{msg}");
    let (_, msg) = message(Figure::from_png_bytes(&bytes[..bytes.len() / 2], "c", "a"));
    assert!(
        msg.starts_with("the PNG image data does not decode"),
        "{msg}"
    );

    let e = Figure::from_png_bytes(b"GIF89a".to_vec(), "Speed map", "a").expect_err("gif");
    assert_eq!(
        e.to_string(),
        "cannot embed the figure captioned \"Speed map\" in the report: \
         not a PNG (it does not start with the PNG signature)"
    );
}

#[test]
fn write_reports_a_missing_directory() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("missing").join("r.html");
    match HtmlReport::new("t").write(&path) {
        Err(VizError::Report { path: p, message }) => {
            assert_eq!(p, path);
            assert!(message.contains("does not exist"), "{message}");
        }
        other => panic!("expected VizError::Report, got {other:?}"),
    }
}

#[test]
fn numbers_are_recognised() {
    for yes in ["0", "-1.5", " 2e-3 ", "95 %", "12.5%", "NaN", "inf", "+3"] {
        assert!(is_numeric(yes), "{yes:?}");
    }
    for no in ["", " ", "%", "1,5", "0.95 ± 0.01", "A-B", "12 m", "--1"] {
        assert!(!is_numeric(no), "{no:?}");
    }
}

#[test]
fn notice_levels_have_a_word_and_a_colour_class() {
    let html = HtmlReport::new("t")
        .section(
            Section::new("n")
                .notice(NoticeLevel::Info, "i")
                .notice(NoticeLevel::Failure, "Target **not met**"),
        )
        .to_string();
    assert!(html.contains(
        "<div class=\"notice info\" role=\"note\"><strong class=\"notice-level\">Info</strong> i</div>"
    ));
    assert!(html.contains(
        "<div class=\"notice failure\" role=\"alert\"><strong class=\"notice-level\">Failure</strong> \
         Target <strong>not met</strong></div>"
    ));
    // Each class has its colours in the style sheet.
    for class in [".notice.info {", ".notice.warning {", ".notice.failure {"] {
        assert!(CSS.contains(class), "{class}");
    }
}
