//! The generator of the Case I task files (thesis §6.3.1, Fig. 6.3–6.4):
//! `assets/tasks/case1-pick-and-place.ron`, `case1-three-points.ron` and
//! `case1-three-points-insert.ron`.
//!
//! * `cargo test -p rpar-pipeline --test plan_tasks -- --ignored` rewrites
//!   the three files (deterministic: same bytes on every run);
//! * the ordinary test checks that the committed files equal the
//!   generator's output, so an edit by hand cannot drift from it.
//!
//! Geometry (mm, deg, in B; polar angle θ about the base axis, radius ρ):
//!
//! * pick and place points at ρ = 270, θ = ∓40°, z = 320;
//! * a demonstrated CFV (spheres of r0 = 45 mm every 5 mm along strokes)
//!   shaped like an inverted U: two narrow vertical *columns* above the pick
//!   and place points (three vertical strokes at θ = ±36°, ±40°, ±44°,
//!   ρ = 270, z 240 … 500) and a horizontal *arc* over the block (strokes at
//!   ρ ∈ {245, 270, 295}, z ∈ {370, 410, 450, 490}, θ −44° … 44°). The
//!   bounding cylinder (r = 30, h = 150, o 65 mm above E) fits in a column
//!   only within ≈ 15 mm of its strokes and in the arc only with E between
//!   z ≈ 410 and 470, so the inner corners between column and arc are outside
//!   the CFV;
//! * a 80 × 80 × 250 block on the table at θ = 0, ρ = 300 (the obstacle the
//!   object is carried over).
//!
//! Heights keep the upper arm near vertical and the elbow inside ±130°, as
//! the 10 N·m shoulder limit of the shipped Scorbot requires (gravity can be
//! held only within ≈ ±15° of vertical, assets/robots/scorbot-er7/README.md).
//!
//! Variants: six control points that climb a column, cross the arc and
//! descend the other column (feasible); three control points whose first
//! span cuts the left corner (leaves the CFV, Fig. 6.4(a)); and the same
//! three points plus a scripted probe log that inserts one point at the
//! corner, which drags the span back inside (Fig. 6.4(b)–(d)).
#![allow(missing_docs, clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::PathBuf;

const PICK_RHO: f64 = 270.0;
const PICK_THETA: f64 = 40.0;
const PICK_Z: f64 = 320.0;
const R0: f64 = 45.0;
const STEP: f64 = 5.0;
const COLUMN_THETAS: [f64; 3] = [36.0, 40.0, 44.0];
const COLUMN_Z: (f64, f64) = (240.0, 500.0);
const ARC_RHOS: [f64; 3] = [245.0, 270.0, 295.0];
const ARC_ZS: [f64; 4] = [370.0, 410.0, 450.0, 490.0];
const ARC_THETA: f64 = 44.0;
/// Arc strokes are polylines with a vertex every this many degrees.
const ARC_DTHETA: f64 = 2.0;

/// A point given in polar form (θ deg, ρ, z) as a RON mm triple.
fn polar(theta_deg: f64, rho: f64, z: f64) -> (f64, f64, f64) {
    let t = theta_deg.to_radians();
    (rho * t.cos(), rho * t.sin(), z)
}

fn triple(p: (f64, f64, f64)) -> String {
    // `+ 0.0` turns −0.0 into 0.0 so the text is stable.
    format!("({:.1}, {:.1}, {:.1})", p.0 + 0.0, p.1 + 0.0, p.2 + 0.0)
}

fn strokes() -> Vec<Vec<(f64, f64, f64)>> {
    let mut out = Vec::new();
    for sign in [-1.0, 1.0] {
        for &t in &COLUMN_THETAS {
            out.push(vec![polar(sign * t, PICK_RHO, COLUMN_Z.0), polar(sign * t, PICK_RHO, COLUMN_Z.1)]);
        }
    }
    let n = (2.0 * ARC_THETA / ARC_DTHETA).round() as usize;
    for &z in &ARC_ZS {
        for &rho in &ARC_RHOS {
            out.push((0..=n).map(|k| polar(-ARC_THETA + k as f64 * ARC_DTHETA, rho, z)).collect());
        }
    }
    out
}

/// A scripted probe event: (time s, tip (θ deg, ρ, z), action).
type Event = (f64, (f64, f64, f64), Option<&'static str>);

struct Variant {
    file: &'static str,
    comment: &'static str,
    /// Control points (θ deg, ρ, z).
    control_points: Vec<(f64, f64, f64)>,
    /// Scripted probe events: (time s, tip (θ, ρ, z), action).
    events: Vec<Event>,
    /// κ_τ and the PD gains (Kp, Kd) to plan and simulate with, instead of
    /// the thesis' start values (the demo: what `rpar plan`'s §4.5.3 loop found).
    tuned: Option<(f64, [f64; 5], [f64; 5])>,
}

/// The corner point the insertion adds (and the six-point path uses).
const CORNER: (f64, f64, f64) = (-36.0, 270.0, 418.0);

/// The six control points of case study I (and of the demo).
fn six_points() -> Vec<(f64, f64, f64)> {
    vec![(-40.0, 270.0, 380.0), CORNER, (-15.0, 270.0, 425.0), (15.0, 270.0, 425.0), (36.0, 270.0, 418.0), (40.0, 270.0, 380.0)]
}

fn variants() -> Vec<Variant> {
    let three = vec![(-40.0, 270.0, 335.0), (0.0, 270.0, 422.0), (36.0, 270.0, 418.0)];
    vec![
        Variant {
            file: "case1-pick-and-place.ron",
            comment: "Case study I (§6.3.1, Fig. 6.3): six control points up the left column, over the block along the arc, down the right column.",
            control_points: six_points(),
            events: Vec::new(),
            tuned: None,
        },
        Variant {
            file: "demo-pick-and-place.ron",
            comment: "The demo `rpar edit` opens: case study I at the κ_τ and PD gains the §4.5.3 loop of `rpar plan assets/tasks/case1-pick-and-place.ron` ends with (κ_τ = 2.51, try 5: completed, max m_u 0.997), so the first plan executes.",
            control_points: six_points(),
            events: Vec::new(),
            tuned: Some((2.51, [127.5, 72.25, 50.0, 20.0, 20.0], [70.0, 49.0, 50.0, 0.26, 0.2])),
        },
        Variant {
            file: "case1-three-points.ron",
            comment: "Case study I, Fig. 6.4(a): only three control points; the span from the first to the second cuts the left corner and leaves the CFV.",
            control_points: three.clone(),
            events: Vec::new(),
            tuned: None,
        },
        Variant {
            file: "case1-three-points-insert.ron",
            comment: "Case study I, Fig. 6.4(b)-(d): the three-point task plus a scripted probe log: the probe moves to the left corner (the gap is highlighted, eq. 4.4) and Insert adds a control point there.",
            control_points: three,
            events: vec![(0.0, CORNER, None), (0.5, CORNER, Some("Insert"))],
            tuned: None,
        },
    ]
}

fn render(v: &Variant) -> String {
    let mut s = String::new();
    let name = v.file.trim_end_matches(".ron");
    let _ = writeln!(s, "// {}", v.comment);
    let _ = writeln!(s, "// GENERATED by pipeline/tests/plan_tasks.rs (`cargo test -p rpar-pipeline --test plan_tasks -- --ignored`); edit the generator, not this file.");
    let _ = writeln!(s, "// Geometry: see the generator's module doc. Lengths mm, angles deg, in the base frame B.");
    s.push_str("Task(\n");
    let _ = writeln!(s, "    name: \"{name}\",");
    s.push_str("    robot: \"robot/scorbot-er7\",\n    mode: \"mode/pick-and-place\",\n");
    s.push_str("    interpolator: Some(\"interp/clamped-cubic\"),\n    optimizer: Some(\"optimizer/log-barrier\"),\n");
    s.push_str("    mode_section: PickPlaceSection(\n");
    let _ = writeln!(s, "        start_mm: {},", triple(polar(-PICK_THETA, PICK_RHO, PICK_Z)));
    let _ = writeln!(s, "        goal_mm: {},", triple(polar(PICK_THETA, PICK_RHO, PICK_Z)));
    let _ = writeln!(s, "        cfv: Sweep(radius_mm: {R0:.1}, step_mm: {STEP:.1}, strokes_mm: [");
    let st = strokes();
    for (i, stroke) in st.iter().enumerate() {
        let pts: Vec<String> = stroke.iter().map(|&p| triple(p)).collect();
        let _ = writeln!(s, "            [{}]{}", pts.join(", "), if i + 1 < st.len() { "," } else { "" });
    }
    s.push_str("        ]),\n");
    let cps: Vec<String> = v.control_points.iter().map(|&(t, r, z)| triple(polar(t, r, z))).collect();
    let _ = writeln!(s, "        control_points_mm: [{}],", cps.join(", "));
    s.push_str("        cylinder: (radius_mm: 30.0, height_mm: 150.0, origin_offset_mm: 65.0),\n");
    s.push_str("        obstacles: [\n");
    s.push_str("            Obstacle(name: \"block\", shape: Box(size_mm: (80.0, 80.0, 250.0)), xyz_mm: (300.0, 0.0, 125.0)),\n");
    s.push_str("        ],\n");
    s.push_str("        ik_seed_deg: Some([0.0, -90.0, 40.0, 50.0, 0.0]),\n");
    s.push_str("    ),\n");
    if v.events.is_empty() {
        s.push_str("    events: [],\n");
    } else {
        s.push_str("    events: [\n");
        for &(t, (th, r, z), action) in &v.events {
            let a = action.map(|a| format!(", action: Some({a})")).unwrap_or_default();
            let _ = writeln!(s, "        ScriptedEvent(time_s: {t:.1}, tip_mm: Some({}){a}),", triple(polar(th, r, z)));
        }
        s.push_str("    ],\n");
    }
    let kappa_tau = v.tuned.map_or(0.631, |t| t.0);
    let _ = writeln!(s, "    plan: (segments: 200, kappa_tau: {kappa_tau}, kappa_v: 2.51, ladder: true, period_s: 0.01),");
    // §4.5.3 on the thesis ladder at the 10 ms ACL tick, PD with gravity
    // feed-forward: with the plain PD the arm sags until the error builds the
    // holding torque, and no κ_τ of the ladder completes (the time-optimal
    // plan keeps the shoulder within 1 % of its 10 N·m bound at κ_τ = 2.51);
    // see pipeline/README.md.
    match v.tuned {
        Some((_, kp, kd)) => {
            let _ = writeln!(s, "    simulation: (law: PdGravity, kp: Some({kp:?}), kd: Some({kd:?})),");
        }
        None => s.push_str("    simulation: (law: PdGravity),\n"),
    }
    s.push_str(")\n");
    s
}

fn tasks_dir() -> PathBuf {
    rpar_pipeline::plan::repo_assets_root().join("tasks")
}

#[test]
#[ignore = "rewrites assets/tasks/case1-*.ron and demo-pick-and-place.ron; run with --ignored after changing the generator"]
fn generate_case1_tasks() {
    for v in variants() {
        let p = tasks_dir().join(v.file);
        std::fs::write(&p, render(&v)).unwrap();
        println!("wrote {}", p.display());
    }
}

#[test]
fn committed_case1_tasks_match_the_generator() {
    for v in variants() {
        let p = tasks_dir().join(v.file);
        let committed = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(
            committed == render(&v),
            "{} differs from the generator's output; run `cargo test -p rpar-pipeline --test plan_tasks -- --ignored`",
            p.display()
        );
    }
}

/// How deep the swept model stays inside the CFV along the planned path, and
/// how far it leaves it (m): the largest δ with every sample's cylinder inside
/// the CFV shrunk to r0 − δ, and the largest δ with some sample's cylinder
/// outside the CFV grown to r0 + δ (bisection on δ; 0 when neither holds).
fn cfv_margins(file: &str) -> (f64, f64) {
    use rpar_mode_pick_place::{BoundingCylinder, Cfv, PickPlaceSection};
    let path = tasks_dir().join(file);
    let planner = rpar_pipeline::plan::Planner::from_task(&path, &rpar_builtins::builtin_registry(&rpar_pipeline::plan::repo_assets_root())).unwrap();
    let replan = planner.replan().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let task: rpar_pipeline::plan::task::TaskFile = ron::from_str(&text).unwrap();
    let sec: PickPlaceSection = ron::from_str(task.mode_section.get_ron()).unwrap();
    let (r0, centres) = sec.cfv.spheres();
    let c = &sec.cylinder;
    let bc = BoundingCylinder::new(c.radius_mm * 1e-3, c.height_mm * 1e-3, c.origin_offset_mm * 1e-3, c.rings, c.around);
    let all_inside = |r: f64| {
        let cfv = Cfv::new(centres.clone(), r).unwrap();
        replan.samples.poses.iter().all(|p| bc.inside(&cfv, &p.iso))
    };
    let bisect = |ok: &dyn Fn(f64) -> bool| {
        let (mut lo, mut hi) = (0.0, 0.04);
        if !ok(lo) {
            return 0.0;
        }
        for _ in 0..20 {
            let mid = 0.5 * (lo + hi);
            if ok(mid) { lo = mid } else { hi = mid }
        }
        lo
    };
    let depth = bisect(&|d| all_inside(r0 - d));
    let excursion = bisect(&|d| !all_inside(r0 + d));
    (depth, excursion)
}

/// The geometry does what the test of `run_plan` relies on, with margin: the
/// six-point and the inserted paths stay ≥ 2 mm inside the CFV, the
/// three-point path leaves it by ≥ 5 mm (not a grazing sample).
#[test]
fn case1_paths_are_inside_or_outside_with_margin() {
    let (d6, _) = cfv_margins("case1-pick-and-place.ron");
    let (d3, e3) = cfv_margins("case1-three-points.ron");
    let (di, _) = cfv_margins("case1-three-points-insert.ron");
    println!("six points: {:.1} mm deep; three points: leaves by {:.1} mm; inserted: {:.1} mm deep", d6 * 1e3, e3 * 1e3, di * 1e3);
    assert!(d6 >= 0.002, "six-point path only {:.2} mm inside", d6 * 1e3);
    assert!(di >= 0.002, "inserted path only {:.2} mm inside", di * 1e3);
    assert!(d3 == 0.0 && e3 >= 0.005, "three-point path leaves by only {:.2} mm", e3 * 1e3);
}
