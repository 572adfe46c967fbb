# Leave-one-recording-out of the range-rank colorizer with chroma gains fitted on validation
# recordings (train/calibrate_chroma.py): each fold of loo_models_range.yaml, its a and b scaled
# by the factor in [0, 1] with the least chroma L1 over the 7 simulated scenes that no fold
# trained on and that are not the held-out forest (the scenes leave_one_out.yaml trains on;
# the real folds trained on no simulation). The gains are fitted before any row here is scored.
#   VAL="corridor-5scans-sensoros1-64 hall-3scans-seed3-sensoros1-128 hall-5scans-sensoros0-64
#        lab-easy-5scans-sensoros0-128 lab-hard-5scans-sensoros0-32 road-3scans-seed7-sensoros2-128
#        road-5scans-sensoros1-128"
#   for fold in city lab os0_32; do
#     python train/calibrate_chroma.py checkpoints/colorize/loo_range_$fold/checkpoints/last.ckpt \
#       checkpoints/colorize/loo_range_$fold/calibrated.ckpt \
#       --on $(for v in $VAL; do echo checkpoints/stores/colour_loo/sim/$v; done)
#   done
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models_range_calibrated.yaml --panels docs/colour_loo_calibrated
# The simulated scenes are those of leave_one_out.yaml's store (its folds simulate them into
# checkpoints/stores/colour_loo/sim/), or simulate each alone, e.g.
#   lidarenh simulate --scene hall --scans 5 --sensor os0-64 --out checkpoints/stores/colour_loo/sim/hall-5scans-sensoros0-64
#   lidarenh simulate --scene road --scans 3 --sensor os2-128 --seed 7 --out checkpoints/stores/colour_loo/sim/road-3scans-seed7-sensoros2-128
#   lidarenh simulate --scene forest --scans 3 --sensor os2-64 --out checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
recordings:
  - name: "city (OS1-128 street, no signal, L = reflectivity)"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_range_city/calibrated.ckpt
  - name: lab (OS0-128 indoor)
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_range_lab/calibrated.ckpt
  - name: os0-32 (OS0-32, one scan)
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_range_os0_32/calibrated.ckpt
  - name: simulated forest, unseen scene (city fold)
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_range_city/calibrated.ckpt
