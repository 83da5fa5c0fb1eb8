//! Task files and sessions (a session is a task file with events): parse,
//! validate, load the mode section, replay the events; when accepted, re-plan
//! without simulation and check that every number out is finite.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use rpar_pipeline::plan::{Planner, repo_assets_root};
use rpar_sdk::Registry;

fn registry() -> &'static Registry {
    static R: OnceLock<Registry> = OnceLock::new();
    R.get_or_init(|| rpar_builtins::builtin_registry(&repo_assets_root()))
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(planner) = Planner::from_task_str(text, "fuzz.ron", registry()) else { return };
    // Keep each run short: large grids are valid but slow, not a finding.
    if planner.task.plan.segments > 400 {
        return;
    }
    if let Ok(r) = planner.plan_context().replan(&*planner.mode, false) {
        assert!(r.samples.poses.iter().all(|p| p.is_finite()), "a non-finite sample pose");
        if let Some((_, t, _)) = &r.plan {
            assert!(t.duration.is_finite() && t.duration > 0.0, "duration {}", t.duration);
        }
    }
});
