#!/bin/bash
# Slurm job array running a workload in shards, one array task per shard:
#
#   sbatch --array=0-3 workloads/cluster/sweep.sbatch      # 4 shards
#   sbatch --dependency=afterok:JOBID --wrap "pardyn merge results/cluster-sweep"
#
# Run from the project folder (Slurm starts the tasks in the folder sbatch
# was called from). Each task reads its shard from SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT; a task that is requeued or resubmitted resumes
# from its manifest. Override with the environment at submission:
#   PARDYN    the pardyn command          [pardyn]
#   WORKLOAD  the workload file           [workloads/cluster/sweep.toml]
#   OUT       the shared output folder    [results/<workload name>]
#SBATCH --job-name=pardyn-sweep
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --output=pardyn-sweep-%A_%a.log
set -euo pipefail
pardyn=${PARDYN:-pardyn}
workload=${WORKLOAD:-workloads/cluster/sweep.toml}
out=()
if [[ -n "${OUT:-}" ]]; then
    out=(--out "$OUT")
fi
exec "$pardyn" run "$workload" "${out[@]}" --quiet --threads "${SLURM_CPUS_PER_TASK:-0}"
