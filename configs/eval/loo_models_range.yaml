# Leave-one-recording-out of the range-rank colorizer (colour spec version 3: configs/colorize/
# range_rank.yaml stacked on leave_one_out.yaml, real recordings only): per real recording with
# near-IR and reflectivity, a checkpoint that never saw it; trained by
#   FOREST= PREFIX=loo_range CONFIG2=configs/colorize/range_rank.yaml eval/studies/train_leave_one_out.sh
# Trains nothing:
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models_range.yaml --panels docs/colour_loo_range
# The simulated forest (no fold trained on any simulation) is the one of leave_one_out.yaml's
# store, which its folds simulate (checkpoints/stores/colour_loo/sim/), or simulate it alone:
#   lidarenh simulate --scene forest --scans 3 --sensor os2-64 --out checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
recordings:
  - name: "city (OS1-128 street, no signal, L = reflectivity)"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_range_city/checkpoints/last.ckpt
  - name: lab (OS0-128 indoor)
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_range_lab/checkpoints/last.ckpt
  - name: os0-32 (OS0-32, one scan)
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_range_os0_32/checkpoints/last.ckpt
  - name: simulated forest, unseen scene (city fold)
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_range_city/checkpoints/last.ckpt
