import os
import stat

import pytest

from macob.atomic import FILE_MODE, write_bytes, write_with


def test_write_with_names_the_temporary_file_and_replaces_the_target(tmp_path):
    target = tmp_path / "movie.mp4"
    target.write_bytes(b"old")
    seen = []

    def write(tmp):
        seen.append(tmp)
        assert tmp.parent == tmp_path and tmp.name.startswith(".movie.mp4.")
        assert tmp.name.endswith(".tmp.mp4")  # a writer that reads the format from the name
        assert target.read_bytes() == b"old"  # the target is untouched until the replace
        tmp.write_bytes(b"new")

    assert write_with(target, write, tmp_suffix=".mp4") == target
    assert target.read_bytes() == b"new" and not seen[0].exists()
    assert stat.S_IMODE(target.stat().st_mode) == FILE_MODE
    assert sorted(p.name for p in tmp_path.iterdir()) == ["movie.mp4"]


def test_a_failing_writer_leaves_the_previous_file_and_no_temporary(tmp_path):
    target = write_bytes(tmp_path / "state.json", b"{}")

    def write(tmp):
        tmp.write_bytes(b"{half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_with(target, write)
    assert target.read_bytes() == b"{}"
    assert os.listdir(tmp_path) == ["state.json"]


def test_a_missing_folder_is_named(tmp_path):
    with pytest.raises(ValueError, match=f"output folder does not exist: {tmp_path / 'no'}$"):
        write_with(tmp_path / "no" / "snap.png", lambda tmp: tmp.write_bytes(b""))
