#!/usr/bin/env bash
# make demo: runs the main job on the virtual operating room. It grows with each capability;
# today it exercises what exists (see README.md).
set -euo pipefail
build=${1:-build}
bin="$build/bin"
shared="$(cd "$(dirname "$0")/../.." && pwd)/shared"
echo "ostnav demo: programs in $bin"
ls "$bin"
