//! Frame budget of the editor's main-world systems (issue 10): a
//! pick-and-place session with a CFV of 10⁵ spheres and a 200-segment path
//! while a control point is dragged — every frame the probe moves and the
//! highlighted point is moved to it (a path change, so a background re-plan
//! is scheduled). Headless (MinimalPlugins): the render world, which needs a
//! GPU, is not part of the figure; planning runs on the async compute pool
//! and is not part of it either — that is the point of running it there.

#![allow(clippy::unwrap_used)]

use bevy::diagnostic::{DiagnosticsStore, FrameTimeDiagnosticsPlugin};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Point3;
use rpar_editor::headless::headless_session_app;
use rpar_editor::interaction::PendingActions;
use rpar_editor::overlay_view::ActiveOverlay;
use rpar_sdk::{ProbeAction, Shape};

/// Case study I with its CFV replaced by ≈ 10⁵ spheres filling the same
/// region (a 2.5 mm lattice over the columns and the arc, 12 radii 5 mm apart).
fn task_with_dense_cfv() -> (String, usize) {
    let root = rpar_editor::assets::assets_root();
    let text = std::fs::read_to_string(root.join("tasks/case1-pick-and-place.ron")).unwrap();
    let mut centres = Vec::new();
    let step = 2.5;
    // The two columns (r ≈ 270 mm, ±40°) and the arc between them, z 240–500 mm.
    let mut angle = -42.0_f64;
    while angle <= 42.0 {
        let a = angle.to_radians();
        for m in 0..12 {
            let r = 242.5 + 5.0 * f64::from(m);
            let (x, y) = (r * a.cos(), r * a.sin());
            let column = angle.abs() >= 36.0;
            let (z0, z1) = if column { (240.0, 500.0) } else { (370.0, 490.0) };
            let mut z = z0;
            while z <= z1 {
                centres.push((x, y, z));
                z += step;
            }
        }
        angle += (step / 270.0_f64).to_degrees();
    }
    let n = centres.len();
    let list: Vec<String> = centres.iter().map(|(x, y, z)| format!("({x:.1},{y:.1},{z:.1})")).collect();
    let spheres = format!("cfv: Spheres(radius_mm: 45.0, centres_mm: [{}]),", list.join(","));
    let start = text.find("cfv: Sweep(").unwrap();
    let end = start + text[start..].find("control_points_mm").unwrap();
    (format!("{}{}\n        {}", &text[..start], spheres, &text[end..]), n)
}

fn frame_budget(c: &mut Criterion) {
    let (task, n) = task_with_dense_cfv();
    let dir = std::env::temp_dir().join(format!("rpar-frame-budget-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("dense.ron");
    std::fs::write(&path, task).unwrap();
    let (mut app, probe) = headless_session_app(&path, &dir.join("autosave")).unwrap();
    app.add_plugins(FrameTimeDiagnosticsPlugin::default());
    if let Some(f) = &app.world().resource::<rpar_editor::session::EditorSession>().load_failure {
        panic!("the dense task does not open: {}", f.message);
    }
    let spheres = app
        .world()
        .resource::<ActiveOverlay>()
        .overlay
        .items
        .iter()
        .find_map(|i| match &i.shape {
            Shape::Spheres { centres, .. } if i.id == "cfv" => Some(centres.len()),
            _ => None,
        })
        .unwrap();
    assert_eq!(spheres, n);
    eprintln!("CFV: {spheres} spheres (drawn as one union surface, built once)");
    // Drag the third control point (260.8, −69.9, 425) mm back and forth by ±5 mm.
    let base = Point3::new(0.2608, -0.0699, 0.425);
    let mut k = 0u64;
    c.bench_function(&format!("frame while dragging a control point, CFV {spheres} spheres, N = 200"), |b| {
        b.iter(|| {
            k += 1;
            let dz = 0.005 * ((k % 20) as f64 / 10.0 - 1.0);
            probe.set(Some(base + nalgebra::Vector3::new(0.0, 0.0, dz)));
            app.world_mut().resource_mut::<PendingActions>().0.push(ProbeAction::Primary);
            app.update();
        })
    });
    // Bevy's own frame-time diagnostic over the last frames of the run.
    if let Some(d) = app.world().resource::<DiagnosticsStore>().get(&FrameTimeDiagnosticsPlugin::FRAME_TIME) {
        eprintln!(
            "Bevy FrameTimeDiagnostics: mean {:.2} ms over the last {} frames, smoothed {:.2} ms",
            d.average().unwrap_or(f64::NAN),
            d.history_len(),
            d.smoothed().unwrap_or(f64::NAN)
        );
    }
}

/// Building the union surface of the dense CFV (done once per CFV change,
/// on the frame the CFV changes).
fn cfv_surface(c: &mut Criterion) {
    let (task, n) = task_with_dense_cfv();
    let start = task.find("centres_mm: [").unwrap() + "centres_mm: [".len();
    let end = start + task[start..].find(']').unwrap();
    let centres: Vec<Point3<f64>> = task[start..end]
        .split("),")
        .filter_map(|t| {
            let v: Vec<f64> = t.trim_matches(|ch| ch == '(' || ch == ')').split(',').filter_map(|x| x.parse().ok()).collect();
            (v.len() == 3).then(|| Point3::new(v[0] * 1e-3, v[1] * 1e-3, v[2] * 1e-3))
        })
        .collect();
    assert_eq!(centres.len(), n);
    c.bench_function(&format!("CFV union surface, {n} spheres, r0 = 45 mm"), |b| {
        b.iter(|| rpar_editor::cfv_surface::union_surface(&centres, 0.045, 0.045 / 2.5).unwrap().triangles.len())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = frame_budget, cfv_surface
}
criterion_main!(benches);
