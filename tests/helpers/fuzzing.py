"""Fuzzing harness: mutated datasets on disk, each example run in a forked, limited child.

A `Case` is a set of files (paths relative to a case folder, the dataset root being
``root/`` inside it) built from `Spec`s: a JSON document, a text of lines or a picture, each
mutated (or not) by hypothesis. `mutated_case` draws which files to break and how; the
mutations are listed in `Case.notes`, so a falsifying example says what was changed.

`fuzz` runs a check on every example in a child forked for that example alone, with an
address-space limit (`Limits.memory` on top of the current size) and a wall-clock limit: an
exception, a hang, a crash (a signal) or running out of memory in the child becomes a
`FuzzFailure` in the parent, which hypothesis then shrinks like any failure. Failures are
told apart by their cause (exception type and the project line it escaped from), so one run
reports every distinct bug. `check_reader` is the check for dataset readers (the Reader
contract of ``datasets/formats.py``).
"""

from __future__ import annotations

import base64
import copy
import faulthandler
import io
import json
import math
import os
import pickle
import re
import resource
import select
import shutil
import signal
import tempfile
import time
import traceback
import warnings
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import given
from hypothesis import settings as Settings
from hypothesis import strategies as st
from PIL import Image

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.core.image_io import read_image_size
from semgrasp.datasets.formats import Reader
from semgrasp.datasets.sample import BACKGROUND, DataWarning, Sample

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("toolkit", "datasets", "eval", "models", "sim")  # the project's source folders
ROOT = "root"  # the dataset root inside a case folder; what lies beside it is outside
WORLD = "@WORLD@"  # in file contents: replaced by the absolute path of the case folder
# Written beside every case: valid 8x8 files outside the root, and links to them inside it.
LINKS = {f"{ROOT}/link.jpg": "../outside.jpg", f"{ROOT}/link.png": "../outside.png"}

JsonPath = tuple[Any, ...]  # a path into a JSON document: keys and list indices
Hints = tuple[tuple[tuple[str, ...], st.SearchStrategy[Any]], ...]


# -- values a hostile or careless file holds ---------------------------------------------------

SPECIAL_FLOATS = (
    math.nan,
    math.inf,
    -math.inf,
    1e300,
    -1e300,
    -0.0,
    5e-324,
    1.7976931348623157e308,
)
HUGE_INTS = (10**400, -(10**400), 2**31, 2**32, 2**63, 2**64, -(2**63) - 1, -1, 0, 10**9)
SPECIAL_STRINGS = (
    "",
    " ",
    "0",
    "1",
    "-1",
    "1.5",
    "nan",
    "Infinity",
    "1e400",
    "\x00",
    "a\x00b",
    "\ud800",
    "\udcff",
    "é",
    "../outside.png",
    "/etc/hostname",
    "a" * 300,
    "C:\\x.png",
)
NASTY_PATHS = (
    "../outside.png",
    "../outside.jpg",
    "../../outside.png",
    f"{WORLD}/outside.png",
    "/etc/hostname",
    "link.png",
    "link.jpg",
    "sub/../../outside.png",
    "..\\outside.png",
    "C:\\outside.png",
    "a\x00b.png",
    "\ud800.png",
    "\udcff.png",
    "a" * 300 + ".png",
    "",
    " ",
    ".",
    "..",
    "/",
    "JPEGImages/",
    "~/x.png",
)
NUMBER_TOKENS = (  # text meant to be a number, in kinds of trouble equally likely
    ("nan", "NaN", "inf", "-inf", "Infinity", "1e400", "-1e400", "9" * 400, "1e-400"),
    ("1e300", "1e308", "-1e308", "1.7976931348623157e308", "-" + "9" * 30, "-0.0", "1e9"),
    ("１２", "٣", "²", "½", "١٠", "∞", "Ⅻ"),
    ("1_000", "0x1A", "+.5", "5.", ".", "-", "e5", "1e", "1,5", "", "--1", "0b1"),
)
GARBAGE_LINES = ("", " ", "\t", "#", "x y", "1", "1 2 3", "1;2;3;4", "1;2;3;4;5;6", ";;;;", "\x00")


def nasty_numbers() -> st.SearchStrategy[Any]:
    """Numbers (and number-like strings) that break arithmetic: NaN, ±inf, 1e300, 10**400."""
    return st.one_of(
        st.sampled_from(SPECIAL_FLOATS),
        st.sampled_from(HUGE_INTS),
        st.sampled_from(("1", "-1", "1e400", "nan", "")),
        st.integers(),
        st.floats(),
    )


def nasty_values(original: Any) -> st.SearchStrategy[Any]:
    """A value to put where `original` was: another type, a string for a number, a
    special number, a wrapped or truncated container, a hostile string."""
    options: list[st.SearchStrategy[Any]] = []
    if isinstance(original, (int, float)) and not isinstance(original, bool):
        options.append(st.just(str(original)))  # a string for a number
    if isinstance(original, list) and original:
        options.append(st.integers(0, len(original) - 1).map(lambda n: original[:n]))
    options += [
        st.none(),
        st.booleans(),
        nasty_numbers(),
        st.sampled_from(SPECIAL_STRINGS),
        st.sampled_from(([], {}, [[]], [None])),
        st.just([original]),
        st.just({"value": original}),
        st.text(max_size=10),
    ]
    return st.one_of(options)


def nasty_paths() -> st.SearchStrategy[str]:
    """Data paths that escape the root, name nothing or cannot be encoded."""
    return st.one_of(st.sampled_from(NASTY_PATHS), st.text(max_size=12))


def number_tokens() -> st.SearchStrategy[str]:
    """A text field meant to be a number."""
    return st.one_of(
        *(st.sampled_from(kind) for kind in NUMBER_TOKENS),
        st.one_of(st.floats().map(repr), st.integers().map(str), st.text(max_size=6)),
    )


def garbage_lines() -> st.SearchStrategy[str]:
    """A line of a text annotation file that is not what the format says."""
    separators = st.sampled_from((" ", ";", "\t", ",", "  "))
    joined = st.tuples(separators, st.lists(number_tokens(), max_size=6)).map(
        lambda parts: parts[0].join(parts[1])
    )
    return st.one_of(st.sampled_from(GARBAGE_LINES), joined, st.text(max_size=20))


def base64_blobs(pictures: st.SearchStrategy[bytes]) -> st.SearchStrategy[str]:
    """What an embedded-file field (``imageData``, a mask patch) may hold instead of one."""
    encoded = pictures.map(lambda data: base64.b64encode(data).decode("ascii"))
    return st.one_of(
        encoded,
        encoded.map(lambda text: text[: len(text) // 2]),
        encoded.map(lambda text: "data:image/png;base64," + text),
        st.text(alphabet="ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/="),
        st.text(max_size=10),
    )


# -- pictures ----------------------------------------------------------------------------------

IMAGE_MODES = ("RGB", "L", "P", "1", "LA", "RGBA", "I", "I;16", "F", "CMYK")
IMAGE_FORMATS = ("PNG", "JPEG", "TIFF", "BMP", "GIF")
PICTURE_OPS = (
    "value",
    "cut",
    "garbage",
    "flip",
    "mode",
    "size",
    "format",
    "declared",
    "exif",
    "remove",
)
DECLARED_SIZES = (0, 1, 10_000, 20_000, 65_535, 100_000, 2**31 - 1)


def gradient(width: int, height: int) -> np.ndarray:
    """A deterministic HxWx3 uint8 picture."""
    y, x = np.mgrid[0:height, 0:width]
    return np.stack([x * 255 // max(width - 1, 1), y * 255 // max(height - 1, 1), 0 * x + 90], -1)


def encode_picture(
    pixels: np.ndarray, mode: str, fmt: str, *, orientation: int | None = None
) -> bytes:
    """`pixels` (HxW or HxWx3; uint8, uint16 or float32) as a `mode` image file in `fmt`."""
    array = np.asarray(pixels)
    if array.dtype == np.float32:
        image = Image.fromarray(array, mode="F") if array.ndim == 2 else Image.fromarray(array)
    elif array.dtype == np.uint16:
        image = Image.fromarray(array)
    else:
        image = Image.fromarray(array.astype(np.uint8))
    if image.mode != mode:
        image = image.convert(mode)
    options: dict[str, Any] = {}
    if orientation is not None:
        exif = Image.Exif()
        exif[0x0112] = orientation
        options["exif"] = exif
    buffer = io.BytesIO()
    try:
        image.save(buffer, format=fmt, **options)
    except (OSError, ValueError, KeyError):  # the format cannot hold the mode
        buffer = io.BytesIO()
        image.convert("RGB").save(buffer, format=fmt, **options)
    return buffer.getvalue()


def declare_png_size(data: bytes, width: int, height: int) -> bytes:
    """A PNG whose IHDR claims `width` x `height` (CRC fixed; the pixel data is unchanged)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        return data
    header = b"IHDR" + width.to_bytes(4, "big") + height.to_bytes(4, "big") + data[24:29]
    return data[:12] + header + zlib.crc32(header).to_bytes(4, "big") + data[33:]


# -- specs: what a file of a valid dataset holds, and how it is broken -------------------------


class Spec:
    """One file of a valid dataset; `mutate` draws a broken version (None: the file is gone).
    `weight`: how much likelier than a picture it is to be the file broken."""

    weight: int = 1

    def encode(self) -> bytes:
        raise NotImplementedError

    def mutate(self, draw: st.DrawFn, name: str) -> tuple[bytes | None, list[str]]:
        raise NotImplementedError


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else f"{text[: limit - 5]}...{text[-2:]}"


def mutated_encoding(draw: st.DrawFn, text: str, name: str) -> tuple[bytes, str]:
    """`text` as bytes that are not clean UTF-8 (BOM, a bad byte, UTF-16, cut, NUL)."""
    data = text.encode("utf-8", "surrogatepass")
    kind = draw(st.sampled_from(("bad byte", "bom", "utf-16", "cut", "nul", "latin-1")))
    at = draw(st.integers(0, len(data)))
    if kind == "bad byte":
        data = data[:at] + draw(st.sampled_from((b"\xff", b"\xc3", b"\xed\xa0\x80"))) + data[at:]
    elif kind == "bom":
        data = b"\xef\xbb\xbf" + data
    elif kind == "utf-16":
        data = text.encode("utf-16", "surrogatepass")
    elif kind == "cut":
        data = data[:at]
    elif kind == "nul":
        data = data[:at] + b"\x00" + data[at:]
    else:
        data = text.encode("latin-1", "replace")
    return data, f"{name}: encoding {kind}" + (f" at byte {at}" if kind != "bom" else "")


def json_paths(node: Any, prefix: JsonPath = ()) -> Iterator[JsonPath]:
    """Every path below `node` (depth first)."""
    if isinstance(node, dict):
        children: Any = node.items()
    elif isinstance(node, list):
        children = enumerate(node)
    else:
        return
    for key, child in children:
        yield (*prefix, key)
        yield from json_paths(child, (*prefix, key))


def _matches(path: JsonPath, pattern: tuple[str, ...]) -> bool:
    return len(path) == len(pattern) and all(
        p in ("*", str(k)) for k, p in zip(path, pattern, strict=True)
    )


def render_path(path: JsonPath) -> str:
    """``("shapes", 0, "points")`` → ``shapes[0].points``."""
    text = ""
    for key in path:
        text += f"[{key}]" if isinstance(key, int) else f".{key}" if text else str(key)
    return text or "<document>"


@dataclass(frozen=True)
class Json(Spec):
    """A JSON file; `hints` give, per path pattern (``*`` = any key), values worth trying."""

    document: Any
    hints: Hints = ()
    weight = 3

    def encode(self) -> bytes:
        return json.dumps(self.document, allow_nan=True).encode("utf-8")

    def _pick(self, draw: st.DrawFn, document: Any) -> JsonPath:
        """A path to change: half the time one a hint names (a hint drawn first), else one at
        a depth drawn first (so top-level keys are as likely as the many leaves); () for an
        empty document."""
        paths = list(json_paths(document))
        patterns = [
            pattern for pattern, _ in self.hints if any(_matches(p, pattern) for p in paths)
        ]
        if patterns and draw(st.booleans()):
            pattern = draw(st.sampled_from(patterns))  # each hint as likely as the others
            return draw(st.sampled_from([p for p in paths if _matches(p, pattern)]))
        if not paths:
            return ()
        depth = draw(st.sampled_from(sorted({len(p) for p in paths})))
        return draw(st.sampled_from([p for p in paths if len(p) == depth]))

    def mutate(self, draw: st.DrawFn, name: str) -> tuple[bytes | None, list[str]]:
        document = copy.deepcopy(self.document)
        notes: list[str] = []
        encoding = False
        for _ in range(draw(st.integers(1, 3))):
            op = draw(st.sampled_from(("replace", "delete", "duplicate", "encoding", "remove")))
            if op == "remove":
                return None, [f"{name}: removed"]
            if op == "encoding":
                encoding = True
                continue
            path = self._pick(draw, document)
            if not path:
                op = "replace"
            parent = document
            for key in path[:-1]:
                parent = parent[key]
            if op == "delete" and path:
                del parent[path[-1]]
                notes.append(f"{name}: del {render_path(path)}")
            elif op == "duplicate" and path and isinstance(parent, list):
                parent.insert(path[-1], copy.deepcopy(parent[path[-1]]))
                notes.append(f"{name}: duplicate {render_path(path)}")
            else:
                original = parent[path[-1]] if path else document
                special = [s for pattern, s in self.hints if _matches(path, pattern)]
                value = _fresh(draw(st.one_of(*special, nasty_values(original))))
                if path:
                    parent[path[-1]] = value
                else:
                    document = value
                notes.append(f"{name}: {render_path(path)} := {_short(value)}")
        text = json.dumps(document, allow_nan=True, ensure_ascii=draw(st.booleans()))
        if encoding:
            data, note = mutated_encoding(draw, text, name)
            return data, [*notes, note]
        return text.encode("utf-8", "surrogatepass"), notes


def _fresh(value: Any) -> Any:
    """A copy of a drawn JSON value, so that no later change alters a strategy's constant
    (a JSON round trip: `copy.deepcopy` recurses too deep for the deeply nested values)."""
    if not isinstance(value, (dict, list)):
        return value
    return json.loads(json.dumps(value, allow_nan=True))


def _tokens(line: str) -> list[str]:
    """A line split into fields and the separators between them (kept, odd positions)."""
    return re.split(r"([\s;,]+)", line)


@dataclass(frozen=True)
class Lines(Spec):
    """A text file of lines; `line_hint` / `token_hint` are lines / fields worth trying."""

    lines: tuple[str, ...]
    line_hint: st.SearchStrategy[str] | None = None
    token_hint: st.SearchStrategy[str] | None = None
    weight = 3

    def encode(self) -> bytes:
        return "".join(line + "\n" for line in self.lines).encode("utf-8")

    def mutate(self, draw: st.DrawFn, name: str) -> tuple[bytes | None, list[str]]:
        lines = list(self.lines)
        notes: list[str] = []
        encoding = False
        new_line = garbage_lines()
        if self.line_hint is not None:
            new_line = st.one_of(self.line_hint, new_line)
        new_token = number_tokens() if self.token_hint is None else self.token_hint
        for _ in range(draw(st.integers(1, 3))):
            op = draw(
                st.sampled_from(("token", "replace", "insert", "delete", "encoding", "remove"))
            )
            if op == "remove":
                return None, [f"{name}: removed"]
            if op == "encoding":
                encoding = True
                continue
            if not lines or op == "insert":
                at = draw(st.integers(0, len(lines)))
                lines.insert(at, draw(new_line))
                notes.append(f"{name}: line {at + 1} inserted {_short(lines[at])}")
                continue
            at = draw(st.integers(0, len(lines) - 1))
            if op == "delete":
                del lines[at]
                notes.append(f"{name}: line {at + 1} deleted")
            elif op == "replace":
                lines[at] = draw(new_line)
                notes.append(f"{name}: line {at + 1} := {_short(lines[at])}")
            else:
                tokens = _tokens(lines[at])
                index = 2 * draw(st.integers(0, len(tokens) // 2))
                tokens[index] = draw(new_token)
                lines[at] = "".join(tokens)
                notes.append(f"{name}: line {at + 1} := {_short(lines[at])}")
        text = "".join(line + "\n" for line in lines)
        if encoding:
            data, note = mutated_encoding(draw, text, name)
            return data, [*notes, note]
        return text.encode("utf-8", "surrogatepass"), notes


@dataclass(frozen=True)
class Picture(Spec):
    """An image file: `pixels` (HxW or HxWx3; uint8 / uint16 / float32) saved as `mode`/`fmt`."""

    pixels: np.ndarray
    mode: str = "RGB"
    fmt: str = "PNG"
    orientation: int | None = None

    def encode(self) -> bytes:
        return encode_picture(self.pixels, self.mode, self.fmt, orientation=self.orientation)

    def mutate(self, draw: st.DrawFn, name: str) -> tuple[bytes | None, list[str]]:
        data = self.encode()
        op = draw(st.sampled_from(PICTURE_OPS))
        if op == "remove":
            return None, [f"{name}: removed"]
        if op == "value":
            pixels = self.pixels.copy()
            at = draw(st.integers(0, pixels.size - 1))
            if pixels.dtype == np.float32:
                value: Any = draw(st.sampled_from(SPECIAL_FLOATS))
            else:
                value = draw(st.integers(0, np.iinfo(pixels.dtype).max))
            with np.errstate(over="ignore"):  # 1e308 in a float32 map is meant to overflow
                pixels.flat[at] = value
            data = encode_picture(pixels, self.mode, self.fmt, orientation=self.orientation)
            return data, [f"{name}: value {value!r} at element {at}"]
        if op == "cut":
            at = draw(st.integers(0, len(data) - 1))
            return data[:at], [f"{name}: cut to {at} of {len(data)} bytes"]
        if op == "garbage":
            junk = draw(st.binary(max_size=64))
            return junk, [f"{name}: random bytes {junk!r}"]
        if op == "flip":
            changed = bytearray(data)
            spots = draw(st.lists(st.integers(0, len(data) - 1), min_size=1, max_size=4))
            for spot in spots:
                changed[spot] = draw(st.integers(0, 255))
            return bytes(changed), [f"{name}: bytes {spots} changed"]
        if op == "mode":
            mode = draw(st.sampled_from(IMAGE_MODES))
            return encode_picture(self.pixels, mode, self.fmt), [f"{name}: saved as mode {mode}"]
        if op == "size":
            width, height = draw(st.integers(1, 40)), draw(st.integers(1, 40))
            pixels = np.resize(self.pixels, (height, width, *self.pixels.shape[2:]))
            data = encode_picture(pixels, self.mode, self.fmt)
            return data, [f"{name}: saved as {width}x{height}"]
        if op == "format":
            fmt = draw(st.sampled_from(IMAGE_FORMATS))
            return encode_picture(self.pixels, self.mode, fmt), [f"{name}: saved as {fmt}"]
        if op == "exif":
            orientation = draw(st.integers(0, 9))
            data = encode_picture(self.pixels, self.mode, "JPEG", orientation=orientation)
            return data, [f"{name}: JPEG with EXIF orientation {orientation}"]
        width, height = draw(st.sampled_from(DECLARED_SIZES)), draw(st.sampled_from(DECLARED_SIZES))
        data = declare_png_size(encode_picture(self.pixels, self.mode, "PNG"), width, height)
        return data, [f"{name}: PNG header claims {width}x{height}"]


@st.composite
def broken_pictures(draw: st.DrawFn, picture: Picture) -> bytes:
    """The bytes of `picture`, intact or broken (`Picture.mutate`)."""
    if not draw(st.booleans()):
        return picture.encode()
    data, _ = picture.mutate(draw, "picture")
    return data or b""


# -- cases -------------------------------------------------------------------------------------


@dataclass
class Case:
    """Files of a dataset (paths relative to the case folder), reader options and notes."""

    files: dict[str, bytes]
    options: dict[str, Any] = field(default_factory=dict)
    labels: str | None = None  # a labels file, relative to the case folder
    notes: list[str] = field(default_factory=list)

    def __repr__(self) -> str:
        lines = [f"Case(options={self.options!r}, labels={self.labels!r}"]
        lines += [f"  change: {note}" for note in self.notes or ["none (the valid dataset)"]]
        for name, data in sorted(self.files.items()):
            lines.append(f"  file {name}: {_describe(data)}")
        return "\n".join(lines) + ")"

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:  # hypothesis' pretty printer
        printer.text(repr(self))

    def write(self, folder: Path) -> None:
        """Write the files (``@WORLD@`` replaced by `folder`), the decoys and the links."""
        world = os.fsencode(folder)
        decoys = {
            "outside.jpg": encode_picture(gradient(8, 8), "RGB", "JPEG"),
            "outside.png": encode_picture(np.zeros((8, 8), np.uint8), "L", "PNG"),
        }
        for name, data in {**decoys, **self.files}.items():
            target = folder / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data.replace(WORLD.encode(), world))
        (folder / ROOT).mkdir(exist_ok=True)
        for name, pointee in LINKS.items():
            os.symlink(pointee, folder / name)


def _describe(data: bytes, limit: int = 600) -> str:
    """Text files shown (cut at `limit`), images by size and mode, other bytes by length."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = ""
    if text and "\x00" not in text:
        return _short(text, limit)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a header may claim a decompression bomb
            image = Image.open(io.BytesIO(data))
        return f"<{image.format} {image.width}x{image.height} {image.mode}, {len(data)} B>"
    except Exception:
        return f"<{len(data)} B: {data[:24]!r}...>"


@st.composite
def mutated_case(
    draw: st.DrawFn,
    specs: dict[str, Spec],
    options: dict[str, Any] | None = None,
    labels: str | None = None,
    *,
    broken: int = 2,
) -> Case:
    """A case from `specs` (file name → spec) with up to `broken` of the files broken (text
    files likelier than pictures: `Spec.weight`)."""
    names = sorted(specs)
    count = draw(st.integers(min(1, broken), min(broken, len(names))))
    weighted = st.sampled_from([name for name in names for _ in range(specs[name].weight)])
    targets = draw(st.lists(weighted, min_size=count, max_size=count, unique=True))
    files: dict[str, bytes] = {}
    notes: list[str] = []
    for name in names:
        if name in targets:
            data, changes = specs[name].mutate(draw, name)
            notes += changes
        else:
            data = specs[name].encode()
        if data is not None:
            files[name] = data
    return Case(files, dict(options or {}), labels, notes)


# -- the forked run ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Limits:
    """Per example: address space on top of the parent's, and wall-clock seconds."""

    memory: int = 1 << 30
    seconds: float = 20.0


class FuzzFailure(AssertionError):
    """A forbidden outcome of one example; subclassed per cause (see `failure`)."""


class Insane(AssertionError):
    """A returned value breaks the contract (raised by the checks, in the child)."""


_FAILURES: dict[str, type[FuzzFailure]] = {}


def failure(cause: str, text: str) -> FuzzFailure:
    """A `FuzzFailure` of a class of its own per `cause`, so that hypothesis reports (and
    shrinks) each distinct cause separately."""
    if cause not in _FAILURES:
        _FAILURES[cause] = type(f"FuzzFailure[{cause}]", (FuzzFailure,), {})
    return _FAILURES[cause](f"{cause}\n{text}")


def cause_of(error: BaseException) -> str:
    """``"ValueError at datasets/coco.py:61"``: the type and the last project line it left."""
    if isinstance(error, Insane):
        return f"insane: {str(error).splitlines()[0]}"
    where = "?"
    for frame in traceback.extract_tb(error.__traceback__):
        path = Path(frame.filename)
        if REPO in path.parents and path.relative_to(REPO).parts[0] in PACKAGES:
            where = f"{path.relative_to(REPO)}:{frame.lineno}"
    return f"{type(error).__name__} at {where}"


def address_space() -> int:
    """The current process' virtual memory size in bytes (``/proc/self/statm``)."""
    pages = int(Path("/proc/self/statm").read_text().split()[0])
    return pages * os.sysconf("SC_PAGE_SIZE")


def _limit_memory(limit: int) -> None:
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (limit if hard < 0 else min(limit, hard), hard))


def run_forked(
    function: Callable[[], None], limits: Limits, scratch: Path, *, base: int | None = None
) -> None:
    """Run `function` in a forked child under `limits` (address space: `base`, by default the
    current size, plus `limits.memory`); a `FuzzFailure` for an exception, a hang, a signal
    or a child that dies without reporting. `scratch` holds the stack dump (faulthandler) of
    a crashed or hung child."""
    __tracebackhide__ = True
    dump = scratch / "stack.txt"
    limit = (address_space() if base is None else base) + limits.memory
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        status = 70
        try:
            os.close(read_end)
            with open(dump, "w") as stack:
                faulthandler.enable(stack)
                faulthandler.dump_traceback_later(limits.seconds * 0.8, file=stack)
                _limit_memory(limit)
                try:
                    function()
                    report = None
                except BaseException as error:  # every exception is reported
                    report = (cause_of(error), "".join(traceback.format_exception(error)))
                with os.fdopen(write_end, "wb") as pipe:
                    pipe.write(pickle.dumps(report))
                status = 0
        finally:
            os._exit(status)
    os.close(write_end)
    chunks: list[bytes] = []
    deadline = time.monotonic() + limits.seconds
    hung = False
    with os.fdopen(read_end, "rb", buffering=0) as pipe:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                hung = True
                os.kill(pid, signal.SIGKILL)
                break
            if select.select([pipe], [], [], left)[0]:
                chunk = pipe.read(1 << 16)
                if not chunk:
                    break
                chunks.append(chunk)
    _, status = os.waitpid(pid, 0)
    stack = dump.read_text(errors="replace") if dump.is_file() else ""
    if hung:
        raise failure(f"hang (over {limits.seconds:g} s)", stack)
    if os.WIFSIGNALED(status):
        raise failure(f"killed by {signal.Signals(os.WTERMSIG(status)).name}", stack)
    if os.WEXITSTATUS(status) or not chunks:
        raise failure(f"child exited with status {os.WEXITSTATUS(status)}", stack)
    report = pickle.loads(b"".join(chunks))
    if report is not None:
        raise failure(*report)


def fuzz(
    strategy: st.SearchStrategy[Case],
    check: Callable[[Case, Path], None],
    *,
    settings: Settings,
    workdir: Path,
    limits: Limits = Limits(),
) -> None:
    """Run `check(case, folder)` on `settings.max_examples` cases, each written to a fresh
    folder under `workdir` and checked in a forked child (`run_forked`). The memory limit
    is measured once, here, so that it is the same for every example (and its shrinks)."""
    __tracebackhide__ = True
    base = address_space()

    @settings
    @given(strategy)
    def property_(case: Case) -> None:
        __tracebackhide__ = True
        folder = Path(tempfile.mkdtemp(dir=workdir))
        scratch = Path(tempfile.mkdtemp(dir=workdir))
        try:
            case.write(folder)
            run_forked(lambda: check(case, folder), limits, scratch, base=base)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
            shutil.rmtree(scratch, ignore_errors=True)

    property_()


# -- the reader check --------------------------------------------------------------------------


def insane(condition: bool, what: str, detail: Any = "") -> None:
    if not condition:
        raise Insane(f"{what}\n{detail}")


def _inside(path: Path, root: Path) -> bool:
    resolved, confine = Path(os.path.realpath(path)), Path(os.path.realpath(root))
    return resolved == confine or confine in resolved.parents


def check_sample(sample: Any, root: Path, *, strict: bool = False) -> None:
    """A returned sample is consistent (`Sample.validate`, which may refuse it with a
    `DataError` unless `strict`), its grasps are finite, its arrays fit the image and its
    image file lies inside `root` (symbolic links resolved)."""
    insane(isinstance(sample, Sample), "read() returned no Sample", type(sample))
    refused: tuple[type[Exception], ...] = () if strict else (DataError,)
    try:
        sample.validate()
    except refused:
        return
    height, width = sample.size
    insane(height > 0 and width > 0, "empty image size", sample.size)
    grasp_sets = {"grasps": sample.grasps, "negative_grasps": sample.negative_grasps}
    grasp_sets.update({f"instances[{i}].grasps": s.grasps for i, s in enumerate(sample.instances)})
    for name, grasps in grasp_sets.items():
        insane(
            isinstance(grasps, np.ndarray) and grasps.ndim == 2 and grasps.shape[1] == 5,
            "grasps not (N, 5)",
            f"{name}: {getattr(grasps, 'shape', type(grasps))}",
        )
        insane(bool(np.isfinite(grasps).all()), "non-finite grasps", f"{name} = {grasps!r}")
    if sample.depth is not None:
        insane(sample.depth.dtype == np.float32, "depth not float32", sample.depth.dtype)
    if sample.instance_map is not None:
        insane(sample.instance_map.dtype == np.uint16, "instance_map not uint16")
    insane(all(isinstance(w, DataWarning) for w in sample.warnings), "warning not a DataWarning")
    if sample.image_file is not None:
        insane(_inside(sample.image_file, root), "image file outside the root", sample.image_file)
    encoded = sample.image_data if sample.image_data is not None else sample.image_file
    if sample.image is None and encoded is not None:
        try:
            size = read_image_size(encoded)
            pixels = sample.load_image()
        except refused:
            return
        insane(size == (height, width), "image_size differs from the file", (size, sample.size))
        insane(pixels.shape == (height, width, 3), "decoded image differs", pixels.shape)


def check_reader(
    make: Callable[..., Reader],
    case: Case,
    folder: Path,
    *,
    max_items: int = 4,
    strict: bool = False,
) -> None:
    """The Reader contract on one case: `items`, `class_names` (a `SemgraspError` for the
    whole dataset allowed), then per item `stem` and `read` (a `Sample` or a `DataError`),
    then `dataset_problems`. `strict`: no error allowed at all (a valid dataset)."""
    root = folder / ROOT
    labels = folder / case.labels if case.labels else None
    whole: tuple[type[Exception], ...] = () if strict else (SemgraspError,)
    refused: tuple[type[Exception], ...] = () if strict else (DataError,)
    try:
        reader = make(root, labels=labels, **case.options)
        items = reader.items()
        names = reader.class_names()
    except whole:
        return
    insane(bool(items) or not strict, "no items in a valid dataset")
    insane(isinstance(items, list) and all(isinstance(i, str) for i in items), "items()", items)
    insane(
        isinstance(names, list)
        and names[:1] == [BACKGROUND]
        and all(isinstance(n, str) for n in names),
        "class_names()",
        names,
    )
    stems = []
    for item in items[:max_items]:
        try:
            stems.append(reader.stem(item))
            sample = reader.read(item)
        except refused:
            continue
        check_sample(sample, root, strict=strict)
    try:
        problems = reader.dataset_problems(stems)
    except refused:
        return
    insane(all(isinstance(p, DataWarning) for p in problems), "dataset_problems()", problems)
