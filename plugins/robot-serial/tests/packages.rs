//! ROS package resolution and mesh formats on package trees built here with
//! the real layout (`package.xml`, `urdf/`, `meshes/` with COLLADA, STL and
//! OBJ files), as `example-robot-data` ships them.

use std::path::{Path, PathBuf};

use rpar_robot_serial::error::ModelError;
use rpar_robot_serial::mesh::read_mesh;
use rpar_robot_serial::packages::{PackageResolver, parse_package_map};
use rpar_robot_serial::urdf::parse_urdf_with;
use rpar_sdk::robot::LinkShape;

/// A COLLADA file with one square (two triangles) of side `side`.
fn dae(side: f64) -> String {
    let s = side;
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="square" name="square">
      <mesh>
        <source id="square-positions">
          <float_array id="square-positions-array" count="12">0 0 0 {s} 0 0 {s} {s} 0 0 {s} 0</float_array>
          <technique_common>
            <accessor source="#square-positions-array" count="4" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="square-vertices"><input semantic="POSITION" source="#square-positions"/></vertices>
        <triangles count="2"><input semantic="VERTEX" source="#square-vertices" offset="0"/><p>0 1 2 0 2 3</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene"><node id="node"><instance_geometry url="#square"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##
    )
}

const OBJ: &str = "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";

/// An ASCII STL tetrahedron.
const STL: &str = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";

fn urdf(package: &str) -> String {
    let mesh = |kind: &str, file: &str| format!("package://{package}/robots/arm_description/meshes/{kind}/{file}");
    format!(
        r#"<robot name="arm">
  <link name="base"><visual><geometry><mesh filename="{}" scale="2 2 2"/></geometry></visual>
    <collision><geometry><mesh filename="{}"/></geometry></collision></link>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="{}"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
</robot>"#,
        mesh("visual", "base.dae"),
        mesh("collision", "base.stl"),
        mesh("collision", "l1.obj"),
    )
}

/// `DIR/src/NAME/` with `package.xml` and the arm description; returns (DIR, URDF path).
fn package_tree(name: &str, test: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("rpar-packages-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let pkg = dir.join("src").join(name);
    let arm = pkg.join("robots/arm_description");
    for sub in ["urdf", "meshes/visual", "meshes/collision"] {
        std::fs::create_dir_all(arm.join(sub)).expect("dirs");
    }
    std::fs::write(pkg.join("package.xml"), format!("<?xml version=\"1.0\"?>\n<package format=\"2\">\n  <name> {name} </name>\n  <version>1.0.0</version>\n</package>\n")).expect("package.xml");
    std::fs::write(arm.join("meshes/visual/base.dae"), dae(0.5)).expect("dae");
    std::fs::write(arm.join("meshes/collision/base.stl"), STL).expect("stl");
    std::fs::write(arm.join("meshes/collision/l1.obj"), OBJ).expect("obj");
    let file = arm.join("urdf/arm.urdf");
    std::fs::write(&file, urdf(name)).expect("urdf");
    (dir, file)
}

fn parse(file: &Path, resolver: &PackageResolver) -> Result<rpar_robot_serial::chain::Chain, ModelError> {
    parse_urdf_with(&std::fs::read_to_string(file).expect("urdf"), &file.display().to_string(), Some(resolver), &Default::default())
}

fn mesh_sizes(chain: &rpar_robot_serial::chain::Chain) -> Vec<(usize, usize)> {
    chain
        .geometry
        .iter()
        .filter_map(|g| match &g.shape {
            LinkShape::Mesh { vertices, triangles } => Some((vertices.len(), triangles.len())),
            _ => None,
        })
        .collect()
}

#[test]
fn the_urdfs_own_package_resolves_its_meshes_in_every_format() {
    let (dir, file) = package_tree("example-robot-data", "own");
    let resolver = PackageResolver::with_search_paths(file.parent().expect("dir"), Vec::new(), Vec::new(), Vec::new());
    let chain = parse(&file, &resolver).expect("loads with its meshes");
    // The base has collision geometry (the STL); link 1 the OBJ tetrahedron
    // (the OBJ reader gives each face its own corners).
    let triangles: Vec<usize> = mesh_sizes(&chain).iter().map(|m| m.1).collect();
    assert_eq!(triangles, [1, 4]);
    // COLLADA read on its own, and scaled in the visual.
    let square = read_mesh(&dir.join("src/example-robot-data/robots/arm_description/meshes/visual/base.dae")).expect("dae");
    assert_eq!(square.triangles.len(), 2);
    assert!(square.vertices.iter().any(|v| (v[0] - 0.5).abs() < 1e-6 && (v[1] - 0.5).abs() < 1e-6));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn ros_package_path_ament_prefix_and_explicit_maps_find_the_package() {
    let (dir, file) = package_tree("my_robot", "env");
    // The URDF copied away from its package: only the search paths can find it.
    let away = dir.join("elsewhere");
    std::fs::create_dir_all(&away).expect("dir");
    let copy = away.join("arm.urdf");
    std::fs::copy(&file, &copy).expect("copy");
    let ros = PackageResolver::with_search_paths(&away, Vec::new(), vec![dir.clone()], Vec::new());
    assert_eq!(mesh_sizes(&parse(&copy, &ros).expect("ROS_PACKAGE_PATH")).len(), 2);
    // ROS 2: PREFIX/share/NAME.
    let prefix = dir.join("install");
    std::fs::create_dir_all(prefix.join("share")).expect("dir");
    std::fs::rename(dir.join("src/my_robot"), prefix.join("share/my_robot")).expect("move");
    let ament = PackageResolver::with_search_paths(&away, Vec::new(), Vec::new(), vec![prefix.clone()]);
    assert_eq!(mesh_sizes(&parse(&copy, &ament).expect("AMENT_PREFIX_PATH")).len(), 2);
    let map = parse_package_map(&format!("my_robot={}", prefix.join("share/my_robot").display())).expect("map");
    let explicit = PackageResolver::with_search_paths(&away, map, Vec::new(), Vec::new());
    assert_eq!(mesh_sizes(&parse(&copy, &explicit).expect("explicit")).len(), 2);
    // Unresolved: the package and every place searched are named.
    let none = PackageResolver::with_search_paths(&away, Vec::new(), vec![dir.join("src")], Vec::new());
    let err = parse(&copy, &none).expect_err("nowhere");
    let text = err.to_string();
    assert!(matches!(err, ModelError::UnresolvedPackage { .. }), "{text}");
    for word in ["\"my_robot\"", "ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH (unset)", "robot folder"] {
        assert!(text.contains(word), "{word} in {text}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_mesh_never_comes_from_outside_the_package_root() {
    let (dir, file) = package_tree("pkg", "escape");
    std::fs::write(dir.join("secret.stl"), STL).expect("secret");
    let resolver = PackageResolver::with_search_paths(file.parent().expect("dir"), Vec::new(), Vec::new(), Vec::new());
    for bad in ["package://pkg/../../secret.stl", "package://pkg/robots/../../../secret.stl"] {
        assert!(matches!(resolver.resolve(bad), Err(ModelError::PathEscapes { .. })), "{bad}");
    }
    #[cfg(unix)]
    {
        let link = dir.join("src/pkg/robots/arm_description/meshes/visual/link.stl");
        std::os::unix::fs::symlink(dir.join("secret.stl"), &link).expect("symlink");
        let uri = "package://pkg/robots/arm_description/meshes/visual/link.stl";
        assert!(matches!(resolver.resolve(uri), Err(ModelError::PathEscapes { .. })), "a symlink out of the package");
    }
    // A broken mesh is a typed error naming the file.
    let broken = dir.join("src/pkg/robots/arm_description/meshes/visual/base.dae");
    std::fs::write(&broken, "<COLLADA><library_geometries><geometry").expect("truncate");
    let err = parse(&file, &resolver).map(|_| ()).err();
    // The visual DAE is not read when the link has collision geometry; read it directly.
    let direct = read_mesh(&broken).expect_err("truncated COLLADA");
    assert!(direct.to_string().contains("base.dae"), "{direct}");
    assert!(err.is_none(), "{err:?}");
    assert!(read_mesh(&dir.join("src/pkg/package.xml")).expect_err("xml").to_string().contains("unsupported mesh format"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_panda_like_tree_loads_from_its_package_with_a_tip() {
    // example-robot-data's layout: DIR/example-robot-data/{package.xml,
    // robots/panda_description/{urdf,meshes/visual,meshes/collision}}, with
    // COLLADA visuals and STL collisions, found through ROS_PACKAGE_PATH.
    let dir = std::env::temp_dir().join(format!("rpar-packages-{}-panda", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let pkg = dir.join("example-robot-data");
    let desc = pkg.join("robots/panda_description");
    for sub in ["urdf", "meshes/visual", "meshes/collision"] {
        std::fs::create_dir_all(desc.join(sub)).expect("dirs");
    }
    std::fs::write(pkg.join("package.xml"), "<package format=\"3\"><name>example-robot-data</name><version>6.0.0</version></package>\n").expect("package.xml");
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/panda-like.urdf")).expect("urdf");
    for name in ["link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "hand"] {
        std::fs::write(desc.join(format!("meshes/visual/{name}.dae")), dae(0.1)).expect("dae");
        std::fs::write(desc.join(format!("meshes/collision/{name}.stl")), STL).expect("stl");
    }
    let file = desc.join("urdf/panda.urdf");
    std::fs::write(&file, &text).expect("urdf");
    let away = dir.join("elsewhere");
    std::fs::create_dir_all(&away).expect("dir");
    let copy = away.join("panda.urdf");
    std::fs::copy(&file, &copy).expect("copy");
    let ros = PackageResolver::with_search_paths(&away, Vec::new(), vec![dir.clone()], Vec::new());
    let options = rpar_robot_serial::urdf::UrdfOptions { tip: Some("panda_hand_tcp".into()), ..Default::default() };
    let chain = parse_urdf_with(&text, &copy.display().to_string(), Some(&ros), &options).expect("loads with its meshes");
    assert_eq!(chain.dof(), 7);
    // Eight links with STL collision meshes (link0–link7); the hand and fingers have boxes.
    assert_eq!(mesh_sizes(&chain).len(), 8);
    // Without the tip: the error lists the leaves.
    let e = parse_urdf_with(&text, "panda", Some(&ros), &Default::default()).expect_err("branches").to_string();
    assert!(e.contains("panda_hand_tcp") && e.contains("panda_leftfinger"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}
