#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run every test, slow ones included, on one pytest-xdist
# worker per core (HRCSTUDY_TEST_WORKERS=0: in this process). Work stealing: an idle worker
# takes tests from a busy one's queue, so one long file does not hold up the end (6 min 45 s
# on 2 cores, against 7 min 49 s with a file per worker and about 12 min in one process).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
VENV="${HRCSTUDY_VENV:-.venv}"
# shellcheck disable=SC1091
. "$VENV/bin/activate"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
python -m pytest -q -n "${HRCSTUDY_TEST_WORKERS:-auto}" --dist worksteal "$@"
