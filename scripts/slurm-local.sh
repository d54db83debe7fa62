#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for tests: slurmctld and slurmd (node `localhost`)
# with munge, inside a network namespace that holds only a loopback interface, so that nothing
# they open is reachable from outside the machine.
#
#   scripts/slurm-local.sh start        configure and start it (root; slurm-wlm and munge installed:
#                                       apt-get install -y slurm-wlm munge)
#   scripts/slurm-local.sh run CMD...   run CMD inside the namespace with SLURM_CONF set
#                                       (e.g. `run sbatch job.sh`, `run squeue`)
#   scripts/slurm-local.sh status       exit 0 when the node is up and accepts jobs
#   scripts/slurm-local.sh stop         cancel every job, stop what `start` started
#
# Everything lives in $MACOB_SLURM_DIR (default /tmp/macob-slurm): slurm.conf, the daemons' state,
# logs and PID files, netns.pid (the process holding the namespace; enter it with
# `nsenter --net=/proc/$(cat netns.pid)/ns/net`). `stop` ends only the processes named there.
set -euo pipefail

DIR=${MACOB_SLURM_DIR:-/tmp/macob-slurm}
CONF=$DIR/slurm.conf

say() { echo "slurm-local: $*" >&2; }

netns_pid() { cat "$DIR/netns.pid" 2>/dev/null || true; }

in_netns() {
  local pid
  pid=$(netns_pid)
  [ -n "$pid" ] && [ -e "/proc/$pid/ns/net" ] || { say "not started (no $DIR/netns.pid)"; exit 1; }
  SLURM_CONF=$CONF nsenter --net="/proc/$pid/ns/net" -- "$@"
}

write_conf() {
  local cpus memory
  cpus=$(nproc)
  memory=$(awk '/^MemTotal:/ {print int($2 / 1024)}' /proc/meminfo)  # MB
  cat >"$CONF" <<EOF
# written by scripts/slurm-local.sh: one node, no accounting, no cgroups
ClusterName=macob-local
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$DIR/ctld
SlurmdSpoolDir=$DIR/slurmd
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
KillWait=10
MinJobAge=600
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

node_up() {
  in_netns timeout 5 sinfo -h -N -o '%T' 2>/dev/null | grep -Eq '^(idle|mixed|allocated)'
}

start() {
  [ "$(id -u)" = 0 ] || { say "start needs root (slurmd runs jobs as their users)"; exit 1; }
  for tool in slurmctld slurmd munged sinfo nsenter unshare ip; do
    command -v "$tool" >/dev/null || {
      say "$tool not found; apt-get install -y slurm-wlm munge"; exit 1; }
  done
  if [ -n "$(netns_pid)" ] && [ -e "/proc/$(netns_pid)/ns/net" ] && node_up; then
    say "already running ($DIR)"; return 0
  fi
  mkdir -p "$DIR/ctld" "$DIR/slurmd"
  write_conf
  # The namespace: a process that does nothing but keep it alive, loopback up. slurmd binds
  # with getaddrinfo(AI_ADDRCONFIG), which wants one address besides 127.0.0.1: a documentation
  # address (TEST-NET-1) on lo, reachable from nowhere but this namespace.
  setsid unshare --net -- sh -c \
    'ip link set lo up && ip addr add 192.0.2.1/32 dev lo && exec sleep infinity' \
    </dev/null >/dev/null 2>&1 &
  echo $! >"$DIR/netns.pid"
  for _ in $(seq 50); do
    in_netns ip -o addr show lo 2>/dev/null | grep -q 192.0.2.1 && break
    sleep 0.1
  done
  # munge: a Unix socket, no network; reuse one already running, else start ours.
  if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
    mkdir -p /run/munge
    in_netns munged --force --pid-file="$DIR/munged.pid" --log-file="$DIR/munged.log" \
      --seed-file="$DIR/munged.seed"
  fi
  in_netns slurmctld -f "$CONF"
  in_netns slurmd -f "$CONF" -N localhost
  for _ in $(seq 120); do
    if node_up; then
      say "up: node localhost ($(nproc) CPUs), $DIR"
      return 0
    fi
    sleep 0.5
  done
  say "the node did not come up in a minute; logs in $DIR"
  tail -n 20 "$DIR/slurmctld.log" "$DIR/slurmd.log" >&2 || true
  exit 1
}

stop_pid() {  # stop_pid FILE: TERM the process named in FILE, KILL it after 10 s
  local pid
  pid=$(cat "$1" 2>/dev/null || true)
  [ -n "$pid" ] || return 0
  if kill -TERM "$pid" 2>/dev/null; then
    for _ in $(seq 100); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -KILL "$pid" 2>/dev/null || true
  fi
  rm -f "$1"
}

stop() {
  if [ -n "$(netns_pid)" ] && [ -e "/proc/$(netns_pid)/ns/net" ]; then
    in_netns timeout 10 scancel --full --quiet --user=root 2>/dev/null || true
    for _ in $(seq 100); do
      [ -z "$(in_netns timeout 5 squeue -h -o %i 2>/dev/null || true)" ] && break
      sleep 0.1
    done
  fi
  stop_pid "$DIR/slurmd.pid"
  stop_pid "$DIR/slurmctld.pid"
  stop_pid "$DIR/munged.pid"
  stop_pid "$DIR/netns.pid"
  say "stopped"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) node_up ;;
  run) shift; in_netns "$@" ;;
  *) echo "usage: $0 start|stop|status|run CMD..." >&2; exit 2 ;;
esac
