//! Makes `target/*/cosim` run without LD_LIBRARY_PATH: rpaths to libtorch (from torch-sys's
//! build output) and to the libpython that pyo3 links (from cosim-core's build script).

use std::env;

fn main() {
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
    println!("cargo:rerun-if-env-changed=DEP_COSIM_CORE_PYTHON_LIBDIR");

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
    if let Ok(dir) = env::var("DEP_COSIM_CORE_PYTHON_LIBDIR") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }

    // Keep the symbols of static archives out of the binary's dynamic symbol table. torch-sys's
    // C++ shim is built at opt-level 0 (see Cargo.toml) and carries weak copies of libstdc++'s
    // inline functions (std::string's among them); exported, they interpose libstdc++'s own for
    // every shared library loaded, so libsumo and libtorch would run unoptimised string code.
    println!("cargo:rustc-link-arg=-Wl,--exclude-libs,ALL");
}
