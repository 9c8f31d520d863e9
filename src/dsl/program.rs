//! The checked program the evaluator reads: `let`s, sweeps, blocks and the files they come
//! from (the scenario and each `--set`).

use super::syntax::*;
use std::path::PathBuf;

/// A source an expression comes from: index into [`Program::files`].
pub type FileId = usize;

/// A `let` definition (possibly replaced by a `--set`).
#[derive(Clone, Debug)]
pub struct LetDef {
    pub name: Ident,
    pub value: Expr,
    pub file: FileId,
}

/// A `sweep` line.
#[derive(Clone, Debug)]
pub struct SweepDef {
    pub names: Vec<Ident>,
    pub zipped: bool,
    pub value: Expr,
    pub span: Span,
}

/// A block's settings by key (first definition of each key).
#[derive(Clone, Debug, Default)]
pub struct BlockDef {
    pub names: Vec<Ident>,
    pub span: Span,
    pub settings: Vec<Setting>,
}

impl BlockDef {
    pub fn get(&self, key: &str) -> Option<&Setting> {
        self.settings.iter().find(|s| s.key.name == key)
    }
}

/// The checked structure of a file that evaluation reads.
#[derive(Clone, Debug, Default)]
pub struct Program {
    pub files: Vec<PathBuf>,
    pub lets: Vec<LetDef>,
    pub sweeps: Vec<SweepDef>,
    pub gravity: Option<Expr>,
    pub materials: Vec<(String, BlockDef)>,
    pub particles: Vec<(String, BlockDef)>,
    /// Names of the large and the fine particle, once known.
    pub large: Option<String>,
    pub fine: Option<String>,
}

impl Program {
    pub fn material(&self, name: &str) -> Option<&BlockDef> {
        self.materials
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| b)
    }
    pub fn particle(&self, name: &str) -> Option<&BlockDef> {
        self.particles
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| b)
    }
    pub fn let_index(&self, name: &str) -> Option<usize> {
        self.lets.iter().position(|l| l.name.name == name)
    }
}
