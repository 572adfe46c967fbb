"""Bad model values in a train config: one sentence naming the key and exit status 2."""

from __future__ import annotations

import pytest

from lidarenh.errors import ConfigError, exit_status
from lidarenh.preprocess.colour import resolve_spec
from lidarenh.training.config_errors import model_value_errors
from tests.conftest import ROOT, tool

TRAINER = str(ROOT / "configs" / "trainer" / "default.yaml")
SR = str(ROOT / "configs" / "sr" / "quickstart.yaml")
COLORIZE = str(ROOT / "configs" / "colorize" / "quickstart.yaml")


@pytest.mark.parametrize(("script", "config", "args", "sentence"), [
    ("train/sr.py", SR, ["--model.net.init_args.features=30", "--model.net.init_args.groups=4"],
     "config key model.net.init_args.features (30): features (30) must be divisible by "
     "groups (4)"),
    ("train/sr.py", SR, ["--model.net.init_args.skip=sideways"],
     "config key model.net.init_args.skip (sideways): skip must be one of"),
    ("train/sr.py", SR, ["--model.net.init_args.mean_shift=[0.1,0.2]"],
     "config key model.net.init_args.mean_shift ([0.1, 0.2]): mean_shift needs 1 values"),
    ("train/colorize.py", COLORIZE, ["--model.net.init_args.widths=[8,16]"],
     "config key model.net.init_args.widths ((8, 16)): Colorizer: expected widths and blocks"),
])
def test_bad_network_value_names_the_key(tmp_path, monkeypatch, capsys, script, config, args,
                                         sentence):
    monkeypatch.chdir(tmp_path)  # nothing may be written: the run must stop before any output
    monkeypatch.delenv("LIDARENH_DEBUG", raising=False)
    cli_main = tool(script).cli_main
    argv = ["fit", "--config", TRAINER, "--config", config, *args, "--trainer.fast_dev_run=true"]
    assert exit_status(script, cli_main, argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(f"{script}: error: {sentence}")
    assert not any(line.startswith("Traceback") for line in err)
    assert list(tmp_path.iterdir()) == []


def test_colour_spec_name_names_the_data_key():
    with pytest.raises(ConfigError, match=r"^config key data\.spec \(hsv\): unknown colour spec"):
        with model_value_errors({"data": {"spec": "hsv", "channel": "signal"}}):
            resolve_spec("hsv")


def test_other_value_errors_keep_their_traceback():
    with pytest.raises(ValueError, match="invalid literal"):
        with model_value_errors({"model": {"scale": 2}}):
            int("two")


def test_bad_value_in_a_yaml_file_names_the_key(tmp_path, monkeypatch, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model:\n  net:\n    init_args:\n      features: 30\n      groups: 4\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("LIDARENH_DEBUG", raising=False)
    argv = ["fit", "--config", TRAINER, "--config", SR, "--config", str(bad),
            "--trainer.fast_dev_run=true"]
    assert exit_status("train/sr.py", tool("train_sr").cli_main, argv) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last == ("train/sr.py: error: config key model.net.init_args.features (30): "
                    "features (30) must be divisible by groups (4)")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]
