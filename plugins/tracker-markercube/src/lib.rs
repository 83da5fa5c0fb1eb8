//! # rpar-tracker-markercube
//!
//! Stereo ArUco marker-cube tracking for rpar (thesis §3.2.1, §3.3.3–3.3.4,
//! §6.4.3), provider `tracker/stereo-marker-cube`:
//!
//! * [`cube`]: the marker-cube model (JSON), [`stereo_rig`]: the stereo
//!   calibration (OpenCV FileStorage YAML), [`camera`]: pinhole + distortion.
//! * [`detect`]: ArUco detection (OpenCV 4.6 legacy API) with edge-line
//!   sub-pixel corner refinement; ROI detection once tracking ([`pose`]).
//! * [`triangulate`], [`fit`]: triangulation, Kabsch with outlier rejection,
//!   IPPE fallback, joint LM refinement on SE(3) over both views.
//! * [`pose`]: the per-pair estimator with planar-flip rejection and confidence.
//! * [`calibration`]: cube self-calibration, pivot calibration, ChArUco stereo calibration.
//! * [`registration`]: `T_C_B` from a table fiducial (§3.3.4), stored and reused.
//! * [`commission`]: registration, cube and tip calibration of a recorded
//!   sequence with residuals and warnings (`rpar register`, `calibrate-cube`, `calibrate-tip`).
//! * [`filter`]: One-Euro filtering; [`tracker`]: the [`Tracker`] with drop-out
//!   hold, a speed gate on single-view poses, and the undistorted left image
//!   as the AR background ([`Tracker::camera_view`], [`tracker::PinholeUndistorter`]).
//! * [`sources`]: cameras, video files, image folders, [`synthetic`] renderer
//!   (also replaying a recorded probe motion, [`synthetic::ProbeRecording`]).
//! * [`cli`]: the library entry of `rpar track`.
//!
//! Provider configuration keys of `tracker/stereo-marker-cube` (all optional):
//!
//! | key | meaning | default |
//! |---|---|---|
//! | `calib` | stereo calibration YAML | the synthetic BumbleBee2-like rig (only with `source=synthetic`) |
//! | `cube` | cube model JSON | the default probe (`DICT_4X4_50`, ids 0–4, 50 mm on 60 mm, tip 150 mm) |
//! | `source` | `synthetic`, `devices:L,R`, `sbs-device:N`, `video:LEFT,RIGHT`, `sbs-video:FILE`, `folders:LEFT_DIR,RIGHT_DIR`, `pair:LEFT.png,RIGHT.png` (one pair), `recording:DIR` (the `left/` and `right/` folders `rpar record` writes) | `synthetic` |
//! | `registration` | stored `T_C_B` JSON ([`registration::Registration`]) | none (poses in C) |
//! | `replay` | recorded probe motion in B, JSON ([`synthetic::ProbeRecording`]): `{"fps": 30, "tip_poses_b": [{"t": s, "position_mm": [x,y,z], "quaternion": [w,x,y,z]}, …]}`; rendered by the synthetic cameras at `T_C_T = T_C_B · T_B_tip · T_tip_T` at the recording's times (one frame per poll, looping; [`synthetic::RenderOptions::replay`]). Needs `source=synthetic` and `registration` | none (the built-in Lissajous sweep) |
//! | `synthetic_fiducial` | `ID,SIDE_MM,X,Y,Z[,ROLL,PITCH,YAW]`: a printed marker lying at that place in B (mm, deg), rendered by the synthetic cameras in every frame (to try the registration step). Needs `source=synthetic` and `registration` | none |
//! | `assets_root` | directory that relative paths of `calib`, `cube`, `registration`, `replay` and file sources are resolved against | the working directory |
//! | `filter` | `one-euro` or `none` | `one-euro` |
//! | `hold_s` | seconds a lost pose is held, flagged stale | `0.5` |
//!
//! The AR demo (`rpar edit`): `source=synthetic`, `replay=tracking/demo-probe-case1.json`,
//! `registration=tracking/registration-demo.json`, `assets_root=<the assets folder>`;
//! [`Tracker::camera_view`] then gives the undistorted left image as the AR background.
//!
//! ```
//! use rpar_sdk::prelude::*;
//! use rpar_sdk::registry::TrackerKind;
//! use rpar_tracker_markercube::TrackerMarkerCubePlugin;
//!
//! let mut registry = Registry::new();
//! registry.add_plugin(&TrackerMarkerCubePlugin).unwrap();
//! assert!(registry.info("tracker/stereo-marker-cube").is_some());
//! let bad = ProviderConfig::default().with("source", "devices:0,1").with("calib", "/nonexistent.yaml");
//! assert!(registry.create::<TrackerKind>("tracker/stereo-marker-cube", &bad).is_err());
//! ```
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod calibration;
pub mod camera;
pub mod charuco;
pub mod cli;
pub mod commands;
pub mod commission;
pub mod cube;
pub mod detect;
pub mod error;
pub mod filter;
pub mod fit;
pub mod pose;
pub mod registration;
mod setup;
pub mod sources;
pub mod stereo_rig;
pub mod synthetic;
pub mod tracker;
pub mod triangulate;

use std::path::{Path, PathBuf};

pub use cli::{TrackRecord, TrackSession, track_dirs, track_pair};
pub use cube::CubeModel;
pub use error::MarkerCubeError;
pub use pose::{CubeEstimate, CubePoseEstimator};
pub use stereo_rig::StereoRig;
pub use tracker::MarkerCubeTracker;

use rpar_sdk::registry::TrackerKind;
use rpar_sdk::{ProviderConfig, ProviderError, ProviderInfo, Registry, RegistryError, RparPlugin, Tracker};

/// The provider id.
pub const PROVIDER_ID: &str = "tracker/stereo-marker-cube";

/// The plugin door: registers `tracker/stereo-marker-cube`.
#[derive(Clone, Copy, Debug, Default)]
pub struct TrackerMarkerCubePlugin;

impl RparPlugin for TrackerMarkerCubePlugin {
    fn name(&self) -> &str {
        env!("CARGO_PKG_NAME")
    }

    fn build(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        let info = ProviderInfo::builtin(
            PROVIDER_ID,
            env!("CARGO_PKG_NAME"),
            env!("CARGO_PKG_VERSION"),
            "stereo ArUco marker-cube probe tracker (OpenCV): cameras, video, image folders or synthetic renderer",
        )?
        .with_options(&["source", "calib", "cube", "registration", "replay", "synthetic_fiducial", "assets_root", "filter", "hold_s"]);
        registry.register::<TrackerKind>(info, |cfg: &ProviderConfig| -> Result<Box<dyn Tracker>, ProviderError> {
            create_tracker(cfg).map(|t| Box::new(t) as Box<dyn Tracker>).map_err(|e| ProviderError { id: PROVIDER_ID.into(), message: e.to_string() })
        })
    }
}

fn split2(v: &str, key: &str) -> Result<(String, String), MarkerCubeError> {
    v.split_once(',').map(|(a, b)| (a.trim().to_owned(), b.trim().to_owned())).ok_or_else(|| MarkerCubeError::Invalid {
        what: "provider config",
        reason: format!("source {key}: expects two comma-separated values, got {v:?}"),
    })
}

/// Resolves a path given in the provider configuration: absolute paths as
/// they are, relative ones against `assets_root` when that key is given,
/// otherwise against the working directory.
fn config_path(cfg: &ProviderConfig, value: &str) -> PathBuf {
    let p = Path::new(value);
    match cfg.get("assets_root") {
        Some(root) if p.is_relative() => Path::new(root).join(p),
        _ => p.to_owned(),
    }
}

/// `synthetic_fiducial=ID,SIDE_MM,X_MM,Y_MM,Z_MM[,ROLL,PITCH,YAW]` (placement in B, deg).
fn parse_synthetic_fiducial(spec: &str) -> Result<registration::Fiducial, MarkerCubeError> {
    let bad = |reason: String| MarkerCubeError::Invalid { what: "provider config", reason: format!("synthetic_fiducial {spec:?}: {reason}") };
    let v: Vec<f64> = spec.split(',').map(|p| p.trim().parse::<f64>().map_err(|_| bad(format!("{p:?} is not a number")))).collect::<Result<_, _>>()?;
    if !(v.len() == 5 || v.len() == 8) || v.iter().any(|x| !x.is_finite()) || v[0].fract() != 0.0 || v[0] < 0.0 {
        return Err(bad("expected ID,SIDE_MM,X,Y,Z[,ROLL,PITCH,YAW] (finite numbers, an integer id)".into()));
    }
    let rpy = if v.len() == 8 { (v[5], v[6], v[7]) } else { (0.0, 0.0, 0.0) };
    let cell = rpar_sdk::cell::CellFiducial { id: v[0] as i32, side_mm: v[1], xyz_mm: (v[2], v[3], v[4]), rpy_deg: rpy };
    if !(cell.side_mm > 0.0) {
        return Err(bad("the side must be > 0".into()));
    }
    Ok(registration::Fiducial::from(&cell))
}

/// What the provider configuration keys `calib`, `cube`, `registration`,
/// `replay` and `source` open (see the crate docs): the tracker's parts, and
/// what the commissioning commands read their pairs from.
pub struct ConfiguredParts {
    /// The stereo calibration.
    pub rig: StereoRig,
    /// The cube model.
    pub cube: CubeModel,
    /// The stored registration, if any.
    pub registration: Option<registration::Registration>,
    /// The image source.
    pub source: Box<dyn sources::StereoSource>,
}

/// Opens the parts named by the provider configuration `cfg`.
pub fn configured_parts(cfg: &ProviderConfig) -> Result<ConfiguredParts, MarkerCubeError> {
    use sources::{Capture, CaptureSpec, ImagePairFolders, StereoSource, SyntheticSource};
    let source_spec = cfg.get("source").unwrap_or("synthetic");
    let rig = match cfg.get("calib") {
        Some(p) => StereoRig::load(&config_path(cfg, p))?,
        None if source_spec == "synthetic" => StereoRig::bumblebee2_like(),
        None => {
            return Err(MarkerCubeError::Invalid { what: "provider config", reason: format!("source {source_spec:?} needs the key `calib` (stereo YAML)") });
        }
    };
    let cube = match cfg.get("cube") {
        Some(p) => CubeModel::load(&config_path(cfg, p))?,
        None => CubeModel::default_probe(),
    };
    let registration = match cfg.get("registration") {
        Some(p) => Some(registration::Registration::load(&config_path(cfg, p))?),
        None => None,
    };
    if cfg.get("synthetic_fiducial").is_some() && source_spec != "synthetic" {
        return Err(MarkerCubeError::Invalid { what: "provider config", reason: format!("synthetic_fiducial is drawn by the synthetic cameras: it needs source=synthetic, not {source_spec:?}") });
    }
    let replay = match cfg.get("replay") {
        None => None,
        Some(p) if source_spec != "synthetic" => {
            return Err(MarkerCubeError::Invalid {
                what: "provider config",
                reason: format!("replay={p:?} renders through the synthetic cameras: it needs source=synthetic, not {source_spec:?}"),
            });
        }
        Some(p) => {
            let path = config_path(cfg, p);
            let rec = synthetic::ProbeRecording::load(&path)?;
            let Some(reg) = registration.as_ref() else {
                return Err(MarkerCubeError::Invalid {
                    what: "provider config",
                    reason: format!(
                        "replay={}: a recording in the robot base frame needs the key `registration` (a stored T_C_B JSON) to place it in front of the cameras",
                        path.display()
                    ),
                });
            };
            Some((rec, reg.t_c_b.iso))
        }
    };
    let dev = |s: &str| -> Result<i32, MarkerCubeError> {
        s.parse().map_err(|_| MarkerCubeError::Invalid { what: "provider config", reason: format!("device index {s:?} is not an integer") })
    };
    let source: Box<dyn StereoSource> = match source_spec.split_once(':') {
        None if source_spec == "synthetic" => {
            let mut sequence = match &replay {
                Some((rec, t_c_b)) => synthetic::SyntheticSequence::replay(rig.clone(), cube.clone(), synthetic::RenderOptions::replay(), rec, t_c_b, 1)?,
                None => synthetic::SyntheticSequence::new(rig.clone(), cube.clone(), synthetic::RenderOptions::default(), synthetic::SequenceConfig {
                    frames: 300,
                    ..Default::default()
                })?,
            };
            if let Some(spec) = cfg.get("synthetic_fiducial") {
                let fiducial = parse_synthetic_fiducial(spec)?;
                let Some(reg) = registration.as_ref() else {
                    return Err(MarkerCubeError::Invalid {
                        what: "provider config",
                        reason: "synthetic_fiducial lies in the base frame: it needs the key `registration` to place it in front of the cameras".into(),
                    });
                };
                let t_c_m = reg.t_c_b.iso * fiducial.t_m_b.iso.inverse();
                sequence = sequence.with_fiducial(fiducial.id, fiducial.side_m, t_c_m);
            }
            Box::new(SyntheticSource::new(sequence, true))
        }
        Some(("devices", v)) => {
            let (a, b) = split2(v, "devices")?;
            Box::new(Capture::open(CaptureSpec::Devices(dev(&a)?, dev(&b)?))?)
        }
        Some(("sbs-device", v)) => Box::new(Capture::open(CaptureSpec::SideBySideDevice(dev(v)?))?),
        Some(("video", v)) => {
            let (a, b) = split2(v, "video")?;
            Box::new(Capture::open(CaptureSpec::Files(config_path(cfg, &a), config_path(cfg, &b)))?)
        }
        Some(("sbs-video", v)) => Box::new(Capture::open(CaptureSpec::SideBySideFile(config_path(cfg, v)))?),
        Some(("folders", v)) => {
            let (a, b) = split2(v, "folders")?;
            Box::new(ImagePairFolders::open(&config_path(cfg, &a), &config_path(cfg, &b))?)
        }
        Some(("pair", v)) => {
            let (a, b) = split2(v, "pair")?;
            Box::new(ImagePairFolders::pair(&config_path(cfg, &a), &config_path(cfg, &b)))
        }
        Some(("recording", v)) => {
            let dir = config_path(cfg, v);
            Box::new(ImagePairFolders::open(&dir.join("left"), &dir.join("right"))?)
        }
        _ => {
            return Err(MarkerCubeError::Invalid {
                what: "provider config",
                reason: format!("unknown source {source_spec:?} (synthetic, devices:L,R, sbs-device:N, video:L,R, sbs-video:F, folders:L,R, pair:L,R, recording:DIR)"),
            });
        }
    };
    Ok(ConfiguredParts { rig, cube, registration, source })
}

/// Builds the tracker from provider configuration keys (see the crate docs).
pub fn create_tracker(cfg: &ProviderConfig) -> Result<MarkerCubeTracker, MarkerCubeError> {
    let ConfiguredParts { rig, cube, registration, source } = configured_parts(cfg)?;
    let mut t = MarkerCubeTracker::new(rig, cube, source)?;
    t.set_registration(registration);
    match cfg.get("filter") {
        None | Some("one-euro") => {}
        Some("none") => t.filter = None,
        Some(other) => return Err(MarkerCubeError::Invalid { what: "provider config", reason: format!("filter {other:?}: expected one-euro or none") }),
    }
    if let Some(h) = cfg.get("hold_s") {
        t.hold_s = h
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| MarkerCubeError::Invalid { what: "provider config", reason: format!("hold_s {h:?} must be a non-negative number") })?;
    }
    Ok(t)
}
