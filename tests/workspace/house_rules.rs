//! DESIGN.md §2, "the one rule of the house": a plugin crate depends on
//! `rpar-sdk` (a mode also on the mode toolkit) and on no other plugin
//! crate; hosts get every provider from a registry, and only the one list
//! of built-ins (`rpar-builtins`) links the plugin crates.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn metadata() -> Value {
    metadata_of(&Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
}

fn metadata_of(root: &Path) -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(root)
        .output()
        .expect("run cargo metadata");
    assert!(out.status.success(), "cargo metadata failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("cargo metadata JSON")
}

/// The normal and build dependencies of every workspace package (names).
fn dependencies(meta: &Value) -> BTreeMap<String, Vec<String>> {
    meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| {
            let deps = p["dependencies"].as_array().expect("dependencies").iter();
            // `kind` is null for normal dependencies, "build" for build
            // dependencies; dev-dependencies ("dev") may use anything.
            let names = deps.filter(|d| d["kind"].as_str() != Some("dev")).filter_map(|d| d["name"].as_str()).map(str::to_owned).collect();
            (p["name"].as_str().expect("name").to_owned(), names)
        })
        .collect()
}

/// Workspace packages: name → (manifest path, normal and build dependencies
/// on other workspace packages).
fn workspace_graph() -> BTreeMap<String, (String, Vec<String>)> {
    let meta = metadata();
    let deps = dependencies(&meta);
    let packages = meta["packages"].as_array().expect("packages");
    let names: Vec<&str> = packages.iter().filter_map(|p| p["name"].as_str()).collect();
    packages
        .iter()
        .map(|p| {
            let name = p["name"].as_str().expect("name");
            let internal = deps[name].iter().filter(|d| names.contains(&d.as_str())).cloned().collect();
            (name.to_owned(), (p["manifest_path"].as_str().expect("manifest").to_owned(), internal))
        })
        .collect()
}

fn is_plugin(manifest: &str) -> bool {
    let p = Path::new(manifest);
    p.parent().and_then(Path::parent).and_then(Path::file_name).is_some_and(|d| d == "plugins")
}

#[test]
fn no_plugin_depends_on_another_plugin_and_only_the_builtins_list_links_plugins() {
    let graph = workspace_graph();
    let plugins: Vec<&String> = graph.iter().filter(|(_, (m, _))| is_plugin(m)).map(|(n, _)| n).collect();
    assert!(plugins.len() >= 7, "expected the shipped plugin crates under plugins/, found {plugins:?}");
    let mut broken = Vec::new();
    for (name, (manifest, deps)) in &graph {
        for dep in deps {
            let dep_is_plugin = plugins.contains(&dep);
            if is_plugin(manifest) {
                let allowed = dep == "rpar-sdk" || dep == "rpar-mode-kit";
                if !allowed {
                    broken.push(format!("plugin {name} depends on {dep} (a plugin may depend on rpar-sdk and, for a mode, rpar-mode-kit only)"));
                }
            } else if dep_is_plugin && name != "rpar-builtins" {
                broken.push(format!("host {name} depends on plugin {dep} (hosts get providers from a Registry; only rpar-builtins lists plugin crates)"));
            }
        }
    }
    assert!(broken.is_empty(), "dependency edges against DESIGN.md §2:\n{}", broken.join("\n"));
}

#[test]
fn the_mode_toolkit_depends_on_the_sdk_and_parry_only() {
    let deps = dependencies(&metadata());
    let kit = deps.get("rpar-mode-kit").expect("the mode toolkit is a workspace crate");
    // Besides the SDK and parry: the math and error crates the SDK itself uses.
    let allowed = ["rpar-sdk", "parry3d-f64", "nalgebra", "serde", "thiserror"];
    let other: Vec<&String> = kit.iter().filter(|d| !allowed.contains(&d.as_str())).collect();
    assert!(other.is_empty(), "rpar-mode-kit depends on {other:?}");
    for mode in ["rpar-mode-pick-place", "rpar-mode-path-follow"] {
        assert!(deps[mode].iter().any(|d| d == "rpar-mode-kit"), "{mode} uses the toolkit");
    }
}

/// The third-party samples and templates (a workspace of their own) are
/// written as a third party would: against the SDK and no other rpar crate.
#[test]
fn third_party_samples_depend_on_the_sdk_alone() {
    let meta = metadata_of(&Path::new(env!("CARGO_MANIFEST_DIR")).join("third-party"));
    let deps = dependencies(&meta);
    assert!(deps.len() >= 6, "the sample workspace lists its crates: {:?}", deps.keys());
    for (crate_name, names) in deps {
        let rpar: Vec<_> = names.iter().filter(|d| d.starts_with("rpar-")).collect();
        assert_eq!(rpar, ["rpar-sdk"], "{crate_name} depends on {rpar:?}");
    }
}
