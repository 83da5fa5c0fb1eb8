#!/usr/bin/env bash
# The target dir is shared by every clone (README, "A target dir shared by
# clones at different paths"). Cargo reuses a workspace crate built in another
# clone when that build is newer than this clone's files, and with it the
# other clone's absolute paths compiled in (env!("CARGO_MANIFEST_DIR")). So
# when the last build came from another path, this marks this clone's crate
# roots as changed (mtime only) and cargo rebuilds the workspace crates, not
# their dependencies.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-$HOME/.cache/rpar/target}"
stamp="$target/.rpar-checkout"
here="$(pwd -P)"
last="$(cat "$stamp" 2>/dev/null || true)"
if [ "$last" != "$here" ]; then
  if [ -n "$last" ]; then
    echo "target dir last built from $last: rebuilding the crates of $here"
  fi
  git ls-files -z -- ':(glob)**/src/lib.rs' ':(glob)**/src/main.rs' | xargs -0 -r touch
  mkdir -p "$target"
  echo "$here" > "$stamp"
fi
