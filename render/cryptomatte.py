"""Cryptomatte (Psyop's specification 1.1): per pixel, the bubbles it shows, ranked by coverage.

Each bubble is named ``bubble_<id>``; its id is the name's 32-bit MurmurHash3 (seed 0) as a
float32, bit for bit, with the exponent clamped to [1, 254] so that no id is a NaN, an inf or a
denormal (``uint32_to_float32``). The layers ``CryptoObject00``, ``CryptoObject01``, ... each
hold two ranks as (id, coverage, id, coverage) in R, G, B, A, highest coverage first; the
header names the layer, the hash, the conversion and, as a JSON manifest, every bubble's name
and hexadecimal id, under ``cryptomatte/<key>/``, the key the first 7 hexadecimal digits of the
layer name's own hash. A pixel with no bubble has id 0 and coverage 0 in every rank.
"""

from __future__ import annotations

import json

import mmh3
import numpy as np

__all__ = ["LAYER", "bubble_name", "header", "id_float", "layers", "ranked"]

#: the Cryptomatte type's name (its layers are ``CryptoObject00`` ...)
LAYER = "CryptoObject"


def bubble_name(bubble_id: int) -> str:
    """The name a bubble is picked by in the compositor."""
    return f"bubble_{int(bubble_id)}"


def id_float(name: str) -> np.float32:
    """The Cryptomatte id of `name`: its MurmurHash3_32 as float32 bits, exponent clamped."""
    bits = mmh3.hash(name, 0, signed=False)
    exponent = min(max((bits >> 23) & 0xFF, 1), 254)
    bits = (bits & 0x807FFFFF) | (exponent << 23)
    return np.array([bits], dtype=np.uint32).view(np.float32)[0]


def _hex(value: np.float32) -> str:
    return f"{int(np.array([value], dtype=np.float32).view(np.uint32)[0]):08x}"


def ranked(slots: np.ndarray, coverages: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """The `count` slots of highest coverage per pixel, equal slots' coverages summed.

    Parameters
    ----------
    slots : (n, k) int
        Candidate slots per pixel (0: none), in any order, a slot possibly more than once
        (as several sub-frame states give them).
    coverages : (n, k) float
        Each candidate's coverage.
    count : int

    Returns
    -------
    slots, coverages : (n, count) int, (n, count) float32
        Highest coverage first; slot 0 with coverage 0 where a pixel has fewer.
    """
    slots = np.asarray(slots, dtype=np.int64)
    coverages = np.where(slots > 0, np.asarray(coverages, dtype=np.float64), 0.0)
    order = np.argsort(slots, axis=1, kind="stable")
    slots = np.take_along_axis(slots, order, axis=1)
    coverages = np.take_along_axis(coverages, order, axis=1)
    # sorted, equal slots are neighbours: each run's total moves to its last member
    for column in range(1, slots.shape[1]):
        same = slots[:, column] == slots[:, column - 1]
        coverages[same, column] += coverages[same, column - 1]
        coverages[same, column - 1] = 0.0
    order = np.argsort(-coverages, axis=1, kind="stable")[:, :count]
    slots = np.take_along_axis(slots, order, axis=1)
    coverages = np.take_along_axis(coverages, order, axis=1)
    slots[coverages <= 0] = 0
    if slots.shape[1] < count:
        pad = ((0, 0), (0, count - slots.shape[1]))
        slots, coverages = np.pad(slots, pad), np.pad(coverages, pad)
    return slots, coverages.astype(np.float32)


def layers(slots: np.ndarray, coverages: np.ndarray, bubble_ids: np.ndarray) -> dict:
    """The Cryptomatte channels of ranked (h, w, k) `slots` (the row of `bubble_ids` + 1,
    0: none) and their `coverages`: channel name to (h, w) float32."""
    ids = np.array([0.0, *(id_float(bubble_name(i)) for i in bubble_ids)], dtype=np.float32)
    channels = {}
    # two ranks a layer, as (id, coverage, id, coverage)
    for rank in range(slots.shape[-1]):
        layer = f"{LAYER}{rank // 2:02d}"
        first = "RG" if rank % 2 == 0 else "BA"
        channels[f"{layer}.{first[0]}"] = ids[slots[..., rank]]
        channels[f"{layer}.{first[1]}"] = coverages[..., rank].astype(np.float32)
    return channels


def header(bubble_ids: np.ndarray) -> dict[str, str]:
    """The header attributes that name the layer and list every bubble of `bubble_ids`."""
    key = _hex(id_float(LAYER))[:7]
    names = [bubble_name(i) for i in bubble_ids]
    manifest = {name: _hex(id_float(name)) for name in names}
    return {
        f"cryptomatte/{key}/name": LAYER,
        f"cryptomatte/{key}/hash": "MurmurHash3_32",
        f"cryptomatte/{key}/conversion": "uint32_to_float32",
        f"cryptomatte/{key}/manifest": json.dumps(manifest, sort_keys=True),
    }
