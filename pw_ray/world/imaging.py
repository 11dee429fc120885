"""Image encoding with Pillow (PNG for lossless evidence, JPEG for compact transport)."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image


def encode_png(rgb: np.ndarray, compress_level: int = 1) -> bytes:
    """Encode an (H, W, 3) uint8 image as PNG; level 1 trades a little size for speed."""
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb)).save(buf, format="PNG", compress_level=compress_level)
    return buf.getvalue()


def encode_jpeg(rgb: np.ndarray, quality: int = 90) -> bytes:
    """Encode an (H, W, 3) uint8 image as JPEG."""
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb)).save(buf, format="JPEG", quality=quality)
    return buf.getvalue()


def encode_thumbnail(rgb: np.ndarray, max_side: int, quality: int = 80) -> bytes:
    """A JPEG no larger than ``max_side`` pixels on its longer side (never enlarged).

    Its Huffman tables are optimized for the image (``optimize``): the same pixels in 13-19% fewer
    bytes at the sizes a report keeps (96 and 240 pixels), for a pass over a small image.
    """
    img = Image.fromarray(np.ascontiguousarray(rgb))
    img.thumbnail((max_side, max_side))
    buf = io.BytesIO()
    img.save(buf, format="JPEG", quality=quality, optimize=True)
    return buf.getvalue()


def decode_image(data: bytes) -> np.ndarray:
    """Decode PNG or JPEG bytes into an (H, W, 3) uint8 array."""
    with Image.open(io.BytesIO(data)) as img:
        return np.asarray(img.convert("RGB"))
