#!/usr/bin/env bash
# Set up (scripts/setup.sh), then run both papers' simulated studies from their protocols
# to finished reports: data/gola_hrc/report/ and data/ergo_interactive/report/.
# Run it again and the studies resume (finished trials are kept, none is repeated).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
VENV="${HRCSTUDY_VENV:-.venv}"
# shellcheck disable=SC1091
. "$VENV/bin/activate"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
for study in gola_hrc ergo_interactive; do
  hrcstudy validate "protocols/$study.yaml"
  hrcstudy run "protocols/$study.yaml" --out "data/$study"
  hrcstudy report "data/$study"
done
echo "reports: data/gola_hrc/report/index.html, data/ergo_interactive/report/index.html"
