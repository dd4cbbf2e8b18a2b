#!/usr/bin/env bash
# The learned policies against DWA: held-out routes of the built-in hospital and two generated
# layouts never trained on; 1e4 steps per algorithm, 12 pedestrians, sparse reward.
#
#   bash tools/eval_learned.sh OUT_DIR [RL_DWA_POLICY] [RL_POLICY]
#
# RL_DWA_POLICY defaults to the bundled E2TD3 policy; RL_POLICY (TD3) is optional.
set -euo pipefail
out=${1:?usage: eval_learned.sh OUT_DIR [RL_DWA_POLICY] [RL_POLICY]}
rl_dwa=${2:-}
rl=${3:-}
algos=(dwa rl+dwa)
extra=()
[ -n "$rl_dwa" ] && extra+=(--rl-dwa-policy "$rl_dwa")
if [ -n "$rl" ]; then
    algos=(dwa rl rl+dwa)
    extra+=(--rl-policy "$rl")
fi
for map in hospital layout:7001 layout:7002; do
    split=test
    [ "$map" != hospital ] && split=all  # no route of a new layout was ever trained on
    nav-core evaluate --algos "${algos[@]}" "${extra[@]}" --map "$map" --split "$split" \
        --steps 10000 --seed 0 --num-envs 8 --no-progress --out "$out/${map/:/_}"
done
