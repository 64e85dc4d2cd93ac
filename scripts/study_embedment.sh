#!/usr/bin/env bash
# The shipped embedment study (docs/study.md): the flagship's pile and soil at dx = 1 cm with the
# embedment D = 3, 5, 7 and 10 cm (whole rows at dx = 1 cm: the tip sits on a lattice row), the onset head of each against Terzaghi's head for the same
# geometry. Usage: scripts/study_embedment.sh [SWEEP_DIR] (default target/study_embedment);
# running it again skips finished runs and resumes interrupted ones. It copies sweep.csv and
# design_chart.png to docs/study/.
#
# The same head history for every D: from dh = 5 cm (below the smallest Terzaghi head, 9 cm at
# D = 3 cm) rising 4 cm/s (the flagship's rate check: 4 cm/s moves the onset head by < 1 %) to
# dh = 43 cm (above the largest expected onset), in a tank raised to 70 cm to hold it; each run
# ends 0.5 s after its onset.
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:-target/study_embedment}
SEEPSPH=${SEEPSPH:-target/release/seepsph}
[ -x "$SEEPSPH" ] || cargo build --release
start=$(date +%s)
"$SEEPSPH" sweep cases/kodaka2001.toml \
  --vary sheet_pile_problem.embedment=0.03,0.05,0.07,0.10 \
  --set sheet_pile_problem.upstream_level=0.25 \
  --set sheet_pile_problem.rise_rate=0.04 \
  --set sheet_pile_problem.max_level=0.63 \
  --set sheet_pile_problem.pile_top=0.66 \
  --set tank.height=0.7 \
  --set failure.stop_after=0.5 \
  --set run.t_end=10 \
  --backend cpu --jobs "${JOBS:-2}" --out "$DIR"
"$SEEPSPH" collect "$DIR"
echo "study wall time $(( $(date +%s) - start )) s ($(nproc) cores, JOBS=${JOBS:-2})"
cp "$DIR/sweep.csv" "$DIR/design_chart.png" docs/study/
