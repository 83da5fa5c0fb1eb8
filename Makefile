# rpar: `make run` opens the editor, `make test` runs the whole suite.
# Both install missing system packages first and share one persistent target
# directory outside the clone, so every build after the first is incremental.

CARGO_TARGET_DIR ?= $(HOME)/.cache/rpar/target
export CARGO_TARGET_DIR
CARGO ?= cargo
XVFB := xvfb-run -a -s "-screen 0 1280x1024x24"

.PHONY: deps build run test test-fast samples clippy doc fmt screenshot fuzz study-build study-check check-toppra

# System packages, then the target dir claimed for this clone (a build from a
# clone at another path is redone here: scripts/claim-target-dir.sh).
deps:
	@./scripts/install-deps.sh
	@./scripts/claim-target-dir.sh

# Built exactly as `make test` builds it (dev-dependencies take part in
# feature resolution there), so run and test share every compiled crate
# instead of building Bevy twice.
build: deps
	$(CARGO) test --workspace --no-run

run: build
	$(CARGO_TARGET_DIR)/debug/rpar edit

# The sample third-party plugins (tests/third-party): their own workspace,
# built as cdylibs into the shared target directory, where the editor's
# tests load them.
samples:
	$(CARGO) build --manifest-path tests/third-party/Cargo.toml

# The whole suite, the screenshot test included: under Xvfb (software
# Vulkan), since the test machine has no display.
test: deps samples
	$(XVFB) env RPAR_REQUIRE_DISPLAY=1 $(CARGO) test --workspace

# Bevy-free crates only: seconds, not minutes.
test-fast:
	$(CARGO) test --workspace --exclude rpar-editor

clippy: deps
	$(CARGO) clippy --workspace --all-targets

doc:
	$(CARGO) doc --workspace --no-deps

fmt:
	$(CARGO) fmt --all

# Screenshots of the editor window for the README: the default run, path
# following (case II, its ruled surface) and a halted simulation (case I at
# the thesis gains) with its notice. Each with a fresh dock layout.
SHOT = env RPAR_LAYOUT_FILE=$$(mktemp -u) $(XVFB) $(CARGO_TARGET_DIR)/debug/rpar edit --screenshot-frame 90
screenshot: build
	$(SHOT) --screenshot docs/img/editor.png
	$(SHOT) --screenshot docs/img/path-following.png assets/tasks/case2-s-curve.ron
	$(SHOT) --screenshot docs/img/halted.png assets/tasks/case1-pick-and-place.ron

# rpar's TOPP-RA against toppra + pinocchio (PyPI) on UR5 and Scorbot paths;
# a developer check, not part of `make test` (it needs the Python registry).
TOPPRA_VENV := $(HOME)/.cache/rpar/venv-toppra
check-toppra: build
	@test -x $(TOPPRA_VENV)/bin/python || python3 -m venv $(TOPPRA_VENV)
	@$(TOPPRA_VENV)/bin/python -c "import toppra, pinocchio" 2>/dev/null || $(TOPPRA_VENV)/bin/pip install -q toppra==0.6.10 pin==4.1.0
	$(TOPPRA_VENV)/bin/python scripts/check-toppra.py --rpar $(CARGO_TARGET_DIR)/debug/rpar

# libFuzzer on the robot.ron and URDF parsers, 60 s each (stable toolchain).
fuzz:
	./scripts/fuzz.sh 60

# A user-study build (thesis §6.6): a binary that links only the providers
# PROFILE uses and runs only that profile (`rpar --version` names it), in
# dist/study/. E.g. make study-build PROFILE=assets/profiles/pick-and-place-condition-1-limited.ron
study-build: build
	@test -n "$(PROFILE)" || { echo "usage: make study-build PROFILE=assets/profiles/NAME.ron"; exit 2; }
	./scripts/study-build.sh build "$(PROFILE)"

# Every shipped profile's restricted feature set still compiles.
study-check: build
	./scripts/study-build.sh check assets/profiles/*.ron
