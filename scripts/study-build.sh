#!/usr/bin/env bash
# Restricted user-study builds (thesis §6.6).
#   study-build.sh build PROFILE   a binary with only PROFILE's providers and
#                                  PROFILE built in: dist/study/rpar-NAME
#   study-build.sh check P1 P2 …   builds each profile's feature set (each
#                                  distinct set once), so none can rot.
# Both build rather than `cargo check`: a build shares every compiled
# dependency with the full build (editor/Cargo.toml pins the features that
# would differ), so it costs only the rpar crates, where a check would first
# check all of Bevy again. Afterwards the full binary is put back in place.
# The features come from the full binary (`rpar study features`), which
# maps each provider to the plugin crate it comes from.
set -euo pipefail
cd "$(dirname "$0")/.."
: "${CARGO_TARGET_DIR:=$HOME/.cache/rpar/target}"
export CARGO_TARGET_DIR
CARGO=${CARGO:-cargo}
rpar="$CARGO_TARGET_DIR/debug/rpar"
action=$1
shift
case "$action" in
build)
    profile=$(realpath "$1")
    features=$("$rpar" study features "$profile")
    name=$(basename "$profile" .ron)
    echo "study build of $name: features $features"
    RPAR_STUDY_PROFILE="$profile" $CARGO build -p rpar-editor --bin rpar --no-default-features --features "$features" \
        --message-format json-render-diagnostics >"$CARGO_TARGET_DIR/study-build-$name.json"
    exe=$(grep '"executable":"' "$CARGO_TARGET_DIR/study-build-$name.json" | sed 's/.*"executable":"\([^"]*\)".*/\1/' | tail -n 1)
    mkdir -p dist/study
    cp "$exe" "dist/study/rpar-$name"
    $CARGO test --workspace --no-run -q
    echo "dist/study/rpar-$name: $("dist/study/rpar-$name" --version)"
    ;;
check)
    # Every feature set first: each build below replaces target/debug/rpar.
    sets=()
    for profile in "$@"; do
        features=$("$rpar" study features "$profile")
        echo "$profile: features $features"
        case " ${sets[*]} " in *" $features "*) ;; *) sets+=("$features") ;; esac
    done
    for features in "${sets[@]}"; do
        echo "building with features $features only"
        $CARGO build -p rpar-editor --bin rpar --no-default-features --features "$features" -q
    done
    $CARGO test --workspace --no-run -q
    ;;
*)
    echo "usage: $0 build PROFILE | check PROFILE…" >&2
    exit 2
    ;;
esac
