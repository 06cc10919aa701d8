#!/usr/bin/env bash
# Sets up, builds, and runs the main job: the paper's Figure 4 case.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build
scripts/build.sh
exec "${BUILD_DIR:-build}"/cli/mecanum-sim compare examples/figure4-compare.json
