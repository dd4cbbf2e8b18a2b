#!/usr/bin/env bash
# Learning curves of TD3 and E2TD3 on the hospital (sparse reward), 3 seeds each, the same
# env-step budget, two runs at a time (one torch thread each), then the figure and the AUC.
#
#   bash tools/learning_curves.sh [OUT_DIR] [TOTAL_STEPS]
#
# A stopped script can be rerun: every finished run is skipped (its export/ exists).
set -euo pipefail
out=${1:-runs/learning}
steps=${2:-120000}
mkdir -p "$out"
jobs=()
for seed in 0 1 2; do
    for algo in e2td3 td3; do
        jobs+=("$algo $seed")
    done
done
run_one() {
    local algo=$1 seed=$2 out=$3 steps=$4
    local dir="$out/$algo-$seed"
    if compgen -G "$dir/*/export/actor.pt2" > /dev/null; then
        echo "skip $algo seed $seed (finished)"
        return 0
    fi
    local resume=()
    compgen -G "$dir/*/checkpoint" > /dev/null && resume=(--resume)
    nav-core train --algo "$algo" --reward sparse --seed "$seed" --total-steps "$steps" \
        --prefill-steps 20000 --utd 0.25 --n-step 1 --lam-final None --eval-every 10000 \
        --eval-episodes 10 \
        --checkpoint-every 20000 --torch-threads 1 --no-progress --out "$dir" "${resume[@]}" \
        > "$out/$algo-$seed.log" 2>&1
    echo "done $algo seed $seed: $(tail -n 1 "$out/$algo-$seed.log")"
}
export -f run_one
printf '%s\n' "${jobs[@]}" | xargs -P 2 -L 1 bash -c 'run_one "$0" "$1" '"$out $steps"
nav-core learning-curves --runs "$out"/e2td3-[0-9] "$out"/td3-[0-9] --out "$out/report"
