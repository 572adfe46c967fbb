"""ColorizeModule through the real train/colorize.py entry point, on real Ouster scans.

The store holds the two real OS0/OS1 Ouster recordings (lab scans with signal, city scans
without); fast_dev_run runs of each NoGAN phase, resume from last.ckpt, fine-tuning with a
frozen encoder, colour pairs and the `lidarenh colorize` command.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from lidarenh.errors import LidarEnhError
from tests.conftest import shared_path, tool

LAB = "ouster/OS-0-128_v3.0.1_1024x10_20241017_141645.osf"
CITY = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf"
HOLDOUT = "[OS-1-128_v2.3.0_1024x10_lb_n3:2, OS-0-128_v3.0.1_1024x10_20241017_141645:1]"


def _cli_main():
    return tool("train_colorize").cli_main


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    from lidarenh.data.store import prepare_store
    from lidarenh.io.ouster.pcap_osf import open_ouster

    recordings = [open_ouster(shared_path(LAB)), open_ouster(shared_path(CITY))]
    return prepare_store(recordings, tmp_path_factory.mktemp("colour") / "store", progress=False)


def _args(store, root, phases, *extra, fit=True):
    return [
        *(["fit"] if fit else []), "--trainer.accelerator=cpu", "--trainer.logger=false",
        "--trainer.enable_progress_bar=false", "--trainer.enable_model_summary=false",
        f"--trainer.default_root_dir={root}",
        "--model.net=lidarenh.nets.colorizer.Colorizer", "--model.net.widths=[8,16,32,32]",
        "--model.net.blocks=[1,1,1,1]", "--model.net.stem=8",
        "--model.critic=lidarenh.nets.critic.PatchCritic", "--model.critic.width=8",
        f"--model.phases={phases}",
        f"--data.sources=[{store}]", f"--data.holdout={HOLDOUT}", "--data.val_fraction=0",
        "--data.crop=[32,128]", "--data.batch_size=2", "--data.num_workers=0",
        "--data.crops_per_scan=1", *extra,
    ]


def _params(module):
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


def _changed(before, module):
    after = module.state_dict()
    floats = {k: v for k, v in before.items() if v.dtype.is_floating_point}
    return {k for k, v in floats.items() if not torch.equal(v, after[k])}


@pytest.mark.parametrize("phase", ["generator", "critic", "gan"])
def test_each_phase_runs_in_fast_dev_run(store, tmp_path, phase):
    cli = _cli_main()(_args(store, tmp_path, f"[{{name: {phase}, epochs: 1}}]",
                           "--trainer.fast_dev_run=1", fit=False), run=False)
    model = cli.model
    net0, critic0 = _params(model.net), _params(model.critic)
    cli.trainer.fit(model, datamodule=cli.datamodule)
    metrics = cli.trainer.callback_metrics
    net_changed = {k for k in _changed(net0, model.net) if "running" not in k}
    critic_changed = _changed(critic0, model.critic)
    if phase == "generator":
        assert "train/pixel_loss" in metrics and "train/critic_loss" not in metrics
        assert net_changed and not critic_changed
    elif phase == "critic":  # the generator is frozen: not one of its weights moves
        assert "train/critic_loss" in metrics and "train/pixel_loss" not in metrics
        assert not _changed(net0, model.net) and critic_changed
    else:
        assert {"train/critic_loss", "train/adversarial", "train/pixel_loss"} <= set(metrics)
        assert net_changed and critic_changed
    for key in ("chroma_l1", "chroma_l1_grey", "chroma_l1_mean", "chroma_l1_vs_mean",
                "colourfulness", "coherence_vs_noise"):
        assert torch.isfinite(metrics[f"val/{key}"]), key
    # The grey baseline's error is the mean |target chroma|: real scans have colour.
    assert metrics["val/chroma_l1_grey"] > 3.0


@pytest.mark.slow
def test_resume_continues_schedule_and_steps(store, tmp_path):
    main = _cli_main()
    phases = "[{name: generator, epochs: 1}, {name: critic, epochs: 1}, {name: gan, epochs: 1}]"
    first = main(_args(store, tmp_path, phases, "--trainer.max_epochs=1", "--model.cosine=true",
                       "--trainer.limit_train_batches=2", "--trainer.limit_val_batches=1"))
    step = first.trainer.global_step
    last = Path(first.trainer.checkpoint_callback.last_model_path or
                next(tmp_path.rglob("*.ckpt")))
    assert step > 0 and last.is_file()
    ckpt = torch.load(last, map_location="cpu", weights_only=True)
    assert ckpt["lidarenh"]["kind"] == "colorize"
    assert ckpt["lidarenh"]["spec"]["kind"] == "lab"
    assert torch.allclose(ckpt["state_dict"]["mean_chroma"], first.datamodule.mean_chroma)

    second = main(_args(store, tmp_path, phases, "--trainer.max_epochs=3", "--model.cosine=true",
                        "--trainer.limit_train_batches=2", "--trainer.limit_val_batches=1",
                        f"--ckpt_path={last}"))
    assert second.trainer.current_epoch == 3
    assert second.trainer.global_step > step
    assert second.model.phase_at(1) == "critic" and second.model.phase_at(2) == "gan"
    assert "train/adversarial" in second.trainer.callback_metrics  # it reached the gan phase
    # The cosine schedule resumed too: after all 3 of 3 epochs the rate is at its floor.
    assert second.trainer.optimizers[0].param_groups[0]["lr"] == pytest.approx(1e-5)


@pytest.mark.slow
def test_init_from_with_frozen_encoder(store, tmp_path):
    main = _cli_main()
    first = main(_args(store, tmp_path / "a", "[{name: generator, epochs: 1}]",
                       "--trainer.max_epochs=1", "--trainer.limit_train_batches=1",
                       "--trainer.limit_val_batches=1"))
    ckpt = next((tmp_path / "a").rglob("*.ckpt"))
    source = torch.load(ckpt, map_location="cpu", weights_only=True)["state_dict"]
    cli = main(_args(store, tmp_path / "b", "[{name: generator, epochs: 1}]",
                     f"--model.init_from={ckpt}", "--trainer.fast_dev_run=1",
                     "--trainer.callbacks+=lidarenh.training.finetune.FreezeEncoder", fit=False),
                run=False)
    net = cli.model.net
    for k, v in net.state_dict().items():  # weights-only init copied every tensor
        assert torch.equal(v, source[f"net.{k}"]), k
    cli.trainer.fit(cli.model, datamodule=cli.datamodule)
    state = net.state_dict()
    enc = [k for k in state if k.startswith(("stem.", "encoder.")) and "running" not in k
           and "num_batches" not in k]
    dec = [k for k in state if k.startswith("decoder.") and state[k].dtype.is_floating_point]
    assert enc and all(torch.equal(state[k], source[f"net.{k}"]) for k in enc)
    assert any(not torch.equal(state[k], source[f"net.{k}"]) for k in dec)
    assert first.trainer.global_step > 0


def test_bad_init_from_is_one_sentence(store, tmp_path):
    with pytest.raises(LidarEnhError, match="no such file"):
        _cli_main()(_args(store, tmp_path, "[{name: generator, epochs: 1}]",
                          f"--model.init_from={tmp_path / 'missing.ckpt'}",
                          "--trainer.fast_dev_run=1"))


def test_colour_pairs_crop_the_full_scan_target(store):
    from lidarenh.data.colour_pairs import ColourDataModule, ColourPairs

    dm = ColourDataModule(sources=[str(store)], holdout=HOLDOUT.strip("[]").split(", "),
                          val_fraction=0, num_workers=0)
    dm.setup("fit")
    full = ColourPairs(dm.stores, dm.scans("train"))
    rolled = ColourPairs(dm.stores, dm.scans("train"), crop=(128, 1024))
    for item in range(len(full)):
        a, b = full[item], rolled[item]
        assert a["luminance"].shape == (1, 128, 1024) and a["chroma"].shape == (2, 128, 1024)
        # The crop is the full-scan target rolled in azimuth: same colour for the same pixel.
        shifts = [k for k in range(1024) if torch.equal(torch.roll(a["mask"], -k, -1), b["mask"])]
        assert any(torch.equal(torch.roll(a["chroma"], -k, -1), b["chroma"]) for k in shifts)
    # mean chroma = mean over the valid pixels of the training scans
    chroma = torch.cat([full[i]["chroma"][:, full[i]["mask"][0]] for i in range(len(full))], 1)
    assert torch.allclose(dm.mean_chroma, chroma.double().mean(1).float(), atol=1e-5)
    names = {full[i]["source"].split("/")[-1] for i in range(len(full))}
    assert len(full) == 3 and len(names) == 2  # city 0, 1 and lab 0; the held-out scans are not
