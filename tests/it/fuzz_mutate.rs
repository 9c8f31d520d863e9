//! Grammar-aware mutations of scenario text: the file is cut into the language's tokens
//! (numbers, names, strings, punctuation, comments, blanks) and edited a token, a line or a
//! block at a time, the way a typo, a paste or a hostile file would.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

pub type Rng = Pcg64Mcg;

pub fn rng(seed: u64) -> Rng {
    Pcg64Mcg::seed_from_u64(seed)
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Kind {
    Blank,
    Comment,
    Str,
    Num,
    Name,
    Punct,
}

#[derive(Clone, Debug)]
pub struct Token {
    pub kind: Kind,
    pub text: String,
}

/// Cuts `text` into tokens whose concatenation is `text` again.
pub fn tokens(text: &str) -> Vec<Token> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let name_char = |c: char| c.is_alphanumeric() || c == '_';
    while i < chars.len() {
        let c = chars[i];
        let start = i;
        let kind = if c.is_whitespace() {
            while i < chars.len() && chars[i].is_whitespace() {
                i += 1;
            }
            Kind::Blank
        } else if c == '#' {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
            Kind::Comment
        } else if c == '"' {
            i += 1;
            while i < chars.len() && chars[i] != '"' && chars[i] != '\n' {
                i += 1;
            }
            if i < chars.len() && chars[i] == '"' {
                i += 1;
            }
            Kind::Str
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit))
        {
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            Kind::Num
        } else if name_char(c) {
            while i < chars.len() && name_char(chars[i]) {
                i += 1;
            }
            Kind::Name
        } else {
            i += 1;
            Kind::Punct
        };
        out.push(Token {
            kind,
            text: chars[start..i].iter().collect(),
        });
    }
    out
}

/// Replacement numbers at and past the edges of every range: zero, negative, overflowing,
/// underflowing, non-finite spellings, integers past u32/u64/f64 exactness.
const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "-0",
    "1e300",
    "1e-300",
    "1e308",
    "1e309",
    "2.5e-324",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "infinity",
    "4294967295",
    "4294967296",
    "9007199254740993",
    "18446744073709551615",
    "18446744073709551616",
    "340282366920938463463374607431768211456",
    "0.5",
    "1",
    "2",
    "1e6",
    "1e-6",
    "0.62",
    "0.63",
    "1.0000000000000002",
    "0.",
    ".5",
    "1e",
    "1..2",
    "0x10",
    "1_000",
];

/// Units and scales of every dimension the language knows, to put on a number of another.
const UNITS: &[&str] = &[
    "Pa", "MPa", "GPa", "kg/m^3", "m", "mm", "um", "µm", "s", "ms", "m/s", "m/s^2", "J/m^2",
    "N s/m", "N", "d_l", "d_f", "t_c", "t_g", "v_g", "g", "deg", "%", "K", "m^3", "1/s",
];

/// Characters a file can carry that no scenario should: unicode look-alikes, bidi
/// controls, terminal escapes, NUL, BOM, bare CR, line separators.
const ODD: &[&str] = &[
    "é",
    "µ",
    "μ",
    "λ",
    "𝛍",
    "ﬁ",
    "e\u{301}",
    "\u{202e}",
    "\u{200b}",
    "\u{0}",
    "\u{7}",
    "\u{8}",
    "\u{1b}[31m",
    "\u{1b}]0;title\u{7}",
    "\u{feff}",
    "\r",
    "\r\n",
    "\t",
    "\u{b}",
    "\u{c}",
    "\u{2028}",
    "\u{85}",
    "\u{fffd}",
    "\"",
    "{",
    "}",
    "(",
    "[",
    "=",
    "\\",
    "`",
    "<script>",
    "$(touch PWNED)",
    "|",
];

pub struct Mutator<'a> {
    /// Names the registry and the corpus know: keys, blocks, models, measures, scales.
    pub words: &'a [String],
}

/// One edit, with the 1-based line it touched (when it touched one) so that a rejection
/// can be checked to blame that line.
pub struct Edit {
    pub what: String,
    pub number_line: Option<usize>,
}

impl Mutator<'_> {
    /// Applies 1 to 3 edits to `text` (a splice partner from `other`) and returns the bytes
    /// and what was done.
    pub fn mutate(&self, rng: &mut Rng, text: &str, other: &str) -> (Vec<u8>, Vec<Edit>) {
        let n = match rng.random_range(0..10) {
            0..=5 => 1,
            6..=8 => 2,
            _ => 3,
        };
        let mut text = text.to_string();
        let mut edits = Vec::new();
        for _ in 0..n {
            let (next, edit) = self.edit(rng, &text, other);
            if let Some(next) = next {
                text = next;
                edits.push(edit);
            } else {
                // A byte-level edit ends the string stage.
                let mut bytes = text.into_bytes();
                match rng.random_range(0..2) {
                    0 => {
                        let cut = rng.random_range(0..=bytes.len());
                        bytes.truncate(cut);
                        edits.push(Edit {
                            what: format!("truncated at byte {cut}"),
                            number_line: None,
                        });
                    }
                    _ => {
                        let at = rng.random_range(0..=bytes.len());
                        let b = [0xff, 0xc3, 0x80, 0xfe, 0xe2][rng.random_range(0..5)];
                        bytes.insert(at, b);
                        edits.push(Edit {
                            what: format!("byte {b:#x} inserted at {at}"),
                            number_line: None,
                        });
                    }
                }
                return (bytes, edits);
            }
        }
        (text.into_bytes(), edits)
    }

    fn word(&self, rng: &mut Rng) -> String {
        self.words[rng.random_range(0..self.words.len())].clone()
    }

    /// One string-level edit; `None` asks for a byte-level one instead.
    fn edit(&self, rng: &mut Rng, text: &str, other: &str) -> (Option<String>, Edit) {
        let toks = tokens(text);
        let pick = |rng: &mut Rng, kind: Option<Kind>| -> Option<usize> {
            let idx: Vec<usize> = (0..toks.len())
                .filter(|&i| match kind {
                    Some(k) => toks[i].kind == k,
                    None => !matches!(toks[i].kind, Kind::Blank | Kind::Comment),
                })
                .collect();
            (!idx.is_empty()).then(|| idx[rng.random_range(0..idx.len())])
        };
        let join = |toks: &[Token]| toks.iter().map(|t| t.text.as_str()).collect::<String>();
        let line_of = |toks: &[Token], i: usize| {
            1 + toks[..i]
                .iter()
                .map(|t| t.text.matches('\n').count())
                .sum::<usize>()
        };
        let mut toks = toks.clone();
        let choice = rng.random_range(0..20);
        let mut number_line = None;
        let what = match choice {
            // A number replaced by an edge value (the most common edit).
            0..=4 => {
                let Some(i) = pick(rng, Some(Kind::Num)) else {
                    return (Some(text.to_string()), nothing());
                };
                let new = NUMBERS[rng.random_range(0..NUMBERS.len())];
                let old = std::mem::replace(&mut toks[i].text, new.to_string());
                number_line = Some(line_of(&toks, i));
                format!("number {old} → {new} on line {}", line_of(&toks, i))
            }
            // A number given a unit of another dimension.
            5 => {
                let Some(i) = pick(rng, Some(Kind::Num)) else {
                    return (Some(text.to_string()), nothing());
                };
                let unit = UNITS[rng.random_range(0..UNITS.len())];
                toks[i].text.push(' ');
                toks[i].text.push_str(unit);
                format!("unit {unit} after a number on line {}", line_of(&toks, i))
            }
            // A token deleted, duplicated or two swapped.
            6 => {
                let Some(i) = pick(rng, None) else {
                    return (Some(text.to_string()), nothing());
                };
                let old = toks.remove(i);
                format!("token `{}` deleted on line {}", old.text, line_of(&toks, i))
            }
            7 => {
                let Some(i) = pick(rng, None) else {
                    return (Some(text.to_string()), nothing());
                };
                let t = toks[i].clone();
                toks.insert(i, t.clone());
                format!("token `{}` duplicated", t.text)
            }
            8 => {
                let (Some(i), Some(j)) = (pick(rng, None), pick(rng, None)) else {
                    return (Some(text.to_string()), nothing());
                };
                toks.swap(i, j);
                "two tokens swapped".into()
            }
            // A name swapped for another word the language knows.
            9 | 10 => {
                let Some(i) = pick(rng, Some(Kind::Name)) else {
                    return (Some(text.to_string()), nothing());
                };
                let new = self.word(rng);
                let old = std::mem::replace(&mut toks[i].text, new.clone());
                format!("name {old} → {new} on line {}", line_of(&toks, i))
            }
            // A very long name or number.
            11 => {
                let Some(i) = pick(rng, None) else {
                    return (Some(text.to_string()), nothing());
                };
                let len = [300, 5_000, 70_000, 1_000_000][rng.random_range(0..4)];
                let fill = ["a", "9", "é", "("][rng.random_range(0..4)];
                toks[i].text = fill.repeat(len);
                format!("token on line {} → {len} × `{fill}`", line_of(&toks, i))
            }
            // Odd characters inserted anywhere.
            12 => {
                let odd = ODD[rng.random_range(0..ODD.len())];
                let at = rng.random_range(0..=toks.len());
                toks.insert(
                    at,
                    Token {
                        kind: Kind::Punct,
                        text: odd.to_string(),
                    },
                );
                format!("{odd:?} inserted before token {at}")
            }
            // Line ends: BOM, CRLF, bare CR.
            13 => {
                let out = match rng.random_range(0..4) {
                    0 => format!("\u{feff}{text}"),
                    1 => text.replace('\n', "\r\n"),
                    2 => text.replace('\n', "\r"),
                    _ => format!("\u{feff}\u{feff}{text}"),
                };
                return (
                    Some(out),
                    Edit {
                        what: "BOM or line ends changed".into(),
                        number_line: None,
                    },
                );
            }
            // A line deleted or duplicated; a block deleted or duplicated.
            14 | 15 => {
                let lines: Vec<&str> = text.split_inclusive('\n').collect();
                if lines.is_empty() {
                    return (Some(text.to_string()), nothing());
                }
                let l = rng.random_range(0..lines.len());
                let mut out: Vec<&str> = lines.clone();
                let what = if choice == 14 {
                    out.remove(l);
                    format!("line {} deleted", l + 1)
                } else {
                    out.insert(l, lines[l]);
                    format!("line {} duplicated", l + 1)
                };
                return (
                    Some(out.concat()),
                    Edit {
                        what,
                        number_line: None,
                    },
                );
            }
            16 => {
                let opens: Vec<usize> = (0..toks.len()).filter(|&i| toks[i].text == "{").collect();
                if opens.is_empty() {
                    return (Some(text.to_string()), nothing());
                }
                let o = opens[rng.random_range(0..opens.len())];
                let mut depth = 0;
                let mut close = toks.len() - 1;
                for (k, t) in toks.iter().enumerate().skip(o) {
                    match t.text.as_str() {
                        "{" => depth += 1,
                        "}" => {
                            depth -= 1;
                            if depth == 0 {
                                close = k;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                // Back to the start of the block's header line.
                let mut start = o;
                while start > 0 && !toks[start - 1].text.contains('\n') {
                    start -= 1;
                }
                let block: Vec<Token> = toks[start..=close].to_vec();
                if rng.random_bool(0.5) {
                    toks.drain(start..=close);
                    format!("block on line {} deleted", line_of(&toks, start))
                } else {
                    let mut dup = block;
                    dup.push(Token {
                        kind: Kind::Blank,
                        text: "\n".into(),
                    });
                    toks.splice(close + 1..close + 1, dup);
                    "block duplicated".into()
                }
            }
            // A `let` or setting with a known word as its name.
            17 => {
                let name = self.word(rng);
                let value = NUMBERS[rng.random_range(0..NUMBERS.len())];
                let line = match rng.random_range(0..3) {
                    0 => format!("let {name} = {value}\n"),
                    1 => format!("sweep {name} = [{value}, 1]\n"),
                    _ => format!("{name} = {value}\n"),
                };
                let lines: Vec<&str> = text.split_inclusive('\n').collect();
                let l = rng.random_range(0..=lines.len());
                let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
                out.insert(l, line.clone());
                return (
                    Some(out.concat()),
                    Edit {
                        what: format!("inserted {line:?} at line {}", l + 1),
                        number_line: None,
                    },
                );
            }
            // Two scenarios spliced at line boundaries.
            18 => {
                let a: Vec<&str> = text.split_inclusive('\n').collect();
                let b: Vec<&str> = other.split_inclusive('\n').collect();
                let i = rng.random_range(0..=a.len());
                let j = rng.random_range(0..=b.len());
                return (
                    Some(format!("{}{}", a[..i].concat(), b[j..].concat())),
                    Edit {
                        what: format!("spliced: lines 1..{i} of this, {}.. of another", j + 1),
                        number_line: None,
                    },
                );
            }
            // Deep nesting in an expression.
            _ => {
                if rng.random_bool(0.5) {
                    return (None, nothing());
                }
                let Some(i) = pick(rng, Some(Kind::Num)) else {
                    return (Some(text.to_string()), nothing());
                };
                let depth = [50, 500, 5000][rng.random_range(0..3)];
                let (open, close) =
                    [("(", ")"), ("[", "]"), ("-", ""), ("2^", "")][rng.random_range(0..4)];
                let old = toks[i].text.clone();
                toks[i].text = format!("{}{old}{}", open.repeat(depth), close.repeat(depth));
                format!(
                    "number on line {} nested {depth} deep in `{open}`",
                    line_of(&toks, i)
                )
            }
        };
        (Some(join(&toks)), Edit { what, number_line })
    }
}

fn nothing() -> Edit {
    Edit {
        what: "no edit (nothing to edit)".into(),
        number_line: None,
    }
}
