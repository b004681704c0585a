#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run every test, slow ones included, on one pytest-xdist
# worker per core (HRCSTUDY_TEST_WORKERS=0: in this process); a test file's tests stay on
# one worker, so its module fixtures are built once.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
VENV="${HRCSTUDY_VENV:-.venv}"
# shellcheck disable=SC1091
. "$VENV/bin/activate"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
python -m pytest -q -n "${HRCSTUDY_TEST_WORKERS:-auto}" --dist loadfile "$@"
