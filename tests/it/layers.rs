//! The crates' layers: each crate's `lib.rs` (the cosim package's `src/`, cosim-core's
//! `crates/core/src/`) lists its modules from the top layer down, and a module uses only the
//! modules listed after it (no cycle, no upward import). cosim-core cannot use cosim's modules
//! (cargo holds that), and the Python package's extension uses cosim-core alone.

use std::collections::BTreeMap;
use std::path::Path;

/// The modules in the order `src/lib.rs`'s Layout lists them (`//! - [`name`]: ...`).
fn layers(lib: &str) -> Vec<String> {
    lib.lines()
        .filter_map(|l| l.strip_prefix("//! - [`"))
        .filter_map(|l| l.split_once("`]").map(|(name, _)| name.to_owned()))
        .collect()
}

/// Every `crate::name` a source text refers to, leaving out its unit tests.
fn uses(text: &str) -> Vec<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or_default();
    code.match_indices("crate::")
        .map(|(i, _)| {
            code[i + 7..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect()
        })
        .collect()
}

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The imports in the crate at `dir` (its `src/`) that go against its lib.rs's Layout.
fn upward_imports(dir: &Path) -> Vec<String> {
    let src = dir.join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let order = layers(&lib);
    let rank: BTreeMap<&str, usize> =
        order.iter().enumerate().map(|(i, m)| (m.as_str(), i)).collect();
    let declared: Vec<String> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod ").map(|m| m.trim_end_matches(';').to_owned()))
        .collect();
    for module in &declared {
        assert!(
            rank.contains_key(module.as_str()),
            "{}/lib.rs declares {module} but its Layout does not list it",
            src.display()
        );
    }
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut upward = Vec::new();
    for file in files {
        let relative = file.strip_prefix(&src).unwrap();
        let top =
            relative.iter().next().unwrap().to_string_lossy().trim_end_matches(".rs").to_owned();
        let Some(&here) = rank.get(top.as_str()) else { continue };
        for used in uses(&std::fs::read_to_string(&file).unwrap()) {
            if let Some(&there) = rank.get(used.as_str())
                && used != top
                && there <= here
            {
                upward.push(format!("{}: {top} uses {used}", file.display()));
            }
        }
    }
    upward.sort();
    upward.dedup();
    upward
}

#[test]
fn every_module_uses_only_the_layers_below_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in [root.to_path_buf(), root.join("crates/core")] {
        let upward = upward_imports(&dir);
        assert!(
            upward.is_empty(),
            "imports against the layers of {}/src/lib.rs:\n{}",
            dir.display(),
            upward.join("\n")
        );
    }
}

#[test]
fn anyhow_is_used_at_the_command_line_edge_only_and_the_library_layers_have_typed_errors() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "crates/core/src", "python/src"] {
        sources(&root.join(dir), &mut files);
    }
    let edge = |path: &Path| {
        let path = path.strip_prefix(root).unwrap();
        path.starts_with("src/cli")
            || path.starts_with("src/bench")
            || path == Path::new("src/main.rs")
    };
    let outside: Vec<String> = files
        .iter()
        .filter(|path| !edge(path))
        .filter(|path| std::fs::read_to_string(path).unwrap().contains("anyhow"))
        .map(|path| path.display().to_string())
        .collect();
    assert!(outside.is_empty(), "anyhow outside src/cli, src/bench and main.rs: {outside:?}");
    assert!(files.iter().any(|path| edge(path)), "the edge's files are among those searched");
}

/// The dependencies a crate's manifest names.
fn dependencies(manifest: &str) -> toml::Table {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(manifest);
    let manifest: toml::Table = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    manifest["dependencies"].as_table().unwrap().clone()
}

#[test]
fn the_python_extension_builds_on_cosim_core_alone_and_neither_links_libtorch() {
    let python = dependencies("python/Cargo.toml");
    assert!(python.contains_key("cosim-core"), "python/Cargo.toml depends on cosim-core");
    let core = dependencies("crates/core/Cargo.toml");
    for (manifest, deps) in [("python/Cargo.toml", &python), ("crates/core/Cargo.toml", &core)] {
        for libtorch in ["cosim", "tch", "torch-sys", "tract-onnx"] {
            assert!(!deps.contains_key(libtorch), "{manifest} must not depend on {libtorch}");
        }
    }
}
