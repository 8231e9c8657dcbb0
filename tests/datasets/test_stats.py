import csv

from semgrasp.datasets.stats import dataset_stats, write_bar_chart, write_csv


def test_stats_of_the_instance_example(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "instance"
    stats = dataset_stats(root / "data_annotated", labels=root / "labels.txt", workers=2)
    rows = {row["class"]: row for row in stats.rows()}
    assert stats.images == 3
    assert rows["person"]["images"] == 2 and rows["person"]["instances"] == 6
    assert rows["bus"]["instances"] == 2 and rows["sofa"]["instances"] == 1
    assert rows["__ignore__"]["pixels"] == 9460 + 909  # the void of 2011_000003 and _000006
    assert sum(row["pixels"] for row in rows.values()) == 500 * 338 + 2 * 500 * 375
    assert stats.image_sizes == {(338, 500): 1, (375, 500): 2}
    write_csv(stats, tmp_path / "s.csv")
    with open(tmp_path / "s.csv", encoding="utf-8") as handle:
        table = list(csv.DictReader(handle))
    assert table[15]["class"] == "person" and table[15]["instances"] == "6"
    write_bar_chart(stats, tmp_path / "s.png")
    assert (tmp_path / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unreadable_items_are_listed_not_counted(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", [[1, 1], [9, 1], [9, 9]])])
    (labelme_folder.root / "b.json").write_text("{")
    stats = dataset_stats(labelme_folder.root)
    assert stats.images == 1 and len(stats.unreadable) == 1 and "b.json" in stats.unreadable[0]


def test_a_class_name_that_is_a_formula_is_written_as_text(tmp_path):
    from semgrasp.datasets.stats import DatasetStats, write_csv

    stats = DatasetStats("d", "voc", ["_background_", '=HYPERLINK("http://x")', "-mug"])
    text = write_csv(stats, tmp_path / "stats.csv").read_text()
    assert "'=HYPERLINK" in text and "'-mug" in text
