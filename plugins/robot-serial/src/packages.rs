//! Where a URDF's mesh files are: `package://NAME/…` resolved as ROS does,
//! every other path inside the robot folder.
//!
//! A package `NAME` is looked up, in order, in:
//! 1. the explicit map (`--package NAME=DIR`, provider option `packages`),
//! 2. the package the URDF lies in (the nearest `package.xml` above the
//!    URDF, if it is package `NAME`),
//! 3. `ROS_PACKAGE_PATH` (ROS 1: folders crawled for `package.xml`),
//!
//! A folder with a `package.xml` is package `NAME` when its `<name>` is
//! `NAME` or, as in an ament `share/` tree, the folder itself is named
//! `NAME` (installed trees whose `package.xml` names another package, e.g.
//! `share/example-robot-data/` of `example_robot_descriptions`, are common).
//! 4. `AMENT_PREFIX_PATH` (ROS 2: `PREFIX/share/NAME/package.xml`),
//! 5. the robot folder itself (`ROOT/REST` or `ROOT/NAME/REST`: robot folders
//!    that ship their meshes without a package).
//!
//! A resolved file must lie inside the root it was resolved in (after
//! canonicalisation): a mesh is never read from outside the package roots
//! and the robot folder.

use std::path::{Component, Path, PathBuf};

use crate::error::ModelError;

/// How deep `ROS_PACKAGE_PATH` folders are crawled for packages.
const CRAWL_DEPTH: usize = 6;

/// Resolves mesh file names of one URDF.
#[derive(Clone, Debug)]
pub struct PackageResolver {
    robot_root: PathBuf,
    urdf_dir: PathBuf,
    explicit: Vec<(String, PathBuf)>,
    ros_package_path: Vec<PathBuf>,
    ament_prefix_path: Vec<PathBuf>,
}

fn env_paths(var: &str) -> Vec<PathBuf> {
    std::env::var_os(var).map(|v| std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()).collect()).unwrap_or_default()
}

/// The `<name>` of a `package.xml`, if the file reads as one.
pub fn package_name(package_xml: &Path) -> Option<String> {
    let text = std::fs::read_to_string(package_xml).ok()?;
    let start = text.find("<name>")? + "<name>".len();
    let end = start + text[start..].find("</name>")?;
    Some(text[start..end].trim().to_owned()).filter(|n| !n.is_empty())
}

/// Parses `NAME=DIR[;NAME=DIR…]` (also `,`-separated), as `--package` and the `packages` option take it.
pub fn parse_package_map(text: &str) -> Result<Vec<(String, PathBuf)>, String> {
    text.split([';', ','])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|item| match item.split_once('=') {
            Some((name, dir)) if !name.trim().is_empty() && !dir.trim().is_empty() => Ok((name.trim().to_owned(), PathBuf::from(dir.trim()))),
            _ => Err(format!("package {item:?}: expected NAME=DIR")),
        })
        .collect()
}

impl PackageResolver {
    /// A resolver for a URDF in `urdf_dir` (also the robot folder), with
    /// explicit packages and the ROS environment variables.
    pub fn new(urdf_dir: &Path, explicit: Vec<(String, PathBuf)>) -> Self {
        Self {
            robot_root: urdf_dir.to_owned(),
            urdf_dir: urdf_dir.to_owned(),
            explicit,
            ros_package_path: env_paths("ROS_PACKAGE_PATH"),
            ament_prefix_path: env_paths("AMENT_PREFIX_PATH"),
        }
    }

    /// A resolver with the given search folders instead of the environment's
    /// (`ROS_PACKAGE_PATH` entries, `AMENT_PREFIX_PATH` prefixes).
    pub fn with_search_paths(urdf_dir: &Path, explicit: Vec<(String, PathBuf)>, ros_package_path: Vec<PathBuf>, ament_prefix_path: Vec<PathBuf>) -> Self {
        Self { robot_root: urdf_dir.to_owned(), urdf_dir: urdf_dir.to_owned(), explicit, ros_package_path, ament_prefix_path }
    }

    /// A resolver that knows only the robot folder (no packages, no environment).
    pub fn folder_only(root: &Path) -> Self {
        Self { robot_root: root.to_owned(), urdf_dir: root.to_owned(), explicit: Vec::new(), ros_package_path: Vec::new(), ament_prefix_path: Vec::new() }
    }

    /// The root folder of package `name`, and every place looked at.
    fn package_root(&self, name: &str) -> (Option<PathBuf>, Vec<String>) {
        let mut searched = Vec::new();
        if let Some((_, dir)) = self.explicit.iter().find(|(n, _)| n == name) {
            return (Some(dir.clone()), searched);
        }
        searched.push("the --package / `packages` map".into());
        let mut dir = Some(self.urdf_dir.as_path());
        while let Some(d) = dir {
            let xml = d.join("package.xml");
            if xml.is_file() {
                if is_package(d, name) {
                    return (Some(d.to_owned()), searched);
                }
                searched.push(format!("{} (package {:?})", xml.display(), package_name(&xml).unwrap_or_default()));
                break;
            }
            dir = d.parent();
        }
        if !searched.iter().any(|s| s.contains("package.xml")) {
            searched.push(format!("no package.xml above {}", self.urdf_dir.display()));
        }
        for root in &self.ros_package_path {
            searched.push(format!("ROS_PACKAGE_PATH {}", root.display()));
            if let Some(found) = crawl(root, name, CRAWL_DEPTH) {
                return (Some(found), searched);
            }
        }
        if self.ros_package_path.is_empty() {
            searched.push("ROS_PACKAGE_PATH (unset)".into());
        }
        for prefix in &self.ament_prefix_path {
            let candidate = prefix.join("share").join(name);
            searched.push(format!("AMENT_PREFIX_PATH {}", candidate.display()));
            if candidate.join("package.xml").is_file() {
                return (Some(candidate), searched);
            }
        }
        if self.ament_prefix_path.is_empty() {
            searched.push("AMENT_PREFIX_PATH (unset)".into());
        }
        (None, searched)
    }

    /// Resolves a URDF mesh `filename` to an existing file (rules in the module docs).
    pub fn resolve(&self, filename: &str) -> Result<PathBuf, ModelError> {
        let escapes = |root: &Path| ModelError::PathEscapes { path: filename.to_owned(), root: root.to_owned() };
        if let Some(rest) = filename.strip_prefix("package://") {
            let (name, tail) = rest.split_once('/').ok_or_else(|| escapes(&self.robot_root))?;
            let (root, mut searched) = self.package_root(name);
            if let Some(root) = root {
                let path = join_inside(&root, Path::new(tail)).ok_or_else(|| escapes(&root))?;
                return inside(&path, &root, filename);
            }
            // Robot folders shipping their meshes without a package.
            for candidate in [Path::new(tail).to_owned(), Path::new(name).join(tail)] {
                let path = join_inside(&self.robot_root, &candidate).ok_or_else(|| escapes(&self.robot_root))?;
                if path.exists() {
                    return inside(&path, &self.robot_root, filename);
                }
            }
            searched.push(format!("the robot folder {}", self.robot_root.display()));
            return Err(ModelError::UnresolvedPackage { uri: filename.to_owned(), package: name.to_owned(), searched });
        }
        let raw = filename.strip_prefix("file://").unwrap_or(filename);
        let p = Path::new(raw);
        let path = if p.is_absolute() { p.to_owned() } else { join_inside(&self.robot_root, p).ok_or_else(|| escapes(&self.robot_root))? };
        inside(&path, &self.robot_root, filename)
    }
}

/// The canonical `path`, which must exist and lie inside `root`.
fn inside(path: &Path, root: &Path, filename: &str) -> Result<PathBuf, ModelError> {
    let canon_root = root.canonicalize().map_err(|source| ModelError::Io { path: root.to_owned(), source })?;
    let canon = path.canonicalize().map_err(|source| ModelError::Io { path: path.to_owned(), source })?;
    if !canon.starts_with(&canon_root) {
        return Err(ModelError::PathEscapes { path: filename.to_owned(), root: root.to_owned() });
    }
    Ok(canon)
}

/// Whether `dir` (holding a `package.xml`) is package `name`.
fn is_package(dir: &Path, name: &str) -> bool {
    package_name(&dir.join("package.xml")).as_deref() == Some(name) || dir.file_name().is_some_and(|f| f == name)
}

/// The folder below `dir` (at most `depth` levels) holding a `package.xml`
/// named `name`; packages are not descended into (as rospack does).
fn crawl(dir: &Path, name: &str, depth: usize) -> Option<PathBuf> {
    if dir.join("package.xml").is_file() {
        return is_package(dir, name).then(|| dir.to_owned());
    }
    if depth == 0 {
        return None;
    }
    let mut subdirs: Vec<PathBuf> = std::fs::read_dir(dir).ok()?.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.is_dir()).collect();
    subdirs.sort();
    subdirs.iter().find_map(|d| crawl(d, name, depth - 1))
}

/// Lexically normalises `rel` below `root`; `None` if a `..` climbs above it
/// or the path is absolute / has a prefix.
pub(crate) fn join_inside(root: &Path, rel: &Path) -> Option<PathBuf> {
    let mut parts: Vec<&std::ffi::OsStr> = Vec::new();
    for c in rel.components() {
        match c {
            Component::Normal(p) => parts.push(p),
            Component::CurDir => {}
            Component::ParentDir => {
                parts.pop()?;
            }
            Component::RootDir | Component::Prefix(_) => return None,
        }
    }
    let mut out = root.to_owned();
    out.extend(parts);
    Some(out)
}
