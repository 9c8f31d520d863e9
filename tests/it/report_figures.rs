//! Every reference scenario (`scenarios/*.scn`) run for real through the pipeline and the
//! report: every figure the scenario's declarations promise is drawn (a non-empty SVG with
//! its data series in a series colour), every figure the report links exists, every table
//! the report names is in the output folder, and every figure rendered to PNG (resvg) has
//! coloured ink inside its plot area. A figure that the report drops (a renamed column, a
//! missing table) fails here, on real tables, not on synthetic ones.
//!
//! `PERCOLATE_PNG_DIR=/work/png cargo test --release report_figures` also writes the PNGs to
//! `$PERCOLATE_PNG_DIR/<scenario>/<figure>.png`, to be looked at by eye.
//!
//! The paper-size scenarios (10 000 fines in a 16 × 16 × 32 d_l bed, up to 63 points) run in
//! a reduced copy made by text substitution of the reference file: 300 fines, a 6 × 6 × 12
//! d_l bed and two or three values per sweep (see [`reduced`]). The physics, the measurements
//! and the sweep structure (which variables, crossed or zipped, which laws) are unchanged,
//! so the report promises the same kinds of figures.

use std::path::{Path, PathBuf};

use percolate::pipeline::{self, Progress, Store};
use percolate::report::plot::series_colour;
use percolate::scene::{NormalSpec, Scenario};
use percolate::tables::{Table, read_parquet};

use resvg::{tiny_skia, usvg};

/// The reference file's text with the substitutions `(from, to)` applied; each `from` must
/// occur, so that an edit of the reference set cannot silently turn a reduction off.
fn substituted(name: &str, edits: &[(&str, &str)]) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.scn"));
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{name}.scn no longer has `{from}`");
        text = text.replace(from, to);
    }
    text
}

/// The size edits shared by the paper-size percolation scenarios.
const SMALL_BED: [(&str, &str); 2] = [
    ("count   = 10000", "count   = 300"),
    (
        "box            = [16, 16, 32] * d_l",
        "box            = [6, 6, 12] * d_l",
    ),
];

/// The scenario run by the test: the reference file, reduced where it is paper size.
fn reduced(name: &str) -> String {
    let with_bed = |sweeps: &[(&str, &str)]| {
        let edits: Vec<(&str, &str)> = SMALL_BED.iter().chain(sweeps).copied().collect();
        substituted(name, &edits)
    };
    match name {
        "bond-friction" => with_bed(&[
            (
                "sweep Bo = [0, 2, 4, 6, 8, 12, 16, 20, 24]",
                "sweep Bo = [0, 8, 16]",
            ),
            (
                "sweep mu = [0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5]",
                "sweep mu = [0.02, 0.2]",
            ),
        ]),
        "collision-model" => with_bed(&[
            ("sweep e_n = [0.4, 0.6, 0.8]", "sweep e_n = [0.4, 0.8]"),
            ("sweep Bo  = [0, 2, 4, 8, 12, 16, 24]", "sweep Bo  = [0, 8]"),
        ]),
        "dmt-vs-jkr" => with_bed(&[("sweep Bo  = [2, 4, 8, 12, 16, 24]", "sweep Bo  = [4, 16]")]),
        "stiffness" => with_bed(&[
            (
                "sweep E  = [1, 3, 10, 30, 100] * 1 MPa",
                "sweep E  = [1, 100] * 1 MPa",
            ),
            ("sweep Bo = [0, 4, 8, 12, 16]", "sweep Bo = [0, 8]"),
        ]),
        "vibrated-bed" => substituted(
            name,
            &[
                ("count   = 300", "count   = 150"),
                ("until   = 200 t_g", "until   = 40 t_g"),
                (
                    "box            = [8, 8, 16] * d_l",
                    "box            = [5, 5, 8] * d_l",
                ),
                ("sweep Bo    = [0, 8, 24]\n", ""),
                ("sweep Gamma = [0, 1, 2, 4, 8]", "sweep Gamma = [0, 4]"),
            ],
        ),
        _ => substituted(name, &[]),
    }
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("report_figures")
        .join(tag);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs scenario `name` (reduced) into a fresh cache and output folder; returns the
/// scenario and the output folder.
fn run(name: &str) -> (Scenario, PathBuf) {
    let dir = temp_dir(name);
    let source = reduced(name);
    let path = dir.join(format!("{name}.scn"));
    let scenario = percolate::dsl::load_source(&path, &source, &[])
        .unwrap_or_else(|d| panic!("{name}: {d:?}"));
    let store = Store::new(dir.join("cache"));
    let stages = pipeline::run_stages(&scenario, &store, &Progress::silent())
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let out = dir.join("out");
    percolate::report::write_outputs(&scenario, &stages.outputs, &stages.records, &out)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    (scenario, out)
}

/// The figure stems that the scenario's experiment, sweep and declared measurements
/// promise: the report's contract, written down independently of the code that draws them.
/// A stem is met by `stem.svg` or by per-point or per-panel files `stem_….svg`.
fn promised(scenario: &Scenario) -> Vec<String> {
    let scene = &scenario.points[0];
    let sweep = scenario.points.len() > 1;
    let swept = |n: &str| scenario.swept.iter().any(|s| s == n);
    let mut stems: Vec<&str> = Vec::new();
    match scene.experiment.keyword() {
        "percolation" => stems.extend(["bed_side", "bed_top", "bed_rdf", "bed_phi"]),
        "pair" => {}
        _ => {}
    }
    let percolation = scene.experiment.keyword() == "percolation";
    if percolation {
        stems.push("trapped_positions");
    }
    for m in &scene.measures {
        match m.keyword() {
            "trap_depth" => {
                stems.push("trap_depth");
                if sweep {
                    stems.push("inv_lambda_x");
                }
                if swept("Bo") && swept("mu") {
                    stems.extend(["inv_lambda_map", "inv_lambda_mu_tilde"]);
                }
                let jkr = scenario
                    .points
                    .iter()
                    .any(|s| matches!(s.contact.normal, NormalSpec::Jkr { .. }));
                if sweep && jkr {
                    stems.push("inv_lambda_pull_off");
                }
            }
            "collisions" => {
                stems.push("impact_speed");
                if sweep {
                    stems.push("k_dl");
                }
            }
            "contact_fraction" if sweep => {
                stems.push(if swept("Bo") && swept("mu") {
                    "single_contact_map"
                } else {
                    "single_contact"
                });
            }
            "horizontal_velocity" => stems.push("v_hor"),
            "trapping_probability" if sweep => {
                stems.extend(["p_t", "collision_prediction"]);
            }
            "positions" => stems.push("snapshot"),
            "restitution" => stems.push("restitution"),
            "critical_velocity" if sweep => stems.push("critical_velocity"),
            "force_curve" => stems.extend(["force_curve", "force_curve_contact"]),
            "trajectory" => stems.extend(["pair_scenario", "pair_paper"]),
            "transport" => {
                stems.push("transport_msd");
                if sweep {
                    stems.extend([
                        "transport_velocity",
                        "transport_release_rate",
                        "transport_trapped_fraction",
                        "transport_d_z",
                    ]);
                }
            }
            _ => {}
        }
    }
    stems.into_iter().map(String::from).collect()
}

/// The figure files `![title](file.svg)` that `report.md` links, in order.
fn linked_figures(md: &str) -> Vec<String> {
    md.split("](")
        .skip(1)
        .filter_map(|rest| rest.split_once(')'))
        .map(|(file, _)| file.to_string())
        .filter(|file| file.ends_with(".svg"))
        .collect()
}

/// Every `name.parquet` the report's text names.
fn named_tables(md: &str) -> Vec<String> {
    let mut names: Vec<String> = md
        .split(".parquet")
        .collect::<Vec<_>>()
        .split_last()
        .map(|(_, before)| before)
        .unwrap_or_default()
        .iter()
        .map(|chunk| {
            let stem: String = chunk
                .chars()
                .rev()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '-')
                .collect();
            stem.chars().rev().collect::<String>()
        })
        .filter(|stem| !stem.is_empty())
        .collect();
    names.sort();
    names.dedup();
    names
}

/// Whether the SVG draws something in a series colour (a line, a marker or a filled
/// shape): a chart with only its axes and legend frame would not.
fn has_data_series(svg: &str) -> bool {
    let drawn = |c: plotters::style::RGBColor| {
        let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        [format!("stroke=\"{hex}\""), format!("fill=\"{hex}\"")]
            .iter()
            .any(|attr| svg.contains(attr.as_str()))
    };
    // A map is a grid of filled cells in the colour scale.
    let cells = svg.matches("<rect").count();
    drawn(series_colour(0)) || cells >= 4
}

/// Fonts for the PNGs: the system's, with DejaVu Sans standing in for `sans-serif` (usvg's
/// default is Arial, which the machine lacks; without it every label would vanish).
fn svg_options() -> usvg::Options<'static> {
    let mut options = usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_system_fonts();
    fonts.set_sans_serif_family("DejaVu Sans");
    options
}

/// The figure as a PNG on white, and the number of coloured pixels (saturation above that
/// of grey text, axes and grid lines) inside its plot area: the frame between the y axis and
/// the right end of the x axis, above the x axis (found as the longest straight runs of dark
/// pixels), so that legend swatches and the colour bar do not count as data.
fn render_png(svg: &str, options: &usvg::Options) -> (Vec<u8>, usize) {
    let tree = usvg::Tree::from_str(svg, options).expect("the SVG parses");
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).expect("a size");
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    let (w, h) = (pixmap.width() as usize, pixmap.height() as usize);
    let data = pixmap.data();
    let rgb = |x: usize, y: usize| {
        let i = 4 * (y * w + x);
        (data[i], data[i + 1], data[i + 2])
    };
    let dark = |x: usize, y: usize| {
        let (r, g, b) = rgb(x, y);
        r.max(g).max(b) < 140 && r.max(g).max(b) - r.min(g).min(b) < 20
    };
    // Longest run of dark pixels along a line: (length, start, end).
    let longest = |n: usize, at: &dyn Fn(usize) -> bool| {
        let (mut best, mut start) = ((0, 0, 0), 0);
        for k in 0..=n {
            if k < n && at(k) {
                continue;
            }
            if k - start > best.0 {
                best = (k - start, start, k);
            }
            start = k + 1;
        }
        best
    };
    // The x axis: the longest horizontal dark run; the y axis starts at its left end.
    let (x_axis_row, x_run) = (0..h)
        .map(|y| (y, longest(w, &|x| dark(x, y))))
        .max_by_key(|(_, run)| run.0)
        .unwrap();
    let y_axis_col = x_run.1;
    let y_run = longest(h, &|y| {
        dark(y_axis_col, y) || (y_axis_col + 1 < w && dark(y_axis_col + 1, y))
    });
    let (mut x0, mut x1, mut y0, mut y1) = (y_axis_col + 2, x_run.2, y_run.1, x_axis_row);
    if x1.saturating_sub(x0) * y1.saturating_sub(y0) < w * h / 10 {
        // No frame found (a map whose cells cover its axes): all but the title band and
        // the right fifth, where a legend or colour bar would be.
        (x0, x1, y0, y1) = (0, w * 4 / 5, 40.min(h), h);
    }
    let mut coloured = 0usize;
    for y in y0..y1.saturating_sub(1) {
        for x in x0..x1 {
            let (r, g, b) = rgb(x, y);
            coloured += usize::from(r.max(g).max(b) - r.min(g).min(b) > 40);
        }
    }
    (pixmap.encode_png().expect("PNG encoding"), coloured)
}

/// Runs `name` and checks its report's figures and tables; writes the PNGs when
/// `PERCOLATE_PNG_DIR` is set. Returns the output folder.
fn check_scenario(name: &str) -> PathBuf {
    let (scenario, out) = run(name);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let linked = linked_figures(&md);
    assert!(!linked.is_empty(), "{name}: the report links no figure");
    for stem in promised(&scenario) {
        let found = linked
            .iter()
            .any(|f| *f == format!("{stem}.svg") || f.starts_with(&format!("{stem}_")));
        assert!(
            found,
            "{name}: promised figure `{stem}` missing; linked: {linked:?}"
        );
    }
    for table in named_tables(&md) {
        assert!(
            out.join(format!("{table}.parquet")).is_file(),
            "{name}: the report names `{table}.parquet`, which is not in {}",
            out.display()
        );
    }
    let options = svg_options();
    let png_dir = std::env::var_os("PERCOLATE_PNG_DIR").map(|d| PathBuf::from(d).join(name));
    if let Some(dir) = &png_dir {
        let _ = std::fs::remove_dir_all(dir);
        std::fs::create_dir_all(dir).unwrap();
    }
    for file in &linked {
        let svg = std::fs::read_to_string(out.join(file))
            .unwrap_or_else(|e| panic!("{name}: linked figure {file}: {e}"));
        assert!(svg.len() > 500, "{name}: {file} is nearly empty");
        assert!(has_data_series(&svg), "{name}: {file} draws no data series");
        let (png, ink) = render_png(&svg, &options);
        if let Some(dir) = &png_dir {
            let png_path = dir.join(file.replace(".svg", ".png"));
            std::fs::write(&png_path, png).unwrap();
        }
        // One data marker (a 3 px disc) is about 30 coloured pixels; an empty frame (axes,
        // grid and labels are grey or black) has none.
        assert!(
            ink >= 20,
            "{name}: {file} has no coloured ink in its plot area ({ink} px)"
        );
    }
    out
}

fn column(table: &Table, name: &str) -> Vec<f64> {
    percolate::report::context::numbers(table, name).unwrap_or_else(|| panic!("column {name}"))
}

#[test]
fn report_figures_quickstart() {
    check_scenario("quickstart");
}

#[test]
fn report_figures_critical_velocity() {
    check_scenario("critical-velocity");
}

#[test]
fn report_figures_contact_laws() {
    check_scenario("contact-laws");
}

#[test]
fn report_figures_two_particle() {
    let out = check_scenario("two-particle");
    // The pair stage's v_cr (moved out of the report): docs/physics.md §10 quotes 0.044 m/s
    // for Bo = 8, e_n = 0.2 (point 1); the bisection is to 1e-4 of it, the paper gives two
    // digits, hence ±0.0015.
    let outcomes = read_parquet(&out.join("pair_outcomes.parquet")).unwrap();
    let points = column(&outcomes, "point");
    let v_cr = column(&outcomes, "v_cr_ms");
    let at_1: Vec<f64> = (0..points.len())
        .filter(|&i| points[i] == 1.0)
        .map(|i| v_cr[i])
        .collect();
    assert_eq!(at_1.len(), 2, "both geometries of point 1");
    assert!(at_1.iter().all(|v| (v - 0.044).abs() < 0.0015), "{at_1:?}");
}

#[test]
fn report_figures_bond_friction() {
    check_scenario("bond-friction");
}

#[test]
fn report_figures_collision_model() {
    check_scenario("collision-model");
}

#[test]
fn report_figures_dmt_vs_jkr() {
    check_scenario("dmt-vs-jkr");
}

#[test]
fn report_figures_stiffness() {
    check_scenario("stiffness");
}

#[test]
fn report_figures_vibrated_bed() {
    let out = check_scenario("vibrated-bed");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    // The transport section names each point's regime and says what the points say.
    assert!(
        md.contains("Measurement `transport`"),
        "no transport section"
    );
    assert!(md.contains("What the points say"), "no findings");
}

/// Every reference scenario has a test above (a new one must be added here).
#[test]
fn report_figures_cover_every_reference_scenario() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let path = e.ok()?.path();
            (path.extension()? == "scn")
                .then(|| path.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "bond-friction",
            "collision-model",
            "contact-laws",
            "critical-velocity",
            "dmt-vs-jkr",
            "quickstart",
            "stiffness",
            "two-particle",
            "vibrated-bed",
        ]
    );
}
