//! The plugin door: registers `robot/scorbot-er7`, `robot/serial-chain` and
//! `robot/<name>` for every robot found as data ([`crate::discover`]).

use std::path::{Path, PathBuf};

use rpar_sdk::registry::RobotKind;
use rpar_sdk::{Origin, ProviderConfig, ProviderError, ProviderId, ProviderInfo, Registry, RegistryError, RobotModel, RparPlugin};

use crate::discover::{discover, robot_dirs};
use crate::info::load_robot;
use crate::model::SerialRobot;
use crate::urdf::UrdfOptions;

/// The robot-serial plugin. `assets_root` is the folder holding `robots/`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RobotSerialPlugin {
    /// The assets folder (`assets/` of the repository or installation).
    pub assets_root: PathBuf,
}

impl RobotSerialPlugin {
    /// A plugin reading presets from `assets_root/robots/`.
    pub fn new(assets_root: impl Into<PathBuf>) -> Self {
        Self { assets_root: assets_root.into() }
    }
}

fn provider_error(id: &str, e: impl std::fmt::Display) -> ProviderError {
    ProviderError { id: id.to_owned(), message: e.to_string() }
}

impl RparPlugin for RobotSerialPlugin {
    fn name(&self) -> &str {
        env!("CARGO_PKG_NAME")
    }

    fn build(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        const SCORBOT: &str = "robot/scorbot-er7";
        const GENERIC: &str = "robot/serial-chain";
        let root = self.assets_root.clone();
        registry.register::<RobotKind>(
            ProviderInfo::builtin(
                SCORBOT,
                env!("CARGO_PKG_NAME"),
                env!("CARGO_PKG_VERSION"),
                "Scorbot ER-VII (Table 6-1/6-2 of the thesis), 5-DOF, closed-form IK",
            )?,
            move |_cfg: &ProviderConfig| -> Result<Box<dyn RobotModel>, ProviderError> {
                let r = load_robot("scorbot-er7", &root).map_err(|e| provider_error(SCORBOT, e))?;
                Ok(Box::new(r))
            },
        )?;
        let root = self.assets_root.clone();
        registry.register::<RobotKind>(
            ProviderInfo::builtin(
                GENERIC,
                env!("CARGO_PKG_NAME"),
                env!("CARGO_PKG_VERSION"),
                "any serial chain from a robot.ron (D-H) or URDF; option `path` names the file, a robot folder or a preset id; `packages` (NAME=DIR;…) locates ROS packages; URDF trees: `tip` (link), `lock` (JOINT=VALUE;…)",
            )?
            .with_options(&["path", "packages", "tip", "lock"]),
            move |cfg: &ProviderConfig| -> Result<Box<dyn RobotModel>, ProviderError> {
                let path = cfg.get("path").ok_or_else(|| provider_error(GENERIC, "option `path` (robot.ron, .urdf or robot folder) is required"))?;
                let options = UrdfOptions::from_options(|k| cfg.get(k)).map_err(|e| provider_error(GENERIC, e))?;
                let r: SerialRobot = crate::info::load_robot_with(path, &root, &options).map_err(|e| provider_error(GENERIC, e))?;
                Ok(Box::new(r))
            },
        )?;
        self.register_found_robots(registry);
        Ok(())
    }
}

impl RobotSerialPlugin {
    /// Registers `robot/<name>` for every robot folder and URDF of
    /// [`crate::discover::robot_dirs`] (the Scorbot preset keeps its own
    /// provider); a name taken twice or an unusable one is a load error.
    fn register_found_robots(&self, registry: &mut Registry) {
        let (found, shadowed) = discover(&robot_dirs(&self.assets_root));
        let preset = self.assets_root.join("robots/scorbot-er7");
        for robot in found.into_iter().filter(|r| !r.file.starts_with(&preset)) {
            let id = format!("robot/{}", robot.name);
            let info = match ProviderId::parse(&id) {
                Ok(pid) => ProviderInfo {
                    id: pid,
                    version: env!("CARGO_PKG_VERSION").to_owned(),
                    origin: Origin::Data { path: robot.file.clone() },
                    description: format!("{} from {}; URDF options `tip`, `lock`, `packages`", robot.name, robot.file.display()),
                    options: ["tip", "lock", "packages"].map(str::to_owned).to_vec(),
                },
                Err(e) => {
                    let reason = format!("{}: {e}", robot.file.display());
                    registry.record_load_error(RegistryError::Load { file: robot.file, reason });
                    continue;
                }
            };
            let (file, root, pid) = (robot.file.clone(), self.assets_root.clone(), id.clone());
            let factory = move |cfg: &ProviderConfig| -> Result<Box<dyn RobotModel>, ProviderError> {
                let options = UrdfOptions::from_options(|k| cfg.get(k)).map_err(|e| provider_error(&pid, e))?;
                let r = crate::info::load_robot_with(&file.display().to_string(), &root, &options).map_err(|e| provider_error(&pid, e))?;
                Ok(Box::new(r))
            };
            if let Err(e) = registry.register::<RobotKind>(info, factory) {
                let reason = format!("{}: {e}", robot.file.display());
                registry.record_load_error(RegistryError::Load { file: robot.file, reason });
            }
        }
        for s in shadowed {
            let reason = format!("{}: a robot of this name is already provided by {}", s.file.display(), s.by.display());
            registry.record_load_error(RegistryError::Load { file: s.file, reason });
        }
    }
}

/// The repository's `assets/` folder as seen from this crate (for tests and tools).
pub fn repo_assets_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}
