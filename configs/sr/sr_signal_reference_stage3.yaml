# Stage 3 of the reference signal x2 SR model: fine-tune sr_signal_reference_stage2.yaml's
# last.ckpt (weights only) for PSNR, the score: loss log_l2 (the mean over crops of log10 MSE,
# = minus their mean PSNR / 10, so the TIERS crops' small residuals count as much as the lab and
# simulated scans' large ones), no edge loss, learning rate 3e-4 annealed to zero per step
# (cosine over the 5 x 514 steps), TIERS repeated 6 times per epoch (BALM 3 times as in stage 2).
# Same data, same hold-outs. Chosen on the validation scans (eval/studies/signal_sr_table.py
# --sets validation, see README) over MSE, 1 or 3 epochs and TIERS 3 times.
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml \
#       --config configs/sr/sr_signal_reference_stage2.yaml \
#       --config configs/sr/sr_signal_reference_stage3.yaml
# Validation inside the run is off (the validation scans are scored by
# `python eval/studies/signal_sr_table.py --sets validation`).
trainer:
  max_epochs: 5
  max_time: "00:01:00:00"     # a guard only; 2570 steps, 20 min on 2 busy shared cores
  check_val_every_n_epoch: 1
  limit_val_batches: 0
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr_signal_reference_stage3
model:
  init_from: checkpoints/sr/sr_signal_reference_stage2/checkpoints/last.ckpt
  loss: log_l2                # PSNR is -10 log10(MSE), pooled as a mean over images
  edge_loss_weight: 0.0
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.0003
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 2570             # = the steps of max_epochs (scheduler_interval: step)
  scheduler_interval: step
data:
  holdout:                  # as in sr_signal_reference.yaml (restated: the scans never seen)
    - tiers-os0-128-signal-png:200-299
    - balm-os0-64-70scans:52-69
    - os0-128-lab-2scans:1
  source_weights:
    os0-128-lab-2scans: 8
    tiers-os0-128-signal-png: 6
    balm-os0-64-70scans: 3
