#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run every test, slow ones included.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
VENV="${HRCSTUDY_VENV:-.venv}"
# shellcheck disable=SC1091
. "$VENV/bin/activate"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
python -m pytest -q "$@"
