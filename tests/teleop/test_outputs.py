"""OutputDir.check: every --out that could not be made is refused before the run, without
making anything; prepare makes it (parents too) when the files are written."""

import os

import pytest

from teleop.errors import OutputNotWritable
from teleop.outputs import OutputDir


def test_check_makes_nothing_and_prepare_makes_the_folder(tmp_path):
    out = tmp_path / "a" / "b"
    OutputDir(out).check()
    assert not (tmp_path / "a").exists()
    od = OutputDir(out).prepare()
    od.write_json("summary.json", {"ok": True})
    assert (out / "summary.json").is_file()
    OutputDir(out).check()  # an existing folder passes too


def _bad_out(kind: str, tmp):
    """An --out path of `kind` under tmp (and what it needs there)."""
    if kind in ("file", "under a file"):
        (tmp / "f").write_text("x")
        return tmp / "f" if kind == "file" else tmp / "f" / "sub"
    if kind in ("broken link", "under a broken link"):
        os.symlink(tmp / "nowhere", tmp / "l")
        return tmp / "l" if kind == "broken link" else tmp / "l" / "sub"
    if kind == "link loop":
        os.symlink(tmp / "loop", tmp / "loop")
        return tmp / "loop" / "a"
    return tmp / ("x" * 300)  # a name longer than the file system allows


@pytest.mark.parametrize(
    ("kind", "says"),
    [
        ("file", "not a folder"),
        ("under a file", "is not a folder"),
        ("broken link", "broken link"),
        ("under a broken link", "broken link"),
        ("link loop", "broken link"),
        ("name too long", "too long"),
    ],
)
def test_an_out_that_could_not_be_made_is_refused_up_front(tmp_path, kind, says):
    path = _bad_out(kind, tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(OutputNotWritable, match=says):
        OutputDir(path).check()
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing made
