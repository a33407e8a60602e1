"""Atomic writes of user data: the target is the old file or the new one, never a part."""
import pytest
import torch

from benchmarl_mates.atomic_write import replace_atomically, save_atomically, write_text_atomically


def test_a_write_replaces_the_file_and_leaves_no_scratch(tmp_path):
    path = tmp_path / "status.json"
    write_text_atomically(path, "old")
    write_text_atomically(path, "new")
    assert path.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["status.json"]


def test_a_failed_write_keeps_the_old_file_and_removes_its_scratch(tmp_path):
    path = tmp_path / "status.json"
    write_text_atomically(path, "old")

    def fail_halfway(scratch):
        scratch.write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        replace_atomically(path, fail_halfway)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["status.json"]


def test_saved_tensors_load_back_without_executing_code(tmp_path):
    save_atomically({"weight": torch.arange(3.0)}, tmp_path / "checkpoint.pt")
    loaded = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert torch.equal(loaded["weight"], torch.arange(3.0))
