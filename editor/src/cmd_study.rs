//! `rpar study run | report | features`: user studies (thesis §6.6).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use clap::{Args, Subcommand};
use rpar_sdk::Registry;
use rpar_study::LoadedProfile;

use crate::edit::EditOptions;

include!(concat!(env!("OUT_DIR"), "/study_build.rs"));

/// Options of `rpar study`.
#[derive(Args, Debug, Clone)]
pub struct StudyArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: StudyCommand,
}

/// `rpar study` subcommands.
#[derive(Subcommand, Debug, Clone)]
pub enum StudyCommand {
    /// Open the editor locked to a condition profile and log the trial.
    Run(RunArgs),
    /// Read every trial log in a folder and write the study report (CSV, SVG).
    Report(ReportArgs),
    /// Print the cargo features of a build that links only a profile's providers.
    Features(FeaturesArgs),
}

/// Options of `rpar study run`.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// The condition profile (default in a study build: the built-in one).
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Anonymised participant id, e.g. P07 (never a name).
    #[arg(long)]
    pub participant: String,
    /// Folder of the trial logs.
    #[arg(long, default_value = "study-logs")]
    pub out: PathBuf,
    /// Window size in pixels, `WIDTHxHEIGHT`.
    #[arg(long, default_value = "1280x800", value_parser = crate::cli::parse_size)]
    pub size: (u32, u32),
    /// Write a PNG screenshot at `--screenshot-frame` and exit (the trial log stays).
    #[arg(long, value_name = "PATH")]
    pub screenshot: Option<PathBuf>,
    /// Frame at which the screenshot is taken.
    #[arg(long, default_value_t = 30)]
    pub screenshot_frame: u32,
    /// End the trial at once (for screenshots of the questionnaire).
    #[arg(long, hide = true)]
    pub finish_at_start: bool,
}

/// Options of `rpar study report`.
#[derive(Args, Debug, Clone)]
pub struct ReportArgs {
    /// Folder with the trial logs (`*.jsonl`).
    pub logs: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// Options of `rpar study features`.
#[derive(Args, Debug, Clone)]
pub struct FeaturesArgs {
    /// The condition profile.
    pub profile: PathBuf,
}

/// The version line: the package version, and in a study build the profile.
pub fn version() -> &'static str {
    static LINE: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    LINE.get_or_init(|| match STUDY_PROFILE {
        None => env!("CARGO_PKG_VERSION").to_owned(),
        Some((file, text)) => format!("{} (study build: {file}, BLAKE3 {})", env!("CARGO_PKG_VERSION"), blake3_hex(text)),
    })
}

fn blake3_hex(text: &str) -> String {
    rpar_study::profile::content_hash(text.as_bytes())
}

/// The profile of `rpar study run`: the given file, which in a study build
/// must be the built-in one, unchanged.
fn run_profile(args: &RunArgs) -> Result<LoadedProfile, String> {
    let path = match (&args.profile, STUDY_PROFILE) {
        (Some(p), None) => p.clone(),
        (None, None) => return Err("--profile is required (e.g. assets/profiles/pick-and-place-condition-1-limited.ron)".into()),
        (given, Some((file, _))) => {
            let built = PathBuf::from(file);
            if let Some(p) = given
                && std::fs::canonicalize(p).ok().as_ref() != Some(&built)
            {
                return Err(format!("this is a study build of {file}; it runs no other profile"));
            }
            built
        }
    };
    let loaded = LoadedProfile::load(&path).map_err(|e| e.to_string())?;
    if let Some((file, text)) = STUDY_PROFILE
        && loaded.hash != blake3_hex(text)
    {
        return Err(format!("{file} changed since this study build (its BLAKE3 differs): rebuild with make study-build"));
    }
    Ok(loaded)
}

/// `rpar study run`: the editor in the profile, until the window closes.
pub fn run(args: &RunArgs, registry: Registry) -> Result<String, String> {
    crate::study::check_participant(&args.participant).map_err(|e| e.to_string())?;
    let profile = run_profile(args)?;
    let selection = crate::study::profile_selection(&profile.profile)?;
    let options = EditOptions {
        screenshot: args.screenshot.clone(),
        screenshot_frame: args.screenshot_frame,
        size: args.size,
        task: Some(profile.task.clone()),
        autosave_dir: None,
        hide_panels: false,
        // A trial starts from the profile's task, never from a journal.
        journal: false,
        cell: None,
    };
    let mut app = crate::edit::build_app(Arc::new(registry), selection, options);
    let log = crate::study::log_path(&args.out, &args.participant, &profile.profile.name);
    let run = crate::study::start_trial(&mut app, profile, &args.participant, &log).map_err(|e| e.to_string())?;
    app.add_plugins(crate::study_panel::StudyPanelPlugin);
    if args.finish_at_start {
        app.world_mut().resource_mut::<crate::study::StudyCommands>().0.push(crate::study::StudyCommand::Finish);
    }
    eprintln!("rpar study: participant {} in {}; logging to {}", run.participant, run.profile.profile.name, run.log_path.display());
    match app.run() {
        bevy::app::AppExit::Success => Ok(format!("trial log: {}", run.log_path.display())),
        bevy::app::AppExit::Error(code) => Err(format!("the editor exited with status {code}; the trial log {} holds every record written", run.log_path.display())),
    }
}

/// `rpar study report`.
pub fn report(args: &ReportArgs) -> Result<String, String> {
    let r = rpar_study::report(&args.logs, &args.out).map_err(|e| e.to_string())?;
    let mut text = format!("{} trials read from {}\n", r.trials.len(), args.logs.display());
    for s in &r.summaries {
        text += &format!("{s}\n");
    }
    for c in &r.comparisons {
        text += &format!("{c}\n");
    }
    for t in &r.torn {
        text += &format!("note: {} ends in a torn record (its complete records were used)\n", t.display());
    }
    text += &format!("wrote {} files to {}", r.written.len(), args.out.display());
    Ok(text)
}

/// `rpar study features`: one line, comma-separated.
pub fn features(args: &FeaturesArgs, registry: &Registry) -> Result<String, String> {
    let loaded = LoadedProfile::load(&args.profile).map_err(|e| e.to_string())?;
    let features = loaded.profile.cargo_features(registry, &args.profile.display().to_string()).map_err(|e| e.to_string())?;
    Ok(features.join(","))
}

/// Whether this binary is a study build.
pub fn is_study_build() -> bool {
    STUDY_PROFILE.is_some()
}

/// The built-in profile's file, in a study build.
pub fn built_profile() -> Option<&'static Path> {
    STUDY_PROFILE.map(|(f, _)| Path::new(f))
}
