//! A small Markdown printer for tables in reports (arrow-cast is not a dependency).

use super::{ColumnData, Table};

/// Formats `x` to `digits` significant digits, trailing zeros dropped: fixed notation for
/// 1e-3 ≤ |x| < 1e6 (`0.1235`, `42`, `123457`), scientific otherwise (`1.235e-5`).
/// NaN → `NaN`, ±∞ → `inf`/`-inf`. Shared with the report's `fmt` filter.
pub fn format_significant(x: f64, digits: usize) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = digits.max(1);
    // The exponent after rounding to `digits` (9.9996 → 1.000e1 at 4 digits).
    let sci = format!("{:.*e}", digits - 1, x);
    let (mantissa, exp) = sci.split_once('e').expect("`{:e}` always has an exponent");
    let exp: i32 = exp.parse().expect("`{:e}` exponent is an integer");
    if (-3..6).contains(&exp) {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        let fixed = trim_zeros(format!("{x:.decimals$}"));
        if fixed == "-0" { "0".into() } else { fixed }
    } else {
        format!("{}e{exp}", trim_zeros(mantissa.to_string()))
    }
}

fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn escape(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// The table as GitHub Markdown: numbers right-aligned to `digits` significant digits,
/// nulls as `—`. At most `max_rows` rows are printed; a note below says how many were left
/// out.
pub fn markdown(table: &Table, max_rows: usize, digits: usize) -> String {
    let columns = table.columns();
    if columns.is_empty() {
        return "*(empty table)*\n".into();
    }
    let mut out = String::new();
    out.push('|');
    for c in columns {
        out.push_str(&format!(" {} |", escape(&c.name)));
    }
    out.push_str("\n|");
    for c in columns {
        let numeric = !matches!(c.data, ColumnData::Str(_) | ColumnData::Bool(_));
        out.push_str(if numeric { " ---: |" } else { " :--- |" });
    }
    out.push('\n');
    let shown = table.len().min(max_rows);
    for row in 0..shown {
        out.push('|');
        for c in columns {
            let cell = match &c.data {
                ColumnData::F64(v) => format_significant(v[row], digits),
                ColumnData::OptF64(v) => {
                    v[row].map_or("—".to_string(), |x| format_significant(x, digits))
                }
                ColumnData::I64(v) => v[row].to_string(),
                ColumnData::U64(v) => v[row].to_string(),
                ColumnData::OptU64(v) => v[row].map_or("—".to_string(), |x| x.to_string()),
                ColumnData::Bool(v) => v[row].to_string(),
                ColumnData::Str(v) => escape(&v[row]),
            };
            out.push_str(&format!(" {cell} |"));
        }
        out.push('\n');
    }
    if shown < table.len() {
        out.push_str(&format!("\n*({} of {} rows shown)*\n", shown, table.len()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(format_significant(0.123456, 4), "0.1235");
        assert_eq!(format_significant(9.99996, 4), "10");
        assert_eq!(format_significant(8.0, 4), "8");
        assert_eq!(format_significant(-2.5e-5, 3), "-2.5e-5");
        assert_eq!(format_significant(1.23456e7, 3), "1.23e7");
        assert_eq!(format_significant(123456.7, 4), "123457");
        assert_eq!(format_significant(0.001234, 2), "0.0012");
        assert_eq!(format_significant(-0.00001, 1), "-1e-5");
        assert_eq!(format_significant(0.0, 4), "0");
        assert_eq!(format_significant(f64::NAN, 4), "NaN");
        assert_eq!(format_significant(f64::NEG_INFINITY, 4), "-inf");
    }
}
