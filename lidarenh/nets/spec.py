"""The plain description of a network that rebuilds it: ``{"class_path", "init_args"}``."""

from __future__ import annotations

from torch import nn


def net_spec(net: nn.Module) -> dict:
    """``{"class_path", "init_args"}`` that rebuild `net`; needs a plain-dict ``net.config``."""
    cls = type(net)
    config = getattr(net, "config", None)
    if not isinstance(config, dict):
        raise TypeError(f"{cls.__name__} has no `config` dict of its constructor arguments")
    return {"class_path": f"{cls.__module__}.{cls.__qualname__}", "init_args": dict(config)}
