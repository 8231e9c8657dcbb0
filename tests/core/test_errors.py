import pickle

from semgrasp.core.errors import DataError, SemgraspError


def test_message_names_file_field_reason():
    error = DataError("data/a.json", "shapes[2].points", "a polygon needs 3 points, got 2")
    assert str(error) == "data/a.json: shapes[2].points: a polygon needs 3 points, got 2"
    assert isinstance(error, SemgraspError)
    assert str(DataError(None, None, "bad")) == "<input>: bad"
    assert str(DataError("a.json", None, "malformed JSON")) == "a.json: malformed JSON"


def test_survives_pickling_between_workers():
    error = pickle.loads(pickle.dumps(DataError("a.png", "image", "corrupt")))
    assert (error.file, error.field, error.reason) == ("a.png", "image", "corrupt")


def test_printable_replaces_every_lone_surrogate():
    from semgrasp.core.errors import printable

    assert printable("a\udcffb") == "a\ufffdb"
    assert "\udc00" not in printable("a\udc00b") and printable("a\udc00b").startswith("a")
    assert printable("plain ä") == "plain ä"
