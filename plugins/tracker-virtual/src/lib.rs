//! # rpar-tracker-virtual
//!
//! `tracker/virtual`: a probe for users without a camera (§3.2.1's
//! interaction device, simulated). It is driven either by plain input events
//! ([`InputDelta`]: mouse motion, wheel, held keys — no Bevy types, the editor
//! translates its input into these) through [`VirtualProbe::apply`], or by
//! replaying a recorded pose log ([`PoseLog`], JSON lines).
//!
//! Provider configuration keys of `tracker/virtual`:
//!
//! | key | meaning | default |
//! |---|---|---|
//! | `replay` | path of a JSON-lines pose log to replay | none (interactive probe) |
//! | `loop` | `true` to loop the replay | `false` |
//! | `start` | initial tip position `x,y,z` (m, frame B) | `0.4,0,0.3` |
//!
//! ```
//! use rpar_sdk::prelude::*;
//! use rpar_tracker_virtual::{InputDelta, VirtualProbe};
//!
//! let mut probe = VirtualProbe::new(Point3::new(0.4, 0.0, 0.3));
//! probe.apply(&InputDelta { mouse_px: [100.0, 0.0], drag_translate: true, ..Default::default() });
//! let p = probe.poll(0.0).unwrap().unwrap();
//! assert!(p.tip_position().y > 0.0 && !p.stale);
//! ```
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod log;
pub mod probe;

pub use log::{LogError, PoseLog, PoseRecord, ReplayTracker};
pub use probe::{InputDelta, VirtualProbe};

use rpar_sdk::registry::TrackerKind;
use rpar_sdk::{ProviderConfig, ProviderError, ProviderInfo, Registry, RegistryError, RparPlugin, Tracker};

/// The provider id.
pub const PROVIDER_ID: &str = "tracker/virtual";

/// The plugin door: registers `tracker/virtual`.
#[derive(Clone, Copy, Debug, Default)]
pub struct TrackerVirtualPlugin;

impl RparPlugin for TrackerVirtualPlugin {
    fn name(&self) -> &str {
        env!("CARGO_PKG_NAME")
    }

    fn build(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        let info = ProviderInfo::builtin(
            PROVIDER_ID,
            env!("CARGO_PKG_NAME"),
            env!("CARGO_PKG_VERSION"),
            "virtual probe driven by mouse/keyboard events or a replayed pose log (no camera needed)",
        )?
        .with_options(&["replay", "loop", "start"]);
        registry.register::<TrackerKind>(info, |cfg: &ProviderConfig| -> Result<Box<dyn Tracker>, ProviderError> {
            create(cfg).map_err(|message| ProviderError { id: PROVIDER_ID.into(), message })
        })
    }
}

fn create(cfg: &ProviderConfig) -> Result<Box<dyn Tracker>, String> {
    if let Some(path) = cfg.get("replay") {
        let log = PoseLog::load(std::path::Path::new(path)).map_err(|e| e.to_string())?;
        let looping = match cfg.get("loop") {
            None | Some("false") => false,
            Some("true") => true,
            Some(o) => return Err(format!("loop {o:?}: expected true or false")),
        };
        return Ok(Box::new(ReplayTracker::new(log, looping)));
    }
    let start = match cfg.get("start") {
        None => nalgebra::Point3::new(0.4, 0.0, 0.3),
        Some(s) => {
            let v: Vec<f64> = s.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| format!("start {s:?}: expected x,y,z in metres"))?;
            match v.as_slice() {
                [x, y, z] if v.iter().all(|c| c.is_finite()) => nalgebra::Point3::new(*x, *y, *z),
                _ => return Err(format!("start {s:?}: expected three finite numbers x,y,z")),
            }
        }
    };
    Ok(Box::new(VirtualProbe::new(start)))
}
