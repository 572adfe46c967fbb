#!/usr/bin/env bash
# Train one colorizer per real recording, each holding that recording out (with the simulated
# forest, the unseen scene), so that eval/colorize_holdout.py --leave-one-out can score every
# recording with a model that never saw it:
#   eval/studies/train_leave_one_out.sh [EXTRA TRAIN ARGS...]
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models.yaml
# Checkpoints: checkpoints/colorize/loo_<fold>/checkpoints/last.ckpt (what loo_models.yaml
# lists). FOLDS=city,lab picks folds; CONFIG picks the training config, CONFIG2 an optional
# config stacked on it, PREFIX the run names (default loo: checkpoints/colorize/PREFIX_<fold>).
set -euo pipefail
cd "$(dirname "$0")/../.."
CONFIG=${CONFIG:-configs/colorize/leave_one_out.yaml}
PREFIX=${PREFIX:-loo}
STACKED=()
if [[ -n "${CONFIG2:-}" ]]; then STACKED=(--config "$CONFIG2"); fi
# the simulated forest, held out by every fold; FOREST= (empty) for a config without simulations
FOREST=${FOREST-forest-3scans-sensoros2-64}
declare -A HELD=(
  [city]=os1-128-city-3scans.bag
  [lab]=os0-128-lab-2scans
  [os0_32]=OS-0-32-U1_v2.2.0_1024x10.pcap
)
IFS=, read -r -a folds <<< "${FOLDS:-city,lab,os0_32}"
for fold in "${folds[@]}"; do
  held=${HELD[$fold]:?"unknown fold $fold (expected one of ${!HELD[*]})"}
  echo "== fold $fold: holding out $held ${FOREST:+and $FOREST} ($(date -u +%H:%M:%S))"
  python train/colorize.py fit --config configs/trainer/default.yaml --config "$CONFIG" \
    "${STACKED[@]}" --data.holdout "[$held${FOREST:+, $FOREST}]" \
    --trainer.logger.init_args.version "${PREFIX}_$fold" "$@"
done
