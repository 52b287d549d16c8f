"""The one atomic writer: the whole new file or the old one, and no temporary file left either way."""

import pytest

from orchestration.atomic import (
    atomic_file,
    atomic_write_text,
    temporary_name,
    temporary_pattern,
)


def test_a_write_replaces_the_file_whole(tmp_path):
    path = tmp_path / "table.csv"
    path.write_text("old\n")
    with atomic_file(path, newline="") as fh:
        fh.write("new\n")
        assert path.read_text() == "old\n"  # nothing of the new text shows before the block ends
    assert path.read_text() == "new\n" and list(tmp_path.iterdir()) == [path]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "run.json"
    atomic_write_text(path, "{}")
    with pytest.raises(KeyboardInterrupt):
        with atomic_file(path) as fh:
            fh.write('{"half": ')
            raise KeyboardInterrupt  # an interruption in the middle of the write
    assert path.read_text() == "{}" and list(tmp_path.iterdir()) == [path]


def test_the_temporary_name_is_what_the_pattern_finds(tmp_path):
    path = tmp_path / "results.csv"
    tmp = temporary_name(path)
    tmp.write_text("x")
    assert list(tmp_path.glob(temporary_pattern(path.name))) == [tmp]
    with atomic_file(tmp_path / "archive.ssp", "wb") as fh:
        fh.write(b"PK")
    assert (tmp_path / "archive.ssp").read_bytes() == b"PK"
