//! Numpy arrays the Rust side writes into in place: checked once (dtype, C order, length, writable)
//! through `__array_interface__`, and kept alive by holding a reference to them.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A writable, C-contiguous numpy array of `len` elements of `T`.
pub struct Buffer<T> {
    ptr: *mut T,
    len: usize,
    _owner: Py<PyAny>,
}

// SAFETY: the array's memory lives as long as `_owner`; it is only written while the caller holds
// `&mut` to the object that owns this buffer (one step at a time).
unsafe impl<T> Send for Buffer<T> {}
unsafe impl<T> Sync for Buffer<T> {}

impl<T> Buffer<T> {
    /// `obj` as an array of `len` elements of numpy type `typestr` (`<f8`, `|b1`); `what` names it
    /// in errors.
    pub fn new(obj: &Bound<'_, PyAny>, typestr: &str, len: usize, what: &str) -> PyResult<Self> {
        let bad = |problem: String| PyValueError::new_err(format!("{what}: {problem}"));
        let iface = obj.getattr("__array_interface__").map_err(|_| bad("expected a numpy array".into()))?;
        let iface = iface.cast::<PyDict>().map_err(|_| bad("no array interface".into()))?;
        let get =
            |k: &str| iface.get_item(k).ok().flatten().ok_or_else(|| bad(format!("no `{k}` in its array interface")));
        let found: String = get("typestr")?.extract()?;
        if found != typestr {
            return Err(bad(format!("expected dtype {typestr}, found {found}")));
        }
        if !get("strides").is_ok_and(|s| s.is_none()) {
            return Err(bad("expected a C-contiguous array".into()));
        }
        let shape: Vec<usize> = get("shape")?.extract()?;
        if shape.iter().product::<usize>() != len {
            return Err(bad(format!("expected {len} elements, found shape {shape:?}")));
        }
        let (addr, readonly): (usize, bool) = get("data")?.extract()?;
        if readonly {
            return Err(bad("expected a writable array".into()));
        }
        Ok(Buffer { ptr: addr as *mut T, len, _owner: obj.clone().unbind() })
    }

    /// The array's elements.
    pub fn slice(&mut self) -> &mut [T] {
        if self.len == 0 {
            return &mut [];
        }
        // SAFETY: checked in `new` (type, length, contiguity, writable); the array outlives `self`.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.len) }
    }
}
