#!/usr/bin/env bash
# make demo: runs ostnav on the virtual operating room, step by step, and says where its outputs
# are. A step whose program is not built is skipped with a note. DEMO_SECONDS (default 10)
# bounds the live parts; DEMO_STEPS (e.g. "5,6") runs only those steps; Ctrl-C (or SIGTERM) stops everything cleanly: every program started
# here is stopped (SIGTERM, SIGKILL after 3 s) and waited for, so none is left behind.
#
#   tools/demo.sh [BUILD_DIR]      (make demo runs it on build/)
#
# Outputs in BUILD_DIR/demo/: recordings and calibrations of step 3, the simulator's ground
# truth, the server's log, the HMD client's snapshots (snapshots/left.png, right.png,
# side_by_side.png) and the accuracy report (verify/report.html, summary.json, holes.csv,
# astm.csv).
set -euo pipefail
build=${1:-build}
bin="$build/bin"
root="$(cd "$(dirname "$0")/.." && pwd)"
shared="$root/../shared"
out="$build/demo"
mkdir -p "$out"
snapshots="$out/snapshots"
report="$out/verify"
seconds=${DEMO_SECONDS:-10}
case "$seconds" in
  '' | *[!0-9]*)
    echo "demo: DEMO_SECONDS must be a whole number of seconds, got '$seconds'" >&2
    exit 2
    ;;
esac
if [ "$seconds" -lt 2 ]; then seconds=2; fi

# Every program started in the background is listed here; stop_children stops them all.
children=()
start() {
  "$@" &
  children+=("$!")
}
alive() {
  local pid
  for pid in "${children[@]}"; do
    if kill -0 "$pid" 2>/dev/null; then return 0; fi
  done
  return 1
}
stop_children() {
  local pid i
  [ ${#children[@]} -gt 0 ] || return 0
  for pid in "${children[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for i in $(seq 30); do
    alive || break
    sleep 0.1
  done
  for pid in "${children[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  for pid in "${children[@]}"; do wait "$pid" 2>/dev/null || true; done
  children=()
}
# Waits for a background program to end by itself, at most $2 seconds; then stops it.
finish() {
  local pid=$1 limit=$(($2 * 10)) i
  for i in $(seq "$limit"); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -0 "$pid" 2>/dev/null && kill -TERM "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
}
interrupted() {
  trap - INT TERM
  printf '\ndemo: interrupted: stopping everything it started\n'
  stop_children
  exit 130
}
trap stop_children EXIT
trap interrupted INT TERM

step() { printf '\n== %s\n' "$*"; }
# Whether step $1 is to run (DEMO_STEPS unset or empty: every step).
want() { [ -z "${DEMO_STEPS:-}" ] || [[ ",${DEMO_STEPS}," == *",$1,"* ]]; }
have() { [ -x "$bin/$1" ]; }
# Waits (at most 10 s) until something listens on 127.0.0.1:$1.
wait_for_port() {
  local i
  for i in $(seq 100); do
    if (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; then return 0; fi
    sleep 0.1
  done
  return 1
}

if want 1; then
step "1. The device set of the virtual operating room (configs/demo-hybrid.json: a simulated Polaris and two AprilTag cameras, fused)"
if have ostnav-config; then "$bin/ostnav-config" check "$root/configs/demo-hybrid.json"; fi

fi
if want 2; then
step "2. A real PLUS recording, read by ostnav (sequence files, statuses, rates)"
if have ostnav-seq; then
  "$bin/ostnav-seq" info "$shared/data/plus/TestImages/TransformInterpolationTest.igs.mha"
fi

fi
if want 3; then
step "3. Calibrations: pivot and axis of a simulated stylus (0.25 mm Vicra-like noise)"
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

fi
if want 4; then
step "4. The NDI driver tracking the simulated Polaris over TCP (Combined API, BX replies) for ${seconds} s"
if have ostnav-sim && have ostnav-ndi; then
  start "$bin/ostnav-sim" ndi --tcp 127.0.0.1:8765 --seconds $((seconds + 5)) \
    --truth "$out/truth.igs.mha" > "$out/sim.log" 2>&1
  sim_pid=$!
  wait_for_port 8765 || echo "(the simulator did not start listening; its log: $out/sim.log)"
  "$bin/ostnav-ndi" track --config "$root/configs/demo.json" --seconds "$seconds"
  kill -INT "$sim_pid" 2>/dev/null || true
  finish "$sim_pid" 5 || true
  echo "the simulator's ground truth is in $out/truth.igs.mha ($("$bin/ostnav-seq" info "$out/truth.igs.mha" | head -1))"
else
  echo "(ostnav-sim or ostnav-ndi is not built yet)"
fi

fi
if want 5; then
rm -rf "$snapshots"
step "5. The session for ${seconds} s: the tracking server on the virtual operating room (it starts the simulator: a Polaris and two cameras rendering the tags on the reference and the stylus, fused by covariance), the HMD client drawing the scene for both eyes, and the live status"
if have ostnav-server && have ostnav-sim; then
  # stdout: the address, the published transforms and a health line every 5 s; the log to a file.
  start "$bin/ostnav-server" --config "$root/configs/demo-hybrid.json" --duration $((seconds + 10)) \
    > "$out/server.out" 2> "$out/server.log"
  server_pid=$!
  wait_for_port 18944 || echo "(the server is not listening yet; its log: $out/server.log)"
  hmd_pid=
  if have ostnav-hmd; then
    # Offscreen (under its own Xvfb when there is no display); snapshots of the last frame.
    start "$bin/ostnav-hmd" --config "$root/configs/demo-scene.json" --offscreen \
      --snapshot "$snapshots" --frames $((seconds * 60)) > "$out/hmd.log" 2>&1
    hmd_pid=$!
  else
    echo "(ostnav-hmd is not built yet: no snapshots)"
  fi
  if have ostnav-demo-status; then
    "$bin/ostnav-demo-status" --seconds "$seconds" || echo "(no status: the server did not answer)"
  elif have ostnav-listen; then
    "$bin/ostnav-listen" --host 127.0.0.1 --port 18944 --seconds "$seconds" --v2 || true
  else
    sleep "$seconds"
  fi
  if [ -n "$hmd_pid" ]; then
    # It stops by itself after its frames; a slow one is asked to stop (and still snapshots).
    finish "$hmd_pid" 3 || echo "(ostnav-hmd exited with code $?; its log: $out/hmd.log)"
  fi
  kill -INT "$server_pid" 2>/dev/null || true
  finish "$server_pid" 5 || echo "(ostnav-server exited with code $?; its log: $out/server.log)"
  tail -n 12 "$out/server.out"
  echo "the server's log is in $out/server.log, the HMD client's in $out/hmd.log"
else
  echo "(ostnav-server or ostnav-sim is not built yet)"
fi

fi
if want 6; then
step "6. The accuracy verification on the virtual operating room: S1 accuracy block, ASTM F2554 and each stage's share (tracker noise, calibrations, registration, HMD)"
if have ostnav-verify; then
  rm -rf "$report"
  "$bin/ostnav-verify" --simulate --seed 1 --out "$report" 2> "$out/verify.log" ||
    echo "(ostnav-verify exited with code $?: see $out/verify.log)"
else
  echo "(ostnav-verify is not built yet)"
fi

fi
printf '\ndemo: done. Outputs in %s\n' "$out"
if [ -f "$snapshots/side_by_side.png" ]; then
  echo "  HMD snapshots:   $snapshots/left.png, right.png, side_by_side.png"
fi
if [ -f "$report/report.html" ]; then
  echo "  accuracy report: $report/report.html (summary.json, holes.csv, astm.csv)"
fi
