# Leave-one-recording-out of the rank-input colorizer (configs/colorize/rank_input.yaml stacked
# on leave_one_out.yaml): per real recording with near-IR and reflectivity, a checkpoint that
# never saw it, each fold holding out its recording and the simulated forest; trained by
#   PREFIX=loo_rank_w CONFIG2=configs/colorize/rank_input.yaml eval/studies/train_leave_one_out.sh
# Trains nothing:
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models_rank.yaml --panels docs/colour_loo
# The OSF/pcap copies of the city and lab scans are the same recordings as the bags: they are
# not listed twice. The simulated forest is scored by every fold (an unseen scene).
recordings:
  - name: "city (OS1-128 street, no signal, L = reflectivity)"
    recording: ../shared/data/bags/os1-128-city-3scans.bag
    checkpoint: checkpoints/colorize/loo_rank_w_city/checkpoints/last.ckpt
  - name: lab (OS0-128 indoor)
    recording: ../shared/data/bags/os0-128-lab-2scans
    checkpoint: checkpoints/colorize/loo_rank_w_lab/checkpoints/last.ckpt
  - name: os0-32 (OS0-32, one scan)
    recording: ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    checkpoint: checkpoints/colorize/loo_rank_w_os0_32/checkpoints/last.ckpt
  - name: simulated forest, unseen scene (city fold)
    recording: checkpoints/stores/colour_loo/sim/forest-3scans-sensoros2-64
    checkpoint: checkpoints/colorize/loo_rank_w_city/checkpoints/last.ckpt
