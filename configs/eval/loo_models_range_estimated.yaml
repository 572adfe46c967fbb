# Leave-one-recording-out of the range-rank colorizer with each scan's near field measured
# (colour spec version 4: configs/models/colorize.yaml with each fold's data.holdout, real
# recordings only): calibrated with the input mix (--mix: the chosen
# calibration, lower L1 on the validation scenes than gains alone for each fold), with gains
# alone, and as trained. Trained by
#   FOREST= PREFIX=loo_nfest CONFIG=configs/models/colorize.yaml eval/studies/train_leave_one_out.sh
# Chroma gains fitted, as loo_models_range_calibrated.yaml, on the 7 simulated scenes that no
# fold trained on and that are not the held-out forest, before any row here was scored:
#   VAL="corridor-5scans-sensoros1-64 hall-3scans-seed3-sensoros1-128 hall-5scans-sensoros0-64
#        lab-easy-5scans-sensoros0-128 lab-hard-5scans-sensoros0-32 road-3scans-seed7-sensoros2-128
#        road-5scans-sensoros1-128"
#   for fold in city lab os0_32; do
#     python train/calibrate_chroma.py checkpoints/colorize/loo_nfest_$fold/checkpoints/last.ckpt \
#       checkpoints/colorize/loo_nfest_$fold/mixed.ckpt --mix \
#       --on $(for v in $VAL; do echo checkpoints/stores/colour_loo/sim/$v; done)
#     # the same without --mix writes calibrated.ckpt (gains alone)
#   done
# Trains nothing:
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models_range_estimated.yaml --panels docs/colour_loo_estimated
# The shipped reference colorizer is the city fold calibrated by the worst validation scene
# (--objective worst): configs/eval/loo_models_range_worst.yaml.
# The simulated scenes are those of leave_one_out.yaml's store (see loo_models_range_calibrated.yaml
# for simulating each alone).
recordings:
  - name: "city (OS1-128 street, no signal, L = reflectivity), input mix"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_nfest_city/mixed.ckpt
  - name: lab (OS0-128 indoor), input mix
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_nfest_lab/mixed.ckpt
  - name: os0-32 (OS0-32, one scan), input mix
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_nfest_os0_32/mixed.ckpt
  - name: simulated forest, unseen scene (city fold), input mix
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_nfest_city/mixed.ckpt
  - name: "city (OS1-128 street, no signal, L = reflectivity), calibrated"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_nfest_city/calibrated.ckpt
  - name: lab (OS0-128 indoor), calibrated
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_nfest_lab/calibrated.ckpt
  - name: os0-32 (OS0-32, one scan), calibrated
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_nfest_os0_32/calibrated.ckpt
  - name: simulated forest, unseen scene (city fold), calibrated
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_nfest_city/calibrated.ckpt
  - name: "city, no gains"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_nfest_city/checkpoints/last.ckpt
  - name: lab, no gains
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_nfest_lab/checkpoints/last.ckpt
  - name: os0-32, no gains
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_nfest_os0_32/checkpoints/last.ckpt
  - name: simulated forest (city fold), no gains
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_nfest_city/checkpoints/last.ckpt
