//! Result tables: a small column store that becomes standard Parquet.
//!
//! Every stage that produces rows (one per sweep point, per fine, per sample…) builds a
//! [`Table`] — a named, ordered set of equally long columns — and hands it to
//! [`write_parquet`]. The files are plain Arrow-schema Parquet (Float64, Int64, UInt64,
//! Boolean, Utf8; zstd), which pandas, polars, DuckDB and pyarrow read as is. The same table
//! always gives the same bytes, so the cache and the determinism tests can compare files by
//! hash. [`markdown`] prints a table for the report.
//!
//! Column names are the callers' (`v_cr_ms`, `z_dl`…); every SI float is a Float64.

mod atomic;
pub mod markdown;
mod parquet;
pub mod particles;
pub mod schema;

pub use atomic::write_atomic;
pub use markdown::{format_significant, markdown};
pub use parquet::{
    parquet_bytes, parquet_bytes_of_labelled_parts, parquet_bytes_of_parts, read_parquet,
    table_from_parquet_bytes, write_parquet,
};

use std::sync::Arc;

use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int64Array, LargeStringArray, RecordBatch,
    RecordBatchOptions, StringArray, StringViewArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};

/// What can go wrong when building, combining, reading or writing a table.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// A column's length differs from the table's row count.
    #[error("column `{name}` has {got} rows, the table has {expected}")]
    Length {
        name: String,
        expected: usize,
        got: usize,
    },
    /// Two columns with the same name.
    #[error("duplicate column `{0}`")]
    DuplicateColumn(String),
    /// Tables given to [`Table::concat`] do not share names and types in the same order.
    #[error("cannot concatenate tables: {0}")]
    SchemaMismatch(String),
    /// A Parquet/Arrow column whose type this store does not hold.
    #[error("column `{name}` has unsupported type {data_type}")]
    UnsupportedType { name: String, data_type: String },
    /// Arrow rejected a batch.
    #[error("arrow: {0}")]
    Arrow(#[from] arrow_schema::ArrowError),
    /// The Parquet encoder or decoder failed.
    #[error("parquet: {0}")]
    Parquet(#[from] ::parquet::errors::ParquetError),
    /// Reading or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}

/// The values of one column. `OptF64` is the only nullable kind: a missing float result
/// (e.g. a rest angle of a fine that rebounded) is a null, not a NaN, so that data-frame
/// tools treat it as missing.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// Float64, not null.
    F64(Vec<f64>),
    /// Float64 with nulls.
    OptF64(Vec<Option<f64>>),
    /// Int64, not null.
    I64(Vec<i64>),
    /// UInt64, not null (indices and counts).
    U64(Vec<u64>),
    /// UInt64 with nulls (an index that a row may lack, e.g. the bed of a point without
    /// results).
    OptU64(Vec<Option<u64>>),
    /// Boolean, not null.
    Bool(Vec<bool>),
    /// Utf8, not null (model values as canonical text, outcomes, states).
    Str(Vec<String>),
}

impl ColumnData {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            ColumnData::F64(v) => v.len(),
            ColumnData::OptF64(v) => v.len(),
            ColumnData::I64(v) => v.len(),
            ColumnData::U64(v) => v.len(),
            ColumnData::OptU64(v) => v.len(),
            ColumnData::Bool(v) => v.len(),
            ColumnData::Str(v) => v.len(),
        }
    }

    /// True when the column has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The Arrow type the column is written as.
    pub fn data_type(&self) -> DataType {
        match self {
            ColumnData::F64(_) | ColumnData::OptF64(_) => DataType::Float64,
            ColumnData::I64(_) => DataType::Int64,
            ColumnData::U64(_) | ColumnData::OptU64(_) => DataType::UInt64,
            ColumnData::Bool(_) => DataType::Boolean,
            ColumnData::Str(_) => DataType::Utf8,
        }
    }

    /// Whether the Arrow field is nullable (`OptF64`, `OptU64`).
    pub fn nullable(&self) -> bool {
        matches!(self, ColumnData::OptF64(_) | ColumnData::OptU64(_))
    }

    fn same_kind(&self, other: &ColumnData) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
    }

    fn empty_like(&self) -> ColumnData {
        match self {
            ColumnData::F64(_) => ColumnData::F64(Vec::new()),
            ColumnData::OptF64(_) => ColumnData::OptF64(Vec::new()),
            ColumnData::I64(_) => ColumnData::I64(Vec::new()),
            ColumnData::U64(_) => ColumnData::U64(Vec::new()),
            ColumnData::OptU64(_) => ColumnData::OptU64(Vec::new()),
            ColumnData::Bool(_) => ColumnData::Bool(Vec::new()),
            ColumnData::Str(_) => ColumnData::Str(Vec::new()),
        }
    }

    fn extend_from(&mut self, other: &ColumnData) {
        match (self, other) {
            (ColumnData::F64(a), ColumnData::F64(b)) => a.extend_from_slice(b),
            (ColumnData::OptF64(a), ColumnData::OptF64(b)) => a.extend_from_slice(b),
            (ColumnData::I64(a), ColumnData::I64(b)) => a.extend_from_slice(b),
            (ColumnData::U64(a), ColumnData::U64(b)) => a.extend_from_slice(b),
            (ColumnData::OptU64(a), ColumnData::OptU64(b)) => a.extend_from_slice(b),
            (ColumnData::Bool(a), ColumnData::Bool(b)) => a.extend_from_slice(b),
            (ColumnData::Str(a), ColumnData::Str(b)) => a.extend_from_slice(b),
            _ => unreachable!("kinds are checked by the caller"),
        }
    }

    fn to_array(&self) -> ArrayRef {
        match self {
            ColumnData::F64(v) => Arc::new(Float64Array::from(v.clone())),
            ColumnData::OptF64(v) => Arc::new(Float64Array::from(v.clone())),
            ColumnData::I64(v) => Arc::new(Int64Array::from(v.clone())),
            ColumnData::U64(v) => Arc::new(UInt64Array::from(v.clone())),
            ColumnData::OptU64(v) => Arc::new(UInt64Array::from(v.clone())),
            ColumnData::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
            ColumnData::Str(v) => Arc::new(StringArray::from_iter_values(v)),
        }
    }
}

/// One named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The name written to the file (chosen by the caller, e.g. `v_cr_ms`).
    pub name: String,
    /// The values.
    pub data: ColumnData,
}

/// A named, ordered set of equally long columns.
///
/// Built in builder style, `Table::new().u64("point", p).f64("v_cr_ms", v)`; the builder
/// methods panic on a length mismatch or a duplicate name because both are programming
/// errors of the caller; [`Table::push_column`] is the fallible form.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    columns: Vec<Column>,
}

macro_rules! builder {
    ($(#[$doc:meta])* $builder:ident, $push:ident, $get:ident, $ty:ty, $variant:ident) => {
        $(#[$doc])*
        ///
        /// # Panics
        /// If the length differs from the table's or the name is taken.
        pub fn $builder(mut self, name: &str, values: Vec<$ty>) -> Self {
            if let Err(e) = self.$push(name, values) {
                panic!("{e}");
            }
            self
        }

        /// Fallible, in-place form of the builder method of the same kind.
        pub fn $push(&mut self, name: &str, values: Vec<$ty>) -> Result<(), TableError> {
            self.push_column(name, ColumnData::$variant(values))
        }

        /// The values of column `name` if it exists and has this kind.
        pub fn $get(&self, name: &str) -> Option<&[$ty]> {
            match self.column(name).map(|c| &c.data) {
                Some(ColumnData::$variant(v)) => Some(v),
                _ => None,
            }
        }
    };
}

impl Table {
    /// An empty table (no columns, no rows).
    pub fn new() -> Self {
        Self::default()
    }

    builder!(
        /// Adds a Float64 column (SI values).
        f64, push_f64, column_f64, f64, F64
    );
    builder!(
        /// Adds a nullable Float64 column (`None` is written as null).
        opt_f64, push_opt_f64, column_opt_f64, Option<f64>, OptF64
    );
    builder!(
        /// Adds an Int64 column.
        i64, push_i64, column_i64, i64, I64
    );
    builder!(
        /// Adds a UInt64 column (indices such as `point`, `fine`; counts).
        u64, push_u64, column_u64, u64, U64
    );
    builder!(
        /// Adds a nullable UInt64 column (`None` is written as null).
        opt_u64, push_opt_u64, column_opt_u64, Option<u64>, OptU64
    );
    builder!(
        /// Adds a Boolean column.
        bool, push_bool, column_bool, bool, Bool
    );
    builder!(
        /// Adds a Utf8 column.
        string, push_string, column_string, String, Str
    );

    /// Column `name` as floats whether it was written nullable or not (nulls become NaN):
    /// for reading files made by other tools, which mark every column nullable.
    pub fn floats(&self, name: &str) -> Option<Vec<f64>> {
        match &self.column(name)?.data {
            ColumnData::F64(v) => Some(v.clone()),
            ColumnData::OptF64(v) => Some(v.iter().map(|x| x.unwrap_or(f64::NAN)).collect()),
            _ => None,
        }
    }

    /// Adds a column at the end; its length must equal the row count of the columns already
    /// present, and its name must be new.
    pub fn push_column(&mut self, name: &str, data: ColumnData) -> Result<(), TableError> {
        if self.column(name).is_some() {
            return Err(TableError::DuplicateColumn(name.to_string()));
        }
        if let Some(first) = self.columns.first()
            && first.data.len() != data.len()
        {
            return Err(TableError::Length {
                name: name.to_string(),
                expected: first.data.len(),
                got: data.len(),
            });
        }
        self.columns.push(Column {
            name: name.to_string(),
            data,
        });
        Ok(())
    }

    /// Number of rows (0 for a table without columns).
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.data.len())
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The columns in order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The column names in order.
    pub fn column_names(&self) -> Vec<&str> {
        self.columns.iter().map(|c| c.name.as_str()).collect()
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// The Arrow schema of [`Table::to_record_batch`].
    pub fn schema(&self) -> Schema {
        Schema::new(
            self.columns
                .iter()
                .map(|c| Field::new(&c.name, c.data.data_type(), c.data.nullable()))
                .collect::<Vec<_>>(),
        )
    }

    /// The table as one Arrow batch.
    pub fn to_record_batch(&self) -> RecordBatch {
        let schema = Arc::new(self.schema());
        let arrays: Vec<ArrayRef> = self.columns.iter().map(|c| c.data.to_array()).collect();
        let options = RecordBatchOptions::new().with_row_count(Some(self.len()));
        RecordBatch::try_new_with_options(schema, arrays, &options)
            .expect("columns are equally long and match the schema by construction")
    }

    /// The table as one Arrow batch with a first UInt64 column `label` holding `value` in
    /// every row (the sweep point a cached stage's rows belong to, attached on assembly).
    pub fn to_record_batch_labelled(&self, label: &str, value: u64) -> RecordBatch {
        let mut fields = vec![Field::new(label, DataType::UInt64, false)];
        fields.extend(self.schema().fields().iter().map(|f| f.as_ref().clone()));
        let mut arrays: Vec<ArrayRef> = vec![Arc::new(UInt64Array::from(vec![value; self.len()]))];
        arrays.extend(self.columns.iter().map(|c| c.data.to_array()));
        let options = RecordBatchOptions::new().with_row_count(Some(self.len()));
        RecordBatch::try_new_with_options(Arc::new(Schema::new(fields)), arrays, &options)
            .expect("columns are equally long and match the schema by construction")
    }

    /// Stacks labelled parts row-wise: a first UInt64 column `label` (each part's value in
    /// its rows), then the parts' columns (which must agree as for [`Table::concat`]).
    pub fn concat_labelled(label: &str, parts: &[(u64, &Table)]) -> Result<Table, TableError> {
        let tables: Vec<&Table> = parts.iter().map(|(_, t)| *t).collect();
        let body = Table::concat_refs(&tables)?;
        let labels = parts
            .iter()
            .flat_map(|(v, t)| std::iter::repeat_n(*v, t.len()))
            .collect();
        let mut out = Table::new();
        out.push_u64(label, labels)?;
        for column in body.columns {
            out.push_column(&column.name, column.data)?;
        }
        Ok(out)
    }

    /// Reads an Arrow batch back. Float64 fields that are nullable become `OptF64`; other
    /// supported types must be free of nulls.
    pub fn from_record_batch(batch: &RecordBatch) -> Result<Table, TableError> {
        let mut table = Table::new();
        for (field, array) in batch.schema().fields().iter().zip(batch.columns()) {
            let name = field.name();
            let unsupported = || TableError::UnsupportedType {
                name: name.clone(),
                data_type: if array.null_count() > 0 {
                    format!("{} with nulls", field.data_type())
                } else {
                    field.data_type().to_string()
                },
            };
            let any = array.as_any();
            let data = match field.data_type() {
                DataType::Float64 => {
                    let a = any.downcast_ref::<Float64Array>().ok_or_else(unsupported)?;
                    if field.is_nullable() {
                        ColumnData::OptF64(a.iter().collect())
                    } else {
                        ColumnData::F64(a.values().to_vec())
                    }
                }
                DataType::UInt64 if field.is_nullable() => ColumnData::OptU64(
                    any.downcast_ref::<UInt64Array>()
                        .ok_or_else(unsupported)?
                        .iter()
                        .collect(),
                ),
                _ if array.null_count() > 0 => return Err(unsupported()),
                DataType::Int64 => ColumnData::I64(
                    any.downcast_ref::<Int64Array>()
                        .ok_or_else(unsupported)?
                        .values()
                        .to_vec(),
                ),
                DataType::UInt64 => ColumnData::U64(
                    any.downcast_ref::<UInt64Array>()
                        .ok_or_else(unsupported)?
                        .values()
                        .to_vec(),
                ),
                DataType::Boolean => ColumnData::Bool(
                    any.downcast_ref::<BooleanArray>()
                        .ok_or_else(unsupported)?
                        .values()
                        .iter()
                        .collect(),
                ),
                DataType::Utf8 => ColumnData::Str(
                    any.downcast_ref::<StringArray>()
                        .ok_or_else(unsupported)?
                        .iter()
                        .map(|s| s.unwrap_or_default().to_string())
                        .collect(),
                ),
                // Other writers (polars, pyarrow) may choose the large or view string types.
                DataType::LargeUtf8 => ColumnData::Str(
                    any.downcast_ref::<LargeStringArray>()
                        .ok_or_else(unsupported)?
                        .iter()
                        .map(|s| s.unwrap_or_default().to_string())
                        .collect(),
                ),
                DataType::Utf8View => ColumnData::Str(
                    any.downcast_ref::<StringViewArray>()
                        .ok_or_else(unsupported)?
                        .iter()
                        .map(|s| s.unwrap_or_default().to_string())
                        .collect(),
                ),
                _ => return Err(unsupported()),
            };
            table.push_column(name, data)?;
        }
        Ok(table)
    }

    /// The rows where `keep` is true (`keep` has one entry per row).
    pub fn filter(&self, keep: &[bool]) -> Table {
        fn pick<T: Clone>(values: &[T], keep: &[bool]) -> Vec<T> {
            values
                .iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| v.clone())
                .collect()
        }
        let mut out = Table::new();
        for column in &self.columns {
            let data = match &column.data {
                ColumnData::F64(v) => ColumnData::F64(pick(v, keep)),
                ColumnData::OptF64(v) => ColumnData::OptF64(pick(v, keep)),
                ColumnData::I64(v) => ColumnData::I64(pick(v, keep)),
                ColumnData::U64(v) => ColumnData::U64(pick(v, keep)),
                ColumnData::OptU64(v) => ColumnData::OptU64(pick(v, keep)),
                ColumnData::Bool(v) => ColumnData::Bool(pick(v, keep)),
                ColumnData::Str(v) => ColumnData::Str(pick(v, keep)),
            };
            out.push_column(&column.name, data)
                .expect("same names, equal lengths");
        }
        out
    }

    /// Stacks tables row-wise (one table per sweep point → one file). All must have the same
    /// column names and kinds in the same order; an empty slice gives an empty table.
    pub fn concat(tables: &[Table]) -> Result<Table, TableError> {
        Table::concat_refs(&tables.iter().collect::<Vec<_>>())
    }

    /// [`Table::concat`] of borrowed tables (no copy of the parts).
    pub fn concat_refs(tables: &[&Table]) -> Result<Table, TableError> {
        let Some(first) = tables.first().copied() else {
            return Ok(Table::new());
        };
        let mut columns: Vec<Column> = first
            .columns
            .iter()
            .map(|c| Column {
                name: c.name.clone(),
                data: c.data.empty_like(),
            })
            .collect();
        for (i, t) in tables.iter().enumerate() {
            let names = |t: &Table| t.column_names().join(", ");
            if t.columns.len() != columns.len()
                || t.columns
                    .iter()
                    .zip(&columns)
                    .any(|(a, b)| a.name != b.name)
            {
                return Err(TableError::SchemaMismatch(format!(
                    "table {i} has columns [{}], table 0 has [{}]",
                    names(t),
                    names(first)
                )));
            }
            for (dst, src) in columns.iter_mut().zip(&t.columns) {
                if !dst.data.same_kind(&src.data) {
                    return Err(TableError::SchemaMismatch(format!(
                        "column `{}` of table {i} is {:?}{}, table 0 has {:?}{}",
                        src.name,
                        src.data.data_type(),
                        if src.data.nullable() {
                            " (nullable)"
                        } else {
                            ""
                        },
                        dst.data.data_type(),
                        if dst.data.nullable() {
                            " (nullable)"
                        } else {
                            ""
                        },
                    )));
                }
                dst.data.extend_from(&src.data);
            }
        }
        Ok(Table { columns })
    }
}
