//! Model sources: RON and URDF parity, save/load, error locations, meshes,
//! randomized mutation of both parsers, plugin registration, the CLI helpers.

mod common;

use std::path::{Path, PathBuf};

use common::{random_q, random_vec, rng, scorbot, scorbot_with_everything};
use rand::RngExt;
use rpar_robot_serial::urdf::{parse_urdf, resolve_mesh_path};
use rpar_robot_serial::{ModelError, ModelSource, RobotSerialPlugin, SerialRobot, load_robot, plugin::repo_assets_root};
use rpar_sdk::registry::RobotKind;
use rpar_sdk::{DynamicsTerms, ProviderConfig, ProviderKind, Registry, RobotModel};

fn preset_dir() -> PathBuf {
    repo_assets_root().join("robots/scorbot-er7")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rpar-robot-serial-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("mkdir");
    d
}

fn assert_same_robot(a: &SerialRobot, b: &SerialRobot, compare_links: bool) {
    let n = a.dof();
    assert_eq!(n, b.dof());
    assert_eq!(a.limits(), b.limits());
    let mut g = rng(99);
    for _ in 0..200 {
        let q = random_q(a, &mut g);
        let qd = random_vec(n, 1.0, &mut g);
        let qdd = random_vec(n, 2.0, &mut g);
        let (pa, pb) = (a.fk(&q).expect("fk"), b.fk(&q).expect("fk"));
        let close = |x: &nalgebra::Isometry3<f64>, y: &nalgebra::Isometry3<f64>| {
            (x.translation.vector - y.translation.vector).norm() < 1e-12 && x.rotation.angle_to(&y.rotation) < 1e-12
        };
        assert!(close(&pa.flange, &pb.flange) && close(&pa.end_effector, &pb.end_effector));
        let (mut fa, mut fb) = (Vec::new(), Vec::new());
        rpar_robot_serial::kinematics::body_frames(a.chain(), &q, &mut fa);
        rpar_robot_serial::kinematics::body_frames(b.chain(), &q, &mut fb);
        for (x, y) in fa.iter().zip(&fb) {
            assert!(close(x, y));
        }
        if compare_links {
            for (x, y) in pa.links.iter().zip(&pb.links) {
                assert!(close(x, y));
            }
        }
        let ta = a.inverse_dynamics(&q, &qd, &qdd).expect("rne");
        let tb = b.inverse_dynamics(&q, &qd, &qdd).expect("rne");
        assert!((&ta - &tb).amax() < 1e-12, "{ta} vs {tb}");
        let ma = a.mass_matrix(&q).expect("M");
        let mb = b.mass_matrix(&q).expect("M");
        assert!((ma - mb).amax() < 1e-12);
        let ja = a.jacobian(&q).expect("J");
        let jb = b.jacobian(&q).expect("J");
        assert!((ja - jb).amax() < 1e-12);
    }
}

#[test]
fn urdf_and_ron_of_the_same_robot_agree_to_1e_12() {
    let ron = scorbot();
    let urdf = load_robot(preset_dir().join("robot.urdf").to_str().expect("utf-8"), &repo_assets_root()).expect("urdf preset");
    assert!(matches!(urdf.source(), ModelSource::Urdf(_)));
    assert_same_robot(&ron, &urdf, false);
    // D-H link frame i = URDF link i · Tz(d)Tx(a)Rx(α).
    let q = [0.3, -0.2, 0.5, 0.1, -0.7];
    let (pr, pu) = (ron.fk(&q).expect("fk"), urdf.fk(&q).expect("fk"));
    for (i, e) in ron.chain().elements.iter().enumerate() {
        let l = pu.links[i] * e.link_offset;
        assert!((l.translation.vector - pr.links[i].translation.vector).norm() < 1e-12);
    }
    // Same with every term (friction, off-diagonal inertia, tool); rotor inertia is not in URDF.
    let full = scorbot_with_everything();
    let mut file = match full.source() {
        ModelSource::Dh(f) => (**f).clone(),
        _ => unreachable!(),
    };
    for j in &mut file.joints {
        j.dynamics.motor_inertia_kgm2 = 0.0;
    }
    let full = SerialRobot::from_dh(file).expect("valid");
    let back = SerialRobot::from_chain(parse_urdf(&full.to_urdf(), "export", None).expect("parse"), ModelSource::Code).expect("valid");
    assert_same_robot(&full, &back, false);
    assert_eq!(back.collision_geometry().len(), full.collision_geometry().len());
}

#[test]
fn shipped_urdf_is_the_exporter_output() {
    let text = std::fs::read_to_string(preset_dir().join("robot.urdf")).expect("read");
    let generated = scorbot().to_urdf();
    if std::env::var_os("RPAR_REGENERATE").is_some() {
        std::fs::write(preset_dir().join("robot.urdf"), &generated).expect("write");
        return;
    }
    assert_eq!(text, generated, "regenerate with RPAR_REGENERATE=1 cargo test -p rpar-robot-serial shipped_urdf");
}

#[test]
fn ron_save_and_load_round_trip() {
    let r = scorbot_with_everything();
    let dir = scratch("ron");
    let path = dir.join("robot.ron");
    r.save_ron(&path).expect("save");
    let back = SerialRobot::load_ron(&path).expect("load");
    assert_same_robot(&r, &back, true);
    assert_eq!(r.chain(), back.chain());
    assert!(SerialRobot::from_chain(r.chain().clone(), ModelSource::Code).expect("valid").to_ron().is_err());
}

#[test]
fn malformed_ron_reports_line_and_column() {
    let text = std::fs::read_to_string(preset_dir().join("robot.ron")).expect("read");
    let broken = text.replacen("a_mm: 300.0", "a_mm: \"300\"", 1);
    let line = broken.lines().position(|l| l.contains("\"300\"")).expect("edited") + 1;
    match SerialRobot::from_ron_str(&broken, "robot.ron") {
        Err(ModelError::Ron { line: l, column, file, .. }) => {
            assert_eq!(l, line);
            assert!(column > 1);
            assert_eq!(file, "robot.ron");
        }
        other => panic!("{other:?}"),
    }
    let e = SerialRobot::from_ron_str("DhRobotFile(name: \"x\", joints: [", "t.ron").expect_err("truncated");
    assert!(e.to_string().starts_with("t.ron:1:"), "{e}");
    // Semantically invalid: negative mass, inverted range — located by joint.
    let neg = text.replacen("mass_kg: 6.6", "mass_kg: -6.6", 1);
    let e = SerialRobot::from_ron_str(&neg, "r").expect_err("negative mass");
    assert!(e.to_string().contains("joint 2 (shoulder)"), "{e}");
    let inv = text.replacen("(-130.0, 35.0)", "(35.0, -130.0)", 1);
    let e = SerialRobot::from_ron_str(&inv, "r").expect_err("inverted");
    assert!(e.to_string().contains("joint 2 (shoulder)"), "{e}");
}

#[test]
fn malformed_urdf_names_the_element() {
    let text = scorbot().to_urdf();
    let e = parse_urdf(&text.replacen("<axis xyz=\"0.0 0.0 1.0\"/>", "<axis xyz=\"0 0 0\"/>", 1), "r.urdf", None).expect_err("zero axis");
    assert!(e.to_string().contains("joint \"base\""), "{e}");
    let e = parse_urdf(&text.replacen("velocity=\"1.0\"", "velocity=\"0\"", 1), "r.urdf", None).expect_err("zero velocity");
    assert!(e.to_string().contains("joint \"base\""), "{e}");
    let e = parse_urdf(&text.replacen("type=\"revolute\"", "type=\"floating\"", 1), "r.urdf", None).expect_err("floating");
    assert!(e.to_string().contains("joint \"base\""), "{e}");
    let e = parse_urdf(&text.replacen("<mass value=\"6.6\"/>", "<mass value=\"-1\"/>", 1), "r.urdf", None).expect_err("mass");
    assert!(e.to_string().contains("link \"link2\""), "{e}");
    let e = parse_urdf(&text[..text.len() / 2], "r.urdf", None).expect_err("truncated");
    assert!(matches!(e, ModelError::UrdfSyntax { .. }), "{e}");
    // Branching chain.
    let branch = text.replacen(
        "</robot>",
        "<link name=\"extra\"/><joint name=\"j_extra\" type=\"revolute\"><parent link=\"link2\"/><child link=\"extra\"/><axis xyz=\"1 0 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>",
        1,
    );
    let e = parse_urdf(&branch, "r.urdf", None).expect_err("branch");
    assert!(e.to_string().contains("branches"), "{e}");
}

fn urdf_with_mesh(filename: &str) -> String {
    format!(
        r#"<robot name="m"><link name="base"/><link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
        <visual><geometry><mesh filename="{filename}" scale="0.001 0.001 0.001"/></geometry></visual></link>
        <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="2"/><dynamics damping="0.5" friction="0.25"/></joint></robot>"#
    )
}

#[test]
fn meshes_resolve_inside_the_robot_folder_only() {
    let dir = scratch("mesh");
    let robot = dir.join("myrobot");
    std::fs::create_dir_all(robot.join("meshes")).expect("mkdir");
    let mesh = rpar_robot_serial::stl::TriMesh { vertices: vec![[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [0.0, 1000.0, 0.0]], triangles: vec![[0, 1, 2]] };
    std::fs::write(robot.join("meshes/l1.stl"), rpar_robot_serial::stl::write_binary_stl(&mesh)).expect("write");
    std::fs::write(
        robot.join("meshes/a.stl"),
        "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid a\n",
    )
    .expect("write");
    std::fs::write(dir.join("secret.stl"), rpar_robot_serial::stl::write_binary_stl(&mesh)).expect("write");
    for ok in ["meshes/l1.stl", "./meshes/../meshes/l1.stl", "package://myrobot/meshes/l1.stl", "package://other/meshes/a.stl"] {
        let p = resolve_mesh_path(ok, &robot).unwrap_or_else(|e| panic!("{ok}: {e}"));
        assert!(p.is_file());
    }
    for bad in ["../secret.stl", "meshes/../../secret.stl", "package://myrobot/../secret.stl"] {
        assert!(matches!(resolve_mesh_path(bad, &robot), Err(ModelError::PathEscapes { .. })), "{bad}");
    }
    let abs = dir.join("secret.stl");
    assert!(matches!(resolve_mesh_path(&format!("file://{}", abs.display()), &robot), Err(ModelError::PathEscapes { .. })));
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(dir.join("secret.stl"), robot.join("meshes/link.stl")).expect("symlink");
        assert!(matches!(resolve_mesh_path("meshes/link.stl", &robot), Err(ModelError::PathEscapes { .. })));
    }
    // Through a whole URDF load: mesh read and scaled, friction mapped.
    std::fs::write(robot.join("robot.urdf"), urdf_with_mesh("package://myrobot/meshes/l1.stl")).expect("write");
    let r = load_robot(robot.to_str().expect("utf-8"), &repo_assets_root()).expect("loads");
    let g = r.collision_geometry();
    assert_eq!(g.len(), 1);
    match &g[0].shape {
        rpar_sdk::robot::LinkShape::Mesh { vertices, triangles } => {
            assert_eq!(triangles.len(), 1);
            assert!((vertices[1][0] - 1.0).abs() < 1e-9);
        }
        s => panic!("{s:?}"),
    }
    assert_eq!(r.friction()[0].viscous, 0.5);
    assert_eq!(r.friction()[0].coulomb, 0.25);
    let mut tau = [0.0];
    r.rnea(&[0.0], &[2.0], &[0.0], DynamicsTerms::ALL, &mut tau).expect("rne");
    assert!((tau[0] - (0.5 * 2.0 + 0.25)).abs() < 1e-12);
    std::fs::write(robot.join("bad.urdf"), urdf_with_mesh("../secret.stl")).expect("write");
    assert!(matches!(SerialRobot::load_urdf(&robot.join("bad.urdf")), Err(ModelError::PathEscapes { .. })));
    std::fs::write(robot.join("meshes/broken.stl"), b"solid x\nfacet\nvertex 0 0\n").expect("write");
    std::fs::write(robot.join("broken.urdf"), urdf_with_mesh("meshes/broken.stl")).expect("write");
    assert!(matches!(SerialRobot::load_urdf(&robot.join("broken.urdf")), Err(ModelError::Mesh { .. })));
}

/// Mutations of a text: byte flips, deletions, duplications, truncation.
fn mutate(text: &[u8], g: &mut rand_chacha::ChaCha8Rng) -> Vec<u8> {
    let mut b = text.to_vec();
    for _ in 0..g.random_range(1..6) {
        if b.is_empty() {
            break;
        }
        let i = g.random_range(0..b.len());
        match g.random_range(0..5) {
            0 => b[i] = g.random_range(0..=255u8),
            1 => {
                b.remove(i);
            }
            2 => {
                let j = (i + g.random_range(1..40)).min(b.len());
                let chunk = b[i..j].to_vec();
                b.splice(i..i, chunk);
            }
            3 => b.truncate(i),
            _ => b[i] = *b"<>\"(),:-0123456789e.".get(g.random_range(0..20)).unwrap_or(&b'0'),
        }
    }
    b
}

/// Mutated inputs per parser (issue 18: at least 1000 per reader).
const MUTANTS: usize = 1000;

#[test]
fn randomized_mutations_never_panic_either_parser() {
    let ron_text = std::fs::read(preset_dir().join("robot.ron")).expect("read");
    let urdf_text = std::fs::read(preset_dir().join("robot.urdf")).expect("read");
    let mut g = rng(2024);
    let mut ok = (0, 0);
    for _ in 0..MUTANTS {
        let m = mutate(&ron_text, &mut g);
        if let Ok(r) = SerialRobot::from_ron_str(&String::from_utf8_lossy(&m), "fuzz.ron") {
            ok.0 += 1;
            let q = vec![0.1; r.dof()];
            let _ = r.inverse_dynamics(&q, &q, &q);
            let _ = r.forward_dynamics(&q, &q, &q);
        }
        let m = mutate(&urdf_text, &mut g);
        if let Ok(c) = parse_urdf(&String::from_utf8_lossy(&m), "fuzz.urdf", Some(Path::new("/nonexistent"))) {
            ok.1 += 1;
            if let Ok(r) = SerialRobot::from_chain(c, ModelSource::Code) {
                let q = vec![0.1; r.dof()];
                let _ = r.inverse_dynamics(&q, &q, &q);
            }
        }
    }
    // Some mutations are harmless (e.g. inside a number), most are rejected.
    assert!(ok.0 < MUTANTS && ok.1 < MUTANTS, "{ok:?}");
}

#[test]
fn plugin_registers_its_providers_and_the_shipped_robots() {
    let mut reg = Registry::new();
    reg.add_plugin(&RobotSerialPlugin::new(repo_assets_root())).expect("registers");
    let ids: Vec<String> = reg.providers(ProviderKind::Robot).map(|i| i.id.to_string()).collect();
    // The two code providers first; then the robots found as data (the
    // shipped UR5, and any in $RPAR_ROBOT_PATH or the user's folder).
    assert_eq!(ids[..3], ["robot/scorbot-er7", "robot/serial-chain", "robot/ur5"]);
    let info = reg.info("robot/scorbot-er7").expect("info");
    assert_eq!(info.version, env!("CARGO_PKG_VERSION"));
    let r = reg.create::<RobotKind>("robot/scorbot-er7", &ProviderConfig::default()).expect("creates");
    assert_eq!((r.name(), r.dof()), ("scorbot-er7", 5));
    // Issue 6: the preset provides ACL (it has an `acl` section), KRL and RAPID.
    let formats: Vec<String> = r.exporters().iter().map(|e| e.format().to_owned()).collect();
    assert_eq!(formats, ["acl", "krl", "rapid"]);
    let urdf = preset_dir().join("robot.urdf");
    let cfg = ProviderConfig::default().with("path", urdf.to_str().expect("utf-8"));
    let r2 = reg.create::<RobotKind>("robot/serial-chain", &cfg).expect("from URDF");
    assert_eq!(r2.dof(), 5);
    let e = reg.create::<RobotKind>("robot/serial-chain", &ProviderConfig::default()).err().expect("needs path");
    assert!(e.to_string().contains("path"), "{e}");
    let cfg = ProviderConfig::default().with("path", "no-such-robot");
    let e = reg.create::<RobotKind>("robot/serial-chain", &cfg).err().expect("unknown");
    assert!(e.to_string().contains("scorbot-er7"), "{e}");
}

#[test]
fn the_description_for_the_cli() {
    let r = scorbot();
    let info = r.describe();
    assert_eq!(info.source, "dh");
    assert!(info.file.as_ref().is_some_and(|f| f.ends_with("robot.ron")), "{:?}", info.file);
    assert!(info.analytic_ik);
    assert_eq!(info.joints[1].range, [-130f64.to_radians(), 35f64.to_radians()]);
    let json = serde_json::to_string(&info).expect("serialise");
    assert!(json.contains("\"wrist_roll\""));
    assert!(matches!(load_robot("nope", &repo_assets_root()), Err(ModelError::UnknownRobot { .. })));
}

/// A URDF written from the robot.ron has a D-H layout: the URDF model gets
/// the same closed-form 5-DOF IK, arm plane and §5.3.1 mapping as the preset.
#[test]
fn the_shipped_urdf_has_the_presets_closed_form_and_arm_plane() {
    let ron = scorbot();
    let urdf = SerialRobot::load_urdf(&preset_dir().join("robot.urdf")).expect("loads");
    assert!(urdf.five_dof_arm().is_some(), "the D-H layout of the URDF chain is found");
    let (a, b) = (ron.tool_reach(), urdf.tool_reach());
    let (rpar_sdk::ToolReach::ArmPlane(a), rpar_sdk::ToolReach::ArmPlane(b)) = (a, b) else { panic!("both reduced wrists: {a:?} {b:?}") };
    assert!((a.lateral_offset - b.lateral_offset).abs() < 1e-12 && (a.base.translation.vector - b.base.translation.vector).norm() < 1e-12);
    let mut g = rng(7);
    for _ in 0..200 {
        let q = random_q(&ron, &mut g);
        let target = rpar_sdk::Pose::new(rpar_sdk::Frame::Base, rpar_sdk::Frame::EndEffector, ron.fk(&q).expect("fk").end_effector);
        let (sa, sb) = (ron.ik(&target, &q).expect("preset IK"), urdf.ik(&target, &q).expect("URDF IK"));
        assert_eq!(sa.len(), sb.len(), "the same branches");
        for (x, y) in sa.iter().zip(&sb) {
            assert!((x - y).amax() < 1e-9, "{x} vs {y}");
        }
        let mapped = (ron.reachable_tool_pose(&target.iso).expect("maps"), urdf.reachable_tool_pose(&target.iso).expect("maps"));
        assert!(mapped.0.rotation.angle_to(&mapped.1.rotation) < 1e-12);
    }
    // A chain without the layout (a joint axis along x) has none.
    let text = std::fs::read_to_string(preset_dir().join("robot.urdf")).expect("read");
    let tilted = text.replacen("<axis xyz=\"0.0 0.0 1.0\"/>", "<axis xyz=\"1.0 0.0 0.0\"/>", 2);
    let other = SerialRobot::from_chain(parse_urdf(&tilted, "tilted.urdf", None).expect("parses"), ModelSource::Code).expect("valid");
    assert!(other.five_dof_arm().is_none());
}

#[test]
fn robot_folders_and_urdfs_become_data_providers() {
    use rpar_robot_serial::discover::discover;
    let dir = std::env::temp_dir().join(format!("rpar-discover-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (a, b) = (dir.join("a"), dir.join("b"));
    std::fs::create_dir_all(a.join("ur5-copy")).expect("dir");
    std::fs::create_dir_all(&b).expect("dir");
    let ur5 = rpar_robot_serial::plugin::repo_assets_root().join("robots/ur5/robot.urdf");
    std::fs::copy(&ur5, a.join("ur5-copy/robot.urdf")).expect("copy");
    std::fs::copy(&ur5, a.join("arm.urdf")).expect("copy");
    std::fs::copy(&ur5, b.join("arm.urdf")).expect("copy");
    std::fs::write(a.join("notes.txt"), "not a robot").expect("txt");
    std::fs::create_dir_all(a.join("empty")).expect("dir");
    let (found, shadowed) = discover(&[a.clone(), b.clone(), dir.join("missing")]);
    let names: Vec<&str> = found.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["arm", "ur5-copy"]);
    assert_eq!(shadowed.len(), 1);
    assert_eq!((shadowed[0].file.clone(), shadowed[0].by.clone()), (b.join("arm.urdf"), a.join("arm.urdf")));
    // Through the plugin: the shipped UR5 is `robot/ur5`, from its file.
    let registry = {
        let mut r = rpar_sdk::Registry::new();
        r.add_plugin(&rpar_robot_serial::RobotSerialPlugin::new(rpar_robot_serial::plugin::repo_assets_root())).expect("registers");
        r
    };
    let info = registry.info("robot/ur5").expect("robot/ur5 registered");
    assert!(matches!(&info.origin, rpar_sdk::Origin::Data { path } if path.ends_with("robots/ur5/robot.ron")), "{:?}", info.origin);
    assert!(registry.info("robot/scorbot-er7").is_some_and(|i| matches!(i.origin, rpar_sdk::Origin::Builtin { .. })));
    let robot = registry.create::<rpar_sdk::registry::RobotKind>("robot/ur5", &Default::default()).expect("creates");
    assert_eq!(robot.dof(), 6);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_urdf_robot_file_adds_tip_locks_rotor_inertia_and_gains() {
    use rpar_robot_serial::urdf_robot_file::is_urdf_robot;
    use rpar_sdk::RobotModel;
    let ur5 = rpar_robot_serial::load_robot("ur5", &repo_assets_root()).expect("ur5");
    assert!(ur5.file().is_some_and(|f| f.ends_with("ur5/robot.ron")));
    assert_eq!(ur5.default_gains().expect("gains").kp.len(), 6);
    assert!(is_urdf_robot("// c\n/* d */ UrdfRobot(urdf: \"x\")") && !is_urdf_robot("DhRobotFile(name: \"UrdfRobot\")"));
    let dir = std::env::temp_dir().join(format!("rpar-urdf-robot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::copy(repo_assets_root().join("robots/ur5/robot.urdf"), dir.join("arm.urdf")).expect("copy");
    let write = |body: &str| std::fs::write(dir.join("robot.ron"), format!("UrdfRobot(urdf: \"arm.urdf\", {body})")).expect("write");
    write("locks: {\"wrist_3_joint\": 0.5}, rotor_inertia_kgm2: [0.5, 0.5, 0.5, 0.1, 0.1]");
    let r = rpar_robot_serial::load_robot(dir.to_str().expect("utf-8"), &repo_assets_root()).expect("loads");
    assert_eq!(r.dof(), 5);
    let m = r.mass_matrix(&[0.0; 5]).expect("M");
    let bare = rpar_robot_serial::SerialRobot::load_urdf_with(&dir.join("arm.urdf"), &rpar_robot_serial::urdf::UrdfOptions { locks: vec![("wrist_3_joint".into(), 0.5)], ..Default::default() }).expect("bare");
    let m0 = bare.mass_matrix(&[0.0; 5]).expect("M");
    assert!(((m[(0, 0)] - m0[(0, 0)]) - 0.5).abs() < 1e-12 && ((m[(4, 4)] - m0[(4, 4)]) - 0.1).abs() < 1e-12);
    write("rotor_inertia_kgm2: [0.5]");
    let e = rpar_robot_serial::load_robot(dir.to_str().expect("utf-8"), &repo_assets_root()).expect_err("wrong count").to_string();
    assert!(e.contains("rotor_inertia_kgm2") && e.contains("6 planned joints"), "{e}");
    write("tip: Some(\"nope\")");
    let e = rpar_robot_serial::load_robot(dir.to_str().expect("utf-8"), &repo_assets_root()).expect_err("bad tip").to_string();
    assert!(e.contains("nope"), "{e}");
    write("colour: 3");
    let e = rpar_robot_serial::load_robot(dir.to_str().expect("utf-8"), &repo_assets_root()).expect_err("unknown field").to_string();
    assert!(e.contains("robot.ron:1:") && e.contains("colour"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}
