//! The `rpar` binary end to end: version, plugin listing, argument errors,
//! and a real window rendered to a PNG when a display is available.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::read_png;

fn rpar() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rpar"))
}

#[test]
fn version_is_printed() {
    let out = rpar().arg("--version").output().expect("run rpar");
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        format!("rpar {}", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn plugins_lists_every_kind() {
    let out = rpar().arg("plugins").output().expect("run rpar");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    for kind in ["tracker", "mode", "interp", "robot", "optimizer"] {
        assert!(text.lines().any(|l| l.starts_with(kind)), "{kind} missing:\n{text}");
    }

    let out = rpar().args(["plugins", "--json"]).output().expect("run rpar");
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(v["rpar_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(v["kinds"].as_array().map(Vec::len), Some(5));
}

#[test]
fn bad_arguments_fail_with_a_message() {
    let out = rpar().arg("no-such-command").output().expect("run rpar");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such-command"));

    let out = rpar().args(["edit", "--use", "scorbot"]).output().expect("run rpar");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected kind/name"));
}

/// Opens the real editor window and checks its screenshot: right size, the
/// dark background, and grid and axis lines drawn on it. Needs a display
/// (the Makefile runs the suite under Xvfb); skipped without one unless
/// `RPAR_REQUIRE_DISPLAY=1`.
#[test]
fn edit_renders_the_viewport() {
    if std::env::var_os("DISPLAY").is_none() {
        assert!(
            std::env::var_os("RPAR_REQUIRE_DISPLAY").is_none(),
            "RPAR_REQUIRE_DISPLAY is set but there is no DISPLAY"
        );
        eprintln!("skipped: no DISPLAY (run under xvfb-run to render)");
        return;
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let png = dir.join("edit-viewport.png");
    let _ = std::fs::remove_file(&png);
    let out = rpar()
        .args(["edit", "--virtual-probe", "--size", "640x400", "--screenshot-frame", "20", "--screenshot"])
        .arg(&png)
        .env("RPAR_LAYOUT_FILE", dir.join("layout-viewport.ron"))
        .env("RPAR_AUTOSAVE_DIR", dir.join("autosave"))
        .output()
        .expect("run rpar");
    assert!(
        out.status.success(),
        "rpar edit failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (width, height, pixels) = read_png(&png);
    assert_eq!((width, height), (640, 400));
    // Background (clear colour ≈ sRGB 28,31,36) covers most of the view…
    let dark = pixels.iter().filter(|p| p[0] < 60 && p[1] < 60 && p[2] < 60).count();
    assert!(dark > pixels.len() / 2, "background not dominant: {dark} of {}", pixels.len());
    // …the grey grid is drawn…
    let grey = pixels
        .iter()
        .filter(|p| p[0] > 70 && p[0].abs_diff(p[1]) < 12 && p[1].abs_diff(p[2]) < 12)
        .count();
    assert!(grey > 500, "no grid visible ({grey} grey pixels)");
    // …and the red x-axis arrow.
    let red = pixels.iter().filter(|p| p[0] > 150 && p[1] < 90 && p[2] < 90).count();
    assert!(red > 30, "no red axis visible ({red} red pixels)");
}

/// The default run in AR: the synthetic stereo camera's left image is the
/// background and the base marker drawn at the robot's base origin lands
/// within 2 px of K·T_C_B·0 of the demo registration (issue 10).
#[cfg(feature = "tracker-markercube")]
#[test]
fn ar_view_overlays_the_base_within_two_pixels() {
    ar_base_marker(true);
}

/// With the panels shown the AR view letterboxes into the part of the window
/// the docked column (440 px at the right) and the status bar (24 px) leave:
/// the base lands where the registration puts it in that area, which keeps
/// ≥ 60 % of a 1280×800 window.
#[test]
fn ar_view_keeps_its_registration_beside_the_docked_panels() {
    ar_base_marker(false);
}

fn ar_base_marker(hide_panels: bool) {
    if std::env::var_os("DISPLAY").is_none() {
        assert!(std::env::var_os("RPAR_REQUIRE_DISPLAY").is_none(), "RPAR_REQUIRE_DISPLAY is set but there is no DISPLAY");
        eprintln!("skipped: no DISPLAY (run under xvfb-run to render)");
        return;
    }
    let assets = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tracking"));
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let png = dir.join(if hide_panels { "edit-ar.png" } else { "edit-ar-panels.png" });
    let _ = std::fs::remove_file(&png);
    let mut cmd = rpar();
    // No task: the case study's obstacle stands between the camera and
    // the base; the test is about where the base lands.
    let (win_w, win_h) = if hide_panels { (1024.0, 768.0) } else { (1280.0, 800.0) };
    let size = format!("{win_w}x{win_h}");
    cmd.args(["edit", "--no-task", "--size", &size, "--screenshot-frame", "40", "--screenshot"]).arg(&png);
    if hide_panels {
        cmd.arg("--hide-panels");
    }
    // The default layout, whatever the user's saved one is.
    let layout = dir.join(if hide_panels { "layout-hidden.ron" } else { "layout-panels.ron" });
    let _ = std::fs::remove_file(&layout);
    let out = cmd
        .env("RPAR_LAYOUT_FILE", &layout)
        .env("RPAR_AUTOSAVE_DIR", dir.join("autosave"))
        .output()
        .expect("run rpar");
    assert!(out.status.success(), "rpar edit failed: {}", String::from_utf8_lossy(&out.stderr));
    let (w, h, pixels) = read_png(&png);
    assert_eq!((f64::from(w), f64::from(h)), (win_w, win_h));
    // Expected: the base origin through the demo registration and the rig's left K.
    let reg = rpar_tracker_markercube::registration::Registration::load(&assets.join("registration-demo.json")).expect("registration");
    let k = rpar_tracker_markercube::StereoRig::bumblebee2_like().left.matrix();
    let p = reg.t_c_b.iso * nalgebra::Point3::origin();
    let (u, v) = (k[(0, 0)] * p.x / p.z + k[(0, 2)], k[(1, 1)] * p.y / p.z + k[(1, 2)]);
    // The AR view: the 1024×768 image letterboxed into the window, or into
    // the part left of the dock and above the status bar.
    let (free_w, free_h): (f64, f64) = if hide_panels { (win_w, win_h) } else { (win_w - 440.0, win_h - 24.0) };
    if !hide_panels {
        assert!(free_w * free_h >= 0.6 * win_w * win_h, "the view keeps {:.1} % of the window", 100.0 * free_w * free_h / (win_w * win_h));
    }
    let scale: f64 = (free_w / 1024.0).min(free_h / 768.0);
    let (ox, oy) = (((free_w - (1024.0 * scale).round()) / 2.0).floor(), ((free_h - (768.0 * scale).round()) / 2.0).floor());
    let (u, v) = (ox + scale * u, oy + scale * v);
    // The marker colour (sRGB 255, 0, 128) appears nowhere else.
    let marker: Vec<(f64, f64)> = pixels
        .iter()
        .enumerate()
        .filter(|(_, p)| p[0] > 200 && p[1] < 70 && (80..=180).contains(&p[2]))
        .map(|(i, _)| ((i % w as usize) as f64, (i / w as usize) as f64))
        .collect();
    // Antialiased edges where a red and a blue line meet can take the same
    // colour: keep the pixels near the median of all matches (the cross).
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    assert!(!marker.is_empty(), "base marker not visible");
    let (mu, mv) = (median(marker.iter().map(|p| p.0).collect()), median(marker.iter().map(|p| p.1).collect()));
    let marker: Vec<(f64, f64)> = marker.into_iter().filter(|p| (p.0 - mu).abs() <= 25.0 && (p.1 - mv).abs() <= 25.0).collect();
    assert!(marker.len() > 20, "base marker not visible ({} pixels)", marker.len());
    let n = marker.len() as f64;
    let (cu, cv) = marker.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let err = ((cu - u).powi(2) + (cv - v).powi(2)).sqrt();
    eprintln!("base marker at ({cu:.2}, {cv:.2}), projected base at ({u:.2}, {v:.2}): {err:.2} px");
    assert!(err <= 2.0, "base marker at ({cu:.2}, {cv:.2}), projected base at ({u:.2}, {v:.2}): {err:.2} px");
    // The camera image is the background of its letterbox: not the plain clear colour.
    let (iw, ih) = ((1024.0 * scale).round(), (768.0 * scale).round());
    let inside = |i: usize| {
        let (x, y) = ((i % w as usize) as f64, (i / w as usize) as f64);
        x >= ox && x < ox + iw && y >= oy && y < oy + ih
    };
    let background = pixels.iter().enumerate().filter(|(i, p)| inside(*i) && p[0] == 28 && p[1] == 31 && p[2] == 36).count();
    assert!((background as f64) < 0.1 * iw * ih, "the camera image is not shown ({background} clear-colour pixels)");
}

#[cfg(feature = "robot-serial")]
mod robot {
    use super::rpar;

    fn json(args: &[&str]) -> serde_json::Value {
        let out = rpar().args(args).output().expect("run rpar");
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).expect("JSON output")
    }

    #[test]
    fn the_scorbot_preset_is_registered_as_default_robot() {
        let v = json(&["plugins", "--json"]);
        let robot = v["kinds"]
            .as_array()
            .and_then(|ks| ks.iter().find(|k| k["kind"] == "robot"))
            .expect("robot kind");
        assert_eq!(robot["default"], "robot/scorbot-er7");
    }

    /// A URDF tree from a package folder: `--package`, `--tip` and `--lock`
    /// reach the robot provider; without a tip the leaves are listed; the
    /// shipped UR5 is a data provider.
    #[test]
    fn tree_flags_choose_the_chain() {
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-panda");
        let _ = std::fs::remove_dir_all(&dir);
        let desc = dir.join("robots/panda_description");
        std::fs::create_dir_all(desc.join("meshes/collision")).expect("dirs");
        let stl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n";
        for link in ["link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7"] {
            std::fs::write(desc.join(format!("meshes/collision/{link}.stl")), stl).expect("stl");
        }
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../plugins/robot-serial/tests/data/panda-like.urdf");
        let package = format!("example-robot-data={}", dir.display());
        let info = json(&["robot", "info", urdf, "--package", &package, "--tip", "panda_hand_tcp", "--lock", "panda_finger_joint1=0.02"]);
        assert_eq!(info["dof"].as_u64(), Some(7));
        assert_eq!(info["shapes"].as_u64(), Some(11), "8 collision meshes, the hand's and the fingers' boxes");
        // The COLLADA visuals are not in the folder: warnings, placeholders.
        let warnings = info["warnings"].as_array().expect("warnings");
        assert_eq!(warnings.len(), 9, "{warnings:?}");
        assert!(warnings[0].as_str().is_some_and(|w| w.contains("link0.dae") && w.contains("placeholder")), "{warnings:?}");
        let out = rpar().args(["robot", "info", urdf, "--package", &package]).output().expect("run rpar");
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("panda_hand_tcp") && err.contains("--tip"), "{err}");
        let out = rpar().args(["robot", "info", urdf, "--package", &package, "--tip", "panda_hand_tcp", "--lock", "panda_finger_joint1=1"]).output().expect("run rpar");
        assert!(String::from_utf8_lossy(&out.stderr).contains("outside the joint's range"), "{}", String::from_utf8_lossy(&out.stderr));
        let ur5 = json(&["robot", "info", "ur5"]);
        assert_eq!((ur5["dof"].as_u64(), ur5["source"].as_str()), (Some(6), Some("urdf")));
        let plugins = json(&["plugins", "--json"]);
        let text = plugins.to_string();
        assert!(text.contains("robot/ur5") && text.contains("robots/ur5/robot.ron"), "{text}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn info_fk_and_ik_agree() {
        let info = json(&["robot", "info", "scorbot-er7"]);
        assert_eq!(info["dof"], 5);
        let q = "0.3,-0.2,0.5,-0.4,0.7";
        let fk = json(&["robot", "fk", "scorbot-er7", "--q", q]);
        let ee = &fk["end_effector"];
        let pose: Vec<String> = ee["position"]
            .as_array()
            .into_iter()
            .chain(ee["quaternion"].as_array())
            .flatten()
            .map(|v| format!("{}", v.as_f64().expect("number")))
            .collect();
        assert_eq!(pose.len(), 7);
        let ik = json(&["robot", "ik", "scorbot-er7", "--pose", &pose.join(","), "--seed", q]);
        let first: Vec<f64> = ik["solutions"][0]
            .as_array()
            .expect("a solution")
            .iter()
            .map(|v| v.as_f64().expect("number"))
            .collect();
        let expected = [0.3, -0.2, 0.5, -0.4, 0.7];
        for (a, b) in first.iter().zip(expected) {
            assert!((a - b).abs() < 1e-9, "ik {first:?} vs {expected:?}");
        }
    }

    #[test]
    fn dynamics_reproduces_accelerations() {
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
        let states = dir.join("states.json");
        std::fs::write(
            &states,
            r#"[{"q":[0,0.1,0.2,0.3,0.4],"qd":[0.1,-0.2,0.3,0.1,0],"qdd":[1,0.5,-0.5,0.2,0.1]}]"#,
        )
        .expect("write states");
        let out = json(&["robot", "dynamics", "scorbot-er7", "--states", states.to_str().expect("utf-8")]);
        let row = &out[0];
        assert_eq!(row["M"].as_array().map(Vec::len), Some(5));
        let qdd: Vec<f64> = row["qdd_fd"].as_array().expect("qdd_fd").iter().filter_map(|v| v.as_f64()).collect();
        for (a, b) in qdd.iter().zip([1.0, 0.5, -0.5, 0.2, 0.1]) {
            assert!((a - b).abs() < 1e-9, "{qdd:?}");
        }
    }

    #[test]
    fn bad_robot_input_fails_with_a_message() {
        let out = rpar().args(["robot", "info", "no-such-robot"]).output().expect("run rpar");
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("no-such-robot") && err.contains("scorbot-er7"), "{err}");

        let out = rpar().args(["robot", "ik", "scorbot-er7", "--pose", "5,5,5,1,0,0,0"]).output().expect("run rpar");
        assert_eq!(out.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&out.stderr).starts_with("rpar robot: ik:"));
    }
}

#[cfg(feature = "optim-logbarrier")]
mod topp {
    use super::rpar;

    /// A joint path file for the Scorbot: base and wrist turn while the arm
    /// stays near vertical (where 10 N·m can hold it against gravity).
    fn path_file(name: &str) -> std::path::PathBuf {
        let n = 50;
        let q0 = [-0.6, -1.45, -0.1, 0.0, -1.0];
        let q1 = [0.8, -1.6, 0.1, 0.3, 1.2];
        let rows = 2 * n + 1;
        let s: Vec<f64> = (0..rows).map(|k| k as f64 / (2 * n) as f64).collect();
        let q: Vec<Vec<f64>> = s.iter().map(|s| (0..5).map(|j| q0[j] + s * (q1[j] - q0[j])).collect()).collect();
        let dq: Vec<Vec<f64>> = vec![(0..5).map(|j| q1[j] - q0[j]).collect(); rows];
        let ddq = vec![vec![0.0; 5]; rows];
        let file = serde_json::json!({"ndof": 5, "N": n, "s": s, "q": q, "dq": dq, "ddq": ddq});
        let path = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
        std::fs::write(&path, file.to_string()).expect("write path file");
        path
    }

    #[test]
    fn topp_reports_a_certified_duration_and_a_ladder() {
        let path = path_file("topp-path.json");
        let p = path.to_str().expect("utf-8");
        let out = rpar()
            .args(["topp", "--robot", "scorbot-er7", "--path", p, "--kappa-tau", "0.01", "--kappa-v", "0.04", "--json"])
            .output()
            .expect("run rpar");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let duration = v["duration"].as_f64().expect("duration");
        let lower = v["lower_bound"].as_f64().expect("lower bound");
        assert!(duration.is_finite() && duration > 0.0);
        assert!(lower <= duration && lower > 0.0, "lower bound {lower} vs {duration}");
        assert_eq!(v["b"].as_array().map(Vec::len), Some(51));
        assert_eq!(v["tau"].as_array().map(Vec::len), Some(50));

        let out = rpar()
            .args(["topp", "--robot", "scorbot-er7", "--path", p, "--ladder", "--json"])
            .output()
            .expect("run rpar");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        assert_eq!(v.as_array().map(Vec::len), Some(20));

        // --repeat K: K more whole calls in the process, median and minimum.
        let out = rpar().args(["topp", "--robot", "scorbot-er7", "--path", p, "--repeat", "9", "--json"]).output().expect("run rpar");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let (median, min) = (v["repeat"]["median_us"].as_f64().expect("median"), v["repeat"]["min_us"].as_f64().expect("min"));
        assert_eq!(v["repeat"]["calls"], 9);
        assert!(min > 0.0 && min <= median, "{min} {median}");
        let text = rpar().args(["topp", "--robot", "scorbot-er7", "--path", p, "--repeat", "3"]).output().expect("run rpar");
        assert!(String::from_utf8_lossy(&text.stdout).contains("median_us  min_us (of 3 calls)"));
    }

    #[test]
    fn a_malformed_path_file_is_reported_with_its_location() {
        let path = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bad-path.json");
        std::fs::write(&path, "{\"ndof\": 5,\n \"N\": oops}").expect("write");
        let out = rpar()
            .args(["topp", "--robot", "scorbot-er7", "--path", path.to_str().expect("utf-8")])
            .output()
            .expect("run rpar");
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("bad-path.json") && err.contains("line 2"), "{err}");
    }
}

#[cfg(feature = "robot-serial")]
mod pipeline {
    use super::rpar;

    /// `rpar plan` swaps providers by id; unknown ids and options without a
    /// provider are refused before anything runs.
    #[test]
    fn plan_takes_providers_by_id() {
        let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("plan-case1-linear");
        let _ = std::fs::remove_dir_all(&out);
        let task = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tasks/case1-pick-and-place.ron");
        let run = rpar().args(["plan", task, "--use", "optimizer/reachability", "--out"]).arg(&out).output().expect("run rpar");
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).expect("report.json")).expect("JSON");
        assert_eq!(report["providers"][3], "optimizer/reachability");
        let run = rpar().args(["plan", task, "--use", "interp/nope", "--out"]).arg(&out).output().expect("run rpar");
        assert_eq!(run.status.code(), Some(1));
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(err.contains("interp/nope") && err.contains("interp/clamped-cubic"), "{err}");
        let run = rpar().args(["plan", task, "--option", "robot:path=x.urdf", "--out"]).arg(&out).output().expect("run rpar");
        assert_eq!(run.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&run.stderr).contains("--use robot/ID"));
        // A description file goes to the robot provider that loads files.
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/robots/scorbot-er7/robot.urdf");
        let run = rpar().args(["robot", "info", urdf]).output().expect("run rpar");
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let info: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
        assert_eq!((info["source"].as_str(), info["dof"].as_u64()), (Some("urdf"), Some(5)));
        let run = rpar().args(["robot", "info", "robot/nope"]).output().expect("run rpar");
        assert!(String::from_utf8_lossy(&run.stderr).contains("robot/scorbot-er7"), "the known robots are listed");
    }

    /// `rpar plan assets/tasks/TASK --out TMP/OUT`, which must succeed with
    /// its checks passed: the output folder and its report.json.
    fn plan_shipped_task(task: &str, out: &str) -> (std::path::PathBuf, serde_json::Value) {
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(out);
        let _ = std::fs::remove_dir_all(&dir);
        let task = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/tasks").join(task);
        let run = rpar().arg("plan").arg(&task).arg("--out").arg(&dir).output().expect("run rpar");
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        assert!(String::from_utf8_lossy(&run.stdout).contains("checks passed"));
        let report = serde_json::from_slice(&std::fs::read(dir.join("report.json")).expect("report.json")).expect("JSON");
        (dir, report)
    }

    /// The shipped 6-axis task end to end: the UR5 from its URDF (robot/ur5,
    /// found as data), numerical IK, TOPP with the URDF's limits, simulation
    /// with the robot folder's gains, a URScript program.
    #[test]
    fn plan_the_ur5_task_to_urscript() {
        let (out, report) = plan_shipped_task("ur5-pick-and-place.ron", "plan-ur5");
        assert_eq!(report["providers"][0], "robot/ur5");
        assert_eq!(report["checks"]["passed"], true);
        let duration = report["duration_s"].as_f64().expect("duration");
        assert!(duration > 0.1 && duration < 10.0, "{duration}");
        // Its one completing setting carries the gripper out of the CFV (the
        // planned path keeps < 1 mm of margin): the report says so, by link,
        // time and depth, and the loop says no setting executes collision-free.
        let execution = &report["execution"];
        assert_eq!(execution["collision_free"], false, "{execution}");
        let issue = &execution["issues"][0];
        assert_eq!(issue["reason"], "OutsideVolume");
        assert_eq!(issue["link"], 6);
        assert!(issue["depth_mm"].as_f64().is_some_and(|d| d > 1.0), "{issue}");
        assert!(execution["planned_volume_margin_mm"].as_f64().is_some_and(|m| m > 0.0));
        assert!(report["tuning"]["result"].as_str().is_some_and(|r| r.contains("no setting of the ladder executes collision-free")), "{}", report["tuning"]["result"]);
        // The limits TOPP used are the URDF's: no joint faster than 3.15 rad/s.
        assert!(report["max_joint_speed"].as_f64().expect("speed") <= 3.15 * (1.0 + 1e-6));
        let script = std::fs::read_to_string(out.join("program.script")).expect("URScript");
        assert!(script.contains("def rpar_trajectory():") && script.contains("servoj(["), "{}", &script[..script.len().min(400)]);
        let first = script.lines().find(|l| l.trim_start().starts_with("servoj(")).expect("a servoj line");
        assert_eq!(first.split('[').nth(1).and_then(|r| r.split(']').next()).map(|q| q.split(',').count()), Some(6));
    }

    #[test]
    fn plan_then_export_case_one() {
        let (out, report) = plan_shipped_task("case1-pick-and-place.ron", "plan-case1");
        assert_eq!(report["checks"]["passed"], true);
        assert!(report["duration_s"].as_f64().is_some_and(|d| d > 0.0));

        let program = out.join("exported.acl");
        let export = |allow: bool| {
            let mut cmd = rpar();
            cmd.args(["export", "--robot", "scorbot-er7", "--format", "acl", "--trajectory"]).arg(out.join("trajectory.json")).arg("--out").arg(&program);
            if allow {
                cmd.arg("--allow-placeholder-calibration");
            }
            cmd.output().expect("run rpar")
        };
        // The shipped encoder calibration is a placeholder: refused, nothing written, the way out named.
        let run = export(false);
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success() && err.contains("acl-calibration.ron") && err.contains("--allow-placeholder-calibration"), "{err}");
        assert!(!program.exists());
        let run = export(true);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let text = std::fs::read_to_string(&program).expect("program written");
        assert!(text.contains("DIMP") && text.contains("MOVES") && text.contains("PLACEHOLDER ENCODER CALIBRATION"), "{text}");
    }

    #[test]
    fn export_rejects_an_unknown_format_and_writes_nothing() {
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
        let traj = dir.join("tiny-trajectory.json");
        std::fs::write(
            &traj,
            r#"{"format":"rpar.time-sampled","version":1,"robot":"scorbot-er7","period_s":0.01,"header":[],"q":[[0,0,0,0,0],[0.001,0,0,0,0]],"qd":[[0,0,0,0,0],[0,0,0,0,0]]}"#,
        )
        .expect("write");
        let program = dir.join("never-written.prg");
        let _ = std::fs::remove_file(&program);
        let run = rpar()
            .args(["export", "--robot", "scorbot-er7", "--format", "cobol", "--trajectory"])
            .arg(&traj)
            .arg("--out")
            .arg(&program)
            .output()
            .expect("run rpar");
        assert_eq!(run.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&run.stderr).contains("acl"), "available formats listed");
        assert!(!program.exists());
    }
}

#[cfg(feature = "tracker-markercube")]
mod track {
    use super::rpar;

    /// `rpar track` runs the registered tracker by id on folders of rendered
    /// pairs: one raw measurement per pair, the tip where the renderer put it.
    #[test]
    fn track_measures_rendered_pairs_through_the_registry() {
        use rpar_tracker_markercube::sources::write_image;
        use rpar_tracker_markercube::synthetic::{RenderOptions, SequenceConfig, SyntheticSequence};
        use rpar_tracker_markercube::{CubeModel, StereoRig};
        let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tracking");
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("track-rendered");
        let _ = std::fs::remove_dir_all(&dir);
        let (ld, rd) = (dir.join("left"), dir.join("right"));
        std::fs::create_dir_all(&ld).expect("dir");
        std::fs::create_dir_all(&rd).expect("dir");
        let rig = StereoRig::load(std::path::Path::new(&format!("{assets}/stereo-synthetic.yaml"))).expect("rig");
        let cube = CubeModel::load(std::path::Path::new(&format!("{assets}/cube-default.json"))).expect("cube");
        let mut seq = SyntheticSequence::new(rig, cube.clone(), RenderOptions::default(), SequenceConfig { frames: 6, ..Default::default() }).expect("sequence");
        let mut truth = Vec::new();
        for i in 0..6 {
            let f = seq.frame(i).expect("render");
            write_image(&ld.join(format!("{i:02}.png")), &f.left).expect("write");
            write_image(&rd.join(format!("{i:02}.png")), &f.right).expect("write");
            truth.push(f.stereo_visible().then(|| f.truth.map(|t| cube.tip_pose(&t).translation.vector)).flatten());
        }
        let calib = format!("{assets}/stereo-synthetic.yaml");
        let cube_file = format!("{assets}/cube-default.json");
        let run = rpar()
            .args(["track", "--use", "tracker/stereo-marker-cube", "--calib", &calib, "--cube", &cube_file, "--left-dir"])
            .arg(&ld)
            .arg("--right-dir")
            .arg(&rd)
            .output()
            .expect("run rpar");
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let text = String::from_utf8_lossy(&run.stdout);
        let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect();
        assert_eq!(lines.len(), 6, "one line per pair:\n{text}");
        // The tracker's own accuracy criterion (tests/accuracy.rs): tip RMS ≤ 3 mm.
        let (mut checked, mut sq) = (0, 0.0);
        for (v, t) in lines.iter().zip(&truth) {
            let Some(t) = t else { continue };
            assert_eq!(v["found"], true, "{v}");
            assert!(!v["markers"].as_array().expect("markers").is_empty());
            let tip: Vec<f64> = v["tip"].as_array().expect("tip").iter().map(|x| x.as_f64().expect("number")).collect();
            let err = ((tip[0] - t.x).powi(2) + (tip[1] - t.y).powi(2) + (tip[2] - t.z).powi(2)).sqrt();
            assert!(err < 1e-2, "tip {err} m from the rendered one");
            sq += err * err;
            checked += 1;
        }
        assert!(checked >= 3, "{checked} pairs with the cube in both views");
        let rms_mm = (sq / checked as f64).sqrt() * 1e3;
        assert!(rms_mm <= 3.0, "tip RMS {rms_mm:.2} mm");
        let run = rpar().args(["track", "--use", "tracker/virtual", "--left-dir"]).arg(&ld).arg("--right-dir").arg(&rd).output().expect("run rpar");
        assert_eq!(run.status.code(), Some(1), "a tracker without image sources refuses the option");
    }

    #[test]
    fn track_reports_not_found_on_a_blank_pair_and_names_missing_files() {
        let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tracking");
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
        // A blank 1024x768 grey PGM pair (no markers) in the rig's size.
        let mut pgm = b"P5\n1024 768\n255\n".to_vec();
        pgm.extend(std::iter::repeat_n(128u8, 1024 * 768));
        let (l, r) = (dir.join("blank-l.pgm"), dir.join("blank-r.pgm"));
        std::fs::write(&l, &pgm).expect("write");
        std::fs::write(&r, &pgm).expect("write");
        let calib = format!("{assets}/stereo-synthetic.yaml");
        let cube = format!("{assets}/cube-default.json");
        let run = rpar()
            .args(["track", "--calib", &calib, "--cube", &cube, "--json", "--left"])
            .arg(&l)
            .arg("--right")
            .arg(&r)
            .output()
            .expect("run rpar");
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
        assert_eq!(v["found"], false);

        let run = rpar()
            .args(["track", "--calib", &calib, "--cube", &cube, "--left", "/nonexistent/l.png", "--right"])
            .arg(&r)
            .output()
            .expect("run rpar");
        assert_eq!(run.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&run.stderr).contains("/nonexistent/l.png"));
    }
}

#[cfg(feature = "tracker-markercube")]
mod calibrate {
    use super::rpar;
    use rpar_tracker_markercube::StereoRig;
    use rpar_tracker_markercube::charuco::{BoardRenderOptions, CharucoBoardSpec, CharucoRenderer};
    use rpar_tracker_markercube::sources::write_image;

    /// Renders ChArUco pairs of a known rig, calibrates them with
    /// `rpar calibrate`, and compares the written YAML with the truth.
    #[test]
    fn calibrate_recovers_a_rendered_rig_and_writes_the_yaml() {
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("calibrate-cli");
        let _ = std::fs::remove_dir_all(&dir);
        let (ld, rd) = (dir.join("left"), dir.join("right"));
        std::fs::create_dir_all(&ld).unwrap();
        std::fs::create_dir_all(&rd).unwrap();
        let truth = StereoRig::bumblebee2_like();
        let board = CharucoBoardSpec::from_cli("7x5", 40.0, 30.0, "DICT_4X4_50").unwrap();
        let renderer = CharucoRenderer::new(truth.clone(), &board, 64).unwrap();
        for (i, pose) in renderer.calibration_poses(0.12).iter().take(12).enumerate() {
            let [l, r] = renderer.render(pose, &BoardRenderOptions::default(), 7 + i as u64).unwrap();
            write_image(&ld.join(format!("{i:02}.png")), &l).unwrap();
            write_image(&rd.join(format!("{i:02}.png")), &r).unwrap();
        }
        let out = dir.join("stereo.yaml");
        let run = rpar().arg("calibrate").arg("--left-dir").arg(&ld).arg("--right-dir").arg(&rd).arg("--out").arg(&out).arg("--json").output().unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
        assert_eq!(v["pairs_used"], 12, "{v}");
        assert!(v["rms_px"].as_f64().unwrap() < 0.5, "{v}");
        let rig = StereoRig::load(&out).unwrap();
        let (k, k0) = (rig.left.matrix(), truth.left.matrix());
        assert!((k - k0).abs().max() < 1.5, "K1 within 1.5 px: {k} vs {k0}");
        assert!((rig.t - truth.t).norm() < 2e-3, "baseline within 2 mm: {:?} vs {:?}", rig.t, truth.t);

        // Empty folders: an error that names the problem, no file.
        let empty = dir.join("empty");
        std::fs::create_dir_all(&empty).unwrap();
        let out2 = dir.join("never.yaml");
        let run = rpar().arg("calibrate").arg("--left-dir").arg(&empty).arg("--right-dir").arg(&empty).arg("--out").arg(&out2).output().unwrap();
        assert_eq!(run.status.code(), Some(1));
        assert!(!String::from_utf8_lossy(&run.stderr).is_empty());
        assert!(!out2.exists());

        // The printable board.
        let png = dir.join("board.png");
        let run = rpar().args(["calibrate", "--board-png"]).arg(&png).output().unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    }
}

mod study {
    use super::rpar;
    use rpar_study::{Event, Operation, Outcome, Questionnaire, StudyTask, TrialLog};

    fn trial(dir: &std::path::Path, participant: &str, task: StudyTask, condition: u32, seconds: f64) {
        let mut log = TrialLog::create(&dir.join(format!("{participant}_{}_{condition}.jsonl", task.slug()))).expect("log");
        log.append(0.0, Event::TrialStart { participant: participant.into(), profile: format!("c{condition}"), profile_hash: "h".into(), study_task: task, condition, task: "t.ron".into() }).expect("start");
        log.append(1.0, Event::Operation { operation: Operation::CreatePoint, outcome: Outcome::Accepted }).expect("op");
        log.append(seconds, Event::Plan { passed: true, duration_s: Some(2.0), failures: vec![], collisions: 0 }).expect("plan");
        log.append(seconds, Event::Completed).expect("done");
        log.append(seconds, Event::TrialEnd { reason: "completed".into() }).expect("end");
        log.append(seconds + 10.0, Event::Questionnaire(Questionnaire { yes_no: [true, false, false], ratings: [1, 2, 3, 4, 5, 1, 2], comments: String::new() })).expect("q");
    }

    /// `rpar study report` on logs written here: the summary lines and the files.
    #[test]
    fn report_summarises_the_logs_of_a_folder() {
        let dir = std::env::temp_dir().join(format!("rpar-cli-study-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let logs = dir.join("logs");
        std::fs::create_dir_all(&logs).expect("dir");
        // Condition 1 takes 100 + 10k s, condition 2 60 + 5k s (k = 1, 2, 3).
        for k in 1..=3 {
            trial(&logs, &format!("P{k}"), StudyTask::PickAndPlace, 1, 100.0 + 10.0 * f64::from(k));
            trial(&logs, &format!("P{k}"), StudyTask::PickAndPlace, 2, 60.0 + 5.0 * f64::from(k));
        }
        let out = rpar().args(["study", "report"]).arg(&logs).arg("--out").arg(dir.join("report")).output().expect("runs");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
        assert!(text.contains("6 trials read"), "{text}");
        // Means 120 s and 70 s; SE of {110, 120, 130} is 10/√3 = 5.8, of {65, 70, 75} 2.9.
        assert!(text.contains("pick-and-place condition 1: 3 trials, 100 % completed, time to completion 120.0 ± 5.8 s"), "{text}");
        assert!(text.contains("pick-and-place condition 2: 3 trials, 100 % completed, time to completion 70.0 ± 2.9 s"), "{text}");
        assert!(text.contains("pick-and-place: 3 paired participants"), "{text}");
        for f in ["trials.csv", "summary.csv", "comparison.csv", "time_to_completion.svg"] {
            assert!(dir.join("report").join(f).is_file(), "{f} written");
        }
        let bad = rpar().args(["study", "report"]).arg(dir.join("missing")).arg("--out").arg(dir.join("r2")).output().expect("runs");
        assert!(!bad.status.success());
        assert!(String::from_utf8_lossy(&bad.stderr).contains("missing"), "names the folder");
    }

    #[test]
    fn run_refuses_a_name_as_participant_id_and_a_broken_profile() {
        let out = rpar().args(["study", "run", "--participant", "Jane Doe", "--profile", "assets/profiles/pick-and-place-condition-1-limited.ron"]).output().expect("runs");
        assert!(!out.status.success());
        assert!(String::from_utf8_lossy(&out.stderr).contains("anonymised code"), "{}", String::from_utf8_lossy(&out.stderr));
        let dir = std::env::temp_dir().join(format!("rpar-cli-study-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let bad = dir.join("bad.ron");
        std::fs::write(&bad, "StudyProfile(\n  name: \"x\",\n  study_task: Pick,\n)").expect("write");
        let out = rpar().args(["study", "run", "--participant", "P1", "--profile"]).arg(&bad).output().expect("runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert!(err.contains("bad.ron:3:"), "the error names file and line: {err}");
    }

    #[test]
    fn features_name_the_plugin_crates_of_a_profile() {
        let out = rpar().args(["study", "features", "assets/profiles/path-following-condition-1-limited.ron"]).current_dir(env!("CARGO_MANIFEST_DIR").to_owned() + "/..").output().expect("runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "interp-spline,mode-path-follow,optim-logbarrier,robot-serial,tracker-virtual");
    }
}
