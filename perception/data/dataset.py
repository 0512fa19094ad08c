"""The force dataset on disk: layout, validating loader, resumable writer.

Layout (the paper's, section 2.2, plus what sequence splits need)::

    ROOT/
      labels.csv        filename,force_n,path,sequence_id,view,t_s  (one row per frame)
                   [,tool,tip_u_px,tip_v_px,tip_visible,tip_px_per_m,depth_m]  (optional)
      manifest.json     format id, complete sequences, generator metadata
      2.35/seq0003_frontal_00012.png   one folder per force value (2 decimals) [N]

`path` is relative to ROOT; `t_s` is the frame's simulated mid-exposure time [s]; images are
8-bit RGB PNG. The optional columns label one instrument of the frame: `tool` (its name,
"left"/"right" in the robot scene), the projected tip position [px] (u right, v down, from
the image's top-left corner), whether the tip is visible (1/0), the image scale at the tip's
depth [px/m] (focal length / distance along the optical axis: what sizes its ROI) and its
indentation depth [m] (> 0 into the tissue; what the depth-oracle floor reads). A frame
showing two instruments has one row per instrument, each in its own force folder (the
second file a hard link of the first where the file system allows). The loader checks every
row (columns, finite non-negative force, files exist); image shape/dtype is checked when an
image is read.
Datasets without the optional columns load with their defaults. No torch here.
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np

from perception.errors import (
    DatasetNotFound,
    DatasetWriteError,
    ImageFileMissing,
    ImageFormatError,
    InvalidForceLabel,
    InvalidLabelField,
    LabelsColumnMissing,
)

__all__ = [
    "ALL_COLUMNS",
    "COLUMNS",
    "FORMAT_ID",
    "OPTIONAL_COLUMNS",
    "DatasetWriter",
    "ForceDataset",
    "FrameRecord",
    "load_dataset",
    "read_image",
]

FORMAT_ID = "silsim-force-dataset/1"
COLUMNS = ("filename", "force_n", "path", "sequence_id", "view", "t_s")
OPTIONAL_COLUMNS = ("tool", "tip_u_px", "tip_v_px", "tip_visible", "tip_px_per_m", "depth_m")
ALL_COLUMNS = COLUMNS + OPTIONAL_COLUMNS
LABELS = "labels.csv"
MANIFEST = "manifest.json"


class FrameRecord(NamedTuple):
    """One labelled frame: file name, force [N], path relative to root, sequence, view, time [s],
    and (optional) the instrument, its projected tip [px], visibility and depth [m]."""

    filename: str
    force_n: float
    path: str
    sequence_id: str
    view: str
    t_s: float
    tool: str = ""
    tip_u_px: float = math.nan
    """Projected tip, pixels right of the image's left edge (nan: unknown)."""
    tip_v_px: float = math.nan
    """Projected tip, pixels below the image's top edge (nan: unknown)."""
    tip_visible: bool = True
    tip_px_per_m: float = math.nan
    """Image scale at the tip's depth [px/m] (nan: unknown)."""
    depth_m: float = math.nan
    """Tip indentation depth [m], > 0 into the tissue (nan: not recorded)."""

    @property
    def track_id(self) -> str:
        """One time series: the sequence, and the instrument when the frame is labelled per
        instrument (a robot-view sequence holds one series per tool, at the same times)."""
        return f"{self.sequence_id}/{self.tool}" if self.tool else self.sequence_id

    @property
    def has_tip(self) -> bool:
        """True when the tip's pixel position and image scale are recorded."""
        return all(math.isfinite(x) for x in (self.tip_u_px, self.tip_v_px, self.tip_px_per_m))


def read_image(path: str, expected_size_px: int | None = None) -> np.ndarray:
    """Read an image file as RGB uint8 (H, W, 3); ImageFormatError if it is anything else."""
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ImageFormatError(path, (), "unreadable", "an 8-bit RGB PNG")
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise ImageFormatError(path, img.shape, str(img.dtype), "uint8 of shape (H, W, 3) (RGB)")
    if expected_size_px is not None and img.shape[:2] != (expected_size_px, expected_size_px):
        raise ImageFormatError(
            path, img.shape, str(img.dtype), f"shape ({expected_size_px}, {expected_size_px}, 3)"
        )
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


@dataclass(frozen=True)
class ForceDataset:
    """A validated dataset: its root and every frame record, in labels.csv order."""

    root: str
    records: tuple[FrameRecord, ...]
    manifest: dict
    optional_columns: tuple[str, ...] = ()
    """The optional columns labels.csv holds (the others take their defaults)."""

    def __len__(self) -> int:
        return len(self.records)

    @property
    def forces_n(self) -> np.ndarray:
        """Force labels (n,) [N]."""
        return np.array([r.force_n for r in self.records], dtype=np.float64)

    @property
    def depths_m(self) -> np.ndarray:
        """Indentation depths (n,) [m] (nan where not recorded)."""
        return np.array([r.depth_m for r in self.records], dtype=np.float64)

    @property
    def sequence_ids(self) -> list[str]:
        """Distinct sequence ids, in first-seen order."""
        return list(dict.fromkeys(r.sequence_id for r in self.records))

    def image_path(self, i: int) -> str:
        return os.path.join(self.root, self.records[i].path)

    def image(self, i: int) -> np.ndarray:
        """Frame i as RGB uint8 (H, W, 3)."""
        return read_image(self.image_path(i))


def _parse_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def load_dataset(root: str | os.PathLike, check_files: bool = True) -> ForceDataset:
    """Load and validate ROOT/labels.csv; one specific PerceptionError per kind of defect."""
    root = os.fspath(root)
    labels = os.path.join(root, LABELS)
    if not os.path.isfile(labels):
        raise DatasetNotFound(root)
    records: list[FrameRecord] = []
    with open(labels, newline="") as f:
        reader = csv.DictReader(f)
        header = [h.strip() for h in (reader.fieldnames or [])]
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise LabelsColumnMissing(labels, missing, COLUMNS)
        reader.fieldnames = header
        optional = [c for c in OPTIONAL_COLUMNS if c in header]
        for row_no, row in enumerate(reader, start=2):  # row 1 is the header
            filename = (row.get("filename") or "").strip()
            raw_force = (row.get("force_n") or "").strip()
            try:
                force = _parse_float(raw_force)
            except ValueError:
                raise InvalidForceLabel(labels, row_no, filename, raw_force) from None
            if force < 0.0:
                raise InvalidForceLabel(labels, row_no, filename, raw_force)
            raw_t = (row.get("t_s") or "").strip()
            try:
                t_s = _parse_float(raw_t)
            except ValueError:
                raise InvalidLabelField(labels, row_no, "t_s", raw_t, "a finite time [s]") from None
            rel = (row.get("path") or "").strip()
            seq = (row.get("sequence_id") or "").strip()
            if not seq:
                raise InvalidLabelField(labels, row_no, "sequence_id", seq, "a non-empty id")
            if not rel or os.path.isabs(rel):
                raise InvalidLabelField(labels, row_no, "path", rel, "a path relative to root")
            if check_files and not os.path.isfile(os.path.join(root, rel)):
                raise ImageFileMissing(labels, row_no, rel)
            extra = _optional_fields(row, labels, row_no) if optional else {}
            records.append(
                FrameRecord(
                    filename, force, rel, seq, (row.get("view") or "").strip(), t_s, **extra
                )
            )
    return ForceDataset(root, tuple(records), _read_manifest(root), tuple(optional))


def _optional_fields(row: dict, labels: str, row_no: int) -> dict[str, object]:
    out: dict[str, object] = {}
    if "tool" in row:
        out["tool"] = (row.get("tool") or "").strip()
    for name in ("tip_u_px", "tip_v_px", "tip_px_per_m", "depth_m"):
        if name not in row:
            continue
        text = (row.get(name) or "").strip()
        try:  # empty or "nan": not known
            value = math.nan if text in ("", "nan") else _parse_float(text)
        except ValueError:
            raise InvalidLabelField(
                labels, row_no, name, text, "a finite number or empty"
            ) from None
        out[name] = value
    if "tip_visible" in row:
        text = (row.get("tip_visible") or "").strip()
        if text not in ("0", "1", ""):
            raise InvalidLabelField(labels, row_no, "tip_visible", text, "1, 0 or empty")
        out["tip_visible"] = text != "0"
    return out


def _read_manifest(root: str) -> dict:
    path = os.path.join(root, MANIFEST)
    if not os.path.isfile(path):
        return {"format": FORMAT_ID, "complete_sequences": [], "meta": {}}
    try:
        with open(path) as f:
            manifest = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetWriteError(root, f"{MANIFEST} is not readable JSON ({exc})") from exc
    if not isinstance(manifest, dict):
        raise DatasetWriteError(root, f"{MANIFEST} is not a JSON object")
    return manifest


def _holds_rows(labels: str) -> bool:
    """Whether a labels.csv exists with at least one row below its header."""
    if not os.path.isfile(labels):
        return False
    with open(labels, newline="") as f:
        rows = csv.reader(f)
        return next(rows, None) is not None and next(rows, None) is not None


def force_folder(force_n: float) -> str:
    """Folder name of a force value: two decimals [N] ('2.35')."""
    return f"{force_n:.2f}"


class DatasetWriter:
    """Appends labelled frames to a dataset folder; resumable across runs.

    Opening a folder that already holds labels.csv keeps every row of the sequences listed
    complete in manifest.json and drops (rows and files of) any sequence left incomplete by
    an interrupted run, so the generator regenerates exactly those. Rows are flushed as they
    are written. Use as a context manager or call close().
    """

    def __init__(self, root: str | os.PathLike, image_size_px: int | None = None) -> None:
        self.root = os.fspath(root)
        self.image_size_px = image_size_px
        try:
            os.makedirs(self.root, exist_ok=True)
        except OSError as exc:  # a file there, or a folder that cannot be made
            raise DatasetWriteError(self.root, f"cannot be a data set folder ({exc})") from exc
        self._labels = os.path.join(self.root, LABELS)
        has_manifest = os.path.isfile(os.path.join(self.root, MANIFEST))
        if not has_manifest and _holds_rows(self._labels):
            # resuming drops every sequence the manifest does not list complete: without one
            # that would be all of them, so a folder written otherwise is left as it is
            raise DatasetWriteError(
                self.root,
                f"holds {LABELS} rows but no {MANIFEST}: not a data set this writer can "
                "resume; valid: an empty or new --out, or a folder silsim dataset wrote",
            )
        self.manifest = _read_manifest(self.root)
        if self.manifest.get("format") != FORMAT_ID:
            raise DatasetWriteError(
                self.root, f"manifest format {self.manifest.get('format')!r} is not {FORMAT_ID!r}"
            )
        self._complete: list[str] = list(self.manifest.get("complete_sequences", []))
        kept = self._drop_incomplete()
        self._counts: dict[str, int] = {}
        self._filenames: set[str] = set()
        for r in kept:
            self._counts[r.sequence_id] = self._counts.get(r.sequence_id, 0) + 1
            self._filenames.add(r.filename)
        self._file = open(self._labels, "a", newline="")  # closed in close()
        self._csv = csv.writer(self._file)
        if not kept:
            self._csv.writerow(ALL_COLUMNS)
            self._file.flush()

    def _drop_incomplete(self) -> list[FrameRecord]:
        if not os.path.isfile(self._labels):
            return []
        records = load_dataset(self.root, check_files=False).records
        done = set(self._complete)
        kept = [r for r in records if r.sequence_id in done]
        for r in records:
            if r.sequence_id not in done:
                p = os.path.join(self.root, r.path)
                if os.path.isfile(p):
                    os.remove(p)
        if len(kept) != len(records) or not kept:
            with open(self._labels, "w", newline="") as f:
                w = csv.writer(f)
                if kept:
                    w.writerow(ALL_COLUMNS)
                    w.writerows(_row(r) for r in kept)
            if not kept:
                os.remove(self._labels)
        return kept

    @property
    def complete_sequences(self) -> list[str]:
        """Sequences whose every frame is written (kept on resume)."""
        return list(self._complete)

    def is_complete(self, sequence_id: str) -> bool:
        return sequence_id in self._complete

    def set_meta(self, **meta: object) -> None:
        """Store generator metadata (seed, size, ranges...) in manifest.json (JSON values)."""
        self.manifest.setdefault("meta", {}).update(meta)
        self._write_manifest()

    def add(
        self,
        image_rgb_uint8: np.ndarray,
        force_n: float,
        sequence_id: str,
        view: str,
        t_s: float,
        *,
        tool: str = "",
        tip_px: tuple[float, float] | None = None,
        tip_visible: bool = True,
        tip_px_per_m: float = math.nan,
        depth_m: float = math.nan,
        same_image_as: FrameRecord | None = None,
    ) -> FrameRecord:
        """Write one frame (RGB uint8 (H, W, 3)) with its force [N] and time [s]; its record.

        `tool`, `tip_px` (u, v) [px], `tip_visible`, `tip_px_per_m` and `depth_m` [m] label
        one instrument;
        `same_image_as` (a record of this frame for the other instrument) links that file
        instead of encoding the image again.
        """
        img = np.asarray(image_rgb_uint8)
        if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
            raise ImageFormatError(
                "DatasetWriter.add", img.shape, str(img.dtype), "uint8 of shape (H, W, 3) (RGB)"
            )
        if self.image_size_px is not None and img.shape[:2] != (self.image_size_px,) * 2:
            raise ImageFormatError(
                "DatasetWriter.add",
                img.shape,
                str(img.dtype),
                f"shape ({self.image_size_px}, {self.image_size_px}, 3)",
            )
        if not (math.isfinite(force_n) and force_n >= 0.0):
            raise DatasetWriteError(self.root, f"force_n={force_n!r} is not finite and >= 0")
        if not math.isfinite(t_s):
            raise DatasetWriteError(self.root, f"t_s={t_s!r} is not finite")
        if not sequence_id or any(c in sequence_id for c in ',/\\"\n'):
            raise DatasetWriteError(
                self.root,
                f'sequence_id {sequence_id!r} must be non-empty without , / \\ " or newlines',
            )
        if self.is_complete(sequence_id):
            raise DatasetWriteError(self.root, f"sequence {sequence_id!r} is already complete")
        if tool and any(c in tool for c in ',/\\"\n'):
            raise DatasetWriteError(self.root, f'tool {tool!r} must not hold , / \\ " or newlines')
        u, v = (math.nan, math.nan) if tip_px is None else (float(tip_px[0]), float(tip_px[1]))
        index = self._counts.get(sequence_id, 0)
        name = f"{view}_{tool}" if tool else view
        filename = f"{sequence_id}_{name}_{index:05d}.png"
        if filename in self._filenames:
            raise DatasetWriteError(self.root, f"duplicate file name {filename!r}")
        folder = force_folder(force_n)
        os.makedirs(os.path.join(self.root, folder), exist_ok=True)
        rel = f"{folder}/{filename}"
        self._write_image(img, rel, same_image_as)
        record = FrameRecord(
            filename,
            float(force_n),
            rel,
            sequence_id,
            view,
            float(t_s),
            tool,
            u,
            v,
            bool(tip_visible),
            float(tip_px_per_m),
            float(depth_m),
        )
        self._csv.writerow(_row(record))
        self._file.flush()
        self._counts[sequence_id] = index + 1
        self._filenames.add(filename)
        return record

    def _write_image(self, img: np.ndarray, rel: str, same_as: FrameRecord | None) -> None:
        dst = os.path.join(self.root, rel)
        if same_as is not None:
            src = os.path.join(self.root, same_as.path)
            try:
                os.link(src, dst)
                return
            except OSError:
                pass  # no hard links here: write the image again
        if not cv2.imwrite(dst, cv2.cvtColor(img, cv2.COLOR_RGB2BGR)):
            raise DatasetWriteError(self.root, f"cannot write {rel}")

    def mark_complete(self, sequence_id: str) -> None:
        """Record that every frame of `sequence_id` is written (survives a resume)."""
        if sequence_id not in self._complete:
            self._complete.append(sequence_id)
            self._write_manifest()

    def _write_manifest(self) -> None:
        self.manifest["format"] = FORMAT_ID
        self.manifest["complete_sequences"] = list(self._complete)
        tmp = os.path.join(self.root, MANIFEST + ".tmp")
        with open(tmp, "w") as f:
            json.dump(self.manifest, f, indent=1)
        os.replace(tmp, os.path.join(self.root, MANIFEST))  # atomic: never half a manifest

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()
        if not os.path.isfile(os.path.join(self.root, MANIFEST)):
            self._write_manifest()

    def __enter__(self) -> DatasetWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _num(x: float) -> str:
    return "" if not math.isfinite(x) else repr(x)


def _row(r: FrameRecord) -> list[str]:
    return [
        r.filename,
        repr(r.force_n),
        r.path,
        r.sequence_id,
        r.view,
        repr(r.t_s),
        r.tool,
        _num(r.tip_u_px),
        _num(r.tip_v_px),
        "1" if r.tip_visible else "0",
        _num(r.tip_px_per_m),
        _num(r.depth_m),
    ]
