#!/usr/bin/env bash
# Install everything on a fresh Debian machine and run the demo scene end to end:
# deck -> LIGGGHTS (prepared bed, then the measuring run) -> trace.h5 + trace.png -> torque
# statistics + torque_distribution.png -> shear profile of the bed + profile.png -> report.html
#
#   bash scripts/demo.sh [RUN_DIR]        (default RUN_DIR: demo_run)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-demo_run}"
t0=$(date +%s)
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq liggghts liggghts-doc chromium libegl1 libegl-mesa0 libgl1-mesa-dri python3-pip > /dev/null
# Debian's own Python refuses system-wide pip installs (PEP 668) unless told otherwise
PIP_BREAK_SYSTEM_PACKAGES=1 python3 -m pip install -q -e '.[test]'
python3 -m couette_dem fbm --warm-up  # compile the fiber bundle kernels once, so no command pays it
start=$(date +%s)
echo "installed in $(( start - t0 )) s (apt-get, pip, the fiber bundle kernels)"
python3 -m couette_dem check scripts/demo.toml
python3 -m couette_dem run scripts/demo.toml --out "$out" --force
python3 -m couette_dem analyze "$out" --plot "$out/torque_distribution.png"
python3 -m couette_dem profile "$out" --plot "$out/profile.png"
python3 -m couette_dem report "$out"
echo "demo finished in $(( $(date +%s) - start )) s: $out/trace.h5, $out/trace.png, $out/torque_distribution.png, $out/profile.png, $out/report.html"
