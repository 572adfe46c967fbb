# Leave-one-recording-out of the spec-4 range-rank colorizer (the folds of
# loo_models_range_estimated.yaml, not retrained), calibrated with the input mix by the WORST
# validation recording instead of all their pixels pooled (train/calibrate_chroma.py --mix
# --objective worst): each channel's (network, input rank) coefficients on the 0.05 grid are
# the pair whose largest L1 over grey, scene by scene, is least, so a channel that one
# validation scene contradicts stays grey. The same 7 simulated validation scenes:
#   VAL="corridor-5scans-sensoros1-64 hall-3scans-seed3-sensoros1-128 hall-5scans-sensoros0-64
#        lab-easy-5scans-sensoros0-128 lab-hard-5scans-sensoros0-32 road-3scans-seed7-sensoros2-128
#        road-5scans-sensoros1-128"
#   for fold in city lab os0_32; do
#     python train/calibrate_chroma.py checkpoints/colorize/loo_nfest_$fold/checkpoints/last.ckpt \
#       checkpoints/colorize/loo_nfest_$fold/worst.ckpt --mix --objective worst \
#       --on $(for v in $VAL; do echo checkpoints/stores/colour_loo/sim/$v; done)
#   done
# Trains nothing (the worst-case rows come last, so theirs are the panels written):
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models_range_worst.yaml --panels docs/colour_loo_worst
# The worst-case objective was chosen with the pooled mix's forest score (0.760) known: these
# rows are not a blind held-out choice (docs/reports/2026-12-24-colour-leave-one-out.md).
recordings:
  - name: "city (OS1-128 street, no signal, L = reflectivity), pooled mix"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_nfest_city/mixed.ckpt
  - name: lab (OS0-128 indoor), pooled mix
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_nfest_lab/mixed.ckpt
  - name: os0-32 (OS0-32, one scan), pooled mix
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_nfest_os0_32/mixed.ckpt
  - name: simulated forest, unseen scene (city fold), pooled mix
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_nfest_city/mixed.ckpt
  - name: "city (OS1-128 street, no signal, L = reflectivity), worst-case mix"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_nfest_city/worst.ckpt
  - name: lab (OS0-128 indoor), worst-case mix
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_nfest_lab/worst.ckpt
  - name: os0-32 (OS0-32, one scan), worst-case mix
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_nfest_os0_32/worst.ckpt
  - name: simulated forest, unseen scene (city fold), worst-case mix
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_nfest_city/worst.ckpt
