//! The CPython interpreter that hosts SUMO's `libsumo` module in-process: embedded (pyo3) in
//! the cosim binary, the host itself in the Python package's extension.
//!
//! The interpreter must not take its home from whatever `python3` is first on PATH: it is
//! pinned to the prefix of the base interpreter the project's venv was made from (recorded at
//! build time; never the venv itself, which is fatal as a home). The venv's site-packages
//! (recorded at build time, or `$VIRTUAL_ENV`'s when that is set) is then added with
//! `site.addsitedir`. Python's own signal handlers are not installed: Ctrl-C stays cosim's.

#[cfg(feature = "standalone")]
use std::ffi::{CStr, CString};
#[cfg(feature = "standalone")]
use std::mem::MaybeUninit;
use std::path::PathBuf;
use std::sync::OnceLock;

use pyo3::ffi;
use pyo3::prelude::*;

#[derive(Debug, Clone, thiserror::Error)]
pub enum PythonError {
    #[error("cannot start the embedded Python (home {home}): {message}")]
    Init { home: String, message: String },
    #[error(
        "cannot import libsumo from {site}: {message}. Run the set-up (`make setup`), or set \
         VIRTUAL_ENV to a virtual environment with libsumo==1.28.0 installed"
    )]
    Import { site: String, message: String },
    #[error("Python error: {0}")]
    Call(String),
}

/// The base interpreter's prefix, recorded at build time (a `PYTHONHOME` in the environment
/// is ignored: pyo3 linked against this interpreter's libpython).
fn python_home() -> String {
    env!("COSIM_PYTHON_HOME").to_owned()
}

/// The site-packages directory that holds libsumo.
pub fn site_packages() -> PathBuf {
    match std::env::var_os("VIRTUAL_ENV") {
        Some(venv) => {
            let version = env!("COSIM_VENV_SITE_PACKAGES")
                .split('/')
                .find(|part| part.starts_with("python3"))
                .unwrap_or("python3.11")
                .to_owned();
            PathBuf::from(venv).join("lib").join(version).join("site-packages")
        }
        None => PathBuf::from(env!("COSIM_VENV_SITE_PACKAGES")),
    }
}

static INITIALIZED: OnceLock<Result<(), PythonError>> = OnceLock::new();

/// Runs `f` with the GIL held, starting the interpreter on first use.
pub fn with_python<R>(f: impl FnOnce(Python<'_>) -> PyResult<R>) -> Result<R, PythonError> {
    INITIALIZED.get_or_init(initialize).clone()?;
    Python::attach(|py| f(py).map_err(|e| PythonError::Call(describe(py, e))))
}

/// `TypeName: message` of a Python exception.
fn describe(py: Python<'_>, e: PyErr) -> String {
    let name = e.get_type(py).name().map(|n| n.to_string()).unwrap_or_else(|_| "Exception".into());
    format!("{name}: {}", e.value(py))
}

/// Starts the embedded interpreter (the cosim binary), or uses the one that hosts this
/// process (the Python package's extension, where libsumo comes from the host's own path).
#[cfg(feature = "standalone")]
fn initialize() -> Result<(), PythonError> {
    // libsumo's import rewrites SUMO_HOME; latch the real one first.
    crate::sumo::binary::sumo_home();
    let home = python_home();
    let fail = |message: String| PythonError::Init { home: home.clone(), message };
    // SAFETY: the PyConfig calls follow CPython's documented initialisation sequence; the
    // config is cleared on every path, and the GIL is released for pyo3 afterwards.
    unsafe {
        if ffi::Py_IsInitialized() == 0 {
            let c_home = CString::new(home.clone())
                .map_err(|_| fail("the home path contains a NUL byte".into()))?;
            let mut config = MaybeUninit::<ffi::PyConfig>::uninit();
            ffi::PyConfig_InitPythonConfig(config.as_mut_ptr());
            let mut config = config.assume_init();
            config.install_signal_handlers = 0;
            let status =
                ffi::PyConfig_SetBytesString(&mut config, &mut config.home, c_home.as_ptr());
            if ffi::PyStatus_Exception(status) != 0 {
                ffi::PyConfig_Clear(&mut config);
                return Err(fail(status_message(&status)));
            }
            let status = ffi::Py_InitializeFromConfig(&config);
            ffi::PyConfig_Clear(&mut config);
            if ffi::PyStatus_Exception(status) != 0 {
                return Err(fail(status_message(&status)));
            }
            ffi::PyEval_SaveThread();
        }
    }
    let site = site_packages();
    Python::attach(|py| -> PyResult<()> {
        py.import("site")?.call_method1("addsitedir", (site.display().to_string(),))?;
        Ok(())
    })
    .map_err(|e| Python::attach(|py| fail(describe(py, e))))
}

#[cfg(not(feature = "standalone"))]
fn initialize() -> Result<(), PythonError> {
    crate::sumo::binary::sumo_home();
    // SAFETY: a plain query of the interpreter's state.
    if unsafe { ffi::Py_IsInitialized() } == 0 {
        return Err(PythonError::Init {
            home: python_home(),
            message: "this build hosts no interpreter of its own (feature standalone)".into(),
        });
    }
    Ok(())
}

#[cfg(feature = "standalone")]
fn status_message(status: &ffi::PyStatus) -> String {
    if status.err_msg.is_null() {
        "unknown error".to_owned()
    } else {
        // SAFETY: CPython sets err_msg to a static NUL-terminated string.
        unsafe { CStr::from_ptr(status.err_msg) }.to_string_lossy().into_owned()
    }
}

/// What `cosim check` reports of the embedded Python and libsumo.
#[derive(Debug, Clone)]
pub struct LibsumoInfo {
    pub libsumo_version: String,
    pub python_version: String,
    pub module_path: String,
}

/// Imports libsumo in the embedded interpreter and reports its version.
pub fn probe_libsumo() -> Result<LibsumoInfo, PythonError> {
    let site = site_packages().display().to_string();
    with_python(|py| {
        let python_version =
            Python::version_str().split_whitespace().next().unwrap_or_default().to_owned();
        let libsumo = py.import("libsumo")?;
        Ok(LibsumoInfo {
            libsumo_version: libsumo.getattr("__version__")?.extract()?,
            module_path: libsumo.getattr("__file__")?.extract()?,
            python_version,
        })
    })
    .map_err(|e| match e {
        PythonError::Call(message) => PythonError::Import { site, message },
        other => other,
    })
}
