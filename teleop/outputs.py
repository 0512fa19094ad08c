"""Writing a run's files into --out DIR so that nothing half-written looks complete.

Each file is written to `.<name>.partial` in the same folder and renamed into place once
complete (os.replace is atomic on one file system); summary.json (or report.json) is written
last, so its presence means the run finished. If the run fails, the partial files go.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from teleop.errors import OutputNotWritable
from teleop.trace import format_value

__all__ = ["OutputDir", "first_existing"]


def first_existing(path: Path) -> Path:
    """path or its nearest ancestor that is there (a broken link counts: a folder cannot be
    made in its place), for checking before a run where a folder can be made; OSError for a
    name too long or a link loop."""
    while not (path.exists() or path.is_symlink()):
        path = path.parent
    return path


class OutputDir:
    """A folder the run writes into (created if missing, when the files are ready)."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self._partials: list[Path] = []

    def check(self) -> OutputDir:
        """Raise OutputNotWritable now if the folder could not be made or written, without
        making it: a run checks before its work and `prepare`s when it writes, so a refused or
        failed run leaves no empty folder behind."""
        p = self.path
        try:
            if p.exists():
                if not p.is_dir():
                    raise OutputNotWritable(str(p), "exists and is not a folder")
                if not os.access(p, os.W_OK):
                    raise OutputNotWritable(str(p), "is not writable")
                return self
            base = first_existing(p)
            if not base.exists():  # mkdir would fail on it, after the run
                raise OutputNotWritable(str(p), f"cannot be created ({base} is a broken link)")
        except OSError as exc:  # a name too long, a link loop
            raise OutputNotWritable(str(p), f"cannot be used ({exc.strerror})") from None
        if not base.is_dir():
            raise OutputNotWritable(str(p), f"cannot be created ({base} is not a folder)")
        if not os.access(base, os.W_OK | os.X_OK):
            raise OutputNotWritable(str(p), f"cannot be created ({base} is not writable)")
        return self

    def prepare(self) -> OutputDir:
        """Create the folder (and parents); raise OutputNotWritable if it cannot hold files."""
        p = self.path
        self.check()
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputNotWritable(str(p), f"cannot be created ({exc.strerror})") from None
        if not os.access(p, os.W_OK):
            raise OutputNotWritable(str(p), "is not writable")
        return self

    def _partial(self, name: str) -> Path:
        part = self.path / f".{name}.partial"
        self._partials.append(part)
        return part

    def _commit(self, part: Path, name: str) -> Path:
        final = self.path / name
        os.replace(part, final)
        self._partials.remove(part)
        return final

    def write_bytes(self, name: str, data: bytes) -> Path:
        part = self._partial(name)
        part.write_bytes(data)
        return self._commit(part, name)

    def write_text(self, name: str, text: str) -> Path:
        return self.write_bytes(name, text.encode("utf-8"))

    def write_json(self, name: str, obj: object) -> Path:
        return self.write_text(name, json.dumps(obj, indent=2, allow_nan=False) + "\n")

    def write_csv(self, name: str, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow([format_value(v) for v in r])
        return self.write_text(name, buf.getvalue())

    def partial_path(self, name: str) -> Path:
        """A partial path for a writer that needs a file name (matplotlib); commit with
        `commit(partial, name)`."""
        return self._partial(name)

    def commit(self, part: Path, name: str) -> Path:
        return self._commit(part, name)

    def discard(self) -> None:
        """Remove every partial file left by a failed run."""
        for part in list(self._partials):
            part.unlink(missing_ok=True)
            self._partials.remove(part)
