//! Makes `target/*/cosim` run without LD_LIBRARY_PATH: rpaths to libtorch (from torch-sys's
//! build output) and to the libpython that pyo3 links, and the paths the embedded interpreter
//! needs at start-up baked in as compile-time environment variables.

use std::env;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
    println!("cargo:rerun-if-env-changed=SUMO_HOME");

    if let Ok(dir) = env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        // The torch wheel's version.py sits beside lib/: `__version__ = '2.15.0+cu132'`.
        let version_py = std::path::Path::new(&dir).join("../version.py");
        let version = std::fs::read_to_string(version_py).ok().and_then(|text| {
            text.lines()
                .find_map(|l| l.strip_prefix("__version__ = "))
                .map(|v| v.trim_matches(|c| c == '\'' || c == '"').to_owned())
        });
        println!(
            "cargo:rustc-env=COSIM_LIBTORCH_VERSION={}",
            version.as_deref().unwrap_or("unknown")
        );
    }

    // Keep the symbols of static archives out of the binary's dynamic symbol table. torch-sys's
    // C++ shim is built at opt-level 0 (see Cargo.toml) and carries weak copies of libstdc++'s
    // inline functions (std::string's among them); exported, they interpose libstdc++'s own for
    // every shared library loaded, so libsumo and libtorch would run unoptimised string code.
    println!("cargo:rustc-link-arg=-Wl,--exclude-libs,ALL");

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
    println!("cargo:rustc-link-arg=-Wl,-rpath,{libdir}");
    println!("cargo:rustc-env=COSIM_PYTHON_HOME={home}");
    println!("cargo:rustc-env=COSIM_VENV_SITE_PACKAGES={site}");
    if let Ok(sumo_home) = env::var("SUMO_HOME") {
        println!("cargo:rustc-env=COSIM_SUMO_HOME={sumo_home}");
    }
}
