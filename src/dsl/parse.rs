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

/// Parses a whole file.
pub fn parse_file(source: &str) -> Result<File, ParseError> {
    let mut pairs =
        ScenarioParser::parse(Rule::file, source).map_err(|e| convert_error(e, source))?;
    let file = pairs.next().expect("file rule");
    let items = file
        .into_inner()
        .filter(|p| p.as_rule() != Rule::EOI)
        .map(item)
        .collect();
    Ok(File { items })
}

/// Parses one expression filling the whole source (the value of a `--set`).
pub fn parse_expr(source: &str) -> Result<Expr, ParseError> {
    // `expr ~ EOI` is spelled here rather than as a grammar rule to keep the grammar to the
    // language itself; a trailing remainder is reported as unexpected.
    let mut pairs =
        ScenarioParser::parse(Rule::expr, source).map_err(|e| convert_error(e, source))?;
    let e = pairs.next().expect("expr rule");
    let end = e.as_span().end();
    if source[end..].trim().is_empty() {
        Ok(expr(e))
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
        Rule::let_def => "`let`",
        Rule::sweep => "`sweep`",
        Rule::measure => "`measure`",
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
        "\n" => "the end of the line".to_string(),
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
    ParseError {
        span: at..(at + width).min(source.len().max(at)),
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
