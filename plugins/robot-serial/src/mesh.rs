//! Mesh files of robot descriptions: STL (binary or ASCII), COLLADA (`.dae`)
//! and Wavefront OBJ, read with `mesh-loader` (the loader urdf-viz uses).

use std::path::Path;

use crate::error::ModelError;
use crate::stl::TriMesh;

/// Reads a mesh file into one triangle mesh (every mesh of the file merged).
/// Only the file itself is read: an OBJ's material library is ignored.
pub fn read_mesh(path: &Path) -> Result<TriMesh, ModelError> {
    let bytes = std::fs::read(path).map_err(|source| ModelError::Io { path: path.to_owned(), source })?;
    parse_mesh(&bytes, path)
}

/// Parses mesh `bytes`; the format comes from the extension of `path`
/// (`stl`, `dae`, `obj`, any case) or the content.
pub fn parse_mesh(bytes: &[u8], path: &Path) -> Result<TriMesh, ModelError> {
    let err = |message: String| ModelError::Mesh { path: path.to_owned(), message };
    let known = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(known.as_deref(), Some("stl" | "dae" | "obj")) {
        return Err(err(format!("unsupported mesh format {:?} (STL, COLLADA .dae and OBJ are read)", known.unwrap_or_default())));
    }
    let no_other_files = |_: &Path| -> std::io::Result<Vec<u8>> { Err(std::io::Error::other("only the mesh file itself is read")) };
    let load = || mesh_loader::Loader::default().merge_meshes(true).load_from_slice_with_reader(bytes, path, no_other_files);
    // A third-party parser: never let a panic escape.
    let scene = std::panic::catch_unwind(load).map_err(|_| err("the mesh reader panicked on this file".into()))?.map_err(|e| err(e.to_string()))?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for mesh in &scene.meshes {
        let base = u32::try_from(vertices.len()).map_err(|_| err("too many vertices".into()))?;
        let n = mesh.vertices.len() as u32;
        for (k, face) in mesh.faces.iter().enumerate() {
            if face.iter().any(|&i| i >= n) {
                return Err(err(format!("face {k} refers to a vertex past the {n} vertices")));
            }
            triangles.push([face[0] + base, face[1] + base, face[2] + base]);
        }
        for v in &mesh.vertices {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(err("a vertex is not finite".into()));
            }
            vertices.push([f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]);
        }
    }
    if triangles.is_empty() {
        return Err(err("no triangles".into()));
    }
    Ok(TriMesh { vertices, triangles })
}
