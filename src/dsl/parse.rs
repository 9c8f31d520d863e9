//! Parsing: pest grammar (`grammar/scenario.pest`) → [`syntax`](super::syntax) tree.

use super::syntax::*;
use pest::Parser;
use pest::iterators::Pair;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/scenario.pest"]
struct ScenarioParser;

/// A parse failure: where, and what was expected, in plain words.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseError {
    pub span: Span,
    pub message: String,
}

/// Largest scenario source, bytes: far above any real scenario (the paper's are < 2 kB), low
/// enough that parsing and checking stay well under a second.
pub const MAX_SOURCE_BYTES: usize = 4 << 20;

/// Deepest nesting of brackets (`(`, `[`, `{`) plus right-associative `^` chains the parser
/// accepts: the pest parser recurses through several rules per level, so without a bound
/// enough levels overflow any stack. 64 is far beyond any real scenario;
/// `tests/it/input_limits.rs` parses the deepest accepted input on a 2 MiB thread.
pub const MAX_NESTING: usize = 64;

/// Deepest expression tree (operators in a chain such as `a + b + c`, unary minus, calls,
/// brackets): evaluation recurses once per level. Split longer expressions into `let`s.
pub const MAX_EXPRESSION_DEPTH: usize = 200;

/// Parses a whole file.
pub fn parse_file(source: &str) -> Result<File, ParseError> {
    check_size(source)?;
    check_nesting(source)?;
    let mut pairs =
        ScenarioParser::parse(Rule::file, source).map_err(|e| convert_error(e, source))?;
    let file = pairs.next().expect("file rule");
    if let Some(unknown) = file
        .clone()
        .into_inner()
        .find(|p| p.as_rule() == Rule::unknown_item)
    {
        return Err(unknown_item(unknown));
    }
    let items: Vec<Item> = file
        .into_inner()
        .filter(|p| p.as_rule() != Rule::EOI)
        .map(item)
        .collect();
    let file = File { items };
    let mut too_deep = None;
    for e in file_exprs(&file) {
        if let Err(err) = check_depth(e) {
            too_deep = Some(err);
            break;
        }
    }
    match too_deep {
        None => Ok(file),
        Some(err) => {
            for item in file.items {
                dismantle_item(item);
            }
            Err(err)
        }
    }
}

/// `beds {…}`: a word before a body that is no keyword, named with the closest keyword
/// (`let`, `sweep`, `measure` or a block of the registry).
fn unknown_item(p: Pair<Rule>) -> ParseError {
    let word = p.into_inner().next().expect("a name");
    let name = word.as_str();
    let blocks: Vec<&str> = super::registry::blocks().map(|b| b.keyword).collect();
    let keywords = ["let", "sweep", "measure"]
        .into_iter()
        .chain(blocks.iter().copied());
    let hint =
        crate::diag::did_you_mean(name, keywords).map_or(String::new(), |h| format!("; {h}"));
    ParseError {
        span: span(&word),
        message: format!(
            "unknown block `{name}`: a `{{…}}` follows a block keyword ({}), or a key takes \
             `key = value`{hint}",
            blocks.join(", ")
        ),
    }
}

fn check_size(source: &str) -> Result<(), ParseError> {
    if source.len() > MAX_SOURCE_BYTES {
        return Err(ParseError {
            span: 0..0,
            message: format!(
                "the scenario is {} bytes, more than the limit of {} MiB; generate long lists with `linspace`/`logspace` instead of writing them out",
                source.len(),
                MAX_SOURCE_BYTES >> 20
            ),
        });
    }
    Ok(())
}

/// Bounds the parser's recursion before it runs: bracket depth plus the `^` chains open at
/// each bracket level (`,` and `=` end a chain; strings and comments are skipped).
fn check_nesting(source: &str) -> Result<(), ParseError> {
    let bytes = source.as_bytes();
    // Carets open at each bracket level (the outermost is the top level).
    let mut carets: Vec<usize> = vec![0];
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' && bytes[i] != b'\r' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && !matches!(bytes[i], b'"' | b'\n' | b'\r') {
                    i += 1;
                }
            }
            b'(' | b'[' | b'{' => carets.push(0),
            b')' | b']' | b'}' if carets.len() > 1 => {
                carets.pop();
            }
            b'^' => *carets.last_mut().unwrap() += 1,
            b',' | b'=' => *carets.last_mut().unwrap() = 0,
            _ => {}
        }
        let level = carets.len() - 1 + carets.iter().sum::<usize>();
        if level > MAX_NESTING {
            let width = source[i..].chars().next().map_or(1, char::len_utf8);
            return Err(ParseError {
                span: i..i + width,
                message: format!(
                    "expression nested more than {MAX_NESTING} levels deep (brackets and `^`); split it into `let` variables"
                ),
            });
        }
        i += 1;
    }
    Ok(())
}

/// Every top-level expression of a file (settings, lets, sweeps, block and measure bodies).
fn file_exprs(file: &File) -> impl Iterator<Item = &Expr> {
    file.items
        .iter()
        .flat_map(|item| -> Box<dyn Iterator<Item = &Expr>> {
            match item {
                Item::Let { value, .. } | Item::Sweep { value, .. } => {
                    Box::new(std::iter::once(value))
                }
                Item::Setting(s) => Box::new(std::iter::once(&s.value)),
                Item::Block { body, .. } => Box::new(body.iter().map(|s| &s.value)),
                Item::Measure { body, .. } => Box::new(body.iter().flatten().map(|s| &s.value)),
            }
        })
}

/// The children of an expression node.
fn children(e: &Expr) -> Vec<&Expr> {
    match &e.kind {
        ExprKind::List(v) | ExprKind::Tuple(v) => v.iter().collect(),
        ExprKind::Call { args, .. } => args.iter().map(|a| &a.value).collect(),
        ExprKind::Neg(x) => vec![x],
        ExprKind::Binary { lhs, rhs, .. } => vec![lhs, rhs],
        ExprKind::Number(_) | ExprKind::Str(_) | ExprKind::Name(_) => vec![],
    }
}

/// Rejects a tree deeper than [`MAX_EXPRESSION_DEPTH`], without recursion (the tree may be
/// arbitrarily deep: `0 + 0 + … + 0` builds a left-leaning chain).
fn check_depth(root: &Expr) -> Result<(), ParseError> {
    let mut stack = vec![(root, 1usize)];
    while let Some((e, depth)) = stack.pop() {
        if depth > MAX_EXPRESSION_DEPTH {
            return Err(ParseError {
                // The expression's first character: its full span can be megabytes long.
                span: root.span.start..root.span.start + 1,
                message: format!(
                    "expression nested more than {MAX_EXPRESSION_DEPTH} levels deep (operators in a chain, brackets, calls); split it into `let` variables"
                ),
            });
        }
        stack.extend(children(e).into_iter().map(|c| (c, depth + 1)));
    }
    Ok(())
}

/// Drops a tree without recursion (the default drop of a very deep `Box` chain overflows).
fn dismantle(root: Expr) {
    let mut stack = vec![root];
    while let Some(mut e) = stack.pop() {
        let kind = std::mem::replace(&mut e.kind, ExprKind::Number(0.0));
        match kind {
            ExprKind::List(v) | ExprKind::Tuple(v) => stack.extend(v),
            ExprKind::Call { args, .. } => stack.extend(args.into_iter().map(|a| a.value)),
            ExprKind::Neg(x) => stack.push(*x),
            ExprKind::Binary { lhs, rhs, .. } => {
                stack.push(*lhs);
                stack.push(*rhs);
            }
            ExprKind::Number(_) | ExprKind::Str(_) | ExprKind::Name(_) => {}
        }
    }
}

fn dismantle_item(item: Item) {
    match item {
        Item::Let { value, .. } | Item::Sweep { value, .. } => dismantle(value),
        Item::Setting(s) => dismantle(s.value),
        Item::Block { body, .. } => body.into_iter().for_each(|s| dismantle(s.value)),
        Item::Measure { body, .. } => body.into_iter().flatten().for_each(|s| dismantle(s.value)),
    }
}

/// Parses one expression filling the whole source (the value of a `--set`).
pub fn parse_expr(source: &str) -> Result<Expr, ParseError> {
    // `expr ~ EOI` is spelled here rather than as a grammar rule to keep the grammar to the
    // language itself; a trailing remainder is reported as unexpected.
    check_size(source)?;
    check_nesting(source)?;
    let mut pairs =
        ScenarioParser::parse(Rule::expr, source).map_err(|e| convert_error(e, source))?;
    let e = pairs.next().expect("expr rule");
    let end = e.as_span().end();
    if source[end..].trim().is_empty() {
        let e = expr(e);
        match check_depth(&e) {
            Ok(()) => Ok(e),
            Err(err) => {
                dismantle(e);
                Err(err)
            }
        }
    } else {
        let start = end + (source[end..].len() - source[end..].trim_start().len());
        Err(ParseError {
            span: start..source.len(),
            message: "unexpected text after the expression".into(),
        })
    }
}

/// Children of `p` without punctuation.
fn inner(p: Pair<Rule>) -> impl Iterator<Item = Pair<Rule>> {
    p.into_inner().filter(|q| {
        !matches!(
            q.as_rule(),
            Rule::equals
                | Rule::kw_let
                | Rule::kw_sweep
                | Rule::kw_measure
                | Rule::comma
                | Rule::close_paren
                | Rule::close_bracket
                | Rule::close_brace
        )
    })
}

fn span(p: &Pair<Rule>) -> Span {
    p.as_span().start()..p.as_span().end()
}

fn ident(p: Pair<Rule>) -> Ident {
    Ident {
        name: p.as_str().to_string(),
        span: span(&p),
    }
}

fn item(p: Pair<Rule>) -> Item {
    let s = span(&p);
    match p.as_rule() {
        Rule::let_def => {
            let mut it = inner(p);
            let name = ident(it.next().unwrap());
            Item::Let {
                name,
                value: expr(it.next().unwrap()),
            }
        }
        Rule::sweep => {
            let mut it = inner(p);
            let head = it.next().unwrap();
            let zipped = head.as_rule() == Rule::sweep_names;
            let names = if zipped {
                inner(head).map(ident).collect()
            } else {
                vec![ident(head)]
            };
            Item::Sweep {
                names,
                zipped,
                value: expr(it.next().unwrap()),
                span: s,
            }
        }
        Rule::measure => {
            let mut it = inner(p);
            let name = ident(it.next().unwrap());
            let body = it.next().map(body);
            Item::Measure {
                name,
                body,
                span: s,
            }
        }
        Rule::block => {
            let mut kind = None;
            let mut names = Vec::new();
            let mut settings = Vec::new();
            for q in inner(p) {
                match q.as_rule() {
                    Rule::block_kind => kind = Some(ident(q)),
                    Rule::name => names.push(ident(q)),
                    Rule::body => settings = body(q),
                    r => unreachable!("{r:?} in block"),
                }
            }
            Item::Block {
                kind: kind.unwrap(),
                names,
                body: settings,
                span: s,
            }
        }
        Rule::setting => Item::Setting(setting(p)),
        r => unreachable!("{r:?} as item"),
    }
}

fn body(p: Pair<Rule>) -> Vec<Setting> {
    inner(p).map(setting).collect()
}

fn setting(p: Pair<Rule>) -> Setting {
    let mut it = inner(p);
    let key = ident(it.next().unwrap());
    Setting {
        key,
        value: expr(it.next().unwrap()),
    }
}

fn binary(op: BinOp, lhs: Expr, rhs: Expr) -> Expr {
    let span = lhs.span.start..rhs.span.end;
    Expr {
        kind: ExprKind::Binary {
            op,
            lhs: Box::new(lhs),
            rhs: Box::new(rhs),
        },
        span,
    }
}

fn expr(p: Pair<Rule>) -> Expr {
    match p.as_rule() {
        Rule::expr | Rule::product => {
            let mut it = inner(p);
            let mut acc = expr(it.next().unwrap());
            while let Some(q) = it.next() {
                match q.as_rule() {
                    Rule::add_op | Rule::mul_op => {
                        let op = match q.as_str() {
                            "+" => BinOp::Add,
                            "-" => BinOp::Sub,
                            "*" => BinOp::Mul,
                            _ => BinOp::Div,
                        };
                        acc = binary(op, acc, expr(it.next().unwrap()));
                    }
                    Rule::juxtaposed => {
                        acc = binary(BinOp::Mul, acc, expr(inner(q).next().unwrap()));
                    }
                    _ => acc = binary(BinOp::Mul, acc, expr(q)),
                }
            }
            acc
        }
        Rule::unary => {
            let s = span(&p);
            let parts: Vec<_> = inner(p).collect();
            let negs = parts.iter().filter(|q| q.as_rule() == Rule::neg).count();
            let mut e = expr(parts.into_iter().last().unwrap());
            for _ in 0..negs {
                e = Expr {
                    kind: ExprKind::Neg(Box::new(e)),
                    span: s.clone(),
                };
            }
            e
        }
        Rule::power => {
            let mut it = inner(p);
            let base = expr(it.next().unwrap());
            match it.next() {
                Some(exp) => binary(BinOp::Pow, base, expr(exp)),
                None => base,
            }
        }
        Rule::number => Expr {
            kind: ExprKind::Number(p.as_str().parse().expect("grammar guarantees a float")),
            span: span(&p),
        },
        Rule::string => {
            let s = span(&p);
            let text = inner(p).next().map_or("", |q| q.as_str()).to_string();
            Expr {
                kind: ExprKind::Str(text),
                span: s,
            }
        }
        Rule::name => Expr {
            kind: ExprKind::Name(p.as_str().to_string()),
            span: span(&p),
        },
        Rule::list => {
            let s = span(&p);
            Expr {
                kind: ExprKind::List(inner(p).map(expr).collect()),
                span: s,
            }
        }
        Rule::paren => {
            let s = span(&p);
            let mut elems: Vec<Expr> = inner(p).map(expr).collect();
            if elems.len() == 1 {
                let mut e = elems.pop().unwrap();
                e.span = s;
                e
            } else {
                Expr {
                    kind: ExprKind::Tuple(elems),
                    span: s,
                }
            }
        }
        Rule::call => {
            let s = span(&p);
            let mut it = inner(p);
            let callee = ident(it.next().unwrap().into_inner().next().unwrap());
            let args = it
                .map(|a| {
                    let arg = inner(a).next().unwrap();
                    if arg.as_rule() == Rule::named_arg {
                        let mut n = inner(arg);
                        let name = ident(n.next().unwrap());
                        Arg {
                            name: Some(name),
                            value: expr(n.next().unwrap()),
                        }
                    } else {
                        Arg {
                            name: None,
                            value: expr(arg),
                        }
                    }
                })
                .collect();
            Expr {
                kind: ExprKind::Call { callee, args },
                span: s,
            }
        }
        r => unreachable!("{r:?} as expression"),
    }
}

/// Plain words for what the parser expected.
fn describe(rule: &Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::EOI => "end of file",
        Rule::let_def | Rule::kw_let => "`let`",
        Rule::sweep | Rule::kw_sweep => "`sweep`",
        Rule::measure | Rule::kw_measure => "`measure`",
        Rule::block | Rule::block_kind => "a block",
        Rule::setting => "`key = value`",
        Rule::name | Rule::callee => "a name",
        Rule::sweep_names => "`(names…)`",
        Rule::body => "`{`",
        Rule::expr | Rule::product | Rule::unary | Rule::power | Rule::juxtaposed => {
            "an expression"
        }
        Rule::add_op | Rule::mul_op => "an operator",
        Rule::equals => "`=`",
        Rule::comma => "`,`",
        Rule::close_paren => "`)`",
        Rule::close_bracket => "`]`",
        Rule::close_brace => "`}`",
        Rule::neg => "`-`",
        Rule::number => "a number",
        Rule::string => "a string",
        Rule::list => "a list",
        Rule::paren => "`(`",
        Rule::call => "a call",
        Rule::argument | Rule::named_arg => "an argument",
        _ => return None,
    })
}

/// A `{` still open at byte `at` on an earlier line, said in words: the usual cause of an
/// error that appears only at a later line or at the end of the file.
fn open_brace_before(source: &str, at: usize) -> Option<String> {
    let mut open: Vec<usize> = Vec::new();
    let (mut in_string, mut in_comment) = (false, false);
    for (i, c) in source[..at.min(source.len())].char_indices() {
        match c {
            '\n' | '\r' => in_comment = false,
            _ if in_comment => {}
            '"' => in_string = !in_string,
            _ if in_string => {}
            '#' => in_comment = true,
            '{' => open.push(i),
            '}' => {
                open.pop();
            }
            _ => {}
        }
    }
    let brace = *open.last()?;
    let line_of = |b: usize| crate::diag::line_column(source, b).0;
    if line_of(brace) == line_of(at.min(source.len())) {
        return None;
    }
    let (line_start, _) = crate::diag::line_bounds(source, brace);
    let head = source[line_start..brace].trim();
    Some(format!(
        "the `{{` of `{head}` at line {} is never closed before it",
        line_of(brace)
    ))
}

fn convert_error(e: pest::error::Error<Rule>, source: &str) -> ParseError {
    use pest::error::{ErrorVariant, InputLocation};
    let at = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let rest = &source[at.min(source.len())..];
    let token: String = match rest.chars().next() {
        None => String::new(),
        Some(c) if c.is_alphanumeric() || c == '_' => rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '.')
            .collect(),
        Some(c) => c.to_string(),
    };
    let found = match token.as_str() {
        "" => "the end of the file".to_string(),
        "\n" | "\r" => "the end of the line".to_string(),
        t => format!("`{t}`"),
    };
    let width = token.len().max(1);
    let message = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => {
            let mut words: Vec<&str> = positives.iter().filter_map(describe).collect();
            words.dedup();
            let mut unique = Vec::new();
            for w in words {
                if !unique.contains(&w) {
                    unique.push(w);
                }
            }
            let expected = match unique.len() {
                0 => "something else".to_string(),
                1 => unique[0].to_string(),
                n => format!("{} or {}", unique[..n - 1].join(", "), unique[n - 1]),
            };
            format!("syntax error: expected {expected}, found {found}")
        }
        ErrorVariant::CustomError { message } => format!("syntax error: {message}"),
    };
    let message = match open_brace_before(source, at) {
        Some(hint) => format!("{message}; {hint}"),
        None => message,
    };
    ParseError {
        span: at..(at + width).min(source.len().max(at)),
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grammar names the block keywords (it must, to end an expression where a block
    /// begins); they must be the registry's, experiments included.
    #[test]
    fn the_grammar_knows_every_registry_block() {
        let grammar = include_str!("../../grammar/scenario.pest");
        let line = grammar
            .lines()
            .find(|l| l.starts_with("block_keyword"))
            .expect("a block_keyword rule");
        let mut in_grammar: Vec<&str> = line.split('"').skip(1).step_by(2).collect();
        let mut in_registry: Vec<&str> = super::super::registry::blocks()
            .map(|b| b.keyword)
            .collect();
        in_grammar.sort_unstable();
        in_registry.sort_unstable();
        assert_eq!(
            in_grammar, in_registry,
            "grammar/scenario.pest's `block_keyword` must list the registry's blocks"
        );
    }

    #[test]
    fn juxtaposition_stops_at_next_key() {
        let f = parse_file("material glass { density = 2500 kg/m^3  young = 1e7 Pa }").unwrap();
        let Item::Block { body, .. } = &f.items[0] else {
            panic!()
        };
        assert_eq!(body.len(), 2);
        assert_eq!(body[1].key.name, "young");
    }

    #[test]
    fn keywords_end_expressions() {
        let f = parse_file("let a = 8\nlet b = 2 d_l\nmeasure x").unwrap();
        assert_eq!(f.items.len(), 3);
    }

    #[test]
    fn error_says_what_was_expected() {
        let e = parse_file("let x 3").unwrap_err();
        assert_eq!(e.message, "syntax error: expected `=`, found `3`");
    }
}
