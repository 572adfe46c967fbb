"""`SRModule`: self-supervised super-resolution training of an injected network.

The network (CARN, CARN-M, ...) comes in through the constructor, so with LightningCLI the YAML
picks it by ``class_path``/``init_args``. Batches are the dicts of
:class:`lidarenh.data.datamodule.LidarImageDataModule`: ``lr`` (B, 1, h, w), ``hr``
(B, 1, h*s, w*s) float32 in normalised units, ``lr_mask``/``hr_mask`` bool, True = valid.

Training minimises a masked pixel loss (``loss``: L1 by default, L2, or the mean log of each
image's MSE, i.e. minus the mean PSNR that sr_quality reports) + ``edge_loss_weight`` x masked
gradient L1 (+ the downstream-aware objective on consecutive-scan pair batches, weights
``repeatability_weight`` / ``descriptor_weight``, lidarenh.training.repeatability_loss).
Each validation (and test) measures the network AND bicubic and nearest upsampling of the same
LR images: masked PSNR and SSIM in normalised units, and MAE in sensor units (metres for range).
Keys: ``val/psnr``, ``val/psnr_bicubic``, ``val/psnr_nearest``, ``val/psnr_gain_vs_bicubic``,
``val/ssim*``, ``val/range_mae_m*`` (``val/<channel>_mae*`` for other channels) and
``val/mae_reduction_vs_bicubic`` (1 - MAE / bicubic MAE). For range on full validation scans
(the sensor geometry comes from the datamodule's store) also the point-cloud scores of
lidarenh.training.cloud_metrics: ``val/chamfer*`` (symmetric Chamfer distance, metres) and
``val/flying*`` (share of SR points farther than 0.1 m and 1 % of their range from every real
point), for the network, bicubic and nearest.

Under DDP every metric is pooled over all processes' scans (torchmetrics sums, reduced on
compute; each validation scan is evaluated once, see lidarenh.data.distributed), so the
logged numbers and the best-checkpoint choice equal a single-process validation.
"""

from __future__ import annotations

import lightning as L
import torch
from lightning.pytorch.cli import LRSchedulerCallable, OptimizerCallable
from lightning.pytorch.loggers import TensorBoardLogger
from torch import nn
from torchmetrics import MeanMetric

from lidarenh.checkpoint import inference_spec, load_weights
from lidarenh.data.value_stats import training_statistics
from lidarenh.errors import ConfigError
from lidarenh.nets.carn import upsample_image
from lidarenh.preprocess.degrade import scale_factors
from lidarenh.preprocess.normalize import ChannelNorm
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.training.cloud_metrics import scan_cloud_scores
from lidarenh.training.distill import Teacher
from lidarenh.training.metrics import (
    compute_over_ranks,
    masked_gradient_l1,
    masked_l1,
    masked_mae,
    masked_mse,
    masked_psnr,
    masked_ssim,
)
from lidarenh.training.repeatability_loss import (
    OBJECTIVE_SCALES,
    RepeatabilityObjective,
    enhanced_pair,
    weighted_terms,
)

BASELINES = ("bicubic", "nearest")  # interpolations measured beside the network
LOSSES = ("l1", "l2", "log_l2")  # the pixel losses SRModule(loss=...) trains with
STAGES = ("val", "test")


class SRModule(L.LightningModule):
    """Masked-L1 super-resolution of one lidar channel.

    Args:
        net: maps (B, 1, h, w) -> (B, 1, h*scale, w*scale) in normalised units.
        optimizer: builds the optimizer from the parameters (YAML: class_path torch.optim.AdamW).
        scheduler: optional; builds the LR scheduler from the optimizer.
        scheduler_interval: "epoch" or "step": when the scheduler steps.
        edge_loss_weight: weight of the masked gradient (edge) L1 added to the pixel loss.
        loss: the pixel loss, one of LOSSES (see pixel_loss); "l2" and "log_l2" fine-tune for
            PSNR, an L2 metric.
        channel: lidar channel the model enhances ("range", "signal", "near_ir", "reflectivity").
        scale: upsampling factor (linked from the datamodule by train/sr.py).
        normalization: the channel's normalisation constants (ChannelNorm.to_dict()); linked
            from the datamodule; None = the channel's documented default.
        degradation: how LR was made from HR (recorded in the checkpoint).
        init_from: weights-only initialisation (fine-tuning) from a checkpoint; distinct from
            resuming a run with ``--ckpt_path``.
        teacher: an SR checkpoint of the same channel, scale and normalisation whose outputs
            the network also learns (distillation, lidarenh.training.distill).
        teacher_weight: the teacher's share of the pixel loss (the rest: the ground truth).
        image_panels: how many validation images get a LR / bicubic / SR / HR panel.
        repeatability_weight: weight of the downstream-aware objective's corner-agreement term
            (lidarenh.training.repeatability_loss) on the SR outputs of consecutive frames
            (``data.pairs: true``); 0 (the default) trains exactly as without it.
        descriptor_weight: weight of its contrastive descriptor term.
        objective: options of :class:`RepeatabilityObjective` (samples, patch, temperature).
        objective_scale: the images the objective scores: "sampler" (default) the network's
            outputs of the native scans t and t + 1 (what the sampler detects on, `scale` x
            native), "training" its outputs of their degraded inputs (native size, cheaper).
    """

    def __init__(
        self,
        net: nn.Module,
        optimizer: OptimizerCallable = torch.optim.AdamW,
        scheduler: LRSchedulerCallable | None = None,
        scheduler_interval: str = "epoch",
        edge_loss_weight: float = 0.0,
        loss: str = "l1",
        channel: str = "range",
        scale: int = 2,
        normalization: dict | None = None,
        degradation: str = "area",
        init_from: str | None = None,
        image_panels: int = 2,
        teacher: str | None = None,
        teacher_weight: float = 0.5,
        repeatability_weight: float = 0.0,
        descriptor_weight: float = 0.0,
        objective: dict | None = None,
        objective_scale: str = "sampler",
    ):
        super().__init__()
        if scheduler_interval not in ("epoch", "step"):
            raise ConfigError(
                f"scheduler_interval must be 'epoch' or 'step', not {scheduler_interval!r}"
            )
        if objective_scale not in OBJECTIVE_SCALES:
            raise ConfigError(f"objective_scale must be one of {OBJECTIVE_SCALES}, not "
                              f"{objective_scale!r}")
        if loss not in LOSSES:
            raise ConfigError(f"loss must be one of {LOSSES}, not {loss!r}")
        net_scales = getattr(net, "scales", (scale,))
        if scale not in net_scales:
            raise ConfigError(f"the network upsamples by {tuple(net_scales)}, the data by {scale}")
        # (row, column) factors: (k, k), or (k, 1) when whole beams were dropped
        self.factors = scale_factors(degradation, scale)
        net_factors = tuple(getattr(net, "factors", self.factors))
        if len(net_scales) == 1 and net_factors != self.factors:
            raise ConfigError(
                f"the network upsamples rows x columns by {net_factors}, the {degradation!r} "
                f"data by {self.factors}"
            )
        if normalization:
            norm = ChannelNorm.from_dict(normalization)
        else:
            norm = ChannelNorm.for_channel(channel)
        normalization = norm.to_dict()
        self.save_hyperparameters(ignore=["net", "optimizer", "scheduler"])
        self.hparams["normalization"] = normalization
        self.net = net
        self.norm = norm
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        self.multi_scale = len(net_scales) > 1
        names = ["psnr", "ssim", "mae", *(["chamfer", "flying"] if channel == "range" else [])]
        self._geometries: dict[str, SensorGeometry | None] = {}
        self.metrics = nn.ModuleDict(
            {
                stage: nn.ModuleDict(
                    {
                        f"{n}{s}": MeanMetric(nan_strategy="ignore")
                        for n in names
                        for s in ["", *(f"_{b}" for b in BASELINES)]
                    }
                    | {"psnr_gain_vs_bicubic": MeanMetric(nan_strategy="ignore")}
                )
                for stage in STAGES
            }
        )
        self.objective = RepeatabilityObjective(**(objective or {}))
        if init_from:
            load_weights(self.net, init_from)
        # a list: the frozen teacher is no submodule (not in the state dict, not trained)
        self._teacher = [Teacher(teacher, channel, scale, normalization, teacher_weight)
                         ] if teacher else []

    # -- network ---------------------------------------------------------------------------
    def forward(self, lr: torch.Tensor) -> torch.Tensor:
        """(B, 1, h, w) normalised -> (B, 1, h*scale, w*scale) normalised."""
        scale = self.hparams.scale
        return self.net(lr, scale) if self.multi_scale else self.net(lr)

    def _check_batch(self, batch: dict) -> None:
        lr, hr = batch["lr"], batch["hr"]
        sy, sx = self.factors
        if hr.shape[-2:] != (lr.shape[-2] * sy, lr.shape[-1] * sx):
            raise ConfigError(
                f"batch lr {tuple(lr.shape[-2:])} and hr {tuple(hr.shape[-2:])} differ by other "
                f"factors than the model's rows x columns {self.factors}"
            )

    # -- training --------------------------------------------------------------------------
    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        self._check_batch(batch)
        sr = self(batch["lr"])
        hr, mask = batch["hr"], batch["hr_mask"]
        pixel = pixel_loss(self.hparams.loss, sr, hr, mask)
        size = hr.shape[0]
        if self._teacher:
            teacher = self._teacher[0]
            taught = pixel_loss(self.hparams.loss, sr, teacher(batch["lr"]), mask)
            self.log(f"train/teacher_{self.hparams.loss}", taught, batch_size=size)
            pixel = (1 - teacher.weight) * pixel + teacher.weight * taught
        loss = pixel
        if self.hparams.edge_loss_weight > 0:
            edge = masked_gradient_l1(sr, hr, mask)
            loss = loss + self.hparams.edge_loss_weight * edge
            self.log("train/edge_l1", edge, batch_size=size)
        if self.hparams.repeatability_weight > 0 or self.hparams.descriptor_weight > 0:
            loss = loss + self._downstream_loss(batch, sr)
        self.log(f"train/{self.hparams.loss}", pixel, batch_size=size)
        self.log("train/loss", loss, prog_bar=True, batch_size=size)
        return loss

    def _downstream_loss(self, batch: dict, sr: torch.Tensor) -> torch.Tensor:
        """The weighted repeatability + descriptor terms of frames t and t + 1 (logged)."""
        hp = self.hparams
        images, masks, matches, factors = enhanced_pair(self, batch, self.factors,
                                                        hp.objective_scale)
        terms = self.objective(*images, *masks, *matches, descriptors=hp.descriptor_weight > 0,
                               factors=factors)
        size = sr.shape[0]
        for name, value in terms.items():
            self.log(f"train/{name}", value, batch_size=size)
        return weighted_terms(terms, hp.repeatability_weight, hp.descriptor_weight)

    def configure_optimizers(self):
        optimizer = self.optimizer_factory(self.parameters())
        if self.scheduler_factory is None:
            return optimizer
        scheduler = self.scheduler_factory(optimizer)
        interval = self.hparams.scheduler_interval
        schedule = {"scheduler": scheduler, "interval": interval}
        return {"optimizer": optimizer, "lr_scheduler": schedule}

    # -- evaluation ------------------------------------------------------------------------
    def validation_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "val")

    def test_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "test")

    def predict_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        return self(batch["lr"])

    def _evaluate(self, batch: dict, batch_idx: int, stage: str) -> None:
        self._check_batch(batch)
        lr, hr, mask = batch["lr"], batch["hr"], batch["hr_mask"]
        preds = {"": self(lr)} | {f"_{b}": upsample_image(lr, self.factors, b) for b in BASELINES}
        metrics = self.metrics[stage]
        hr_native = self.norm.inverse(hr)
        valid = mask.expand_as(hr)
        psnr = {}
        for suffix, pred in preds.items():
            psnr[suffix] = masked_psnr(pred, hr, mask)
            metrics[f"psnr{suffix}"].update(psnr[suffix])
            metrics[f"ssim{suffix}"].update(masked_ssim(pred, hr, mask))
            # MAE in sensor units, weighted by valid pixels so it is a per-pixel mean overall
            mae = masked_mae(self.norm.inverse(pred), hr_native, mask)
            weight = valid.flatten(1).sum(1).to(mae.dtype)
            metrics[f"mae{suffix}"].update(mae, weight)
        metrics["psnr_gain_vs_bicubic"].update(psnr[""] - psnr["_bicubic"])
        if "chamfer" in metrics:
            self._update_cloud_metrics(batch, preds, metrics)
        if batch_idx == 0:
            self._log_panels(lr, preds, hr, mask, stage)

    def _update_cloud_metrics(self, batch: dict, preds: dict, metrics: nn.ModuleDict) -> None:
        """Chamfer distance and flying-point share of every full scan whose geometry is known.

        SR points are the output pixels whose LR pixel is valid (what `lidarenh upsample`
        writes); the real cloud is the valid HR pixels; both along the real scan's rays.
        """
        lr_keep = upsample_image(batch["lr_mask"].float(), self.factors, "nearest") > 0.5
        hr = self.norm.inverse(batch["hr"]).detach().cpu().numpy()
        hr_mask = batch["hr_mask"].cpu().numpy()
        for i, rec_id in enumerate(batch.get("recording", [])):
            geometry = self._geometry(rec_id)
            if geometry is None or hr.shape[-2] > geometry.H or hr.shape[-1] > geometry.W:
                continue
            for suffix, pred in preds.items():
                scores = scan_cloud_scores(
                    self.norm.inverse(pred[i, 0]).detach().cpu().numpy(),
                    lr_keep[i, 0].cpu().numpy(), hr[i, 0], hr_mask[i, 0], geometry,
                )
                if scores["points"]:
                    chamfer, flying = (torch.tensor(scores[k], device=self.device)
                                       for k in ("chamfer_m", "flying"))
                    metrics[f"chamfer{suffix}"].update(chamfer)
                    metrics[f"flying{suffix}"].update(flying, float(scores["points"]))

    def _geometry(self, rec_id: str) -> SensorGeometry | None:
        """The SensorGeometry of a store recording (cached), None outside a datamodule store."""
        if rec_id not in self._geometries:
            dm = getattr(self.trainer, "datamodule", None) if self._trainer is not None else None
            found = None
            for store in getattr(dm, "stores", []) or []:
                rec = next((r for r in store.recordings if r.id == rec_id), None)
                if rec is not None and rec.geometry:
                    found = SensorGeometry.from_dict(rec.geometry)
                    break
            self._geometries[rec_id] = found
        return self._geometries[rec_id]

    def on_validation_epoch_end(self) -> None:
        self._log_epoch("val")

    def on_test_epoch_end(self) -> None:
        self._log_epoch("test")

    def _log_epoch(self, stage: str) -> None:
        channel = self.hparams.channel
        mae_name = "range_mae_m" if channel == "range" else f"{channel}_mae"
        # pooled over every process's scans (the metrics' sums are reduced over ranks)
        pooled = compute_over_ranks(self.metrics[stage], self.trainer.strategy)
        values = {f"{stage}/{name.replace('mae', mae_name, 1)}": v for name, v in pooled.items()}
        mae = values.get(f"{stage}/{mae_name}")
        mae_bicubic = values.get(f"{stage}/{mae_name}_bicubic")
        if mae is not None and mae_bicubic is not None and mae_bicubic > 0:
            values[f"{stage}/mae_reduction_vs_bicubic"] = 1.0 - mae / mae_bicubic
        # every rank holds the same numbers now; sync_dist averages identical values (what
        # Lightning expects of epoch-level logs under DDP), it does not pool them
        self.log_dict(values, sync_dist=True)

    def _log_panels(self, lr, preds, hr, mask, stage: str) -> None:
        """TensorBoard image: one row per image, LR (nearest) | bicubic | SR | HR side by side."""
        n = self.hparams.image_panels
        if n <= 0 or not self.trainer.is_global_zero:
            return
        logger = next((lg for lg in self.loggers if isinstance(lg, TensorBoardLogger)), None)
        if logger is None:
            return
        rows = []
        for i in range(min(n, hr.shape[0])):
            valid = hr[i][mask[i].expand_as(hr[i])]
            # display range: the HR image's 1st-99th percentile, so dark channels stay visible
            lo, hi = (torch.quantile(valid.float(), torch.tensor([0.01, 0.99], device=hr.device))
                      if valid.numel() else (hr.new_tensor(0.0), hr.new_tensor(1.0)))
            panels = [preds["_nearest"][i], preds["_bicubic"][i], preds[""][i], hr[i]]
            row = torch.cat([(p - lo) / (hi - lo).clamp_min(1e-6) for p in panels], dim=-1)
            rows.append(row.clamp(0, 1))  # (1, H, 4W)
        grid = torch.cat(rows, dim=-2).float().cpu()  # (1, n*H, 4W)
        logger.experiment.add_image(
            f"{stage}/lr_bicubic_sr_hr", grid, global_step=self.global_step, dataformats="CHW"
        )

    # -- checkpoint ------------------------------------------------------------------------
    def on_save_checkpoint(self, checkpoint: dict) -> None:
        """Add the inference facts (lidarenh.checkpoint): `lidarenh upsample` needs nothing else."""
        dm = getattr(self.trainer, "datamodule", None) if self._trainer is not None else None
        checkpoint["lidarenh"] = inference_spec(
            "sr",
            self.net,
            "net.",
            channel=self.hparams.channel,
            scale=self.hparams.scale,
            scales=[self.hparams.scale],
            factors=list(self.factors),
            normalization=dict(self.hparams.normalization),
            degradation=self.hparams.degradation,
            data=_plain(dict(getattr(dm, "hparams", {}) or {})),
            **training_statistics(dm, getattr(self.net, "rescales_each_image", False)),
        )


def pixel_loss(kind: str, pred: torch.Tensor, target: torch.Tensor,
               mask: torch.Tensor) -> torch.Tensor:
    """Scalar loss of (B, 1, H, W) predictions over the valid pixels (mask (B, 1, H, W) bool).

    "l1": mean |error| over the batch's valid pixels; "l2": mean squared error over them;
    "log_l2": mean over the images of log10(that image's MSE + 1e-6), = -(mean PSNR) / 10 for
    a data range of 1, so an image with small residuals counts as much as a noisy one (the
    pooled PSNR of eval/sr_quality.py is such a mean; images without valid pixels are skipped).
    """
    if kind == "l1":
        return masked_l1(pred, target, mask)
    if kind == "l2":
        valid = mask.expand_as(pred).to(pred.dtype)
        return ((pred - target) ** 2 * valid).sum() / valid.sum().clamp_min(1)
    mse = masked_mse(pred, target, mask)
    mse = mse[~torch.isnan(mse)]  # images without a valid pixel
    return torch.log10(mse + 1e-6).mean() if mse.numel() else pred.sum() * 0


def _plain(value):
    """Reduce a hyper-parameter structure to JSON-like data (safe for weights-only loading)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)
