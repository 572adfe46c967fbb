"""Every YAML config in configs/ parses with the loader that reads it, and README's first
command (simulate, then train) runs as written."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.conftest import ROOT, tool

CONFIGS = ROOT / "configs"
ALL = sorted(CONFIGS.rglob("*.yaml"))
IDS = [str(p.relative_to(CONFIGS)) for p in ALL]
SCRIPTS = ("train/sr.py", "train/colorize.py", "eval/odometry.py", "eval/colorize_holdout.py")
CONFIG_FLAGS = ("--config", "--leave-one-out")  # eval/colorize_holdout.py reads a model list


def documented_command(config: Path) -> tuple[str, list[Path]]:
    """(script, the --config files in order) of the first command in `config`'s header
    comment that names `config` itself: each config says how it is run (stacked on which)."""
    header = []
    for line in config.read_text().splitlines():
        if not line.startswith("#"):
            break
        header.append(line.lstrip("# ").rstrip())
    text = " ".join(header).replace("\\ ", " ")
    name = str(config.relative_to(ROOT))
    for command in re.findall(r"python (\S+\.py) (.*?)(?=python |$)", text):
        script, rest = command
        argv = rest.split()  # config paths hold no spaces; prose around them may hold quotes
        stack = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a in CONFIG_FLAGS]
        if name in stack:
            assert script in SCRIPTS, f"{name}: unknown script {script}"
            return script, [ROOT / c for c in stack]
    raise AssertionError(f"{name}: its header comment shows no command that uses it")


def print_config(script: str, stack: list[Path], capsys) -> dict:
    """`<script> fit --config ... --print_config`: LightningCLI parses the stacked configs and
    checks every class_path and init_args against the classes' signatures, then exits 0."""
    cli = tool(script)
    args = [a for path in stack for a in ("--config", str(path))]
    with pytest.raises(SystemExit) as done:
        cli.cli_main(["fit", *args, "--print_config"])
    printed = capsys.readouterr().out
    assert done.value.code in (0, None), printed
    return yaml.safe_load(printed)


def load_eval_config(stack: list[Path]):
    """What eval/odometry.py does with these --config files up to the first real work: parse
    with evaluate_odometry's signature (jsonargparse), build the dataclasses, then run the
    checks evaluate_odometry makes before it opens a recording (combos, prior work, detectors)."""
    from jsonargparse import ActionConfigFile, ArgumentParser

    from lidarenh.odometry.detectors import detector_settings
    from lidarenh.odometry.evaluate import evaluate_odometry
    from lidarenh.odometry.pipeline import SamplingSettings
    from lidarenh.sampling.combos import combos_from_mapping, load_combos, paper_combos
    from lidarenh.sampling.neighbourhood import PriorWork

    parser = ArgumentParser(exit_on_error=False)
    parser.add_argument("--config", action=ActionConfigFile)
    parser.add_function_arguments(evaluate_odometry, as_positional=False)
    cfg = parser.parse_args([a for path in stack for a in ("--config", str(path))])
    init = parser.instantiate(cfg)
    combos = init.combos
    if combos is None:
        paper_combos()
    elif isinstance(combos, (dict, list)):
        combos_from_mapping(combos)
    else:
        load_combos(combos)
    for prior in init.prior_work:
        PriorWork.parse(prior)
    detector_settings(init.sampling or SamplingSettings(), init.detectors)
    assert set(init.baselines) <= {"raw", "voxel"}
    return init


@pytest.mark.parametrize("config", ALL, ids=IDS)
def test_config_parses_as_its_header_runs_it(config, capsys):
    script, stack = documented_command(config)
    assert all(path.is_file() for path in stack), stack
    if script == "eval/colorize_holdout.py":  # a list of recordings and their checkpoints
        entries = yaml.safe_load(stack[-1].read_text())["recordings"]
        assert entries and all({"recording", "checkpoint"} <= set(e) for e in entries)
        return
    if script == "eval/odometry.py":
        init = load_eval_config(stack)
        assert init.recordings and all(spec.path for spec in init.recordings)
        return
    resolved = print_config(script, stack, capsys)
    own = yaml.safe_load(config.read_text())
    for section in ("model", "data"):
        for key in own.get(section) or {}:
            assert key in resolved[section] or "." in key, f"{section}.{key} was dropped"
    net = (own.get("model") or {}).get("net", {}).get("class_path")
    if net:
        assert resolved["model"]["net"]["class_path"] == net


def readme_train_command() -> list[str]:
    """argv of the `python train/...` step of README's first bash block (after the venv and pip
    steps it is chained to with &&)."""
    block = re.search(r"```bash\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert block, "README.md has no bash block"
    steps = [shlex.split(step) for step in block.group(1).replace("\\\n", " ").split("&&")]
    train = [s for s in steps if s[:2] and s[0].startswith("python") and
             s[1].startswith("train/")]
    assert len(train) == 1, f"README's first block: expected one training step, found {steps}"
    return train[0]


def test_readme_first_command_is_the_quickstart():
    argv = readme_train_command()
    assert argv[1:3] == ["train/sr.py", "fit"]
    configs = [argv[i + 1] for i, a in enumerate(argv) if a == "--config"]
    assert configs and all((ROOT / c).is_file() for c in configs), configs
    own = yaml.safe_load((ROOT / configs[-1]).read_text())
    assert own["data"]["simulate"], "README says it simulates a sequence first"


@pytest.mark.slow
def test_readme_simulate_then_train_runs_as_written(tmp_path):
    """README's command in a fresh process from the repository root, made tiny by overrides
    (3 simulated scans of 512 columns, one training step); the cache and outputs in tmp."""
    argv = readme_train_command()
    tiny = [
        "--data.simulate={scene: road, scans: 3, columns: 512}", "--data.crop=[16, 64]",
        "--data.crops_per_scan=2", "--data.batch_size=2", "--data.num_workers=0",
        "--model.net.init_args.features=8", "--trainer.max_steps=1",
        "--trainer.enable_model_summary=false",
        f"--trainer.logger.init_args.save_dir={tmp_path}", f"--trainer.default_root_dir={tmp_path}",
    ]
    env = dict(os.environ, OMP_NUM_THREADS="1", XDG_CACHE_HOME=str(tmp_path / "cache"))
    run = subprocess.run([sys.executable, *argv[1:], *tiny], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=480)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    assert (tmp_path / "sr" / "quickstart" / "checkpoints" / "last.ckpt").is_file()
    assert list((tmp_path / "cache" / "lidarenh").rglob("*road*"))  # it simulated first


# Where config paths are named for users (docs/reports/ are frozen at the commit they state)
NAMING = ["README.md", "configs/README.md", "checkpoints/README.md", "docs/*.md", "eval/*.py",
          "eval/*/*.py", "eval/*/*.sh", "train/*.py", "lidarenh/**/*.py", "tests/**/*.py",
          "configs/**/*.yaml", ".ci/*"]
CONFIG_PATH = re.compile(r"configs/[A-Za-z0-9_./-]+?\.yaml")
# a git object name: 7-40 hex digits with at least one letter and one digit
COMMIT = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")
ISSUE = re.compile(r"\bissues?\s*#?\d+|#\d+\b", re.I)


def named_config_paths(text: str) -> set[str]:
    """The config paths in `text`, less placeholders (`configs/models/NAME.yaml`)."""
    return {p for p in CONFIG_PATH.findall(text) if not Path(p).stem.isupper()}


def history_marks(text: str) -> list[str]:
    """Commit hashes and issue numbers in `text`: history belongs in docs/CHANGELOG.md."""
    return COMMIT.findall(text) + ISSUE.findall(text)


def test_history_marks_are_found():
    assert history_marks("was 0.42 at 57ce85e (issue 15), see #31") == ["57ce85e", "issue 15",
                                                                       "#31"]
    assert not history_marks("seed 7, 128 x 1024, sha256 of the card, deadbeef, 1234567")


@pytest.mark.parametrize("page", ["README.md", *map(str, ALL)],
                         ids=["README.md", *(f"configs/{i}" for i in IDS)])
def test_no_commit_hash_or_issue_number_in_readme_or_configs(page):
    assert not history_marks((ROOT / page).read_text()), page


def recorded_config_names() -> set[str]:
    """The configs the shipped files name as their makers (`trained_by`, `config_stack`):
    those made before configs/models/ name stacks that are gone (docs/model_zoo.md maps them)."""
    names = set()
    for ckpt in (ROOT / "checkpoints" / "reference").glob("*.ckpt"):
        info = torch_info(ckpt)
        names |= {info["trained_by"], *info.get("config_stack", [])}
    return names


def test_every_config_path_named_for_users_exists():
    """...or is the name a shipped file records as its maker."""
    recorded = recorded_config_names()
    missing = {}
    for pattern in NAMING:
        for path in ROOT.glob(pattern):
            if path.is_file():
                gone = sorted(p for p in named_config_paths(path.read_text())
                              if not (ROOT / p).is_file() and p not in recorded)
                if gone:
                    missing[str(path.relative_to(ROOT))] = gone
    assert not missing, missing
    named = named_config_paths("--config configs/models/sr-range-x2-fast.yaml, configs/x/NAME.yaml")
    assert named == {"configs/models/sr-range-x2-fast.yaml"}


def test_each_shipped_model_has_one_self_contained_config():
    """configs/models/<model>.yaml runs alone (its header's first command stacks nothing) and
    holds out the scans the shipped file lists."""
    from tests.conftest import REFERENCE_CONFIGS

    for name, config in REFERENCE_CONFIGS.items():
        script, stack = documented_command(config)
        assert stack == [config], (name, stack)
        held = torch_info(ROOT / "checkpoints" / "reference" / name)["held_out"]
        assert yaml.safe_load(config.read_text())["data"]["holdout"] == held, name


def torch_info(path: Path) -> dict:
    from lidarenh.checkpoint import read_checkpoint

    return read_checkpoint(path)["lidarenh"]
