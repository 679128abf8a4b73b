"""The run directory: the one owner of what ``build``, ``compare`` and ``report`` write and read.

A run directory is one artifact. Every file of it is listed with its size and
sha256 in ``manifest.json``, written last. A run is composed in a fresh
directory beside its destination and moved into place whole, so files of an
older run never survive beside a newer one, and a failed run leaves nothing
behind. What the run did not write is never removed: a path in ``DIR`` that
the old manifest does not list (a nested build, a user's notes, a symlink) is
moved into the new run unchanged, and a run that would write over such a path
is refused, naming it.

A commit is journalled (``.DIR.commit`` beside ``DIR``): a run killed at any
point of it is completed by the next run into ``DIR``, which says so, and a
reader of a ``DIR`` caught between two renames is told to run again.

While a command writes to ``DIR`` it holds ``DIR.lock``, written whole (a
temporary file hard-linked into place) with its pid, host and the process's
start time. A second writer is refused at once, before it computes anything; a
lock whose process has gone (or whose pid now names another process) is broken,
and the run says so. Every reader verifies the manifest first: each listed file
must be a regular file inside the directory (no symlink, FIFO or device), of the
size the manifest gives, with its sha256; otherwise it refuses, naming the file.

    with claim(out, kind="build") as run:     # checks the place, takes the lock
        ...compute...
        run.commit({"catalog.csv": ..., "report.json": ...})

    build = open_run(path, kind="build")      # verified: build.catalog, .sensor, .report
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import stat
import sys
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import StarsieveError
from .schema import RECORD, REPORT, load_json, unique_keys

__all__ = ["MANIFEST", "RunDir", "claim", "open_run", "check_output_file", "refuse_over_inputs", "write_file",
           "write_files"]

MANIFEST = "manifest.json"
FORMAT = "starsieve run"
VERSION = 1
KINDS = ("build", "compare", "identify", "images", "wcs")
_HINT = {"build": "starsieve build --out DIR", "compare": "starsieve compare --out DIR",
         "identify": "starsieve identify --out DIR"}
MAX_MANIFEST_BYTES = 1 << 24
_SHA256 = re.compile(r"[0-9a-f]{64}")


def _sha256(data):
    return hashlib.sha256(data).hexdigest()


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


def _same_place(a, b):
    """Whether paths ``a`` and ``b`` name one file: the same resolved path, or the same inode."""
    try:
        if os.path.realpath(a) == os.path.realpath(b):
            return True
        return os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def _enclosing_run(path):
    """The starsieve run directory that holds ``path`` (it or an ancestor has a run's manifest), or None."""
    p = Path(os.path.realpath(path))
    for d in [p] + list(p.parents):
        m = d / MANIFEST
        try:
            if m.is_file() and not m.is_symlink() and m.stat().st_size <= MAX_MANIFEST_BYTES and \
                    f'"{FORMAT}"'.encode() in m.read_bytes():
                return d
        except OSError:
            continue
    return None


def refuse_over_inputs(path, flag, inputs=()):
    """Refuse an output ``path`` that is one of the command's ``inputs`` (compared by resolved path and inode),
    or that lies inside a starsieve run directory (whose manifest would no longer hold)."""
    for given in inputs:
        if given is not None and str(given) and _same_place(path, given):
            raise StarsieveError(f"{flag} = {str(path)!r} is an input of this command; give another file")
    run = _enclosing_run(Path(path).parent if not Path(path).is_dir() else path)
    if run is not None:
        raise StarsieveError(f"{flag} = {str(path)!r} lies inside the starsieve run {run}; give a file outside it")


def check_output_file(path, flag="--out", inputs=()):
    """Refuse, before any work, an output file that cannot be written (a directory, or under a file), that is
    one of the command's ``inputs``, or that lies inside a run directory."""
    path = Path(path)
    if not str(path) or not path.name:
        raise StarsieveError(f"{flag} = {str(path)!r} is not a file name")
    refuse_over_inputs(path, flag, inputs)
    refuse_at_a_lock(path, flag)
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


def _note(message):
    """A line for the user about what a run found and mended (a broken lock, a completed commit)."""
    print(f"starsieve: note: {message}", file=sys.stderr)


def _bad_manifest(mpath, why):
    return StarsieveError(f"{mpath}: not a valid starsieve manifest: {why}")


def _check_manifest(man, mpath):
    """The manifest's shape, entry by entry: a dict with the format, a known kind and a files table of
    relative names to {bytes, sha256}."""
    if not isinstance(man, dict) or man.get("format") != FORMAT:
        raise _bad_manifest(mpath, f"its format is not {FORMAT!r}")
    if man.get("kind") not in KINDS:
        raise _bad_manifest(mpath, f"kind = {str(man.get('kind'))[:40]!r} is not one of {', '.join(KINDS)}")
    files = man.get("files")
    if not isinstance(files, dict):
        raise _bad_manifest(mpath, "'files' is not a table of file names")
    for name, meta in files.items():
        rel = Path(name)
        if not name or "\0" in name or "\\" in name or rel.is_absolute() or ".." in rel.parts or \
                rel.as_posix() != name or name == MANIFEST:
            raise _bad_manifest(mpath, f"bad file name {name[:80]!r}")
        if not isinstance(meta, dict) or not isinstance(meta.get("bytes"), int) or isinstance(meta["bytes"], bool) \
                or meta["bytes"] < 0 or not isinstance(meta.get("sha256"), str) or not _SHA256.fullmatch(meta["sha256"]):
            raise _bad_manifest(mpath, f"entry {name[:80]!r} is not {{bytes: a size, sha256: 64 hex digits}}")
    return man


def _regular_size(path, size, what):
    """Refused unless ``path`` is a regular file (no symlink, FIFO or device) of ``size`` bytes."""
    _size_is(path, _regular(path, what).st_size, size)


def _size_is(path, n, size):
    if n != size:
        raise StarsieveError(f"{path}: {n} bytes, which differs from {MANIFEST} ({size} bytes); the file was "
                             "changed after the run (run it again)")


def _regular(path, what):
    """The lstat of ``path``, which must be a regular file (not a symlink, FIFO or device)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        raise StarsieveError(f"{path}: {what} but missing; the directory was changed after the run (run it again)") \
            from None
    if stat.S_ISLNK(st.st_mode):
        raise StarsieveError(f"{path}: is a symlink; a run directory holds only regular files")
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (a FIFO, socket or device)"
        raise StarsieveError(f"{path}: is {kind}; {what}")
    return st


def _read_regular(path, limit, what):
    """The bytes of ``path``, which must be a regular file (not a symlink, FIFO or device) of at most
    ``limit`` bytes; opened without following links."""
    st = _regular(path, what)
    if st.st_size > limit:
        raise StarsieveError(f"{path}: {st.st_size} bytes, more than the {limit} its {MANIFEST} allows")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise StarsieveError(f"{path}: cannot read: {exc.strerror}") from None
    if len(data) > limit:
        raise StarsieveError(f"{path}: grew past {limit} bytes while read")
    return data


def _read_manifest(d):
    """The verified manifest of directory ``d``, or None if it has none."""
    mpath = d / MANIFEST
    if not os.path.lexists(mpath):
        return None
    data = _read_regular(mpath, MAX_MANIFEST_BYTES, "the run's manifest")
    try:
        man = json.loads(data, object_pairs_hook=unique_keys)
    except RecursionError:
        raise _bad_manifest(mpath, "nested too deeply") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise _bad_manifest(mpath, f"not JSON ({exc})") from None
    return _check_manifest(man, mpath)


def _real_dir(base, rel):
    """Whether every directory from ``base`` down to ``rel``'s parent is a real directory, no symlink."""
    p = base
    for part in Path(rel).parts[:-1]:
        p = p / part
        if p.is_symlink() or not p.is_dir():
            return False
    return True


def _foreign(out, man):
    """The paths of ``out`` (relative, posix) that its manifest does not list: files, symlinks and directories
    the run did not write, each taken whole (a directory holding no listed file is one entry)."""
    listed = set(man["files"]) | {MANIFEST}
    parents = {p.as_posix() for name in listed for p in Path(name).parents if p.as_posix() != "."}
    found = []

    def walk(rel):
        base = out / rel if rel else out
        for entry in sorted(os.listdir(base)):
            r = f"{rel}/{entry}" if rel else entry
            path = out / r
            if r in listed and not path.is_symlink():
                continue
            if r in parents and path.is_dir() and not path.is_symlink():
                walk(r)
            else:
                found.append(r)

    walk("")
    return found


def _clash(name, paths):
    """The first path of ``paths`` that ``name`` would write over: itself, one of its parents, or under it."""
    for p in paths:
        if p == name or name.startswith(p + "/") or p.startswith(name + "/"):
            return p
    return None


def _remove_run(d, man):
    """Remove from ``d`` the files its manifest lists and the manifest, then its directories left empty;
    never anything else. True if ``d`` itself is gone."""
    for name in list(man["files"]) + [MANIFEST]:
        path = d / name
        if _real_dir(d, name) and (path.is_symlink() or path.is_file()):
            path.unlink()
    dirs = sorted({p for name in man["files"] for p in Path(name).parents if p.as_posix() != "."},
                  key=lambda p: -len(p.parts))
    for rel in dirs:
        with contextlib.suppress(OSError):  # not empty, or not there: kept
            (d / rel).rmdir()
    with contextlib.suppress(OSError):
        d.rmdir()
    return not d.exists()


def _settle_old(old, out):
    """After a commit: the old run's own files go; whatever else is left in it moves into ``out``."""
    man = _read_manifest(old) if (old / MANIFEST).exists() else {"files": {}}
    leftovers = _foreign(old, man) if old.is_dir() else []
    for r in leftovers:
        if not os.path.lexists(out / r):
            (out / r).parent.mkdir(parents=True, exist_ok=True)
            os.rename(old / r, out / r)
    if not _remove_run(old, man):
        _note(f"{old} holds paths that {out} already has; left there for you to sort out")


def _journal(out):
    return out.with_name(f".{out.name}.commit")


def _recover(out):
    """Complete a commit into ``out`` that a killed run left, or clear what it left before its journal;
    says what it did. Called with the lock held."""
    parent, jpath = out.parent, _journal(out)
    if jpath.exists():
        try:
            j = json.loads(jpath.read_bytes())
            new, old, moved = parent / j["new"], parent / j["old"], list(j["moved"])
            names_ok = j["new"].startswith(f".{out.name}.new-") and j["old"].startswith(f".{out.name}.old-") and \
                "/" not in j["new"] + j["old"]
            paths_ok = all(isinstance(r, str) and r and not Path(r).is_absolute() and ".." not in Path(r).parts
                           for r in moved)
            if not (names_ok and paths_ok):
                raise ValueError("not this directory's journal")
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            raise StarsieveError(f"{jpath}: an interrupted commit's journal that cannot be read; look at "
                                 f"{out} and the .{out.name}.* directories beside it, then remove it") from None
        if new.is_dir() and out.is_dir() and not old.exists():  # killed while moving the user's paths
            for r in moved:
                if os.path.lexists(out / r) and not os.path.lexists(new / r):
                    (new / r).parent.mkdir(parents=True, exist_ok=True)
                    os.rename(out / r, new / r)
            os.rename(out, old)
        if new.is_dir() and not out.exists():
            os.rename(new, out)
        if old.is_dir():
            _settle_old(old, out)
        jpath.unlink()
        _note(f"completed the commit into {out} that an interrupted run left")
    for stray in sorted(parent.glob(f".{out.name}.new-*")):  # written before any journal: only run files
        man = _read_manifest(stray) if (stray / MANIFEST).exists() else None
        files = {str(p.relative_to(stray)): {} for p in stray.rglob("*") if p.is_file() or p.is_symlink()}
        if man is None:
            man = {"files": {k: v for k, v in files.items() if k != MANIFEST}}
        _remove_run(stray, man)
        _note(f"removed {stray.name}, the unfinished output of an interrupted run")
    for stray in sorted(parent.glob(f".{out.name}.old-*")):
        if not out.exists():
            os.rename(stray, out)
            _note(f"restored {out} from {stray.name}, left by an interrupted run")
        else:
            _settle_old(stray, out)
            _note(f"cleared {stray.name}, the previous run an interrupted commit left")


def _host():
    import socket  # a lock's: a run that reads a build takes none

    return socket.gethostname()


def _token(n):
    import secrets

    return secrets.token_hex(n)


def _proc_start(pid):
    """The start time of process ``pid`` (clock ticks since boot, /proc), or None where unknown."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return int(fields[19])
    except (OSError, IndexError, ValueError):
        return None


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


MAX_LOCK_BYTES = 4096  # a starsieve lock is one line of JSON, far under this
_LOCK_KEYS = {"pid", "host", "start", "token"}


def lock_of(path):
    """``path``'s lock: ``DIR.lock`` beside it."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


def read_lock(path):
    """What the lock file ``path`` holds: its decoded record (pid, host, start, token) if it is a starsieve
    lock, None if it is missing; :class:`StarsieveError`, naming it, if it is anything else (a user's file, a
    FIFO, a directory, a file too large to be a lock), which is never read past MAX_LOCK_BYTES nor removed."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise StarsieveError(f"{path}: cannot read this lock: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a symlink" if stat.S_ISLNK(st.st_mode) else "a directory" if stat.S_ISDIR(st.st_mode) else \
            "not a regular file (a FIFO, socket or device)"
        raise StarsieveError(f"{path} is {kind}, not a starsieve lock: move it away (starsieve never removes "
                             "what it did not write)")
    if st.st_size > MAX_LOCK_BYTES:
        raise StarsieveError(f"{path}: {st.st_size} bytes, not a starsieve lock (one short line): move it away "
                             "(starsieve never removes what it did not write)")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            data = f.read(MAX_LOCK_BYTES + 1)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise StarsieveError(f"{path}: cannot read this lock: {exc.strerror}") from None
    try:
        info = json.loads(data)
    except (ValueError, UnicodeDecodeError, RecursionError):
        info = None
    if not (isinstance(info, dict) and set(info) == _LOCK_KEYS and type(info["pid"]) is int and info["pid"] > 0
            and isinstance(info["host"], str) and (info["start"] is None or type(info["start"]) is int)
            and isinstance(info["token"], str)) or len(data) > MAX_LOCK_BYTES:
        raise StarsieveError(f"{path} is not a starsieve lock (a file starsieve did not write): move it away "
                             "(starsieve never removes what it did not write)")
    return {**info, "bytes": data}


def refuse_at_a_lock(path, flag):
    """Refuse an output ``path`` that is a run's lock: a starsieve lock, or ``X.lock`` beside an existing ``X``
    (writing there would defeat the lock of a run into ``X``, and the next run would meet it)."""
    path = Path(path)
    name = path.name
    if name.endswith(".lock") and len(name) > len(".lock") and os.path.lexists(path.with_name(name[:-len(".lock")])):
        raise StarsieveError(f"{flag} = {str(path)!r} is the lock name of {path.with_name(name[:-len('.lock')])}; "
                             "give another name")
    if name.endswith(".lock") and os.path.lexists(path):
        try:
            held = read_lock(path)
        except StarsieveError:
            held = None
        if held is not None:
            raise StarsieveError(f"{flag} = {str(path)!r} is the lock of a starsieve run; give another name")


class _Lock:
    """``DIR.lock``: written whole, naming its process (pid, host, start time); a stale one is broken. A file
    there that is not a starsieve lock is refused, never removed."""

    def __init__(self, path, flag="--out"):
        self.path, self.flag = path, flag
        me = os.getpid()
        self.payload = json.dumps({"pid": me, "host": _host(), "start": _proc_start(me),
                                   "token": _token(8)}).encode() + b"\n"

    @staticmethod
    def _holder(info):
        """(live, description) of a starsieve lock's record ``info``."""
        pid, host = info["pid"], info["host"]
        what = f"pid {pid} on {host}"
        if host != _host():
            return True, what + " (another host: remove the lock if that run is gone)"
        if not _pid_alive(pid):
            return False, what + ", which has ended"
        start, now = info.get("start"), _proc_start(pid)
        if start is not None and now is not None and now != start:
            return False, what + ", a pid now used by another process"
        return True, what

    def acquire(self, out):
        where = f"{self.flag} = {str(out)!r}"
        for _ in range(3):
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", dir=self.path.parent)
            except OSError as exc:  # the lock is named, never the temporary file it is written through
                raise StarsieveError(f"{where}: cannot create its lock {self.path}: {exc.strerror or exc}") from None
            try:
                with os.fdopen(fd, "wb") as f:
                    f.write(self.payload)
                    f.flush()
                    os.fsync(f.fileno())
                os.link(tmp, self.path)
                return
            except FileExistsError:
                pass
            except OSError as exc:
                raise StarsieveError(f"{where}: cannot create {self.path}: {exc.strerror}") from None
            finally:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
            try:
                info = read_lock(self.path)
            except StarsieveError as exc:
                raise StarsieveError(f"{where}: {exc}") from None
            if info is None:
                continue
            live, who = self._holder(info)
            if live:
                raise StarsieveError(f"{where} is being written by another starsieve run ({who}, lock "
                                     f"{self.path}); wait for it or remove the lock if that run is gone")
            # break the stale lock: move it aside, and put it back if what moved is no longer what was judged
            aside = self.path.with_name(f".{self.path.name}.stale-{_token(4)}")
            try:
                os.rename(self.path, aside)
            except FileNotFoundError:
                continue
            try:
                moved, foreign = read_lock(aside), False
            except StarsieveError:
                moved, foreign = None, True
            if foreign or moved is None or moved["bytes"] != info["bytes"]:  # changed since judged: put back
                try:
                    os.link(aside, self.path)
                except OSError:
                    if foreign:  # never removed: kept beside, and said
                        raise StarsieveError(f"{where}: a file that is not a starsieve lock appeared at "
                                             f"{self.path} while a stale lock was broken; it is kept as "
                                             f"{aside}") from None
                with contextlib.suppress(OSError):
                    os.unlink(aside)
                continue
            _note(f"broke the lock {self.path} of {who}")
            aside.unlink()
        raise StarsieveError(f"{where}: cannot take the lock {self.path}")

    def release(self):
        """Remove the lock if it is still this run's own."""
        with contextlib.suppress(OSError, StarsieveError):
            held = read_lock(self.path)
            if held is not None and held["bytes"] == self.payload:
                self.path.unlink()


class _Claim:
    """A destination checked and locked for one run; :meth:`commit` writes it whole."""

    def __init__(self, out, kind, flag="--out"):
        self.out, self.kind, self.flag = out, kind, flag
        self.where = f"{flag} = {str(out)!r}"
        self.lock = _Lock(lock_of(out), flag)

    def _check_place(self):
        out = self.out
        if out.is_symlink():
            raise StarsieveError(f"{self.where} is a symlink; give the directory itself")
        if out.exists() and not out.is_dir():
            raise StarsieveError(f"{self.where} is a file, not a directory")
        if out.is_dir():
            man = _read_manifest(out)
            if man is None and any(out.iterdir()):
                raise StarsieveError(f"{self.where} is a directory that starsieve did not write (no "
                                     f"{MANIFEST}) and is not empty; give a new or empty directory")
            if man is not None and man.get("kind") != self.kind:
                raise StarsieveError(f"{self.where} holds a starsieve {man.get('kind')} run; "
                                     f"give another directory for this {self.kind}")
        _check_parent_writable(out, self.flag)

    def acquire(self):
        self._check_place()
        self.lock.acquire(self.out)
        try:
            _recover(self.out)
            self._check_place()  # again: the recovery may have restored a run
        except BaseException:
            self.lock.release()
            raise
        return self

    def release(self):
        self.lock.release()

    def commit(self, files, meta=None):
        """Write ``files`` (relative name -> bytes) and the manifest as the whole directory ``out``; every path
        of ``out`` that its manifest does not list moves into the new run unchanged."""
        out = self.out
        for name in files:
            rel = Path(name)
            if rel.is_absolute() or ".." in rel.parts or name == MANIFEST or rel.as_posix() != name:
                raise ValueError(f"bad run file name {name!r}")
        old_man = _read_manifest(out) if out.is_dir() else None
        keep = _foreign(out, old_man) if old_man is not None else []
        for name in files:
            hit = _clash(name, keep)
            if hit is not None:
                raise StarsieveError(f"{self.where}: {hit} is not a file of the earlier run, and this run "
                                     f"would write {name}; move it away and run again")
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=out.parent))
        old = out.with_name(f".{out.name}.old-{tmp.name.rsplit('-', 1)[1]}")
        jpath = _journal(out)
        try:
            listing = {}
            for name in sorted(files):
                data = files[name]
                (tmp / name).parent.mkdir(parents=True, exist_ok=True)
                (tmp / name).write_bytes(data)
                listing[name] = {"bytes": len(data), "sha256": _sha256(data)}
            manifest = {"format": FORMAT, "version": VERSION, "kind": self.kind, **(meta or {}), "files": listing}
            (tmp / MANIFEST).write_bytes((json.dumps(manifest, indent=2) + "\n").encode())
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o777 & ~umask)
        except OSError as exc:
            _remove_run(tmp, {"files": {k: {} for k in files}})
            raise StarsieveError(f"{self.where}: cannot write: {exc.strerror or exc}") from None
        except BaseException:
            _remove_run(tmp, {"files": {k: {} for k in files}})
            raise
        if old_man is None:  # nothing there yet (or an empty directory): one rename
            try:
                if out.is_dir():
                    out.rmdir()
                os.rename(tmp, out)
            except OSError as exc:
                _remove_run(tmp, manifest)
                raise StarsieveError(f"{self.where}: cannot write: {exc.strerror or exc}") from None
            return out
        try:
            write_file(jpath, json.dumps({"new": tmp.name, "old": old.name, "moved": keep}).encode())
        except StarsieveError:
            _remove_run(tmp, manifest)
            raise
        # from here on the journal lets the next run finish what a kill interrupts
        try:
            for r in keep:
                (tmp / r).parent.mkdir(parents=True, exist_ok=True)
                os.rename(out / r, tmp / r)
            os.rename(out, old)
            os.rename(tmp, out)
            _settle_old(old, out)
            jpath.unlink()
        except OSError as exc:
            raise StarsieveError(f"{self.where}: the commit stopped ({exc.strerror or exc}); run again to "
                                 "complete it") from None
        return out


@contextlib.contextmanager
def claim(out, kind="build", inputs=(), flag="--out"):
    """Check that ``out`` can take a run of ``kind`` and lock it for this process (see module doc). No input
    of the command (``inputs``: paths) may lie inside ``out``: the run replaces what is there; nor may ``out``
    be a run's lock. ``flag`` names ``out`` in messages (the option that gave it)."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}")
    path = Path(out)
    if not str(out) or not path.name or path.name == "..":
        raise StarsieveError(f"{flag} = {str(out)!r} is not a directory a run can be written to; give a new "
                             "directory's name")
    refuse_at_a_lock(path, flag)
    where = os.path.realpath(path)
    for given in inputs:
        if given is None or not str(given) or not os.path.exists(given):
            continue
        inp = os.path.realpath(given)
        if inp == where or inp.startswith(where.rstrip(os.sep) + os.sep):
            raise StarsieveError(f"{flag} = {str(out)!r} holds {given}, an input of this command; give another "
                                 "directory")
    c = _Claim(path, kind, flag).acquire()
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
    files: Mapping = field(repr=False)  # name -> bytes (RunFiles: each read and checked when asked for)

    def json(self, name):
        """A JSON file of the run, checked against its schema (:mod:`starsieve.io.schema`)."""
        if name not in self.files:
            raise StarsieveError(f"{self.path / name}: not in this {self.kind} run")
        return load_json(self.files[name], self.path / name, REPORT if name == "report.json" else RECORD)

    # A build run: the navigation catalog, its sensor and its record.
    @property
    def report(self):
        if not hasattr(self, "_report"):
            self._report = self.json("report.json")
        return self._report

    @property
    def sensor(self):
        from ..sensor import Sensor

        record = self.report.get("sensor", {})  # the report checked first: its own errors name their place
        try:
            return Sensor.from_record(record)
        except (KeyError, TypeError) as exc:
            raise StarsieveError(f"{self.path / 'report.json'}: sensor record incomplete ({exc})") from None
        except StarsieveError as exc:
            raise StarsieveError(f"{self.path / 'report.json'}: sensor: {exc}") from None

    @property
    def catalog(self):
        """The navigation catalog, read back from catalog.csv and checked against the report."""
        if not hasattr(self, "_catalog"):
            self._catalog = self._listed_catalog("catalog.csv")
        return self._catalog

    @property
    def verify(self):
        """The build's verification tier (verify.csv: the stars the camera detects that the navigation catalog
        lacks, what a solution is confirmed against), checked against the report; None if the build has none."""
        if not hasattr(self, "_verify"):
            out = self.report.get("outputs", {})
            listed = isinstance(out, dict) and "verify.csv" in out
            if listed and "verify.csv" not in self.files:
                raise StarsieveError(f"{self.path / 'report.json'}: lists verify.csv, which {MANIFEST} does not")
            self._verify = self._listed_catalog("verify.csv") if listed else None
        return self._verify

    def _listed_catalog(self, name):
        """The catalog file ``name`` of the run, read at the epoch its report's outputs record gives and checked
        against the star count it gives."""
        from .readers.csvfile import read_csv_bytes

        try:
            out = self.report["outputs"][name]
            epoch, stars = float(out["epoch_yr"]), int(out["stars"])
        except (KeyError, TypeError, ValueError) as exc:
            raise StarsieveError(f"{self.path / 'report.json'}: outputs record incomplete ({exc})") from None
        cat = read_csv_bytes(self.files[name], self.path / name, epoch_yr=epoch)
        if len(cat) != stars:
            raise StarsieveError(f"{self.path / name}: {len(cat)} stars, its report says {stars}")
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
        if _journal(d).exists():
            raise StarsieveError(f"{d}: a commit into it was interrupted; run the command that writes it again "
                                 "to complete it")
        what = "is a file" if d.exists() else "not found"
        raise StarsieveError(f"{d}: {what}; a {kind} directory is made by: {_HINT[kind]}")
    man = _read_manifest(d)
    if man is None:
        raise StarsieveError(f"{d}: no {MANIFEST}; not a starsieve {kind} directory (make one with: "
                             f"{_HINT[kind]})")
    if man.get("kind") != kind:
        raise StarsieveError(f"{d}: a starsieve {man.get('kind')} run, not a {kind} run")
    need = {"build": ("catalog.csv", "report.json")}.get(kind, ())
    for name in need:
        if name not in man["files"]:
            raise _bad_manifest(d / MANIFEST, f"a {kind} run lists {name}, and this one does not")
    for name, meta in man["files"].items():  # each there, a regular file of its size; read when asked for
        p = d / name
        if not _real_dir(d, name):
            raise StarsieveError(f"{p}: under a symlink or a file; a run directory holds only its own directories")
        _regular_size(p, meta["bytes"], f"listed in {MANIFEST}")
    return RunDir(d, kind, man, RunFiles(d, man["files"]))


class RunFiles(Mapping):
    """A verified run's files by name -> bytes: each read, and checked against its manifest entry (size and
    sha256), when first asked for; :meth:`prefetch` reads and hashes one in the background, :meth:`opened`
    checks one beside the work that opens it."""

    def __init__(self, d, listing):
        self._dir, self._listing, self._bytes, self._pending = d, listing, {}, {}

    def __getitem__(self, name):
        if name not in self._bytes:
            data, sha256 = self._fetched(name) or (lambda d: (d, _sha256(d)))(self._read(name))
            self._check(name, sha256)
            self._bytes[name] = data
        return self._bytes[name]

    def prefetch(self, name):
        """Start reading file ``name`` and computing its sha256 in a thread (file reads and hashlib free the
        GIL): the caller's next work (an image read) runs beside it; the file is checked, as ever, when it is
        asked for."""
        if name in self._bytes or name in self._pending or name not in self._listing:
            return
        import threading

        box = {}

        def work():
            try:
                box["data"] = self._read(name)
                box["sha256"] = _sha256(box["data"])
            except BaseException as exc:  # raised where the file is asked for
                box["error"] = exc

        worker = threading.Thread(target=work, name=f"read {name}", daemon=True)
        worker.start()
        self._pending[name] = (worker, box)

    def _fetched(self, name):
        """(bytes, sha256) of a prefetched file, once its thread is done; None if it was not prefetched."""
        if name not in self._pending:
            return None
        worker, box = self._pending.pop(name)
        worker.join()
        if "error" in box:
            raise box["error"]
        return box["data"], box["sha256"]

    def __iter__(self):
        return iter(self._listing)

    def __len__(self):
        return len(self._listing)

    def __contains__(self, name):
        return name in self._listing

    def opened(self, name, opener):
        """``opener(bytes)`` of file ``name``, run while its sha256 is computed beside it (on two cores the wait
        is the longer of the two, not their sum: a large flight image's open checks its own CRC); the result
        is returned only once the file matches its manifest, whose error comes first if it does not."""
        if name in self._bytes or name in self._pending:
            return opener(self[name])
        import threading

        data = self._read(name)
        digest = {}
        worker = threading.Thread(target=lambda: digest.setdefault("sha256", _sha256(data)))  # hashlib frees the GIL
        worker.start()
        try:
            result = opener(data)
        except BaseException:
            worker.join()
            self._check(name, digest["sha256"])
            raise
        worker.join()
        self._check(name, digest["sha256"])
        self._bytes[name] = data
        return result

    def _read(self, name):
        meta, p = self._listing[name], self._dir / name
        data = _read_regular(p, meta["bytes"], f"listed in {MANIFEST}")
        _size_is(p, len(data), meta["bytes"])
        return data

    def _check(self, name, sha256):
        want = self._listing[name]["sha256"]
        if sha256 != want:
            raise StarsieveError(f"{self._dir / name}: sha256 {sha256[:12]}… differs from {MANIFEST} "
                                 f"({want[:12]}…); the file was changed after the run (run it again)")
