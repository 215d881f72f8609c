#!/bin/bash
# Slurm job array running a design study in shards of its variants, one
# array task per shard:
#
#   sbatch --array=0-15 workloads/cluster/design.sbatch     # 16 shards
#   sbatch --dependency=afterok:JOBID --wrap \
#       "pardyn design workloads/cluster/design.toml --merge --out results/cluster-design"
#
# Run from the project folder. Each task reads its shard from
# SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT and writes segments of 16
# variants; a task that is requeued or resubmitted keeps the segments it
# completed. Override with the environment at submission:
#   PARDYN  the pardyn command           [pardyn]
#   STUDY   the design workload          [workloads/cluster/design.toml]
#   OUT     the shared output folder     [results/<workload name>]
#SBATCH --job-name=pardyn-design
#SBATCH --array=0-15
#SBATCH --cpus-per-task=2
#SBATCH --output=pardyn-design-%A_%a.log
set -euo pipefail
pardyn=${PARDYN:-pardyn}
study=${STUDY:-workloads/cluster/design.toml}
out=()
if [[ -n "${OUT:-}" ]]; then
    out=(--out "$OUT")
fi
exec "$pardyn" design "$study" "${out[@]}" --quiet --threads "${SLURM_CPUS_PER_TASK:-0}"
