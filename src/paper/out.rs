//! The folder report's writer: figures (SVG files linked into the Markdown), headings and
//! text, shared by the study's figures ([`super::figures`]) and the supplementary ones
//! ([`super::supplementary`]).

use std::fmt::Write as _;
use std::path::Path;

use crate::report::plot::Figure;

pub(super) struct Out<'a> {
    pub(super) root: &'a Path,
    pub(super) md: &'a mut String,
    pub(super) files: Vec<String>,
}

impl Out<'_> {
    pub(super) fn figure(&mut self, file: &str, fig: &Figure) -> Result<(), String> {
        crate::report::write_figure(fig, &self.root.join(file)).map_err(|e| e.to_string())?;
        self.files.push(file.to_string());
        let _ = writeln!(self.md, "![{}]({file})\n", fig.title);
        Ok(())
    }

    pub(super) fn svg(&mut self, file: &str, title: &str, svg: String) -> Result<(), String> {
        crate::tables::write_atomic(&self.root.join(file), svg.as_bytes())
            .map_err(|e| e.to_string())?;
        self.files.push(file.to_string());
        let _ = writeln!(self.md, "![{title}]({file})\n");
        Ok(())
    }

    /// Figure `n`, numbered as the study numbers its figures (docs/physics.md §15).
    pub(super) fn heading(&mut self, n: u32, caption: &str) {
        let _ = writeln!(self.md, "### Figure {n}. {caption}\n");
    }

    pub(super) fn text(&mut self, s: &str) {
        let _ = writeln!(self.md, "{s}\n");
    }

    pub(super) fn missing(&mut self, n: u32) {
        let _ = writeln!(
            self.md,
            "### Figure {n}\n\nNot in this run (no `fig{n:02}-…` scenario).\n"
        );
    }
}
