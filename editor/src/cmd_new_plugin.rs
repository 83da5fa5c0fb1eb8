//! `rpar new-plugin KIND NAME DIR`: a plugin crate that builds as it is.
//!
//! The templates are the crates under `tests/third-party/templates/`, which
//! CI builds with the sample plugins, so what this command writes compiles.

use std::path::{Path, PathBuf};

use clap::Args;
use rpar_sdk::ProviderId;

/// Options of `rpar new-plugin`.
#[derive(Args, Debug)]
pub struct NewPluginArgs {
    /// The kind: robot, optimizer, interp, mode or tracker.
    pub kind: String,
    /// The crate and provider name (lower-case letters, digits, `-`), e.g. `my-topp`.
    pub name: String,
    /// The folder to create (must not exist or be empty).
    pub dir: PathBuf,
    /// The `rpar-sdk` source folder the crate depends on (default: the one
    /// this `rpar` was built from).
    #[arg(long, value_name = "DIR")]
    pub sdk: Option<PathBuf>,
}

/// (kind, Cargo.toml, src/lib.rs) of each template.
const TEMPLATES: [(&str, &str, &str); 5] = [
    ("robot", include_str!("../../tests/third-party/templates/robot/Cargo.toml"), include_str!("../../tests/third-party/templates/robot/src/lib.rs")),
    ("optimizer", include_str!("../../tests/third-party/templates/optimizer/Cargo.toml"), include_str!("../../tests/third-party/templates/optimizer/src/lib.rs")),
    ("interp", include_str!("../../tests/third-party/templates/interp/Cargo.toml"), include_str!("../../tests/third-party/templates/interp/src/lib.rs")),
    ("mode", include_str!("../../tests/third-party/templates/mode/Cargo.toml"), include_str!("../../tests/third-party/templates/mode/src/lib.rs")),
    ("tracker", include_str!("../../tests/third-party/templates/tracker/Cargo.toml"), include_str!("../../tests/third-party/templates/tracker/src/lib.rs")),
];

/// The template's SDK dependency line, replaced by the real path.
const TEMPLATE_SDK_LINE: &str = "rpar-sdk = { path = \"../../../../sdk\" }";

/// The files of a new plugin crate: (relative path, contents).
pub fn render(kind: &str, name: &str, sdk: &Path) -> Result<Vec<(PathBuf, String)>, String> {
    let kind = if kind == "interpolator" { "interp" } else { kind };
    let (_, cargo, lib) = TEMPLATES
        .iter()
        .find(|(k, _, _)| *k == kind)
        .ok_or_else(|| format!("unknown kind {kind:?}: expected robot, optimizer, interp, mode or tracker"))?;
    let id = format!("{kind}/{name}");
    ProviderId::parse(&id).map_err(|e| e.to_string())?;
    if !name.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-') || name.starts_with(|c: char| !c.is_ascii_lowercase()) {
        return Err(format!("name {name:?}: use lower-case letters, digits and '-', starting with a letter"));
    }
    let camel: String = name.split('-').filter(|w| !w.is_empty()).map(|w| w[..1].to_ascii_uppercase() + &w[1..]).collect();
    let sdk_line = format!("rpar-sdk = {{ path = {:?} }}", sdk.display().to_string());
    let cargo = cargo
        .replace(&format!("name = \"rpar-template-{kind}\""), &format!("name = \"{name}\""))
        .replace(TEMPLATE_SDK_LINE, &sdk_line)
        + "\n# A crate of its own, outside any workspace.\n[workspace]\n";
    let lib = lib
        .replace(&format!("\"{kind}/template\""), &format!("\"{id}\""))
        .replace(&format!("{kind}/template"), &id)
        .replace("lib<crate>", &format!("lib{}", name.replace('-', "_")))
        .replace("Template", &camel);
    Ok(vec![(PathBuf::from("Cargo.toml"), cargo), (PathBuf::from("src/lib.rs"), lib), (PathBuf::from(".gitignore"), "/target\n".into())])
}

/// The SDK this `rpar` was built from, if its sources are still there.
fn default_sdk() -> Option<PathBuf> {
    std::fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join("../sdk")).ok().filter(|p| p.join("Cargo.toml").is_file())
}

/// Runs `rpar new-plugin`.
pub fn run(args: &NewPluginArgs) -> Result<String, String> {
    let sdk = match &args.sdk {
        Some(p) => std::fs::canonicalize(p).map_err(|e| format!("--sdk {}: {e}", p.display()))?,
        None => default_sdk().ok_or("the rpar-sdk sources this rpar was built from are gone: pass --sdk DIR")?,
    };
    if !sdk.join("Cargo.toml").is_file() {
        return Err(format!("--sdk {}: no Cargo.toml there", sdk.display()));
    }
    let files = render(&args.kind, &args.name, &sdk)?;
    if std::fs::read_dir(&args.dir).is_ok_and(|mut d| d.next().is_some()) {
        return Err(format!("{} exists and is not empty; nothing written", args.dir.display()));
    }
    for (rel, text) in &files {
        let path = args.dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
        }
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let lib = format!("lib{}.so", args.name.replace('-', "_"));
    Ok(format!(
        "created {dir}\n  build:   cargo build --release --manifest-path {dir}/Cargo.toml\n  install: copy {dir}/target/release/{lib} to ~/.local/share/rpar/plugins/ (or pass --plugin FILE)\n  check:   rpar plugins",
        dir = args.dir.display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_renders_with_the_names_substituted() {
        for (kind, _, _) in TEMPLATES {
            let files = render(kind, "my-thing", Path::new("/opt/rpar/sdk")).expect("renders");
            let (cargo, lib) = (&files[0].1, &files[1].1);
            assert!(cargo.contains("name = \"my-thing\"") && cargo.contains("path = \"/opt/rpar/sdk\"") && cargo.contains("[workspace]"), "{cargo}");
            assert!(!cargo.contains("template") && !lib.contains("Template"), "{kind}: {lib}");
            assert!(lib.contains(&format!("\"{kind}/my-thing\"")) && lib.contains("MyThingPlugin") && lib.contains("export_plugin!(MyThingPlugin)"), "{kind}: {lib}");
        }
    }

    #[test]
    fn bad_kinds_and_names_are_refused() {
        let sdk = Path::new("/sdk");
        assert!(render("planner", "x", sdk).unwrap_err().contains("unknown kind"));
        for bad in ["My", "a b", "", "9lives", "a_b"] {
            assert!(render("robot", bad, sdk).is_err(), "{bad:?}");
        }
        assert!(render("interpolator", "ok", sdk).is_ok(), "the kind's long name is accepted");
    }
}
