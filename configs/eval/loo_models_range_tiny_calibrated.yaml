# Leave-one-recording-out of the fast colorizer: the folds of configs/models/colorize-fast.yaml
# (the tiny preset's widths on the range-rank recipe; FOREST= PREFIX=loo_range_tiny
# CONFIG=configs/models/colorize-fast.yaml eval/studies/train_leave_one_out.sh),
# each with its chroma gains fitted on the same 7 simulated validation scenes as the
# reference's (configs/eval/loo_models_range_calibrated.yaml's header, with
# loo_range_tiny_$fold in place of loo_range_$fold), before any row here was scored.
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models_range_tiny_calibrated.yaml
recordings:
  - name: "city (OS1-128 street, no signal, L = reflectivity)"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_range_tiny_city/calibrated.ckpt
  - name: lab (OS0-128 indoor)
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_range_tiny_lab/calibrated.ckpt
  - name: os0-32 (OS0-32, one scan)
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_range_tiny_os0_32/calibrated.ckpt
  - name: simulated forest, unseen scene (city fold)
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_range_tiny_city/calibrated.ckpt
