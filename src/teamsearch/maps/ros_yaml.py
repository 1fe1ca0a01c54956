"""ROS ``map_server`` maps: a YAML file beside a PGM/PNG image, read and written.

Reading follows nav2's ``map_io`` (``loadMapFromFile``) exactly:

* shade ``s = mean(channels) / 255`` (RGB; in trinary mode an alpha channel is averaged in),
  occupancy ``p = 1 - s`` (``p = s`` when ``negate: 1``);
* ``trinary`` (default): ``p > occupied_thresh`` → 100, ``p < free_thresh`` → 0, else -1;
* ``scale``: a pixel that is not opaque → -1, else as trinary but the band between the
  thresholds becomes ``rint((p - free) / (occupied - free) · 100)``;
* ``raw``: ``v = round(s · 255)``; ``0 ≤ v ≤ 100`` is the value, anything else -1.

Image row 0 is the top of the map; our row 0 is the bottom (row grows with y), so the image
is flipped. ``origin`` is the world pose ``[x, y, yaw]`` of the lower-left pixel; ``yaw`` must
be 0 because teamsearch does not rotate maps.

Reference: ROS ``map_server`` documentation, http://wiki.ros.org/map_server, and
``navigation2/nav2_map_server/src/map_io.cpp``.
"""

from __future__ import annotations

import io
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import yaml
from numpy.typing import NDArray
from PIL import Image, UnidentifiedImageError
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from teamsearch.errors import InputError
from teamsearch.fileio import atomic_write_bytes, read_bytes, read_yaml_mapping
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from teamsearch.validation import input_error_from_validation

MapMode = Literal["trinary", "scale", "raw"]
"""The three ``map_server`` interpretations of pixel values."""

TRINARY_FREE_PIXEL: int = 254
"""Pixel value ``save_map`` writes for a free cell (as ``map_saver`` does)."""
TRINARY_OCCUPIED_PIXEL: int = 0
"""Pixel value ``save_map`` writes for an occupied cell."""
TRINARY_UNKNOWN_PIXEL: int = 205
"""Pixel value ``save_map`` writes for an unknown cell."""
SAVE_FREE_THRESH: float = 0.196
"""``free_thresh`` written for trinary maps (``map_saver``'s value: 205 reads back unknown)."""
SAVE_OCCUPIED_THRESH: float = 0.65
"""``occupied_thresh`` written for trinary maps."""


class RosMapYaml(BaseModel):
    """The keys of a ``map_server`` YAML file (unknown keys are an error).

    Attributes:
        image: image path, relative to the YAML file's folder unless absolute.
        resolution: metres per pixel (> 0).
        origin: ``[x_m, y_m, yaw_rad]`` of the lower-left pixel; yaw must be 0.
        negate: 1 (or true) swaps the meaning of black and white.
        occupied_thresh: occupancy probability above which a pixel is occupied, in [0, 1].
        free_thresh: occupancy probability below which a pixel is free, in [0, 1],
            ``< occupied_thresh``.
        mode: ``trinary`` (default), ``scale`` or ``raw``.
    """

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    image: str = Field(min_length=1)
    resolution: float = Field(gt=0, allow_inf_nan=False)
    origin: list[float] = Field(min_length=3, max_length=3)
    negate: int | bool = 0
    occupied_thresh: float = Field(default=SAVE_OCCUPIED_THRESH, allow_inf_nan=False)
    free_thresh: float = Field(default=SAVE_FREE_THRESH, allow_inf_nan=False)
    mode: MapMode = "trinary"


@dataclass(frozen=True)
class RosMapMetadata:
    """A validated ``map_server`` YAML with its image resolved to a path.

    Attributes:
        yaml_path: the YAML file.
        image_path: the image, resolved against the YAML's folder.
        resolution_m: metres per pixel.
        origin_x_m: world x of the lower-left pixel's lower-left corner.
        origin_y_m: world y of that corner.
        negate: whether black means free.
        occupied_thresh: see :class:`RosMapYaml`.
        free_thresh: see :class:`RosMapYaml`.
        mode: ``trinary``, ``scale`` or ``raw``.
    """

    yaml_path: Path
    image_path: Path
    resolution_m: float
    origin_x_m: float
    origin_y_m: float
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: MapMode


def read_ros_metadata(yaml_path: str | Path) -> RosMapMetadata:
    """Parse and check a ``map_server`` YAML file without reading its image.

    Raises:
        InputError: unreadable file, bad YAML, unknown key, wrong type, resolution ≤ 0,
            thresholds outside [0, 1] or ``free_thresh ≥ occupied_thresh``, yaw ≠ 0.
    """
    path = Path(yaml_path)
    doc = read_yaml_mapping(path)
    try:
        spec = RosMapYaml.model_validate(doc)
    except ValidationError as exc:
        raise input_error_from_validation(str(path), exc) from exc
    src = str(path)
    if spec.negate not in (0, 1):
        raise InputError(src, f"must be 0 or 1, got {spec.negate!r}", key="negate")
    for key in ("free_thresh", "occupied_thresh"):
        value = getattr(spec, key)
        if not 0.0 <= value <= 1.0:
            raise InputError(src, f"must lie in [0, 1], got {value}", key=key)
    if spec.free_thresh >= spec.occupied_thresh:
        raise InputError(
            src,
            f"must be < occupied_thresh ({spec.occupied_thresh}), got {spec.free_thresh}",
            key="free_thresh",
        )
    x, y, yaw = spec.origin
    if not all(math.isfinite(v) for v in spec.origin):
        raise InputError(src, f"must be finite, got {list(spec.origin)}", key="origin")
    if yaw != 0.0:
        raise InputError(
            src, f"yaw must be 0 (teamsearch does not rotate maps), got {yaw}", key="origin[2]"
        )
    image = Path(spec.image)
    image_path = image if image.is_absolute() else path.parent / image
    return RosMapMetadata(
        yaml_path=path,
        image_path=image_path,
        resolution_m=float(spec.resolution),
        origin_x_m=float(x),
        origin_y_m=float(y),
        negate=bool(spec.negate),
        occupied_thresh=float(spec.occupied_thresh),
        free_thresh=float(spec.free_thresh),
        mode=spec.mode,
    )


def load_ros_map(yaml_path: str | Path) -> OccupancyMap:
    """Read a ``map_server`` map (YAML + image) into an :class:`OccupancyMap`.

    Args:
        yaml_path: the YAML file; its ``image`` is read relative to the YAML's folder.

    Returns:
        The map, ``occupancy[row, col]`` with row 0 at ``origin`` y (the image's BOTTOM row).

    Raises:
        InputError: see :func:`read_ros_metadata`; also a missing, unreadable or zero-size
            image, an unsupported pixel format, or a map without a single free cell.
    """
    meta = read_ros_metadata(yaml_path)
    img = open_image(meta.image_path, source=str(meta.yaml_path))
    occ = decode_occupancy(
        img,
        mode=meta.mode,
        negate=meta.negate,
        occupied_thresh=meta.occupied_thresh,
        free_thresh=meta.free_thresh,
    )
    rows, cols = occ.shape
    frame = Frame(meta.origin_x_m, meta.origin_y_m, meta.resolution_m, rows, cols)
    grid = OccupancyMap(frame, np.flipud(occ), source=str(meta.yaml_path))
    check_has_free_cell(grid, str(meta.yaml_path))
    return grid


def check_has_free_cell(grid: OccupancyMap, source: str) -> None:
    """Raise :class:`InputError` when ``grid`` has no passable cell (empty or all occupied)."""
    if not grid.passable().any():
        n_occ = int(grid.occupied_mask.sum())
        what = "every cell is occupied" if n_occ == grid.frame.size else "no cell is free"
        raise InputError(source, f"map has no free cell ({what}; {grid.frame.size} cells)")


# ---------------------------------------------------------------------------- image decoding
def open_image(image_path: Path, *, source: str) -> Image.Image:
    """Open and decode an image, normalised to one of the modes ``L``, ``LA``, ``RGB``,
    ``RGBA`` or 16-bit grey ``I``/``I;16``.

    Raises:
        InputError: naming ``source`` (the YAML, or the image itself), key ``image``, when
            the image is missing, cannot be decoded, has zero size or an unsupported format.
    """
    where = f"image {str(image_path)!r}"
    if not image_path.exists():
        raise InputError(source, f"{where} does not exist", key="image")
    data = read_bytes(image_path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            img: Image.Image = Image.open(io.BytesIO(data))
            img.load()
    except UnidentifiedImageError as exc:
        reason = f"{where} is not in an image format pillow reads, or has zero size"
        raise InputError(source, reason, key="image") from exc
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombWarning) as exc:
        raise InputError(source, f"{where} cannot be decoded: {exc}", key="image") from exc
    if img.width == 0 or img.height == 0:
        raise InputError(source, f"{where} has zero size {img.size}", key="image")
    conversions = {
        "1": "L",
        "P": "RGBA" if "transparency" in img.info else "RGB",
        "PA": "RGBA",
        "La": "LA",
        "RGBa": "RGBA",
        "CMYK": "RGB",
        "YCbCr": "RGB",
        "LAB": "RGB",
        "HSV": "RGB",
    }
    if img.mode in conversions:
        img = img.convert(conversions[img.mode])
    if img.mode not in ("L", "LA", "RGB", "RGBA", "I;16", "I;16B", "I;16L", "I"):
        raise InputError(source, f"{where} has unsupported pixel format {img.mode!r}", key="image")
    return img


def decode_occupancy(
    img: Image.Image,
    *,
    mode: MapMode,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
) -> NDArray[np.int8]:
    """Occupancy values of an image opened by :func:`open_image`, in image row order.

    8-bit grey images go through a 256-entry lookup table of :func:`occupancy_from_channels`;
    other images through it directly (16-bit grey is scaled by 1/65535).
    """

    def rule(channels: NDArray[np.float64], alpha: NDArray[np.float64] | None) -> NDArray[np.int8]:
        return occupancy_from_channels(
            channels,
            alpha,
            mode=mode,
            negate=negate,
            occupied_thresh=occupied_thresh,
            free_thresh=free_thresh,
        )

    if img.mode == "L":
        lut = rule(np.arange(256, dtype=np.float64)[None, :, None] / 255.0, None)[0]
        occ: NDArray[np.int8] = lut[np.asarray(img, dtype=np.uint8)]
        return occ
    if img.mode.startswith("I"):
        return rule((np.asarray(img, dtype=np.float64) / 65535.0)[:, :, None], None)
    arr = np.asarray(img, dtype=np.float64) / 255.0
    if img.mode in ("LA", "RGBA"):
        return rule(arr[:, :, :-1], arr[:, :, -1])
    return rule(arr, None)


def occupancy_from_channels(
    channels: NDArray[np.float64],
    alpha: NDArray[np.float64] | None,
    *,
    mode: MapMode,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
) -> NDArray[np.int8]:
    """The map_server pixel rule (module docstring), vectorised; rows stay in image order.

    >>> ch = np.array([[[254], [0], [205]]]) / 255.0
    >>> occupancy_from_channels(ch, None, mode="trinary", negate=False,
    ...                         occupied_thresh=0.65, free_thresh=0.196).tolist()
    [[0, 100, -1]]
    """
    n = channels.shape[2]
    # nav2 averages R, G, B (a grey image counts its one channel three times: same mean).
    total = channels.sum(axis=2) * (3.0 / n)
    count = 3.0
    if mode == "trinary" and alpha is not None:
        total = total + alpha
        count = 4.0
    shade = total / count
    occ = shade if negate else 1.0 - shade
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        value = np.floor(shade * 255.0 + 0.5)
        ok = (value >= 0) & (value <= 100)
        out[ok] = value[ok].astype(np.int8)
        return out
    occupied = occ > occupied_thresh
    free = occ < free_thresh
    if mode == "scale":
        band = ~occupied & ~free
        ratio = (occ[band] - free_thresh) / (occupied_thresh - free_thresh) * 100.0
        out[band] = np.rint(ratio).astype(np.int8)
    out[occupied] = OCCUPIED
    out[free] = FREE
    if mode == "scale" and alpha is not None:
        out[alpha < 1.0] = UNKNOWN
    return out


# ---------------------------------------------------------------------------- writing
def _scale_pixel_table() -> NDArray[np.uint8]:
    """For each value 0..100, a grey pixel that ``scale`` mode with thresholds (0, 1) reads
    back as that value (``rint((1 - px/255)·100) = value``)."""
    px = np.arange(256, dtype=np.float64)
    decoded = np.rint((1.0 - px / 255.0) * 100.0).astype(np.int64)
    table = np.zeros(101, dtype=np.uint8)
    for value in range(101):  # 101 table entries, built once at import
        hits = np.flatnonzero(decoded == value)
        table[value] = hits[len(hits) // 2]
    return table


_SCALE_PIXEL = _scale_pixel_table()


def save_map(grid: OccupancyMap, yaml_path: str | Path, *, mode: MapMode | None = None) -> Path:
    """Write ``grid`` as a ``map_server`` YAML and image that :func:`load_ros_map` reads back
    identically (frame and every value).

    * ``trinary`` (the default when every value is -1, 0 or 100): a PGM with free → 254,
      occupied → 0, unknown → 205, ``free_thresh 0.196``, ``occupied_thresh 0.65``. Values
      1..99, if any, are written as free below 50 and occupied from 50 (lossy).
    * ``scale`` (the default when values 1..99 occur): a grey+alpha PNG, thresholds (0, 1),
      unknown transparent; exact for every value.
    * ``raw``: a PGM holding the values 0..100 themselves, unknown 255; exact.

    The image goes next to the YAML as ``<yaml stem>.pgm`` (or ``.png``), written first; each
    file is written to a temporary file in the same folder and then renamed, so an
    interrupted save never leaves a half-written file.

    Args:
        grid: the map to save.
        yaml_path: the YAML file to write.
        mode: force a mode; default chosen from the values as above.

    Returns:
        The path of the image written.
    """
    path = Path(yaml_path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise ValueError(f"yaml_path must end in .yaml or .yml, got {path}")
    occ = np.flipud(np.asarray(grid.occupancy)).astype(np.int16)  # image row 0 = top
    if mode is None:
        mode = "trinary" if np.isin(occ, (UNKNOWN, FREE, OCCUPIED)).all() else "scale"
    free_thresh, occupied_thresh = SAVE_FREE_THRESH, SAVE_OCCUPIED_THRESH
    if mode == "trinary":
        pixels = np.full(occ.shape, TRINARY_UNKNOWN_PIXEL, dtype=np.uint8)
        pixels[(occ >= 0) & (occ < 50)] = TRINARY_FREE_PIXEL
        pixels[occ >= 50] = TRINARY_OCCUPIED_PIXEL
        image = Image.fromarray(pixels, mode="L")
        suffix, fmt = ".pgm", "PPM"
    elif mode == "raw":
        pixels = np.where(occ < 0, 255, occ).astype(np.uint8)
        image = Image.fromarray(pixels, mode="L")
        suffix, fmt = ".pgm", "PPM"
    elif mode == "scale":
        grey = _SCALE_PIXEL[np.clip(occ, 0, 100)]
        alpha = np.where(occ < 0, 0, 255).astype(np.uint8)
        image = Image.fromarray(np.stack([grey, alpha], axis=2), mode="LA")
        suffix, fmt = ".png", "PNG"
        free_thresh, occupied_thresh = 0.0, 1.0
    else:
        raise ValueError(f"mode must be 'trinary', 'scale' or 'raw', got {mode!r}")
    image_path = path.with_suffix(suffix)
    buf = io.BytesIO()
    image.save(buf, format=fmt)
    frame = grid.frame
    doc = {
        "image": image_path.name,
        "mode": mode,
        "resolution": frame.resolution_m,
        "origin": [frame.origin_x_m, frame.origin_y_m, 0.0],
        "negate": 0,
        "occupied_thresh": occupied_thresh,
        "free_thresh": free_thresh,
    }
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
    atomic_write_bytes(image_path, buf.getvalue())
    atomic_write_bytes(path, text.encode("utf-8"))
    return image_path
