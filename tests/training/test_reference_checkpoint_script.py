"""train/reference_checkpoint.py: weights only, the held-out scans of the config (or of the
stack of configs) that trained the run, and one sentence when none lists them."""

from __future__ import annotations

import torch

from lidarenh.checkpoint import load_checkpoint, read_checkpoint
from tests.conftest import tool
from tests.export.models import sr_checkpoint


def _configs(tmp_path):
    data = tmp_path / "data.yaml"
    data.write_text("data:\n  holdout: [city.bag:1, city.bag:2]\n")
    model = tmp_path / "model.yaml"
    model.write_text("model:\n  net:\n    init_args:\n      blocks: 1\n")
    return data, model


def test_a_stack_names_its_last_config_and_the_holdout_it_trained_with(tmp_path):
    script = tool("reference_checkpoint")
    run = sr_checkpoint(tmp_path / "run.ckpt", channel="range", features=8, seed=3)
    data, model = _configs(tmp_path)
    out = tmp_path / "ref" / "fast.ckpt"
    assert script.main([str(run), str(out), "--config", str(data), "--config", str(model)]) == 0
    ckpt = read_checkpoint(out)
    assert set(ckpt) == {"state_dict", "lidarenh"}
    info = ckpt["lidarenh"]
    assert info["trained_by"] == str(model) and info["config_stack"] == [str(data), str(model)]
    assert info["held_out"] == ["city.bag:1", "city.bag:2"]
    net, _, _ = load_checkpoint(out, expected_kind="sr")
    original, _, _ = load_checkpoint(run)
    for (k, a), b in zip(net.state_dict().items(), original.state_dict().values(), strict=True):
        assert torch.equal(a, b), k


def test_one_config_keeps_the_old_record(tmp_path):
    script = tool("reference_checkpoint")
    run = sr_checkpoint(tmp_path / "run.ckpt", channel="range", features=8, seed=3)
    data, _ = _configs(tmp_path)
    out = tmp_path / "one.ckpt"
    assert script.main([str(run), str(out), "--config", str(data)]) == 0
    info = read_checkpoint(out)["lidarenh"]
    assert info["trained_by"] == str(data) and "config_stack" not in info


def test_a_stack_without_a_holdout_is_one_sentence_and_writes_nothing(tmp_path, capsys):
    script = tool("reference_checkpoint")
    run = sr_checkpoint(tmp_path / "run.ckpt", channel="range", features=8, seed=3)
    _, model = _configs(tmp_path)
    out = tmp_path / "none.ckpt"
    assert script.main([str(run), str(out), "--config", str(model), "--config", str(model)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(model) in err and "data.holdout" in err
    assert not out.exists()
