#!/bin/bash
# Submits the three phases of compare.sbatch, each waiting for the previous one to succeed.
# Usage: CONFIG=compare.toml STUDY=$PWD/study SHARDS=16 ./submit.sh
set -euo pipefail
cd "$(dirname "$0")"
SHARDS=${SHARDS:-16}
export SHARDS
battery=$(sbatch --parsable --export=ALL compare.sbatch battery)
array=$(sbatch --parsable --export=ALL --dependency=afterok:"$battery" \
    --array=1-"$SHARDS" compare.sbatch shard)
report=$(sbatch --parsable --export=ALL --dependency=afterok:"$array" \
    --cpus-per-task=1 compare.sbatch report)
echo "battery job $battery, shard array $array (1-$SHARDS), report job $report"
