#!/usr/bin/env bash
# Starts/stops a private single-node Slurm cluster on localhost, for tests.
# Nothing under /etc/slurm or /etc/munge is used or changed, no systemd needed.
# Usage:
#   scripts/slurm_local.sh start DIR  # write DIR/slurm.conf and a munge key, start
#       munged, slurmctld, slurmd (files under DIR), wait until the node is idle,
#       then print on stdout:  export SLURM_CONF=DIR/slurm.conf
#   scripts/slurm_local.sh stop DIR   # cancel jobs, stop DIR's daemons (idempotent;
#       DIR is kept, logs are in DIR/log)
#   scripts/slurm_local.sh -h         # this help
# Example: eval "$(scripts/slurm_local.sh start /tmp/slurmtest)"; sbatch ...
# Needs root. Accounting is off: finished jobs (one line per array task, with
# JobState and ExitCode) are appended to DIR/log/jobcomp.log.
set -euo pipefail

die() { echo "slurm_local.sh: $*" >&2; exit 1; }
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; }

# alive PID: exists and is not a zombie (a container's PID 1 may be slow to
# reap exited daemons, and kill -0 succeeds on zombies).
alive() { local s; { read -r s <"/proc/$1/stat"; } 2>/dev/null && [[ ${s##*) } != Z* ]]; }

# pid_of NAME: pid of DIR's daemon NAME if running. Its command line must
# mention DIR, so a stale pid file whose pid got reused is not taken for ours.
pid_of() {
  local f="$dir/run/$1.pid" pid
  [[ -s $f ]] && read -r pid <"$f" && alive "$pid" || return 1
  tr '\0' ' ' 2>/dev/null <"/proc/$pid/cmdline" | grep -qF -- "$dir/" && echo "$pid"
}

# free_port [EXCLUDE]: a TCP port nobody listens on, below the ephemeral range.
free_port() {
  local p
  for _ in {1..200}; do
    p=$((20000 + RANDOM % 12000))
    [[ $p != "${1:-}" && -z $(ss -Htln "sport = :$p") ]] && echo "$p" && return
  done
  die "no free TCP port found in 20000-31999"
}

stop_cluster() {
  local name pid
  # slurmstepd (running jobs) outlives slurmd, so cancel all jobs first.
  if pid_of slurmctld >/dev/null && pid_of slurmd >/dev/null; then
    SLURM_CONF="$dir/slurm.conf" scancel --quiet --partition=debug || true
    for _ in {1..20}; do # wait (max 10 s) until completing jobs are gone
      [[ -z $(SLURM_CONF="$dir/slurm.conf" squeue -h 2>/dev/null) ]] && break
      sleep 0.5
    done
  fi
  for name in slurmd slurmctld munged; do
    pid=$(pid_of "$name") || continue
    kill -TERM "$pid" 2>/dev/null || continue
    for _ in {1..100}; do alive "$pid" || continue 2; sleep 0.2; done
    echo "slurm_local.sh: $name (pid $pid) ignored SIGTERM, killing it" >&2
    kill -KILL "$pid" 2>/dev/null || true
  done
}

# fail MSG LOG: undo first (even if stderr is gone), then report with the end
# of the daemon's log, exit.
fail() {
  local logtail=""
  [[ -f $2 ]] && logtail="--- last lines of $2:"$'\n'$(tail -n 20 "$2")
  stop_cluster
  echo "slurm_local.sh: $1" >&2
  [[ -z $logtail ]] || echo "$logtail" >&2
  exit 1
}

# wait_for NAME WHAT LOG CMD...: poll CMD for up to 60 s; fail at once if
# daemon NAME wrote its pid file and died (e.g. fatal config error).
wait_for() {
  local name=$1 what=$2 log=$3 end=$((SECONDS + 60))
  shift 3
  while ((SECONDS < end)); do
    "$@" >/dev/null 2>&1 && return
    if [[ -s $dir/run/$name.pid ]] && ! pid_of "$name" >/dev/null; then
      fail "$name exited during startup" "$log"
    fi
    sleep 0.5
  done
  local state=""
  [[ $name == slurmd ]] && state=" (sinfo: state $(sinfo -h -N -o '%T, reason: %E'))"
  fail "$what not ready after 60 s$state" "$log"
}

node_idle() { [[ $(sinfo -h -N -n "$node" -o %t) == idle ]]; }

start_cluster() {
  local pid cmd m="$dir/munge" cport dport mem
  if pid=$(pid_of munged || pid_of slurmctld || pid_of slurmd); then
    die "$dir already holds a running cluster (pid $pid); run: $0 stop $dir"
  fi
  for cmd in munged mungekey munge slurmctld slurmd sinfo scontrol ss; do
    command -v "$cmd" >/dev/null || die "$cmd not found (need munge, slurm-wlm, iproute2)"
  done
  # Unix socket paths max 108 bytes (munge socket, slurmd step sockets in spool).
  ((${#dir} <= 60)) || die "DIR path too long for unix sockets (max 60 chars): $dir"
  [[ $dir != *[[:space:]]* ]] || die "DIR must not contain whitespace (slurm.conf): $dir"
  # Fresh state on every start: no stale jobs/nodes/job ids from an earlier run.
  rm -rf "$dir/state" "$dir/spool" "$dir"/run/*.pid "$dir/log/jobcomp.log"
  mkdir -p "$dir/run" "$dir/log" "$dir/state" "$dir/spool" "$m"
  chmod 0755 "$m" # munged wants the socket dir searchable by all clients
  rm -f "$m/munge.key"
  mungekey -c -k "$m/munge.key" || die "mungekey failed"
  chmod 0400 "$m/munge.key"
  # --force: munged refuses to run if a parent of DIR is group/world writable
  # without the sticky bit (common for CI/build dirs); the key itself is still
  # root-only 0400, good enough for a throwaway test cluster.
  munged --force --socket="$m/munge.socket.2" --key-file="$m/munge.key" \
    --pid-file="$dir/run/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$m/munged.seed" >&2 || fail "munged failed to start" "$dir/log/munged.log"
  wait_for munged munged "$dir/log/munged.log" munge -n -S "$m/munge.socket.2"

  node=$(hostname -s)
  cport=$(free_port)
  dport=$(free_port "$cport")
  mem=$(free -m | awk '/^Mem:/ { print int($2 * 0.9) }') # slurmd drains if > real
  cat >"$dir/slurm.conf" <<EOF
# Generated by slurm_local.sh: private single-node test cluster.
ClusterName=localtest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$cport
SlurmdPort=$dport
SlurmUser=root
SlurmdUser=root
# Clients (sbatch, squeue, ...) and daemons use our munged, not the system one.
AuthType=auth/munge
AuthInfo=socket=$m/munge.socket.2
CredType=cred/munge
# No cgroups (containers): track processes via /proc, no CPU binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
# With accounting off (no sacct), finished jobs' state/exit code land here.
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.log
# Cores are the consumable resource: N one-CPU jobs run at once on N CPUs.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
# (slurmd still logs harmless "can not load PMIx library" errors.)
MpiDefault=none
# The default MailProg (/bin/mail) is usually missing: avoid a startup error.
MailProg=/bin/true
# A node that went DOWN (e.g. slurmd restarted) becomes usable again by itself.
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$dir/slurm.conf"
  slurmctld -f "$SLURM_CONF" >&2 || fail "slurmctld failed to start" "$dir/log/slurmctld.log"
  wait_for slurmctld slurmctld "$dir/log/slurmctld.log" scontrol ping
  slurmd -f "$SLURM_CONF" -N "$node" >&2 || fail "slurmd failed to start" "$dir/log/slurmd.log"
  wait_for slurmd "node $node" "$dir/log/slurmd.log" node_idle
  echo "export SLURM_CONF=$SLURM_CONF"
}

case "${1:-}" in
  -h | --help) usage; exit 0 ;;
  start | stop) [[ $# == 2 ]] || die "usage: $0 start|stop DIR (see -h)" ;;
  *) die "usage: $0 start|stop DIR (see -h)" ;;
esac
[[ $(id -u) == 0 ]] || die "must run as root (munged, slurmctld and slurmd run as root)"
[[ $1 == stop ]] || mkdir -p "$2" || die "cannot create $2"
[[ -d $2 ]] || { [[ $1 == stop ]] && exit 0; die "no such directory: $2"; }
dir=$(cd "$2" && pwd -P)
"${1}_cluster"
