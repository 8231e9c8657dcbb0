import json

import pytest

from semgrasp.cli import main


def test_check_exit_codes_and_record(shared_fixtures, tmp_path, capsys):
    instance = shared_fixtures / "labelme" / "instance"
    arguments = [
        "check",
        str(instance / "data_annotated"),
        "--labels",
        str(instance / "labels.txt"),
    ]
    assert main(arguments) == 0
    text = capsys.readouterr().out
    assert "3 item(s), 0 error(s), 3 warning(s)" in text and "[self_intersecting]" in text
    record = tmp_path / "check.json"
    assert main([*arguments, "--strict", "--json", str(record)]) == 1
    data = json.loads(record.read_text())
    assert data["kind"] == "check" and data["errors"] == 3


def test_check_reports_a_missing_image(tmp_path, capsys):
    (tmp_path / "a.json").write_text(json.dumps({"shapes": [], "imagePath": "gone.jpg"}))
    assert main(["check", str(tmp_path)]) == 1
    assert "image file not found" in capsys.readouterr().out


def test_stats_writes_table_csv_and_chart(shared_fixtures, tmp_path, capsys):
    instance = shared_fixtures / "labelme" / "instance"
    out = tmp_path / "stats"
    code = main(
        [
            "stats",
            str(instance / "data_annotated"),
            "--labels",
            str(instance / "labels.txt"),
            "--out",
            str(out),
            "--json",
            str(tmp_path / "s.json"),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "person" in text and "500x375: 2" in text
    header = "class_id,class,images,instances,grasps,pixels"
    assert (out / "stats.csv").read_text().startswith(header)
    assert (out / "stats.png").stat().st_size > 1000
    assert json.loads((tmp_path / "s.json").read_text())["images"] == 3


def test_bench_convert_writes_a_record(shared_fixtures, tmp_path, capsys):
    record = tmp_path / "bench.json"
    code = main(
        [
            "bench",
            "convert",
            "--fixtures",
            str(shared_fixtures),
            "--images",
            "16",
            "--repeats",
            "1",
            "--labelme-seconds",
            "2.0",
            "--out",
            str(record),
        ]
    )
    assert code == 0
    data = json.loads(record.read_text())
    assert data["kind"] == "bench.convert" and data["images"] == 16 and data["skipped"] == 0
    assert set(data["images_per_second"]) == {
        "workers_1",
        "workers_2",
        "baseline",
        "default_process",
    }
    assert data["cost_vs_baseline"] > 0 and data["speedup"]["workers_2"] > 0
    default = data["best_seconds"]["default_process"]  # a fresh process: more than in-process
    assert default > data["best_seconds"]["workers_1"] * 0.5
    assert data["vs_labelme"] == pytest.approx(2.0 / default)
    assert data["target_vs_labelme"] == 2.0
    assert "default options, whole process" in capsys.readouterr().out


def test_stats_counts_grasps_and_writes_files_only_under_out(tmp_path, capsys, monkeypatch):
    from tests.helpers.labelme_folder import LabelMeFolder

    folder = LabelMeFolder(tmp_path / "labelme")
    rectangle = [[10, 10], [30, 10], [30, 20], [10, 20]]
    folder.add(
        "a",
        [
            folder.shape("mug", [[5, 5], [40, 5], [40, 40], [5, 40]], group_id=1),
            folder.shape("grasp", rectangle, group_id=1),
            folder.shape("bad", rectangle),
        ],
    )
    monkeypatch.chdir(tmp_path)
    argv = ["stats", str(folder.root), "--read-option", "grasp_labels=grasp"]
    assert main([*argv, "--read-option", "negative_grasp_labels=bad"]) == 0
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if " mug " in line)
    assert row.split("│")[5].strip() == "1"  # the mug's one grasp
    assert "negative grasps: 1" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["labelme"]  # no files without --out
