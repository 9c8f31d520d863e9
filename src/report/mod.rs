//! The report: Markdown rendered by MiniJinja from template files in the repository, and SVG
//! figures drawn with plotters ([`plot`]).
//!
//! Templates live in `src/report/templates/` and are embedded with `include_str!`, so the
//! binary needs no files at run time. [`render`] builds one MiniJinja environment per call
//! (no global state) with strict undefined behaviour — a context that lacks a field the
//! template reads is an error, not an empty string — and a `fmt` filter for numbers.
//!
//! Every `{{ value }}` is escaped as Markdown text ([`crate::tables::markdown::text`]): a
//! scenario name, path, `--set` value or label renders as its characters, never as markup.
//! Fields that are Markdown already (built by the report modules, which escape the user
//! strings inside them with the same functions) are marked `| safe` in the templates;
//! `| code` makes an inline code span and `| fenced("scn")` a code block of any text.
//!
//! Templates (the context shape of each is documented at its top):
//! - `base.md.j2` — the common layout: title, what was run, parameters, results, figures,
//!   free sections, the solver's cost against its error, provenance. Experiments extend it.
//! - `collision.md.j2` — the normal-collision experiment.
//! - `pair.md.j2` — one fine dropped onto one fixed sphere: the four outcomes, two geometries.
//! - `percolation.md.j2` — the bed and the trapping statistics of the percolation runs.
//! - `macros.md.j2` — shared pieces (figure list, stage table).

pub mod plot;

use std::path::{Path, PathBuf};

use crate::pipeline::{StageOutput, StageRecord};
use crate::scene::Scenario;

use minijinja::value::{Value, ValueKind};
use minijinja::{Environment, ErrorKind, UndefinedBehavior};

pub use crate::tables::write_atomic;
pub use plot::{ErrorBars, Figure, MapCurve, Marker, MarkerAxis, Series, Style};

/// What can go wrong when rendering a report or a figure.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// No template of that name is embedded.
    #[error("unknown template `{0}` (known: {1})")]
    UnknownTemplate(String, String),
    /// MiniJinja failed: a syntax error, or a field missing from the context.
    #[error("template {template}: {message}")]
    Template { template: String, message: String },
    /// The data handed to a figure are inconsistent (e.g. lengths differ).
    #[error("figure `{title}`: {message}")]
    InvalidData { title: String, message: String },
    /// plotters failed while drawing.
    #[error("figure `{title}`: drawing failed: {message}")]
    Plot { title: String, message: String },
}

/// Every template file, by name. Adding a template is one row here and one file.
const TEMPLATES: &[(&str, &str)] = &[
    ("base.md.j2", include_str!("templates/base.md.j2")),
    ("macros.md.j2", include_str!("templates/macros.md.j2")),
    ("collision.md.j2", include_str!("templates/collision.md.j2")),
    ("pair.md.j2", include_str!("templates/pair.md.j2")),
    (
        "percolation.md.j2",
        include_str!("templates/percolation.md.j2"),
    ),
    ("bench.md.j2", include_str!("templates/bench.md.j2")),
];

/// The names of the embedded templates.
pub fn template_names() -> Vec<&'static str> {
    TEMPLATES.iter().map(|(name, _)| *name).collect()
}

/// Renders the template `template` (a file name under `src/report/templates/`) with
/// `context`. A field the template reads but the context lacks is an error.
pub fn render(template: &str, context: serde_json::Value) -> Result<String, ReportError> {
    if !TEMPLATES.iter().any(|(name, _)| *name == template) {
        return Err(ReportError::UnknownTemplate(
            template.to_string(),
            template_names().join(", "),
        ));
    }
    let err = |e: minijinja::Error| ReportError::Template {
        template: template.to_string(),
        message: describe(&e),
    };
    let env = environment().map_err(err)?;
    env.get_template(template)
        .and_then(|t| t.render(minijinja::value::Serde(&context)))
        .map_err(err)
}

/// The MiniJinja error with its location and its chain of causes (an error inside an
/// included or parent template names that file).
fn describe(e: &minijinja::Error) -> String {
    let mut message = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(cause) = source {
        message.push_str(&format!("; caused by: {cause}"));
        source = cause.source();
    }
    message
}

fn environment() -> Result<Environment<'static>, minijinja::Error> {
    let mut env = Environment::new();
    env.set_undefined_behavior(UndefinedBehavior::Strict);
    // One escaping boundary for every template: values print as Markdown text unless the
    // template marks them safe (Markdown built by the report code).
    env.set_auto_escape_callback(|_| minijinja::AutoEscape::Custom("markdown".into()));
    env.set_formatter(markdown_formatter);
    // Whitespace rules that keep `{% for %}` lines out of tables.
    env.set_syntax(
        minijinja::syntax::SyntaxConfig::builder()
            .trim_blocks(true)
            .lstrip_blocks(true)
            .keep_trailing_newline(true)
            .build()?,
    );
    env.add_filter("fmt", fmt_filter);
    // A missing field stays the strict-undefined error that names it, not a type error.
    env.add_filter("code", |raw: Value| {
        defined(&raw)?;
        Ok::<_, minijinja::Error>(Value::from_safe_string(crate::tables::markdown::code(
            &raw.to_string(),
        )))
    });
    env.add_filter("fenced", |raw: Value, info: &str| {
        defined(&raw)?;
        Ok::<_, minijinja::Error>(Value::from_safe_string(crate::tables::markdown::fenced(
            &raw.to_string(),
            info,
        )))
    });
    for (name, source) in TEMPLATES {
        env.add_template(name, source)?;
    }
    Ok(env)
}

/// The strict-undefined error for a filter's missing input.
fn defined(value: &Value) -> Result<(), minijinja::Error> {
    if value.is_undefined() {
        Err(minijinja::Error::from(minijinja::ErrorKind::UndefinedError))
    } else {
        Ok(())
    }
}

/// How `{{ value }}` prints: a safe string as it is, any other value's text escaped as
/// Markdown text (numbers and `none` have nothing to escape).
fn markdown_formatter(
    out: &mut minijinja::Output,
    _state: &mut minijinja::State,
    value: &Value,
) -> Result<(), minijinja::Error> {
    let written = if value.is_safe() {
        write!(out, "{value}")
    } else if let Some(text) = value.as_str() {
        out.write_str(&crate::tables::markdown::text(text))
    } else {
        out.write_str(&crate::tables::markdown::text(&value.to_string()))
    };
    written.map_err(minijinja::Error::from)
}

/// `{{ x | fmt }}`, `{{ x | fmt(4) }}`: a number to `digits` significant digits (default 4)
/// by [`crate::tables::format_significant`]; integers print exactly; `none` (what a NaN
/// becomes in JSON) prints as `—`; a string passes unchanged (already formatted).
fn fmt_filter(value: Value, digits: Option<usize>) -> Result<String, minijinja::Error> {
    let digits = digits.unwrap_or(4);
    match value.kind() {
        ValueKind::None => Ok("—".to_string()),
        ValueKind::String => Ok(value.as_str().unwrap_or_default().to_string()),
        ValueKind::Number => {
            if value.is_integer() {
                // Exact: an integer that came in as an integer (seed, count) is not rounded.
                return Ok(value.to_string());
            }
            let x = f64::try_from(value)?;
            Ok(crate::tables::format_significant(x, digits))
        }
        kind => Err(minijinja::Error::new(
            ErrorKind::InvalidOperation,
            format!("fmt expects a number, got {kind}"),
        )),
    }
}

/// Renders a figure and writes it atomically to `path`.
pub fn write_figure(figure: &Figure, path: &Path) -> Result<(), ReportError> {
    let svg = plot::render_svg(figure)?;
    write_atomic(path, svg.as_bytes()).map_err(|e| ReportError::Plot {
        title: figure.title.clone(),
        message: format!("{}: {e}", path.display()),
    })
}

/// Assemble a run's tables and publish them with `run.json` and the report into `out_dir`
/// ([`crate::pipeline::publish_run`] with [`write_report`]), for a run whose provenance is
/// unknown (a library call).
pub fn write_outputs(
    scenario: &Scenario,
    stages: &[StageOutput],
    records: &[StageRecord],
    out_dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    write_outputs_with(scenario, stages, records, &Provenance::default(), out_dir)
}

/// [`write_outputs`] with the run's `provenance` (command line, `--set`, threads, warnings),
/// which the report states.
pub fn write_outputs_with(
    scenario: &Scenario,
    stages: &[StageOutput],
    records: &[StageRecord],
    provenance: &Provenance,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    crate::pipeline::publish_run(
        scenario,
        stages,
        records,
        provenance,
        out_dir,
        &write_report,
    )
}

pub mod collision;
pub mod context;
pub mod pair;
pub mod percolation;
pub mod provenance;
pub mod write;
pub use provenance::Provenance;
pub use write::write_report;
