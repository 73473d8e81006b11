//! The paths the embedded interpreter needs at start-up, baked in as compile-time environment
//! variables (and the folder of the libpython that pyo3 links, handed to the cosim binary's
//! build script for its rpath); and the native backend's C shim, built against the C++
//! library of SUMO's wheel.

use std::env;
use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
    println!("cargo:rerun-if-env-changed=SUMO_HOME");

    let python = env::var("PYO3_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    // The base interpreter's prefix (PYTHONHOME must never be the venv), its LIBDIR (where
    // libpython lives) and the venv's site-packages (added with site.addsitedir at start-up).
    let script = "import sys, sysconfig; \
                  print(sys.base_prefix); \
                  print(sysconfig.get_config_var('LIBDIR')); \
                  print(sysconfig.get_paths()['purelib'])";
    let output = Command::new(&python).args(["-c", script]).output().unwrap_or_else(|e| {
        panic!("cannot run {python} (PYO3_PYTHON): {e}; run scripts/setup.sh first")
    });
    assert!(
        output.status.success(),
        "{python} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8(output.stdout).expect("python printed UTF-8");
    let mut lines = text.lines();
    let (home, libdir, site) = (lines.next(), lines.next(), lines.next());
    let (Some(home), Some(libdir), Some(site)) = (home, libdir, site) else {
        panic!("{python} did not print its prefix, LIBDIR and site-packages: {text}");
    };
    println!("cargo:metadata=PYTHON_LIBDIR={libdir}");
    println!("cargo:rustc-env=COSIM_PYTHON_HOME={home}");
    println!("cargo:rustc-env=COSIM_VENV_SITE_PACKAGES={site}");
    // The set-up's SUMO, for a cosim binary run without SUMO_HOME (feature `standalone`); the
    // Python package finds the eclipse-sumo wheel's at run time instead.
    if env::var_os("CARGO_FEATURE_STANDALONE").is_some()
        && let Ok(sumo_home) = env::var("SUMO_HOME")
    {
        println!("cargo:rustc-env=COSIM_SUMO_HOME={sumo_home}");
    }
    build_native_shim();
}

/// The native backend's C shim (src/backend/native.cc), built as a shared library against the
/// C++ library and headers of SUMO's wheel; where they are missing, the backend says why.
fn build_native_shim() {
    println!("cargo:rerun-if-changed=src/backend/native.cc");
    match native_shim() {
        Ok((path, home)) => {
            println!("cargo:rustc-env=COSIM_NATIVE_SHIM={}", path.display());
            println!("cargo:rustc-env=COSIM_NATIVE_SUMO_HOME={}", home.display());
        }
        Err(reason) => {
            println!("cargo:warning=the native backend is not built: {reason}");
            println!("cargo:rustc-env=COSIM_NATIVE_UNAVAILABLE={reason}");
        }
    }
}

fn native_shim() -> Result<(PathBuf, PathBuf), String> {
    let home = PathBuf::from(env::var("SUMO_HOME").map_err(|_| "SUMO_HOME is not set")?);
    let (include, lib) = (home.join("include"), home.join("lib64"));
    if !include.join("libsumo/libsumo.h").is_file() || !lib.join("libsumocpp.so").is_file() {
        return Err(format!("{} has no include/libsumo or lib64/libsumocpp.so", home.display()));
    }
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let shim = out.join("libcosim_native.so");
    let compiler = env::var("CXX").unwrap_or_else(|_| "c++".to_owned());
    let output = Command::new(&compiler)
        .args(["-O2", "-std=c++17", "-shared", "-fPIC", "-o"])
        .arg(&shim)
        .arg("src/backend/native.cc")
        .arg(format!("-I{}", include.display()))
        .arg(format!("-L{}", lib.display()))
        .arg("-lsumocpp")
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .output()
        .map_err(|e| format!("cannot run the C++ compiler {compiler}: {e}"))?;
    if !output.status.success() {
        return Err(format!(
            "{compiler} failed on src/backend/native.cc: {}",
            String::from_utf8_lossy(&output.stderr).lines().next().unwrap_or("")
        ));
    }
    Ok((shim, home))
}
