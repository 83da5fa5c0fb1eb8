//! Commissioning a real cell from the command line: `rpar register`,
//! `rpar calibrate-cube`, `rpar calibrate-tip` and `rpar record`, each on a
//! cell file (`--cell FILE`, created when it does not exist) whose tracker
//! options they read and update (see `rpar_sdk::cell`).

use std::path::{Path, PathBuf};

use clap::Args;
use rpar_builtins::tracker_tools::{self as tools, Fiducial};
use rpar_sdk::cell::{Cell, CellFiducial, folder_of};
use rpar_sdk::{ProviderConfig, Registry};

/// The options every commissioning command shares.
#[derive(Args, Debug, Clone)]
pub struct CellArgs {
    /// The cell file to read and update (created when it does not exist).
    #[arg(long, value_name = "cell.ron")]
    pub cell: PathBuf,
    /// Set the cell's camera source first (tracker option `source`, e.g. `devices:0,1`, `recording:DIR`).
    #[arg(long, value_name = "SPEC")]
    pub source: Option<String>,
    /// Set the cell's stereo calibration first (tracker option `calib`, the YAML of `rpar calibrate`).
    #[arg(long, value_name = "stereo.yaml")]
    pub calib: Option<PathBuf>,
    /// Read the pairs from this folder of left images instead of the cell's source.
    #[arg(long, requires = "right_dir")]
    pub left_dir: Option<PathBuf>,
    /// Folder of right images (with `--left-dir`).
    #[arg(long, requires = "left_dir")]
    pub right_dir: Option<PathBuf>,
    /// The most pairs to read (a camera never ends).
    #[arg(long, default_value_t = tools::DEFAULT_MAX_FRAMES)]
    pub frames: usize,
    /// One JSON object instead of the text report.
    #[arg(long)]
    pub json: bool,
}

/// Options of `rpar register`.
#[derive(Args, Debug, Clone)]
pub struct RegisterArgs {
    /// The cell, camera and pairs.
    #[command(flatten)]
    pub cell: CellArgs,
    /// Fiducial marker id (stored in the cell).
    #[arg(long)]
    pub fiducial_id: Option<i32>,
    /// Fiducial side (mm, the black square as printed).
    #[arg(long)]
    pub fiducial_mm: Option<f64>,
    /// Fiducial centre in the robot base frame, `X,Y,Z` (mm).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple)]
    pub fiducial_xyz_mm: Option<(f64, f64, f64)>,
    /// Fiducial orientation in the base frame, `ROLL,PITCH,YAW` (deg, fixed axes; 0,0,0 = lying flat).
    #[arg(long, value_name = "R,P,Y", value_parser = parse_triple)]
    pub fiducial_rpy_deg: Option<(f64, f64, f64)>,
    /// The registration JSON to write (default: `registration.json` beside the cell).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Options of `rpar calibrate-cube`.
#[derive(Args, Debug, Clone)]
pub struct CalibrateCubeArgs {
    /// The cell, camera and pairs.
    #[command(flatten)]
    pub cell: CellArgs,
    /// The marker that keeps its pose and defines the cube frame T.
    #[arg(long, default_value_t = 0)]
    pub dominant: i32,
    /// Warn about markers seen with another marker in fewer frames than this.
    #[arg(long, default_value_t = 5)]
    pub min_views: usize,
    /// The cube JSON to write (default: `cube.json` beside the cell).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Options of `rpar calibrate-tip`.
#[derive(Args, Debug, Clone)]
pub struct CalibrateTipArgs {
    /// The cell, camera and pairs.
    #[command(flatten)]
    pub cell: CellArgs,
    /// The cube JSON to write with the new tip (default: `cube.json` beside the cell).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Options of `rpar record`.
#[derive(Args, Debug, Clone)]
pub struct RecordArgs {
    /// The cell, camera and pairs.
    #[command(flatten)]
    pub cell: CellArgs,
    /// The recording folder to create (`left/`, `right/`, `poses.jsonl`).
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_triple(s: &str) -> Result<(f64, f64, f64), String> {
    let v: Vec<f64> = s.split(',').map(|p| p.trim().parse::<f64>().map_err(|_| format!("{p:?} is not a number"))).collect::<Result<_, _>>()?;
    match v[..] {
        [a, b, c] if v.iter().all(|x| x.is_finite()) => Ok((a, b, c)),
        _ => Err(format!("expected three finite numbers X,Y,Z, got {s:?}")),
    }
}

/// The cell of a command: loaded, or new for the marker-cube tracker; `--source` and `--calib` applied.
fn open_cell(args: &CellArgs) -> Result<Cell, String> {
    let mut cell = Cell::load_or_new(&args.cell, tools::PROVIDER_ID).map_err(|e| e.to_string())?;
    if let Some(s) = &args.source {
        cell.set_tracker_option("source", s);
    }
    if let Some(c) = &args.calib {
        let abs = std::path::absolute(c).map_err(|e| format!("{}: {e}", c.display()))?;
        cell.set_tracker_option("calib", &relative_to_cell(&args.cell, &abs));
    }
    Ok(cell)
}

/// `path` (absolute) as the cell stores it: relative to the cell's folder when inside it.
fn relative_to_cell(cell: &Path, path: &Path) -> String {
    let dir = std::path::absolute(folder_of(cell)).unwrap_or_else(|_| folder_of(cell).to_owned());
    path.strip_prefix(&dir).map(|p| p.display().to_string()).unwrap_or_else(|_| path.display().to_string())
}

/// The tracker configuration of a cell and the folders override.
fn tracker_config(args: &CellArgs, cell: &Cell, registry: &Registry) -> Result<ProviderConfig, String> {
    Ok(cell.tracker_for(&args.cell, registry).map_err(|e| e.to_string())?.config)
}

fn folders(args: &CellArgs) -> Option<(&Path, &Path)> {
    args.left_dir.as_deref().zip(args.right_dir.as_deref())
}

/// Stores `options` in the cell, saves it, and renders the report.
fn finish<R: serde::Serialize + std::fmt::Display>(args: &CellArgs, mut cell: Cell, outcome: tools::Outcome<R>) -> Result<String, String> {
    // The files are written at absolute paths (`default_out`): stored relative to the cell where they lie in its folder.
    let stored: Vec<(String, String)> = outcome.options.iter().map(|(k, v)| (k.clone(), relative_to_cell(&args.cell, Path::new(v)))).collect();
    for (k, v) in &stored {
        cell.set_tracker_option(k, v);
    }
    cell.save(&args.cell).map_err(|e| e.to_string())?;
    if args.json {
        let v = serde_json::json!({ "report": outcome.report, "wrote": outcome.wrote, "cell": args.cell, "options": stored });
        return serde_json::to_string(&v).map_err(|e| e.to_string());
    }
    Ok(format!("{}wrote {}; updated {}", outcome.report, outcome.wrote.display(), args.cell.display()))
}

/// The file a command writes, absolute (so that the option stored in the cell
/// does not depend on the working directory).
fn default_out(args: &CellArgs, given: &Option<PathBuf>, name: &str) -> PathBuf {
    let out = given.clone().unwrap_or_else(|| folder_of(&args.cell).join(name));
    std::path::absolute(&out).unwrap_or(out)
}

/// `rpar calibrate --cell`: the cell's tracker option `calib` set to `yaml`.
pub fn store_calibration(cell_file: &Path, yaml: &Path) -> Result<(), String> {
    let mut cell = Cell::load_or_new(cell_file, tools::PROVIDER_ID).map_err(|e| e.to_string())?;
    let abs = std::path::absolute(yaml).map_err(|e| format!("{}: {e}", yaml.display()))?;
    cell.set_tracker_option("calib", &relative_to_cell(cell_file, &abs));
    cell.save(cell_file).map_err(|e| e.to_string())
}

/// `rpar register`.
pub fn register(args: &RegisterArgs, registry: &Registry) -> Result<String, String> {
    let mut cell = open_cell(&args.cell)?;
    let given = (args.fiducial_id, args.fiducial_mm, args.fiducial_xyz_mm, args.fiducial_rpy_deg);
    if given != (None, None, None, None) {
        let old = cell.fiducial.clone();
        let f = CellFiducial {
            id: args.fiducial_id.or(old.as_ref().map(|f| f.id)).ok_or("--fiducial-id is needed: the cell has no fiducial yet")?,
            side_mm: args.fiducial_mm.or(old.as_ref().map(|f| f.side_mm)).ok_or("--fiducial-mm is needed: the cell has no fiducial yet")?,
            xyz_mm: args.fiducial_xyz_mm.or(old.as_ref().map(|f| f.xyz_mm)).ok_or("--fiducial-xyz-mm is needed: the cell has no fiducial yet")?,
            rpy_deg: args.fiducial_rpy_deg.or(old.as_ref().map(|f| f.rpy_deg)).unwrap_or((0.0, 0.0, 0.0)),
        };
        cell.fiducial = Some(f);
    }
    let Some(fiducial) = cell.fiducial.as_ref() else {
        return Err(format!(
            "{}: the cell has no fiducial: give --fiducial-id, --fiducial-mm and --fiducial-xyz-mm (and --fiducial-rpy-deg unless it lies flat, x along the base's x)",
            args.cell.cell.display()
        ));
    };
    let config = tracker_config(&args.cell, &cell, registry)?;
    let out = default_out(&args.cell, &args.out, "registration.json");
    let outcome = tools::register_cmd(&config, &Fiducial::from(fiducial), folders(&args.cell), args.cell.frames, &out).map_err(|e| e.to_string())?;
    finish(&args.cell, cell, outcome)
}

/// `rpar calibrate-cube`.
pub fn calibrate_cube(args: &CalibrateCubeArgs, registry: &Registry) -> Result<String, String> {
    let cell = open_cell(&args.cell)?;
    let config = tracker_config(&args.cell, &cell, registry)?;
    let out = default_out(&args.cell, &args.out, "cube.json");
    let outcome = tools::calibrate_cube_cmd(&config, args.dominant, args.min_views, folders(&args.cell), args.cell.frames, &out).map_err(|e| e.to_string())?;
    finish(&args.cell, cell, outcome)
}

/// `rpar calibrate-tip`.
pub fn calibrate_tip(args: &CalibrateTipArgs, registry: &Registry) -> Result<String, String> {
    let cell = open_cell(&args.cell)?;
    let config = tracker_config(&args.cell, &cell, registry)?;
    let out = default_out(&args.cell, &args.out, "cube.json");
    let outcome = tools::calibrate_tip_cmd(&config, folders(&args.cell), args.cell.frames, &out).map_err(|e| e.to_string())?;
    finish(&args.cell, cell, outcome)
}

/// `rpar record`.
pub fn record(args: &RecordArgs, registry: &Registry) -> Result<String, String> {
    let cell = open_cell(&args.cell)?;
    let mut config = tracker_config(&args.cell, &cell, registry)?;
    if let Some((l, r)) = folders(&args.cell) {
        config.options.insert("source".into(), format!("folders:{},{}", l.display(), r.display()));
    }
    let report = tools::record_cmd(&config, args.cell.frames, &args.out).map_err(|e| e.to_string())?;
    if args.cell.source.is_some() || args.cell.calib.is_some() {
        cell.save(&args.cell.cell).map_err(|e| e.to_string())?;
    }
    if args.cell.json {
        return serde_json::to_string(&report).map_err(|e| e.to_string());
    }
    Ok(report.to_string().trim_end().to_owned())
}
