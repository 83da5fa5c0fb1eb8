//! Third-party plugin libraries loaded at run time into the real `rpar`
//! binary and a headless editor session: the samples of `tests/third-party`
//! (built by `make test` before this suite, into the same target directory)
//! and its broken fixtures.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use bevy::prelude::*;
use nalgebra::Point3;
use rpar_editor::replan::PlanState;

fn rpar(home: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rpar"));
    // A private user data dir and no inherited plugin path.
    c.env("HOME", home).env_remove("XDG_DATA_HOME").env_remove("RPAR_PLUGIN_PATH");
    c
}

/// `target/debug`, where the sample workspace puts its libraries.
fn sample(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test exe");
    let dir = exe.parent().and_then(Path::parent).expect("target/debug/deps/..");
    let file = dir.join(format!("librpar_sample_{name}.so"));
    assert!(file.is_file(), "{} is missing: build the samples first (make samples, part of make test)", file.display());
    file
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("dynamic-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn json(out: &[u8]) -> serde_json::Value {
    serde_json::from_slice(out).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(out)))
}

fn provider<'a>(listing: &'a serde_json::Value, id: &str) -> Option<&'a serde_json::Value> {
    listing["kinds"].as_array()?.iter().flat_map(|k| k["providers"].as_array().into_iter().flatten()).find(|p| p["id"] == id)
}

#[test]
fn samples_load_and_broken_libraries_are_reported_not_fatal() {
    let home = scratch("listing");
    let dir = home.join("plugin-path");
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(dir.join("notes.so"), "not a library").expect("write");
    // An unrelated real shared library.
    let unrelated = ["/lib/x86_64-linux-gnu/libz.so.1", "/usr/lib/x86_64-linux-gnu/libz.so.1", "/lib/x86_64-linux-gnu/libm.so.6"].into_iter().map(Path::new).find(|p| p.is_file()).expect("a system library");
    std::fs::copy(unrelated, dir.join("libunrelated.so")).expect("copy");
    for name in ["broken_abi_version", "broken_layout"] {
        std::fs::copy(sample(name), dir.join(format!("lib{name}.so"))).expect("copy");
    }
    // A second copy of a library given with --plugin: its provider id is taken.
    std::fs::copy(sample("optim_trapezoid"), dir.join("libtrapezoid_copy.so")).expect("copy");
    // The user's data dir is searched too.
    let user = home.join(".local/share/rpar/plugins");
    std::fs::create_dir_all(&user).expect("dir");
    std::fs::copy(sample("robot_two_link"), user.join("librobot_two_link.so")).expect("copy");
    let run = rpar(&home)
        .env("RPAR_PLUGIN_PATH", &dir)
        .args(["plugins", "--json", "--plugin"])
        .arg(sample("optim_trapezoid"))
        .arg("--plugin")
        .arg(sample("mode_waypoints"))
        .arg("--plugin")
        .arg(sample("optim_trapezoid")) // twice: loaded once
        .output()
        .expect("run rpar");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let listing = json(&run.stdout);
    for id in ["optimizer/trapezoid", "mode/waypoints", "robot/planar-two-link"] {
        let p = provider(&listing, id).unwrap_or_else(|| panic!("{id} listed: {listing:#}"));
        assert!(p["origin"]["dynamic"]["path"].is_string(), "{id} is dynamic: {p}");
    }
    for id in ["robot/scorbot-er7", "optimizer/log-barrier", "mode/pick-and-place"] {
        assert!(provider(&listing, id).is_some(), "built-in {id} still listed");
    }
    let errors: Vec<String> = listing["load_errors"].as_array().expect("errors").iter().map(|e| e.as_str().unwrap_or_default().to_owned()).collect();
    assert_eq!(errors.len(), 5, "{errors:#?}");
    let find = |file: &str, words: &[&str]| {
        assert!(errors.iter().any(|e| e.contains(file) && words.iter().all(|w| e.contains(w))), "{file} with {words:?} in {errors:#?}")
    };
    find("notes.so", &["not a loadable shared library"]);
    find("libunrelated.so", &["no `rpar_plugin_entry` symbol"]);
    find("libbroken_abi_version.so", &["plugin ABI 99.0", "major versions differ"]);
    find("libbroken_layout.so", &["boundary layout"]);
    find("libtrapezoid_copy.so", &["optimizer/trapezoid is already registered", "nothing of this library was loaded"]);
    // Load time, measured by the host from opening the file to the last provider registered.
    let libraries = listing["libraries"].as_array().expect("libraries");
    assert_eq!(libraries.len(), 3, "{libraries:#?}");
    for l in libraries {
        let ms = l["load_ms"].as_f64().expect("load_ms");
        assert!(ms > 0.0 && ms.is_finite(), "{l}");
    }
    // The table lists the libraries and errors too.
    let run = rpar(&home).env("RPAR_PLUGIN_PATH", &dir).args(["plugins"]).output().expect("run rpar");
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(text.contains("robot/planar-two-link") && text.contains("load errors:") && text.contains("libbroken_layout.so"), "{text}");
}

#[test]
fn a_dynamic_optimiser_plans_case_one_within_the_limits() {
    let home = scratch("plan");
    let out = home.join("out");
    let task = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tasks/case1-pick-and-place.ron");
    let run = rpar(&home).args(["plan", task, "--use", "optimizer/trapezoid", "--plugin"]).arg(sample("optim_trapezoid")).arg("--out").arg(&out).output().expect("run rpar");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let report = json(&std::fs::read(out.join("report.json")).expect("report.json"));
    assert_eq!(report["providers"][3], "optimizer/trapezoid");
    assert_eq!(report["checks"]["passed"], true);
    let duration = report["duration_s"].as_f64().expect("duration");
    // The host checked the trajectory against the limits before accepting it
    // (abi::optimizer::check_trajectory); the report's own figures agree.
    assert!(duration > 1.0 && duration < 60.0, "{duration}");
    let info = json(&rpar(&home).args(["robot", "info", "robot/scorbot-er7"]).output().expect("run rpar").stdout);
    let bound = |key: &str| info["joints"].as_array().expect("joints").iter().map(|j| if key == "torque" { j["torque"][1].as_f64().expect("τ") } else { j[key].as_f64().expect("v") }).fold(0.0, f64::max);
    assert!(report["max_joint_speed"].as_f64().expect("speed") <= bound("velocity_max") * (1.0 + 1e-6), "{report:#}");
    assert!(report["max_abs_torque"].as_f64().expect("torque") <= bound("torque") * (1.0 + 1e-6), "{report:#}");
    let log_barrier = home.join("lb");
    let run = rpar(&home).args(["plan", task, "--out"]).arg(&log_barrier).output().expect("run rpar");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    // The log barrier certifies a lower bound on the time-optimal duration of
    // the same discretised problem: no feasible trajectory is faster.
    let bound = json(&std::fs::read(log_barrier.join("report.json")).expect("report.json"))["lower_bound_s"].as_f64().expect("lower bound");
    assert!(duration >= bound * (1.0 - 1e-9), "the trapezoid ({duration} s) beats the certified bound ({bound} s): it must violate a limit");
}

#[test]
fn a_code_robot_is_inspected_and_a_panicking_optimiser_is_contained() {
    let home = scratch("robot");
    let run = rpar(&home).args(["robot", "info", "robot/planar-two-link", "--plugin"]).arg(sample("robot_two_link")).output().expect("run rpar");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let info = json(&run.stdout);
    assert_eq!((info["name"].as_str(), info["dof"].as_u64(), info["source"].as_str()), (Some("planar two-link"), Some(2), Some("code")));
    // Home is stretched out along x: 0.4 + 0.3 m.
    assert!((info["home_end_effector"][0][0].as_f64().expect("x") - 0.7).abs() < 1e-12, "{info}");
    let task = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tasks/case1-pick-and-place.ron");
    let run = rpar(&home).args(["plan", task, "--use", "optimizer/panics", "--plugin"]).arg(sample("optim_panics")).arg("--out").arg(home.join("out")).output().expect("run rpar");
    assert_eq!(run.status.code(), Some(1), "a typed failure, not a crash");
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("optimizer/panics") && err.contains("panicked") && err.contains("always panics"), "{err}");
}

fn registry_with(samples: &[&str]) -> rpar_sdk::Registry {
    let mut registry = rpar_editor::builtins::builtin_registry(&rpar_editor::assets::assets_root());
    for s in samples {
        rpar_sdk::abi::host::load_plugin(&mut registry, &sample(s)).expect("loads");
    }
    registry
}

const WAYPOINTS_TASK: &str = r#"Task(
    name: "waypoints",
    robot: "robot/scorbot-er7",
    mode: "mode/waypoints",
    interpolator: Some("interp/clamped-cubic"),
    optimizer: Some("OPTIMIZER"),
    mode_section: Waypoints(points_mm: [(206.8, -173.6, 380.0), (260.8, -69.9, 425.0)]),
    plan: (segments: 60, ladder: false),
    simulation: (skip: true),
)"#;

fn session(optimizer: &str, name: &str) -> (App, rpar_editor::headless::ScriptedProbe, PathBuf) {
    let dir = scratch(name);
    let task = dir.join("task.ron");
    std::fs::write(&task, WAYPOINTS_TASK.replace("OPTIMIZER", optimizer)).expect("task");
    let registry = registry_with(&["mode_waypoints", "optim_trapezoid", "optim_panics"]);
    let (app, probe) = rpar_editor::headless::headless_session_app_on(registry, &task, &dir.join("autosave")).expect("session");
    (app, probe, dir)
}

fn record(app: &mut App, probe: &rpar_editor::headless::ScriptedProbe, p_mm: [f64; 3]) {
    probe.set(Some(Point3::new(p_mm[0], p_mm[1], p_mm[2]) * 1e-3));
    app.update();
    app.world_mut().resource_mut::<ButtonInput<KeyCode>>().press(KeyCode::Space);
    app.update();
    let mut keys = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
    keys.release(KeyCode::Space);
    keys.clear();
    app.update();
}

/// Updates until the plan of the newest request is published; its result.
fn settle(app: &mut App) -> Result<rpar_editor::replan::PlanOutcome, String> {
    for _ in 0..4000 {
        app.update();
        let s = app.world().resource::<PlanState>();
        if !s.is_running()
            && let Some((g, result)) = &s.current
            && *g == s.requested
        {
            return result.clone();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("the plan did not finish");
}

fn waypoint_count(app: &App) -> usize {
    let providers = app.world().resource::<rpar_editor::Providers>();
    let mode = providers.mode.as_ref().expect("mode").lock().expect("lock");
    mode.path_request().map(|r| r.points.len()).unwrap_or(0)
}

#[test]
fn the_waypoints_mode_runs_a_headless_session_and_plans_with_the_dynamic_optimiser() {
    let (mut app, probe, dir) = session("optimizer/trapezoid", "session");
    assert_eq!(waypoint_count(&app), 2, "the task section was read by the plugin");
    record(&mut app, &probe, [260.8, 69.9, 425.0]);
    assert_eq!(waypoint_count(&app), 3, "a probe press recorded a waypoint");
    let outcome = settle(&mut app).expect("planned");
    let trajectory = outcome.trajectory().unwrap_or_else(|| panic!("{outcome:?}"));
    assert!(trajectory.duration > 0.0 && trajectory.lower_bound.is_none());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_headless_session_survives_the_panicking_optimiser_and_reports_it() {
    let (mut app, probe, dir) = session("optimizer/panics", "panics");
    let result = settle(&mut app);
    let text = match &result {
        Err(e) => e.clone(),
        Ok(o) => o.summary.clone(),
    };
    assert!(text.contains("panicked") && text.contains("optimizer/panics"), "reported: {text}");
    assert!(result.as_ref().map_or(true, |o| o.trajectory().is_none()));
    // The session goes on: the mode still takes input and re-plans.
    record(&mut app, &probe, [260.8, 69.9, 425.0]);
    assert_eq!(waypoint_count(&app), 3);
    let again = settle(&mut app);
    assert!(again.is_err() || again.as_ref().is_ok_and(|o| o.trajectory().is_none()));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn new_plugin_writes_a_crate_and_refuses_to_overwrite() {
    let home = scratch("new-plugin");
    let dir = home.join("my-topp");
    let run = rpar(&home).args(["new-plugin", "optimizer", "my-topp"]).arg(&dir).output().expect("run rpar");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let cargo = std::fs::read_to_string(dir.join("Cargo.toml")).expect("Cargo.toml");
    let sdk = std::fs::canonicalize(concat!(env!("CARGO_MANIFEST_DIR"), "/../sdk")).expect("sdk");
    assert!(cargo.contains(&format!("path = {:?}", sdk.display().to_string())), "{cargo}");
    let lib = std::fs::read_to_string(dir.join("src/lib.rs")).expect("lib.rs");
    assert!(lib.contains("\"optimizer/my-topp\"") && lib.contains("export_plugin!(MyToppPlugin)"), "{lib}");
    let again = rpar(&home).args(["new-plugin", "optimizer", "my-topp"]).arg(&dir).output().expect("run rpar");
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("not empty"));
    let bad = rpar(&home).args(["new-plugin", "planner", "x"]).arg(home.join("x")).output().expect("run rpar");
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown kind"));
}
