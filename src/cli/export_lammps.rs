//! `percolate export lammps FILE [--out DIR]`: a stock-LAMMPS input deck per sweep point
//! (docs/lammps.md), published as one folder (`pipeline::publish`: the folder is the previous
//! export or the new one, never a mix).

use std::path::{Path, PathBuf};

use super::{Common, load};
use crate::export::lammps;
use crate::pipeline::publish;

/// Export `file`'s decks into `out` (default `lammps/<name>/`); returns the exit code.
pub fn run(file: &Path, common: &Common, out: Option<&Path>) -> i32 {
    let scenario = match load(Some(file), common) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let decks = match lammps::decks(&scenario) {
        Ok(d) => d,
        Err(diagnostics) => {
            eprint!("{}", diagnostics.render());
            return 2;
        }
    };
    for w in &decks.warnings {
        say!("{w}");
    }
    let out = out.map_or_else(
        || Path::new("lammps").join(&scenario.name),
        Path::to_path_buf,
    );
    let written = publish::publish(&out, |dir| {
        let mut written: Vec<PathBuf> = Vec::new();
        for deck in &decks.decks {
            for (name, text) in &deck.files {
                let path = dir.join(name);
                publish::write_staged(&path, text.as_bytes())?;
                written.push(path);
            }
        }
        Ok(written)
    });
    match written {
        Ok(paths) => {
            if !common.quiet {
                say!(
                    "{} LAMMPS deck(s) in {} (run one with: cd {} && lmp -in p0.lammps)",
                    decks.decks.len(),
                    out.display(),
                    out.display()
                );
                for p in paths
                    .iter()
                    .filter(|p| p.extension().is_some_and(|e| e == "lammps"))
                {
                    say!("  {}", p.display());
                }
            }
            0
        }
        Err(e) => {
            say!("error: {e}");
            1
        }
    }
}
