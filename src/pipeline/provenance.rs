//! How a run was invoked: when it started, the command line, every `--set` override, the
//! thread count and the warnings it raised. Plain data that the command line fills in, the
//! pipeline carries in [`super::RunOutputs`] and the report prints; a library caller that
//! knows none of it passes [`Provenance::default`].

use serde::Serialize;
use std::time::SystemTime;

/// How a run was invoked.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Provenance {
    /// The command line, each argument shell-quoted where needed (None: not from a shell).
    pub command_line: Option<String>,
    /// Every `--set NAME=VALUE`, in the order given.
    pub overrides: Vec<String>,
    /// Worker threads of the run.
    pub threads: Option<usize>,
    /// When the run started (the report gives its date and the time until it was written).
    #[serde(skip)]
    pub started: Option<SystemTime>,
    /// Warnings raised while checking or running (e.g. a corrupt cache entry recomputed).
    pub warnings: Vec<String>,
}

impl Provenance {
    /// The provenance of a run started now from `args` (the process arguments, program
    /// name first), with the `--set` values `overrides` and `threads` workers.
    pub fn of_command(args: &[String], overrides: &[String], threads: usize) -> Self {
        let mut words = vec!["percolate".to_string()];
        words.extend(args.iter().skip(1).map(|a| shell_quote(a)));
        Provenance {
            command_line: Some(words.join(" ")),
            overrides: overrides.to_vec(),
            threads: Some(threads),
            started: Some(SystemTime::now()),
            warnings: Vec::new(),
        }
    }
}

/// `a b` → `'a b'`; a word of safe characters is left as it is.
pub fn shell_quote(word: &str) -> String {
    let safe = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%^".contains(c));
    if safe {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting() {
        assert_eq!(shell_quote("Bo=8"), "Bo=8");
        assert_eq!(shell_quote("law=jkr(bond = 4)"), "'law=jkr(bond = 4)'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
    }
}
