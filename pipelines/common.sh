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
# script with the step's name and log on failure (with RUN_STEP_MAY_FAIL=1 it says so and returns,
# leaving no marker). A step whose marker exists is skipped.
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
  if [ $status -ne 0 ] && [ "${RUN_STEP_MAY_FAIL:-0}" = 1 ]; then
    echo "$SCRIPT_NAME: $name: failed (exit $status), going on; log: $log"
    return 0
  fi
  if [ $status -ne 0 ]; then
    echo "$SCRIPT_NAME: step '$name' failed (exit $status); the workspace is left for inspection; log: $log" >&2
    tail -n 20 "$log" >&2
    exit $status
  fi
  touch "$marker"
  printf '%s: %-18s %7.1f s\n' "$SCRIPT_NAME" "$name" "$(echo "$end - $start" | bc)"
}

# prepare_args FLYAROUND_OPTIONS...: the options of a fly-around that `vdtm prepare` takes (the
# project's parts, what preparing a photo depends on, the cache and the budget), one per line.
prepare_args() {
  while [ $# -gt 0 ]; do
    case "$1" in
      --images|--sparse|--masks|--mesh|--feather|--depth-scale|--cache|--memory-budget)
        printf '%s\n%s\n' "$1" "${2:-}"; shift 2 || shift ;;
      --images=*|--sparse=*|--masks=*|--mesh=*|--feather=*|--depth-scale=*|--cache=*|--memory-budget=*|--no-mipmaps)
        printf '%s\n' "$1"; shift ;;
      *) shift ;;
    esac
  done
}
