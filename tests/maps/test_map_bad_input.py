"""Every bad map file gives one InputError naming the file, the key and the reason, and
writes nothing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from teamsearch.errors import InputError
from teamsearch.maps import load_map

GOOD_ROS = {
    "image": "m.pgm",
    "resolution": "0.05",
    "origin": "[0.0, 0.0, 0.0]",
    "negate": "0",
    "occupied_thresh": "0.65",
    "free_thresh": "0.196",
}
GOOD_WORLD = (
    "resolution_m: 0.5\n"
    "boundary: {x_min_m: 0, y_min_m: 0, x_max_m: 4, y_max_m: 4}\n"
    "obstacles:\n  - {x_min_m: 1, y_min_m: 1, x_max_m: 2, y_max_m: 2}\n"
)


def ros_yaml(**changes: str | None) -> str:
    keys = {**GOOD_ROS, **changes}
    return "".join(f"{k}: {v}\n" for k, v in keys.items() if v is not None)


def write_pgm(path: Path, pixels: np.ndarray) -> None:
    Image.fromarray(pixels.astype(np.uint8)).save(path)


FREE_IMAGE = np.array([[254, 0], [254, 205]])

# (case id, yaml text, image pixels or raw image bytes or None, expected key, reason fragment)
ROS_CASES: list[tuple[str, str, object, str | None, str]] = [
    ("yaml-does-not-parse", "image: [m.pgm\nresolution: 0.05\n", FREE_IMAGE, None, "parse"),
    ("yaml-not-a-mapping", "- image\n- m.pgm\n", FREE_IMAGE, None, "mapping"),
    ("unknown-key", ros_yaml(colour="red"), FREE_IMAGE, "colour", "unknown key"),
    ("missing-key", ros_yaml(resolution=None), FREE_IMAGE, "resolution", "missing"),
    ("resolution-wrong-type", ros_yaml(resolution="fast"), FREE_IMAGE, "resolution", "number"),
    ("resolution-zero", ros_yaml(resolution="0"), FREE_IMAGE, "resolution", "greater than 0"),
    ("resolution-negative", ros_yaml(resolution="-0.1"), FREE_IMAGE, "resolution", "greater"),
    ("origin-two-values", ros_yaml(origin="[0, 0]"), FREE_IMAGE, "origin", "3"),
    ("origin-yaw", ros_yaml(origin="[0, 0, 0.5]"), FREE_IMAGE, "origin[2]", "yaw must be 0"),
    ("negate-two", ros_yaml(negate="2"), FREE_IMAGE, "negate", "0 or 1"),
    ("thresholds-reversed", ros_yaml(free_thresh="0.7"), FREE_IMAGE, "free_thresh", "<"),
    ("thresholds-equal", ros_yaml(free_thresh="0.65"), FREE_IMAGE, "free_thresh", "<"),
    (
        "threshold-above-one",
        ros_yaml(occupied_thresh="1.5"),
        FREE_IMAGE,
        "occupied_thresh",
        "[0, 1]",
    ),
    ("threshold-below-zero", ros_yaml(free_thresh="-0.1"), FREE_IMAGE, "free_thresh", "[0, 1]"),
    ("unknown-mode", ros_yaml(mode="fancy"), FREE_IMAGE, "mode", "trinary"),
    ("image-missing", ros_yaml(image="gone.pgm"), FREE_IMAGE, "image", "does not exist"),
    ("image-garbage", ros_yaml(), b"this is not an image", "image", "not in an image format"),
    ("image-truncated", ros_yaml(), b"P5\n4 4\n255\n\x00\x00", "image", "cannot be decoded"),
    ("image-not-a-string", ros_yaml(image="5"), FREE_IMAGE, "image", "string"),
    ("image-zero-size", ros_yaml(), b"P5\n0 0\n255\n", "image", "zero size"),
    ("all-unknown", ros_yaml(), np.full((3, 3), 205), None, "no free cell"),
    ("all-occupied", ros_yaml(), np.zeros((3, 3)), None, "every cell is occupied"),
]


@pytest.mark.parametrize(
    ("text", "image", "key", "reason"), [c[1:] for c in ROS_CASES], ids=[c[0] for c in ROS_CASES]
)
def test_bad_ros_map(
    tmp_path: Path, text: str, image: object, key: str | None, reason: str
) -> None:
    yaml_path = tmp_path / "m.yaml"
    yaml_path.write_text(text)
    if isinstance(image, bytes):
        (tmp_path / "m.pgm").write_bytes(image)
    else:
        write_pgm(tmp_path / "m.pgm", np.asarray(image))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(InputError) as err:
        load_map(yaml_path)
    e = err.value
    assert str(yaml_path) in str(e)
    assert e.key == key
    assert reason in e.reason
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


WORLD_CASES: list[tuple[str, str, str | None, str]] = [
    ("unknown-key", GOOD_WORLD + "colour: red\n", "colour", "unknown key"),
    (
        "obstacle-unknown-key",
        GOOD_WORLD + "  - {x_min_m: 1, y_min_m: 1, x_max_m: 2, y_max: 2}\n",
        "obstacles[1].y_max",
        "unknown key",
    ),
    (
        "wrong-type",
        GOOD_WORLD.replace("x_max_m: 4,", "x_max_m: four,"),
        "boundary.x_max_m",
        "number",
    ),
    (
        "bool-is-not-a-number",
        GOOD_WORLD.replace("x_max_m: 4,", "x_max_m: true,"),
        "boundary.x_max_m",
        "number",
    ),
    (
        "resolution-zero",
        GOOD_WORLD.replace("resolution_m: 0.5", "resolution_m: 0"),
        "resolution_m",
        "greater than 0",
    ),
    (
        "inverted-obstacle",
        GOOD_WORLD.replace("x_max_m: 2,", "x_max_m: 0.5,"),
        "obstacles[0]",
        "must be >",
    ),
    (
        "not-whole-cells",
        GOOD_WORLD.replace("resolution_m: 0.5", "resolution_m: 0.3"),
        "resolution_m",
        "whole number",
    ),
    (
        "all-occupied",
        GOOD_WORLD + "  - {x_min_m: -1, y_min_m: -1, x_max_m: 5, y_max_m: 5}\n",
        None,
        "no free cell",
    ),
    ("boundary-missing", "resolution_m: 0.5\n", "boundary", "missing"),
    (
        "obstacles-not-a-list",
        GOOD_WORLD.split("obstacles")[0] + "obstacles: {a: 1}\n",
        None,
        "list of rectangles",
    ),
    ("empty-file", "", None, "empty"),
]


@pytest.mark.parametrize(
    ("text", "key", "reason"), [c[1:] for c in WORLD_CASES], ids=[c[0] for c in WORLD_CASES]
)
def test_bad_world(tmp_path: Path, text: str, key: str | None, reason: str) -> None:
    path = tmp_path / "world.yml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        load_map(path)
    assert str(path) in str(err.value)
    assert err.value.key == key
    assert reason in err.value.reason
    assert list(tmp_path.iterdir()) == [path]


def test_missing_and_unreadable_files(tmp_path: Path) -> None:
    for name in ("nothing.yaml", "nothing.map", "nothing.png"):
        with pytest.raises(InputError, match="does not exist") as err:
            load_map(tmp_path / name, resolution_m=1.0)
        assert str(tmp_path / name) in str(err.value)
    folder = tmp_path / "dir.yaml"
    folder.mkdir()
    with pytest.raises(InputError, match="not a regular file"):
        load_map(folder)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"image: caf\xe9.pgm\n")
    with pytest.raises(InputError, match="UTF-8"):
        load_map(latin)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan")])
def test_bad_resolution_argument(bad: float) -> None:
    with pytest.raises(InputError) as err:
        load_map("builtin:paper-13m", resolution_m=bad)
    assert err.value.key == "resolution_m" and "builtin:paper-13m" in str(err.value)


def test_plain_image_without_resolution(tmp_path: Path) -> None:
    p = tmp_path / "plain.png"
    write_pgm(p, FREE_IMAGE)
    with pytest.raises(InputError) as err:
        load_map(p)
    assert err.value.key == "resolution_m" and str(p) in str(err.value)


def test_image_of_padding_only(tmp_path: Path) -> None:
    p = tmp_path / "blank.png"
    write_pgm(p, np.full((4, 4), 128))
    with pytest.raises(InputError, match="padding") as err:
        load_map(p, resolution_m=0.01)
    assert str(p) in str(err.value)
