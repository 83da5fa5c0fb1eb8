//! Library entries of the commissioning commands (`rpar register`,
//! `rpar calibrate-cube`, `rpar calibrate-tip`, `rpar record`): each reads
//! its pairs from the tracker's configured source (a cell file's camera) or
//! from two folders, writes its result file and says which provider options
//! a cell file should now hold ([`Outcome::options`]).

use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};

use rpar_sdk::ProviderConfig;
use serde::Serialize;

use crate::commission::{CubeReport, RegistrationReport, TipReport, calibrate_cube_source, calibrate_tip_source, register_source};
use crate::cube::CubeModel;
use crate::error::{MarkerCubeError, Result};
use crate::registration::Fiducial;
use crate::sources::{ImagePairFolders, write_image};
use crate::{ConfiguredParts, cli, configured_parts};

/// What a command did: its report, the file written, and the provider
/// options that now point at it (to store in the cell file; the value is
/// the written path as given).
#[derive(Clone, Debug, Serialize)]
pub struct Outcome<R> {
    /// The step's report.
    pub report: R,
    /// The file written.
    pub wrote: PathBuf,
    /// Provider options to set (key, value), e.g. `("registration", "registration.json")`.
    pub options: Vec<(String, String)>,
}

/// Where a command reads its pairs: the configured source, or two folders.
fn open_parts(cfg: &ProviderConfig, folders: Option<(&Path, &Path)>) -> Result<ConfiguredParts> {
    let mut parts = configured_parts(cfg)?;
    if let Some((l, r)) = folders {
        parts.source = Box::new(ImagePairFolders::open(l, r)?);
    }
    Ok(parts)
}

/// `rpar register`: `T_C_B` from the fiducial in the pairs, written to `out` (JSON).
pub fn register_cmd(cfg: &ProviderConfig, fiducial: &Fiducial, folders: Option<(&Path, &Path)>, max_frames: usize, out: &Path) -> Result<Outcome<RegistrationReport>> {
    let mut parts = open_parts(cfg, folders)?;
    let report = register_source(&parts.rig, fiducial, &parts.cube.dictionary, parts.source.as_mut(), max_frames)?;
    report.registration.save(out)?;
    Ok(Outcome { report, wrote: out.to_owned(), options: vec![("registration".into(), out.display().to_string())] })
}

/// `rpar calibrate-cube`: the refined cube model written to `out` (JSON).
pub fn calibrate_cube_cmd(cfg: &ProviderConfig, dominant: i32, min_views: usize, folders: Option<(&Path, &Path)>, max_frames: usize, out: &Path) -> Result<Outcome<CubeReport>> {
    let mut parts = open_parts(cfg, folders)?;
    let report = calibrate_cube_source(&parts.rig, &parts.cube, dominant, min_views, parts.source.as_mut(), max_frames)?;
    report.model.save(out)?;
    Ok(Outcome { report, wrote: out.to_owned(), options: vec![("cube".into(), out.display().to_string())] })
}

/// `rpar calibrate-tip`: the cube model with the pivot-calibrated tip written to `out` (JSON).
pub fn calibrate_tip_cmd(cfg: &ProviderConfig, folders: Option<(&Path, &Path)>, max_frames: usize, out: &Path) -> Result<Outcome<TipReport>> {
    let mut parts = open_parts(cfg, folders)?;
    let report = calibrate_tip_source(&parts.rig, &parts.cube, parts.source.as_mut(), max_frames)?;
    let cube = CubeModel { tip: report.tip_t.into(), ..parts.cube.clone() };
    cube.save(out)?;
    Ok(Outcome { report, wrote: out.to_owned(), options: vec![("cube".into(), out.display().to_string())] })
}

/// What [`record_cmd`] wrote.
#[derive(Clone, Debug, Serialize)]
pub struct RecordReport {
    /// Pairs written.
    pub frames: usize,
    /// Pairs in which the cube was found.
    pub tracked: usize,
    /// The recording folder (`left/`, `right/`, `poses.jsonl`).
    pub out: PathBuf,
}

/// `rpar record`: up to `max_frames` pairs of the configured source written
/// as `out/left/NNNNNN.png`, `out/right/NNNNNN.png`, and one `rpar track`
/// JSON line per pair in `out/poses.jsonl` (the cube in C, from the same
/// calibration). The folder replays as the source `recording:DIR`.
pub fn record_cmd(cfg: &ProviderConfig, max_frames: usize, out: &Path) -> Result<RecordReport> {
    let ConfiguredParts { rig, cube, mut source, .. } = configured_parts(cfg)?;
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| MarkerCubeError::Io { path, source }
    };
    for side in ["left", "right"] {
        let dir = out.join(side);
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        if std::fs::read_dir(&dir).map_err(io(&dir))?.next().is_some() {
            return Err(MarkerCubeError::Source { source_name: dir.display().to_string(), reason: "the folder is not empty: record into a new folder".into() });
        }
    }
    let poses_path = out.join("poses.jsonl");
    let mut poses = std::fs::File::create(&poses_path).map_err(io(&poses_path))?;
    let mut estimator = crate::CubePoseEstimator::new(rig, cube)?;
    let (mut frames, mut tracked) = (0, 0);
    while frames < max_frames {
        let Some(frame) = source.next_pair()? else { break };
        write_image(&out.join("left").join(format!("{frames:06}.png")), &frame.left)?;
        write_image(&out.join("right").join(format!("{frames:06}.png")), &frame.right)?;
        let e = estimator.estimate(&frame.left, &frame.right)?;
        tracked += usize::from(e.pose.is_some());
        writeln!(poses, "{}", cli::to_json_line(&cli::record_of(estimator.cube(), &e))).map_err(io(&poses_path))?;
        frames += 1;
    }
    if frames == 0 {
        return Err(MarkerCubeError::Source { source_name: source.name(), reason: "delivered no pairs".into() });
    }
    Ok(RecordReport { frames, tracked, out: out.to_owned() })
}

fn warnings(f: &mut fmt::Formatter<'_>, w: &[String]) -> fmt::Result {
    for w in w {
        writeln!(f, "warning: {w}")?;
    }
    Ok(())
}

impl fmt::Display for RegistrationReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.registration.camera_in_base();
        writeln!(f, "fiducial seen in {} of {} pairs ({} stereo), {} used", self.frames_seen, self.frames_total, self.frames_stereo, self.frames_used)?;
        if !self.rejected.is_empty() {
            writeln!(f, "{} pairs left out as outliers (the fiducial moved, was partly hidden or misdetected): {}", self.rejected.len(), self.rejected.join(", "))?;
        }
        writeln!(f, "camera in the base frame: ({:.1}, {:.1}, {:.1}) mm", c.x * 1e3, c.y * 1e3, c.z * 1e3)?;
        writeln!(
            f,
            "residuals: fiducial {:.2} mm / {:.3}° RMS over the frames, base origin {:.2} mm, reprojection {:.2} px",
            self.spread_mm, self.spread_deg, self.base_spread_mm, self.reprojection_px
        )?;
        warnings(f, &self.warnings)
    }
}

impl fmt::Display for CubeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{} of {} pairs showed two or more markers; RMS reprojection {:.3} px", self.frames_used, self.frames_total, self.rms_px)?;
        writeln!(f, "marker  frames  rms_px  moved_mm  moved_deg")?;
        for m in &self.markers {
            writeln!(f, "{:>6}  {:>6}  {:>6.3}  {:>8.2}  {:>9.2}", m.id, m.frames, m.rms_px, m.moved_mm, m.moved_deg)?;
        }
        warnings(f, &self.warnings)
    }
}

impl fmt::Display for TipReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.tip_t;
        writeln!(f, "cube tracked in {} of {} pairs, {} poses used, turned up to {:.0}° about the tip", self.poses_tracked, self.frames_total, self.poses_used, self.rotation_deg)?;
        writeln!(f, "tip in T: ({:.2}, {:.2}, {:.2}) mm ({:.2} mm from the previous tip), RMS residual {:.3} mm", x * 1e3, y * 1e3, z * 1e3, self.moved_mm, self.rms_mm)?;
        warnings(f, &self.warnings)
    }
}

impl fmt::Display for RecordReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "recorded {} pairs ({} with the cube tracked) into {}", self.frames, self.tracked, self.out.display())?;
        writeln!(f, "replay them with the tracker option source=recording:{}", self.out.display())
    }
}
