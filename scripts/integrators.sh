#!/usr/bin/env bash
# The two integrators side by side (issue #20 item 4, docs/performance.md "Integrators"):
#   1. the largest stable Courant number: `validate hydrostatic` (1 s, pressure within its 2 %
#      and no particle out) at each cfl of HS_CFLS, and the flagship run for 2 s (status ok)
#      at each cfl of CFLS (above cfl 0.29 the flagship's dt is the explicit drag limit);
#   2. dt and wall time per simulated second of the flagship at dx = 1 cm (2 s) and 5 mm
#      (T5MM s, default 0.2: the cost per step is that of the whole run, the head only rises)
#      at the default cfl, from each run's summary.json; the two schemes one after the other
#      at each dx, REPEAT times (the cores' speed drifts by tens of per cent over minutes).
# Prints markdown tables; the runs stay under OUT (default target/integrators).
#
#   scripts/integrators.sh                      # both schemes, CPU
#   BACKEND=gpu CFLS="0.2 0.4" scripts/integrators.sh
#
# Environment: SEEPSPH (default target/release/seepsph), BACKEND (cpu), HS_CFLS
# ("0.2 0.3 0.4 0.5 0.6 0.7 0.8"), CFLS ("0.2 0.3 0.4 0.5 0.6"), SCHEMES ("predictor_corrector
# leapfrog"), T5MM (0.2), REPEAT (1), OUT; SKIP_CFL=1 or SKIP_WALL=1 leave a part out.
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${SEEPSPH:-target/release/seepsph}
backend=${BACKEND:-cpu}
cfls=${CFLS:-0.2 0.3 0.4 0.5 0.6}
hs_cfls=${HS_CFLS:-0.2 0.3 0.4 0.5 0.6 0.7 0.8}
repeat=${REPEAT:-1}
schemes=${SCHEMES:-predictor_corrector leapfrog}
t5=${T5MM:-0.2}
out=${OUT:-target/integrators}
[ -x "$bin" ] || cargo build --release --bin seepsph
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
mkdir -p "$out"
field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d$2)" "$1"; }

if [ -z "${SKIP_CFL:-}" ]; then
echo "## Largest stable cfl ($backend, $(date -u '+%Y-%m-%d %H:%M UTC'))"
echo
echo "| integrator | cfl | hydrostatic 1 s: pressure error (≤ 2 %), pass | flagship 2 s at dx = 1 cm: status, steps, wall s |"
echo "|---|---|---|---|"
for s in $schemes; do
  for c in $(echo $hs_cfls $cfls | tr ' ' '\n' | sort -un); do
    hs="-"; hp="-"
    if echo " $hs_cfls " | grep -q " $c "; then
      v="$out/hs_${s}_$c"
      "$bin" validate hydrostatic --backend "$backend" --integrator "$s" --cfl "$c" \
        --out "$v" > "$v.log" 2>&1
      hs=$(field "$v/validation.json" "['cases'][0]['checks'][0]['measured']" 2>/dev/null)
      hp=$(field "$v/validation.json" "['pass']" 2>/dev/null)
    fi
    pile="-"
    if echo " $cfls " | grep -q " $c "; then
      r="$out/kodaka_${s}_$c"
      "$bin" run cases/kodaka2001.toml --backend "$backend" --force --out "$r" \
        --set run.t_end=2 --set "run.cfl=$c" --set "run.integrator=$s" > "$r.log" 2>&1
      st=$(field "$r/summary.json" "['status']" 2>/dev/null | cut -c1-60)
      steps=$(field "$r/summary.json" "['steps']" 2>/dev/null)
      wall=$(field "$r/summary.json" "['wall_s']" 2>/dev/null)
      pile="${st:-?}, ${steps:-?}, ${wall:-?}"
    fi
    echo "| $s | $c | ${hs:-?}, ${hp:-?} | $pile |"
  done
done
echo
fi
[ -n "${SKIP_WALL:-}" ] && exit 0
echo "## Wall time per simulated second, flagship at the default cfl ($backend, $(date -u '+%Y-%m-%d %H:%M UTC'))"
echo
echo "| integrator | dx | t_end s | steps | dt_min … dt_max s | wall s | wall s per simulated s | particle-steps/s |"
echo "|---|---|---|---|---|---|---|---|"
for dx in 0.01 0.005; do
  t=2
  [ "$dx" = 0.005 ] && t=$t5
  for k in $(seq "$repeat"); do
    for s in $schemes; do
      r="$out/wall_${s}_${dx}_$k"
      "$bin" run cases/kodaka2001.toml --backend "$backend" --force --out "$r" --dx "$dx" \
        --t-end "$t" --set "run.integrator=$s" > "$r.log" 2>&1
      f() { field "$r/summary.json" "$1" 2>/dev/null; }
      printf '| %s | %s | %s | %s | %.3g … %.3g | %.1f | %.1f | %.3g |\n' "$s" "$dx" "$t" \
        "$(f "['steps']")" "$(f "['dt_min']")" "$(f "['dt_max']")" "$(f "['wall_s']")" \
        "$(f "['wall_s_per_simulated_s']")" "$(f "['particle_steps_per_s']")"
    done
  done
done
