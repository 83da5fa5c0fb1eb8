//! The docked layout: every panel is a collapsible section of one
//! resizable, scrolling column at the right of the window; the 3-D / AR view
//! gets the rest ([`crate::status_bar::FreeArea`]) and is never covered.
//!
//! Each panel keeps its own system; the column is laid out first in the egui
//! pass (a slot per section, sized by what the section drew the frame
//! before), then each panel draws into its slot with [`Dock::section`].

use std::collections::{BTreeMap, BTreeSet};

use bevy::prelude::*;
use bevy_egui::egui;

/// The sections in column order, and whether each starts open.
pub const SECTIONS: [(&str, bool); 8] = [
    ("Workflow", true),
    ("Simulation", true),
    ("Trajectory", true),
    ("Session", false),
    ("Export", false),
    ("Robot model", false),
    ("Cell setup", false),
    ("Plugins", false),
];

/// Height of a section's header (points).
const HEADER: f32 = 22.0;

/// The column's state: its width, which sections were open, the slots of
/// this frame and the heights the sections drew last frame (header included).
#[derive(Resource, Debug, Clone)]
pub struct Dock {
    /// Width of the column (points), changed by dragging its edge.
    pub width: f32,
    /// Which sections were open when last drawn (egui keeps the state).
    pub open: BTreeMap<&'static str, bool>,
    heights: BTreeMap<&'static str, f32>,
    drawn: BTreeSet<&'static str>,
    drawn_now: BTreeSet<&'static str>,
    slots: BTreeMap<&'static str, egui::Rect>,
    clip: egui::Rect,
}

impl Default for Dock {
    fn default() -> Self {
        Self {
            width: 440.0,
            open: SECTIONS.iter().map(|(t, o)| (*t, *o)).collect(),
            heights: BTreeMap::new(),
            drawn: BTreeSet::new(),
            drawn_now: BTreeSet::new(),
            slots: BTreeMap::new(),
            clip: egui::Rect::NOTHING,
        }
    }
}

impl Dock {
    /// Lays the column out in `root` (a panel at its right edge) and returns
    /// the rectangle it took. Sections not drawn last frame (hidden by a
    /// study profile, or not yet drawn) take no space.
    pub fn layout(&mut self, root: &mut egui::Ui) -> egui::Rect {
        self.drawn = std::mem::take(&mut self.drawn_now);
        self.slots.clear();
        let response = egui::Panel::right("dock").resizable(true).default_size(self.width).show(root, |ui| {
            egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
                self.clip = ui.clip_rect();
                for (title, _) in SECTIONS {
                    if !self.drawn.contains(title) {
                        continue;
                    }
                    let height = self.heights.get(title).copied().unwrap_or(HEADER);
                    let (rect, _) = ui.allocate_exact_size(egui::vec2(ui.available_width(), height), egui::Sense::hover());
                    self.slots.insert(title, rect);
                    ui.add_space(4.0);
                }
            });
        });
        let rect = response.response.rect;
        self.width = rect.width();
        rect
    }

    /// Draws the section `title` into its slot: a collapsing header, then
    /// `add` when open. The first time a section draws it has no slot yet;
    /// it appears from the next frame.
    pub fn section(&mut self, ctx: &egui::Context, title: &'static str, add: impl FnOnce(&mut egui::Ui)) {
        self.drawn_now.insert(title);
        let Some(slot) = self.slots.get(title).copied() else { return };
        // The column's own layer, so the wheel over a section scrolls the column.
        let max = egui::Rect::from_min_size(slot.min, egui::vec2(slot.width(), f32::INFINITY));
        let mut ui = egui::Ui::new(ctx.clone(), egui::Id::new(("dock", title)), egui::UiBuilder::new().layer_id(egui::LayerId::background()).max_rect(max));
        ui.set_clip_rect(self.clip);
        let default_open = SECTIONS.iter().find(|(t, _)| *t == title).is_some_and(|(_, o)| *o);
        let top = ui.min_rect().top();
        let shown = egui::CollapsingHeader::new(egui::RichText::new(title).strong()).id_salt(("dock-section", title)).default_open(default_open).show(&mut ui, |ui| {
            ui.set_max_width(slot.width() - 12.0);
            add(ui);
        });
        self.open.insert(title, shown.body_returned.is_some());
        self.heights.insert(title, (ui.min_rect().bottom() - top).max(HEADER));
    }
}
