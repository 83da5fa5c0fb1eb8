//! The real editor window driven as a user drives it, by synthetic X key
//! and mouse events (`xdotool`): a blank page with the virtual probe, start
//! and goal placed, the free space demonstrated, three control points
//! created, the control law changed, the halt notice's suggestion (the
//! §4.5.3 loop's) applied with one click, the program exported — then the program file is checked
//! and the window's own screenshot (F12) must show the green path and no
//! halt notice.
//!
//! Needs a display and `xdotool` (the Makefile runs the suite under Xvfb and
//! installs it); skipped without them unless `RPAR_REQUIRE_DISPLAY=1`.
//! The clicks aim at the default dock layout of a 1280×800 window (the test
//! uses its own layout file); each step's screenshot is kept in the test's
//! folder when an assertion fails.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::thread::sleep;
use std::time::{Duration, Instant};

/// Where the probe starts (m, B): the pick point.
const START: &str = "0.25,-0.12,0.36";

struct Editor {
    child: Child,
    dir: PathBuf,
    shots: usize,
}

impl Drop for Editor {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn xdotool(args: &[&str]) {
    let status = Command::new("xdotool").args(args).status().expect("run xdotool");
    assert!(status.success(), "xdotool {args:?} failed");
}

fn available(program: &str) -> bool {
    Command::new(program).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok()
}

impl Editor {
    fn start(dir: &Path) -> Self {
        let child = Command::new(env!("CARGO_BIN_EXE_rpar"))
            .args(["edit", "--virtual-probe", "--no-task", "--size", "1280x800", "--tracker-option"])
            .arg(format!("start={START}"))
            .current_dir(dir)
            .env("RPAR_LAYOUT_FILE", dir.join("layout.ron"))
            .env("RPAR_AUTOSAVE_DIR", dir.join("autosave"))
            .env("RPAR_SCREENSHOT_DIR", dir)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(dir.join("rpar.log")).expect("log file"))
            .spawn()
            .expect("start rpar edit");
        let mut editor = Self { child, dir: dir.to_owned(), shots: 0 };
        // Ready when the window exists and answers F12 with a screenshot.
        let deadline = Instant::now() + Duration::from_secs(240);
        loop {
            assert!(Instant::now() < deadline, "the editor did not come up; see {}", dir.join("rpar.log").display());
            assert!(editor.child.try_wait().expect("wait").is_none(), "rpar edit exited; see {}", dir.join("rpar.log").display());
            let found = Command::new("xdotool").args(["search", "--name", "^rpar"]).output().expect("xdotool search");
            if found.status.success() && !found.stdout.is_empty() {
                let id = String::from_utf8_lossy(&found.stdout).lines().next().unwrap_or_default().to_owned();
                let _ = Command::new("xdotool").args(["windowfocus", &id]).status();
                xdotool(&["mousemove", "420", "400"]);
                if editor.try_screenshot(Duration::from_secs(5)).is_some() {
                    return editor;
                }
            }
            sleep(Duration::from_secs(2));
        }
    }

    fn key(&self, key: &str) {
        xdotool(&["key", key]);
        sleep(Duration::from_millis(500));
    }

    /// Holds `key` for `seconds`: the virtual probe moves 0.2 m/s.
    fn hold(&self, key: &str, seconds: f64) {
        xdotool(&["keydown", key]);
        sleep(Duration::from_secs_f64(seconds));
        xdotool(&["keyup", key]);
        sleep(Duration::from_millis(300));
    }

    fn click(&self, x: u32, y: u32) {
        xdotool(&["mousemove", &x.to_string(), &y.to_string()]);
        sleep(Duration::from_millis(400));
        xdotool(&["mousedown", "1"]);
        sleep(Duration::from_millis(150));
        xdotool(&["mouseup", "1"]);
        sleep(Duration::from_millis(500));
    }

    fn type_text(&self, text: &str) {
        xdotool(&["type", text]);
        sleep(Duration::from_millis(400));
    }

    /// F12, then the PNG the editor wrote, if it came within `wait`.
    fn try_screenshot(&mut self, wait: Duration) -> Option<Image> {
        let path = self.dir.join(format!("rpar-screenshot-{}.png", self.shots + 1));
        xdotool(&["key", "F12"]);
        let deadline = Instant::now() + wait;
        while Instant::now() < deadline {
            sleep(Duration::from_millis(300));
            // Written in full once it decodes.
            if let Some(image) = Image::read(&path) {
                self.shots += 1;
                return Some(image);
            }
        }
        None
    }

    fn screenshot(&mut self) -> Image {
        self.try_screenshot(Duration::from_secs(30)).expect("F12 screenshot")
    }
}

struct Image {
    width: usize,
    pixels: Vec<[u8; 3]>,
}

impl Image {
    fn read(path: &Path) -> Option<Self> {
        let (width, _, pixels) = common::try_read_png(path)?;
        Some(Self { width: width as usize, pixels })
    }

    fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        self.pixels[y * self.width + x]
    }

    /// Pixels of the lime path (possibly seen through the translucent CFV)
    /// in the rectangle `x0..x1 × y0..y1`.
    fn path_pixels(&self, (x0, y0, x1, y1): (usize, usize, usize, usize)) -> usize {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let [r, g, b] = self.pixel(x, y).map(i32::from);
                g > 150 && g > r + 60 && g > b + 40
            })
            .count()
    }

    /// Whether the simulation panel shows its red halt notice (at the top of
    /// the Simulation section when Workflow is folded).
    fn halt_notice(&self) -> bool {
        (880..1200).step_by(20).any(|x| {
            let [r, g, b] = self.pixel(x, 58);
            (100..=120).contains(&r) && g < 40 && b < 40
        })
    }
}

#[test]
fn a_blank_task_is_demonstrated_planned_simulated_and_exported_by_keys_and_mouse() {
    let have_display = std::env::var_os("DISPLAY").is_some() && available("xdotool");
    if !have_display {
        assert!(std::env::var_os("RPAR_REQUIRE_DISPLAY").is_none(), "RPAR_REQUIRE_DISPLAY is set but there is no DISPLAY or no xdotool");
        eprintln!("skipped: needs a DISPLAY and xdotool (make test runs it under Xvfb)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("rpar-window-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("test dir");
    let mut ed = Editor::start(&dir);

    // Parameters of the mode (Workflow ▸ parameters): CFV spheres of 100 mm,
    // a 20 mm bounding cylinder. Typed into the fields: the keys stay the
    // field's (Enter does not confirm the step, digits move nothing).
    ed.click(918, 239);
    ed.click(1064, 260);
    ed.type_text("100");
    ed.key("Return");
    ed.click(1064, 281);
    ed.type_text("20");
    ed.key("Return");

    // Start at the probe's start, goal 240 mm along +y.
    ed.key("space");
    ed.hold("d", 1.2);
    ed.key("space");
    ed.key("Page_Down");
    // The free space: four strokes along y, 60 mm apart in z, each from the
    // start pose (Home) so timing errors do not add up.
    for (vertical, seconds) in [(Some("q"), 0.3), (None, 0.0), (Some("e"), 0.3), (Some("e"), 0.6)] {
        ed.key("Home");
        if let Some(k) = vertical {
            ed.hold(k, seconds);
        }
        ed.hold("a", 0.3);
        ed.key("space");
        ed.hold("d", 1.8);
        ed.key("r");
    }
    ed.key("Page_Down");
    // Three control points above the line.
    for (along, up) in [(0.3, 0.3), (0.6, 0.4), (0.9, 0.3)] {
        ed.key("Home");
        ed.hold("d", along);
        ed.hold("e", up);
        ed.key("space");
    }
    sleep(Duration::from_secs(8));
    let planned = ed.screenshot();
    let path_px = planned.path_pixels((0, 0, 840, 776));
    assert!(path_px > 0, "no path drawn after the control points (screenshot {})", ed.shots);

    // Fold Workflow; PD + gravity as the control law; the halt notice's
    // one-click suggestion (the §4.5.3 loop's κ_τ and gains).
    ed.click(880, 11);
    ed.click(988, 229);
    ed.click(985, 275);
    sleep(Duration::from_secs(8));
    // Usually one click (the loop's κ_τ and gains); a geometry the loop
    // could not settle offers the halting joint's softer gains, one click each.
    for _ in 0..4 {
        if !ed.screenshot().halt_notice() {
            break;
        }
        ed.click(892, 101);
        sleep(Duration::from_secs(8));
    }
    let simulated = ed.screenshot();
    assert!(!simulated.halt_notice(), "the simulation still halts after the suggestion (screenshot {})", ed.shots);

    // Fold Simulation and Trajectory, open Export, allow the shipped
    // placeholder calibration, export.
    ed.click(897, 40);
    ed.click(896, 69);
    ed.click(886, 127);
    ed.click(874, 212);
    ed.click(890, 233);
    sleep(Duration::from_secs(3));
    let last = ed.screenshot();
    let program = dir.join("program.acl");
    let text = std::fs::read_to_string(&program).unwrap_or_else(|e| panic!("{}: {e} (screenshot {})", program.display(), ed.shots));
    assert!(text.contains("PLACEHOLDER ENCODER CALIBRATION"), "the placeholder warning is in the program");
    assert!(text.lines().count() > 50, "a program with its points");
    let green = last.path_pixels((0, 0, 840, 776));
    eprintln!("path pixels: {path_px} after planning, {green} at the end; screenshots in {}", dir.display());
    assert!(green >= 10, "the green path shows in the final screenshot ({green} px, screenshot {})", ed.shots);
    if std::env::var_os("RPAR_KEEP_TEST_OUTPUT").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
