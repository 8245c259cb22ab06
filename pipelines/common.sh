# Shared by the pipeline scripts: locating vdtm, running logged steps.
# shellcheck shell=bash

# The vdtm binary: $VDTM, else the repository's build/vdtm, else vdtm on PATH.
vdtm_binary() {
  if [ -n "${VDTM:-}" ]; then echo "$VDTM"; return; fi
  local here
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
  if [ -x "$here/../build/vdtm" ]; then echo "$here/../build/vdtm"; return; fi
  command -v vdtm || { echo "error: vdtm not found (build it, or set VDTM=/path/to/vdtm)" >&2; exit 1; }
}

die() { echo "$SCRIPT_NAME: error: $*" >&2; exit 1; }

# run_step NAME LOG COMMAND...: runs COMMAND with output in LOG, times it, and stops the whole
# script with the step's name and log on failure. A step whose marker exists is skipped.
run_step() {
  local name=$1 log=$2
  shift 2
  local marker="$STATE_DIR/$name.done"
  if [ -f "$marker" ]; then
    echo "$SCRIPT_NAME: $name: done earlier, skipped"
    return 0
  fi
  local start end status
  start=$(date +%s.%N)
  set +e
  "$@" >"$log" 2>&1
  status=$?
  set -e
  end=$(date +%s.%N)
  if [ $status -ne 0 ]; then
    echo "$SCRIPT_NAME: step '$name' failed (exit $status); the workspace is left for inspection; log: $log" >&2
    tail -n 20 "$log" >&2
    exit $status
  fi
  touch "$marker"
  printf '%s: %-18s %7.1f s\n' "$SCRIPT_NAME" "$name" "$(echo "$end - $start" | bc)"
}
