//! Runs one dynamics routine 200 000 times on the Scorbot (for `perf stat`
//! instruction counts, which unlike wall time do not depend on the load):
//! `dyn_count rnea|crba|aba|crba_cholesky [CALLS]`.
use rpar_robot_serial::{MAX_DOF, crba, load_robot, plugin::repo_assets_root, rnea};
use std::hint::black_box;

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "aba".into());
    let r = load_robot("scorbot-er7", &repo_assets_root()).expect("preset");
    let fc = rnea::FastChain::new(r.chain());
    let (q, qd, tau) = ([0.3, -0.5, 0.8, 0.4, 0.1], [0.2, -0.1, 0.3, 0.5, -0.4], [1.0, -0.5, 0.7, 0.2, 0.3]);
    let mut acc = 0.0;
    let calls: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(200_000);
    for _ in 0..calls {
        let mut out = [0.0; 5];
        match which.as_str() {
            "rnea" => rnea::rnea(&fc, black_box(&q), black_box(&qd), black_box(&tau), true, true, &mut out),
            "crba" => {
                let mut m = [[0.0; MAX_DOF]; MAX_DOF];
                crba::mass_matrix(&fc, black_box(&q), &mut m);
                out[0] = m[1][2];
            }
            "crba_cholesky" => {
                rnea::rnea(&fc, black_box(&q), black_box(&qd), &[0.0; 5], true, true, &mut out);
                for i in 0..5 {
                    out[i] = tau[i] - out[i];
                }
                let mut m = [[0.0; MAX_DOF]; MAX_DOF];
                crba::mass_matrix(&fc, black_box(&q), &mut m);
                crba::cholesky_solve(&mut m, 5, &mut out);
            }
            _ => {
                rpar_robot_serial::aba::forward_dynamics(&fc, black_box(&q), black_box(&qd), black_box(&tau), &mut out);
            }
        }
        acc += out[0];
    }
    println!("{acc}");
}
