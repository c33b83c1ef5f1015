#!/usr/bin/env bash
# Runs the PPO ablation on MonorailTrain-v1, one configuration after another:
#   bash experiments/learning_ablation/run.sh [STEPS] [SEED] NAME...
# Each run writes runs/ablation/<name>_s<seed>/ (learning_curve.csv, evaluations.npz, model, train_info.json).
set -euo pipefail
steps=${1:-200000}; seed=${2:-0}; shift 2
for name in "$@"; do
  # per-car configurations step their trains in one process (PerCarVecEnv); the others spread over cores
  case "$name" in *per_car*) procs="" ;; *) procs="--subproc" ;; esac
  monorail train --algo ppo --env MonorailTrain-v1 --conf-file "experiments/learning_ablation/$name.yml" \
    --seed "$seed" --timesteps "$steps" $procs --eval-freq 25000 --eval-episodes 3 \
    --out "runs/ablation/${name}_s${seed}" --no-progress
done
