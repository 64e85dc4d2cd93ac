#!/usr/bin/env bash
# The check for a lent hardware GPU (issue #21 item 3; docs/performance.md "Cost model"), in
# two halves, because the GPU machine reaches no package registry (no crates, no apt):
#
#   scripts/gpu_device.sh prepare   here: builds the release binary and the GPU test
#                                   executables, strips them into .device/bundle.tar.xz, and
#                                   downloads the Vulkan/EGL loaders (.device/deb); .device/
#                                   is kept out of git through .git/info/exclude.
#   scripts/gpu_device.sh run       there (the repository copied, .device/ carried): unpacks
#                                   the loaders, lists the adapters, runs every tests/gpu_*
#                                   executable on the first hardware adapter, then
#                                   `bench --passes` of the flagship at dx = DX (default
#                                   0.0007 m, about 1.1 million particles) on the GPU and the
#                                   CPU path, then the flagship at 1 cm with and without the
#                                   look-ahead (`bench --no-look-ahead`) and at 2.5 mm with
#                                   and without the reorder (`--reorder`), writing logs and the
#                                   bench JSON to OUT (default target/gpu-device). Planned to
#                                   end within ten minutes.
#
# Environment for `run`: DX, STEPS (default 50), OUT, WGPU_BACKEND (default vulkan).
# On a machine without a GPU `run` takes the software adapter (lavapipe) and says so.
set -uo pipefail
cd "$(dirname "$0")/.."
dev=.device
case "${1:-}" in
prepare)
  set -e
  mkdir -p "$dev/bin" "$dev/deb"
  grep -qx '/.device/' .git/info/exclude 2>/dev/null || echo '/.device/' >>.git/info/exclude
  cargo build --release --bin seepsph
  cp target/release/seepsph "$dev/bin/"
  # The test executables, as cargo names them (tests/gpu_*.rs).
  cargo test --release --no-run --message-format=json 2>/dev/null |
    python3 -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") \
            and m["target"]["name"].startswith("gpu_") and m["profile"]["test"]:
        print(m["executable"])' | while read -r exe; do
    cp "$exe" "$dev/bin/$(basename "$exe" | sed 's/-[0-9a-f]*$//')"
  done
  strip "$dev/bin/"*
  # Tests find the repository (case files, test data, the binary) at the path they were
  # built in; `run` links it there.
  pwd >"$dev/built_in"
  tar -C "$dev" -cJf "$dev/bundle.tar.xz" bin built_in
  rm -rf "$dev/bin"
  (cd "$dev/deb" && apt-get download libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 libglx0 \
    libgles2 2>/dev/null) || echo "gpu_device.sh: apt-get download failed; the GPU machine must have a Vulkan loader" >&2
  du -sh "$dev"
  ;;
run)
  out=${OUT:-target/gpu-device}
  mkdir -p "$out"
  [ -f "$dev/bundle.tar.xz" ] || { echo "gpu_device.sh: no $dev/bundle.tar.xz: run 'prepare' first" >&2; exit 2; }
  # The loaders, where the machine has none (the device tool's advice for its GPU machines).
  if ! ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1 '; then
    for f in "$dev"/deb/*.deb; do [ -f "$f" ] && dpkg -x "$f" /; done
    ldconfig 2>/dev/null || true
  fi
  tmp=$(mktemp -d)
  tar -C "$tmp" -xJf "$dev/bundle.tar.xz"
  built_in=$(cat "$tmp/built_in")
  if [ "$built_in" != "$PWD" ] && [ ! -e "$built_in" ]; then
    mkdir -p "$(dirname "$built_in")" && ln -s "$PWD" "$built_in"
  fi
  # Tests that run the CLI find it at the path it was built in; where that is this very
  # checkout (trying the script where it was prepared), the build there is left alone.
  bin="$tmp/bin/seepsph"
  if [ "$built_in" != "$PWD" ]; then
    mkdir -p target/release && cp "$bin" target/release/seepsph
  fi
  export WGPU_BACKEND=${WGPU_BACKEND:-vulkan} XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
  if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json ]; then
    export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  fi
  (nvidia-smi -L 2>&1 || true) | tee "$out/nvidia-smi.txt"
  "$bin" adapters 2>&1 | tee "$out/adapters.txt"
  grep -q '^\* .*llvmpipe' "$out/adapters.txt" &&
    echo "gpu_device.sh: the adapter picked is the software one: these are lavapipe's figures"
  fails=0
  for t in "$tmp"/bin/gpu_*; do
    echo "== $(basename "$t")"
    timeout 240 "$t" --test-threads=1 >"$out/$(basename "$t").log" 2>&1 || fails=$((fails + 1))
    tail -n 3 "$out/$(basename "$t").log"
  done
  echo "gpu tests: $fails executable(s) failed"
  timeout 300 "$bin" bench --dx "${DX:-0.0007}" --steps "${STEPS:-50}" \
    --backend gpu,cpu --passes --json "$out/bench.json" 2>&1 | tee "$out/bench.txt"
  # The look-ahead where the host's recording weighs most (the flagship at 1 cm, 300 steps)
  # and the reorder by phase (the flagship at 2.5 mm, 89k particles, 200 steps), each with
  # and without, alternately.
  for k in 1 2; do
    for x in "" --no-look-ahead; do
      timeout 60 "$bin" bench --dx 0.01 --steps 300 --backend gpu $x 2>&1 |
        grep 'particle-steps/s;' | sed "s/^/[${x:-look-ahead}] /" | tee -a "$out/look_ahead.txt"
    done
    for x in on off; do
      timeout 90 "$bin" bench --dx 0.0025 --steps 200 --backend gpu --reorder $x 2>&1 |
        grep 'particle-steps/s;' | sed "s/^/[reorder $x] /" | tee -a "$out/reorder.txt"
    done
  done
  rm -rf "$tmp"
  [ "$fails" -eq 0 ]
  ;;
*)
  echo "usage: scripts/gpu_device.sh prepare|run" >&2
  exit 2
  ;;
esac
