//! A polars `DataFrame` handed to Python through the Arrow PyCapsule stream interface
//! (`__arrow_c_stream__`): the consumer (pyarrow, polars, pandas) imports the same buffers, nothing
//! is copied.

use polars::prelude::{CompatLevel, DataFrame};
use polars_arrow::array::{Array, StructArray};
use polars_arrow::datatypes::{ArrowDataType, Field};
use polars_arrow::ffi::{export_iterator, ArrowArrayStream};
use pyo3::prelude::*;
use pyo3::types::PyCapsule;

/// A result table; read it with `pyarrow.table(t)`, `polars.DataFrame(t)` or
/// `pandas.DataFrame.from_arrow(t)` (no copy).
#[pyclass(frozen, module = "dpbench._native")]
pub struct Table {
    df: DataFrame,
}

/// The stream moves to its consumer, which takes its `release` (the capsule then drops an empty one).
#[repr(transparent)]
struct SendStream(ArrowArrayStream);
// SAFETY: the stream owns its batches (reference-counted Arrow buffers) and is used by one consumer.
unsafe impl Send for SendStream {}

impl Table {
    pub fn new(mut df: DataFrame) -> Self {
        // one batch per chunk needs equal chunks in every column
        df.align_chunks();
        Table { df }
    }

    fn stream(&self) -> ArrowArrayStream {
        let level = CompatLevel::newest();
        let fields: Vec<Field> = self.df.columns().iter().map(|c| c.field().to_arrow(level)).collect();
        let dtype = ArrowDataType::Struct(fields);
        let batches: Vec<_> = self.df.iter_chunks(level, false).collect();
        let dt = dtype.clone();
        let iter = batches.into_iter().map(move |b| {
            let len = b.height();
            Ok(Box::new(StructArray::new(dt.clone(), len, b.into_arrays(), None)) as Box<dyn Array>)
        });
        export_iterator(Box::new(iter), Field::new("".into(), dtype, false))
    }
}

#[pymethods]
impl Table {
    /// The Arrow C stream of the table's record batches, in a capsule named `arrow_array_stream`.
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        // a requested schema is a hint the producer may ignore (the interface's rule)
        let _ = requested_schema;
        PyCapsule::new_with_value(py, SendStream(self.stream()), c"arrow_array_stream")
    }

    #[getter]
    fn num_rows(&self) -> usize {
        self.df.height()
    }

    #[getter]
    fn column_names(&self) -> Vec<String> {
        self.df.get_column_names().iter().map(|s| s.to_string()).collect()
    }

    pub fn __len__(&self) -> usize {
        self.df.height()
    }

    fn __repr__(&self) -> String {
        format!("<dpbench Table: {} rows × {} columns>", self.df.height(), self.df.width())
    }
}
