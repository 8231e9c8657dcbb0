import numpy as np
import pytest
from PIL import Image

from semgrasp.core.errors import DataError
from semgrasp.core.image_io import (
    MAX_PIXELS_ENV,
    read_depth,
    read_image,
    read_image_size,
    write_depth,
    write_image,
)


def _exif_jpeg(path, orientation, size=(40, 20)):
    pixels = np.zeros((size[1], size[0], 3), np.uint8)
    pixels[:, : size[0] // 4] = (250, 0, 0)  # a red band on the left of the stored image
    exif = Image.Exif()
    exif[0x0112] = orientation
    Image.fromarray(pixels).save(path, exif=exif, quality=95)


def test_exif_orientation_is_applied(tmp_path):
    path = tmp_path / "phone.jpg"
    _exif_jpeg(path, orientation=6)  # "rotate 90° clockwise to display"
    image = read_image(path)
    assert image.shape == (40, 20, 3)
    assert read_image_size(path) == (40, 20)
    # After a clockwise turn, the stored left band is at the top.
    assert image[:5, :, 0].mean() > 200 and image[-5:, :, 0].mean() < 50


def test_no_exif_is_untouched(tmp_path):
    path = tmp_path / "plain.png"
    pixels = np.random.default_rng(0).integers(0, 255, (7, 9, 3), dtype=np.uint8)
    Image.fromarray(pixels).save(path)
    np.testing.assert_array_equal(read_image(path), pixels)
    assert read_image_size(path) == (7, 9)


def test_greyscale_and_rgba_become_rgb(tmp_path):
    Image.fromarray(np.full((4, 5), 77, np.uint8)).save(tmp_path / "g.png")
    Image.fromarray(np.full((4, 5, 4), 99, np.uint8)).save(tmp_path / "a.png")
    assert read_image(tmp_path / "g.png").shape == (4, 5, 3)
    assert read_image(tmp_path / "a.png")[0, 0].tolist() == [99, 99, 99]


def test_pixel_limit_refuses_before_decoding(tmp_path, monkeypatch):
    path = tmp_path / "big.png"
    Image.fromarray(np.zeros((100, 100, 3), np.uint8)).save(path)
    with pytest.raises(DataError, match="exceeds the limit of 9,999") as info:
        read_image(path, max_pixels=9_999)
    assert info.value.file == str(path)
    monkeypatch.setenv(MAX_PIXELS_ENV, "100")
    with pytest.raises(DataError, match="10,000 pixels"):
        read_image_size(path)
    assert read_image(path, max_pixels=10_000).shape == (100, 100, 3)


def test_bad_images_name_the_file(tmp_path):
    corrupt = tmp_path / "corrupt.jpg"
    corrupt.write_bytes(b"not an image at all")
    with pytest.raises(DataError, match="corrupt.jpg: not a readable image"):
        read_image(corrupt)
    with pytest.raises(DataError, match="missing.png: image file not found"):
        read_image(tmp_path / "missing.png")
    with pytest.raises(DataError, match="embedded: not a readable image"):
        read_image(b"\x89PNG garbage", name="embedded")


def test_truncated_image_is_reported(tmp_path):
    path = tmp_path / "cut.png"
    Image.fromarray(np.random.default_rng(1).integers(0, 255, (64, 64, 3), np.uint8)).save(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataError, match="cut.png: image data is corrupt"):
        read_image(path)


def test_bytes_source(tmp_path):
    path = tmp_path / "x.png"
    Image.fromarray(np.full((3, 2, 3), 5, np.uint8)).save(path)
    assert read_image(path.read_bytes()).shape == (3, 2, 3)


def test_write_image_and_depth_round_trip(tmp_path):
    pixels = np.random.default_rng(2).integers(0, 255, (6, 8, 3), dtype=np.uint8)
    write_image(tmp_path / "a.png", pixels)
    np.testing.assert_array_equal(read_image(tmp_path / "a.png"), pixels)
    depth = np.linspace(0.3, 1.2, 48, dtype=np.float32).reshape(6, 8)
    write_depth(tmp_path / "d.tiff", depth)
    back = read_depth(tmp_path / "d.tiff")
    assert back.dtype == np.float32
    np.testing.assert_array_equal(back, depth)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "d.tiff"]
    with pytest.raises(ValueError, match="uint8"):
        write_image(tmp_path / "f.png", pixels.astype(np.float32))
