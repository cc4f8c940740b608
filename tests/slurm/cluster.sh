#!/usr/bin/env bash
# A real single-node Slurm cluster under one directory, for the tests: MUNGE, slurmctld and
# slurmd started by hand (no systemd), on non-default ports, and stopped again by the PIDs
# recorded at start (never by name).
#
#   source tests/slurm/cluster.sh
#   slurm_cluster_start DIR   # brings the cluster up; exports SLURM_CONF; returns 2 if Slurm is absent
#   slurm_cluster_stop DIR    # stops the daemons this DIR started
#
# Needs Debian's slurmctld, slurmd, slurm-client and munge (server/install_deps.sh installs them).

slurm_cluster_available() {
  command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null &&
    command -v munged >/dev/null && command -v mungekey >/dev/null
}

# Free TCP port on the loopback interface, counting up from $1.
slurm_free_port() {
  local port=$1
  while (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; do port=$((port + 1)); done
  echo "$port"
}

slurm_cluster_start() {
  local dir=$1
  slurm_cluster_available || return 2
  mkdir -p "$dir"/{munge,state,spool,log,run}
  # munged refuses a socket whose parent directories are not all world-executable.
  chmod 755 "$dir" "$dir/munge"
  local user host node_line ctld_port slurmd_port
  user=$(id -un)
  host=$(hostname -s)
  ctld_port=$(slurm_free_port 16817)
  slurmd_port=$(slurm_free_port $((ctld_port + 1)))
  mungekey --create --keyfile="$dir/munge/munge.key" >/dev/null 2>&1 || return 1
  chmod 600 "$dir/munge/munge.key"
  munged --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munge.seed" --force || return 1
  for _ in $(seq 50); do [ -s "$dir/munge/munged.pid" ] && break; sleep 0.1; done
  cat "$dir/munge/munged.pid" >"$dir/run/munged.pid"

  node_line=$(slurmd -C | head -n 1)
  cat >"$dir/slurm.conf" <<EOF
ClusterName=nonholo-test
SlurmctldHost=${host}(127.0.0.1)
SlurmctldPort=${ctld_port}
SlurmdPort=${slurmd_port}
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
SlurmUser=${user}
SlurmdUser=${user}
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pidfile
SlurmdPidFile=$dir/run/slurmd.pidfile
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
MinJobAge=5
ReturnToService=2
MpiDefault=none
${node_line} NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=${host} Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$dir/slurm.conf"
  slurmctld -f "$SLURM_CONF" -i >/dev/null 2>&1 || return 1
  for _ in $(seq 50); do [ -s "$dir/run/slurmctld.pidfile" ] && break; sleep 0.1; done
  cat "$dir/run/slurmctld.pidfile" >"$dir/run/slurmctld.pid"
  slurmd -f "$SLURM_CONF" -N "$host" >/dev/null 2>&1 || return 1
  for _ in $(seq 50); do [ -s "$dir/run/slurmd.pidfile" ] && break; sleep 0.1; done
  cat "$dir/run/slurmd.pidfile" >"$dir/run/slurmd.pid"
  local state=""
  for _ in $(seq 150); do
    if scontrol ping >/dev/null 2>&1; then
      state=$(sinfo -h -o %T 2>/dev/null | head -n 1)
      [ "$state" = idle ] && return 0
    fi
    sleep 0.2
  done
  echo "slurm: the test cluster did not become idle (state '$state'); logs in $dir/log" >&2
  return 1
}

slurm_cluster_stop() {
  local dir=$1 name pid
  for name in slurmd slurmctld munged; do
    [ -s "$dir/run/$name.pid" ] || continue
    pid=$(cat "$dir/run/$name.pid")
    # Only a process that is still the daemon this directory started (the pid may be reused).
    if tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q "$name"; then
      kill "$pid" 2>/dev/null
      for _ in $(seq 50); do
        tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q "$name" || break
        sleep 0.1
      done
    fi
    rm -f "$dir/run/$name.pid"
  done
}
