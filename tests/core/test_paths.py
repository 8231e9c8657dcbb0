import os

import pytest

from semgrasp.core.errors import DataError
from semgrasp.core.paths import resolve_data_path


def test_relative_path_inside_root(tmp_path):
    (tmp_path / "images").mkdir()
    got = resolve_data_path("images/a.jpg", base=tmp_path)
    assert got == (tmp_path / "images" / "a.jpg").resolve()


def test_windows_separators(tmp_path):
    got = resolve_data_path("images\\sub\\ä.jpg", base=tmp_path)
    assert got == (tmp_path / "images" / "sub" / "ä.jpg").resolve()


def test_parent_reference_allowed_while_inside_root(tmp_path):
    base = tmp_path / "annotations"
    base.mkdir()
    got = resolve_data_path("..\\images\\a.jpg", base=base, root=tmp_path)
    assert got == (tmp_path / "images" / "a.jpg").resolve()


@pytest.mark.parametrize("reference", ["../secret.txt", "..\\..\\etc\\passwd", "a/../../x"])
def test_escape_is_refused(tmp_path, reference):
    root = tmp_path / "data"
    root.mkdir()
    with pytest.raises(DataError, match="escapes the dataset root") as info:
        resolve_data_path(reference, base=root, file=root / "a.json", field="imagePath")
    assert info.value.file == str(root / "a.json")
    assert info.value.field == "imagePath"


@pytest.mark.parametrize("reference", ["/etc/passwd", "C:\\Users\\x.jpg", "c:/x.jpg"])
def test_absolute_is_refused(tmp_path, reference):
    with pytest.raises(DataError, match="absolute path"):
        resolve_data_path(reference, base=tmp_path)


def test_symlink_escape_is_refused(tmp_path):
    root = tmp_path / "data"
    root.mkdir()
    outside = tmp_path / "outside.jpg"
    outside.write_bytes(b"x")
    os.symlink(outside, root / "link.jpg")
    with pytest.raises(DataError, match="escapes"):
        resolve_data_path("link.jpg", base=root)


def test_escape_allowed_on_request(tmp_path):
    root = tmp_path / "data"
    root.mkdir()
    got = resolve_data_path("../other/a.jpg", base=root, allow_escape=True)
    assert got == (tmp_path / "other" / "a.jpg").resolve()
    assert resolve_data_path("/etc/hosts", base=root, allow_escape=True) == __import__(
        "pathlib"
    ).Path(os.path.realpath("/etc/hosts"))


def test_empty_path(tmp_path):
    with pytest.raises(DataError, match="empty path"):
        resolve_data_path("  ", base=tmp_path)


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("", "cannot be a file name"),
        ("..", "cannot be a file name"),
        ("../../victim/x", "path separator"),
        ("a\\b", "path separator"),
        ("a\x00b", "control character"),
        ("line\nbreak", "control character"),
        ("bad\udcff", "not valid UTF-8"),
        ("é" * 119, "at most 236"),
    ],
)
def test_unsafe_names_are_refused(name, reason):
    from semgrasp.core.paths import check_name

    with pytest.raises(DataError, match=reason) as info:
        check_name(name, file="split.txt", field="stem")
    assert info.value.file == "split.txt" and "\udcff" not in str(info.value)


def test_plain_names_pass():
    from semgrasp.core.paths import check_name

    for name in ("pcd0100", "0_1a2b3c", "ä b.c", "x" * 236):
        assert check_name(name) == name


def test_data_file_refuses_a_link_out_of_the_root(tmp_path):
    from semgrasp.core.paths import data_file

    root = tmp_path / "data"
    root.mkdir()
    (tmp_path / "secret.png").write_bytes(b"x")
    os.symlink(tmp_path / "secret.png", root / "a.png")
    with pytest.raises(DataError, match="escapes the dataset root"):
        data_file(root / "a.png", root=root)
    assert data_file(root / "a.png", root=root, allow_escape=True) == tmp_path / "secret.png"
