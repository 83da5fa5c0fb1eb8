//! Interactive budget: one orientation edit → ruled surface (200 samples) + swept check.

use criterion::{Criterion, criterion_group, criterion_main};
use rpar_interp_spline::{InterpScheme, SplineInterpolator};
use rpar_mode_path_follow::task::{PathFollowTask, replay};
use rpar_robot_serial::{load_robot, plugin::repo_assets_root};
use rpar_sdk::mode::ModeContext;

fn bench(c: &mut Criterion) {
    let robot = load_robot("scorbot-er7", &repo_assets_root()).expect("preset");
    let interp = SplineInterpolator::new(InterpScheme::ClampedCubic);
    let ctx = ModeContext { robot: Some(&robot), interpolator: Some(&interp) };
    let task = PathFollowTask::load(&repo_assets_root().join("tasks/case2-s-curve.ron")).expect("task");
    let (mut mode, _) = replay(&task, &ctx).expect("replays");
    let rot = mode.control_rotations()[2].expect("set");
    let other = rot * nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), 0.03);
    let mut flip = false;
    c.bench_function("orientation_edit_rebuild_and_check_200", |b| {
        b.iter(|| {
            flip = !flip;
            mode.set_orientation(2, if flip { &other } else { &rot }, &ctx).expect("valid edit");
        })
    });
    c.bench_function("rebuild_surface_and_check_200", |b| b.iter(|| mode.rebuild(&ctx).expect("rebuild")));
}

criterion_group!(benches, bench);
criterion_main!(benches);
