//! A small Markdown printer for tables in reports (arrow-cast is not a dependency).

use super::{ColumnData, Table};

/// Formats `x` to `digits` significant digits, trailing zeros dropped: fixed notation for
/// 1e-3 ≤ |x| < 1e6 (`0.1235`, `42`, `123457`), scientific otherwise (`1.235e-5`).
/// NaN → `NaN`, ±∞ → `inf`/`-inf`. Shared with the report's `fmt` filter.
pub fn format_significant(x: f64, digits: usize) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = digits.max(1);
    // The exponent after rounding to `digits` (9.9996 → 1.000e1 at 4 digits).
    let sci = format!("{:.*e}", digits - 1, x);
    let (mantissa, exp) = sci.split_once('e').expect("`{:e}` always has an exponent");
    let exp: i32 = exp.parse().expect("`{:e}` exponent is an integer");
    if (-3..6).contains(&exp) {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        let fixed = trim_zeros(format!("{x:.decimals$}"));
        if fixed == "-0" { "0".into() } else { fixed }
    } else {
        format!("{}e{exp}", trim_zeros(mantissa.to_string()))
    }
}

fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `raw` (a scenario name, a path, a swept string, a label) as Markdown text that renders
/// as exactly those characters, on one line, in prose or in a table cell: control
/// characters are shown as escapes (`\n`, `\u{1b}`), and every character that could open
/// markup is backslash-escaped: HTML and entities (`<`, `&`), code spans, links and
/// images, emphasis, table cells (`|`). An `_` inside a word (`e_n`) is no emphasis and
/// stays as it is.
pub fn text(raw: &str) -> String {
    let shown = crate::diag::escape_controls(raw);
    let chars: Vec<char> = shown.chars().collect();
    let mut out = String::with_capacity(shown.len());
    let alphanumeric = |j: Option<usize>| {
        j.and_then(|j| chars.get(j))
            .is_some_and(|c| c.is_alphanumeric())
    };
    for (i, &c) in chars.iter().enumerate() {
        let escaped = match c {
            '\\' | '`' | '*' | '~' | '[' | ']' | '<' | '&' | '|' => true,
            // A run of `_` between two letters or digits cannot open or close emphasis.
            '_' => {
                let start = chars[..i].iter().rposition(|&c| c != '_').map(|j| j + 1);
                let end = chars[i..].iter().position(|&c| c != '_').map(|j| i + j);
                !(alphanumeric(start.and_then(|s| s.checked_sub(1))) && alphanumeric(end))
            }
            _ => false,
        };
        if escaped {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// `raw` as an inline code span in prose, showing exactly its characters: the fence is one
/// backtick longer than the longest run inside, padded when the text starts or ends with a
/// backtick or a space, and control characters are shown as escapes (a newline would end
/// the paragraph). Inside a table cell use [`text`] (GitHub splits cells at `|` before it
/// sees code spans).
pub fn code(raw: &str) -> String {
    let shown = crate::diag::escape_controls(raw);
    let longest = shown.split(|c| c != '`').map(str::len).max().unwrap_or(0);
    let fence = "`".repeat(longest + 1);
    let pad = shown.starts_with(['`', ' ']) || shown.ends_with(['`', ' ']);
    let pad = if pad && !shown.trim().is_empty() {
        " "
    } else {
        ""
    };
    format!("{fence}{pad}{shown}{pad}{fence}")
}

/// `source` as a fenced code block with info string `info`: line ends normalised to `\n`
/// (CRLF and a bare CR alike), other control characters but tabs shown as escapes, the
/// fence longer than any backtick run in the text, so the block ends where the text does
/// and nothing in it is read as Markdown or HTML.
pub fn fenced(source: &str, info: &str) -> String {
    let body = source.replace("\r\n", "\n").replace('\r', "\n");
    let body: String = body
        .split('\n')
        .map(|line| {
            line.split('\t')
                .map(|part| crate::diag::escape_controls(part).into_owned())
                .collect::<Vec<_>>()
                .join("\t")
        })
        .collect::<Vec<_>>()
        .join("\n");
    // Blank lines at either end go; the first line's indentation stays.
    let body = body.trim_matches('\n');
    let longest = body.split(|c| c != '`').map(str::len).max().unwrap_or(0);
    let fence = "`".repeat(longest.max(2) + 1);
    format!("{fence}{}\n{body}\n{fence}", info_word(info))
}

/// The info string of a fence: one word, without backticks or spaces (they would end it).
fn info_word(info: &str) -> String {
    info.chars()
        .filter(|c| !c.is_whitespace() && !c.is_control() && *c != '`')
        .collect()
}

/// A table row of `cells`, each escaped as [`text`].
pub fn row<S: AsRef<str>>(cells: &[S]) -> String {
    let cells: Vec<String> = cells.iter().map(|c| text(c.as_ref())).collect();
    format!("| {} |\n", cells.join(" | "))
}

/// The table as GitHub Markdown: numbers right-aligned to `digits` significant digits,
/// nulls as `—`. At most `max_rows` rows are printed; a note below says how many were left
/// out.
pub fn markdown(table: &Table, max_rows: usize, digits: usize) -> String {
    let columns = table.columns();
    if columns.is_empty() {
        return "*(empty table)*\n".into();
    }
    let mut out = String::new();
    out.push('|');
    for c in columns {
        out.push_str(&format!(" {} |", text(&c.name)));
    }
    out.push_str("\n|");
    for c in columns {
        let numeric = !matches!(c.data, ColumnData::Str(_) | ColumnData::Bool(_));
        out.push_str(if numeric { " ---: |" } else { " :--- |" });
    }
    out.push('\n');
    let shown = table.len().min(max_rows);
    for row in 0..shown {
        out.push('|');
        for c in columns {
            let cell = match &c.data {
                ColumnData::F64(v) => format_significant(v[row], digits),
                ColumnData::OptF64(v) => {
                    v[row].map_or("—".to_string(), |x| format_significant(x, digits))
                }
                ColumnData::I64(v) => v[row].to_string(),
                ColumnData::U64(v) => v[row].to_string(),
                ColumnData::OptU64(v) => v[row].map_or("—".to_string(), |x| x.to_string()),
                ColumnData::Bool(v) => v[row].to_string(),
                ColumnData::Str(v) => text(&v[row]),
            };
            out.push_str(&format!(" {cell} |"));
        }
        out.push('\n');
    }
    if shown < table.len() {
        out.push_str(&format!("\n*({} of {} rows shown)*\n", shown, table.len()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_renders_as_itself() {
        assert_eq!(text("e_n = 0.8, Bo = 1e-5"), "e_n = 0.8, Bo = 1e-5");
        assert_eq!(text("p|q"), "p\\|q");
        assert_eq!(text("<b>x</b>"), "\\<b>x\\</b>");
        assert_eq!(text("a\nb\r`c`"), "a\\\\nb\\\\r\\`c\\`");
        assert_eq!(text("_x_ [l](u)"), "\\_x\\_ \\[l\\](u)");
        assert_eq!(text("v_hor_p_q__8f.svg"), "v_hor_p_q__8f.svg");
        assert_eq!(text("a__ b"), "a\\_\\_ b");
    }

    #[test]
    fn code_spans_outgrow_their_backticks() {
        assert_eq!(code("a b"), "`a b`");
        assert_eq!(code("a`b"), "``a`b``");
        assert_eq!(code("`x``"), "``` `x`` ```");
        assert_eq!(code("a\nb"), "`a\\nb`");
        assert_eq!(fenced("x\r\n```\ry", "scn"), "````scn\nx\n```\ny\n````");
        assert_eq!(fenced("x", "scn"), "```scn\nx\n```");
        assert_eq!(fenced("\tx\u{1b}", "scn"), "```scn\n\tx\\u{1b}\n```");
    }

    #[test]
    fn significant_digits() {
        assert_eq!(format_significant(0.123456, 4), "0.1235");
        assert_eq!(format_significant(9.99996, 4), "10");
        assert_eq!(format_significant(8.0, 4), "8");
        assert_eq!(format_significant(-2.5e-5, 3), "-2.5e-5");
        assert_eq!(format_significant(1.23456e7, 3), "1.23e7");
        assert_eq!(format_significant(123456.7, 4), "123457");
        assert_eq!(format_significant(0.001234, 2), "0.0012");
        assert_eq!(format_significant(-0.00001, 1), "-1e-5");
        assert_eq!(format_significant(0.0, 4), "0");
        assert_eq!(format_significant(f64::NAN, 4), "NaN");
        assert_eq!(format_significant(f64::NEG_INFINITY, 4), "-inf");
    }
}
