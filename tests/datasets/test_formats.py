import subprocess
import sys

import pytest

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.datasets.formats import (
    FORMATS,
    FormatSpec,
    Option,
    Reader,
    get_format,
    lost_information,
    parse_list,
    parse_options,
    read_labels_file,
    reader_class,
    register_format,
    writer_class,
)


def test_builtin_formats_are_registered_lazily():
    for name in ("labelme", "voc", "coco"):
        spec = get_format(name)
        assert isinstance(spec.reader, str) and ":" in spec.reader
        assert issubclass(reader_class(name), Reader)
        assert writer_class(name).format_name == name
    script = (
        "import sys; import semgrasp.datasets.formats as f; "
        "print([m for m in ('numpy', 'PIL', 'cv2', 'torch') if m in sys.modules])"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert result.stdout.strip() == "[]", result.stderr


def test_unknown_format_and_unknown_contents():
    with pytest.raises(SemgraspError, match="unknown format 'tiff'"):
        get_format("tiff")
    with pytest.raises(ValueError, match="unknown contents"):
        register_format(FormatSpec("x", "", None, None, frozenset({"smell"})))
    assert "x" not in FORMATS


def test_lost_information_names_what_the_target_cannot_hold():
    assert lost_information("labelme", "voc") == ["grasps", "negative_grasps"]
    assert lost_information("voc", "coco") == []
    assert lost_information("coco", "labelme") == []


def test_options_are_parsed_and_unknown_ones_refused():
    declared = (Option("seed", "", 0, int), Option("labels", "", (), parse_list))
    assert parse_options(declared, {"seed": "3", "labels": "a, b,"}, owner="x") == {
        "seed": 3,
        "labels": ("a", "b"),
    }
    with pytest.raises(SemgraspError, match="unknown option\\(s\\) colour"):
        parse_options(declared, {"colour": "red"}, owner="--to voc")
    with pytest.raises(SemgraspError, match="seed='x'"):
        parse_options(declared, {"seed": "x"}, owner="--to voc")


def test_labels_file_layout(tmp_path):
    path = tmp_path / "labels.txt"
    path.write_text("__ignore__\n_background_\ncat\n\ndog\n", encoding="utf-8")
    assert read_labels_file(path) == ["_background_", "cat", "dog"]
    path.write_text("cat\ndog\ncat\n")
    with pytest.raises(DataError, match="'cat' repeats line 1") as info:
        read_labels_file(path)
    assert info.value.field == "line 3"
    path.write_text("\n".join(f"c{i}" for i in range(255)))
    with pytest.raises(DataError, match="255 classes do not fit"):
        read_labels_file(path)
