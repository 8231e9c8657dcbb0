import json
import sys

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


FAKE_LABELME2VOC = """
import sys, time
from pathlib import Path
source, dest, flag, labels, *rest = sys.argv[1:]
assert flag == "--labels" and rest == ["--noobject", "--noviz"], sys.argv
names = Path(labels).read_text().split()
if names[:2] != ["__ignore__", "_background_"] or names[2:] != sorted(names[2:]):
    sys.exit("bad labels file: " + " ".join(names))
Path(dest).mkdir()
(Path(dest) / "n.txt").write_text(str(len(list(Path(source).glob("*.json")))))
time.sleep(0.05)
"""


def test_bench_convert_runs_labelmes_converter_in_the_same_alternation(
    shared_fixtures, tmp_path, capsys
):
    script = tmp_path / "labelme2voc.py"
    script.write_text(FAKE_LABELME2VOC)
    record = tmp_path / "bench.json"
    argv = ["bench", "convert", "--fixtures", str(shared_fixtures), "--images", "8"]
    argv += ["--repeats", "2", "--workers", "1", "--out", str(record)]
    assert main([*argv, "--labelme-converter", f"{sys.executable} {script}"]) == 0
    data = json.loads(record.read_text())
    assert len(data["seconds"]["labelme"]) == 2 and data["labelme_command"][-1] == str(script)
    assert data["labelme_s"] == min(data["seconds"]["labelme"]) >= 0.05
    assert data["vs_labelme"] == pytest.approx(
        data["labelme_s"] / data["best_seconds"]["default_process"]
    )
    assert "labelme" in capsys.readouterr().out
    script.write_text("import sys; sys.exit('labelme: no such labels')")
    assert main([*argv, "--labelme-converter", f"{sys.executable} {script}"]) == 1
    err = capsys.readouterr().err
    assert "labelme's converter" in err and "no such labels" in err and "Traceback" not in err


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
