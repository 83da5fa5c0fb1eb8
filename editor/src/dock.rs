//! The docked layout: every panel is a collapsible section of one
//! resizable, scrolling column at the right of the window; the 3-D / AR view
//! gets the rest ([`crate::status_bar::FreeArea`]) and is never covered.
//!
//! Each panel keeps its own system; the column is laid out first in the egui
//! pass (a slot per section, sized by what the section drew the frame
//! before), then each panel draws into its slot with [`Dock::section`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use bevy::prelude::*;
use bevy_egui::egui;
use serde::{Deserialize, Serialize};

/// The sections in column order, and whether each starts open.
pub const SECTIONS: [(&str, bool); 9] = [
    // Drawn only in a user-study trial (its clock, its rules, Finish).
    ("Study trial", true),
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
    /// Open sections (persisted with the width, see [`layout_file`]).
    pub open: BTreeMap<&'static str, bool>,
    heights: BTreeMap<&'static str, f32>,
    drawn: BTreeSet<&'static str>,
    drawn_now: BTreeSet<&'static str>,
    slots: BTreeMap<&'static str, egui::Rect>,
    clip: egui::Rect,
    /// Where the layout persists (`None`: not persisted).
    file: Option<PathBuf>,
    /// The layout as last read or written, and when it was written.
    stored: Layout,
    stored_at: Option<std::time::Instant>,
}

/// The persisted part of the layout (`layout.ron`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Column width (points).
    pub width: f32,
    /// Open sections by title.
    pub open: BTreeMap<String, bool>,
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
            file: None,
            stored: Layout { width: 440.0, open: SECTIONS.iter().map(|(t, o)| ((*t).to_owned(), *o)).collect() },
            stored_at: None,
        }
    }
}

/// The user's layout file: `$RPAR_LAYOUT_FILE`, else
/// `$XDG_CONFIG_HOME/rpar/layout.ron`, else `~/.config/rpar/layout.ron`.
pub fn layout_file() -> Option<PathBuf> {
    if let Some(f) = std::env::var_os("RPAR_LAYOUT_FILE") {
        return Some(PathBuf::from(f));
    }
    let config = std::env::var_os("XDG_CONFIG_HOME").map(PathBuf::from).or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(config.join("rpar/layout.ron"))
}

impl Dock {
    /// The dock with the layout stored in `file` (the defaults when it is
    /// missing or unreadable; a broken file is reported and replaced on the
    /// next change, never a start-up error).
    pub fn persisted(file: PathBuf) -> Self {
        let mut dock = Self { file: Some(file.clone()), ..Self::default() };
        match std::fs::read_to_string(&file) {
            Ok(text) => match ron::from_str::<Layout>(&text) {
                Ok(l) if l.width.is_finite() && (120.0..=4000.0).contains(&l.width) => dock.apply(l),
                Ok(l) => warn!("{}: width {} out of range; using the default layout", file.display(), l.width),
                Err(e) => warn!("{}: {e}; using the default layout", file.display()),
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => warn!("{}: {e}; using the default layout", file.display()),
        }
        dock
    }

    fn apply(&mut self, l: Layout) {
        self.width = l.width;
        for (title, _) in SECTIONS {
            if let Some(o) = l.open.get(title) {
                self.open.insert(title, *o);
            }
        }
        self.stored = self.layout_now();
    }

    /// The layout as it is now.
    pub fn layout_now(&self) -> Layout {
        Layout { width: (self.width * 2.0).round() / 2.0, open: self.open.iter().map(|(t, o)| ((*t).to_owned(), *o)).collect() }
    }

    /// Writes the layout when it changed (at most twice a second while it keeps changing).
    fn persist(&mut self) {
        let Some(file) = self.file.clone() else { return };
        let now = self.layout_now();
        if now == self.stored || self.stored_at.is_some_and(|t| t.elapsed().as_secs_f64() < 0.5) {
            return;
        }
        match write_layout(&file, &now) {
            Ok(()) => {}
            Err(e) => warn!("{}: {e}; the layout is not saved", file.display()),
        }
        self.stored = now;
        self.stored_at = Some(std::time::Instant::now());
    }
}

fn write_layout(file: &Path, layout: &Layout) -> std::io::Result<()> {
    if let Some(dir) = file.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let text = ron::ser::to_string_pretty(layout, ron::ser::PrettyConfig::new().struct_names(true)).map_err(std::io::Error::other)?;
    let tmp = file.with_extension("ron.tmp");
    std::fs::write(&tmp, text + "\n")?;
    std::fs::rename(&tmp, file)
}

impl Dock {
    /// Lays the column out in `root` (a panel at its right edge) and returns
    /// the rectangle it took. Sections not drawn last frame (hidden by a
    /// study profile, or not yet drawn) take no space.
    pub fn layout(&mut self, root: &mut egui::Ui) -> egui::Rect {
        self.drawn = std::mem::take(&mut self.drawn_now);
        self.slots.clear();
        // At most 40 % of the window, so a small window keeps its view.
        let width = self.width.min(0.4 * root.max_rect().width()).max(120.0);
        let response = egui::Panel::right("dock").resizable(true).default_size(width).max_size(0.6 * root.max_rect().width()).show(root, |ui| {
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
        // A width other than the one asked for is the user's drag (the
        // clamp to a small window is not a preference to keep).
        if (rect.width() - width).abs() > 1.0 {
            self.width = rect.width();
        }
        self.persist();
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
        let open = self.open.get(title).copied().unwrap_or(false);
        let top = ui.min_rect().top();
        let shown = egui::CollapsingHeader::new(egui::RichText::new(title).strong()).id_salt(("dock-section", title)).open(Some(open)).show(&mut ui, |ui| {
            ui.set_max_width(slot.width() - 12.0);
            add(ui);
        });
        if shown.header_response.clicked() {
            self.open.insert(title, !open);
        }
        self.heights.insert(title, (ui.min_rect().bottom() - top).max(HEADER));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_persists_and_a_broken_file_falls_back_to_the_default() {
        let dir = std::env::temp_dir().join(format!("rpar-layout-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let file = dir.join("rpar/layout.ron");
        let mut dock = Dock::persisted(file.clone());
        assert_eq!(dock.layout_now(), Dock::default().layout_now(), "no file: the defaults");
        dock.persist();
        assert!(!file.exists(), "an unchanged layout is not written");
        dock.width = 512.0;
        dock.open.insert("Session", true);
        dock.open.insert("Simulation", false);
        dock.persist();
        let again = Dock::persisted(file.clone());
        assert_eq!(again.width, 512.0);
        assert_eq!((again.open["Session"], again.open["Simulation"], again.open["Workflow"]), (true, false, true));
        for broken in ["Layout(width: 512.0", "Layout(width: 1e9, open: {})", "Layout(width: 300.0, open: {}, extra: 1)"] {
            std::fs::write(&file, broken).expect("write");
            assert_eq!(Dock::persisted(file.clone()).layout_now(), Dock::default().layout_now(), "{broken}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
