#!/usr/bin/env bash
# The shipped Slurm job (deploy/slurm/sweep.sbatch) on a real Slurm: a single-node cluster
# on localhost (Debian's slurm-wlm and munge; run as root), the smoke study submitted as a
# 2-task array with its dependent report job, waited for (bounded), and the merged results
# compared with a local `vsasim sweep run` of the same plan: results.csv, designs.csv,
# results.parquet and every case's result (less its timing) must be equal to the bit.
#
#   tests/slurm/run_local.sh [VSASIM_BINARY]     (default: $CARGO_TARGET_DIR/release/vsasim)
#
# Leaves nothing running: the daemons it starts are stopped on exit (by their pid files).
set -euo pipefail
cd "$(dirname "$0")/../.."
repo="$(pwd)"
t_start=$(date +%s)
VSASIM="${1:-${CARGO_TARGET_DIR:-$HOME/.cache/vsasim-ci/target}/release/vsasim}"
VSASIM="$(readlink -f "$VSASIM")"
[ -x "$VSASIM" ] || { echo "no vsasim binary at $VSASIM (cargo build --release first)"; exit 1; }
STUDY="$repo/studies/smoke.toml"
SHARDS=2
WAIT_S="${SLURM_TEST_WAIT_S:-300}"

log() { echo "[$(($(date +%s) - t_start)) s] $*"; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  log "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq slurm-wlm munge >/dev/null
fi
log "$(slurmctld -V)"

base="$(mktemp -d /tmp/vsasim-slurm.XXXXXX)"
etc="$base/etc"; state="$base/state"; spool="$base/spool"; logs="$base/log"
mkdir -p "$etc" "$state" "$spool" "$logs" "$base/munge"
chmod 755 "$base"
stop() {
  for pidfile in "$base/slurmd.pid" "$base/slurmctld.pid" "$base/munge/munged.pid"; do
    if [ -s "$pidfile" ]; then kill "$(cat "$pidfile")" 2>/dev/null || true; fi
  done
  sleep 1
  if [ "${KEEP:-0}" != 1 ]; then rm -rf "$base"; fi
}
trap stop EXIT

# munge: a fresh key, the daemon as the munge user on a socket of our own.
chown munge:munge "$base/munge"
chmod 711 "$base/munge"
dd if=/dev/urandom bs=1 count=1024 of="$base/munge/munge.key" status=none
chown munge:munge "$base/munge/munge.key"
chmod 400 "$base/munge/munge.key"
sock="$base/munge/munge.socket"
runuser -u munge -- munged --key-file="$base/munge/munge.key" --socket="$sock" \
  --pid-file="$base/munge/munged.pid" --log-file="$base/munge/munged.log" \
  --seed-file="$base/munge/munged.seed"
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
log "munged up"

host="$(hostname -s)"
cpus="$(nproc)"
mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))
cat > "$etc/slurm.conf" <<CONF
ClusterName=vsasim-ci
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
StateSaveLocation=$state
SlurmdSpoolDir=$spool
SlurmctldPidFile=$base/slurmctld.pid
SlurmdPidFile=$base/slurmd.pid
SlurmctldLogFile=$logs/slurmctld.log
SlurmdLogFile=$logs/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$etc/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for i in $(seq 60); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^idle'; then break; fi
  [ "$i" = 60 ] && { log "the node did not come up"; sinfo || true; tail -20 "$logs"/*.log; exit 1; }
  sleep 1
done
log "cluster up: $(sinfo -h -o '%P %D %T %c cpus')"

# The shipped job script, as a user would submit it.
sweep="$base/sweeps/smoke"
submit="$(VSASIM="$VSASIM" STUDY="$STUDY" SWEEP_DIR="$sweep" SHARDS=$SHARDS CPUS=1 \
  bash "$repo/deploy/slurm/sweep.sbatch")"
echo "$submit"
report_job="$(echo "$submit" | sed -n 's/.*REPORT_JOB=\([0-9]*\).*/\1/p')"
array_job="$(echo "$submit" | sed -n 's/.*ARRAY_JOB=\([0-9]*\).*/\1/p')"
log "submitted array $array_job and report $report_job; waiting (at most $WAIT_S s)"
t_sub=$(date +%s)
while squeue -h -j "$array_job,$report_job" 2>/dev/null | grep -q .; do
  if [ $(( $(date +%s) - t_sub )) -gt "$WAIT_S" ]; then
    log "timed out"; squeue; tail -30 "$logs"/slurmctld.log; exit 1
  fi
  sleep 1
done
log "jobs done in $(( $(date +%s) - t_sub )) s"
for f in "$sweep"/logs/*.out; do echo "--- $(basename "$f")"; cat "$f"; done
[ -s "$sweep/results.parquet" ] || { log "the report job wrote no results.parquet"; exit 1; }

# The same plan run locally, unsharded.
local="$base/local"
"$VSASIM" sweep plan "$STUDY" --out "$local" >/dev/null
"$VSASIM" sweep run "$local" --quiet
"$VSASIM" sweep report "$local" --require-complete >/dev/null
for f in results.csv designs.csv pareto.csv results.parquet; do
  cmp "$sweep/$f" "$local/$f" || { log "$f differs between Slurm and the local run"; exit 1; }
done
python3 - "$sweep" "$local" <<'PY'
import json, os, sys
a, b = sys.argv[1], sys.argv[2]
names = sorted(f for f in os.listdir(f"{a}/results") if f.endswith(".json") and not f.startswith("."))
assert names == sorted(f for f in os.listdir(f"{b}/results") if f.endswith(".json") and not f.startswith(".")), "case sets differ"
for n in names:
    ja, jb = (json.load(open(f"{d}/results/{n}")) for d in (a, b))
    ja.pop("timing"); jb.pop("timing")
    assert ja == jb, f"{n} differs"
    assert ja["status"] == "ok", f"{n}: {ja['error']}"
print(f"{len(names)} case results equal between the Slurm array and the local run (timing aside)")
PY
log "PASS: the Slurm array's merged results equal the local sweep run, bit for bit"
