//! A measurement built from its registry row alone (every parameter at its default) for an
//! already resolved scene: the measurements `trapping_probability` needs when the file does
//! not declare them. The defaults are the registry's, evaluated with the scene's scales, so
//! they exist once.

use super::eval::Evaluator;
use super::program::Program;
use super::reader::Reader;
use super::registry;
use crate::diag::Diagnostics;
use crate::scene::{Measure, Scales};
use std::path::PathBuf;

/// The measurement `keyword` with every parameter at its registry default.
///
/// Panics if `keyword` is not registered or has a required parameter or a default that
/// does not evaluate: both are registry bugs, caught by the registry tests.
pub fn measure(keyword: &str, scales: &Scales) -> Measure {
    let spec = registry::measure(keyword)
        .unwrap_or_else(|| panic!("registry bug: no measurement `{keyword}`"));
    let prog = Program {
        files: vec![PathBuf::from("<registry default>")],
        ..Program::default()
    };
    let mut d = Diagnostics::new();
    let args = {
        let mut ev = Evaluator::new(&prog, &[], &mut d).with_scales(scales);
        let r = Reader {
            keys: spec.params,
            settings: &[],
            head: 0..0,
        };
        r.args(&mut ev, None)
    };
    match args {
        Some(args) => Measure::new(spec.name, args.into_values()),
        None => panic!(
            "registry bug: the defaults of measurement `{keyword}` do not build: {:?}",
            d.items.iter().map(|i| i.one_line()).collect::<Vec<_>>()
        ),
    }
}
