#!/usr/bin/env bash
# make demo: runs ostnav on the virtual operating room, step by step, and says where its outputs
# are. A step whose program is not built is skipped with a note. DEMO_STEPS (e.g. "3,5") runs only
# those steps. Ctrl-C (or SIGTERM) stops everything cleanly: every program started here is
# stopped (SIGTERM, SIGKILL after 3 s) and waited for, so none is left behind.
#
#   tools/demo.sh [BUILD_DIR]      (make demo runs it on build/)
#
# Step 3 is a scripted surgical session against the running server: the simulator's stylus
# follows configs/sim/demo-session.json (pivot in a divot, spin about its shaft, touch the
# phantom's fiducial screws twice, sweep the skin, go down the plan's trajectory to its target),
# and the live wizards calibrate and register on it in turn, each accepted result saved through
# the server and in force for the next. Each wizard starts its capture when the streamed poses say
# its phase has begun (their measurement times on the scenario's clock, whose time 0 the
# simulator logs as it starts serving), so a slow machine delays a wizard but never moves it into
# another phase. The script takes about 45 s of simulated time; DEMO_SECONDS
# (default 10) bounds the live parts after it (navigation with the HMD client and the status line,
# and the hybrid room of step 4).
#
# Outputs in BUILD_DIR/demo/: the session's working copy (session/: its config, the calibrations
# the wizards saved with their earlier versions, the captures, the HMD scene with the accepted
# registration), the server's log, the HMD client's snapshots at the target (snapshots/left.png,
# right.png, side_by_side.png) and the accuracy report (verify/report.html, summary.json,
# holes.csv, astm.csv).
set -euo pipefail
build=${1:-build}
bin="$build/bin"
root="$(cd "$(dirname "$0")/.." && pwd)"
shared="$(cd "$root/.." && pwd)/shared"
out="$build/demo"
mkdir -p "$out"
snapshots="$out/snapshots"
report="$out/verify"
session="$out/session"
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
# Runs a program in the background and waits for it, so Ctrl-C reaches the trap at once (and
# the trap stops the program); returns its exit code.
run() {
  start "$@"
  local rc=0
  wait "$!" || rc=$?
  return "$rc"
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
now_ms() { date +%s%3N; }

# The scripted session's clock: the simulator's scenario time 0 is when it starts serving, which
# it logs itself at that instant ("YYYY-mm-dd HH:MM:SS.mmm [info] ostnav-sim ndi: ... serving on",
# into the server's log, before the server logs that the simulator started). Waits (at most 10 s)
# for that line in $1 and prints its time in ms since the epoch.
scenario_start_ms() {
  local _ line
  for _ in $(seq 100); do
    line=$(grep -m1 'ostnav-sim ndi: .* serving on' "$1" 2>/dev/null || true)
    if [ -n "$line" ]; then
      date -d "$(cut -c1-23 <<< "$line")" +%s%3N
      return 0
    fi
    sleep 0.1
  done
  return 1
}
# Sleeps until the scripted stylus reaches scenario time $1 (ms) by this machine's clock (the
# simulator's clock runs from t0_ms); says so when already past it.
until_scenario_ms() {
  local wait_ms=$((t0_ms + $1 - $(now_ms)))
  if [ "$wait_ms" -gt 0 ]; then
    sleep "$((wait_ms / 1000)).$(printf '%03d' $((wait_ms % 1000)))"
  elif [ "$wait_ms" -lt -1000 ]; then
    echo "(the session is $((-wait_ms)) ms behind the scripted stylus)"
  fi
}

if want 1; then
step "1. The device sets of the virtual operating room: configs/demo-live.json (the scripted session: a simulated Polaris Vicra, its stylus and the patient's reference) and configs/demo-hybrid.json (the Polaris and two AprilTag cameras, fused)"
if have ostnav-config; then
  "$bin/ostnav-config" check "$root/configs/demo-live.json"
  "$bin/ostnav-config" check "$root/configs/demo-hybrid.json"
fi

fi
if want 2; then
step "2. A real PLUS recording, read by ostnav (sequence files, statuses, rates)"
if have ostnav-seq; then
  "$bin/ostnav-seq" info "$shared/data/plus/TestImages/TransformInterpolationTest.igs.mha"
fi

fi
if want 3; then
rm -rf "$snapshots" "$session"
step "3. The scripted session (configs/sim/demo-session.json): the tracking server on the virtual operating room, the live wizards against it (pivot, axis, fiducials, surface), each accepted calibration saved through the server and in force for the next, then the stylus down the plan's trajectory to its target with the HMD client and the live status for ${seconds} s"
if have ostnav-server && have ostnav-sim && have ostnav-calibrate; then
  # A working copy of the device set, so the accepted versions never touch configs/: its files
  # by absolute path, the stylus's nominal (uncalibrated) tip, and a fresh control secret.
  mkdir -p "$session/calibrations"
  secret="demo-$$-$RANDOM$RANDOM$RANDOM"
  (umask 077 && printf '%s\n' "$secret" > "$session/secret.txt")
  sed -e "s|\"\\.\\./\\.\\./shared/|\"$shared/|g" -e "s|\"sim/|\"$root/configs/sim/|g" \
    -e "s|replaced by tools/demo.sh with a fresh secret for each run|$secret|" \
    "$root/configs/demo-live.json" > "$session/demo-live.json"
  cp "$root/configs/calibrations/StylusTipToStylus-nominal.json" \
    "$session/calibrations/StylusTipToStylus.json"
  fiducials="$root/configs/sim/demo-phantom-fiducials.csv"
  # The scripted stylus's phases (configs/sim/demo-session.json, scenario time): the pivot from
  # 0 s, still in the divot from 8.9 s, the spin 9.9-13.9 s, the first round of fiducials from
  # 14.9 s, the second from 26.8 s, the skin sweep from 37.0 s, down the trajectory from 43.14 s
  # and at the target from 44.64 s. Each wizard's capture starts a little before its phase
  # (--start-at-scenario-s), while the stylus does nothing the capture would take; the pause
  # between the rounds of fiducials (2 s) leaves a loaded machine time to finish the points
  # wizard and start the surface one.
  session_s=46
  start "$bin/ostnav-server" --config "$session/demo-live.json" \
    --duration $((session_s + seconds + 20)) > "$out/server.out" 2> "$out/server.log"
  server_pid=$!
  wait_for_port 18944 || echo "(the server is not listening yet; its log: $out/server.log)"
  scenario=()
  if t0_ms=$(scenario_start_ms "$out/server.log"); then
    scenario=(--scenario-zero-unix-s "$((t0_ms / 1000)).$(printf '%03d' $((t0_ms % 1000)))")
  else
    echo "(the simulator's start is not in $out/server.log: the wizards start at once)"
    t0_ms=$(now_ms)
  fi
  # live KIND START_S OPTIONS...: the wizard, its capture from scenario time START_S on.
  live() {
    local rc=0 kind=$1 start_s=$2
    shift 2
    local when=()
    [ ${#scenario[@]} -eq 0 ] || when=("${scenario[@]}" --start-at-scenario-s "$start_s")
    run "$bin/ostnav-calibrate" live "$kind" "$@" "${when[@]}" --server 127.0.0.1:18944 \
      --secret-file "$session/secret.txt" --yes < /dev/null || rc=$?
    if [ "$rc" -ne 0 ]; then
      echo "(ostnav-calibrate live $kind exited with code $rc: nothing saved, the previous one stays)"
    fi
  }
  step "3a. Pivot calibration: the stylus tip pivots in a divot (nominal tip: 12.0, -3.0, -160.0 mm)"
  live pivot 0 --poses 100 --accept-rms-mm 1.0 --timeout-s 20
  step "3b. Axis calibration: the stylus spins about its shaft, the calibrated tip in the divot"
  live axis 9.3 --poses 30 --accept-wobble-deg 1.0 --timeout-s 10
  # The fiducials are taken by the filtered landmark rule: at the Vicra's 0.25 mm marker noise
  # the tip jitters about 0.7 mm per axis and PLUS's rule (every tip within 1.5 mm for 1 s)
  # seldom holds (calibration/landmark_detector.h).
  step "3c. Paired-point registration: the tip held in each fiducial screw of the phantom while the shaft rocks"
  live points 14.4 --fixed "$fiducials" --landmark-rule filtered --accept-rms-mm 1.5 \
    --timeout-s 15
  step "3d. Surface registration: the fiducials again, then the tip swept over the skin (ICP onto models/phantom_skin.stl)"
  live surface 26.0 --fixed "$fiducials" --landmark-rule filtered \
    --surface "$root/models/phantom_skin.stl" --surface-points 70 --spacing-mm 3 \
    --accept-rms-mm 1.5 --timeout-s 20
  echo "the calibrations in force: $session/calibrations/ (earlier versions kept as .1, .2, ...)"

  step "3e. Navigation: the stylus down the planned trajectory to its target; the HMD client draws it with the accepted registration, and the live status for ${seconds} s"
  # The HMD's scene with the registration just accepted in place of the stored one.
  scene="$session/demo-scene.json"
  registration="$session/calibrations/ReferenceToImage.json"
  if [ -f "$registration" ]; then
    matrix=$(tr -d ' \n' < "$registration" | grep -o '"matrix":\[[^]]*\]' | head -1 | cut -c10-)
    awk -v matrix="$matrix" -v models="$root/models/" '
      /"name": "ImageToReference"/ { sub(/ImageToReference/, "ReferenceToImage"); print;
                                     getline; sub(/\[.*\]/, matrix); print; next }
      { gsub(/"\.\.\/models\//, "\"" models); print }' "$root/configs/demo-scene.json" > "$scene"
    echo "the HMD scene with the accepted ReferenceToImage: $scene"
  else
    echo "(no registration was accepted: the HMD client shows the scene's stored one)"
    scene="$root/configs/demo-scene.json"
  fi
  # The HMD client and the status line from the start of the last 1.5 s down the trajectory:
  # the HMD draws at most 60 frames a second, so its last frame (the snapshots) comes at least
  # DEMO_SECONDS (>= 2) later, with the stylus at the target.
  until_scenario_ms 43140
  hmd_pid=
  if have ostnav-hmd; then
    # Offscreen (under its own Xvfb when there is no display); snapshots of the last frame.
    start "$bin/ostnav-hmd" --config "$scene" --offscreen --snapshot "$snapshots" \
      --frames $((seconds * 60)) > "$out/hmd.log" 2>&1
    hmd_pid=$!
  else
    echo "(ostnav-hmd is not built yet: no snapshots)"
  fi
  if have ostnav-demo-status; then
    run "$bin/ostnav-demo-status" --seconds "$seconds" || echo "(no status: the server did not answer)"
  else
    sleep "$seconds"
  fi
  if [ -n "$hmd_pid" ]; then
    # It stops by itself after its frames; a slow one is asked to stop (and still snapshots).
    finish "$hmd_pid" 3 || echo "(ostnav-hmd exited with code $?; its log: $out/hmd.log)"
  fi
  kill -INT "$server_pid" 2>/dev/null || true
  finish "$server_pid" 5 || echo "(ostnav-server exited with code $?; its log: $out/server.log)"
  tail -n 6 "$out/server.out"
  echo "the server's log is in $out/server.log, the HMD client's in $out/hmd.log"
else
  echo "(ostnav-server, ostnav-sim or ostnav-calibrate is not built yet)"
fi

fi
if want 4; then
step "4. The hybrid room for ${seconds} s: the server on the Polaris and two cameras rendering the tags on the reference and the stylus (configs/demo-hybrid.json), each tool fused from three sources by covariance, and the live status"
if have ostnav-server && have ostnav-sim; then
  start "$bin/ostnav-server" --config "$root/configs/demo-hybrid.json" --duration $((seconds + 10)) \
    > "$out/hybrid-server.out" 2> "$out/hybrid-server.log"
  server_pid=$!
  wait_for_port 18944 || echo "(the server is not listening yet; its log: $out/hybrid-server.log)"
  if have ostnav-demo-status; then
    run "$bin/ostnav-demo-status" --seconds "$seconds" || echo "(no status: the server did not answer)"
  else
    sleep "$seconds"
  fi
  kill -INT "$server_pid" 2>/dev/null || true
  finish "$server_pid" 5 || echo "(ostnav-server exited with code $?; its log: $out/hybrid-server.log)"
  tail -n 6 "$out/hybrid-server.out"
else
  echo "(ostnav-server or ostnav-sim is not built yet)"
fi

fi
if want 5; then
step "5. The accuracy verification on the virtual operating room: S1 accuracy block, ASTM F2554 and each stage's share (tracker noise, calibrations, registration, HMD)"
if have ostnav-verify; then
  rm -rf "$report"
  "$bin/ostnav-verify" --simulate --seed 1 --out "$report" 2> "$out/verify.log" ||
    echo "(ostnav-verify exited with code $?: see $out/verify.log)"
else
  echo "(ostnav-verify is not built yet)"
fi

fi
printf '\ndemo: done. Outputs in %s\n' "$out"
if [ -d "$session/calibrations" ]; then
  echo "  calibrations:    $session/calibrations/ (StylusTipToStylus.json, ReferenceToImage.json)"
fi
if [ -f "$snapshots/side_by_side.png" ]; then
  echo "  HMD snapshots:   $snapshots/left.png, right.png, side_by_side.png"
fi
if [ -f "$report/report.html" ]; then
  echo "  accuracy report: $report/report.html (summary.json, holes.csv, astm.csv)"
fi
