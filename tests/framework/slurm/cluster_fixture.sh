# Sourced by the Slurm tests: skips (exit 77) without root, slurm-wlm and munge; otherwise makes
# $work (removed at exit), starts a single-node cluster in $work/cluster (stopped at exit) and
# exports its SLURM_CONF. Needs $here (the tests' folder).
[ "$(id -u)" -eq 0 ] && command -v slurmctld >/dev/null && command -v munged >/dev/null || { echo "needs root, slurm-wlm, munge"; exit 77; }
work=$(mktemp -d /tmp/priorlab-slurm.XXXXXX)
trap '"$here/slurm_cluster.sh" stop "$work/cluster" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
"$here/slurm_cluster.sh" start "$work/cluster"
source "$work/cluster/env"
