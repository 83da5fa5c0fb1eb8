//! `rpar track`: the stereo marker-cube tracker on image pairs.

use std::path::PathBuf;

use clap::Args;
use rpar_builtins::tracker_tools::{track_dirs, track_pair};

/// Options of `rpar track`: one pair (`--left/--right`) or two folders of
/// pairs (`--left-dir/--right-dir`, one JSON line per pair, in name order).
#[derive(Args, Debug, Clone)]
pub struct TrackArgs {
    /// Stereo calibration (OpenCV FileStorage YAML: K1, D1, K2, D2, R, T, image size).
    #[arg(long)]
    pub calib: PathBuf,
    /// Marker-cube model (JSON, metres, frame T).
    #[arg(long)]
    pub cube: PathBuf,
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
}

/// Runs `rpar track`; the JSON to print, or a message.
pub fn run(args: &TrackArgs) -> Result<String, String> {
    match (&args.left, &args.right, &args.left_dir, &args.right_dir) {
        (Some(l), Some(r), None, None) => track_pair(&args.calib, &args.cube, l, r)
            .map(|rec| rec.to_json_line())
            .map_err(|e| e.to_string()),
        (None, None, Some(ld), Some(rd)) => {
            let mut out = Vec::new();
            track_dirs(&args.calib, &args.cube, ld, rd, &mut out).map_err(|e| e.to_string())?;
            String::from_utf8(out)
                .map(|s| s.trim_end().to_owned())
                .map_err(|e| e.to_string())
        }
        _ => Err("give either --left and --right, or --left-dir and --right-dir".to_owned()),
    }
}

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
}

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
    Ok(if args.json { summary.to_json_line() } else { summary.to_string() })
}
