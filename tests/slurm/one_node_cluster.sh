#!/usr/bin/env bash
# A private one-node Slurm cluster on this machine, for tests: munged with a generated key,
# slurmctld and slurmd (as node "localhost") from a minimal slurm.conf, everything (key, state,
# spool, logs, pid files, sockets) inside one folder, on two free TCP ports.
#
#   one_node_cluster.sh check              exit 0 when munge and Slurm are installed, else name what is missing
#   one_node_cluster.sh start DIR [PID]    start the cluster in DIR (created; must not exist); PID: stop it
#                                          when that process ends (a watchdog, for a test that is killed)
#   one_node_cluster.sh stop DIR           cancel its jobs, stop the daemons it started, remove DIR
#
# After start, clients reach the cluster with SLURM_CONF=DIR/slurm.conf (DIR/env has the line).
# A start that fails prints the daemons' logs, stops what it started and removes DIR.
#
# The configuration runs in a container without systemd, cgroup delegation or accounting: it
# tracks processes by /proc (proctrack/linuxproc), binds nothing (task/none), gathers no usage
# (jobacct_gather/none, accounting_storage/none) and loads no cgroup plugin, so no cgroup.conf.
# select/cons_tres with CR_Core gives each job one core, so the shards of an array share the node.
set -euo pipefail
export PATH="$PATH:/usr/sbin:/sbin"

die() { echo "one_node_cluster: error: $*" >&2; exit 1; }

check() {
  local missing=()
  for tool in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
    command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "not installed: ${missing[*]} (cmake/setup.sh installs slurm-wlm and munge)"
    return 1
  fi
}

# A TCP port nothing listens on, from a range keyed by this process so that concurrent clusters
# (two worktrees' tests) rarely try the same one.
free_port() {
  local port=$(( 20000 + ($$ * 7 + $1 * 101) % 30000 ))
  for _ in $(seq 200); do
    if [ -z "$(ss -Htln "sport = :$port" 2>/dev/null)" ] && ! grep -qx "$port" "$DIR/ports" 2>/dev/null; then
      echo "$port" >>"$DIR/ports"
      echo "$port"
      return
    fi
    port=$(( port + 1 ))
  done
  die "no free TCP port found"
}

write_config() {
  local cpus
  cpus=$(nproc)
  cat >"$DIR/slurm.conf" <<EOF
ClusterName=vdtmtest
SlurmctldHost=localhost
SlurmctldPort=$(free_port 1)
SlurmdPort=$(free_port 2)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$DIR/run/munge.sock
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
MinJobAge=600
NodeName=localhost CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

# pid_of NAME: the pid in DIR/run/NAME.pid when that process is still NAME (not a reused pid).
pid_of() {
  local file="$DIR/run/$1.pid" pid
  [ -s "$file" ] || return 1
  pid=$(tr -dc 0-9 <"$file")
  [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$1" ] || return 1
  echo "$pid"
}

# wait_for_file FILE SECONDS
wait_for_file() {
  local deadline=$(( SECONDS + $2 ))
  until [ -s "$1" ]; do
    [ $SECONDS -lt $deadline ] || return 1
    sleep 0.1
  done
}

show_logs() {
  for log in "$DIR"/log/*.log; do
    [ -f "$log" ] || continue
    echo "--- $log (last 20 lines)" >&2
    tail -n 20 "$log" >&2
  done
}

# stop_daemons NAME...: SIGTERM to each, SIGKILL to any still there after 10 s.
stop_daemons() {
  local name pid pids=()
  for name in "$@"; do
    pid=$(pid_of "$name") || continue
    kill "$pid" 2>/dev/null || true
    pids+=("$pid")
  done
  for pid in ${pids[@]+"${pids[@]}"}; do
    for _ in $(seq 100); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    if kill -0 "$pid" 2>/dev/null; then
      echo "one_node_cluster: pid $pid ($(cat "/proc/$pid/comm" 2>/dev/null)) ignored SIGTERM; killing it" >&2
      kill -9 "$pid" 2>/dev/null || true
    fi
  done
}

stop() {
  [ -d "$DIR" ] || return 0
  export SLURM_CONF="$DIR/slurm.conf"
  # Jobs still running would leave their slurmstepd and vdtm behind the daemons.
  if pid_of slurmctld >/dev/null && pid_of slurmd >/dev/null; then
    local jobs
    jobs=$(timeout 10 squeue -h -o %A 2>/dev/null | sort -u | tr '\n' ' ' || true)
    if [ -n "${jobs// /}" ]; then
      # shellcheck disable=SC2086
      timeout 10 scancel $jobs 2>/dev/null || true
      for _ in $(seq 100); do
        [ -z "$(timeout 5 squeue -h -t RUNNING,COMPLETING -o %A 2>/dev/null)" ] && break
        sleep 0.1
      done
    fi
  fi
  # The Slurm daemons together (each takes seconds to finish), munged after them.
  stop_daemons slurmd slurmctld
  stop_daemons munged
  if [ -s "$DIR/run/watchdog.pid" ] && [ "$(cat "$DIR/run/watchdog.pid")" != "${BASHPID:-$$}" ]; then
    kill "$(cat "$DIR/run/watchdog.pid")" 2>/dev/null || true
  fi
  rm -rf "$DIR"
}

stop_on_failure() {
  local code=$?
  if [ $code -ne 0 ]; then
    show_logs
    stop
  fi
  exit $code
}

start() {
  [ ! -e "$DIR" ] || die "$DIR exists; the cluster needs a fresh folder"
  check >&2 || exit 1
  mkdir -p "$DIR"
  DIR=$(realpath "$DIR")
  # From here on a failure stops whatever has started and removes the folder.
  trap stop_on_failure EXIT
  # munged wants its key private and its socket's folders searchable by everyone.
  chmod 755 "$DIR"
  mkdir -m 700 "$DIR/munge"
  mkdir -m 755 "$DIR/run" "$DIR/state" "$DIR/spool" "$DIR/log"
  mungekey --create --keyfile="$DIR/munge/munge.key" >/dev/null
  write_config
  echo "export SLURM_CONF=$DIR/slurm.conf" >"$DIR/env"
  export SLURM_CONF="$DIR/slurm.conf"

  munged --key-file="$DIR/munge/munge.key" --socket="$DIR/run/munge.sock" \
    --pid-file="$DIR/run/munged.pid" --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/munged.seed" \
    || die "munged did not start"
  wait_for_file "$DIR/run/munged.pid" 10 || die "munged wrote no pid file"
  slurmctld || die "slurmctld did not start"
  wait_for_file "$DIR/run/slurmctld.pid" 20 || die "slurmctld wrote no pid file"
  slurmd -N localhost || die "slurmd did not start"
  wait_for_file "$DIR/run/slurmd.pid" 20 || die "slurmd wrote no pid file"

  local state="" deadline=$(( SECONDS + 60 ))
  while [ $SECONDS -lt $deadline ]; do
    state=$(sinfo -h -n localhost -o %T 2>/dev/null || true)
    [ "$state" = "idle" ] && break
    sleep 0.2
  done
  [ "$state" = "idle" ] || die "node localhost is '${state:-unknown}', not idle, after 60 s"

  if [ -n "${WATCH_PID:-}" ]; then
    # Detached from the caller's output so that the caller's shell returns at once.
    # shellcheck disable=SC2016
    setsid bash -c 'while kill -0 "$1" 2>/dev/null; do sleep 1; done; exec bash "$2" stop "$3"' \
      watchdog "$WATCH_PID" "$(realpath "${BASH_SOURCE[0]}")" "$DIR" </dev/null >/dev/null 2>&1 &
    echo $! >"$DIR/run/watchdog.pid"
  fi
  echo "one_node_cluster: up in $DIR: munged $(pid_of munged), slurmctld $(pid_of slurmctld), slurmd $(pid_of slurmd); $(nproc) CPUs, partition test"
  trap - EXIT
}

case "${1:-}" in
  check) check ;;
  start) [ $# -ge 2 ] || die "usage: $0 start DIR [PID]"; DIR=$2; WATCH_PID=${3:-}; start ;;
  stop) [ $# -eq 2 ] || die "usage: $0 stop DIR"; DIR=$(realpath -m "$2"); stop ;;
  *) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
esac
