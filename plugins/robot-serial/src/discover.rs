//! Robots as data: every robot folder (holding a `robot.ron` or a
//! `robot.urdf`) and every loose `*.urdf` found in the robot folders
//! becomes a provider `robot/<name>` with [`rpar_sdk::Origin::Data`].
//!
//! Folders, earlier ones first: `assets/robots/`, those of
//! [`ROBOT_PATH_VAR`], then the user's `$XDG_DATA_HOME/rpar/robots` (else
//! `~/.local/share/rpar/robots`). A name found twice keeps its first file;
//! the later one is a load error naming both.

use std::path::{Path, PathBuf};

/// The environment variable listing extra robot folders (`:`-separated).
pub const ROBOT_PATH_VAR: &str = "RPAR_ROBOT_PATH";

/// A robot description found on disk.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FoundRobot {
    /// The provider name (`robot/<name>`): the folder name, or a URDF's file stem.
    pub name: String,
    /// The description file.
    pub file: PathBuf,
}

/// A robot found again under a name already taken.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Shadowed {
    /// The file that is not used.
    pub file: PathBuf,
    /// The file that has the name.
    pub by: PathBuf,
}

/// The user's robot folder: `$XDG_DATA_HOME/rpar/robots`, else `~/.local/share/rpar/robots`.
pub fn user_robot_dir() -> Option<PathBuf> {
    let data = std::env::var_os("XDG_DATA_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").filter(|v| !v.is_empty()).map(|h| PathBuf::from(h).join(".local/share")))?;
    Some(data.join("rpar/robots"))
}

/// The robot folders searched, in order.
pub fn robot_dirs(assets_root: &Path) -> Vec<PathBuf> {
    let mut dirs = vec![assets_root.join("robots")];
    if let Some(v) = std::env::var_os(ROBOT_PATH_VAR) {
        dirs.extend(std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()));
    }
    dirs.extend(user_robot_dir());
    dirs
}

/// A provider name: letters, digits, `-`, `_`, `.`; not empty.
fn valid_name(name: &str) -> bool {
    !name.is_empty() && !name.starts_with('.') && name.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b))
}

/// The robots in `dirs` (missing folders are skipped), and those shadowed
/// by an earlier one of the same name. Within a folder, entries are sorted.
pub fn discover(dirs: &[PathBuf]) -> (Vec<FoundRobot>, Vec<Shadowed>) {
    let mut found: Vec<FoundRobot> = Vec::new();
    let mut shadowed = Vec::new();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else { continue };
        let mut paths: Vec<PathBuf> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
        paths.sort();
        for path in paths {
            let candidate = if path.is_dir() {
                ["robot.ron", "robot.urdf"].iter().map(|f| path.join(f)).find(|f| f.is_file()).and_then(|f| Some((path.file_name()?.to_str()?.to_owned(), f)))
            } else if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf")) {
                path.file_stem().and_then(|s| s.to_str()).map(|s| (s.to_owned(), path.clone()))
            } else {
                None
            };
            let Some((name, file)) = candidate.filter(|(n, _)| valid_name(n)) else { continue };
            match found.iter().find(|r| r.name == name) {
                Some(first) => shadowed.push(Shadowed { file, by: first.file.clone() }),
                None => found.push(FoundRobot { name, file }),
            }
        }
    }
    (found, shadowed)
}
