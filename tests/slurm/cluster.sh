# A single-node Slurm cluster on localhost, for tests: sourced, not run. `cluster_start DIR`
# writes a munge key and a slurm.conf under DIR, starts munged, slurmctld and slurmd in the
# foreground as children of this shell (their pids in CLUSTER_PIDS) and waits until the node is
# idle; `cluster_stop` cancels what is still queued or running, then stops every daemon it
# started. Nothing outside DIR is touched: the daemons use their own socket, ports, state and
# spool directories, and the clients find them through SLURM_CONF. Debian's slurm-wlm 22.05 and munge (scripts/setup-system installs them).
#
# Why these settings: a container or CI machine has no systemd and no delegated cgroup tree,
# so process tracking is by /proc (proctrack/linuxproc), there is no task binding or
# accounting gather (task/none, jobacct_gather/none), and no cgroup.conf (22.05 has no
# CgroupPlugin=disabled; without cgroup plugins it is never read).

CLUSTER_PIDS=()

# A free TCP port on loopback.
cluster_free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

cluster_start() {
  local dir=$1 node ctld_port slurmd_port mem_mb
  node=$(hostname -s)
  ctld_port=$(cluster_free_port)
  slurmd_port=$(cluster_free_port)
  # Half the machine's memory, so slurmd never reports less than the node is declared with.
  mem_mb=$(awk '/^MemTotal:/ { print int($2 / 2048) }' /proc/meminfo)
  mkdir -p "$dir"/{munge,state,spool,log}
  chmod 700 "$dir" "$dir/munge"
  mungekey --create --keyfile="$dir/munge/munge.key"
  chmod 400 "$dir/munge/munge.key"
  munged --foreground --force --socket="$dir/munge/munge.socket" \
    --key-file="$dir/munge/munge.key" --pid-file="$dir/munge/munged.pid" \
    --log-file="$dir/log/munged.log" --seed-file="$dir/munge/munged.seed" \
    >"$dir/log/munged.stderr" 2>&1 &
  CLUSTER_PIDS+=($!)
  cat > "$dir/slurm.conf" <<CONF
ClusterName=naodrl-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool/slurmd-%n
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd-%n.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=2 RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF=$dir/slurm.conf
  # The daemons must not inherit a surrounding job's or allocation's variables.
  env -u SLURM_JOB_ID slurmctld -D -i -f "$SLURM_CONF" >"$dir/log/slurmctld.stderr" 2>&1 &
  CLUSTER_PIDS+=($!)
  env -u SLURM_JOB_ID slurmd -D -N "$node" -f "$SLURM_CONF" >"$dir/log/slurmd.stderr" 2>&1 &
  CLUSTER_PIDS+=($!)
  local waited=0
  until sinfo -h -N -o '%T' 2>/dev/null | grep -qx idle; do
    sleep 1
    waited=$((waited + 1))
    if [ $waited -ge 60 ]; then
      echo "the Slurm node did not come up in 60 s; logs in $dir/log:" >&2
      tail -n 20 "$dir"/log/*.log >&2 || true
      return 1
    fi
  done
}

cluster_stop() {
  local pid waited=0
  # Jobs first, so no job step outlives the daemons.
  if [ ${#CLUSTER_PIDS[@]} -gt 0 ] && scancel --user="$(id -un)" 2>/dev/null; then
    while [ -n "$(squeue -h -o %i 2>/dev/null)" ] && [ $waited -lt 20 ]; do
      sleep 0.5
      waited=$((waited + 1))
    done
  fi
  for pid in "${CLUSTER_PIDS[@]}"; do
    kill "$pid" 2>/dev/null || true
  done
  for pid in "${CLUSTER_PIDS[@]}"; do
    wait "$pid" 2>/dev/null || true
  done
  CLUSTER_PIDS=()
}
