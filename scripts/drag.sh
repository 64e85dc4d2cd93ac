#!/usr/bin/env bash
# The explicit and the implicit drag side by side on the flagship (issue #20 items 2 and 4,
# docs/performance.md "Implicit drag"): for each configuration integrator:drag:cfl of
# CONFIGS, the flagship at dx = 1 cm for T_END s (default 2): status, steps, dt range and wall
# time per simulated second from its summary.json; with ONSET=1 also `validate sheet_pile`
# (the default level: onset head against Terzaghi's) under it. The configurations run one
# after the other, REPEAT times (the cores' speed drifts by tens of per cent over minutes).
# Prints a markdown table; the runs stay under OUT (default target/drag).
#
#   scripts/drag.sh
#   CONFIGS="leapfrog:implicit:0.4" ONSET=1 scripts/drag.sh
#
# Environment: SEEPSPH (default target/release/seepsph), BACKEND (cpu), CONFIGS (default
# "predictor_corrector:explicit:0.2 predictor_corrector:implicit:0.4 leapfrog:explicit:0.2
# leapfrog:implicit:0.4"), T_END (2), DX (0.01), REPEAT (1), ONSET (unset), OUT.
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${SEEPSPH:-target/release/seepsph}
backend=${BACKEND:-cpu}
configs=${CONFIGS:-predictor_corrector:explicit:0.2 predictor_corrector:implicit:0.4 leapfrog:explicit:0.2 leapfrog:implicit:0.4}
t_end=${T_END:-2}
dx=${DX:-0.01}
repeat=${REPEAT:-1}
out=${OUT:-target/drag}
[ -x "$bin" ] || cargo build --release --bin seepsph
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
mkdir -p "$out"
field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d$2)" "$1"; }

echo "## Flagship, dx = $dx m, first $t_end s ($backend, $(date -u '+%Y-%m-%d %H:%M UTC'))"
echo
echo "| integrator | drag | cfl | status | steps | dt min–max, s | wall s per simulated s | onset Δh / Terzaghi |"
echo "|---|---|---|---|---|---|---|---|"
for rep in $(seq 1 "$repeat"); do
  for c in $configs; do
    IFS=: read -r s d cfl <<< "$c"
    r="$out/kodaka_${s}_${d}_${cfl}_$rep"
    "$bin" run cases/kodaka2001.toml --backend "$backend" --force --out "$r" --dx "$dx" \
      --set "run.t_end=$t_end" --set "run.cfl=$cfl" --set "run.integrator=$s" \
      --set "run.drag=$d" > "$r.log" 2>&1
    st=$(field "$r/summary.json" "['status']" 2>/dev/null | cut -c1-60)
    steps=$(field "$r/summary.json" "['steps']" 2>/dev/null)
    dts=$(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print('%.3e–%.3e' % (d['dt_min'], d['dt_max']))" "$r/summary.json" 2>/dev/null)
    w=$(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print('%.1f' % d['wall_s_per_simulated_s'])" "$r/summary.json" 2>/dev/null)
    onset="-"
    if [ -n "${ONSET:-}" ]; then
      v="$out/onset_${s}_${d}_${cfl}_$rep"
      "$bin" validate sheet_pile --backend "$backend" --integrator "$s" --drag "$d" \
        --cfl "$cfl" --out "$v" > "$v.log" 2>&1
      onset=$(python3 -c "
import json,sys
c=json.load(open(sys.argv[1]))['cases'][0]
k=[k for k in c['checks'] if 'Terzaghi' in k['measure']][0]
print('%.4f m, %.3f x (%s)' % (k['measured'], k['error'], 'pass' if c['pass'] else 'FAIL'))" "$v/validation.json" 2>/dev/null)
    fi
    echo "| $s | $d | $cfl | ${st:-?} | ${steps:-?} | ${dts:-?} | ${w:-?} | ${onset:-?} |"
  done
done
