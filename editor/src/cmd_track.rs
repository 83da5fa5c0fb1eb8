//! `rpar track`: a tracker from the registry run on stereo image pairs,
//! one JSON line per pair (its raw measurement), and `rpar calibrate`, the
//! marker-cube plugin's ChArUco stereo calibration.

use std::path::PathBuf;

use clap::Args;
use rpar_sdk::registry::TrackerKind;
use rpar_sdk::{ProviderKind, Registry};

/// Options of `rpar track`: one pair (`--left/--right`) or two folders of
/// pairs (`--left-dir/--right-dir`, one JSON line per pair, in name order).
#[derive(Args, Debug, Clone)]
pub struct TrackArgs {
    /// The tracker (default: the first registered tracker that reads image sources, option `source`).
    #[arg(long = "use", value_name = "tracker/ID")]
    pub tracker: Option<String>,
    /// Option of the tracker, `KEY=VALUE` (repeatable).
    #[arg(long = "option", value_name = "KEY=VALUE")]
    pub options: Vec<String>,
    /// Stereo calibration (option `calib`; OpenCV FileStorage YAML: K1, D1, K2, D2, R, T, image size).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Marker-cube model (option `cube`; JSON, metres, frame T).
    #[arg(long)]
    pub cube: Option<PathBuf>,
    /// Left image of one pair.
    #[arg(long, requires = "right", conflicts_with_all = ["left_dir", "right_dir"])]
    pub left: Option<PathBuf>,
    /// Right image of one pair.
    #[arg(long, requires = "left")]
    pub right: Option<PathBuf>,
    /// Folder of left images.
    #[arg(long, requires = "right_dir")]
    pub left_dir: Option<PathBuf>,
    /// Folder of right images.
    #[arg(long, requires = "left_dir")]
    pub right_dir: Option<PathBuf>,
    /// JSON output (the only format; accepted for scripts that pass it).
    #[arg(long)]
    pub json: bool,
    /// Track with the tracker and camera of this cell file (its options come
    /// first; `--calib`, `--cube`, `--option` and the image arguments override them).
    #[arg(long, value_name = "cell.ron")]
    pub cell: Option<PathBuf>,
}

fn image_trackers(registry: &Registry) -> String {
    let ids: Vec<&str> = registry.providers(ProviderKind::Tracker).filter(|i| i.reads_option("source")).map(|i| i.id.as_str()).collect();
    if ids.is_empty() { "none".into() } else { ids.join(", ") }
}

/// The most polls of one run (a tracker whose source never ends).
const MAX_POLLS: usize = 1_000_000;

/// Runs `rpar track`; the JSON lines to print, or a message.
pub fn run(args: &TrackArgs, registry: &Registry) -> Result<String, String> {
    let cell = match &args.cell {
        Some(file) => Some(rpar_sdk::cell::Cell::load(file).and_then(|c| c.tracker_for(file, registry)).map_err(|e| e.to_string())?),
        None => None,
    };
    let source_option = args.options.iter().any(|o| o.starts_with("source="));
    let source = match (&args.left, &args.right, &args.left_dir, &args.right_dir) {
        (Some(l), Some(r), None, None) => Some(format!("pair:{},{}", l.display(), r.display())),
        (None, None, Some(ld), Some(rd)) => Some(format!("folders:{},{}", ld.display(), rd.display())),
        _ if source_option || cell.is_some() => None,
        _ => return Err("give --left and --right, --left-dir and --right-dir, --option source=SPEC or --cell FILE".to_owned()),
    };
    let id = match (&args.tracker, &cell) {
        (Some(id), _) => id.clone(),
        (None, Some(c)) => c.id.clone(),
        (None, None) => registry
            .providers(ProviderKind::Tracker)
            .find(|i| i.reads_option("source"))
            .map(|i| i.id.to_string())
            .ok_or("no registered tracker reads image sources (option `source`); name one with --use")?,
    };
    let info = registry.info(&id).ok_or_else(|| {
        let known: Vec<&str> = registry.providers(ProviderKind::Tracker).map(|i| i.id.as_str()).collect();
        format!("no tracker {id:?} is registered (known: {})", known.join(", "))
    })?;
    if !info.reads_option("source") {
        return Err(format!("{id} does not read image sources (option `source`); trackers that do: {}", image_trackers(registry)));
    }
    // Raw per-pair measurements: no smoothing, no holding of lost poses.
    let mut config = cell.map(|c| c.config).unwrap_or_default().with("filter", "none").with("hold_s", "0");
    if let Some(source) = &source {
        config = config.with("source", source);
    }
    if let Some(c) = &args.calib {
        config = config.with("calib", &c.display().to_string());
    }
    if let Some(c) = &args.cube {
        config = config.with("cube", &c.display().to_string());
    }
    config.options.extend(crate::resolve::options_for(&args.options, ProviderKind::Tracker, ProviderKind::Tracker)?.options);
    let mut tracker = registry.create::<TrackerKind>(&id, &config).map_err(|e| e.to_string())?;
    let mut lines = Vec::new();
    for k in 0..MAX_POLLS {
        let now = k as f64 / 30.0;
        let pose = tracker.poll(now).map_err(|e| e.to_string())?;
        if tracker.source_ended() {
            break;
        }
        let line = match tracker.last_measurement() {
            Some(m) => serde_json::to_string(&m),
            None => {
                // A tracker without raw measurements: its pose of the tip.
                let raw = pose.as_ref().map(|p| rpar_sdk::frame::RawPose::from(&p.tip.iso));
                serde_json::to_string(&serde_json::json!({
                    "found": pose.as_ref().is_some_and(|p| !p.stale),
                    "tip_position": raw.map(|r| r.translation),
                    "tip_quaternion": raw.map(|r| r.rotation_wxyz),
                }))
            }
        };
        lines.push(line.map_err(|e| e.to_string())?);
    }
    Ok(lines.join("\n"))
}

#[cfg(feature = "tracker-markercube")]
/// Options of `rpar calibrate`: a stereo calibration from ChArUco board
/// image pairs (two folders, pairs in name order), written as the
/// FileStorage YAML `rpar track` and the tracker read.
#[derive(Args, Debug, Clone)]
pub struct CalibrateArgs {
    /// Folder of left images.
    #[arg(long, required_unless_present = "board_png")]
    pub left_dir: Option<PathBuf>,
    /// Folder of right images.
    #[arg(long, required_unless_present = "board_png")]
    pub right_dir: Option<PathBuf>,
    /// Board squares, `XxY` (e.g. `7x5`).
    #[arg(long, default_value = "7x5")]
    pub squares: String,
    /// Chessboard square side (mm).
    #[arg(long, default_value_t = 40.0)]
    pub square_mm: f64,
    /// Marker side (mm).
    #[arg(long, default_value_t = 30.0)]
    pub marker_mm: f64,
    /// ArUco dictionary of the board.
    #[arg(long, default_value = "DICT_4X4_50")]
    pub dictionary: String,
    /// Output calibration YAML.
    #[arg(long, required_unless_present = "board_png")]
    pub out: Option<PathBuf>,
    /// Instead of calibrating, write the printable board as a PNG of this path.
    #[arg(long, value_name = "PATH")]
    pub board_png: Option<PathBuf>,
    /// Width of the printable board (px).
    #[arg(long, default_value_t = 2000)]
    pub board_width_px: i32,
    /// One JSON object instead of the text report.
    #[arg(long)]
    pub json: bool,
    /// Also store the calibration in this cell file (tracker option `calib`; created when missing).
    #[arg(long, value_name = "cell.ron")]
    pub cell: Option<PathBuf>,
}

#[cfg(feature = "tracker-markercube")]
/// Runs `rpar calibrate`.
pub fn calibrate(args: &CalibrateArgs) -> Result<String, String> {
    use rpar_builtins::tracker_tools::{CharucoBoardSpec, calibrate_dirs, write_board_png};
    let board = CharucoBoardSpec::from_cli(&args.squares, args.square_mm, args.marker_mm, &args.dictionary).map_err(|e| e.to_string())?;
    if let Some(png) = &args.board_png {
        write_board_png(&board, args.board_width_px, png).map_err(|e| e.to_string())?;
        return Ok(format!("wrote the board ({}, {} mm squares, {} mm markers) to {}", args.squares, args.square_mm, args.marker_mm, png.display()));
    }
    let (Some(l), Some(r), Some(out)) = (&args.left_dir, &args.right_dir, &args.out) else {
        return Err("give --left-dir, --right-dir and --out (or --board-png)".into());
    };
    let summary = calibrate_dirs(l, r, &board, out).map_err(|e| e.to_string())?;
    if let Some(cell) = &args.cell {
        crate::cmd_cell::store_calibration(cell, out)?;
    }
    Ok(if args.json { summary.to_json_line() } else { summary.to_string() })
}
