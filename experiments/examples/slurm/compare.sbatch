#!/bin/bash
# One comparison on a Slurm cluster, in three jobs: the batteries, the run units as a job array,
# the report. Submit all three from a login node with ./submit.sh (it chains them with
# --dependency=afterok), or by hand:
#
#   battery=$(sbatch --parsable compare.sbatch battery)
#   array=$(sbatch --parsable --dependency=afterok:$battery --array=1-$SHARDS compare.sbatch shard)
#   sbatch --dependency=afterok:$array compare.sbatch report
#
# Every job needs the same `afford` binary (the bytes of a result depend on it and on the CPU
# target) and a shared file system holding $STUDY. Each shard writes only its own folder
# ($STUDY/shard<K>): one writer per folder, so no locks are needed between jobs (on Lustre
# without -o flock, afford warns that the folder lock is off and goes on).
#
#SBATCH --job-name=afford-compare
#SBATCH --cpus-per-task=8
#SBATCH --time=04:00:00
#SBATCH --output=afford-%x-%A_%a.log

set -euo pipefail

# What to run and where; override any of these with `sbatch --export=ALL,CONFIG=...`.
AFFORD=${AFFORD:-$HOME/afford/target/release/afford}
CONFIG=${CONFIG:-compare.toml}
STUDY=${STUDY:-$PWD/study}
# The number of array tasks; at most the comparison's runs (entries × seeds).
SHARDS=${SHARDS:-16}
CACHE=$STUDY/cache

case "${1:?usage: compare.sbatch battery|shard|report}" in
battery)
    # Phase 1: every battery into the cache, once. Writes nothing else.
    mkdir -p "$STUDY"
    "$AFFORD" compare --config "$CONFIG" --cache "$CACHE" --only battery --jobs "$SLURM_CPUS_PER_TASK"
    ;;
shard)
    # Phase 2: array task K runs the run units i with (i mod SHARDS) + 1 = K. A task that was
    # preempted or timed out continues where it stopped when resubmitted (--resume keeps its
    # finished runs); a shard whose battery is missing from the cache builds it itself.
    K=$SLURM_ARRAY_TASK_ID
    OUT=$STUDY/shard$K
    RESUME=()
    [ -f "$OUT/config.toml" ] && RESUME=(--resume)
    "$AFFORD" compare --config "$CONFIG" --cache "$CACHE" --shard "$K/$SHARDS" \
        --out "$OUT" --jobs "$SLURM_CPUS_PER_TASK" "${RESUME[@]}"
    ;;
report)
    # Phase 3: merge the shard folders. Refused, naming the run, if one is missing or repeated;
    # the result is what one `afford compare` would have written (without runs/, which stay in
    # the shard folders).
    shards=()
    for K in $(seq 1 "$SHARDS"); do shards+=("$STUDY/shard$K"); done
    "$AFFORD" report "${shards[@]}" --out "$STUDY/merged"
    ;;
*)
    echo "compare.sbatch: unknown phase '$1' (battery, shard or report)" >&2
    exit 2
    ;;
esac
