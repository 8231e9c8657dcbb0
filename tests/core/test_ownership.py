"""`--overwrite` deletes only what semgrasp wrote (issue 16)."""

from __future__ import annotations

import multiprocessing
import os

import pytest

from semgrasp.cli import main
from semgrasp.core.atomic import atomic_write_text
from semgrasp.core.errors import SemgraspError
from semgrasp.core.locks import FolderBusy, folder_lock, lock_path
from semgrasp.core.ownership import LEDGER, clear_owned, output_folder, survey


@pytest.fixture
def labelme_dataset(tmp_path):
    from tests.helpers.labelme_folder import LabelMeFolder

    folder = LabelMeFolder(tmp_path / "labelme")
    folder.add("a", [folder.shape("cat", [[10, 10], [30, 10], [30, 30]])])
    return folder.root


def _write(folder, name: str, text: str = "x") -> None:
    atomic_write_text(folder / name, text)


def test_files_written_while_claimed_are_owned_and_deleted_by_overwrite(tmp_path):
    out = tmp_path / "out"
    with output_folder(out):
        _write(out, "a.txt")
        _write(out, "sub/b.txt")
    assert sorted(p.name for p in out.iterdir()) == [LEDGER, "a.txt", "sub"]
    with output_folder(out, overwrite=True):
        assert sorted(p.name for p in out.iterdir()) == [LEDGER]  # the old outputs are gone
        _write(out, "c.txt")
    assert sorted(p.name for p in out.iterdir()) == [LEDGER, "c.txt"]


def test_a_file_semgrasp_did_not_write_blocks_overwrite_and_nothing_is_deleted(tmp_path):
    out = tmp_path / "out"
    with output_folder(out):
        _write(out, "a.txt")
    (out / "mine.txt").write_text("user")
    with (
        pytest.raises(SemgraspError, match="1 file.*did not write.*mine.txt"),
        output_folder(out, overwrite=True),
    ):
        pass
    assert (out / "a.txt").exists() and (out / "mine.txt").read_text() == "user"


def test_a_folder_without_a_ledger_is_never_cleared(tmp_path):
    other = tmp_path / "other"
    (other / "deep").mkdir(parents=True)
    (other / "deep" / "keep.txt").write_text("keep")
    with pytest.raises(SemgraspError, match="not written by semgrasp.*keep.txt"):
        clear_owned(other)
    with pytest.raises(SemgraspError, match="not empty"), output_folder(other):
        pass
    assert (other / "deep" / "keep.txt").read_text() == "keep" and not (other / LEDGER).exists()


def test_links_are_never_followed(tmp_path):
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "file.txt").write_text("keep")
    out = tmp_path / "out"
    with output_folder(out):
        _write(out, "a.txt")
    os.symlink(precious, out / "link")
    with pytest.raises(SemgraspError, match="link"):
        clear_owned(out)
    assert (precious / "file.txt").read_text() == "keep"


def test_a_symlinked_destination_is_judged_by_its_target(tmp_path):
    target = tmp_path / "target"
    target.mkdir()
    (target / "user.txt").write_text("keep")
    link = tmp_path / "link"
    os.symlink(target, link)
    with (
        pytest.raises(SemgraspError, match="not written by semgrasp"),
        output_folder(link, overwrite=True),
    ):
        pass
    assert (target / "user.txt").read_text() == "keep"


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_worker_processes_record_their_files(tmp_path, method):
    out = tmp_path / "out"
    with output_folder(out):
        context = multiprocessing.get_context(method)
        process = context.Process(target=atomic_write_text, args=(out / "from-worker.txt", "w"))
        process.start()
        process.join()
        assert process.exitcode == 0
        # a run killed now has its files on record
        assert "from-worker.txt" in (out / LEDGER).read_text()
    ours, foreign = survey(out)
    assert [p.name for p in ours] == ["from-worker.txt"] and foreign == []


def test_a_failed_command_leaves_no_folder_behind(tmp_path):
    out = tmp_path / "new"
    with pytest.raises(RuntimeError), output_folder(out):
        raise RuntimeError("boom")
    assert not out.exists() and not lock_path(out).exists()


def test_a_killed_run_can_still_be_overwritten(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt), output_folder(out):
        _write(out, "half/done.txt")
        (out / "half" / ".x.tmp-1-ab.txt").write_text("torn")  # a kill -9 mid-write
        raise KeyboardInterrupt
    assert clear_owned(out) == 2 and list(out.iterdir()) == []


def test_nested_output_folders_are_judged_by_their_own_ledger(tmp_path):
    out = tmp_path / "demo"
    with output_folder(out):
        with output_folder(out / "voc"):
            _write(out / "voc", "a.png")
        _write(out, "demo.json")
    assert "a.png" not in (out / LEDGER).read_text()
    assert "a.png" in (out / "voc" / LEDGER).read_text()
    (out / "voc" / "user.txt").write_text("u")
    with pytest.raises(SemgraspError, match="user.txt"):
        clear_owned(out)
    (out / "voc" / "user.txt").unlink()
    assert clear_owned(out) == 3 and list(out.iterdir()) == []


def test_a_second_writer_is_refused(tmp_path):
    out = tmp_path / "out"
    busy = f"another semgrasp process \\(pid {os.getpid()}\\)"
    with folder_lock(out), pytest.raises(FolderBusy, match=busy), output_folder(out):
        pass
    assert not lock_path(out).exists()
    with folder_lock(out):  # free again
        pass


@pytest.mark.parametrize(
    "argv",
    [
        ["synth", "{out}", "--scenes", "1", "--overwrite", "--quiet"],
        [
            "augment",
            "--from",
            "labelme",
            "--to",
            "voc",
            "{src}",
            "{out}",
            "--copies",
            "1",
            "--overwrite",
        ],
        ["convert", "--from", "labelme", "--to", "voc", "{src}", "{out}", "--overwrite"],
    ],
    ids=["synth", "augment", "convert"],
)
def test_commands_refuse_to_overwrite_unrelated_files(labelme_dataset, tmp_path, capsys, argv):
    out = tmp_path / "out"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    argv = [a.format(out=out, src=labelme_dataset) for a in argv]
    assert main(argv) != 0
    err = capsys.readouterr().err
    assert "not written by semgrasp" in err and "thesis.tex" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]


def test_a_second_conversion_into_a_busy_destination_is_refused(labelme_dataset, tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["convert", "--from", "labelme", "--to", "voc", str(labelme_dataset), str(out)]
    with folder_lock(out):  # as a run writing `out` right now holds it
        assert main([*argv, "--overwrite", "--quiet"]) == 1
    assert "being written by another semgrasp process" in capsys.readouterr().err
    assert not out.exists()
    assert main([*argv, "--quiet"]) == 0 and not lock_path(out).exists()


def test_a_file_of_yours_in_a_resumed_folder_stays_yours(tmp_path):
    out = tmp_path / "out"
    with output_folder(out):
        _write(out, "a.txt")
    (out / "NOTES.txt").write_text("mine")  # added between the runs
    with output_folder(out, resume=True):
        _write(out, "b.txt")
    assert "NOTES.txt" not in (out / LEDGER).read_text()
    with pytest.raises(SemgraspError, match="NOTES.txt"):
        clear_owned(out)  # refused, deleting nothing
    assert sorted(p.name for p in out.iterdir()) == [LEDGER, "NOTES.txt", "a.txt", "b.txt"]
