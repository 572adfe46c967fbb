"""EdgeSR: range super-resolution that keeps depth edges instead of smearing them.

A CNN that regresses each output depth (CARN) may, at a depth edge, output a value between the
foreground and the background depth: a point in the air ("flying point"), and it may ring or
overshoot. EdgeSR instead outputs, for every high-resolution pixel, a *convex combination* of
the valid low-resolution depths in a small window around the LR pixel it falls into, with
weights from a softmax over learned logits (as implicit lidar networks blend neighbouring
returns). So an output never leaves the span of its valid neighbours (no overshoot, holes never
pull it towards 0), a window on one surface reproduces it, and at an edge a confident softmax
picks one surface, which the masked-L1 training rewards (L1's optimum is a median, not a
blend); interpolation along one surface is still possible (weights split between neighbours of
similar depth). An optional bounded residual, ``gate * residual * tanh(r) * d`` (at most
`residual` of the combined depth ``d``, e.g. 1 %), lets it bend a surface slightly.

A convex combination cannot extrapolate along a surface (a new ray half a pixel beyond the
last return of a slanted wall takes a neighbour's range) nor follow its slope beyond bilinear.
With ``plane=True`` every HR pixel gets one more candidate: a plane in *inverse* range through
the centre's depth, ``1/d = 1/d0 + b*dy + c*dx``, its slopes fitted (least squares, closed
form) over the valid window candidates on the centre's surface (within ``plane_tolerance`` of
its depth), evaluated at the HR pixel's native offset. 1/d is linear in the ray direction for a
plane, and nearly linear in row/column offsets over a 3x3 window, so a plane is followed (and
extrapolated to the window's border) where a blend of neighbours bends or stops. Where the fit
is ill-posed (the centre and its same-surface neighbours collinear) the candidate is the centre
depth, and it is clamped to
``plane_tolerance`` of the centre depth, so it never joins another surface. Its logit is the
head's channel that the bounded residual uses (so ``plane`` needs ``residual=0``), plus the
prior ``log(plane_prior / (1 - plane_prior))``, a share ``plane_prior`` of the softmax at the
start: the head keeps its shape, and a ``residual=0`` checkpoint (whose residual channel is
zero: it never had a gradient) fine-tunes into a planar one with ``--model.init_from``.

The logits start from a fixed prior, ``log`` of the bilinear (tent) weights of each candidate
for the output pixel's position between native pixels (``degradation``: "area" block means put
a native pixel at the centre of its new ones, "beams"/"both" decimation at the first), so an
untrained EdgeSR is bilinear interpolation that skips holes, and training learns where to
depart from it (at edges). Without the prior a softmax learns to copy the centre pixel first and
then saturates there (measured: 83 % of outputs equal nearest after one epoch).

The logits come from a CARN trunk (entry conv, three cascading blocks, global cascade; see
lidarenh.nets.carn) that reads log-range (an edge 2 m -> 4 m looks like one 20 m -> 40 m),
the validity mask and the range itself. Invalid LR pixels (range 0) are never candidates; where
the whole window is invalid the output is 0 (no return).

Input (B, 1, h, w) float32 range in normalised units (any positive linear unit, 0 = no return);
output (B, 1, h * sy, w * sx) in the same units, where (sy, sx) = (scale, column_scale).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from lidarenh.nets.carn import Cascade, ResidualUnit, conv_relu
from lidarenh.sensor.upsampled import native_positions

SCALES = (2, 3, 4)
NEG = -1e4  # logit of an invalid candidate: softmax weight exp(-1e4) = 0 in float32


class EdgeSR(nn.Module):
    """Edge-keeping range SR: softmax-weighted choice among nearby LR depths.

    Args:
        in_channels: must be 1 (one range image).
        features: trunk width.
        scale: row upsampling factor 2, 3 or 4.
        column_scale: column factor when it differs from `scale` (1 for the ``beams``
            degradation); None = `scale`.
        window: (rows, columns) of the LR candidate window around each LR pixel, odd sizes.
        residual: bound of the gated relative correction, as a fraction of the depth
            (0 = a pure convex combination).
        degradation: how the training LR was made ("area", "beams", "both"), which says where
            output pixels sit between input pixels (lidarenh.sensor.upsampled); sets the
            bilinear prior of the logits. None = no prior (uniform start).
        depth_floor: smallest positive input value treated as a return (normalised units);
            below it the pixel counts as no return.
        plane: add the planar candidate (module docstring); False = the convex model, as
            every checkpoint made before the option.
        plane_tolerance: relative depth difference to the window centre within which a
            candidate is on the centre's surface (and bound of the planar candidate's
            departure from the centre depth).
        plane_prior: softmax share of the planar candidate at the start (zero head), in (0, 1).
    """

    def __init__(
        self,
        in_channels: int = 1,
        features: int = 32,
        scale: int = 2,
        column_scale: int | None = None,
        window: tuple[int, int] | list[int] = (3, 3),
        residual: float = 0.01,
        depth_floor: float = 1e-4,
        degradation: str | None = "area",
        plane: bool = False,
        plane_tolerance: float = 0.05,
        plane_prior: float = 0.05,
    ):
        super().__init__()
        if in_channels != 1:
            raise ValueError(f"EdgeSR upsamples one range image, got in_channels={in_channels}")
        if scale not in SCALES:
            raise ValueError(f"scale must be one of {SCALES}, got {scale}")
        if column_scale is not None and not 1 <= column_scale <= 4:
            raise ValueError(f"column_scale must be 1..4, got {column_scale}")
        window = (int(window[0]), int(window[1]))
        if min(window) < 1 or window[0] % 2 == 0 or window[1] % 2 == 0:
            raise ValueError(f"window must be two odd sizes >= 1, got {window}")
        if not 0.0 <= residual < 1.0:
            raise ValueError(f"residual must be in [0, 1), got {residual}")
        if plane and (residual > 0 or degradation is None):
            raise ValueError("plane needs residual=0 and a degradation (where new pixels sit)")
        if not (0.0 < plane_tolerance < 1.0 and 0.0 < plane_prior < 1.0):
            raise ValueError(f"plane_tolerance and plane_prior must be in (0, 1), got "
                             f"{plane_tolerance}, {plane_prior}")
        self.config = dict(
            in_channels=1, features=features, scale=scale, column_scale=column_scale,
            window=list(window), residual=float(residual), depth_floor=float(depth_floor),
            degradation=degradation,
        )
        if plane:  # only then: a convex model's spec stays what older code can rebuild
            self.config.update(plane=True, plane_tolerance=float(plane_tolerance),
                               plane_prior=float(plane_prior))
        self.plane = bool(plane)
        self.plane_tolerance = float(plane_tolerance)
        self.plane_logit = math.log(plane_prior / (1 - plane_prior))
        self.scale = scale
        self.scales = (scale,)
        self.factors = (scale, scale if column_scale is None else column_scale)
        self.window = window
        self.residual = float(residual)
        self.depth_floor = float(depth_floor)
        sy, sx = self.factors
        candidates = window[0] * window[1]
        self.entry = nn.Conv2d(3, features, 3, padding=1)
        self.body = Cascade([self._block(features) for _ in range(3)], features)
        # per LR pixel: sy*sx sub-pixels x (K logits + residual + gate)
        self.expand = conv_relu(features, features, 3)
        self.head = nn.Conv2d(features, sy * sx * (candidates + 2), 3, padding=1)
        nn.init.zeros_(self.head.weight)  # start as the prior (or the mean of the window)
        nn.init.zeros_(self.head.bias)
        prior = torch.zeros(candidates, sy, sx)
        if degradation is not None:
            prior = bilinear_log_prior(self.factors, window, degradation)
        self.register_buffer("prior", prior, persistent=False)  # (K, sy, sx)
        # window offsets of the candidates (row-major as F.unfold) and native offsets of the
        # sub-pixels, for the planar fit; buffers that are not saved: state dicts unchanged
        oy, ox = torch.meshgrid(torch.arange(window[0]).float() - window[0] // 2,
                                torch.arange(window[1]).float() - window[1] // 2, indexing="ij")
        self.register_buffer("offsets", torch.stack([oy, ox]).reshape(2, -1, 1, 1),
                             persistent=False)  # (2, K, 1, 1)
        sub = [torch.from_numpy(native_positions(1, f, degradation or "area")).float()
               for f in self.factors]
        self.register_buffer("sub_rows", sub[0], persistent=False)  # (sy,) native rows
        self.register_buffer("sub_cols", sub[1], persistent=False)  # (sx,) native columns

    @staticmethod
    def _block(features: int) -> Cascade:
        return Cascade([ResidualUnit(features) for _ in range(3)], features)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        valid = x > self.depth_floor  # (B, 1, h, w)
        # log-range: an edge 2 m -> 4 m looks like one 20 m -> 40 m (no per-scan statistics,
        # so column tiles give the same result as the whole scan)
        logd = torch.where(valid, torch.log(x.clamp_min(self.depth_floor)), torch.zeros_like(x))
        inputs = torch.cat([logd * valid / 4, valid.to(x.dtype), x * valid], dim=1)
        feats = self.expand(self.body(self.entry(inputs)))  # (B, F, h, w)
        head = self.head(feats)  # (B, sy*sx*(K+2), h, w)
        return self.combine(x * valid, valid, head)

    def combine(self, x: torch.Tensor, valid: torch.Tensor, head: torch.Tensor) -> torch.Tensor:
        """Softmax over the valid candidates of each HR pixel, plus the bounded residual.

        x, valid: (B, 1, h, w); head: (B, sy*sx*(K+2), h, w) -> (B, 1, h*sy, w*sx).
        """
        sy, sx = self.factors
        k = self.window[0] * self.window[1]
        b, _, h, w = x.shape
        lr_cand = _windows(x, self.window)  # (B, K, h, w)
        lr_valid = _windows(valid.to(x.dtype), self.window) > 0.5
        head = _to_high_res(head, k + 2, sy, sx)  # (B, K+2, H, W)
        cand = lr_cand.repeat_interleave(sy, 2).repeat_interleave(sx, 3)  # (B, K, H, W)
        cand_valid = lr_valid.repeat_interleave(sy, 2).repeat_interleave(sx, 3)
        prior = self.prior.repeat(1, h, w)[None]  # (1, K, H, W): tiled over LR pixels
        logits = torch.where(cand_valid, head[:, :k] + prior, torch.full_like(head[:, :k], NEG))
        if self.plane:
            # (B, 1, H, W) each, from the same LR windows
            plane, centre_valid = self.plane_candidate(x, valid, lr_cand, lr_valid)
            cand = torch.cat([cand, plane], 1)
            plane_logit = torch.where(centre_valid, head[:, k : k + 1] + self.plane_logit,
                                      torch.full_like(plane, NEG))
            logits = torch.cat([logits, plane_logit], 1)
        weights = torch.softmax(logits, dim=1)
        depth = (weights * cand).sum(1, keepdim=True)  # (B, 1, H, W), inside [min, max] of cand
        if self.residual > 0:
            gate = torch.sigmoid(head[:, k + 1 : k + 2])
            depth = depth * (1 + self.residual * gate * torch.tanh(head[:, k : k + 1]))
        return depth

    def plane_candidate(
        self, x: torch.Tensor, valid: torch.Tensor, cand: torch.Tensor, cand_valid: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The planar candidate of every HR pixel and whether its LR centre has a return.

        x: (B, 1, h, w) range (0 = none), valid: (B, 1, h, w) bool, cand / cand_valid: their
        (B, K, h, w) windows (as combine makes them) -> (B, 1, h*sy, w*sx) range
        in the units of x (0 where the centre has none), and bool. Fits the slopes of
        1/d = 1/d0 + b*dy + c*dx (d0 the centre depth, dy, dx in native pixels from the centre)
        over the window's returns within `plane_tolerance` of d0, evaluates it at each
        sub-pixel's native offset, clamps it to that tolerance of d0; d0 where the fit is
        ill-posed.
        """
        sy, sx = self.factors
        centre = x.clamp_min(self.depth_floor)
        tol = self.plane_tolerance
        same = cand_valid & valid
        same = same & ((cand - centre).abs() <= tol * centre)
        # inverse range relative to the centre's: the plane goes through the centre's depth
        # (a free intercept, the 3x3 mean, smoothed real surfaces: validation MAE of the
        # candidate alone 0.314 m, through the centre 0.276 m)
        du = torch.where(same, 1 / cand.clamp_min(self.depth_floor) - 1 / centre,
                         torch.zeros_like(cand))
        b, c = _slope_fit(du, same.to(x.dtype), self.offsets[0], self.offsets[1])
        up = lambda t: t.repeat_interleave(sy, 2).repeat_interleave(sx, 3)  # noqa: E731
        _, _, h, w = x.shape
        dy = self.sub_rows.repeat(h).view(1, 1, h * sy, 1)
        dx = self.sub_cols.repeat(w).view(1, 1, 1, w * sx)
        centre, has = up(centre), up(valid)
        ratio = 1 + centre * (up(b) * dy + up(c) * dx)  # centre / depth at the new ray
        # clamped: never past the tolerance (nor through 1/d = 0)
        plane = centre / ratio.clamp(1 / (1 + tol), 1 / (1 - tol))
        return torch.where(has, plane, torch.zeros_like(plane)), has  # no return: 0 as holes


def _slope_fit(
    du: torch.Tensor, weight: torch.Tensor, oy: torch.Tensor, ox: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Least-squares slopes (b, c) of ``du = b*oy + c*ox`` over the K points of each window.

    du, weight: (B, K, h, w), du the inverse range minus the centre's, weight 0 or 1 per
    point; oy, ox: (K, 1, 1) offsets (whole pixels). Returns b, c (B, 1, h, w), 0 where the
    fit is ill-posed. The 2x2 normal equations are solved by their adjugate (ONNX has no
    batched solve); with 0/1 weights and whole-pixel offsets their determinant is a sum of
    squared integers (Cauchy-Binet), 0 exactly when the points and the centre are collinear
    (a slope along that line only changed the validation MAE by 0.0002 m, so there is none).
    """
    def total(t: torch.Tensor) -> torch.Tensor:
        return (weight * t).sum(1, keepdim=True)

    s_yy, s_xx, s_xy = total(oy * oy + 0 * du), total(ox * ox + 0 * du), total(oy * ox + 0 * du)
    t_y, t_x = total(du * oy), total(du * ox)
    det = s_yy * s_xx - s_xy * s_xy
    ok = det > 0.5
    inv = torch.where(ok, 1 / torch.where(ok, det, torch.ones_like(det)), torch.zeros_like(det))
    return (s_xx * t_y - s_xy * t_x) * inv, (s_yy * t_x - s_xy * t_y) * inv


def bilinear_log_prior(
    factors: tuple[int, int], window: tuple[int, int], degradation: str, floor: float = 1e-3
) -> torch.Tensor:
    """(K, sy, sx) log tent weights of the window's candidates for every sub-pixel position.

    Sub-pixel (a, b) of an LR pixel lies at native offset (dy, dx) from it
    (lidarenh.sensor.upsampled.native_positions); candidate (i, j) of the window gets
    ``max(0, 1 - |dy - i|) * max(0, 1 - |dx - j|)``, floored at `floor` so no candidate is
    ruled out for good.
    """
    (sy, sx), (wr, wc) = factors, window
    dy = torch.from_numpy(native_positions(1, sy, degradation)).float()  # (sy,)
    dx = torch.from_numpy(native_positions(1, sx, degradation)).float()
    rows = torch.arange(wr).float() - wr // 2  # candidate offsets, row-major as F.unfold
    cols = torch.arange(wc).float() - wc // 2
    ty = (1 - (dy[None, :] - rows[:, None]).abs()).clamp_min(0)  # (wr, sy)
    tx = (1 - (dx[None, :] - cols[:, None]).abs()).clamp_min(0)  # (wc, sx)
    tent = ty[:, None, :, None] * tx[None, :, None, :]  # (wr, wc, sy, sx)
    return torch.log(tent.reshape(wr * wc, sy, sx).clamp_min(floor))


def _windows(x: torch.Tensor, window: tuple[int, int]) -> torch.Tensor:
    """(B, 1, h, w) -> (B, K, h, w): the K = wr*wc values of the window around each pixel.

    Out-of-image neighbours are 0 (= no return); azimuth wrap-around is the caller's
    (lidarenh.nets.tiled.upsample_wrapped pads columns circularly).
    """
    wr, wc = window
    b, _, h, w = x.shape
    padded = F.pad(x, (wc // 2, wc // 2, wr // 2, wr // 2))
    return F.unfold(padded, (wr, wc)).view(b, wr * wc, h, w)


def _to_high_res(head: torch.Tensor, channels: int, sy: int, sx: int) -> torch.Tensor:
    """(B, sy*sx*C, h, w) -> (B, C, h*sy, w*sx), sub-pixel (i, j) of LR pixel -> HR pixel."""
    b, _, h, w = head.shape
    y = head.view(b, channels, sy, sx, h, w).permute(0, 1, 4, 2, 5, 3)  # (B, C, h, sy, w, sx)
    return y.reshape(b, channels, h * sy, w * sx)
