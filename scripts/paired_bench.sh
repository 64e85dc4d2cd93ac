#!/usr/bin/env bash
# Two or more seepsph binaries compared in one run, robust to the cores' drift (issue #21,
# docs/performance.md "Narrower cells"): `bench --passes` on each binary in turn, REPEAT
# rounds; each round's figures are divided by the first binary's of the same round (runs
# seconds apart see the same cores), and the median of those ratios is printed per binary: the
# rate (particle-steps/s) and the ms per step of the grid, density and momentum passes. A
# ratio of the rate above 1, or of a pass below 1, is a gain; its spread across rounds is
# printed as min-max.
#
#   scripts/paired_bench.sh /tmp/base-seepsph target/release/seepsph
#   CASE=cases/kodaka2001.toml DX=0.005 STEPS=800 THREADS=2 REPEAT=3 scripts/paired_bench.sh A B
#   BACKEND=gpu scripts/paired_bench.sh A B        (XDG_RUNTIME_DIR and WGPU_BACKEND as for bench)
#
# Environment: CASE (cases/dam_break.toml), DX (0.00154), STEPS (200), THREADS (cpu: 2),
# BACKEND (cpu), REPEAT (6), OUT (target/paired-bench; the bench JSON stays there).
set -uo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 2 ]; then
  echo "usage: scripts/paired_bench.sh BINARY BINARY [BINARY ...]" >&2
  exit 2
fi
for b in "$@"; do
  [ -x "$b" ] || { echo "not an executable: $b" >&2; exit 2; }
done
case_file=${CASE:-cases/dam_break.toml}
dx=${DX:-0.00154}
steps=${STEPS:-200}
backend=${BACKEND:-cpu}
repeat=${REPEAT:-6}
out=${OUT:-target/paired-bench}
threads=()
[ "$backend" = cpu ] && threads=(--threads "${THREADS:-2}")
rm -rf "$out" && mkdir -p "$out"
echo "## $case_file, dx = $dx, $steps steps, $backend ${threads[*]}, $repeat rounds ($(date -u '+%Y-%m-%d %H:%M UTC'))"
for r in $(seq "$repeat"); do
  k=0
  for b in "$@"; do
    "$b" bench --case "$case_file" --dx "$dx" --backend "$backend" --steps "$steps" \
      "${threads[@]}" --passes --json "$out/$k.$r.json" >/dev/null 2>&1 ||
      echo "bench failed: $b (round $r)" >&2
    k=$((k + 1))
  done
done
python3 - "$out" "$repeat" "$@" <<'EOF'
import json, statistics, sys
out, repeat, bins = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def load(k, r):
    return json.load(open(f"{out}/{k}.{r}.json"))["results"][0]
def ms(res, name):
    return sum(q["ms_per_call"] * q["calls_per_step"] for q in res["passes"] if q["pass"] == name)
def figure(res, key):
    return res["particle_steps_per_s"] if key == "rate" else ms(res, key)
keys = ["rate", "grid", "density_strain_rate", "momentum"]
print("| binary | median particle-steps/s | rate / first | grid | density_strain_rate | momentum |")
print("|---|---|---|---|---|---|")
for k, b in enumerate(bins):
    cells = []
    for key in keys:
        v = [figure(load(k, r), key) / figure(load(0, r), key) for r in range(1, repeat + 1)]
        cells.append(f"{statistics.median(v):.3f} ({min(v):.2f}-{max(v):.2f})")
    rate = statistics.median(load(k, r)["particle_steps_per_s"] for r in range(1, repeat + 1))
    print(f"| {b} | {rate:.3e} | " + " | ".join(cells) + " |")
EOF
