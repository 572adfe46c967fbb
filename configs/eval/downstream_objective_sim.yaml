# The downstream-aware objective's models on the simulated hall and corridor (no model saw
# them), beside native images, camera CARN-M and the image-quality-trained signal models,
# judged at equal point budgets with paired block-bootstrap intervals:
#   lidarenh simulate --scene hall --scans 40 --out outputs/sim/judge-hall40
#   lidarenh simulate --scene corridor --scans 40 --out outputs/sim/judge-corridor40
#   python eval/odometry.py --config configs/eval/downstream_objective_sim.yaml
# The plain / objective checkpoints and their seeds: configs/eval/downstream_objective_balm.yaml
# says how to train them (FastSR nano1 on BALM 0-51 frame pairs, repeatability weight 0 / 0.3).
# The study: docs/reports/2026-12-25-downstream-budget-balm.md.
recordings:
  - {path: outputs/sim/judge-hall40, name: hall}
  # the corridor's lamps light its signal 44 times above the BALM-only models' training values
  # (their unit check stops the run): the gain the check measured on its first scan brings it
  # into every model's range (camera CARN-M and native images rescale each image anyway)
  - {path: "outputs/sim/judge-corridor40?signal_gain=0.0227", name: corridor}
out: results/odometry/downstream_objective_sim
combos: [rng_sig, comb_0]
baselines: [raw, voxel]
prior_work: []
equal_budget: [voxel, random, fps]
budgets: [200, 400, 800, 1600, 3200]
bootstrap: {block: 10, draws: 1000, seed: 0, level: 0.95, min_frames: 10}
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
workers: 1
