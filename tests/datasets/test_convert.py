import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.convert import JOURNAL, convert
from tests.helpers.labelme_folder import journal_parts, tree

SQUARE = [[10, 10], [30, 10], [30, 30], [10, 30]]


def good_and_bad(folder) -> None:
    """Two good files and one of each kind of bad file the issue lists."""
    s = folder.shape
    folder.add("good_a", [s("cat", SQUARE)])
    folder.add("good_b", [s("dog", SQUARE), s("cat", [[-5, 0], [20, 0], [20, 20]])])
    (folder.root / "malformed.json").write_text("{", encoding="utf-8")
    missing = folder.add("missing", [s("cat", SQUARE)])
    (folder.root / "missing.jpg").unlink()
    folder.add("two_points", [s("cat", [[1, 1], [4, 4]])])
    folder.add("bad_patch", [s("cat", [[1, 1], [4, 4]], "mask", mask="@@@")])
    assert missing.exists()


def test_bad_files_are_skipped_with_reasons_and_the_rest_converted(labelme_folder, tmp_path):
    good_and_bad(labelme_folder)
    out = tmp_path / "voc"
    summary = convert(labelme_folder.root, out, from_format="labelme", to_format="voc")
    assert summary.converted == 2 and summary.total == 6
    reasons = {Path(s.item).stem: s.reason for s in summary.skipped}
    assert set(reasons) == {"malformed", "missing", "two_points", "bad_patch"}
    assert "malformed JSON" in reasons["malformed"]
    assert "image file not found" in reasons["missing"]
    assert "at least 3 points" in reasons["two_points"]
    assert "does not decode" in reasons["bad_patch"]
    assert all("json" in reason for reason in reasons.values())  # each names its file
    assert any("clipped" in w for w in summary.warnings)
    written = tree(out)
    assert sorted(p for p in written if p.startswith("SegmentationClass/")) == [
        "SegmentationClass/good_a.png",
        "SegmentationClass/good_b.png",
    ]
    assert not any(".tmp-" in p or JOURNAL in p for p in written)  # nothing half-written
    assert written["ImageSets/Segmentation/trainval.txt"] == b"good_a\ngood_b\n"


def test_strict_stops_before_the_aggregate_files_then_resume_completes(labelme_folder, tmp_path):
    good_and_bad(labelme_folder)
    out = tmp_path / "voc"
    summary = convert(labelme_folder.root, out, from_format="labelme", to_format="voc", strict=True)
    assert summary.stopped and len(summary.skipped) == 1
    assert not (out / "class_names.txt").exists() and (out / JOURNAL).is_dir()
    for bad in ("malformed", "missing", "two_points", "bad_patch"):
        (labelme_folder.root / f"{bad}.json").unlink()
    with pytest.raises(SemgraspError, match="differs in items"):
        convert(labelme_folder.root, out, from_format="labelme", to_format="voc", resume=True)


def test_non_empty_destination_is_refused_unless_overwrite_or_resume(labelme_folder, tmp_path):
    labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    out = tmp_path / "out"
    out.mkdir()
    (out / "precious.txt").write_text("keep")
    with pytest.raises(SemgraspError, match="not empty.*--overwrite.*--resume"):
        convert(labelme_folder.root, out, from_format="labelme", to_format="coco")
    assert (out / "precious.txt").read_text() == "keep"
    with pytest.raises(SemgraspError, match="no interrupted conversion"):
        convert(labelme_folder.root, out, from_format="labelme", to_format="coco", resume=True)
    assert sorted(p.name for p in out.iterdir()) == ["precious.txt"]  # nothing left behind
    with pytest.raises(SemgraspError, match="not written by semgrasp.*precious.txt"):
        convert(labelme_folder.root, out, from_format="labelme", to_format="coco", overwrite=True)
    assert (out / "precious.txt").read_text() == "keep"
    (out / "precious.txt").unlink()
    convert(labelme_folder.root, out, from_format="labelme", to_format="coco")
    (out / "notes.txt").write_text("mine")
    with pytest.raises(SemgraspError, match="1 file.*semgrasp did not write.*notes.txt"):
        convert(labelme_folder.root, out, from_format="labelme", to_format="coco", overwrite=True)
    (out / "notes.txt").unlink()
    convert(labelme_folder.root, out, from_format="labelme", to_format="voc", overwrite=True)
    assert (out / "SegmentationClass" / "a.png").is_file()
    assert not (out / "annotations.json").exists()  # the earlier COCO output was replaced


def test_destination_overlapping_the_source_is_refused(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    for dest in (labelme_folder.root, labelme_folder.root / "out", labelme_folder.root.parent):
        with pytest.raises(SemgraspError):
            convert(
                labelme_folder.root, dest, from_format="labelme", to_format="voc", overwrite=True
            )
    assert (labelme_folder.root / "a.json").is_file()


def test_duplicate_stems_are_skipped(labelme_folder, tmp_path):
    labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    sub = labelme_folder.root / "sub"
    sub.mkdir()
    (sub / "a.jpg").write_bytes(labelme_folder.jpeg())
    (sub / "a.json").write_text((labelme_folder.root / "a.json").read_text(), encoding="utf-8")
    summary = convert(labelme_folder.root, tmp_path / "o", from_format="labelme", to_format="voc")
    assert summary.converted == 1
    assert "duplicate stem 'a'" in summary.skipped[0].reason


def test_two_workers_give_the_same_files_as_one(labelme_fixtures, tmp_path):
    source = labelme_fixtures / "instance" / "data_annotated"
    labels = labelme_fixtures / "instance" / "labels.txt"
    for to in ("voc", "coco"):
        one, two = tmp_path / f"{to}1", tmp_path / f"{to}2"
        convert(source, one, from_format="labelme", to_format=to, labels=labels, workers=1)
        convert(source, two, from_format="labelme", to_format=to, labels=labels, workers=2)
        assert tree(one) == tree(two)


def test_resume_refuses_other_arguments_and_removes_stale_temporaries(labelme_folder, tmp_path):
    labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    labelme_folder.add("b", [labelme_folder.shape("cat", SQUARE)])
    (labelme_folder.root / "b.jpg").unlink()
    out = tmp_path / "o"
    assert convert(
        labelme_folder.root, out, from_format="labelme", to_format="voc", strict=True
    ).stopped
    with pytest.raises(SemgraspError, match="differs in write_options"):
        convert(
            labelme_folder.root,
            out,
            from_format="labelme",
            to_format="voc",
            resume=True,
            write_options={"seed": 5},
        )
    with pytest.raises(SemgraspError, match="differs in to"):
        convert(labelme_folder.root, out, from_format="labelme", to_format="coco", resume=True)
    stale = out / "SegmentationClass" / ".b.tmp-123-abcd.png"
    stale.write_bytes(b"half")
    (labelme_folder.root / "b.jpg").write_bytes(labelme_folder.jpeg())
    convert(labelme_folder.root, out, from_format="labelme", to_format="voc", resume=True)
    assert not stale.exists()


def _write_dataset(folder, count: int) -> None:
    for index in range(count):
        folder.add(
            f"img{index:03d}",
            [
                folder.shape("cat", [[2, 2], [40 + index % 20, 3], [30, 40]]),
                folder.shape("dog", [[50, 5], [60, 5], [60, 40 - index % 30]], group_id=1),
            ],
            width=96,
            height=72,
        )


def _wait_for_the_lock(folder: Path, seconds: float = 10.0) -> None:
    """Until no process holds `folder`'s lock (a killed process group's last members release
    it as the kernel tears them down, after the main process is reaped)."""
    from semgrasp.core.locks import FolderBusy, folder_lock

    deadline = time.monotonic() + seconds
    while True:
        try:
            with folder_lock(folder):
                return
        except FolderBusy:
            assert time.monotonic() < deadline, f"{folder} stayed locked"
            time.sleep(0.01)


@pytest.mark.parametrize(
    ("to", "then"), [("voc", "resume"), ("coco", "resume"), ("voc", "overwrite")]
)
def test_kill_mid_run_then_resume_equals_an_uninterrupted_run(labelme_folder, tmp_path, to, then):
    """kill -9 mid-run; --resume finishes it, and --overwrite (which deletes only what
    semgrasp wrote: the killed run's files are on record) starts it again."""
    _write_dataset(labelme_folder, 120)
    reference = tmp_path / "reference"
    convert(labelme_folder.root, reference, from_format="labelme", to_format=to)
    out = tmp_path / "killed"
    command = [
        sys.executable,
        "-m",
        "semgrasp.cli",
        "convert",
        "--from",
        "labelme",
        "--to",
        to,
        str(labelme_folder.root),
        str(out),
        "--quiet",
    ]
    process = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    parts = out / JOURNAL / "parts"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if parts.is_dir() and len(journal_parts(parts)) >= 10:
            break
        if process.poll() is not None:
            break
        time.sleep(0.002)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    _wait_for_the_lock(out)  # the killed workers may still be exiting, holding the folder's lock
    done = len(journal_parts(parts))
    assert 10 <= done < 120, f"the kill came too late to test resuming ({done} done)"
    assert not (out / ("annotations.json" if to == "coco" else "class_names.txt")).exists()
    summary = convert(labelme_folder.root, out, from_format="labelme", to_format=to, **{then: True})
    if then == "resume":
        assert summary.resumed >= 10 and summary.resumed + summary.converted == 120
    else:
        assert summary.resumed == 0 and summary.converted == 120
    assert tree(out) == tree(reference)


def test_journal_records_the_job(labelme_folder, tmp_path):
    labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    labelme_folder.add("b", [labelme_folder.shape("cat", SQUARE)])
    (labelme_folder.root / "b.jpg").unlink()
    out = tmp_path / "o"
    convert(labelme_folder.root, out, from_format="labelme", to_format="voc", strict=True)
    job = json.loads((out / JOURNAL / "job.json").read_text())
    assert job["from"] == "labelme" and job["to"] == "voc" and job["items"] == ["a.json", "b.json"]
    (labelme_folder.root / "b.jpg").write_bytes(labelme_folder.jpeg())
    summary = convert(labelme_folder.root, out, from_format="labelme", to_format="voc", resume=True)
    assert summary.resumed == 1 and summary.converted == 1 and not (out / JOURNAL).exists()
