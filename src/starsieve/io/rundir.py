"""The run directory: the one owner of what ``build``, ``compare`` and ``report`` write and read.

A run directory is one artifact. Every file of it is listed with its size and
sha256 in ``manifest.json``, written last; a run is composed in a fresh
directory beside its destination and renamed into place whole, so files of
an older run never survive beside a newer one and a failed run leaves
nothing behind. While a command writes to ``DIR`` it holds ``DIR.lock``
(created exclusively, holding its pid): a second writer is refused at once,
before it computes anything. Every reader verifies the manifest first and
refuses a directory whose files differ from it, naming the file.

    with claim(out, kind="build") as run:     # checks the place, takes the lock
        ...compute...
        run.commit({"catalog.csv": ..., "report.json": ...})

    build = open_run(path, kind="build")      # verified: build.catalog, .sensor, .report
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import StarsieveError

__all__ = ["MANIFEST", "RunDir", "claim", "open_run", "check_output_file", "write_file", "write_files"]

MANIFEST = "manifest.json"
FORMAT = "starsieve run"
VERSION = 1
KINDS = ("build", "compare", "identify")
_HINT = {"build": "starsieve build --out DIR", "compare": "starsieve compare --out DIR",
         "identify": "starsieve identify --out DIR"}


def _sha256(data):
    return hashlib.sha256(data).hexdigest()


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _check_parent_writable(path, what):
    """The nearest existing ancestor of ``path`` must be a writable directory."""
    p = path.parent
    while not p.exists():
        if p == p.parent:
            break
        p = p.parent
    if not p.is_dir():
        raise StarsieveError(f"{what} {path}: {p} is not a directory")
    if not os.access(p, os.W_OK | os.X_OK):
        raise StarsieveError(f"{what} {path}: {p} is not writable")


def check_output_file(path, flag="--out"):
    """Refuse, before any work, an output file that cannot be written: a directory, or under a file."""
    path = Path(path)
    if path.is_dir():
        raise StarsieveError(f"{flag} = {str(path)!r} is a directory; give a file name")
    if path.exists() and not os.access(path, os.W_OK):
        raise StarsieveError(f"{flag} = {str(path)!r} is not writable")
    _check_parent_writable(path, flag)
    return path


def write_files(directory, files):
    """Write single files (name -> bytes) into ``directory``: every one to a temporary name first,
    then all renamed into place, so a failure leaves none half-written."""
    directory = Path(directory)
    umask = os.umask(0)
    os.umask(umask)
    temps = []
    try:
        directory.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=directory)
            temps.append((tmp, directory / name))
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.chmod(tmp, 0o666 & ~umask)  # as open() would have made it, not mkstemp's 0600
        for tmp, final in temps:
            os.replace(tmp, final)
    except OSError as exc:
        raise StarsieveError(f"{directory}: cannot write: {exc.strerror or exc}") from None
    finally:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)


def write_file(path, data):
    """Write one file atomically (see :func:`write_files`)."""
    path = Path(path)
    write_files(path.parent if str(path.parent) else ".", {path.name: data})


def _read_manifest(d):
    mpath = d / MANIFEST
    if not mpath.is_file():
        return None
    try:
        man = json.loads(mpath.read_bytes())
        if man.get("format") != FORMAT or not isinstance(man.get("files"), dict):
            raise ValueError("not a starsieve manifest")
        return man
    except (ValueError, UnicodeDecodeError) as exc:
        raise StarsieveError(f"{mpath}: not a starsieve manifest ({exc})") from None


class _Claim:
    """A destination checked and locked for one run; :meth:`commit` writes it whole."""

    def __init__(self, out, kind):
        self.out, self.kind = out, kind
        self.lock = out.with_name(out.name + ".lock")
        self.committed = False

    def _check_place(self):
        out = self.out
        if out.exists() and not out.is_dir():
            raise StarsieveError(f"--out = {str(out)!r} is a file, not a directory")
        if out.is_dir():
            man = _read_manifest(out)
            if man is None and any(out.iterdir()):
                raise StarsieveError(f"--out = {str(out)!r} is a directory that starsieve did not write (no "
                                     f"{MANIFEST}) and is not empty; give a new or empty directory")
            if man is not None and man.get("kind") != self.kind:
                raise StarsieveError(f"--out = {str(out)!r} holds a starsieve {man.get('kind')} run; "
                                     f"give another directory for this {self.kind}")
        _check_parent_writable(out, "--out")

    def acquire(self):
        self._check_place()
        self.lock.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(2):
            try:
                fd = os.open(self.lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    pid = int(self.lock.read_text().strip() or 0)
                except (OSError, ValueError):
                    pid = 0
                if pid and not _pid_alive(pid):  # left by a run that was killed
                    with contextlib.suppress(FileNotFoundError):
                        self.lock.unlink()
                    continue
                raise StarsieveError(f"--out = {str(self.out)!r} is being written by another starsieve run "
                                     f"(pid {pid or '?'}, lock {self.lock}); wait for it or remove the lock "
                                     "if that run is gone") from None
            except OSError as exc:
                raise StarsieveError(f"--out = {str(self.out)!r}: cannot create {self.lock}: "
                                     f"{exc.strerror}") from None
            with os.fdopen(fd, "w") as f:
                f.write(f"{os.getpid()}\n")
            return self
        raise StarsieveError(f"--out = {str(self.out)!r}: cannot take the lock {self.lock}")

    def release(self):
        with contextlib.suppress(FileNotFoundError):
            self.lock.unlink()

    def commit(self, files, meta=None):
        """Write ``files`` (relative name -> bytes) and the manifest as the whole directory ``out``."""
        out = self.out
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=out.parent))
        try:
            listing = {}
            for name in sorted(files):
                rel = Path(name)
                if rel.is_absolute() or ".." in rel.parts or name == MANIFEST:
                    raise ValueError(f"bad run file name {name!r}")
                data = files[name]
                (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
                (tmp / rel).write_bytes(data)
                listing[rel.as_posix()] = {"bytes": len(data), "sha256": _sha256(data)}
            manifest = {"format": FORMAT, "version": VERSION, "kind": self.kind, **(meta or {}), "files": listing}
            (tmp / MANIFEST).write_bytes((json.dumps(manifest, indent=2) + "\n").encode())
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o777 & ~umask)
            old = None
            if out.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
                os.rmdir(old)
                os.replace(out, old)
            os.replace(tmp, out)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        except OSError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            raise StarsieveError(f"--out = {str(out)!r}: cannot write: {exc.strerror or exc}") from None
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        self.committed = True
        return out


@contextlib.contextmanager
def claim(out, kind="build"):
    """Check that ``out`` can take a run of ``kind`` and lock it for this process (see module doc)."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}")
    c = _Claim(Path(out), kind).acquire()
    try:
        yield c
    finally:
        c.release()


@dataclass
class RunDir:
    """A verified run directory: its manifest and the bytes of its files."""

    path: Path
    kind: str
    manifest: dict
    files: dict = field(repr=False)  # name -> bytes

    def json(self, name):
        try:
            return json.loads(self.files[name])
        except KeyError:
            raise StarsieveError(f"{self.path / name}: not in this {self.kind} run") from None
        except (ValueError, UnicodeDecodeError) as exc:
            raise StarsieveError(f"{self.path / name}: not valid JSON ({exc})") from None

    # A build run: the navigation catalog, its sensor and its record.
    @property
    def report(self):
        if not hasattr(self, "_report"):
            self._report = self.json("report.json")
        return self._report

    @property
    def sensor(self):
        from ..sensor import Sensor

        try:
            return Sensor.from_record(self.report.get("sensor", {}))
        except (KeyError, TypeError) as exc:
            raise StarsieveError(f"{self.path / 'report.json'}: sensor record incomplete ({exc})") from None
        except StarsieveError as exc:
            raise StarsieveError(f"{self.path / 'report.json'}: sensor: {exc}") from None

    @property
    def catalog(self):
        """The navigation catalog, read back from catalog.csv and checked against the report."""
        if hasattr(self, "_catalog"):
            return self._catalog
        from .readers.csvfile import read_csv_bytes

        try:
            out = self.report["outputs"]["catalog.csv"]
            epoch, stars = float(out["epoch_yr"]), int(out["stars"])
        except (KeyError, TypeError, ValueError) as exc:
            raise StarsieveError(f"{self.path / 'report.json'}: outputs record incomplete ({exc})") from None
        cat = read_csv_bytes(self.files["catalog.csv"], self.path / "catalog.csv", epoch_yr=epoch)
        if len(cat) != stars:
            raise StarsieveError(f"{self.path / 'catalog.csv'}: {len(cat)} stars, its report says {stars}")
        self._catalog = cat
        return cat

    def source_catalog(self):
        """The build's source catalog, read again as the build read it and checked against its sha256, at
        the build's epoch (the truth sky of simulated frames: never the navigation catalog)."""
        from ..epoch import propagate
        from .readers import load_catalog
        from .readers.csvfile import parse_column_mapping

        p, want = self.report.get("parameters", {}), self.report.get("input", {}).get("sha256")
        try:
            spec = None if p["catalog"] == "embedded" else p["catalog"]
            cat = load_catalog(spec, columns=parse_column_mapping(p.get("columns")), ra_unit=p.get("ra_unit", "deg"),
                               epoch_yr=p.get("source_epoch_yr"))
        except KeyError as exc:
            raise StarsieveError(f"{self.path / 'report.json'}: parameters incomplete ({exc})") from None
        if cat.source_sha256 != want:
            raise StarsieveError(f"the build's source catalog {p['catalog']!r} has changed since the build (sha256 "
                                 f"{cat.source_sha256[:12]}… instead of {str(want)[:12]}…)")
        return propagate(cat, self.catalog.epoch_yr)

    @property
    def provenance(self):
        inp = self.report.get("input", {})
        return {"source": str(inp.get("source", "")), "sha256": str(inp.get("sha256", "")),
                "name": str(self.report.get("parameters", {}).get("catalog", ""))}


def open_run(path, kind="build"):
    """Read and verify the run directory ``path``; raises :class:`StarsieveError` naming what differs."""
    d = Path(path)
    if not d.is_dir():
        what = "is a file" if d.exists() else "not found"
        raise StarsieveError(f"{d}: {what}; a {kind} directory is made by: {_HINT[kind]}")
    man = _read_manifest(d)
    if man is None:
        raise StarsieveError(f"{d}: no {MANIFEST}; not a starsieve {kind} directory (make one with: "
                             f"{_HINT[kind]})")
    if man.get("kind") != kind:
        raise StarsieveError(f"{d}: a starsieve {man.get('kind')} run, not a {kind} run")
    files = {}
    for name, meta in man["files"].items():
        p = d / name
        rel = Path(name)
        if rel.is_absolute() or ".." in rel.parts:
            raise StarsieveError(f"{d / MANIFEST}: bad file name {name!r}")
        try:
            data = p.read_bytes()
        except FileNotFoundError:
            raise StarsieveError(f"{p}: listed in {MANIFEST} but missing; the directory was changed after the "
                                 "run (run it again)") from None
        except OSError as exc:
            if exc.errno == errno.EISDIR:
                raise StarsieveError(f"{p}: is a directory, {MANIFEST} lists a file") from None
            raise StarsieveError(f"{p}: cannot read: {exc.strerror}") from None
        if not isinstance(meta, dict) or _sha256(data) != meta.get("sha256"):
            raise StarsieveError(f"{p}: sha256 {_sha256(data)[:12]}… differs from {MANIFEST} "
                                 f"({str(meta.get('sha256', '?'))[:12]}…); the file was changed after the run "
                                 "(run it again)")
        files[name] = data
    return RunDir(d, kind, man, files)
