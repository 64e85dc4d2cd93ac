#!/usr/bin/env bash
# The CPU path's speed against its targets (issue #21 items 1 and 5, docs/performance.md
# "CPU passes"):
#   1. the dam break at about 21,000 particles (dx = 1.54 mm) and the flagship at about
#      64,000 (dx = 3 mm), each integrator of SCHEMES (default: the staggered leapfrog, the
#      default since 2026-12-25, and the leapfrog), `bench --passes` (particle-steps/s and
#      each pass's ms), REPEAT times, the best and the median rate and the fastest call of
#      each pass kept (the cores' speed drifts by up to 2 x over minutes here);
#   2. the cost growth: the flagship at dx = 1 cm, 5 mm, 2.5 mm and 1 mm (6,132 to 545,182
#      particles), `bench` fits time per step ∝ N^b (`cost growth` line).
# With BASE (another seepsph binary, e.g. one built from an older commit) each bench of part 1
# also runs on it, alternately, so the two are compared in one run.
# Prints markdown tables; the bench JSON stays under OUT (default target/cpu-speed).
#
#   scripts/cpu_speed.sh
#   BASE=/tmp/old-seepsph REPEAT=3 SKIP_GROWTH=1 scripts/cpu_speed.sh
#
# Environment: SEEPSPH (default target/release/seepsph), BASE, REPEAT (2), STEPS (200, part 1),
# SCHEMES ("staggered leapfrog"),
# GROWTH_STEPS (20), OUT; SKIP_GROWTH=1 leaves part 2 out.
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${SEEPSPH:-target/release/seepsph}
repeat=${REPEAT:-2}
steps=${STEPS:-200}
out=${OUT:-target/cpu-speed}
[ -x "$bin" ] || cargo build --release --bin seepsph
mkdir -p "$out"
bins=("new|$bin")
[ -n "${BASE:-}" ] && bins+=("base|$BASE")
runs=(
  "dam_break|cases/dam_break.toml|0.00154"
  "kodaka2001|cases/kodaka2001.toml|0.003"
)
echo "| binary | case | integrator | particles | best particle-steps/s | median | grid ms | density ms | momentum ms |"
echo "|---|---|---|---|---|---|---|---|---|"
for r in "${runs[@]}"; do
  IFS='|' read -r name case dx <<<"$r"
  for scheme in ${SCHEMES:-staggered leapfrog}; do
    for k in $(seq "$repeat"); do
      for b in "${bins[@]}"; do
        label=${b%%|*}
        "${b#*|}" bench --case "$case" --dx "$dx" --backend cpu --steps "$steps" \
          --set run.integrator="$scheme" --passes \
          --json "$out/$name.$scheme.$label.$k.json" >/dev/null 2>&1 ||
          echo "bench failed: $label $name $scheme" >&2
      done
    done
    for b in "${bins[@]}"; do
      label=${b%%|*}
      python3 - "$label" "$name" "$scheme" "$out"/"$name.$scheme.$label".*.json <<'EOF'
import json, sys
label, name, scheme, files = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
runs = [json.load(open(f))["results"][0] for f in files]
best = max(r["particle_steps_per_s"] for r in runs)
import statistics
median = statistics.median(r["particle_steps_per_s"] for r in runs)
ms = lambda p: min(q["ms_per_call"] for r in runs for q in r["passes"] if q["pass"] == p)
print(f"| {label} | {name} | {scheme} | {runs[0]['particles']:,} | {best:.3e} | "
      f"{median:.3e} | {ms('grid'):.2f} | {ms('density_strain_rate'):.2f} | {ms('momentum'):.2f} |")
EOF
    done
  done
done
if [ "${SKIP_GROWTH:-0}" != 1 ]; then
  echo
  "$bin" bench --dx 0.01,0.005,0.0025,0.001 --backend cpu --steps "${GROWTH_STEPS:-20}" \
    --json "$out/growth.json" 2>/dev/null | grep -E "^cpu|cost growth"
fi
