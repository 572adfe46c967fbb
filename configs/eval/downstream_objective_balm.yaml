# The downstream-aware objective on real data: BALM's test scans 58-69 (never read in training or
# in choosing), judged at equal point budgets with paired block-bootstrap intervals.
#   python train/rebuild.py sr-signal-x2-fast-downstream      # the objective's model (shipped)
#   python train/sr.py fit --config configs/models/sr-signal-x2-fast-downstream.yaml \
#       --model.repeatability_weight 0 --trainer.logger.init_args.version dsw_0_0
#   and seeds 1 and 2 of both (--seed_everything S), in the run folders dsw_0_0_sS and
#   dsw_0.3_0_sS (--model.repeatability_weight 0.3), the spread of training seeds
#   python eval/odometry.py --config configs/eval/downstream_objective_balm.yaml
# Model sets: native images; the camera-pretrained CARN-M; the shipped lidar-trained signal
# models (CARN and FastSR nano1, trained on BALM 0-51 with TIERS and the lab bag); the same
# FastSR trained on BALM 0-51 pairs without the objective (plain) and with it (objective).
# The study: docs/reports/2026-12-25-downstream-objective-balm.md.
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm-58-69, first_scan: 58}
out: results/odometry/downstream_objective_balm
combos: [rng_sig, comb_0]
baselines: [raw, voxel]
prior_work: []
equal_budget: [voxel, random, fps]
budgets: [200, 400, 800, 1600, 3200, 6400]
bootstrap: {block: 6, draws: 1000, seed: 0, level: 0.95, min_frames: 10}
models:
  - {name: native}
  - {name: camera-carn-m, sr: [checkpoints/reference/camera-carn-m-x2]}
  - {name: lidar-carn, sr: [checkpoints/reference/sr-signal-x2]}
  - {name: lidar-fast, sr: [checkpoints/reference/sr-signal-x2-fast.ckpt]}
  - {name: plain, sr: [checkpoints/sr/dsw_0_0/checkpoints/last.ckpt]}
  - {name: objective, sr: [checkpoints/reference/sr-signal-x2-fast-downstream.ckpt]}
  - {name: plain-s1, sr: [checkpoints/sr/dsw_0_0_s1/checkpoints/last.ckpt]}
  - {name: plain-s2, sr: [checkpoints/sr/dsw_0_0_s2/checkpoints/last.ckpt]}
  - {name: objective-s1, sr: [checkpoints/sr/dsw_0.3_0_s1/checkpoints/last.ckpt]}
  - {name: objective-s2, sr: [checkpoints/sr/dsw_0.3_0_s2/checkpoints/last.ckpt]}
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 2
