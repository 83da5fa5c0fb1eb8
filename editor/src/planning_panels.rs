//! The planning panels (bevy_egui): trajectory (κ, plots, unified outputs),
//! simulation (gains, playback, tuning hints), robot model, export, session.

use bevy::prelude::*;

/// Every planning panel.
pub struct PlanningPanelsPlugin;

impl Plugin for PlanningPanelsPlugin {
    fn build(&self, _app: &mut App) {}
}
