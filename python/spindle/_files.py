"""Result files: CSV (as `spindle simulate --out`) and the MAT v4 result layout that
OpenModelica and Dymola write ("binTrans": `Aclass`, `name`, `description`, `dataInfo`,
`data_1`, `data_2`), so that their plotting tools and DyMat-style readers open Spindle
results. `read_result` reads both back."""

from __future__ import annotations

import csv
import math
import os
import struct
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

# MAT v4 type codes: 1000·M + 100·O + 10·P + T, little-endian (M = 0); P = 0 double,
# 2 int32, 5 uint8; T = 0 numeric, 1 text.
_DOUBLE, _INT32, _TEXT = 0, 20, 51
_DTYPES = {0: "<f8", 1: "<f4", 2: "<i4", 3: "<i2", 4: "<u2", 5: "<u1"}


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _matrix(name: str, values: np.ndarray, type_code: int) -> bytes:
    """One MAT v4 matrix; `values` is rows x columns, written column-major."""
    rows, cols = values.shape
    dtype = _DTYPES[(type_code // 10) % 10]
    header = struct.pack("<5i", type_code, rows, cols, 0, len(name) + 1)
    body = np.asarray(values, dtype=dtype).tobytes(order="F")
    return header + name.encode("ascii") + b"\0" + body


def _text(name: str, strings: List[str], transposed: bool) -> bytes:
    """Strings as a char matrix: one per row, or (binTrans) one per column."""
    width = max([len(s.encode("utf-8")) for s in strings] + [1])
    m = np.zeros((len(strings), width), dtype=np.uint8)
    for i, s in enumerate(strings):
        b = s.encode("utf-8")
        m[i, : len(b)] = np.frombuffer(b, dtype=np.uint8)
        m[i, len(b):] = ord(" ")
    return _matrix(name, m.T if transposed else m, _TEXT)


def write_mat(path, time: np.ndarray, columns: Dict[str, np.ndarray],
              descriptions: Dict[str, str]) -> None:
    names = ["time"] + list(columns)
    info = np.zeros((4, len(names)), dtype=np.int32)
    info[:, 0] = [0, 1, 0, -1]  # the abscissa
    for k in range(1, len(names)):
        info[:, k] = [2, k + 1, 0, -1]  # column k + 1 of data_2, interpolated linearly
    data2 = np.vstack([np.asarray(time, dtype=float)] + [np.asarray(c, dtype=float) for c in columns.values()])
    data1 = np.array([[time[0], time[-1]]]) if len(time) else np.zeros((1, 2))
    parts = [
        _text("Aclass", ["Atrajectory", "1.1", "", "binTrans"], transposed=False),
        _text("name", names, transposed=True),
        _text("description", ["Time in [s]"] + [descriptions.get(n, "") for n in columns], transposed=True),
        _matrix("dataInfo", info, _INT32),
        _matrix("data_1", data1.T, _DOUBLE),
        _matrix("data_2", data2, _DOUBLE),
    ]
    _atomic_write(Path(path), b"".join(parts))


def write_csv(path, time: np.ndarray, columns: Dict[str, np.ndarray]) -> None:
    """The CSV of `spindle simulate --out`: shortest round-trip numbers."""
    lines = [",".join(["time"] + list(columns))]
    cols = list(columns.values())
    for i, t in enumerate(time):
        lines.append(",".join([_num(_table_time(t))] + [_num(c[i]) for c in cols]))
    _atomic_write(Path(path), ("\n".join(lines) + "\n").encode())


def _table_time(t: float) -> float:
    """A row's time as `spindle simulate --out` writes it: an output time within two units
    in the last place of its 15-significant-digit decimal is that decimal
    (9 × 0.001 = 0.009000000000000001 is written 0.009); event instants keep every digit."""
    t = float(t)
    if t == 0.0 or not math.isfinite(t):
        return t
    decimal = float(f"{t:.14e}")
    return decimal if abs(decimal - t) <= 2.0 * math.ulp(t) else t


def _num(x: float) -> str:
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def _read_matrices(data: bytes) -> Dict[str, np.ndarray]:
    out, pos = {}, 0
    while pos + 20 <= len(data):
        type_code, rows, cols, imagf, namlen = struct.unpack_from("<5i", data, pos)
        pos += 20
        if type_code // 1000 != 0 or imagf or rows < 0 or cols < 0 or namlen <= 0:
            raise ValueError(f"not a little-endian real MAT v4 matrix at byte {pos - 20}")
        name = data[pos : pos + namlen].split(b"\0")[0].decode("ascii", "replace")
        pos += namlen
        dtype = np.dtype(_DTYPES.get((type_code // 10) % 10, "<f8"))
        n = rows * cols * dtype.itemsize
        if pos + n > len(data):
            raise ValueError(f"matrix {name} is cut short")
        out[name] = np.frombuffer(data, dtype=dtype, count=rows * cols, offset=pos).reshape((rows, cols), order="F")
        pos += n
    return out


def _strings(m: np.ndarray, transposed: bool) -> List[str]:
    rows = m.T if transposed else m
    return [bytes(r.astype(np.uint8)).decode("utf-8", "replace").rstrip(" \0") for r in rows]


def read_mat(path) -> Tuple[List[str], np.ndarray, List[np.ndarray]]:
    m = _read_matrices(Path(path).read_bytes())
    for key in ("Aclass", "name", "dataInfo"):
        if key not in m:
            raise ValueError(f"{path}: no {key} matrix: not a result file of the Modelica tools' layout")
    trans = _strings(m["Aclass"], False)[3:4] == ["binTrans"]
    names = _strings(m["name"], trans)
    info = m["dataInfo"] if trans else m["dataInfo"].T
    blocks = {k: (m[f"data_{k}"] if trans else m[f"data_{k}"].T) for k in (1, 2) if f"data_{k}" in m}
    time = blocks[2][0] if 2 in blocks else blocks[1][0]
    columns = []
    for k, name in enumerate(names[1:], start=1):
        block, col = int(info[0, k]), int(info[1, k])
        row = blocks[block][abs(col) - 1] * np.sign(col)
        columns.append(np.full(len(time), row[0]) if block == 1 else row)
    return names[1:], time, columns


def read_csv(path) -> Tuple[List[str], np.ndarray, List[np.ndarray]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows or not rows[0] or rows[0][0] != "time":
        raise ValueError(f"{path}: the first column must be `time`")
    table = np.array([[float(x) for x in r] for r in rows[1:]]).reshape(len(rows) - 1, len(rows[0]))
    return rows[0][1:], table[:, 0].copy(), [table[:, k].copy() for k in range(1, table.shape[1])]
