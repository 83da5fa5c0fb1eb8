#!/usr/bin/env bash
# Builds the libFuzzer targets of every user-facing reader with the stable
# toolchain (RUSTC_BOOTSTRAP unlocks the sanitizer-coverage flags cargo-fuzz
# would pass on nightly) and runs each for SECONDS (default 60) on a copy of
# its seed corpus (the shipped files of that kind), printing the executions.
# Crates: plugins/robot-serial/fuzz (robot.ron, URDF) and fuzz/ (tasks and
# sessions, study profiles and logs, replay logs, joint paths, trajectories,
# the marker-cube tracker's cube / registration / recording / calibration /
# image files). Usage: scripts/fuzz.sh [SECONDS]
set -euo pipefail
seconds="${1:-60}"
root="$(cd "$(dirname "$0")/.." && pwd)"
target="${FUZZ_TARGET_DIR:-$HOME/.cache/rpar/fuzz-target}"
export RUSTC_BOOTSTRAP=1
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
triple=x86_64-unknown-linux-gnu
# --target keeps RUSTFLAGS off build scripts and proc macros, as cargo-fuzz does.
(cd "$root/plugins/robot-serial/fuzz" && CARGO_TARGET_DIR="$target" cargo build --release --bins --target "$triple")
(cd "$root/fuzz" && CARGO_TARGET_DIR="$target" cargo build --release --bins --features markercube --target "$triple")

# Seeds: target name → files.
a="$root/assets"
declare -A seeds=(
  [robot_ron]="$root/plugins/robot-serial/fuzz/corpus/robot_ron"
  [robot_urdf]="$root/plugins/robot-serial/fuzz/corpus/robot_urdf"
  [task]="$a/tasks"
  [study_profile]="$a/profiles"
  [replay_log]="$root/fuzz/corpus/replay_log"
  [joint_path]="$root/fuzz/corpus/joint_path"
  [trajectory]="$root/fuzz/corpus/trajectory"
  [markercube_files]="$a/tracking"
)
for t in robot_ron robot_urdf task study_profile replay_log joint_path trajectory markercube_files; do
  work="$(mktemp -d)"
  find "${seeds[$t]}" -maxdepth 1 -type f ! -name '*.md' -exec cp {} "$work"/ \;
  echo "== $t (${seconds} s)"
  "$target/$triple/release/$t" -max_total_time="$seconds" -rss_limit_mb=4096 -timeout=20 "$work" 2>&1 | grep -E "^(#[0-9]+ +DONE|Done [0-9]+ runs|==[0-9]+== ERROR|SUMMARY)" || true
  rm -rf "$work"
done
