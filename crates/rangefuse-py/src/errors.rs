//! The exceptions and the warning category of rangefuse, and how each core error maps
//! onto them.
//!
//! | core error                 | Python exception        | bases                             |
//! |----------------------------|-------------------------|-----------------------------------|
//! | (base of all)              | `RangefuseError`        | `Exception`                       |
//! | `LoadError::Format`        | `FormatError`           | `RangefuseError`, `ValueError`    |
//! | `LoadError::Transform`     | `TransformError`        | `RangefuseError`, `ValueError`    |
//! | `LoadError::Empty`         | `EmptyScanError`        | `RangefuseError`, `ValueError`    |
//! | `LoadError::Unsupported`, `LoadError::NoInput` | `UnsupportedInputError` | `RangefuseError`, `ValueError` |
//! | `LoadError::MissingFile`   | `MissingScanError`      | `RangefuseError`, `FileNotFoundError` |
//! | `LoadError::Read`          | `ScanReadError`         | `RangefuseError`, `OSError`       |
//! | `LoadError::Read`, file not found | `ScanNotFoundError` | `ScanReadError`, `FileNotFoundError` |
//! | `LoadError::UnsupportedMesh` | `UnsupportedInputError` | `RangefuseError`, `ValueError` |
//! | `SimulateError::Param`, `MetricsError::Param`, `ParamError` | `ParameterError` | `RangefuseError`, `ValueError` |
//! | `SimulateError::Mesh`, `MetricsError::FaceIndex` / `NonFinite` | `FormatError` | `RangefuseError`, `ValueError` |
//! | `SimulateError::EmptyMesh`, `SimulateError::EmptyView` | `SimulationError` | `RangefuseError`, `ValueError` |
//! | `RegisterError::Param`, `RegisterError::NoSuchFixed` | `ParameterError` | `RangefuseError`, `ValueError` |
//! | `OptionError` (unknown, unparsable, an option without effect with the others) | `ParameterError` | `RangefuseError`, `ValueError` |
//! | `RegisterError::TooFewRangeMaps`, `RegisterError::NoNormals` | `UnsupportedInputError` | `RangefuseError`, `ValueError` |
//! | `WriteError::UnsupportedMesh` (an output extension rangefuse does not write) | `UnsupportedOutputError` | `RangefuseError`, `ValueError` |
//! | `WriteError::AsciiNotPly` (`ascii=True` with another format than PLY) | `ParameterError` | `RangefuseError`, `ValueError` |
//! | `WriteError::Io`, `WriteError::Invalid` | `OSError` | |
//! | `ReconstructError::Param`, `TooManyCells`, `MemoryLimit`, `NoColor` | `ParameterError` | `RangefuseError`, `ValueError` |
//! | `ReconstructError::Unsupported` (an option the tiled path does not run: the clean-up's `min_component` and `target_faces`) | `ParameterError` | `RangefuseError`, `ValueError` |
//! | `ReconstructError::NoSamples` | `RangefuseError` | `Exception` |
//! | `OutOfCoreError::Load`, `Reconstruct`, `Options`, `Write` | as the error it wraps | |
//! | `OutOfCoreError::RangeMapTooLarge`, `NoTile`, `NoRangeMap`, `MapPasses` | `ParameterError` | `RangefuseError`, `ValueError` |
//! | `OutOfCoreError::BadPlan`, `PlanOption`, `BadTile`, `BadSamples` (a work folder's file damaged, or of another version) | `FormatError` | `RangefuseError`, `ValueError` |
//! | `OutOfCoreError::TileMissing` (the merge before every tile is done) | `RangefuseError` | `Exception` |
//! | `OutOfCoreError::Io` (a work folder's file) | `OSError` | |
//!
//! The message is the core error's one-line `Display`. `ScanReadError` also carries the
//! operating system's `errno` when there is one (its `str()` stays the message).
//!
//! `pyo3::create_exception!` takes a single base class, so the classes with two bases
//! are made by calling `type(name, bases, namespace)` once per interpreter (the same
//! class statement Python would run) and cached; each says `__module__ == "rangefuse"`.

use std::ffi::CString;

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileNotFoundError, PyOSError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::type_object::PyTypeInfo;
use pyo3::types::{PyDict, PyTuple, PyType};
use rangefuse::LoadError;

create_exception!(
    rangefuse,
    RangefuseError,
    PyException,
    "Base class of every error raised by rangefuse."
);
create_exception!(
    rangefuse,
    RangefuseWarning,
    PyUserWarning,
    "A problem found while loading that did not stop it (one line, naming the file)."
);

/// An exception class with two bases, created on first use.
pub struct ExceptionClass {
    name: &'static str,
    doc: &'static str,
    bases: fn(Python<'_>) -> PyResult<[Bound<'_, PyType>; 2]>,
    class: PyOnceLock<Py<PyType>>,
}

impl ExceptionClass {
    const fn new(
        name: &'static str,
        doc: &'static str,
        bases: fn(Python<'_>) -> PyResult<[Bound<'_, PyType>; 2]>,
    ) -> Self {
        ExceptionClass {
            name,
            doc,
            bases,
            class: PyOnceLock::new(),
        }
    }

    /// The class object.
    pub fn type_object<'py>(&'static self, py: Python<'py>) -> PyResult<Bound<'py, PyType>> {
        let class = self.class.get_or_try_init(py, || -> PyResult<Py<PyType>> {
            let bases = PyTuple::new(py, (self.bases)(py)?)?;
            let namespace = PyDict::new(py);
            namespace.set_item("__module__", "rangefuse")?;
            namespace.set_item("__doc__", self.doc)?;
            let class = py
                .get_type::<PyType>()
                .call1((self.name, bases, namespace))?;
            Ok(class.cast_into::<PyType>()?.unbind())
        })?;
        Ok(class.bind(py).clone())
    }

    /// An instance carrying `message`.
    fn new_err(&'static self, py: Python<'_>, message: String) -> PyErr {
        match self.type_object(py) {
            Ok(ty) => PyErr::from_type(ty, message),
            Err(e) => e,
        }
    }
}

fn with_base<T: PyTypeInfo>(py: Python<'_>) -> PyResult<[Bound<'_, PyType>; 2]> {
    Ok([py.get_type::<RangefuseError>(), py.get_type::<T>()])
}

/// `LoadError::Format`: a file does not follow its format.
pub static FORMAT_ERROR: ExceptionClass = ExceptionClass::new(
    "FormatError",
    "A file's content does not follow its format (bad header, truncated data, unparsable \
     number, index out of range). The message names the file and the line or element.",
    with_base::<PyValueError>,
);
/// `LoadError::Transform`: a transform cannot place a range map.
pub static TRANSFORM_ERROR: ExceptionClass = ExceptionClass::new(
    "TransformError",
    "A transform cannot place a range map (singular, not affine, not finite). The message \
     names the file holding it and the line.",
    with_base::<PyValueError>,
);
/// `LoadError::Empty`: a range map without a usable sample.
pub static EMPTY_SCAN_ERROR: ExceptionClass = ExceptionClass::new(
    "EmptyScanError",
    "A range map has no usable sample (none at all, or all NaN or infinite).",
    with_base::<PyValueError>,
);
/// `LoadError::Unsupported` and `LoadError::NoInput`.
pub static UNSUPPORTED_INPUT_ERROR: ExceptionClass = ExceptionClass::new(
    "UnsupportedInputError",
    "An input's kind is known neither by its extension nor by its content (expected .ply, \
     .e57, .ptx, .las, .laz, .xyz, .pts, .conf, .aln or .mlp), or no input was given.",
    with_base::<PyValueError>,
);
/// `LoadError::MissingFile`: an alignment file names a scan that does not exist.
pub static MISSING_SCAN_ERROR: ExceptionClass = ExceptionClass::new(
    "MissingScanError",
    "An alignment file (.conf, .aln, .mlp) names a scan that does not exist. The message names \
     the alignment file, its line and the missing file.",
    with_base::<PyFileNotFoundError>,
);
/// `LoadError::Read`: a file could not be opened or read.
pub static SCAN_READ_ERROR: ExceptionClass = ExceptionClass::new(
    "ScanReadError",
    "A file could not be opened or read (permissions, a directory, an I/O error). `errno` \
     is the operating system's error number when there is one.",
    with_base::<PyOSError>,
);
/// `LoadError::Read` of a file that does not exist.
pub static SCAN_NOT_FOUND_ERROR: ExceptionClass = ExceptionClass::new(
    "ScanNotFoundError",
    "An input file given to load does not exist (a ScanReadError that is also a \
     FileNotFoundError).",
    |py| {
        Ok([
            SCAN_READ_ERROR.type_object(py)?,
            py.get_type::<PyFileNotFoundError>(),
        ])
    },
);

/// `WriteError::UnsupportedMesh`: a mesh output's extension names no format written.
pub static UNSUPPORTED_OUTPUT_ERROR: ExceptionClass = ExceptionClass::new(
    "UnsupportedOutputError",
    "A mesh output's extension names no format rangefuse writes (expected .ply, .obj, \
     .stl, .off or .glb, any case). Raised before anything is written.",
    with_base::<PyValueError>,
);

/// `params::ParamError` and other out-of-range parameters.
pub static PARAMETER_ERROR: ExceptionClass = ExceptionClass::new(
    "ParameterError",
    "A parameter is out of its range (for example a negative blend distance or k = 0), \
     has no effect with the others, or is one the chosen path does not run (the tiled \
     path's refusals). The message names the parameter, its value and what is allowed.",
    with_base::<PyValueError>,
);

/// `SimulateError::EmptyMesh` and `SimulateError::EmptyView`.
pub static SIMULATION_ERROR: ExceptionClass = ExceptionClass::new(
    "SimulationError",
    "A simulation or comparison cannot run on this input: the mesh has no triangle with \
     area, or a view sees nothing of it (move the viewpoint, widen the field of view or \
     relax max_angle).",
    with_base::<PyValueError>,
);

/// The Python exception of an out-of-range parameter.
pub fn parameter_error(py: Python<'_>, e: &rangefuse::params::ParamError) -> PyErr {
    PARAMETER_ERROR.new_err(py, e.to_string())
}

/// Python's spelling of the library's parameter names: the keywords as they are, a
/// setting as `align=True`, `misalignment=False` or `operator='rimls'`.
pub struct Keywords;

impl rangefuse::options::Spelling for Keywords {
    fn name(&self, name: &str) -> String {
        name.to_string()
    }

    fn setting(&self, name: &str, value: &str) -> String {
        match value {
            "true" => format!("{name}=True"),
            "false" => format!("{name}=False"),
            v => format!("{name}='{v}'"),
        }
    }
}

/// The Python exception of an option error: `ParameterError` naming the keyword (both
/// keywords for an option without effect with the others), or the registration's.
pub fn option_error(py: Python<'_>, e: &rangefuse::options::OptionError) -> PyErr {
    use rangefuse::options::OptionError;
    match e {
        OptionError::Param(p) => parameter_error(py, p),
        OptionError::Align(r) => register_error(py, r),
        _ => PARAMETER_ERROR.new_err(py, e.describe(&Keywords)),
    }
}

/// A `ParameterError` with a message of the binding's own.
pub fn parameter_message(py: Python<'_>, message: String) -> PyErr {
    PARAMETER_ERROR.new_err(py, message)
}

/// A `SimulationError` with a message.
pub fn simulation_message(py: Python<'_>, message: String) -> PyErr {
    SIMULATION_ERROR.new_err(py, message)
}

/// The Python exception of a simulation error.
pub fn simulate_error(py: Python<'_>, e: &rangefuse::simulate::SimulateError) -> PyErr {
    use rangefuse::simulate::SimulateError;
    match e {
        SimulateError::Param(p) => parameter_error(py, p),
        SimulateError::Mesh(m) => metrics_error(py, m, "mesh"),
        SimulateError::EmptyMesh | SimulateError::EmptyView { .. } => {
            SIMULATION_ERROR.new_err(py, e.to_string())
        }
    }
}

/// The Python exception of a metrics error about the mesh(es) named `what`.
pub fn metrics_error(py: Python<'_>, e: &rangefuse::metrics::MetricsError, what: &str) -> PyErr {
    use rangefuse::metrics::MetricsError;
    match e {
        MetricsError::Param { .. } => PARAMETER_ERROR.new_err(py, e.to_string()),
        _ => FORMAT_ERROR.new_err(py, format!("{what}: {e}")),
    }
}

/// The Python exception of a registration error: `ParameterError` for a parameter
/// or a fixed range map out of range, `UnsupportedInputError` for a set that cannot be
/// registered (fewer than two range maps, no normals).
pub fn register_error(py: Python<'_>, e: &rangefuse::register::RegisterError) -> PyErr {
    use rangefuse::register::RegisterError;
    match e {
        RegisterError::Param { .. } | RegisterError::NoSuchFixed { .. } => {
            PARAMETER_ERROR.new_err(py, e.to_string())
        }
        RegisterError::TooFewRangeMaps(_) | RegisterError::NoNormals(_) => {
            UNSUPPORTED_INPUT_ERROR.new_err(py, e.to_string())
        }
    }
}

/// The Python exception of a write error: `UnsupportedOutputError` for an unknown
/// extension, `ParameterError` for `ascii=True` with another format than PLY, `OSError`
/// when the file cannot be written.
pub fn write_error(py: Python<'_>, e: &rangefuse::WriteError) -> PyErr {
    use rangefuse::WriteError;
    match e {
        WriteError::UnsupportedMesh { .. } => UNSUPPORTED_OUTPUT_ERROR.new_err(py, e.to_string()),
        WriteError::AsciiNotPly { .. } => PARAMETER_ERROR.new_err(py, e.to_string()),
        WriteError::Io { source, .. } => {
            let err = PyOSError::new_err(e.to_string());
            if let Some(n) = source.raw_os_error() {
                let _ = err.value(py).setattr("errno", n);
            }
            err
        }
        WriteError::Invalid { .. } => PyOSError::new_err(e.to_string()),
    }
}

/// `json.loads(text)` as a dict.
pub fn json_dict<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyDict>> {
    let v = py.import("json")?.call_method1("loads", (text,))?;
    Ok(v.cast_into::<PyDict>()?)
}

/// Every class with two bases, in the order of the table above.
static CLASSES: [&ExceptionClass; 10] = [
    &SIMULATION_ERROR,
    &PARAMETER_ERROR,
    &FORMAT_ERROR,
    &TRANSFORM_ERROR,
    &EMPTY_SCAN_ERROR,
    &UNSUPPORTED_INPUT_ERROR,
    &UNSUPPORTED_OUTPUT_ERROR,
    &MISSING_SCAN_ERROR,
    &SCAN_READ_ERROR,
    &SCAN_NOT_FOUND_ERROR,
];

/// Adds the exception and warning classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RangefuseError", py.get_type::<RangefuseError>())?;
    m.add("RangefuseWarning", py.get_type::<RangefuseWarning>())?;
    for class in CLASSES {
        m.add(class.name, class.type_object(py)?)?;
    }
    Ok(())
}

/// The Python exception of a core load error.
pub fn load_error(py: Python<'_>, e: &LoadError) -> PyErr {
    let message = e.to_string();
    let class = match e {
        LoadError::Format { .. } => &FORMAT_ERROR,
        LoadError::Transform { .. } => &TRANSFORM_ERROR,
        LoadError::Empty { .. } => &EMPTY_SCAN_ERROR,
        LoadError::Unsupported { .. } | LoadError::UnsupportedMesh { .. } | LoadError::NoInput => {
            &UNSUPPORTED_INPUT_ERROR
        }
        LoadError::MissingFile { .. } => &MISSING_SCAN_ERROR,
        LoadError::Read { source, .. } => {
            let class = if source.kind() == std::io::ErrorKind::NotFound {
                &SCAN_NOT_FOUND_ERROR
            } else {
                &SCAN_READ_ERROR
            };
            return os_error(py, class, message, source.raw_os_error());
        }
    };
    class.new_err(py, message)
}

/// An `OSError` subclass instance with `errno` set. Only `errno` is set (not `strerror`
/// or `filename`), so that `str()` stays the one-line message.
fn os_error(
    py: Python<'_>,
    class: &'static ExceptionClass,
    message: String,
    errno: Option<i32>,
) -> PyErr {
    let make = || -> PyResult<PyErr> {
        let value = class.type_object(py)?.call1((message,))?;
        if let Some(n) = errno {
            value.setattr("errno", n)?;
        }
        Ok(PyErr::from_value(value))
    };
    make().unwrap_or_else(|e| e)
}

/// Emits each of `warnings` with `warnings.warn(message, RangefuseWarning)`, pointing at
/// the Python caller. Fails when the warning filter turns warnings into errors.
pub fn emit_warnings(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<RangefuseWarning>();
    for w in warnings {
        // A NUL cannot reach a C string; none is expected in a message.
        let text = CString::new(w.replace('\0', "\\0")).unwrap_or_default();
        PyErr::warn(py, category.as_any(), &text, 1)?;
    }
    Ok(())
}

/// The Python exception of a failed reconstruction (in core or tiled).
pub fn reconstruct_error(py: Python<'_>, e: &rangefuse::pipeline::ReconstructError) -> PyErr {
    use rangefuse::pipeline::ReconstructError;
    match e {
        ReconstructError::Param(p) => parameter_error(py, p),
        // The grid would not fit (a voxel too small for the data), a colour no range
        // map has, an option the tiled path does not run: parameter problems.
        ReconstructError::TooManyCells { .. }
        | ReconstructError::MemoryLimit { .. }
        | ReconstructError::NoColor(_)
        | ReconstructError::Unsupported(_) => PARAMETER_ERROR.new_err(py, e.to_string()),
        ReconstructError::NoSamples => RangefuseError::new_err(e.to_string()),
    }
}

/// The Python exception of a step of the tiled path (plan, tile, merge).
pub fn out_of_core_error(py: Python<'_>, e: &rangefuse::pipeline::OutOfCoreError) -> PyErr {
    use rangefuse::pipeline::OutOfCoreError;
    match e {
        OutOfCoreError::Load(l) => load_error(py, l),
        OutOfCoreError::Reconstruct(r) => reconstruct_error(py, r),
        OutOfCoreError::Options(o) => option_error(py, o),
        OutOfCoreError::Write(w) => write_error(py, w),
        OutOfCoreError::Register(r) => register_error(py, r),
        OutOfCoreError::Io { source, .. } => {
            let err = PyOSError::new_err(e.to_string());
            if let Some(n) = source.raw_os_error() {
                let _ = err.value(py).setattr("errno", n);
            }
            err
        }
        OutOfCoreError::BadPlan { .. }
        | OutOfCoreError::PlanOption { .. }
        | OutOfCoreError::BadTile { .. }
        | OutOfCoreError::BadSamples { .. } => FORMAT_ERROR.new_err(py, e.to_string()),
        OutOfCoreError::RangeMapTooLarge { .. }
        | OutOfCoreError::NoTile { .. }
        | OutOfCoreError::NoRangeMap { .. }
        | OutOfCoreError::MapPasses { .. } => PARAMETER_ERROR.new_err(py, e.to_string()),
        OutOfCoreError::TileMissing { .. } => RangefuseError::new_err(e.to_string()),
    }
}
