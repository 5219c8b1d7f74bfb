#!/usr/bin/env bash
# Installs the Debian 12 packages softwalk needs, only those that are missing.
# Idempotent: a second run installs nothing. Uses sudo when not run as root.
#   tools/setup-deps.sh          build, run and test dependencies
#   tools/setup-deps.sh --extra  also the optional tools (Xvfb, clang/libFuzzer)
set -euo pipefail

pkgs=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev liburdfdom-dev libyaml-cpp-dev libcli11-dev libspdlog-dev
  libmujoco-dev libqhull-dev          # MuJoCo's CMake target lists qhull's include dir
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev libjchart2d-java default-jdk-headless
  libnlopt-cxx-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libosmesa6-dev liblodepng-dev       # offscreen rendering and PNG output
  imagemagick                         # the rendered walk's GIF
  python3-numpy python3-matplotlib python3-yaml  # plots from logs, identification checks
  parallel                            # softwalk-campaign runs its tasks with GNU parallel
)
if [[ "${1:-}" == "--extra" ]]; then
  pkgs+=(xvfb xdotool clang-14 libfuzzer-14-dev libclang-rt-14-dev)  # lcm-spy screenshots, fuzzing
fi

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup-deps: all ${#pkgs[@]} packages present"
  exit 0
fi

SUDO=""
[[ $(id -u) -ne 0 ]] && SUDO="sudo"
echo "setup-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
