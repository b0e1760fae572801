#!/usr/bin/env bash
# make demo: runs what ostnav can do today on the virtual operating room, step by step, and says
# where its outputs are. It grows with each capability; a step whose program is not built yet is
# skipped with a note. DEMO_SECONDS bounds the live parts.
set -euo pipefail
build=${1:-build}
bin="$build/bin"
root="$(cd "$(dirname "$0")/.." && pwd)"
shared="$root/../shared"
out="$build/demo"
mkdir -p "$out"
seconds=${DEMO_SECONDS:-10}

step() { printf '\n== %s\n' "$*"; }
have() { [ -x "$bin/$1" ]; }

step "1. The device set of the virtual operating room (configs/demo.json)"
if have ostnav-config; then "$bin/ostnav-config" check "$root/configs/demo.json"; fi

step "2. A real PLUS recording, read by ostnav (sequence files, statuses, rates)"
if have ostnav-seq; then
  "$bin/ostnav-seq" info "$shared/data/plus/TestImages/TransformInterpolationTest.igs.mha"
fi

step "3. Pivot and axis calibration of a simulated stylus (0.25 mm Vicra-like noise)"
if have ostnav-sim-record && have ostnav-calibrate; then
  "$bin/ostnav-sim-record" pivot --out "$out/pivot.igs.mha" --noise-mm 0.25 --frames 600 \
    --seed 1 --truth "$out/pivot-truth.json"
  "$bin/ostnav-calibrate" pivot --recording "$out/pivot.igs.mha" --tool StylusToTracker \
    --reference ReferenceToTracker
  echo "ground truth: $(tr -d ' \n' < "$out/pivot-truth.json" | cut -c1-160)..."
  "$bin/ostnav-sim-record" spin --out "$out/spin.igs.mha" --noise-mm 0.25 --frames 300 --seed 2 \
    --truth "$out/spin-truth.json"
  "$bin/ostnav-calibrate" axis --recording "$out/spin.igs.mha" --tool StylusToTracker \
    --reference ReferenceToTracker --pivot-recording "$out/pivot.igs.mha"
  echo "ground truth: $(tr -d ' \n' < "$out/spin-truth.json" | cut -c1-160)..."
  step "3b. The PLUS sweep recording is not a pivot: ostnav refuses a confident tip"
  "$bin/ostnav-calibrate" pivot \
    --recording "$shared/data/plus/TestImages/ReferenceToRASCalibration.igs.mha" \
    --tool StylusToTracker --reference ReferenceToTracker || echo "(exit code $?: refused, as it should be)"
else
  echo "(ostnav-calibrate is not built yet)"
fi

step "4. The NDI driver tracking the simulated Polaris over TCP (Combined API, BX replies) for ${seconds} s"
if have ostnav-sim && have ostnav-ndi; then
  "$bin/ostnav-sim" ndi --tcp 127.0.0.1:8765 --seconds $((seconds + 5)) \
    --truth "$out/truth.igs.mha" > "$out/sim.log" 2>&1 &
  sim_pid=$!
  trap 'kill $sim_pid 2>/dev/null || true' EXIT INT TERM
  sleep 1
  "$bin/ostnav-ndi" track --config "$root/configs/demo.json" --seconds "$seconds"
  kill -INT $sim_pid 2>/dev/null || true
  wait $sim_pid || true
  trap - EXIT INT TERM
  echo "the simulator's ground truth is in $out/truth.igs.mha ($("$bin/ostnav-seq" info "$out/truth.igs.mha" | head -1))"
else
  echo "(ostnav-sim or ostnav-ndi is not built yet)"
fi

step "5. The tracking server on the virtual operating room for ${seconds} s (it starts the simulator itself)"
if have ostnav-server && have ostnav-sim; then
  # stdout: the address, the published transforms and a health line every 5 s; the log to a file.
  "$bin/ostnav-server" --config "$root/configs/demo.json" --duration "$seconds" \
    > "$out/server.out" 2> "$out/server.log" &
  server_pid=$!
  trap 'kill $server_pid 2>/dev/null || true' EXIT INT TERM
  if have ostnav-listen; then
    sleep 2
    listen_seconds=$((seconds > 6 ? seconds - 4 : 2))
    echo "ostnav-listen receives what the server streams, for ${listen_seconds} s:"
    "$bin/ostnav-listen" --host 127.0.0.1 --port 18944 --seconds "$listen_seconds" || true
  else
    echo "(ostnav-listen is not built yet: the server's own health lines only)"
  fi
  wait $server_pid || echo "(ostnav-server exited with code $?; its log: $out/server.log)"
  trap - EXIT INT TERM
  cat "$out/server.out"
  echo "the server's log is in $out/server.log"
else
  echo "(ostnav-server or ostnav-sim is not built yet)"
fi

printf '\ndemo: outputs in %s\n' "$out"
