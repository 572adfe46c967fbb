"""A corrupt or foreign manifest.json is refused in one sentence; the folder is never replaced."""

from __future__ import annotations

import pytest

from lidarenh.cli import main as cli_main
from lidarenh.data.store import PreparedStore, prepare_store
from lidarenh.errors import LidarEnhError

BAD_MANIFESTS = {
    "corrupt": b'{"format": 1, "recordings": [',
    "list": b"[1, 2, 3]",
    "foreign object": b'{"name": "my photo album", "version": 3}',
    "binary": b"\x89PNG\r\n\x1a\n\x00\x00",
}


def user_folder(tmp_path, manifest: bytes):
    """A folder of the user's own files that happens to hold a manifest.json."""
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "manifest.json").write_bytes(manifest)
    (folder / "notes.txt").write_text("keep me")
    return folder


@pytest.mark.parametrize("kind", sorted(BAD_MANIFESTS))
def test_prepare_refuses_and_keeps_the_folder(synthetic, tmp_path, kind):
    folder = user_folder(tmp_path, BAD_MANIFESTS[kind])
    with pytest.raises(LidarEnhError) as caught:
        prepare_store([synthetic("a.bag", n=2)], folder, progress=False)
    message = str(caught.value)
    assert message.startswith(f"{folder / 'manifest.json'}: expected a lidarenh store manifest")
    assert "\n" not in message
    assert sorted(p.name for p in folder.iterdir()) == ["manifest.json", "notes.txt"]
    assert (folder / "manifest.json").read_bytes() == BAD_MANIFESTS[kind]


@pytest.mark.parametrize("kind", sorted(BAD_MANIFESTS))
def test_reader_refuses_in_one_sentence(tmp_path, kind):
    folder = user_folder(tmp_path, BAD_MANIFESTS[kind])
    with pytest.raises(LidarEnhError, match=r"manifest\.json: expected a lidarenh store manifest"):
        PreparedStore(folder)


def test_cli_prepare_exits_2_without_touching_the_folder(synthetic, tmp_path, capsys):
    source = synthetic("a.bag", n=2).path
    folder = user_folder(tmp_path, BAD_MANIFESTS["corrupt"])
    assert cli_main(["prepare", str(source), "--out", str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "manifest.json: expected" in err
    assert (folder / "notes.txt").read_text() == "keep me"
