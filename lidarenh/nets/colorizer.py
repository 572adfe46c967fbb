"""DeOldify-style colorizer: a U-Net with a ResNet encoder that predicts chroma for a luminance.

After Jason Antic's DeOldify (github.com/jantic/DeOldify, ``DynamicUnetDeep`` over a ResNet
body): the encoder is a ResNet (basic blocks, batch norm) trained from scratch here (no
ImageNet weights); the decoder has spectral-normalised convolutions, one self-attention layer
at 1/8 resolution, pixel-shuffle upsampling initialised with ICNR and followed by a blur, and
the input concatenated back before the last residual block ("last cross"). It predicts the
chroma of a Lab image for the given luminance; :meth:`Colorizer.lab` keeps the input
luminance exactly.

Lidar images are short and wide (128 x 1024, 256 x 2048): nothing is resized to a square. An
image whose sides are not multiples of 2**depth is padded (circularly in azimuth, because a
scan wraps around, replicated in rows) and the output cropped back.

Spectral norm is a torch parametrization; :func:`remove_spectral_norm` folds it into plain
weights for export with identical outputs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.utils import parametrize
from torch.nn.utils.parametrizations import spectral_norm

from lidarenh.preprocess.colour_input import RANK_FLOOR  # one floor for both rank inputs


@dataclass(frozen=True)
class ColorizerConfig:
    """Shape of a :class:`Colorizer` (the defaults are the small CPU preset).

    Attributes:
        widths: channels of the encoder stages; stage i works at 1/2**(i+1) resolution, so
            len(widths) is the depth and the input sides should be multiples of 2**depth.
        blocks: residual basic blocks per encoder stage (ResNet-34 is (3, 4, 6, 3)).
        stem: channels of the full-resolution stem convolution.
        in_channels: luminance channels (1).
        out_channels: chroma channels (2: Lab a, b).
        attention_scale: decoder resolution divisor that gets the self-attention layer (8).
        spectral: spectral norm on decoder, attention and head convolutions (DeOldify's
            NormType.Spectral); False for an ablation.
        chroma_gain: per output channel, a factor in [0, 1] on the chroma (None: 1), fitted
            after training on recordings the network never saw
            (:mod:`lidarenh.training.calibrate`): a channel the inputs predict poorly there
            is drawn towards grey.
        input_chroma: per output channel, how much of the input's own rank contrast
            (``2 * share - 1`` of a rank input's [RANK_FLOOR, 1], 0 where there is no return)
            is added to the chroma, in chroma units (None: none). Fitted with `chroma_gain`
            on recordings the network never saw: where the input's rank predicts a channel
            better than the network does there (b, the reflectivity rank, from a range-rank
            input), the calibrated output takes it from the input.
    """

    widths: tuple[int, ...] = (16, 32, 64, 128)
    blocks: tuple[int, ...] = (1, 1, 2, 1)
    stem: int = 16
    in_channels: int = 1
    out_channels: int = 2
    attention_scale: int = 8
    spectral: bool = True
    chroma_gain: tuple[float, ...] | None = None
    input_chroma: tuple[float, ...] | None = None


PRESETS: dict[str, ColorizerConfig] = {
    "tiny": ColorizerConfig(widths=(8, 16, 32, 32), blocks=(1, 1, 1, 1), stem=8),
    "small": ColorizerConfig(widths=(16, 32, 64, 128), blocks=(1, 1, 2, 1), stem=16),
    # DeOldify's "deep" generator uses a ResNet-34 body with widths 64..512.
    "deoldify": ColorizerConfig(widths=(64, 128, 256, 512), blocks=(3, 4, 6, 3), stem=32),
}


def _conv(cin: int, cout: int, k: int = 3, stride: int = 1, spectral: bool = False) -> nn.Conv2d:
    conv = nn.Conv2d(cin, cout, k, stride=stride, padding=k // 2, bias=spectral)
    return spectral_norm(conv) if spectral else conv


class BasicBlock(nn.Module):
    """ResNet basic block: conv-BN-ReLU-conv-BN plus an identity or 1x1 projection shortcut."""

    def __init__(self, cin: int, cout: int, stride: int = 1):
        super().__init__()
        self.body = nn.Sequential(
            _conv(cin, cout, 3, stride), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
            _conv(cout, cout, 3), nn.BatchNorm2d(cout),
        )
        self.shortcut = (
            nn.Identity() if stride == 1 and cin == cout
            else nn.Sequential(_conv(cin, cout, 1, stride), nn.BatchNorm2d(cout))
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(self.body(x) + self.shortcut(x))


class SelfAttention(nn.Module):
    """SAGAN self-attention (Zhang et al. 2019), as DeOldify uses it: x + gamma * attend(x).

    Query and key have C/8 channels; gamma starts at 0 so the layer starts as identity.
    Uses scaled_dot_product_attention, which on CPU and GPU avoids storing the full
    (HW x HW) matrix where a memory-efficient kernel exists.
    """

    def __init__(self, channels: int, spectral: bool = True):
        super().__init__()
        inner = max(1, channels // 8)
        self.query = _conv(channels, inner, 1, spectral=spectral)
        self.key = _conv(channels, inner, 1, spectral=spectral)
        self.value = _conv(channels, channels, 1, spectral=spectral)
        self.gamma = nn.Parameter(torch.zeros(1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, c, h, w = x.shape
        q = self.query(x).flatten(2).transpose(1, 2)  # (B, HW, C/8)
        k = self.key(x).flatten(2).transpose(1, 2)  # (B, HW, C/8)
        v = self.value(x).flatten(2).transpose(1, 2)  # (B, HW, C)
        # SAGAN uses unscaled dot products; scale=1 keeps that convention.
        out = F.scaled_dot_product_attention(q[:, None], k[:, None], v[:, None], scale=1.0)
        out = out[:, 0].transpose(1, 2).reshape(b, c, h, w)  # (B, C, H, W)
        return x + self.gamma * out


def icnr_(weight: torch.Tensor, scale: int = 2) -> None:
    """ICNR init (Aitken et al. 2017): each sub-pixel group starts equal -> no checkerboard.

    Args:
        weight: (C_out * scale**2, C_in, k, k) conv weight feeding a PixelShuffle(scale).
    """
    cout = weight.shape[0] // scale**2
    sub = torch.empty(cout, *weight.shape[1:])
    nn.init.kaiming_normal_(sub)
    with torch.no_grad():
        # PixelShuffle reads channel c * s^2 + i as sub-pixel i of output channel c.
        weight.copy_(sub.repeat_interleave(scale**2, dim=0))


class PixelShuffleICNR(nn.Module):
    """2x upsampling: conv to 4C, ICNR init, PixelShuffle, then a 2x2 blur (DeOldify's `blur`)."""

    def __init__(self, cin: int, cout: int, spectral: bool = True):
        super().__init__()
        conv = nn.Conv2d(cin, cout * 4, 1)
        icnr_(conv.weight)
        nn.init.zeros_(conv.bias)
        self.conv = spectral_norm(conv) if spectral else conv
        self.shuffle = nn.PixelShuffle(2)
        # Replication pad + 2x2 average: a half-pixel blur that removes shuffle artefacts.
        self.blur = nn.Sequential(nn.ReplicationPad2d((1, 0, 1, 0)), nn.AvgPool2d(2, stride=1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.blur(self.shuffle(F.relu(self.conv(x))))


class UnetBlock(nn.Module):
    """Decoder step: upsample, concatenate the batch-normed skip, two spectral-norm convs."""

    def __init__(self, cin: int, skip: int, cout: int, spectral: bool, attention: bool):
        super().__init__()
        self.up = PixelShuffleICNR(cin, cin // 2, spectral)
        self.skip_norm = nn.BatchNorm2d(skip)
        self.conv = nn.Sequential(
            _conv(cin // 2 + skip, cout, spectral=spectral), nn.ReLU(inplace=True),
            _conv(cout, cout, spectral=spectral), nn.ReLU(inplace=True),
        )
        self.attention = SelfAttention(cout, spectral) if attention else nn.Identity()

    def forward(self, x: torch.Tensor, skip: torch.Tensor) -> torch.Tensor:
        x = torch.cat([self.up(x), self.skip_norm(skip)], dim=1)
        return self.attention(self.conv(x))


class Colorizer(nn.Module):
    """DeOldify-style U-Net generator: luminance (B, 1, H, W) -> chroma (B, 2, H, W) in [-1, 1].

    Input luminance is L / 100 in [0, 1]; output is Lab (a, b) / 128 (see
    lidarenh.preprocess.colour). Any H, W works; multiples of 2**len(widths) avoid padding.

    Args: the fields of :class:`ColorizerConfig` (defaults: the "small" CPU preset); or
        ``Colorizer.from_preset("tiny" | "small" | "deoldify")``. ``self.config`` is the plain
        dict of these arguments (stored in checkpoints to rebuild the network).
    """

    def __init__(
        self,
        widths: tuple[int, ...] | list[int] = ColorizerConfig.widths,
        blocks: tuple[int, ...] | list[int] = ColorizerConfig.blocks,
        stem: int = ColorizerConfig.stem,
        in_channels: int = 1,
        out_channels: int = 2,
        attention_scale: int = 8,
        spectral: bool = True,
        chroma_gain: tuple[float, ...] | list[float] | None = None,
        input_chroma: tuple[float, ...] | list[float] | None = None,
    ):
        super().__init__()
        gain = _unit_factors("chroma_gain", chroma_gain, out_channels)
        mix = _unit_factors("input_chroma", input_chroma, out_channels)
        cfg = ColorizerConfig(tuple(widths), tuple(blocks), stem, in_channels, out_channels,
                              attention_scale, spectral, gain, mix)
        if len(cfg.widths) != len(cfg.blocks) or len(cfg.widths) < 3:
            raise ValueError(
                f"Colorizer: expected widths and blocks of equal length >= 3, found "
                f"{cfg.widths} and {cfg.blocks}"
            )
        self.config = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()}
        for key in ("chroma_gain", "input_chroma"):  # unset: left out, as in older checkpoints
            if not self.config[key]:
                del self.config[key]
        self.gain = None if gain is None else torch.tensor(gain).view(1, -1, 1, 1)
        self.mix = None if mix is None else torch.tensor(mix).view(1, -1, 1, 1)
        sn = cfg.spectral
        self.stem = nn.Sequential(
            _conv(cfg.in_channels, cfg.stem), nn.BatchNorm2d(cfg.stem), nn.ReLU(inplace=True)
        )
        stages, cin = [], cfg.stem
        for width, n in zip(cfg.widths, cfg.blocks, strict=True):
            blocks = [BasicBlock(cin, width, stride=2)]
            blocks += [BasicBlock(width, width) for _ in range(n - 1)]
            stages.append(nn.Sequential(*blocks))
            cin = width
        self.encoder = nn.ModuleList(stages)
        self.middle = nn.Sequential(
            _conv(cin, cin * 2, spectral=sn), nn.ReLU(inplace=True),
            _conv(cin * 2, cin, spectral=sn), nn.ReLU(inplace=True),
        )
        # Decoder: from 1/2**depth up to 1/2, one block per encoder skip (deepest first).
        skips = [cfg.stem, *cfg.widths[:-1]]  # channels at 1, 1/2, ..., 1/2**(depth-1)
        ups, x_ch = [], cin
        for level in range(len(cfg.widths) - 1, -1, -1):
            out_ch = max(skips[level], 16)
            scale = 2**level  # resolution divisor after this block
            ups.append(UnetBlock(x_ch, skips[level], out_ch, sn, scale == cfg.attention_scale))
            x_ch = out_ch
        self.decoder = nn.ModuleList(ups)
        # "Last cross": the raw input joins the full-resolution features before the head.
        self.head = nn.Sequential(
            _conv(x_ch + cfg.in_channels, x_ch, spectral=sn), nn.ReLU(inplace=True),
            _conv(x_ch, x_ch, spectral=sn), nn.ReLU(inplace=True),
        )
        self.out = _conv(x_ch, cfg.out_channels, 1, spectral=sn)

    @classmethod
    def from_preset(cls, name: str, **overrides) -> Colorizer:
        """A Colorizer of one of :data:`PRESETS`, with fields overridden by keyword."""
        if name not in PRESETS:
            raise ValueError(f"unknown Colorizer preset {name!r}: expected one of {list(PRESETS)}")
        return cls(**{**asdict(PRESETS[name]), **overrides})

    @property
    def multiple(self) -> int:
        """Input sides that are multiples of this need no padding."""
        return 2 ** len(self.config["widths"])

    def forward(self, luminance: torch.Tensor) -> torch.Tensor:
        """(B, 1, H, W) what the colour spec's ``net_input`` says the network sees (L, or
        ranks made before it, lidarenh.preprocess.colour_input) in [0, 1] -> (B, 2, H, W)
        chroma in [-1, 1]."""
        if luminance.ndim != 4 or luminance.shape[1] != self.config["in_channels"]:
            raise ValueError(
                f"Colorizer: expected (B, {self.config['in_channels']}, H, W), "
                f"found {tuple(luminance.shape)}"
            )
        h, w = luminance.shape[-2:]
        m = self.multiple
        ph, pw = (-h) % m, (-w) % m
        x = luminance
        if pw:  # azimuth wraps around, as many times as needed for an image narrower than m
            x = x[..., torch.arange(w + pw, device=x.device) % w]
        if ph:
            x = F.pad(x, (0, 0, 0, ph), mode="replicate")
        feats = [self.stem(x)]  # (B, stem, H, W)
        for stage in self.encoder:
            feats.append(stage(feats[-1]))  # (B, widths[i], H / 2**(i+1), W / 2**(i+1))
        y = self.middle(feats.pop())
        for block in self.decoder:
            y = block(y, feats.pop())
        y = self.head(torch.cat([y, x], dim=1))  # (B, C, H, W)
        chroma = torch.tanh(self.out(y))  # (B, 2, H, W)
        if self.gain is not None:
            chroma = chroma * self.gain.to(chroma)
        chroma = chroma[..., :h, :w]
        if self.mix is not None:
            chroma = chroma + self.mix.to(chroma) * input_contrast(x[:, :1, :h, :w])
        return chroma

    def lab(self, luminance: torch.Tensor) -> torch.Tensor:
        """(B, 1, H, W) luminance -> (B, 3, H, W) (L, a, b) / (100, 128, 128); L is the input."""
        return torch.cat([luminance, self(luminance)], dim=1)


def _unit_factors(name: str, values, channels: int) -> tuple[float, ...] | None:
    """`values` as a tuple of `channels` floats in [0, 1] (None stays None); raises otherwise."""
    if values is None:
        return None
    factors = tuple(float(v) for v in values)
    if len(factors) != channels or not all(0.0 <= f <= 1.0 for f in factors):
        raise ValueError(f"Colorizer: expected {name} of {channels} factors in [0, 1], found "
                         f"{list(factors)}")
    return factors


def input_contrast(ranks: torch.Tensor) -> torch.Tensor:
    """(B, 1, H, W) ranks in [RANK_FLOOR, 1] (0 = no return) -> the rank contrast ``2 *
    share - 1`` in [-1, 1] (lowest return -1, highest +1), 0 where there is no return: the
    lab2 target's normalisation of a channel's ranks."""
    share = ((ranks - RANK_FLOOR) / (1.0 - RANK_FLOOR)).clamp(0.0, 1.0)
    return torch.where(ranks > 0, 2.0 * share - 1.0, torch.zeros_like(ranks))


def has_spectral_norm(module: nn.Module) -> bool:
    """True if any submodule's weight is spectral-norm parametrized."""
    return any(parametrize.is_parametrized(m, "weight") for m in module.modules())


def remove_spectral_norm(module: nn.Module) -> nn.Module:
    """Fold every spectral-norm parametrization into a plain weight, in place; returns module.

    The folded weight is W / sigma with sigma from the stored power-iteration vectors (the
    value eval-mode forward uses), so an eval-mode model gives identical outputs before and
    after. Run it on a model in eval mode; training mode would take one more power step.
    """
    was_training = module.training
    module.eval()
    for m in module.modules():
        if parametrize.is_parametrized(m, "weight"):
            parametrize.remove_parametrizations(m, "weight", leave_parametrized=True)
    module.train(was_training)
    return module
