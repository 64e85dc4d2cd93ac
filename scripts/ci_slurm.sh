#!/usr/bin/env bash
# A real Slurm for CI (docs/testing.md): installs Debian's slurm-wlm and munge, starts a
# one-node cluster (munged, slurmctld, slurmd; this machine's cores, partition "ci"),
# submits a two-run sweep of the flagship through `sbatch --wait`, and runs `collect`.
# Needs root. When the daemons cannot start in this sandbox it says what failed and exits 0
# (the sweep's job-array script is also tested without Slurm in tests/sweep.rs); once they
# run, a failed job or a wrong table fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${SEEPSPH:-$PWD/target/release/seepsph}
out=${1:-$PWD/target/slurm-sweep}
skip() { echo "slurm: cannot run here: $*" >&2; exit 0; }
[ "$(id -u)" -eq 0 ] || skip "not root"
export DEBIAN_FRONTEND=noninteractive
if ! command -v slurmctld >/dev/null 2>&1; then
  apt-get install -y -qq slurm-wlm munge >/dev/null 2>&1 || {
    apt-get update -qq && apt-get install -y -qq slurm-wlm munge >/dev/null
  } || skip "apt-get install slurm-wlm munge failed"
fi
host=$(hostname -s)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log /run/munge
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=ci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=/var/log/slurmctld.log
SlurmdLogFile=/var/log/slurmd.log
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
if [ ! -s /etc/munge/munge.key ]; then
  dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
fi
chown munge:munge /etc/munge/munge.key /run/munge 2>/dev/null || true
chmod 400 /etc/munge/munge.key
pgrep -x munged >/dev/null || su -s /bin/sh munge -c munged 2>/dev/null || munged --force \
  || skip "munged does not start"
munge -n | unmunge >/dev/null || skip "munge cannot encode and decode a credential"
pgrep -x slurmctld >/dev/null || slurmctld || skip "slurmctld does not start ($(tail -3 /var/log/slurmctld.log 2>/dev/null))"
pgrep -x slurmd >/dev/null || slurmd || skip "slurmd does not start ($(tail -3 /var/log/slurmd.log 2>/dev/null))"
for _ in $(seq 1 30); do
  sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)' && break
  sleep 1
done
sinfo -h -o %t | grep -qE '^(idle|mix|alloc)' || skip "the node is not up: $(sinfo 2>&1 | tail -2)"
echo "slurm: one-node cluster up: $(sinfo -h -o '%P %D %t %C')"
# The sweep: two embedments of the flagship at dx = 2 cm (its pile 4 cm, two particle columns),
# 0.3 s each, through the job array.
rm -rf "$out"
"$bin" sweep cases/kodaka2001.toml --vary sheet_pile_problem.embedment=0.05,0.07 --dx 0.02 \
  --set sheet_pile_problem.pile_thickness=0.04 --t-end 0.3 --frame-every 0 --backend cpu --out "$out" --slurm --sbatch=--cpus-per-task=1
sbatch --wait "$out/sweep.sbatch"
"$bin" collect "$out"
cat "$out/sweep.csv"
ok=$(grep -c ',ok,' "$out/sweep.csv" || true)
if [ "$ok" -ne 2 ]; then
  echo "slurm: expected 2 finished runs in $out/sweep.csv, found $ok" >&2
  cat "$out"/slurm-*.log >&2 || true
  exit 1
fi
echo "slurm: the two-run sweep ran through sbatch; $out/sweep.csv and design_chart.png written"
