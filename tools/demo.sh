#!/usr/bin/env bash
# The main job on built-in data: build, then synthesize logs from a robot that differs from
# the paper's, identify it, build FMUs with the fitted parameters, run the closed loop
# through them, and write one report (out/demo/report.md, or the folder given).
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/prerequisites.sh
require_build_packages
cargo build --release --workspace
target/release/scara demo --out "${1:-out/demo}"
