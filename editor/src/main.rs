//! The `rpar` binary.

use std::process::ExitCode;
use std::sync::Arc;

use clap::Parser;
use rpar_editor::assets::assets_root;
use rpar_editor::builtins::builtin_registry;
use rpar_editor::cli::{Cli, Command, EditArgs, LibraryListing, edit_cell, edit_selection, edit_task, write_plugin_listing_with};
use rpar_editor::cmd_study::StudyCommand;
use rpar_editor::edit::{self, EditOptions};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let assets = assets_root();
    #[allow(unused_mut)] // without dynamic plugins nothing is added
    let mut registry = builtin_registry(&assets);
    #[cfg(feature = "dynamic-plugins")]
    let libraries: Vec<LibraryListing> = rpar_sdk::abi::host::load_plugins(&mut registry, &cli.plugins)
        .into_iter()
        .map(|l| LibraryListing { path: l.path, plugin: l.plugin, version: l.version, providers: l.providers, load_ms: l.load_time.as_secs_f64() * 1e3 })
        .collect();
    #[cfg(not(feature = "dynamic-plugins"))]
    let libraries: Vec<LibraryListing> = {
        if !cli.plugins.is_empty() {
            eprintln!("rpar: this build has no dynamic plugin support; --plugin is ignored");
        }
        Vec::new()
    };
    // No subcommand means `rpar edit` with its defaults.
    let command = match cli.command {
        Some(c) => c,
        None => match Cli::parse_from(["rpar", "edit"]).command {
            Some(c) => c,
            None => Command::Edit(EditArgs::default()),
        },
    };
    match command {
        Command::Plugins(args) => {
            let mut out = std::io::stdout().lock();
            match write_plugin_listing_with(&registry, &libraries, args.json, &mut out) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("rpar plugins: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Robot(args) => report("rpar robot", rpar_editor::cmd_robot::run(&args, &registry)),
        Command::Topp(args) => report("rpar topp", rpar_editor::cmd_topp::run(&args, &registry)),
        Command::Plan(args) => report("rpar plan", rpar_editor::cmd_plan::run_plan_command(&args, &registry)),
        Command::Export(args) => report("rpar export", rpar_editor::cmd_plan::run_export_command(&args, &registry)),
        Command::NewPlugin(args) => report("rpar new-plugin", rpar_editor::cmd_new_plugin::run(&args)),
        Command::Track(args) => report("rpar track", rpar_editor::cmd_track::run(&args, &registry)),
        #[cfg(feature = "tracker-markercube")]
        Command::Calibrate(args) => report("rpar calibrate", rpar_editor::cmd_track::calibrate(&args)),
        #[cfg(feature = "tracker-markercube")]
        Command::Register(args) => report("rpar register", rpar_editor::cmd_cell::register(&args, &registry)),
        #[cfg(feature = "tracker-markercube")]
        Command::CalibrateCube(args) => report("rpar calibrate-cube", rpar_editor::cmd_cell::calibrate_cube(&args, &registry)),
        #[cfg(feature = "tracker-markercube")]
        Command::CalibrateTip(args) => report("rpar calibrate-tip", rpar_editor::cmd_cell::calibrate_tip(&args, &registry)),
        #[cfg(feature = "tracker-markercube")]
        Command::Record(args) => report("rpar record", rpar_editor::cmd_cell::record(&args, &registry)),
        Command::Study(args) => match args.command {
            StudyCommand::Run(run) => report("rpar study run", rpar_editor::cmd_study::run(&run, registry)),
            StudyCommand::Report(r) => report("rpar study report", rpar_editor::cmd_study::report(&r)),
            StudyCommand::Features(f) => report("rpar study features", rpar_editor::cmd_study::features(&f, &registry)),
        },
        Command::Edit(_) if rpar_editor::cmd_study::is_study_build() => {
            let file = rpar_editor::cmd_study::built_profile().map(|p| p.display().to_string()).unwrap_or_default();
            eprintln!("rpar: this is a study build of {file}; run `rpar study run --participant ID`");
            ExitCode::from(2)
        }
        Command::Edit(args) if args.headless_script.is_some() => {
            let (Some(task), Some(script)) = (&args.task, &args.headless_script) else { return ExitCode::from(2) };
            let autosave = rpar_pipeline::session::autosave_dir();
            report("rpar edit", rpar_editor::headless::run_script(task, script, &autosave).map(|()| "script done".to_owned()))
        }
        Command::Edit(args) => {
            let selection = match edit_selection(&args, &assets, &registry) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("rpar edit: {e}");
                    return ExitCode::from(2);
                }
            };
            let options = EditOptions {
                screenshot: args.screenshot.clone(),
                screenshot_frame: args.screenshot_frame,
                size: args.size,
                task: edit_task(&args, &assets),
                autosave_dir: None,
                hide_panels: args.hide_panels,
                journal: true,
                cell: edit_cell(&args, &assets),
            };
            match edit::run(Arc::new(registry), selection, options) {
                bevy::app::AppExit::Success => ExitCode::SUCCESS,
                bevy::app::AppExit::Error(code) => ExitCode::from(code.get()),
            }
        }
    }
}

/// Prints a command's output, or its error prefixed with the command name.
#[allow(dead_code)] // unused when no command-line feature is compiled in
fn report(command: &str, result: Result<String, String>) -> ExitCode {
    match result {
        Ok(text) => {
            println!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{command}: {e}");
            ExitCode::FAILURE
        }
    }
}
