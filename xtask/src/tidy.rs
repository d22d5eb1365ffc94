//! The workspace tidy rules, as pure functions over file text: no `.rs` file longer than
//! [`MAX_FILE_LINES`], no `fn` longer than [`MAX_FN_LINES`] (found by a small lexer that
//! skips strings, raw strings, char literals and comments), and every `.rs` file opening with
//! a `//!` doc line. [`check_tree`] applies them to `crates/` and `xtask/`.

use std::fmt;
use std::path::{Path, PathBuf};

/// The longest a `.rs` file may be, in lines.
pub const MAX_FILE_LINES: usize = 800;

/// The longest a `fn` may be, in lines from the line of `fn` to that of its closing brace.
pub const MAX_FN_LINES: usize = 150;

/// One broken rule: where, and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Violation {
    /// The file, relative to the tree checked.
    pub path: PathBuf,
    /// The 1-based line the violation points at.
    pub line: usize,
    /// What is wrong, e.g. ``fn `run` is 488 lines (limit 150)``.
    pub what: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.path.display(), self.line, self.what)
    }
}

/// A violation when `text` has more than `max_lines` lines (pointing at line 1).
pub fn check_file_lines(path: &Path, text: &str, max_lines: usize) -> Option<Violation> {
    let n = text.lines().count();
    (n > max_lines).then(|| Violation {
        path: path.to_path_buf(),
        line: 1,
        what: format!("file is {n} lines (limit {max_lines})"),
    })
}

/// Every `fn` of `text` whose body spans more than `max_fn_lines` lines, in source order.
pub fn long_functions(path: &Path, text: &str, max_fn_lines: usize) -> Vec<Violation> {
    function_spans(text)
        .into_iter()
        .filter(|f| f.lines() > max_fn_lines)
        .map(|f| Violation {
            path: path.to_path_buf(),
            line: f.start,
            what: format!(
                "fn `{}` is {} lines (limit {max_fn_lines})",
                f.name,
                f.lines()
            ),
        })
        .collect()
}

/// A violation when the first line of `text` is not a `//!` doc line.
pub fn check_module_doc(path: &Path, text: &str) -> Option<Violation> {
    let first = text.lines().next().unwrap_or("");
    (!first.starts_with("//!")).then(|| Violation {
        path: path.to_path_buf(),
        line: 1,
        what: "file does not start with a `//!` doc line".into(),
    })
}

/// All three rules on one file, with the default limits.
pub fn check_file(path: &Path, text: &str) -> Vec<Violation> {
    let mut out: Vec<Violation> = check_module_doc(path, text).into_iter().collect();
    out.extend(check_file_lines(path, text, MAX_FILE_LINES));
    out.extend(long_functions(path, text, MAX_FN_LINES));
    out
}

/// [`check_file`] on every `*.rs` file under `root/crates` and `root/xtask` (skipping
/// `target/` and hidden directories), in path order; paths are relative to `root`. A file or
/// directory that cannot be read is itself a violation.
pub fn check_tree(root: &Path) -> Vec<Violation> {
    let mut files = Vec::new();
    let mut out = Vec::new();
    for top in ["crates", "xtask"] {
        collect_rs_files(root, &root.join(top), &mut files, &mut out);
    }
    files.sort();
    for file in files {
        let rel = file.strip_prefix(root).unwrap_or(&file).to_path_buf();
        match std::fs::read_to_string(&file) {
            Ok(text) => out.extend(check_file(&rel, &text)),
            Err(e) => out.push(Violation {
                path: rel,
                line: 1,
                what: format!("cannot read: {e}"),
            }),
        }
    }
    out
}

fn collect_rs_files(root: &Path, dir: &Path, files: &mut Vec<PathBuf>, out: &mut Vec<Violation>) {
    let unreadable = |e: std::io::Error| Violation {
        path: dir.strip_prefix(root).unwrap_or(dir).to_path_buf(),
        line: 1,
        what: format!("cannot read directory: {e}"),
    };
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) => return out.push(unreadable(e)),
    };
    for entry in entries {
        let entry = match entry {
            Ok(entry) => entry,
            Err(e) => {
                out.push(unreadable(e));
                continue;
            }
        };
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        match entry.file_type() {
            Ok(t) if t.is_dir() => {
                if name != "target" && !name.starts_with('.') {
                    collect_rs_files(root, &path, files, out);
                }
            }
            Ok(t) if t.is_file() && name.ends_with(".rs") => files.push(path),
            Ok(_) => {}
            Err(e) => out.push(unreadable(e)),
        }
    }
}

/// A `fn` with a body: its name and the lines of `fn` and of the closing brace (1-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FnSpan {
    /// The function's name (`r#` kept for raw identifiers).
    pub name: String,
    /// The line of the `fn` keyword.
    pub start: usize,
    /// The line of the body's closing brace.
    pub end: usize,
}

impl FnSpan {
    /// Lines from `fn` to the closing brace, both included.
    pub fn lines(&self) -> usize {
        self.end - self.start + 1
    }
}

/// Every `fn` with a body in `text` (nested ones, methods and trait defaults included), in
/// source order. Declarations without a body (`fn f();`) and `fn(..)` pointer types are
/// skipped; so is a body whose braces do not balance.
pub fn function_spans(text: &str) -> Vec<FnSpan> {
    let toks = lex(text);
    let mut close = vec![None; toks.len()];
    let mut open = Vec::new();
    for (k, t) in toks.iter().enumerate() {
        match t.tok {
            Tok::Punct('{') => open.push(k),
            Tok::Punct('}') => {
                if let Some(o) = open.pop() {
                    close[o] = Some(k);
                }
            }
            _ => {}
        }
    }
    let mut spans = Vec::new();
    for (k, t) in toks.iter().enumerate() {
        if t.tok != Tok::Ident("fn") {
            continue;
        }
        let Some(Tok::Ident(name)) = toks.get(k + 1).map(|t| t.tok) else {
            continue;
        };
        let Some(body) = body_open(&toks, k + 2) else {
            continue;
        };
        if let Some(c) = close[body] {
            spans.push(FnSpan {
                name: name.to_string(),
                start: t.line,
                end: toks[c].line,
            });
        }
    }
    spans
}

/// The index of the `{` opening the body of a `fn` whose signature starts at token `from`:
/// the first `{` outside parentheses and brackets, unless a `;` or `}` comes first.
fn body_open(toks: &[Token<'_>], from: usize) -> Option<usize> {
    let mut depth = 0usize;
    for (j, t) in toks.iter().enumerate().skip(from) {
        match t.tok {
            Tok::Punct('(' | '[') => depth += 1,
            Tok::Punct(')' | ']') => depth = depth.saturating_sub(1),
            Tok::Punct('{') if depth == 0 => return Some(j),
            Tok::Punct(';' | '}') if depth == 0 => return None,
            _ => {}
        }
    }
    None
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tok<'a> {
    /// An identifier or keyword (`r#name` for raw identifiers).
    Ident(&'a str),
    /// One ASCII punctuation character.
    Punct(char),
    /// A string, char, byte or number literal, or a lifetime.
    Literal,
}

#[derive(Debug, Clone, Copy)]
struct Token<'a> {
    tok: Tok<'a>,
    line: usize,
}

fn is_ident_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_' || b >= 0x80
}

/// Splits Rust source into identifiers, punctuation and literals, with their lines; comments
/// and whitespace are dropped. Good enough for counting braces, not a full Rust lexer.
fn lex(text: &str) -> Vec<Token<'_>> {
    let mut lx = Lexer {
        b: text.as_bytes(),
        i: 0,
        line: 1,
    };
    let mut toks = Vec::new();
    while let Some(&c) = lx.b.get(lx.i) {
        let line = lx.line;
        let tok = match c {
            b'\n' => {
                lx.line += 1;
                lx.i += 1;
                continue;
            }
            _ if c.is_ascii_whitespace() => {
                lx.i += 1;
                continue;
            }
            b'/' if lx.at(1) == Some(b'/') => {
                while lx.b.get(lx.i).is_some_and(|&b| b != b'\n') {
                    lx.i += 1;
                }
                continue;
            }
            b'/' if lx.at(1) == Some(b'*') => {
                lx.block_comment();
                continue;
            }
            b'"' => {
                lx.i += 1;
                lx.string();
                Tok::Literal
            }
            b'\'' => {
                lx.char_or_lifetime();
                Tok::Literal
            }
            _ if c.is_ascii_digit() => {
                lx.ident_bytes();
                Tok::Literal
            }
            _ if is_ident_byte(c) => {
                if lx.prefixed_literal() {
                    Tok::Literal
                } else {
                    let start = lx.i;
                    if c == b'r' && lx.at(1) == Some(b'#') {
                        lx.i += 2;
                    }
                    lx.ident_bytes();
                    Tok::Ident(&text[start..lx.i])
                }
            }
            _ => {
                lx.i += 1;
                Tok::Punct(c as char)
            }
        };
        toks.push(Token { tok, line });
    }
    toks
}

struct Lexer<'a> {
    b: &'a [u8],
    i: usize,
    line: usize,
}

impl Lexer<'_> {
    /// The byte `k` places after the current one.
    fn at(&self, k: usize) -> Option<u8> {
        self.b.get(self.i + k).copied()
    }

    /// Advances one byte, counting newlines.
    fn bump(&mut self) {
        if self.b.get(self.i) == Some(&b'\n') {
            self.line += 1;
        }
        self.i += 1;
    }

    fn ident_bytes(&mut self) {
        while self.b.get(self.i).is_some_and(|&b| is_ident_byte(b)) {
            self.i += 1;
        }
    }

    /// A (nested) block comment starting at `/*`.
    fn block_comment(&mut self) {
        self.i += 2;
        let mut depth = 1;
        while self.i < self.b.len() {
            match (self.b[self.i], self.at(1)) {
                (b'/', Some(b'*')) => {
                    depth += 1;
                    self.i += 2;
                }
                (b'*', Some(b'/')) => {
                    depth -= 1;
                    self.i += 2;
                    if depth == 0 {
                        return;
                    }
                }
                _ => self.bump(),
            }
        }
    }

    /// The rest of a string with escapes, just after its opening quote.
    fn string(&mut self) {
        while let Some(&b) = self.b.get(self.i) {
            match b {
                b'\\' => {
                    self.i += 1;
                    if self.i < self.b.len() {
                        self.bump();
                    }
                }
                b'"' => {
                    self.i += 1;
                    return;
                }
                _ => self.bump(),
            }
        }
    }

    /// A raw string at `r`: `r"..."`, `r#"..."#`, any number of hashes.
    fn raw_string(&mut self) {
        self.i += 1;
        let mut hashes = 0;
        while self.at(0) == Some(b'#') {
            hashes += 1;
            self.i += 1;
        }
        self.i += 1; // the opening quote
        while self.i < self.b.len() {
            if self.b[self.i] == b'"' && (1..=hashes).all(|k| self.at(k) == Some(b'#')) {
                self.i += 1 + hashes;
                return;
            }
            self.bump();
        }
    }

    /// A char literal (`'x'`, `'\n'`, `'\u{7b}'`, `'{'`) or a lifetime / label (`'a`), at
    /// the quote.
    fn char_or_lifetime(&mut self) {
        self.i += 1;
        if self.at(0) == Some(b'\\') {
            self.i += 2;
            while self
                .b
                .get(self.i)
                .is_some_and(|&b| b != b'\'' && b != b'\n')
            {
                self.i += 1;
            }
            self.i += 1;
            return;
        }
        let len = std::str::from_utf8(&self.b[self.i..])
            .ok()
            .and_then(|s| s.chars().next())
            .map_or(1, char::len_utf8);
        if self.at(len) == Some(b'\'') {
            // `'\n'` never gets here, so a newline inside needs no counting.
            self.i += len + 1;
        } else {
            self.ident_bytes();
        }
    }

    /// At an identifier start: consumes a prefixed literal (`b'x'`, `b".."`, `c".."`,
    /// `r".."`, `r#".."#`, `br".."`, `cr#".."#`) and returns true, or returns false.
    fn prefixed_literal(&mut self) -> bool {
        let raw_at = |k: usize| {
            self.at(k) == Some(b'r') && {
                let mut j = k + 1;
                while self.at(j) == Some(b'#') {
                    j += 1;
                }
                self.at(j) == Some(b'"')
            }
        };
        match (self.at(0), self.at(1)) {
            (Some(b'b'), Some(b'\'')) => {
                self.i += 1;
                self.char_or_lifetime();
            }
            (Some(b'b' | b'c'), Some(b'"')) => {
                self.i += 2;
                self.string();
            }
            (Some(b'r'), _) if raw_at(0) => self.raw_string(),
            (Some(b'b' | b'c'), Some(b'r')) if raw_at(1) => {
                self.i += 1;
                self.raw_string();
            }
            _ => return false,
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("crates/x/src/y.rs")
    }

    /// A `fn` named `name` spanning exactly `lines` lines (at least 2).
    fn fn_of(name: &str, lines: usize) -> String {
        let mut s = format!("fn {name}() {{\n");
        for k in 0..lines - 2 {
            s.push_str(&format!("    let _x{k} = {k};\n"));
        }
        s.push_str("}\n");
        s
    }

    fn names(text: &str) -> Vec<(String, usize, usize)> {
        function_spans(text)
            .into_iter()
            .map(|f| (f.name, f.start, f.end))
            .collect()
    }

    #[test]
    fn file_of_800_lines_passes_801_fails() {
        let text = |n: usize| {
            let mut s = String::from("//! doc\n");
            s.push_str(&"// line\n".repeat(n - 1));
            s
        };
        assert_eq!(text(800).lines().count(), 800);
        assert_eq!(check_file_lines(p(), &text(800), MAX_FILE_LINES), None);
        let v = check_file_lines(p(), &text(801), MAX_FILE_LINES).expect("violation");
        assert_eq!(
            v.to_string(),
            "crates/x/src/y.rs:1: file is 801 lines (limit 800)"
        );
        assert!(check_file(p(), &text(800)).is_empty());
    }

    #[test]
    fn fn_of_150_lines_passes_151_fails() {
        let ok = fn_of("ok", 150);
        assert_eq!(ok.lines().count(), 150);
        assert!(long_functions(p(), &ok, MAX_FN_LINES).is_empty());
        let text = format!("//! doc\n\n{}", fn_of("run", 151));
        let v = long_functions(p(), &text, MAX_FN_LINES);
        assert_eq!(v.len(), 1);
        assert_eq!(
            v[0].to_string(),
            "crates/x/src/y.rs:3: fn `run` is 151 lines (limit 150)"
        );
    }

    #[test]
    fn braces_in_strings_and_raw_strings_do_not_count() {
        let text = r####"
fn a() {
    let s = "}}} \" }";
    let r = r#"}" }"#;
    let rr = r##"}"# }"##;
    let b = b"}";
    let br = br#"}"#;
    let c = c"}";
    let e = "\\";
    let m = "multi
    line }";
}
fn b() {}
"####;
        assert_eq!(names(text), [("a".into(), 2, 12), ("b".into(), 13, 13)]);
    }

    #[test]
    fn braces_in_comments_do_not_count() {
        let text =
            "fn a() {\n    // }\n    /* } /* nested } */ } */\n    /// }\n}\n//! }\nfn b() {\n}\n";
        assert_eq!(names(text), [("a".into(), 1, 5), ("b".into(), 7, 8)]);
    }

    #[test]
    fn char_literals_and_lifetimes() {
        let text = r#"
fn a<'a>(x: &'a str) -> &'static str {
    let c = '}';
    let o = '{';
    let q = '\'';
    let u = '\u{7d}';
    let bs = '\\';
    let b = b'}';
    let e = 'é';
    'outer: loop { break 'outer; }
    x
}
fn b<'b>(_: &'b ()) {}
"#;
        assert_eq!(names(text), [("a".into(), 2, 12), ("b".into(), 13, 13)]);
    }

    #[test]
    fn nested_fns_impl_blocks_and_declarations() {
        let text = "\
impl Foo {
    fn outer(&self) -> u32 {
        fn inner() -> u32 {
            1
        }
        inner()
    }
    pub fn r#match(&self) {}
}
trait T {
    fn decl(&self, a: [u8; 4]);
    fn default(&self) where Self: Sized {
        let f: fn(u32) -> u32 = |x| x;
    }
}
macro_rules! m { ($n:ident) => { fn $n() {} }; }
";
        assert_eq!(
            names(text),
            [
                ("outer".into(), 2, 7),
                ("inner".into(), 3, 5),
                ("r#match".into(), 8, 8),
                ("default".into(), 12, 14),
            ]
        );
    }

    #[test]
    fn long_fn_inside_impl_is_found() {
        let body = fn_of("big", 200).replace('\n', "\n    ");
        let text = format!(
            "//! doc\nimpl S {{\n    {body}\n    {}}}\n",
            fn_of("small", 3)
        );
        let v = long_functions(p(), &text, MAX_FN_LINES);
        assert_eq!(v.len(), 1, "{v:?}");
        assert_eq!(v[0].line, 3);
        assert_eq!(v[0].what, "fn `big` is 200 lines (limit 150)");
    }

    #[test]
    fn module_doc_rule() {
        assert_eq!(check_module_doc(p(), "//! ok\nfn a() {}\n"), None);
        let v = check_module_doc(p(), "use x;\n").expect("violation");
        assert_eq!(
            v.to_string(),
            "crates/x/src/y.rs:1: file does not start with a `//!` doc line"
        );
        assert!(check_module_doc(p(), "").is_some());
        assert!(check_module_doc(p(), "/// item doc\n").is_some());
    }

    #[test]
    fn check_tree_walks_crates_and_xtask_but_not_target() {
        let dir = tempfile::tempdir().expect("tmp");
        let root = dir.path();
        let write = |rel: &str, text: &str| {
            let path = root.join(rel);
            std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
            std::fs::write(path, text).expect("write");
        };
        write("crates/a/src/lib.rs", "//! ok\n");
        write("crates/a/src/bad.rs", "fn f() {}\n");
        write("crates/a/target/debug/gen.rs", "no doc\n");
        write(
            "xtask/src/long.rs",
            &format!("//! doc\n{}", fn_of("run", 151)),
        );
        write("xtask/notes.txt", "not rust\n");
        write("other/x.rs", "no doc\n");
        let v: Vec<String> = check_tree(root).iter().map(ToString::to_string).collect();
        assert_eq!(
            v,
            [
                "crates/a/src/bad.rs:1: file does not start with a `//!` doc line",
                "xtask/src/long.rs:2: fn `run` is 151 lines (limit 150)",
            ]
        );
    }
}
