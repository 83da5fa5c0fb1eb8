//! Kinematic trees: the planned chain chosen by its tip, every other branch
//! held at its locked (or mimicked) joint values with its mass counted,
//! continuous joints, and the errors that name what is wrong.

mod common;

use std::collections::HashMap;

use common::{panda_like, panda_like_text, random_q, rng};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rpar_robot_serial::ModelError;
use rpar_robot_serial::urdf::{UrdfOptions, parse_urdf_with, tree::CONTINUOUS_RANGE};
use rpar_sdk::RobotModel;

fn load(options: &UrdfOptions) -> Result<rpar_robot_serial::chain::Chain, ModelError> {
    parse_urdf_with(&panda_like_text(), "panda-like", None, options)
}

fn with_tip(tip: &str, locks: &[(&str, f64)]) -> UrdfOptions {
    UrdfOptions {
        tip: Some(tip.into()),
        locks: locks.iter().map(|(j, v)| ((*j).to_owned(), *v)).collect(),
        ..Default::default()
    }
}

fn message(e: ModelError) -> String {
    e.to_string()
}

#[test]
fn a_branching_tree_without_a_tip_lists_its_leaves() {
    let e = message(load(&UrdfOptions::default()).expect_err("the hand branches"));
    for leaf in ["panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"] {
        assert!(e.contains(leaf), "{e}");
    }
    assert!(e.contains("--tip"), "{e}");
}

#[test]
fn the_tip_selects_seven_arm_joints_and_the_tcp() {
    let chain = load(&with_tip("panda_hand_tcp", &[])).expect("loads");
    let names: Vec<&str> = chain.elements.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, (1..=7).map(|i| format!("panda_joint{i}")).collect::<Vec<_>>());
    // Flange = the tip: link8 (0.107 along z7), the hand turned −π/4, the tcp 0.1034 further.
    assert!((chain.flange.translation.vector - Vector3::new(0.0, 0.0, 0.107 + 0.1034)).norm() < 1e-12);
    assert!((chain.flange.rotation.angle() - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    assert_eq!(chain.tool, Isometry3::identity());
    // Every link's mass counts except the fixed base link's.
    let total: f64 = chain.elements.iter().map(|e| e.inertia.mass).sum();
    let expected = 4.97 + 0.6469 + 3.2286 + 3.5879 + 1.2259 + 1.6666 + 0.7355 + 0.73 + 2.0 * 0.015;
    assert!((total - expected).abs() < 1e-12, "{total} vs {expected}");
    // Tip at a link inside the arm: the chain stops there, the rest is carried.
    let short = load(&with_tip("panda_link4", &[])).expect("loads");
    assert_eq!(short.dof(), 4);
    assert!((short.elements[3].inertia.mass - (expected - 4.97 - 0.6469 - 3.2286)).abs() < 1e-12);
}

/// `T_root_link` of every link by walking the URDF itself (urdf-rs's data,
/// not the loader's chain), with joint values from `values` (missing: 0).
fn tree_fk(robot: &urdf_rs::Robot, values: &HashMap<String, f64>) -> HashMap<String, Isometry3<f64>> {
    let mut out = HashMap::new();
    let root = robot.links.iter().find(|l| !robot.joints.iter().any(|j| j.child.link == l.name)).expect("root");
    out.insert(root.name.clone(), Isometry3::identity());
    let mut changed = true;
    while changed {
        changed = false;
        for j in &robot.joints {
            if out.contains_key(&j.child.link) {
                continue;
            }
            let Some(parent) = out.get(&j.parent.link).copied() else { continue };
            let [x, y, z] = j.origin.xyz.0;
            let [r, p, w] = j.origin.rpy.0;
            let origin = Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, p, w));
            let v = values.get(&j.name).copied().unwrap_or(0.0);
            let axis = Unit::new_normalize(Vector3::from(j.axis.xyz.0));
            let motion = match j.joint_type {
                urdf_rs::JointType::Prismatic => Isometry3::from_parts(Translation3::from(axis.into_inner() * v), UnitQuaternion::identity()),
                urdf_rs::JointType::Fixed => Isometry3::identity(),
                _ => Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, v)),
            };
            out.insert(j.child.link.clone(), parent * origin * motion);
            changed = true;
        }
    }
    out
}

#[test]
fn locked_and_mimic_fingers_are_carried_where_the_urdf_puts_them() {
    // Independent check of mass placement: the potential energy −Σ m gᵀ p_c of
    // the model against the same sum over the URDF's links placed by tree_fk,
    // with finger 2 = 2·finger 1 + 0.001 (a <mimic> rule edited in).
    let text = panda_like_text().replace("<mimic joint=\"panda_finger_joint1\"/>", "<mimic joint=\"panda_finger_joint1\" multiplier=\"2\" offset=\"0.001\"/>");
    let robot = urdf_rs::read_from_string(&text).expect("urdf-rs");
    let options = with_tip("panda_hand_tcp", &[("panda_finger_joint1", 0.015)]);
    let chain = parse_urdf_with(&text, "panda-like", None, &options).expect("loads");
    let model = rpar_robot_serial::SerialRobot::from_chain(chain, rpar_robot_serial::ModelSource::Code).expect("valid");
    let mut g = rng(41);
    for _ in 0..50 {
        let q = random_q(&model, &mut g);
        let mut values: HashMap<String, f64> = (0..7).map(|i| (format!("panda_joint{}", i + 1), q[i])).collect();
        values.insert("panda_finger_joint1".into(), 0.015);
        values.insert("panda_finger_joint2".into(), 2.0 * 0.015 + 0.001);
        let frames = tree_fk(&robot, &values);
        let gravity = Vector3::new(0.0, 0.0, -9.81);
        let expected: f64 = robot
            .links
            .iter()
            .filter(|l| l.name != "panda_link0")
            .map(|l| {
                let [x, y, z] = l.inertial.origin.xyz.0;
                let c = frames[&l.name].transform_point(&nalgebra::Point3::new(x, y, z));
                -l.inertial.mass.value * gravity.dot(&c.coords)
            })
            .sum();
        let got = model.potential_energy(&q).expect("V");
        assert!((got - expected).abs() < 1e-10, "V = {got} vs {expected}");
        // The end-effector is the tcp link of the same walk.
        let ee = model.fk(&q).expect("fk").end_effector;
        let tcp = frames["panda_hand_tcp"];
        assert!((ee.translation.vector - tcp.translation.vector).norm() < 1e-12);
        assert!(ee.rotation.angle_to(&tcp.rotation) < 1e-12);
    }
    // Shapes of the fingers ride on the last body, moved by their held values.
    let finger_boxes = model.chain().geometry.iter().filter(|s| s.link == 7).count();
    assert_eq!(finger_boxes, 3, "hand box and two finger boxes on body 7");
}

#[test]
fn a_lock_on_an_arm_joint_takes_it_out_of_the_chain() {
    let chain = load(&with_tip("panda_hand_tcp", &[("panda_joint7", 0.5)])).expect("loads");
    assert_eq!(chain.dof(), 6);
    assert!(chain.elements.iter().all(|e| e.name != "panda_joint7"));
    // The flange now carries joint 7's rotation by 0.5 rad.
    let seven = load(&with_tip("panda_hand_tcp", &[])).expect("loads");
    let a = rpar_robot_serial::kinematics::end_effector(&chain, &[0.1, 0.2, 0.3, -1.0, 0.4, 1.5]);
    let b = rpar_robot_serial::kinematics::end_effector(&seven, &[0.1, 0.2, 0.3, -1.0, 0.4, 1.5, 0.5]);
    assert!((a.translation.vector - b.translation.vector).norm() < 1e-12 && a.rotation.angle_to(&b.rotation) < 1e-12);
}

#[test]
fn bad_tips_and_locks_are_errors_that_name_them() {
    let cases: [(UrdfOptions, &[&str]); 7] = [
        (with_tip("no_such_link", &[]), &["no_such_link", "leaves"]),
        (with_tip("panda_hand_tcp", &[("no_such_joint", 0.0)]), &["no_such_joint", "no joint"]),
        (with_tip("panda_hand_tcp", &[("panda_finger_joint1", 0.5)]), &["panda_finger_joint1", "outside", "0.04"]),
        (with_tip("panda_hand_tcp", &[("panda_finger_joint2", 0.01)]), &["panda_finger_joint2", "mimics"]),
        (with_tip("panda_hand_tcp", &[("panda_joint8", 0.0)]), &["panda_joint8", "Fixed"]),
        (with_tip("panda_rightfinger", &[]), &["panda_finger_joint2", "mimics", "planned chain"]),
        (with_tip("panda_leftfinger", &[]), &["panda_finger_joint2", "mimics the planned joint"]),
    ];
    for (options, needles) in cases {
        let e = message(load(&options).expect_err("refused"));
        for n in needles {
            assert!(e.contains(n), "{e:?} should mention {n:?}");
        }
    }
    // Without the <mimic>, a finger can be the tip: 8 joints, the last prismatic.
    let text = panda_like_text().replace("<mimic joint=\"panda_finger_joint1\"/>", "");
    let chain = parse_urdf_with(&text, "panda-like", None, &with_tip("panda_leftfinger", &[])).expect("loads");
    assert_eq!(chain.dof(), 8);
    assert_eq!(chain.elements[7].kind, rpar_robot_serial::chain::JointKind::Prismatic);
}

#[test]
fn continuous_joints_get_two_turns_each_way() {
    let text = panda_like_text().replacen("<joint name=\"panda_joint7\" type=\"revolute\">", "<joint name=\"panda_joint7\" type=\"continuous\">", 1);
    let chain = parse_urdf_with(&text, "panda-like", None, &with_tip("panda_hand_tcp", &[])).expect("loads");
    let l = chain.limits.joints()[6];
    assert_eq!((l.position_min, l.position_max), (-CONTINUOUS_RANGE, CONTINUOUS_RANGE));
    assert!((CONTINUOUS_RANGE - 4.0 * std::f64::consts::PI).abs() < 1e-15);
}

#[test]
fn the_panda_like_arm_loads_through_the_provider_options() {
    let r = panda_like(0.04);
    assert_eq!(r.dof(), 7);
    let options = UrdfOptions::from_options(|k| match k {
        "tip" => Some("panda_hand_tcp"),
        "lock" => Some("panda_finger_joint1=0.01; panda_joint7=0"),
        _ => None,
    })
    .expect("options");
    assert_eq!(options.locks, vec![("panda_finger_joint1".to_owned(), 0.01), ("panda_joint7".to_owned(), 0.0)]);
    let e = UrdfOptions::from_options(|k| (k == "lock").then_some("panda_joint7")).expect_err("no value");
    assert!(e.contains("JOINT=VALUE"), "{e}");
}
