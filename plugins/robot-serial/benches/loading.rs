//! Criterion benchmarks of loading robot descriptions: the shipped UR5 URDF
//! and, when `RPAR_BENCH_ROS_PACKAGES` names a folder holding the
//! `example-robot-data` package (e.g. the `cmeel.prefix/share` tree of the PyPI
//! wheel), its UR5 and Panda with every mesh (COLLADA visuals, STL collisions).
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use rpar_robot_serial::urdf::UrdfOptions;
use rpar_robot_serial::{SerialRobot, load_robot, plugin::repo_assets_root};

fn bench(c: &mut Criterion) {
    let assets = repo_assets_root();
    c.bench_function("load_ur5_shipped_urdf", |b| b.iter(|| load_robot("ur5", &assets).expect("ur5")));
    let Some(dir) = std::env::var_os("RPAR_BENCH_ROS_PACKAGES").map(std::path::PathBuf::from) else {
        eprintln!("RPAR_BENCH_ROS_PACKAGES unset: the example-robot-data benchmarks are skipped");
        return;
    };
    let root = dir.join("example-robot-data/robots");
    let packages = vec![("example-robot-data".to_owned(), dir.join("example-robot-data"))];
    let ur5 = root.join("ur_description/urdf/ur5_joint_limited_robot.urdf");
    let options = UrdfOptions { packages: packages.clone(), ..Default::default() };
    c.bench_function("load_ur5_example_robot_data_with_meshes", |b| b.iter(|| SerialRobot::load_urdf_with(&ur5, &options).expect("ur5")));
    let panda = root.join("panda_description/urdf/panda.urdf");
    let options = UrdfOptions { packages, tip: Some("panda_hand_tcp".into()), ..Default::default() };
    c.bench_function("load_panda_example_robot_data_with_meshes", |b| b.iter(|| SerialRobot::load_urdf_with(&panda, &options).expect("panda")));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
