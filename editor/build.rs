//! A user-study build (`make study-build PROFILE=…`) embeds its condition
//! profile: `RPAR_STUDY_PROFILE` names the file at build time. The binary
//! then runs only that profile and says so in `rpar --version`.

use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=RPAR_STUDY_PROFILE");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let code = match std::env::var_os("RPAR_STUDY_PROFILE").filter(|v| !v.is_empty()) {
        None => "/// Not a study build.\npub const STUDY_PROFILE: Option<(&str, &str)> = None;\n".to_owned(),
        Some(path) => {
            let path = std::fs::canonicalize(&path).unwrap_or_else(|e| panic!("RPAR_STUDY_PROFILE={}: {e}", PathBuf::from(&path).display()));
            println!("cargo::rerun-if-changed={}", path.display());
            let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("RPAR_STUDY_PROFILE={}: {e}", path.display()));
            format!("/// The study profile this binary was built for: (file, text).\npub const STUDY_PROFILE: Option<(&str, &str)> = Some(({:?}, {:?}));\n", path.display().to_string(), text)
        }
    };
    std::fs::write(out.join("study_build.rs"), code).expect("write study_build.rs");
}
