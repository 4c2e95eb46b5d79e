#!/usr/bin/env bash
# Every test of the project: the Rust unit, doc and end-to-end tests (release mode, so the
# closed-loop tests run at full speed).
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --workspace --release
