"""dgrasp.files: the in-place fallback a full disk leaves a run (its run.json still says how it ended)."""

import errno
import os

import pytest

from dgrasp.files import atomic_write_json, json_bytes, overwrite_in_place


def test_a_small_file_is_rewritten_in_place_within_its_blocks(tmp_path):
    path = tmp_path / "run.json"
    atomic_write_json(path, {"status": "running"})
    inode = os.stat(path).st_ino
    overwrite_in_place(path, json_bytes({"status": "failed", "finished": 12}))
    assert path.read_bytes() == json_bytes({"status": "failed", "finished": 12}) and os.stat(path).st_ino == inode


def test_what_would_need_a_new_block_is_refused_and_the_file_left_as_it_was(tmp_path):
    path = tmp_path / "run.json"
    atomic_write_json(path, {"status": "running"})
    before = path.read_bytes()
    with pytest.raises(OSError) as refused:
        overwrite_in_place(path, b"x" * (os.stat(path).st_blocks * 512 + 1))
    assert refused.value.errno == errno.ENOSPC and path.read_bytes() == before


def test_a_write_that_fails_part_way_puts_the_old_bytes_back(tmp_path, monkeypatch):
    from dgrasp import files

    path = tmp_path / "run.json"
    atomic_write_json(path, {"status": "running", "pad": "x" * 300})
    before = path.read_bytes()
    real = os.pwrite
    calls = []

    def failing(fd, data, offset):  # the first write lands half, then the disk fails; the restore goes through
        calls.append(offset)
        if len(calls) == 1:
            real(fd, data[: len(data) // 2], offset)
            raise OSError(errno.EIO, "Input/output error")
        return real(fd, data, offset)

    monkeypatch.setattr(files.os, "pwrite", failing)
    with pytest.raises(OSError, match="Input/output"):
        overwrite_in_place(path, json_bytes({"status": "failed", "finished": 12}))
    assert path.read_bytes() == before
