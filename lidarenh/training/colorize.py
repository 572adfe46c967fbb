"""`ColorizeModule`: DeOldify's NoGAN schedule for an injected colorizer and critic.

NoGAN (jantic/DeOldify) trains a GAN without most of its instability: the generator first
learns with a pixel loss alone, the critic then learns to tell its outputs from targets while
the generator is frozen, and only a short adversarial phase follows. Here the phases are data:

.. code-block:: yaml

    phases:
      - {name: generator, epochs: 8}   # chroma L1 + ssim_weight x (1 - SSIM)
      - {name: critic, epochs: 2}      # critic on frozen generator outputs vs targets
      - {name: gan, epochs: 2}         # critic step, then generator: adversarial + pixel loss

Epochs are counted from the start of training, so resuming (``--ckpt_path last``) continues
in the right phase. Optimisation is manual (two optimisers, phase-dependent steps).

Batches are those of :class:`lidarenh.data.colour_pairs.ColourDataModule`: ``luminance``
(B, 1, H, W) in [0, 1], ``chroma`` (B, 2, H, W) Lab (a, b) / 128, ``mask`` (B, 1, H, W) bool.
Each validation measures the network and two baselines on the same batches: grey (zero
chroma) and the mean training chroma. Keys (Lab units): ``val/chroma_l1``,
``val/chroma_l1_grey``, ``val/chroma_l1_mean``, ``val/chroma_l1_vs_mean`` (ratio),
``val/chroma_l1_a*`` (a channel only), ``val/colourfulness*`` and the spatial-coherence
numbers ``val/roughness`` / ``_target`` / ``_noise`` / ``_target_noise``,
``val/roughness_vs_target`` and ``val/coherence_vs_noise`` = roughness / roughness of the same
colours shuffled over the scan (1 = as rough as noise, well below 1 = coherent regions; see
lidarenh.training.colour_metrics).
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass

import kornia
import lightning as L
import torch
import torch.nn.functional as F
from lightning.pytorch.loggers import TensorBoardLogger
from torch import nn
from torchmetrics import MeanMetric

from lidarenh.checkpoint import inference_spec, load_weights
from lidarenh.data.value_stats import training_statistics
from lidarenh.errors import ConfigError
from lidarenh.preprocess.colour import (
    ColourSpec,
    colourfulness,
    compose_rgb,
    describe_spec,
    resolve_spec,
)
from lidarenh.training.colour_metrics import (
    chroma_l1,
    chroma_roughness,
    colour_panel,
    noise_roughness,
)
from lidarenh.training.metrics import compute_over_ranks
from lidarenh.training.repeatability_loss import (
    RepeatabilityObjective,
    colourized_pair,
    weighted_terms,
)

PHASES = ("generator", "critic", "gan")
STAGES = ("val", "test")
# per-image validation metrics, averaged over every image of every process (see _evaluate)
IMAGE_METRICS = (
    "chroma_l1", "chroma_l1_grey", "chroma_l1_mean", "chroma_l1_a", "chroma_l1_a_mean",
    "roughness", "roughness_target", "roughness_noise", "roughness_target_noise",
    "colourfulness", "colourfulness_target", "colourfulness_mean",
)


@dataclass
class Phase:
    """One step of the NoGAN schedule: ``name`` in generator / critic / gan, for ``epochs``."""

    name: str = "generator"
    epochs: int = 1


class ColorizeModule(L.LightningModule):
    """NoGAN training of a colorizer (luminance -> chroma) with a patch critic.

    Args:
        net: the generator, e.g. :class:`lidarenh.nets.colorizer.Colorizer`.
        critic: e.g. :class:`lidarenh.nets.critic.PatchCritic` on (L, a, b); required when
            a phase is "critic" or "gan".
        phases: the schedule (see the module docstring); default one generator phase.
        lr: generator learning rate (AdamW, betas (0.5, 0.99) as DeOldify's GAN phase uses).
        critic_lr: critic learning rate.
        weight_decay: AdamW weight decay for both.
        ssim_weight: weight of (1 - masked SSIM of the chroma) in the pixel loss.
        adversarial_weight: weight of the adversarial term in the gan phase's generator loss
            (the pixel loss keeps weight ``pixel_weight``).
        pixel_weight: weight of the pixel loss in the gan phase.
        cosine: decay both learning rates along a cosine over the whole schedule (to 1 %).
        init_from: weights-only initialisation of `net` from a checkpoint (fine-tuning);
            distinct from resuming with ``--ckpt_path``.
        image_panels: images in the TensorBoard input / prediction / target panel.
        repeatability_weight: weight of the downstream-aware objective's corner-agreement term
            (lidarenh.training.repeatability_loss) on the colorized sRGB of consecutive frames
            (``data.pairs: true``), added to the generator's loss in the generator and gan
            phases; 0 (the default) trains exactly as without it.
        descriptor_weight: weight of its contrastive descriptor term.
        objective: options of :class:`RepeatabilityObjective` (samples, patch, temperature).
    """

    def __init__(
        self,
        net: nn.Module,
        critic: nn.Module | None = None,
        phases: list[Phase] | None = None,
        lr: float = 1e-3,
        critic_lr: float = 2e-4,
        weight_decay: float = 1e-4,
        ssim_weight: float = 0.5,
        adversarial_weight: float = 0.05,
        pixel_weight: float = 1.0,
        cosine: bool = False,
        init_from: str | None = None,
        image_panels: int = 2,
        repeatability_weight: float = 0.0,
        descriptor_weight: float = 0.0,
        objective: dict | None = None,
    ) -> None:
        super().__init__()
        self.save_hyperparameters(ignore=["net", "critic"])
        self.automatic_optimization = False
        self.net = net
        self.critic = critic
        self.phases = [p if isinstance(p, Phase) else Phase(**p) for p in phases or [Phase()]]
        for p in self.phases:
            if p.name not in PHASES or p.epochs < 1:
                raise ConfigError(
                    f"phase {p.name!r} x {p.epochs}: expected a name in {', '.join(PHASES)} "
                    f"and epochs >= 1"
                )
        if critic is None and any(p.name != "generator" for p in self.phases):
            raise ConfigError("phases 'critic' and 'gan' need a model.critic, found none")
        if min(repeatability_weight, descriptor_weight) < 0:
            raise ConfigError("repeatability_weight and descriptor_weight must be >= 0")
        weighted = repeatability_weight > 0 or descriptor_weight > 0
        self.objective = RepeatabilityObjective(**(objective or {})) if weighted else None
        # The mean-chroma baseline; filled from the datamodule, saved with the weights.
        self.register_buffer("mean_chroma", torch.zeros(2))
        self.spec: dict | None = None
        # states are sums and counts, reduced over all processes by compute() (not saved)
        self.metrics = nn.ModuleDict({
            stage: nn.ModuleDict({k: MeanMetric(nan_strategy="ignore") for k in IMAGE_METRICS})
            for stage in STAGES
        })
        if init_from:
            load_weights(self.net, init_from)

    # -- schedule ----------------------------------------------------------------------------
    def phase_at(self, epoch: int) -> str:
        """Phase name of `epoch` (0-based); the last phase continues past the schedule."""
        end = 0
        for p in self.phases:
            end += p.epochs
            if epoch < end:
                return p.name
        return self.phases[-1].name

    @property
    def phase(self) -> str:
        return self.phase_at(self.current_epoch)

    def setup(self, stage: str) -> None:
        dm = getattr(self.trainer, "datamodule", None)
        if dm is not None and hasattr(dm, "mean_chroma"):
            self.mean_chroma.copy_(dm.mean_chroma)
            self.spec = asdict(resolve_spec(dm.spec))

    # -- losses ------------------------------------------------------------------------------
    def forward(self, seen: torch.Tensor) -> torch.Tensor:
        """(B, 1, H, W) what the network sees -> (B, 2, H, W) chroma (Lab / 128): luminance in
        [0, 1], or the batch's ``net_input`` (ranks) when the spec's net_input is not L."""
        return self.net(seen)

    def pixel_loss(self, pred, target, mask) -> torch.Tensor:
        """Masked chroma L1 + ssim_weight x (1 - masked SSIM), chroma in [-1, 1]."""
        m = mask.expand_as(pred).to(pred.dtype)
        l1 = ((pred - target).abs() * m).sum() / m.sum().clamp_min(1)
        if self.hparams.ssim_weight <= 0:
            return l1
        ssim = kornia.metrics.ssim(pred * m, target * m, 11, max_val=2.0)
        ssim = (ssim * m).sum() / m.sum().clamp_min(1)
        return l1 + self.hparams.ssim_weight * (1 - ssim)

    def critic_input(self, luminance, chroma, mask) -> torch.Tensor:
        """(B, 3, H, W) critic input; invalid pixels zeroed alike in real and generated."""
        return torch.cat([luminance, chroma], dim=1) * mask

    def critic_loss(self, real_logits, fake_logits) -> torch.Tensor:
        return 0.5 * (
            F.binary_cross_entropy_with_logits(real_logits, torch.ones_like(real_logits))
            + F.binary_cross_entropy_with_logits(fake_logits, torch.zeros_like(fake_logits))
        )

    # -- training ----------------------------------------------------------------------------
    def _optimizers(self):
        opts = self.optimizers()
        return (opts[0], opts[1]) if isinstance(opts, list | tuple) else (opts, None)

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        lum, target, mask = batch["luminance"], batch["chroma"], batch["mask"]
        seen = batch.get("net_input", lum)  # what the network sees (the spec's net_input)
        opt_g, opt_c = self._optimizers()
        phase = self.phase
        logs = {}
        if phase == "generator":
            pred = self.net(seen)
            loss = self.pixel_loss(pred, target, mask)
            logs["train/pixel_loss"] = loss
            loss = loss + self.objective_loss(batch, pred, logs)
            self._step(opt_g, loss)
        else:
            if phase == "critic":
                self.net.eval()  # frozen generator: fixed batch-norm statistics, no grads
                with torch.no_grad():
                    pred = self.net(seen)
            else:
                pred = self.net(seen)
            real = self.critic(self.critic_input(lum, target, mask))
            fake = self.critic(self.critic_input(lum, pred.detach(), mask))
            loss = self.critic_loss(real, fake)
            self._step(opt_c, loss)
            logs["train/critic_loss"] = loss
            logs["train/critic_real"] = torch.sigmoid(real).mean()
            logs["train/critic_fake"] = torch.sigmoid(fake).mean()
            if phase == "gan":
                logits = self.critic(self.critic_input(lum, pred, mask))
                adversarial = F.binary_cross_entropy_with_logits(logits, torch.ones_like(logits))
                pixel = self.pixel_loss(pred, target, mask)
                hp = self.hparams
                loss = hp.pixel_weight * pixel + hp.adversarial_weight * adversarial
                loss = loss + self.objective_loss(batch, pred, logs)
                self._step(opt_g, loss)
                logs.update({"train/pixel_loss": pixel, "train/adversarial": adversarial})
        logs["train/loss"] = loss
        self.log_dict(logs, prog_bar=False, batch_size=lum.shape[0])
        self.log("phase", float(PHASES.index(phase)), prog_bar=True, batch_size=lum.shape[0])
        return loss

    def objective_loss(self, batch: dict, pred: torch.Tensor, logs: dict) -> torch.Tensor:
        """The weighted downstream-aware terms on frame t's predicted chroma `pred` and the
        network's chroma for t + 1 (0 without weights); logs ``train/repeatability`` etc."""
        if self.objective is None:
            return pred.new_zeros(())
        hp = self.hparams
        images, masks, matches = colourized_pair(self.net, batch, pred)
        terms = self.objective(*images, *masks, *matches, descriptors=hp.descriptor_weight > 0,
                               as_detected=True)
        logs.update({f"train/{k}": v for k, v in terms.items()})
        return weighted_terms(terms, hp.repeatability_weight, hp.descriptor_weight)

    def _step(self, optimizer, loss: torch.Tensor) -> None:
        optimizer.zero_grad(set_to_none=True)
        self.manual_backward(loss)
        optimizer.step()

    def configure_optimizers(self):
        def adamw(params, lr):
            params = [p for p in params if p.requires_grad]  # BaseFinetuning may freeze some
            return torch.optim.AdamW(params, lr=lr, betas=(0.5, 0.99),
                                     weight_decay=self.hparams.weight_decay)

        opts = [adamw(self.net.parameters(), self.hparams.lr)]
        if self.critic is not None:
            opts.append(adamw(self.critic.parameters(), self.hparams.critic_lr))
        if not self.hparams.cosine:
            return opts
        total = max(1, sum(p.epochs for p in self.phases))
        cosine = torch.optim.lr_scheduler.CosineAnnealingLR
        scheds = [cosine(o, T_max=total, eta_min=o.defaults["lr"] * 0.01) for o in opts]
        return opts, scheds

    def on_train_epoch_end(self) -> None:
        # Manual optimisation: Lightning does not step the schedulers itself. Every schedule
        # spans all phases, so the critic's decays while the generator pretrains and torch's
        # "scheduler.step() before optimizer.step()" warning (the critic's has not stepped
        # yet) is expected there.
        scheds = self.lr_schedulers()
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Detected call of `lr_scheduler.step",
                                    category=UserWarning)
            for sched in scheds if isinstance(scheds, list) else [scheds] if scheds else []:
                sched.step()

    # -- evaluation --------------------------------------------------------------------------
    def validation_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "val")

    def test_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "test")

    def _evaluate(self, batch: dict, batch_idx: int, stage: str) -> None:
        lum, target, mask = batch["luminance"], batch["chroma"], batch["mask"]
        seen = batch.get("net_input", lum)  # what the network sees (the spec's net_input)
        pred = self.net(seen)
        grey = torch.zeros_like(target)
        mean = self.mean_chroma.view(1, 2, 1, 1).expand_as(target) * mask
        # the shuffle follows the batch's first scan, not the batch number, so a scan gets the
        # same noise reference however the scans are shared among processes
        seed = int(batch["index"][0]) if "index" in batch else batch_idx
        values = {
            "chroma_l1": chroma_l1(pred, target, mask),
            "chroma_l1_grey": chroma_l1(grey, target, mask),
            "chroma_l1_mean": chroma_l1(mean, target, mask),
            "chroma_l1_a": chroma_l1(pred[:, :1], target[:, :1], mask),
            "chroma_l1_a_mean": chroma_l1(mean[:, :1], target[:, :1], mask),
            "roughness": chroma_roughness(pred, mask),
            "roughness_target": chroma_roughness(target, mask),
            "roughness_noise": noise_roughness(pred, mask, seed=seed),
            "roughness_target_noise": noise_roughness(target, mask, seed=seed),
        }
        for name, chroma in (("", pred), ("_target", target), ("_mean", mean)):
            values[f"colourfulness{name}"] = colourfulness(compose_rgb(lum, chroma), mask)
        for key, v in values.items():
            self.metrics[stage][key].update(v.detach().float())
        if batch_idx == 0:
            self._log_panels(lum, pred, target, mask, stage)

    def on_validation_epoch_end(self) -> None:
        self._log_epoch("val")

    def on_test_epoch_end(self) -> None:
        self._log_epoch("test")

    def _log_epoch(self, stage: str) -> None:
        pooled = compute_over_ranks(self.metrics[stage], self.trainer.strategy)
        if "chroma_l1" not in pooled:
            return
        values = {f"{stage}/{k}": v for k, v in pooled.items()}
        # Spatial coherence: roughness over that of the same colours shuffled (1 = noise).
        for ratio, num, den in (("chroma_l1_vs_mean", "chroma_l1", "chroma_l1_mean"),
                                ("roughness_vs_target", "roughness", "roughness_target"),
                                ("coherence_vs_noise", "roughness", "roughness_noise")):
            if num in pooled and den in pooled:
                values[f"{stage}/{ratio}"] = pooled[num] / pooled[den]
        # every rank holds the same pooled numbers: sync_dist averages identical values
        self.log_dict(values, sync_dist=True)

    def _log_panels(self, lum, pred, target, mask, stage: str) -> None:
        """TensorBoard image: one row per image, input | prediction | target side by side."""
        n = self.hparams.image_panels
        if n <= 0 or self._trainer is None or not self.trainer.is_global_zero:
            return
        logger = next((lg for lg in self.loggers if isinstance(lg, TensorBoardLogger)), None)
        if logger is None:
            return
        grid = colour_panel(lum[:n], pred[:n], target[:n], mask[:n])
        logger.experiment.add_image(
            f"{stage}/input_prediction_target", grid, global_step=self.global_step,
            dataformats="CHW",
        )

    # -- checkpoint --------------------------------------------------------------------------
    def on_save_checkpoint(self, checkpoint: dict) -> None:
        """Add the inference facts (lidarenh.checkpoint): `lidarenh colorize` needs no more."""
        spec = self.spec or asdict(resolve_spec("lab"))
        dm = getattr(self.trainer, "datamodule", None) if self._trainer is not None else None
        checkpoint["lidarenh"] = inference_spec(
            "colorize",
            self.net,
            "net.",
            spec=spec,
            # how L and the target are made, in words: a reader of the checkpoint needs no code
            spec_doc=describe_spec(ColourSpec(**spec)),
            mean_chroma=[float(v) for v in self.mean_chroma],
            phases=[asdict(p) for p in self.phases],
            **training_statistics(dm),
        )
