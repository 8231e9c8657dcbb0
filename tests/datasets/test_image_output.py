from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from semgrasp.core.errors import DataError
from semgrasp.datasets.image_output import write_sample_image
from semgrasp.datasets.sample import Sample
from tests.helpers.labelme_folder import jpeg_bytes


def _sample(tmp_path: Path, data: bytes, *, embedded: bool) -> Sample:
    if embedded:
        return Sample(stem="a", image_data=data, image_size=(48, 64), source="a.json")
    (tmp_path / "a.jpg").write_bytes(data)
    return Sample(stem="a", image_file=tmp_path / "a.jpg", image_size=(48, 64), source="a.json")


@pytest.mark.parametrize("embedded", [False, True], ids=["file", "embedded"])
def test_a_sound_jpeg_is_copied_byte_for_byte(tmp_path, embedded):
    data = jpeg_bytes(64, 48)
    write_sample_image(_sample(tmp_path, data, embedded=embedded), tmp_path / "out.jpg")
    assert (tmp_path / "out.jpg").read_bytes() == data


@pytest.mark.parametrize("embedded", [False, True], ids=["file", "embedded"])
def test_a_truncated_jpeg_is_refused_not_copied(tmp_path, embedded):
    sample = _sample(tmp_path, jpeg_bytes(64, 48)[:-300], embedded=embedded)
    with pytest.raises(DataError) as info:
        write_sample_image(sample, tmp_path / "out.jpg")
    assert "corrupt" in info.value.reason
    assert info.value.field == ("imageData" if embedded else None)
    assert not (tmp_path / "out.jpg").exists()


def test_a_rotated_jpeg_is_written_upright(tmp_path):
    data = jpeg_bytes(64, 48, orientation=6)  # displayed 48 wide, 64 high
    sample = Sample(stem="a", image_data=data, image_size=(64, 48), source="a.json")
    write_sample_image(sample, tmp_path / "out.jpg")
    written = (tmp_path / "out.jpg").read_bytes()
    assert written != data
    with Image.open(tmp_path / "out.jpg") as image:
        assert image.size == (48, 64) and not image.getexif().get(0x0112)


def test_decoded_pixels_are_encoded(tmp_path):
    pixels = np.full((8, 10, 3), 120, dtype=np.uint8)
    write_sample_image(Sample(stem="a", image=pixels), tmp_path / "out.jpg")
    assert np.abs(np.asarray(Image.open(tmp_path / "out.jpg")).astype(int) - 120).max() <= 2
