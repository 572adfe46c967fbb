"""Older colour specs -> the current one (:data:`CURRENT_VERSION`), or one sentence why not.

A colorization checkpoint stores its colour spec as a plain dict (``info["spec"]``; an exported
card as ``colour_spec``). Specs of lidarenh versions before 5 left out the fields they did not
know, and what a missing field meant was the default of the code that read them:

- version 1 (no ``version`` key): no ``exposure``, ``normalise``, ``percentiles``,
  ``auto_gamma`` (L by the paper's preprocessing, MAD contrast for a / b);
- version 2: no ``net_input``, ``near_field_m`` (the network sees L);
- version 3: no ``near_field`` (a fixed near field);
- version 4: every field.

Ranks were fed two ways: the spec's ``net_input: range_rank`` (ranks made before the network)
and ``Colorizer(rank_input=True)`` (the network ranked its L inside). Version 5 has one way:
``net_input`` says what the network sees, ``"luminance_rank"`` for the second, and the network
ranks nothing. :func:`convert_record` turns a checkpoint's ``"lidarenh"`` dict (or a card) into
version 5 with the behaviour it was trained with; a behaviour version 5 cannot express (a
network that ranked a range-rank input, an exported graph that ranks inside itself) is a
LidarEnhError naming the file and version. This module is plain Python: the runtime reads
cards with it without torch.
"""

from __future__ import annotations

import copy

from lidarenh.errors import fail, warn

CURRENT_VERSION = 5
# every field of a version-5 spec, with the value an older spec meant by leaving it out
# (the defaults of the ColourSpec of lidarenh versions 1-4)
OLD_DEFAULTS: dict[str, object] = {
    "kind": "lab", "luminance": "signal", "fallback_luminance": "reflectivity",
    "chroma": 60.0, "softness": 2.0, "p_thresh": 240, "gamma": 1.5,
    "exposure": "paper", "normalise": "mad", "percentiles": [2.0, 98.0], "auto_gamma": 0.5,
    "net_input": "luminance", "near_field_m": 0.0, "near_field": "fixed",
}
FIELDS = (*list(OLD_DEFAULTS)[:7], "version", *list(OLD_DEFAULTS)[7:])  # ColourSpec's order


def spec_version(spec: dict) -> int:
    """The version a stored spec dict says it is (1 without a ``version`` key)."""
    return spec.get("version", 1)


def check_keys(spec: dict, where: str) -> int:
    """The version of `spec`, after checking it is 1 to 5, its keys are fields and (version 5)
    it names every field; one sentence naming `where` otherwise."""
    version = spec_version(spec)
    if not isinstance(version, int) or not 1 <= version <= CURRENT_VERSION:
        raise fail(where, f"a colour spec of version 1 to {CURRENT_VERSION}",
                   f"version {version!r}")
    unknown = sorted(set(spec) - set(FIELDS))
    if unknown:
        raise fail(where, f"a colour spec with keys among {', '.join(FIELDS)}",
                   f"the unknown key {unknown[0]!r} in its version-{version} spec")
    missing = [k for k in FIELDS if k not in spec]
    if version == CURRENT_VERSION and missing:
        raise fail(where, f"a version-{CURRENT_VERSION} colour spec with every field",
                   f"no {missing[0]!r}")
    return version


def convert_spec(spec: dict, net_args: dict | None, where: str) -> tuple[dict, dict | None]:
    """(version-5 spec dict, network init_args without ``rank_input``) of an older spec.

    Args:
        spec: a stored spec of version 1 to 5.
        net_args: the colorizer's ``init_args`` (None: none stored).
        where: the file, for the error.

    Raises:
        LidarEnhError: an unknown version or key, or a behaviour version 5 cannot express.
    """
    version = check_keys(spec, where)
    out = {k: spec.get(k, OLD_DEFAULTS.get(k)) for k in FIELDS}
    out["version"] = CURRENT_VERSION
    args = None if net_args is None else dict(net_args)
    if args is not None and args.pop("rank_input", False):
        if out["net_input"] != "luminance":
            raise fail(where, f"a colorizer version {CURRENT_VERSION} can express",
                       f"a version-{version} network that ranks its {out['net_input']} input "
                       f"again (rank_input)")
        out["net_input"] = "luminance_rank"  # the ranks the network made, made before it
    return out, args


def convert_record(info: dict, where: str, key: str = "spec") -> tuple[dict, int | None]:
    """(a copy of `info` at version 5, the version it had; None when already current).

    Args:
        info: a colorize checkpoint's ``"lidarenh"`` dict (`key` "spec") or an exported card
            (`key` "colour_spec"); ``info["net"]["init_args"]`` loses ``rank_input``.
        where: the file, for the error.

    Raises:
        LidarEnhError: see :func:`convert_spec`; also a card whose graph ranks its input
            inside itself (re-export it from its converted checkpoint).
    """
    spec = info.get(key, {})  # no spec at all: version 1's defaults, as it was read then
    if not isinstance(spec, dict):
        raise fail(where, "a colour spec (a mapping)", type(spec).__name__)
    net = info.get("net") if isinstance(info.get("net"), dict) else {}
    args = net.get("init_args")
    version = check_keys(spec, where)
    if version == CURRENT_VERSION and not (args or {}).get("rank_input"):
        return info, None
    if key == "colour_spec" and (args or {}).get("rank_input"):
        raise fail(where, f"an exported colorizer version {CURRENT_VERSION} can feed",
                   f"a version-{version} graph that ranks its input inside itself "
                   f"(export its checkpoint again)")
    new_spec, new_args = convert_spec(spec, args, where)
    out = copy.deepcopy(info)
    out[key] = new_spec
    if new_args is not None:
        out["net"]["init_args"] = new_args
    return out, version


def current_record(info: dict, where: str, key: str = "spec") -> dict:
    """`info` at version 5; an older one is converted in memory with a one-line warning that
    says how to convert the file once (``lidarenh convert-spec``)."""
    out, version = convert_record(info, where, key)
    if version is not None:
        warn(f"{where}: colour spec version {version} read as version {CURRENT_VERSION} "
             f"(lidarenh convert-spec {where} OUT writes it converted)")
    return out
