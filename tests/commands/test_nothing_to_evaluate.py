"""A command that had nothing to work on exits non-zero and says what is missing: a CI gate
must never pass on an empty evaluation."""

from __future__ import annotations

from semgrasp.cli import main


def test_report_of_a_folder_without_records_fails(tmp_path, capsys):
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "notes.txt").write_text("not a record")
    assert main(["report", str(tmp_path / "runs"), "--out", str(tmp_path / "report")]) == 1
    assert "no result records" in capsys.readouterr().err


def test_check_finding_no_items_fails(tmp_path, capsys):
    folder = tmp_path / "cornell"
    folder.mkdir()
    (folder / "README.txt").write_text("no pcd files here")
    assert main(["check", str(folder), "--format", "cornell"]) == 1
    assert "no cornell items found" in capsys.readouterr().out
