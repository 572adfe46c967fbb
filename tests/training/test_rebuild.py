"""`python train/rebuild.py NAME` rebuilds each shipped model with one command: the recipe in
its config's header trains from configs that exist and ends by replacing the shipped files."""

from __future__ import annotations

import shlex

import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.tools.rebuild import ROOT, header_commands, main, recipe

SHIPPED = sorted(p.stem for p in (ROOT / "checkpoints" / "reference").glob("*.ckpt"))


def test_every_shipped_model_has_a_recipe():
    assert set(SHIPPED) >= {"sr-range-x2-fast", "sr-signal-x2", "colorize"}
    for name in SHIPPED:
        commands = recipe(name)
        fits = [c for c in commands if " fit " in c]
        assert fits, name
        for command in fits:  # each run is one self-contained config, no stack
            words = shlex.split(command)
            configs = [words[i + 1] for i, w in enumerate(words) if w == "--config"]
            assert len(configs) == 1 and (ROOT / configs[0]).is_file(), (name, command)
        assert fits[-1].endswith(f"--config configs/models/{name}.yaml"), name
        strip, export = commands[-2], commands[-1]
        assert "train/reference_checkpoint.py" in strip
        assert f"checkpoints/reference/{name}.ckpt" in strip.split()
        assert export.startswith(f"lidarenh export checkpoints/reference/{name}.ckpt")
        assert f"--out checkpoints/reference/{name}" in export and "--overwrite" in export


def test_continued_lines_are_one_command(tmp_path):
    config = tmp_path / "m.yaml"
    config.write_text("# what it is\n#   python train/sr.py fit \\\n#       --config a.yaml\n"
                      "#   S=x\n# prose python here\nmodel: {}\n#   python after.py\n")
    assert header_commands(config) == ["python train/sr.py fit --config a.yaml", "S=x"]


def test_dry_run_prints_the_recipe_and_an_unknown_name_is_one_sentence(capsys):
    assert main(["sr-range-x2-fast", "--dry-run"]) == 0
    printed = capsys.readouterr().out.strip().splitlines()
    assert printed == recipe("sr-range-x2-fast") and len(printed) == 3
    assert main(["no-such-model"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such model config" in err[0] and "sr-range-x2-fast" in err[0]


def test_a_header_without_the_export_is_one_sentence(tmp_path):
    (tmp_path / "half.yaml").write_text("#   python train/sr.py fit --config x.yaml\nmodel: {}\n")
    with pytest.raises(LidarEnhError, match="expected a header with the training and export"):
        recipe("half", tmp_path)
