#!/usr/bin/env bash
# Installs the Debian packages rpar needs to build, test and run, if any is
# missing. Idempotent: does nothing (and needs no network) when all are present.
set -euo pipefail

packages=(
  # Bevy / winit on X11
  pkg-config libudev-dev libxkbcommon-dev libwayland-dev libx11-dev
  libxcursor-dev libxi-dev libxrandr-dev
  # headless rendering for the screenshot test: Xvfb + Mesa's software Vulkan
  xvfb xauth mesa-vulkan-drivers libvulkan1
  # synthetic key and mouse events for the window test (editor/tests/window.rs)
  xdotool
  # OpenCV 4.6 (ArUco, calib3d) and clang for the opencv crate's bindings
  clang libclang-dev libopencv-dev libopencv-contrib-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "installing: ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
