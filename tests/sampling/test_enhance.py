"""Enhancer: all six image kinds from a frame with SR and colorization models; checkpoints load."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.checkpoint import inference_spec
from lidarenh.errors import LidarEnhError
from lidarenh.io.frame import LidarFrame
from lidarenh.nets.carn import CARN
from lidarenh.nets.colorizer import Colorizer
from lidarenh.sampling.enhance import (
    ColorizerModel,
    Enhancer,
    SuperResolver,
    load_colorizer,
    load_super_resolver,
)
from lidarenh.sensor.geometry import SensorGeometry


def _frame(signal=True):
    geometry = SensorGeometry.from_model("os0-32", columns=512)
    rng = np.random.default_rng(0)
    r = (2.0 + 20.0 * rng.random((32, 512))).astype(np.float32)
    r[:4, 100:200] = 0.0  # no returns
    idx = np.where(r > 0, np.arange(r.size).reshape(r.shape), -1)
    return LidarFrame(
        range=r,
        xyz=geometry.xyz(r),
        point_index=idx,
        timestamps=np.arange(512) / 5120.0,
        stamp_ns=0,
        geometry=geometry,
        signal=(500 * rng.random((32, 512))).astype(np.float32) if signal else None,
    )


def _sr(channel):
    torch.manual_seed(0)
    net = CARN(in_channels=1, features=8, scale=2, skip="bicubic").eval()
    norm = {"range": ("linear", 100.0), "signal": ("log1p", 8192.0)}[channel]
    info = {
        "channel": channel,
        "scale": 2,
        "normalization": {"channel": channel, "transform": norm[0], "scale": norm[1]},
    }
    return net, info


@pytest.mark.slow
def test_all_six_image_kinds():
    resolvers = {c: SuperResolver(*_sr(c)) for c in ("range", "signal")}
    colour = ColorizerModel(
        Colorizer(widths=(8, 16, 32, 32), blocks=(1, 1, 1, 1), stem=8).eval(), {}
    )
    enhancer = Enhancer(resolvers, colour)
    frame = _frame()
    kinds = ["rng", "sig", "rng_2r", "sig_2r", "sig_c", "sig_2r_c"]
    assert enhancer.available(frame) == set(kinds)
    images = enhancer(frame, kinds)
    assert images["rng"].shape == images["sig"].shape == (32, 512)
    assert images["rng_2r"].shape == images["sig_2r"].shape == (64, 1024)
    assert images["sig_c"].shape == (32, 512, 3) and images["sig_2r_c"].shape == (64, 1024, 3)
    assert all(im.dtype == np.uint8 for im in images.values())
    assert (images["rng_2r"][:8, 200:400] == 0).all()  # no return stays empty after SR
    assert (images["sig_c"][:4, 100:200] == 0).all()
    assert images["sig_c"].std(axis=-1).mean() > 0  # colour, not grey


def test_without_signal_only_range_kinds():
    enhancer = Enhancer({"range": SuperResolver(*_sr("range"))})
    assert enhancer.available(_frame(signal=False)) == {"rng", "rng_2r"}


def test_checkpoints_load_by_kind(tmp_path):
    net, info = _sr("range")
    ckpt = tmp_path / "sr.ckpt"
    torch.save(
        {
            "lidarenh": inference_spec("sr", net, "net.", **info),
            "state_dict": {f"net.{k}": v for k, v in net.state_dict().items()},
        },
        ckpt,
    )
    sr = load_super_resolver(ckpt)
    assert sr.channel == "range" and sr.scale == 2
    out = sr(_frame().range, _frame().valid)
    assert out.shape == (64, 1024) and out.dtype == np.float32
    with pytest.raises(LidarEnhError, match="sr.ckpt.*'colorize'.*'sr'"):
        load_colorizer(ckpt)


def test_cost_charges_a_method_only_for_the_images_it_uses(monkeypatch):
    """The enhancer's clock is a fake one that only the models move (SR 0.2 s, colorizer
    0.3 s, preprocessing 0 s), so the charged seconds are exact and no test sleeps."""
    from types import SimpleNamespace

    import lidarenh.sampling.enhance as enhance

    clock = SimpleNamespace(now=0.0)
    monkeypatch.setattr(enhance, "time", SimpleNamespace(perf_counter=lambda: clock.now,
                                                        process_time=lambda: clock.now))

    class SlowSR:
        scale, channel = 2, "signal"

        def __call__(self, image, valid):
            clock.now += 0.2
            return np.repeat(np.repeat(image, 2, 0), 2, 1)

    class SlowColour:
        def __call__(self, image):
            clock.now += 0.3
            return np.repeat(image[..., None], 3, axis=-1)

    enhancer = Enhancer({"signal": SlowSR()}, SlowColour())
    enhancer(_frame(), ["rng", "sig", "sig_2r", "sig_2r_c"])
    assert set(enhancer.seconds) == {"rng", "sig", "sig_2r", "sig_2r_c"}
    assert enhancer.cost(["rng", "sig"]) == 0.0  # no SR, no colorizer
    assert enhancer.cost(["sig_2r"]) == pytest.approx(0.2)
    both = enhancer.cost(["sig_2r_c"])  # the colour image and the SR image it is made from
    assert both == pytest.approx(0.5) and enhancer.cost(["sig_2r", "sig_2r_c"]) == both
