//! Text for an HTML report: escaping, and the tiny inline markup of paragraphs
//! (`**bold**` and `` `code` ``; everything else is literal text).

/// `text` with the five HTML-special characters escaped, safe both as element content and
/// inside a double- or single-quoted attribute value.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    push_escaped(&mut out, text);
    out
}

fn push_escaped(out: &mut String, text: &str) {
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
}

/// `text` as escaped HTML with `**bold**` as `<strong>` and `` `code` `` as `<code>`.
///
/// A code span is literal (no bold inside it); a bold span may hold code spans. A delimiter
/// without its closing partner, or around nothing (`****`, ``` `` ```), is kept as text.
pub(crate) fn inline_markup(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 16);
    let mut rest = text;
    while let Some(start) = rest.find(['*', '`']) {
        push_escaped(&mut out, &rest[..start]);
        let tail = &rest[start..];
        if let Some(inner) = tail.strip_prefix('`')
            && let Some(end) = inner.find('`')
            && end > 0
        {
            out.push_str("<code>");
            push_escaped(&mut out, &inner[..end]);
            out.push_str("</code>");
            rest = &inner[end + 1..];
        } else if let Some(inner) = tail.strip_prefix("**")
            && let Some(end) = inner.find("**")
            && end > 0
        {
            out.push_str("<strong>");
            push_code_spans(&mut out, &inner[..end]);
            out.push_str("</strong>");
            rest = &inner[end + 2..];
        } else {
            // An unmatched delimiter: one character of plain text.
            push_escaped(&mut out, &tail[..1]);
            rest = &tail[1..];
        }
    }
    push_escaped(&mut out, rest);
    out
}

/// Escapes `text` into `out`, turning each matched `` `code` `` span into `<code>`.
fn push_code_spans(out: &mut String, text: &str) {
    let mut rest = text;
    while let Some(start) = rest.find('`') {
        let inner = &rest[start + 1..];
        match inner.find('`') {
            Some(end) if end > 0 => {
                push_escaped(out, &rest[..start]);
                out.push_str("<code>");
                push_escaped(out, &inner[..end]);
                out.push_str("</code>");
                rest = &inner[end + 1..];
            }
            _ => {
                push_escaped(out, &rest[..=start]);
                rest = inner;
            }
        }
    }
    push_escaped(out, rest);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_the_five_special_characters() {
        assert_eq!(
            escape(r#"<a href="x">Tom & 'Jerry'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;Tom &amp; &#39;Jerry&#39;&lt;/a&gt;"
        );
        assert_eq!(escape("plain text, 95 % ± 1"), "plain text, 95 % ± 1");
    }

    #[test]
    fn bold_and_code_spans() {
        assert_eq!(
            inline_markup("the **target** is `P >= 0.9`"),
            "the <strong>target</strong> is <code>P &gt;= 0.9</code>"
        );
        assert_eq!(
            inline_markup("**run `ormp plan` first**"),
            "<strong>run <code>ormp plan</code> first</strong>"
        );
        // A code span is literal: its stars are not bold.
        assert_eq!(inline_markup("`**x**`"), "<code>**x**</code>");
        assert_eq!(
            inline_markup("`a` then **b** then `c`"),
            "<code>a</code> then <strong>b</strong> then <code>c</code>"
        );
        // A star inside a word and a lone backtick stay text.
        assert_eq!(inline_markup("2*3 = 6, it`s"), "2*3 = 6, it`s");
    }

    #[test]
    fn unmatched_or_empty_delimiters_stay_text() {
        assert_eq!(inline_markup("**open"), "**open");
        assert_eq!(inline_markup("****"), "****");
        assert_eq!(inline_markup("``"), "``");
        assert_eq!(inline_markup("a ** b"), "a ** b");
        assert_eq!(inline_markup("`a` and `b"), "<code>a</code> and `b");
    }

    #[test]
    fn markup_never_lets_html_through() {
        assert_eq!(
            inline_markup("**<script>alert(1)</script>** `<img src=x>`"),
            "<strong>&lt;script&gt;alert(1)&lt;/script&gt;</strong> <code>&lt;img src=x&gt;</code>"
        );
    }
}
