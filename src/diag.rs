//! Diagnostics: problems found in a scenario, as values, rendered once like rustc.
//!
//! ```text
//! scenarios/x.scn:9:41: error: unknown key `yung` in `material`
//!   |
//! 9 | material glass { density = 2500 kg/m^3  yung = 1e7 Pa  poisson = 0.17 }
//!   |                                         ^^^^
//!   = help: did you mean `young`?
//! ```

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    Error,
    Warning,
}

impl Severity {
    fn label(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }
}

/// One problem at one place of one source.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub file: PathBuf,
    /// Byte range in the source.
    pub span: Range<usize>,
    /// 1-based line of `span.start`.
    pub line: usize,
    /// 1-based column (in characters) of `span.start`.
    pub column: usize,
    pub message: String,
    pub hints: Vec<String>,
}

impl Diagnostic {
    /// `FILE:LINE:COL: warning: message (help: …)` on one line, for reports and logs.
    pub fn one_line(&self) -> String {
        let mut out = format!(
            "{}:{}:{}: {}: {}",
            escape_controls(&self.file.display().to_string()),
            self.line,
            self.column,
            self.severity.label(),
            escape_controls(&self.message)
        );
        for h in &self.hints {
            out.push_str(&format!(" (help: {})", escape_controls(h)));
        }
        out
    }
}

/// Most diagnostics kept: a file that is wrong everywhere reports its first problems, then
/// how many more there were (and costs no more than that to check).
pub const MAX_DIAGNOSTICS: usize = 100;

/// A set of diagnostics with the sources they point into.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    pub items: Vec<Diagnostic>,
    /// `(display path, text)` of every source a diagnostic may point into.
    pub sources: Vec<(PathBuf, String)>,
    /// Diagnostics beyond [`MAX_DIAGNOSTICS`], counted, not kept (errors among them still
    /// make [`Diagnostics::has_errors`] true).
    pub dropped: usize,
    pub dropped_errors: bool,
}

/// 1-based line and column (in characters) of byte offset `at`. A line ends at LF, CRLF
/// or a bare CR (old Mac files), so a CR-only file is located line by line too.
pub fn line_column(source: &str, at: usize) -> (usize, usize) {
    let at = floor_char_boundary(source, at);
    let before = &source[..at];
    let bare_cr = before
        .match_indices('\r')
        .filter(|&(i, _)| source.as_bytes().get(i + 1) != Some(&b'\n'))
        .count();
    let line = before.matches('\n').count() + bare_cr + 1;
    let (line_start, _) = line_bounds(source, at);
    (line, source[line_start..at].chars().count() + 1)
}

/// Byte range of the line holding offset `at`, without its line end (LF, CRLF or CR).
pub fn line_bounds(source: &str, at: usize) -> (usize, usize) {
    let at = floor_char_boundary(source, at);
    // A CR directly before an LF is one line end with it: the line starts after the LF.
    let bytes = source.as_bytes();
    let start = source[..at]
        .match_indices(['\n', '\r'])
        .rfind(|&(i, m)| !(m == "\r" && bytes.get(i + 1) == Some(&b'\n')))
        .map_or(0, |(i, _)| i + 1);
    let end = source[at..]
        .find(['\n', '\r'])
        .map_or(source.len(), |i| at + i);
    (start, end)
}

fn floor_char_boundary(source: &str, at: usize) -> usize {
    let mut at = at.min(source.len());
    while !source.is_char_boundary(at) {
        at -= 1;
    }
    at
}

impl Diagnostics {
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers a source; diagnostics for `file` are rendered with its lines.
    pub fn add_source(&mut self, file: &Path, text: &str) {
        if !self.sources.iter().any(|(f, _)| f == file) {
            self.sources.push((file.to_path_buf(), text.to_string()));
        }
    }

    fn source(&self, file: &Path) -> Option<&str> {
        self.sources
            .iter()
            .find(|(f, _)| f == file)
            .map(|(_, s)| s.as_str())
    }

    /// Adds a diagnostic at `span` of the registered source `file`, computing line and column.
    pub fn push(
        &mut self,
        severity: Severity,
        file: &Path,
        span: Range<usize>,
        message: impl Into<String>,
        hints: Vec<String>,
    ) {
        if self.items.len() >= MAX_DIAGNOSTICS {
            self.dropped += 1;
            self.dropped_errors |= severity == Severity::Error;
            return;
        }
        let (line, column) = self
            .source(file)
            .map_or((1, 1), |s| line_column(s, span.start));
        self.items.push(Diagnostic {
            severity,
            file: file.to_path_buf(),
            span,
            line,
            column,
            message: message.into(),
            hints,
        });
    }

    pub fn error(&mut self, file: &Path, span: Range<usize>, message: impl Into<String>) {
        self.push(Severity::Error, file, span, message, Vec::new());
    }

    pub fn error_with(
        &mut self,
        file: &Path,
        span: Range<usize>,
        message: impl Into<String>,
        hints: Vec<String>,
    ) {
        self.push(Severity::Error, file, span, message, hints);
    }

    pub fn extend(&mut self, other: Diagnostics) {
        for (f, s) in &other.sources {
            self.add_source(f, s);
        }
        self.items.extend(other.items);
        self.dropped += other.dropped;
        self.dropped_errors |= other.dropped_errors;
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    pub fn has_errors(&self) -> bool {
        self.dropped_errors || self.items.iter().any(|d| d.severity == Severity::Error)
    }

    /// Adds a warning: something declared that has no effect; the run goes on.
    pub fn warning(
        &mut self,
        file: &Path,
        span: Range<usize>,
        message: impl Into<String>,
        hints: Vec<String>,
    ) {
        self.push(Severity::Warning, file, span, message, hints);
    }

    /// Sorts by source order (sources in registration order, then position) and drops
    /// repeats of the same message at the same place (a sweep reports each problem once).
    pub fn normalize(&mut self) {
        let order = |f: &Path| self.sources.iter().position(|(s, _)| s == f);
        let mut keyed: Vec<_> = self
            .items
            .drain(..)
            .enumerate()
            .map(|(i, d)| ((order(&d.file), d.span.start, d.span.end, i), d))
            .collect();
        keyed.sort_by_key(|a| a.0);
        let mut seen = std::collections::HashSet::new();
        for (_, d) in keyed {
            let key = (
                d.file.clone(),
                d.span.start,
                d.span.end,
                d.message.clone(),
                d.severity,
            );
            if seen.insert(key) {
                self.items.push(d);
            }
        }
    }

    /// Renders every diagnostic: `FILE:LINE:COL: error: message`, the source line, a caret
    /// line under the span, then `= help:` lines.
    pub fn render(&self) -> String {
        let mut out = String::new();
        for d in &self.items {
            out.push_str(&format!(
                "{}:{}:{}: {}: {}\n",
                escape_controls(&d.file.display().to_string()),
                d.line,
                d.column,
                d.severity.label(),
                escape_controls(&d.message)
            ));
            if let Some(source) = self.source(&d.file) {
                let start = d.span.start.min(source.len());
                let (line_start, line_end) = line_bounds(source, start);
                let number = d.line.to_string();
                let gutter = " ".repeat(number.len());
                let end = d.span.end.clamp(start, line_end);
                // Shown escaped, the caret measured on the escaped text so it stays under
                // its span; a CR before the newline is the line end, not text.
                let shown_end =
                    line_start + source[line_start..line_end].trim_end_matches('\r').len();
                let (start, end) = (start.min(shown_end), end.min(shown_end));
                let before = escape_controls(&source[line_start..start]);
                let spanned = escape_controls(&source[start..end.max(start)]);
                let after = escape_controls(&source[end.max(start)..shown_end]);
                let text = format!("{before}{spanned}{after}");
                let pad = before.chars().count();
                let width = spanned.chars().count().max(1);
                let (text, pad, width) = snippet_window(&text, pad, width);
                out.push_str(&format!("{gutter} |\n{number} | {text}\n"));
                out.push_str(&format!(
                    "{gutter} | {}{}\n",
                    " ".repeat(pad),
                    "^".repeat(width)
                ));
            }
            for h in &d.hints {
                out.push_str(&format!("  = help: {}\n", escape_controls(h)));
            }
        }
        if self.dropped > 0 {
            out.push_str(&format!(
                "… and {} more diagnostic{} not shown (fix these first)\n",
                self.dropped,
                if self.dropped == 1 { "" } else { "s" }
            ));
        }
        out
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}

impl std::error::Error for Diagnostics {}

/// Whether a terminal acts on `c` rather than showing it: the control characters (C0, DEL,
/// C1) and the bidirectional formatting characters (embeddings and overrides U+202A–U+202E,
/// isolates U+2066–U+2069, the marks U+200E, U+200F and U+061C), which reorder what
/// follows them on the line (the "Trojan Source" trick).
pub fn acts_on_terminal(c: char) -> bool {
    c.is_control()
        || ('\u{202a}'..='\u{202e}').contains(&c)
        || ('\u{2066}'..='\u{2069}').contains(&c)
        || matches!(c, '\u{200e}' | '\u{200f}' | '\u{061c}')
}

/// `text` for a terminal: every character a terminal acts on ([`acts_on_terminal`]) shown as
/// its Rust escape (`\n`, `\t`, `\u{1b}`, `\u{202e}`), so that a file name or a scenario
/// line cannot move the cursor, recolour the terminal, reorder the line or forge a line of
/// output. Text without one is borrowed unchanged.
pub fn escape_controls(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.chars().any(acts_on_terminal) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if acts_on_terminal(c) {
            // `escape_debug` spells `\n` and `\t` as a reader expects; a character it would
            // print as it is (a bidi control may count as printable) gets `\u{…}`.
            let debug: String = c.escape_debug().collect();
            if debug.chars().eq(std::iter::once(c)) {
                out.extend(c.escape_unicode());
            } else {
                out.push_str(&debug);
            }
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

/// [`escape_controls`] line by line: a multi-line message keeps its line breaks, every other
/// control character is shown escaped (messages that quote user paths and values).
pub fn escape_controls_in_lines(text: &str) -> String {
    text.split('\n')
        .map(|line| escape_controls(line).into_owned())
        .collect::<Vec<_>>()
        .join("\n")
}

/// Longest source line shown whole under a diagnostic, in characters.
const SNIPPET_CHARS: usize = 160;

/// The part of a long source line around its caret (`…` marks the cuts): a 3 MB line
/// would otherwise be printed whole under its error. Returns the text, the caret's column
/// in it and its width (at most [`SNIPPET_CHARS`] / 2).
fn snippet_window(text: &str, pad: usize, width: usize) -> (String, usize, usize) {
    let chars = text.chars().count();
    if chars <= SNIPPET_CHARS {
        return (text.to_string(), pad, width);
    }
    let width = width.min(SNIPPET_CHARS / 2);
    let context = (SNIPPET_CHARS - width) / 2;
    let from = pad.saturating_sub(context);
    let to = (pad + width + context).min(chars);
    let mut shown: String = text.chars().skip(from).take(to - from).collect();
    let mut caret = pad - from;
    if from > 0 {
        shown.insert(0, '…');
        caret += 1;
    }
    if to < chars {
        shown.push('…');
    }
    (shown, caret, width)
}

/// The closest candidate to `word` by Levenshtein distance, if it is close enough to be a
/// plausible typo (distance at most a third of the word's length, at least 1).
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| {
            (
                strsim::levenshtein(&word.to_lowercase(), &c.to_lowercase()),
                c,
            )
        })
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| format!("did you mean `{c}`?"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_line_is_cut_around_its_caret() {
        let line = format!("{}bad{}", "a".repeat(5000), "b".repeat(5000));
        let (text, pad, width) = snippet_window(&line, 5000, 3);
        assert!(text.chars().count() <= SNIPPET_CHARS + 2, "{}", text.len());
        assert_eq!(
            text.chars().skip(pad).take(width).collect::<String>(),
            "bad"
        );
        assert!(text.starts_with('…') && text.ends_with('…'));
        let (short, p, w) = snippet_window("x = 1", 4, 1);
        assert_eq!((short.as_str(), p, w), ("x = 1", 4, 1));
    }

    #[test]
    fn renders_caret_under_span() {
        let mut d = Diagnostics::new();
        let f = Path::new("a.scn");
        d.add_source(f, "let x = 1\nlet y = zz\n");
        d.error_with(f, 18..20, "undefined variable `zz`", vec!["x".into()]);
        assert_eq!(
            d.render(),
            "a.scn:2:9: error: undefined variable `zz`\n  |\n2 | let y = zz\n  |         ^^\n  = help: x\n"
        );
    }

    #[test]
    fn suggests_close_names_only() {
        assert_eq!(
            did_you_mean("yung", ["density", "young"]),
            Some("did you mean `young`?".into())
        );
        assert_eq!(did_you_mean("xyz", ["density", "young"]), None);
    }
}
