//! The syntax tree of a `.scn` file: what was written, with byte spans, before any meaning.

use std::ops::Range;

pub type Span = Range<usize>;

/// A name as written, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Number(f64),
    Str(String),
    Name(String),
    List(Vec<Expr>),
    /// `(a, b, …)` with at least two elements.
    Tuple(Vec<Expr>),
    Call {
        callee: Ident,
        args: Vec<Arg>,
    },
    Neg(Box<Expr>),
    Binary {
        op: BinOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

/// A call argument: `name = value` or a positional value.
#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    pub name: Option<Ident>,
    pub value: Expr,
}

/// `key = value`.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    pub key: Ident,
    pub value: Expr,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Let {
        name: Ident,
        value: Expr,
    },
    /// `sweep NAME = list` (`zipped == false`) or `sweep (A, B) = [(…), …]`.
    Sweep {
        names: Vec<Ident>,
        zipped: bool,
        value: Expr,
        span: Span,
    },
    Measure {
        name: Ident,
        body: Option<Vec<Setting>>,
        span: Span,
    },
    /// `kind names… { body }`.
    Block {
        kind: Ident,
        names: Vec<Ident>,
        body: Vec<Setting>,
        span: Span,
    },
    Setting(Setting),
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct File {
    pub items: Vec<Item>,
}
