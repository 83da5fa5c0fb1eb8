//! The `rpar` command line.

use std::io::{self, Write};
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use rpar_sdk::registry::SelectedProvider;
use rpar_sdk::{ProviderConfig, ProviderKind, Registry, RegistryError, SDK_VERSION, Selection};
use serde::Serialize;

/// rpar: robot programming and dynamics-aware trajectory planning in augmented reality.
#[derive(Parser, Debug)]
#[command(name = "rpar", version = crate::cmd_study::version(), about, long_about = None)]
pub struct Cli {
    /// What to do; `edit` when omitted.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Load a plugin library (repeatable), besides those found in
    /// $RPAR_PLUGIN_PATH and ~/.local/share/rpar/plugins.
    #[arg(long = "plugin", value_name = "FILE", global = true)]
    pub plugins: Vec<PathBuf>,
}

/// A plugin library loaded at run time, for `rpar plugins`.
#[derive(Serialize, Debug, Clone)]
pub struct LibraryListing {
    /// The file.
    pub path: PathBuf,
    /// The plugin's name.
    pub plugin: String,
    /// Its version.
    pub version: String,
    /// Its providers.
    pub providers: Vec<String>,
    /// Time to open, check and register it (ms).
    pub load_ms: f64,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the interactive editor (the default).
    Edit(EditArgs),
    /// List every registered provider with kind, id, version and origin.
    Plugins(PluginsArgs),
    /// Inspect and script a robot model (`info`, `fk`, `ik`, `dynamics`).
    Robot(crate::cmd_robot::RobotArgs),
    /// Time-optimal parameterisation of a joint path with a registered optimiser.
    Topp(crate::cmd_topp::ToppArgs),
    /// Run a task file through the whole pipeline: path, checks, IK, TOPP, simulation, programs.
    Plan(crate::cmd_plan::PlanArgs),
    /// Run a registered tracker on stereo image pairs (one JSON measurement per pair).
    Track(crate::cmd_track::TrackArgs),
    /// Calibrate a stereo rig from ChArUco board image pairs (or write the printable board).
    #[cfg(feature = "tracker-markercube")]
    Calibrate(crate::cmd_track::CalibrateArgs),
    /// Register the cameras to the robot base from a fiducial seen in stereo pairs (updates a cell file).
    #[cfg(feature = "tracker-markercube")]
    Register(crate::cmd_cell::RegisterArgs),
    /// Refine the marker poses on the cube from a recorded sequence (updates a cell file).
    #[cfg(feature = "tracker-markercube")]
    CalibrateCube(crate::cmd_cell::CalibrateCubeArgs),
    /// Pivot-calibrate the probe tip from a sequence of the probe turned about it (updates a cell file).
    #[cfg(feature = "tracker-markercube")]
    CalibrateTip(crate::cmd_cell::CalibrateTipArgs),
    /// Record stereo pairs (and the tracked poses) from a cell's camera, for calibration and replay.
    #[cfg(feature = "tracker-markercube")]
    Record(crate::cmd_cell::RecordArgs),
    /// Write a trajectory as a controller program (acl, csv, json, urscript, krl, rapid).
    Export(crate::cmd_plan::ExportArgs),
    /// Create a plugin crate (robot, optimizer, interp, mode or tracker) that builds as it is.
    NewPlugin(crate::cmd_new_plugin::NewPluginArgs),
    /// User studies (thesis §6.6): locked trial sessions, their logs, the report.
    Study(crate::cmd_study::StudyArgs),
}

/// Options of `rpar edit`.
#[derive(Args, Debug, Default, Clone)]
pub struct EditArgs {
    /// Activate this provider instead of its kind's default (repeatable), e.g. `--use robot/scorbot-er7`.
    #[arg(long = "use", value_name = "ID")]
    pub providers: Vec<String>,
    /// Write a PNG screenshot of the window and exit.
    #[arg(long, value_name = "PATH")]
    pub screenshot: Option<PathBuf>,
    /// Frame at which the screenshot is taken.
    #[arg(long, default_value_t = 30)]
    pub screenshot_frame: u32,
    /// Window size in pixels, `WIDTHxHEIGHT`.
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Task or session file to open (default: the pick-and-place demo, assets/tasks/demo-pick-and-place.ron).
    #[arg(value_name = "TASK.ron")]
    pub task: Option<PathBuf>,
    /// Start from a blank page: a new, untitled task of the selected robot
    /// and mode (the mode's first step; "Save as task" keeps it).
    #[arg(long, conflicts_with = "task")]
    pub no_task: bool,
    /// Drive the probe with the mouse and keyboard (`tracker/virtual`)
    /// instead of the synthetic stereo camera.
    #[arg(long)]
    pub virtual_probe: bool,
    /// Hide every panel (a clean viewport).
    #[arg(long)]
    pub hide_panels: bool,
    /// Run the session without a window from a script of probe steps (JSON
    /// lines), one step per line read on stdin; for crash-safety tests.
    #[arg(long, hide = true, value_name = "SCRIPT.jsonl", requires = "task")]
    pub headless_script: Option<PathBuf>,
    /// Option of the tracker, `KEY=VALUE` (repeatable), e.g.
    /// `--tracker-option source=devices:0,1 --tracker-option calib=stereo.yaml`.
    #[arg(long = "tracker-option", value_name = "KEY=VALUE")]
    pub tracker_options: Vec<String>,
    /// Track with the tracker and camera of this cell file and use its robot
    /// (default: the opened task's `cell`, if it names one).
    #[arg(long, value_name = "cell.ron")]
    pub cell: Option<PathBuf>,
}

/// The tracker of the default run, as data: `assets/tracking/default-tracker.ron`
/// (a provider id and options, `${assets}` standing for the assets folder).
pub const DEFAULT_TRACKER_FILE: &str = "tracking/default-tracker.ron";

/// The tracker the default run selects: the provider and options of
/// [`DEFAULT_TRACKER_FILE`], when the file exists and names a registered
/// provider; `Ok(None)` otherwise (the registry's default tracker).
pub fn default_tracker(assets_root: &std::path::Path, registry: &Registry) -> Result<Option<SelectedProvider>, String> {
    let file = assets_root.join(DEFAULT_TRACKER_FILE);
    let Ok(text) = std::fs::read_to_string(&file) else { return Ok(None) };
    let mut sel: SelectedProvider = ron::from_str(&text).map_err(|e| format!("{}:{}: {}", file.display(), e.span.start, e.code))?;
    if registry.info(&sel.id).is_none() {
        return Ok(None);
    }
    let root = assets_root.display().to_string();
    for v in sel.config.options.values_mut() {
        *v = v.replace("${assets}", &root);
    }
    Ok(Some(sel))
}

/// The cell file a task names (`cell: "…"`, relative to the task), if the
/// task parses; a task that does not is reported by the session that opens it.
fn task_cell(task: &std::path::Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(task).ok()?;
    let file: rpar_pipeline::plan::task::TaskFile = ron::from_str(&text).ok()?;
    rpar_pipeline::plan::task_cell_path(&file, &task.display().to_string())
}

/// The cell file of `rpar edit`: `--cell`, else the opened task's `cell`.
pub fn edit_cell(args: &EditArgs, assets_root: &std::path::Path) -> Option<PathBuf> {
    args.cell.clone().or_else(|| edit_task(args, assets_root).and_then(|t| task_cell(&t)))
}

/// The provider selection of `rpar edit`: `--use` ids; the tracker from
/// `--virtual-probe` (`tracker/virtual`), `--use tracker/…` with
/// `--tracker-option`s, the cell's (`--cell`, or the task's `cell`; its
/// robot too unless `--use robot/…`), or the default run's tracker ([`default_tracker`]).
pub fn edit_selection(args: &EditArgs, assets_root: &std::path::Path, registry: &Registry) -> Result<Selection, String> {
    let mut selection = selection_from(&args.providers).map_err(|e| e.to_string())?;
    let cell_file = edit_cell(args, assets_root);
    let cell = match &cell_file {
        Some(f) => {
            let cell = rpar_sdk::cell::Cell::load(f).map_err(|e| e.to_string())?;
            let tracker = cell.tracker_for(f, registry).map_err(|e| e.to_string())?;
            if let Some(robot) = &cell.robot
                && !args.providers.iter().any(|p| p.starts_with("robot/"))
            {
                selection = selection.select(robot, ProviderConfig::default()).map_err(|e| e.to_string())?;
            }
            Some(tracker)
        }
        None => None,
    };
    let chosen = args.providers.iter().find(|p| p.starts_with("tracker/")).cloned();
    let mut options = ProviderConfig::default();
    for kv in &args.tracker_options {
        let (k, v) = kv.split_once('=').ok_or_else(|| format!("--tracker-option {kv:?}: expected KEY=VALUE"))?;
        options = options.with(k, v);
    }
    let (id, options) = match (args.virtual_probe, chosen, cell) {
        (true, _, _) => ("tracker/virtual".to_owned(), options),
        (false, Some(id), _) => (id, options),
        (false, None, Some(mut sel)) => {
            sel.config.options.extend(options.options);
            (sel.id, sel.config)
        }
        (false, None, None) if !args.tracker_options.is_empty() => return Err("--tracker-option needs a tracker: pass --use tracker/… too".into()),
        (false, None, None) => match default_tracker(assets_root, registry)? {
            Some(sel) => (sel.id, sel.config),
            None => return Ok(selection),
        },
    };
    selection = selection.select(&id, options).map_err(|e| e.to_string())?;
    Ok(selection)
}

/// The file `rpar edit` opens: the given one, none with `--no-task`, else
/// the demo (case study I at the κ_τ and gains its §4.5.3 loop found, so the
/// first plan executes).
pub fn edit_task(args: &EditArgs, assets_root: &std::path::Path) -> Option<PathBuf> {
    if args.no_task {
        return None;
    }
    Some(args.task.clone().unwrap_or_else(|| assets_root.join("tasks/demo-pick-and-place.ron")))
}

/// Options of `rpar plugins`.
#[derive(Args, Debug, Default, Clone)]
pub struct PluginsArgs {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub(crate) fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got {s:?}"))?;
    let dim = |v: &str| {
        v.parse::<u32>()
            .ok()
            .filter(|d| (64..=8192).contains(d))
            .ok_or_else(|| format!("{v:?} is not a size between 64 and 8192"))
    };
    Ok((dim(w)?, dim(h)?))
}

/// The selection given by repeated `--use ID`.
pub fn selection_from(ids: &[String]) -> Result<Selection, RegistryError> {
    ids.iter().try_fold(Selection::default(), |sel, id| {
        sel.select(id, ProviderConfig::default())
    })
}

#[derive(Serialize)]
struct KindListing<'a> {
    kind: ProviderKind,
    default: Option<&'a str>,
    providers: Vec<&'a rpar_sdk::ProviderInfo>,
}

#[derive(Serialize)]
struct PluginListing<'a> {
    rpar_version: &'a str,
    sdk_version: &'a str,
    kinds: Vec<KindListing<'a>>,
    libraries: &'a [LibraryListing],
    load_errors: Vec<String>,
}

/// Writes the `rpar plugins` listing: every kind, empty ones shown as such,
/// the default of each kind marked `*`, then any load errors.
pub fn write_plugin_listing(registry: &Registry, json: bool, out: &mut dyn Write) -> io::Result<()> {
    write_plugin_listing_with(registry, &[], json, out)
}

/// [`write_plugin_listing`] with the plugin libraries loaded at run time.
pub fn write_plugin_listing_with(registry: &Registry, libraries: &[LibraryListing], json: bool, out: &mut dyn Write) -> io::Result<()> {
    let listing = PluginListing {
        libraries,
        rpar_version: env!("CARGO_PKG_VERSION"),
        sdk_version: SDK_VERSION,
        kinds: ProviderKind::ALL
            .into_iter()
            .map(|kind| KindListing {
                kind,
                default: registry.default_id(kind).map(|i| i.as_str()),
                providers: registry.providers(kind).collect(),
            })
            .collect(),
        load_errors: registry.load_errors().iter().map(ToString::to_string).collect(),
    };
    if json {
        serde_json::to_writer_pretty(&mut *out, &listing)?;
        return writeln!(out);
    }
    writeln!(
        out,
        "rpar {} (sdk {}): registered providers, * = default",
        listing.rpar_version, listing.sdk_version
    )?;
    writeln!(out, "{:<10} {:<28} {:<9} {:<34} DESCRIPTION", "KIND", "ID", "VERSION", "ORIGIN")?;
    for k in &listing.kinds {
        if k.providers.is_empty() {
            writeln!(out, "{:<10} (none registered)", k.kind.prefix())?;
        }
        for p in &k.providers {
            let mark = if k.default == Some(p.id.as_str()) { "*" } else { " " };
            writeln!(
                out,
                "{:<10} {mark}{:<27} {:<9} {:<34} {}",
                k.kind.prefix(),
                p.id.as_str(),
                p.version,
                p.origin.to_string(),
                p.description
            )?;
        }
    }
    for l in listing.libraries {
        writeln!(out, "library {} ({} {}): {} provider(s), loaded in {:.2} ms", l.path.display(), l.plugin, l.version, l.providers.len(), l.load_ms)?;
    }
    if !listing.load_errors.is_empty() {
        writeln!(out, "load errors:")?;
        for e in &listing.load_errors {
            writeln!(out, "  {e}")?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use rpar_sdk::prelude::*;
    use rpar_sdk::registry::InterpolatorKind;
    use rpar_sdk::{InterpError, RparPlugin};

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn sizes_are_parsed_and_checked() {
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        assert!(parse_size("640").is_err());
        assert!(parse_size("10x480").is_err());
        assert!(parse_size("axb").is_err());
    }

    struct Dummy;
    impl Interpolator for Dummy {
        fn fit(&self, p: &[Point3<f64>], _: &FitOptions) -> Result<Box<dyn GeometricPath>, InterpError> {
            Err(InterpError::TooFewPoints { scheme: "dummy", needed: 2, got: p.len() })
        }
    }
    struct Broken;
    impl RparPlugin for Broken {
        fn name(&self) -> &str {
            "broken-plugin"
        }
        fn build(&self, _: &mut Registry) -> Result<(), RegistryError> {
            Err(RegistryError::InvalidId { id: "x".into(), reason: "demo".into() })
        }
    }

    #[test]
    fn listing_shows_every_kind_defaults_and_errors() {
        let mut r = Registry::new();
        let info = ProviderInfo::builtin("interp/dummy", "rpar-tests", "9.9.9", "a dummy").expect("id");
        r.register::<InterpolatorKind>(info, |_: &ProviderConfig| Ok(Box::new(Dummy) as Box<dyn Interpolator>))
            .expect("register");
        r.add_plugins(&[&Broken]);

        let mut text = Vec::new();
        write_plugin_listing(&r, false, &mut text).expect("write");
        let text = String::from_utf8(text).expect("utf-8");
        for kind in ["tracker", "mode", "robot", "optimizer"] {
            assert!(
                text.lines().any(|l| l.starts_with(kind) && l.contains("(none registered)")),
                "{kind} missing in\n{text}"
            );
        }
        let row = text.lines().find(|l| l.contains("interp/dummy")).expect("row");
        assert!(row.starts_with("interp") && row.contains("*interp/dummy"), "{row}");
        assert!(row.contains("9.9.9") && row.contains("builtin (rpar-tests)") && row.contains("a dummy"));
        assert!(text.contains("plugin broken-plugin failed to register"), "{text}");

        let mut json = Vec::new();
        write_plugin_listing(&r, true, &mut json).expect("write");
        let v: serde_json::Value = serde_json::from_slice(&json).expect("json");
        assert_eq!(v["kinds"].as_array().map(Vec::len), Some(5));
        let interp = v["kinds"]
            .as_array()
            .and_then(|ks| ks.iter().find(|k| k["kind"] == "interpolator"))
            .expect("interp kind");
        assert_eq!(interp["default"], "interp/dummy");
        assert_eq!(interp["providers"][0]["origin"]["builtin"]["crate_name"], "rpar-tests");
        assert_eq!(v["load_errors"].as_array().map(Vec::len), Some(1));
    }

    #[test]
    fn selection_rejects_bad_ids() {
        assert!(selection_from(&["robot/a".into(), "optimizer/b".into()]).is_ok());
        let err = selection_from(&["scorbot".into()]).unwrap_err();
        assert!(err.to_string().contains("expected kind/name"));
    }
}
