"""Output places that cannot take an output are refused before any work."""

from __future__ import annotations

import time

from irb_drake.cli import main
from tests.io.test_outputs import tiny_file_system


def test_a_mount_point_as_out_is_refused_before_the_run(tmp_path, capsys):
    with tiny_file_system(tmp_path / "mnt", "1m") as mount:
        start = time.perf_counter()
        assert main(["reproduce", "--out", str(mount)]) == 2
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith("error: --out: ") and "is a mount point" in err[0], err
        assert time.perf_counter() - start < 5.0  # refused, not simulated (the eight cases take longer)
        assert list(mount.iterdir()) == []


def test_a_link_that_loops_as_out_is_refused_as_such_before_the_run(tmp_path, capsys):
    (tmp_path / "loop").symlink_to("loop")
    assert main(["run", "traj2-a", "--out", str(tmp_path / "loop")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"error: --out: {str(tmp_path / 'loop')!r}: Too many levels of symbolic links"] or (
        len(err) == 1 and "Too many levels of symbolic links" in err[0]
    ), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop"]
