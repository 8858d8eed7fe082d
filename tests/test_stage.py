"""A reproduction's report and its figures change together (reproduce.stage): a run stopped
at any moment leaves the old pair or, once its commit record is written, the new one."""

from __future__ import annotations

import os

from bipedmj.reproduce import stage


def _folder(tmp_path, report="old", fig="old"):
    out = tmp_path / "out"
    out.mkdir()
    (out / "REPRODUCTION.md").write_text(report)
    (out / "fig5.png").write_text(fig)
    return out


def _staged(out, names=("fig5.png", "REPRODUCTION.md")) -> str:
    """The staging folder of ``out`` holding the new ``names``."""
    s = stage.staging(str(out))
    for name in names:
        with open(os.path.join(s, name), "w") as fh:
            fh.write("new")
    return s


def test_a_run_stopped_before_its_commit_record_leaves_the_old_pair(tmp_path):
    # SIGKILL after the new figure was drawn, before (or while) the report was written:
    # the output still holds the old report and the old figure, and the next run deletes
    # the half-written new state (before: new figures beside the old report, and a
    # REPRODUCTION.md.tmpPID that even a later --force run left)
    out = _folder(tmp_path)
    _staged(out, ("fig5.png", "REPRODUCTION.md.tmp123"))
    assert (out / "REPRODUCTION.md").read_text() == "old" and (out / "fig5.png").read_text() == "old"
    assert stage.recover(str(out)) == "discarded"
    assert sorted(os.listdir(out)) == ["REPRODUCTION.md", "fig5.png"]
    assert (out / "fig5.png").read_text() == "old"


def test_a_run_stopped_after_its_commit_record_is_completed_by_the_next(tmp_path):
    # SIGKILL half-way through the renames: the record lists the new pair, the next run
    # moves the rest into place, so the report and its figures are the new ones together
    out = _folder(tmp_path)
    s = _staged(out)
    with open(os.path.join(s, stage.COMMIT), "w") as fh:
        fh.write('["REPRODUCTION.md", "fig5.png"]')
    os.replace(os.path.join(s, "fig5.png"), out / "fig5.png")  # one rename done, then killed
    assert stage.recover(str(out)) == "completed"
    assert sorted(os.listdir(out)) == ["REPRODUCTION.md", "fig5.png"]
    assert (out / "REPRODUCTION.md").read_text() == "new" and (out / "fig5.png").read_text() == "new"
    assert stage.recover(str(out)) is None


def test_commit_moves_the_pair_and_leaves_nothing(tmp_path):
    out = _folder(tmp_path)
    _staged(out)
    stage.commit(str(out), ["fig5.png", "REPRODUCTION.md"])
    assert sorted(os.listdir(out)) == ["REPRODUCTION.md", "fig5.png"]
    assert (out / "fig5.png").read_text() == "new"


def test_a_link_named_like_the_staging_folder_is_removed_not_followed(tmp_path):
    out = _folder(tmp_path)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "keep.txt").write_text("mine")
    os.symlink(mine, out / stage.STAGING)
    assert stage.recover(str(out)) == "discarded"
    assert (mine / "keep.txt").read_text() == "mine"
