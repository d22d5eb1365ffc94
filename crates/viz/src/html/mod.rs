//! Self-contained HTML reports: a title, sections of paragraphs, key/value tables, tables,
//! notices and PNG figures, written as one `.html` file that opens offline in any browser.
//!
//! Nothing in the page refers to anything outside it: figures are embedded as
//! `data:image/png;base64,...` URIs, the style sheet and the one script are inline, the fonts
//! are the reader's system fonts, and a Content-Security-Policy `<meta>` forbids the browser
//! to fetch anything but `data:` images even if a future change slipped a link in. The
//! script only counts the images that loaded (it sets `data-images-loaded` and
//! `data-images-total` on `<body>`, which `cargo xtask check-html` reads); the page reads
//! the same without it. The output is a function of the inputs alone: the same report gives
//! the same bytes.
//!
//! ```
//! use ormp_viz::html::{HtmlReport, NoticeLevel, Section, Table};
//!
//! let report = HtmlReport::new("Mission 7")
//!     .subtitle("GO/NO-GO map and planned path")
//!     .section(
//!         Section::new("Summary")
//!             .paragraph("The path is **1.84 km** long; see `report.json`.")
//!             .key_values([("seed", "2024"), ("target reliability", "0.90")])
//!             .notice(NoticeLevel::Failure, "Target not met: MMR 0.87 < 0.90.")
//!             .table(Table::new(["leg", "length (m)"]).row(["A-B", "912.5"])),
//!     );
//! let html = report.to_string();
//! assert!(html.contains("<strong>1.84 km</strong>"));
//! assert!(html.contains(r#"<td class="num">912.5</td>"#));
//! ```

mod base64;
mod text;

use std::fmt;
use std::path::Path;

use crate::{Result, VizError, write_reason};
use text::{escape, inline_markup};

const CSS: &str = include_str!("report.css");
const LOAD_SCRIPT: &str = include_str!("load_check.js");

/// The page may load nothing but its own inline style and script and `data:` images.
const CSP: &str = "default-src 'none'; img-src data:; style-src 'unsafe-inline'; \
                   script-src 'unsafe-inline'; base-uri 'none'; form-action 'none'";

/// The eight bytes every PNG file starts with.
const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// A self-contained HTML report, built in order: [`HtmlReport::new`], an optional
/// [`HtmlReport::subtitle`], then [`HtmlReport::section`]s. Its [`Display`](fmt::Display)
/// (so `to_string()`) is the whole page; [`HtmlReport::write`] saves it.
#[derive(Debug, Clone, PartialEq)]
pub struct HtmlReport {
    title: String,
    subtitle: Option<String>,
    sections: Vec<Section>,
}

impl HtmlReport {
    /// An empty report titled `title` (the page's `<title>` and its `<h1>`).
    pub fn new(title: impl Into<String>) -> Self {
        HtmlReport {
            title: title.into(),
            subtitle: None,
            sections: Vec::new(),
        }
    }

    /// Sets the line under the title (plain text; a second call replaces the first).
    pub fn subtitle(mut self, text: impl Into<String>) -> Self {
        self.subtitle = Some(text.into());
        self
    }

    /// Appends `section`.
    pub fn section(mut self, section: Section) -> Self {
        self.sections.push(section);
        self
    }

    /// Appends `section` to a report held by reference (for reports built in a loop).
    pub fn push_section(&mut self, section: Section) {
        self.sections.push(section);
    }

    /// Writes the page to `path` atomically (a temporary file beside it, renamed when
    /// complete). Errors ([`VizError::Report`]) when the directory does not exist or is not
    /// writable.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        ormp_core::fsio::write_atomic(path, self.to_string().as_bytes()).map_err(|e| {
            VizError::Report {
                path: path.to_path_buf(),
                message: write_reason(path, &e),
            }
        })
    }
}

impl fmt::Display for HtmlReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let title = escape(&self.title);
        f.write_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n")?;
        f.write_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n")?;
        writeln!(
            f,
            "<meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\">"
        )?;
        writeln!(f, "<title>{title}</title>\n<style>\n{CSS}</style>\n</head>")?;
        writeln!(f, "<body>\n<header>\n<h1>{title}</h1>")?;
        if let Some(sub) = &self.subtitle {
            writeln!(f, "<p class=\"subtitle\">{}</p>", escape(sub))?;
        }
        f.write_str("</header>\n<main>\n")?;
        let mut n_figures = 0;
        for section in &self.sections {
            section.render(f, &mut n_figures)?;
        }
        write!(
            f,
            "</main>\n<script>\n{LOAD_SCRIPT}</script>\n</body>\n</html>\n"
        )
    }
}

/// One `<section>` of a report: an optional heading, then blocks in the order added.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    heading: String,
    blocks: Vec<Block>,
}

#[derive(Debug, Clone, PartialEq)]
enum Block {
    Paragraph(String),
    KeyValues(Vec<(String, String)>),
    Table(Table),
    Notice(NoticeLevel, String),
    Figure(Figure),
}

impl Section {
    /// An empty section headed `heading` (an `<h2>`; an empty heading draws none).
    pub fn new(heading: impl Into<String>) -> Self {
        Section {
            heading: heading.into(),
            blocks: Vec::new(),
        }
    }

    /// Appends a paragraph. The text is escaped; `**bold**` and `` `code` `` are the only
    /// markup (a delimiter without its partner stays text).
    pub fn paragraph(mut self, text: impl Into<String>) -> Self {
        self.blocks.push(Block::Paragraph(text.into()));
        self
    }

    /// Appends a two-column table of names and values (plain text), one row per pair.
    pub fn key_values<K: Into<String>, V: Into<String>>(
        mut self,
        pairs: impl IntoIterator<Item = (K, V)>,
    ) -> Self {
        let pairs = pairs.into_iter().map(|(k, v)| (k.into(), v.into()));
        self.blocks.push(Block::KeyValues(pairs.collect()));
        self
    }

    /// Appends `table`.
    pub fn table(mut self, table: Table) -> Self {
        self.blocks.push(Block::Table(table));
        self
    }

    /// Appends a boxed notice of `level` (its text takes the paragraph markup), e.g.
    /// `notice(NoticeLevel::Failure, "Target not met: ...")`.
    pub fn notice(mut self, level: NoticeLevel, text: impl Into<String>) -> Self {
        self.blocks.push(Block::Notice(level, text.into()));
        self
    }

    /// Appends `figure`; figures are numbered through the report ("Figure 1. ...").
    pub fn figure(mut self, figure: Figure) -> Self {
        self.blocks.push(Block::Figure(figure));
        self
    }

    fn render(&self, f: &mut fmt::Formatter<'_>, n_figures: &mut usize) -> fmt::Result {
        f.write_str("<section>\n")?;
        if !self.heading.is_empty() {
            writeln!(f, "<h2>{}</h2>", escape(&self.heading))?;
        }
        for block in &self.blocks {
            match block {
                Block::Paragraph(t) => writeln!(f, "<p>{}</p>", inline_markup(t))?,
                Block::KeyValues(pairs) => {
                    f.write_str("<div class=\"table-wrap\"><table class=\"kv\">\n<tbody>\n")?;
                    for (k, v) in pairs {
                        let (k, v) = (escape(k), escape(v));
                        writeln!(f, "<tr><th scope=\"row\">{k}</th><td>{v}</td></tr>")?;
                    }
                    f.write_str("</tbody>\n</table></div>\n")?;
                }
                Block::Table(table) => table.render(f)?,
                Block::Notice(level, t) => writeln!(
                    f,
                    "<div class=\"notice {}\" role=\"{}\"><strong class=\"notice-level\">{}</strong> {}</div>",
                    level.class(),
                    level.role(),
                    level.label(),
                    inline_markup(t)
                )?,
                Block::Figure(fig) => {
                    *n_figures += 1;
                    fig.render(f, *n_figures)?;
                }
            }
        }
        f.write_str("</section>\n")
    }
}

/// How serious a notice is; each has its own colour and a word ("Info", "Warning",
/// "Failure") so the box also reads in black and white.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoticeLevel {
    /// For information.
    Info,
    /// Something to look at, e.g. a surrogate asked to extrapolate.
    Warning,
    /// A failed check, e.g. "target not met".
    Failure,
}

impl NoticeLevel {
    fn class(self) -> &'static str {
        match self {
            NoticeLevel::Info => "info",
            NoticeLevel::Warning => "warning",
            NoticeLevel::Failure => "failure",
        }
    }

    fn label(self) -> &'static str {
        match self {
            NoticeLevel::Info => "Info",
            NoticeLevel::Warning => "Warning",
            NoticeLevel::Failure => "Failure",
        }
    }

    /// The ARIA role: a failure is announced at once, the others are plain notes.
    fn role(self) -> &'static str {
        match self {
            NoticeLevel::Failure => "alert",
            NoticeLevel::Info | NoticeLevel::Warning => "note",
        }
    }
}

/// A table with a header row. Cells are plain text; a cell that reads as a number (a decimal
/// float as Rust parses it, e.g. `-1.5`, `2e-3`, `NaN`, optionally followed by `%`) is
/// right-aligned, and so is the header of a column whose filled cells are all numbers. Rows
/// shorter than the widest row (or the header) are padded with empty cells.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with the column names `header` and no rows.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Table {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row of `cells`.
    pub fn row<S: Into<String>>(mut self, cells: impl IntoIterator<Item = S>) -> Self {
        self.push_row(cells);
        self
    }

    /// Appends a row of `cells` to a table held by reference (for rows made in a loop).
    pub fn push_row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }

    fn render(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let width = self
            .rows
            .iter()
            .map(Vec::len)
            .chain([self.header.len()])
            .max()
            .unwrap_or(0);
        fn cell(row: &[String], c: usize) -> &str {
            row.get(c).map_or("", String::as_str)
        }
        let numeric_column = |c: usize| {
            let mut filled = self
                .rows
                .iter()
                .map(|r| cell(r, c))
                .filter(|s| !s.trim().is_empty());
            let first = filled.next();
            first.is_some_and(is_numeric) && filled.all(is_numeric)
        };
        f.write_str("<div class=\"table-wrap\"><table>\n")?;
        if !self.header.is_empty() {
            f.write_str("<thead><tr>")?;
            for c in 0..width {
                let class = if numeric_column(c) {
                    " class=\"num\""
                } else {
                    ""
                };
                write!(
                    f,
                    "<th scope=\"col\"{class}>{}</th>",
                    escape(cell(&self.header, c))
                )?;
            }
            f.write_str("</tr></thead>\n")?;
        }
        f.write_str("<tbody>\n")?;
        for row in &self.rows {
            f.write_str("<tr>")?;
            for c in 0..width {
                let text = cell(row, c);
                let class = if is_numeric(text) {
                    " class=\"num\""
                } else {
                    ""
                };
                write!(f, "<td{class}>{}</td>", escape(text))?;
            }
            f.write_str("</tr>\n")?;
        }
        f.write_str("</tbody>\n</table></div>\n")
    }
}

/// Whether `cell` reads as a number: a decimal float as Rust parses it (`-1.5`, `2e-3`,
/// `NaN`, `inf`), optionally followed by `%`, with surrounding spaces ignored.
fn is_numeric(cell: &str) -> bool {
    let t = cell.trim();
    let t = t.strip_suffix('%').map_or(t, str::trim_end);
    !t.is_empty() && t.parse::<f64>().is_ok()
}

/// A PNG figure checked on creation (signature, header and image data all decode), with a
/// caption (paragraph markup) and an alternative text for readers who cannot see it.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    png: Vec<u8>,
    size: (u32, u32),
    caption: String,
    alt: String,
}

impl Figure {
    /// The PNG file at `path`. Errors ([`VizError::Figure`]) when the file is missing or
    /// unreadable, does not start with the PNG signature, or does not decode.
    pub fn from_png_file(
        path: impl AsRef<Path>,
        caption: impl Into<String>,
        alt: impl Into<String>,
    ) -> Result<Self> {
        let path = path.as_ref();
        let what = || format!("`{}`", path.display());
        let bytes = std::fs::read(path).map_err(|e| VizError::Figure {
            figure: what(),
            message: match e.kind() {
                std::io::ErrorKind::NotFound => "the file does not exist".into(),
                _ => format!("the file cannot be read: {e}"),
            },
        })?;
        Self::checked(bytes, caption.into(), alt.into(), what)
    }

    /// A figure from the bytes of a PNG file. Errors ([`VizError::Figure`]) as
    /// [`Figure::from_png_file`] does for the content.
    pub fn from_png_bytes(
        bytes: impl Into<Vec<u8>>,
        caption: impl Into<String>,
        alt: impl Into<String>,
    ) -> Result<Self> {
        let caption = caption.into();
        let what = || format!("captioned {caption:?}");
        Self::checked(bytes.into(), caption.clone(), alt.into(), what)
    }

    /// The image's size in pixels, `(width, height)`, from its header.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    fn checked(
        png: Vec<u8>,
        caption: String,
        alt: String,
        what: impl Fn() -> String,
    ) -> Result<Self> {
        let fail = |message: String| VizError::Figure {
            figure: what(),
            message,
        };
        if !png.starts_with(&PNG_SIGNATURE) {
            return Err(fail(if png.is_empty() {
                "the file is empty, not a PNG".into()
            } else {
                "not a PNG (it does not start with the PNG signature)".into()
            }));
        }
        let size = decode_png(&png).map_err(&fail)?;
        Ok(Figure {
            png,
            size,
            caption,
            alt,
        })
    }

    fn render(&self, f: &mut fmt::Formatter<'_>, number: usize) -> fmt::Result {
        let (w, h) = self.size;
        f.write_str("<figure>\n<img src=\"data:image/png;base64,")?;
        f.write_str(&base64::encode(&self.png))?;
        writeln!(
            f,
            "\" width=\"{w}\" height=\"{h}\" alt=\"{}\">",
            escape(&self.alt)
        )?;
        if !self.caption.is_empty() {
            writeln!(
                f,
                "<figcaption><strong>Figure {number}.</strong> {}</figcaption>",
                inline_markup(&self.caption)
            )?;
        }
        f.write_str("</figure>\n")
    }
}

/// Decodes the whole of `png` (so a truncated or corrupt file is refused here, not shown
/// broken in the browser) and returns its size; the pixels are checked against the memory
/// budget first.
fn decode_png(png: &[u8]) -> std::result::Result<(u32, u32), String> {
    let mut decoder = png::Decoder::new(png);
    // The memory budget below bounds the pixels instead of the decoder's fixed 64 MiB.
    decoder.set_limits(png::Limits { bytes: usize::MAX });
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("the PNG header does not decode: {e}"))?;
    let info = reader.info();
    let size = (info.width, info.height);
    let n = reader.output_buffer_size();
    ormp_core::budget::check(
        format!("decoding a figure of {} x {} px", size.0, size.1),
        Some(n as u64),
    )
    .map_err(|e| e.to_string())?;
    let mut pixels = vec![0; n];
    reader
        .next_frame(&mut pixels)
        .map_err(|e| format!("the PNG image data does not decode: {e}"))?;
    Ok(size)
}

#[cfg(test)]
mod tests;
