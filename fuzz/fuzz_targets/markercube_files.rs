//! The marker-cube tracker's files, one input as each of them: cube JSON,
//! registration JSON, probe recording JSON, stereo calibration YAML, image.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rpar_tracker_markercube::CubeModel;
use rpar_tracker_markercube::registration::Registration;
use rpar_tracker_markercube::stereo_rig::StereoRig;
use rpar_tracker_markercube::synthetic::ProbeRecording;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("rpar-fuzz-markercube-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let write = |name: &str| {
        let p = dir.join(name);
        std::fs::write(&p, data).ok().map(|_| p)
    };
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(c) = CubeModel::from_json(text, std::path::Path::new("fuzz.json")) {
            assert!(c.markers.iter().all(|m| m.side.is_finite() && m.side > 0.0));
        }
        if let Ok(r) = ProbeRecording::from_json(text, std::path::Path::new("fuzz.json")) {
            assert!(r.fps.is_finite() && r.fps > 0.0);
        }
        if let Some(p) = write("registration.json")
            && let Ok(r) = Registration::load(&p)
        {
            assert!(r.t_c_b.is_finite());
        }
        if let Some(p) = write("stereo.yaml")
            && let Ok(r) = StereoRig::load(&p)
        {
            assert!(r.left.fx.is_finite() && r.right.fx.is_finite());
        }
    }
    if let Some(p) = write("image.png") {
        let _ = rpar_tracker_markercube::sources::read_grey(&p);
    }
});
