//! Tests of `tracker/virtual`.

use rpar_sdk::prelude::*;
use rpar_sdk::registry::TrackerKind;
use rpar_tracker_virtual::{InputDelta, PoseLog, PoseRecord, ReplayTracker, TrackerVirtualPlugin, VirtualProbe};

#[test]
fn mouse_and_keys_move_the_probe_which_stays_fresh_when_held_still() {
    let mut p = VirtualProbe::new(Point3::new(0.4, 0.0, 0.3));
    let first = p.poll(0.0).expect("poll").expect("pose");
    assert!(!first.stale);
    assert_eq!(first.tip.parent, Frame::Base);
    let again = p.poll(0.1).expect("poll").expect("pose");
    assert!(!again.stale, "no input: the same pose, still tracked");
    assert_eq!(again.tip, first.tip);
    p.apply(&InputDelta { mouse_px: [200.0, -100.0], drag_translate: true, ..Default::default() });
    let moved = p.poll(0.2).expect("poll").expect("pose");
    assert!(!moved.stale);
    let d = moved.tip_position() - first.tip_position();
    assert!((d - Vector3::new(0.0, 0.1, 0.05)).norm() < 1e-12, "{d:?}");
    p.apply(&InputDelta { keys_move: [1.0, 0.0, 0.0], dt: 0.5, ..Default::default() });
    let k = p.poll(0.3).expect("poll").expect("pose");
    assert!((k.tip_position().x - moved.tip_position().x - 0.1).abs() < 1e-12);
    p.apply(&InputDelta { mouse_px: [100.0, 0.0], drag_rotate: true, ..Default::default() });
    let r = p.poll(0.4).expect("poll").expect("pose");
    assert!((r.tip.rotation().angle_to(&k.tip.rotation()) - 0.5).abs() < 1e-9);
    assert!((r.tip_position() - k.tip_position()).norm() < 1e-12, "rotation is about the tip");
    p.apply(&InputDelta { mouse_px: [f64::NAN, f64::INFINITY], drag_translate: true, ..Default::default() });
    assert!(p.poll(0.5).expect("poll").expect("pose").tip.is_finite());
    p.apply(&InputDelta { reset: true, ..Default::default() });
    assert_eq!(p.poll(0.6).expect("poll").expect("pose").tip, first.tip);
}

#[test]
fn replay_returns_recorded_poses_without_inventing_motion() {
    let recs: Vec<PoseRecord> = (0..5)
        .map(|i| PoseRecord::from_pose(i as f64 * 0.1, &Isometry3::translation(i as f64 * 0.01, 0.0, 0.2)))
        .collect();
    let log = PoseLog { records: recs };
    let path = std::env::temp_dir().join(format!("rpar-virtual-{}.jsonl", std::process::id()));
    log.save(&path).expect("save");
    let back = PoseLog::load(&path).expect("load");
    assert_eq!(back, log);
    let mut r = ReplayTracker::new(back, false);
    let a = r.poll(10.0).expect("poll").expect("pose");
    assert!(!a.stale && a.tip_position().x.abs() < 1e-12);
    // Between records: the last record, stale — not an interpolation.
    let b = r.poll(10.05).expect("poll").expect("pose");
    assert!(b.stale && b.tip == a.tip);
    let c = r.poll(10.15).expect("poll").expect("pose");
    assert!(!c.stale && (c.tip_position().x - 0.01).abs() < 1e-12);
    let end = r.poll(20.0).expect("poll").expect("pose");
    assert!((end.tip_position().x - 0.04).abs() < 1e-12);
    assert!(r.poll(21.0).expect("poll").expect("pose").stale);
    assert_eq!(r.status(), rpar_sdk::TrackerStatus::Idle);
}

#[test]
fn bad_logs_name_the_line() {
    let p = std::path::Path::new("probe.jsonl");
    let good = "{\"t\": 0.0, \"position\": [0,0,0], \"quaternion\": [1,0,0,0]}\n";
    let e = PoseLog::parse(&format!("{good}{{\"t\": 0.0, \"position\": [0,0,0], \"quaternion\": [1,0,0,0]}}\n"), p).unwrap_err();
    assert!(e.to_string().starts_with("probe.jsonl:2:"), "{e}");
    let e = PoseLog::parse(&format!("# header\n{good}{{\"t\": 1.0, \"position\": [0,0], \"quaternion\": [1,0,0,0]}}\n"), p).unwrap_err();
    assert!(e.to_string().starts_with("probe.jsonl:3:"), "{e}");
    let e = PoseLog::parse("{\"t\": 0.0, \"position\": [0,0,0], \"quaternion\": [0,0,0,0]}", p).unwrap_err();
    assert!(e.to_string().contains("quaternion"), "{e}");
    assert!(PoseLog::load(std::path::Path::new("/nonexistent.jsonl")).is_err());
}

#[test]
fn plugin_registers_tracker_virtual_with_config_keys() {
    let mut reg = Registry::new();
    reg.add_plugin(&TrackerVirtualPlugin).expect("plugin");
    let mut t = reg.create::<TrackerKind>("tracker/virtual", &ProviderConfig::default().with("start", "0.1,0.2,0.3")).expect("create");
    let p = t.poll(0.0).expect("poll").expect("pose");
    assert!((p.tip_position() - Point3::new(0.1, 0.2, 0.3)).norm() < 1e-12);
    assert!(reg.create::<TrackerKind>("tracker/virtual", &ProviderConfig::default().with("start", "1,2")).is_err());
    assert!(reg.create::<TrackerKind>("tracker/virtual", &ProviderConfig::default().with("replay", "/nonexistent.jsonl")).is_err());
}
