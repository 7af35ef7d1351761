"""Output directories that are checked before the work and replaced whole after it.

:func:`atomic_output_dir` is how ``fusionodom run`` writes ``--out``:

* **before the first scan**, the path is checked: not an existing file, not under a
  file, writable, and (without ``--force``) not holding an earlier run; a directory
  that is neither empty nor an earlier run's output (it has ``run.json``, or only
  files a run writes) is never replaced;
* a lock file ``OUT.lock`` beside it makes a second run into the same ``--out``
  refuse while the first is running (a lock left by a dead process is taken over);
* everything is written into a fresh temporary directory beside ``OUT`` and renamed
  into place at the end; the previous output is removed only then. An interrupted
  run leaves the previous output untouched (or none), never a mix of two runs.

It is :func:`fusionodom.io.atomic.atomic_path` for a directory (check, lock, and the
swap of an old directory for the new one added). A :class:`fusionodom.io.LogWriter`
is a different kind of writer: a simulated log is written in place, scan by scan
(other files in the directory are kept), and marked incomplete until it closes.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path

from fusionodom.errors import ConfigError, OutputExistsError

__all__ = ["atomic_output_dir", "check_output_dir"]


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output_dir(
    out: Path,
    owned: Iterable[str],
    *,
    force: bool,
    option: str = "--out",
    marker: str | None = None,
) -> None:
    """Refuse an output directory that cannot (or must not) be replaced, before any work.

    Args:
        out: the directory.
        owned: names of the files a run writes there.
        force: allow replacing an earlier run's output.
        option: the option's name, for messages.
        marker: a file every run writes (``run.json``): a directory holding it is an
            earlier run's output, replaced whole with ``force``.

    Raises:
        ConfigError: ``out`` is a file, sits under a file, or is not writable.
        OutputExistsError: ``out`` holds an earlier run (without ``force``) or files a
            run does not write.
    """
    owned = set(owned)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{option} {out} is an existing file, not a directory; choose another")
    base = _nearest_existing(out.parent if not out.exists() else out)
    if not base.is_dir():
        raise ConfigError(f"{option} {out} lies under {base}, which is a file; choose another")
    parent = _nearest_existing(out.parent)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {out}: {parent} is not writable; choose another directory")
    if out.is_dir():
        present = {p.name for p in out.iterdir()}
        # An earlier run's directory (it has the marker, e.g. run.json) is replaced whole,
        # whatever else a run of another version wrote there; anything else must be ours.
        foreign = [] if marker is not None and marker in present else sorted(present - owned)
        if foreign:
            raise OutputExistsError(
                f"{option} {out} holds files a run does not write ({', '.join(foreign[:5])}"
                f"{', …' if len(foreign) > 5 else ''}); it is replaced whole, so choose an "
                "empty or new directory"
            )
        clash = sorted(present & (owned | ({marker} if marker else set())))
        if clash and not force:
            raise OutputExistsError(
                f"{out} already holds {', '.join(clash)} from an earlier run; "
                f"choose another {option} or pass --force"
            )


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def atomic_output_dir(
    out: str | Path,
    *,
    owned: Iterable[str],
    force: bool = False,
    marker: str | None = None,
) -> AbstractContextManager[Path]:
    """Check ``out`` now; the returned context manager writes it whole or not at all.

    The check (:func:`check_output_dir`) runs at the call, before any work; the
    context manager yields a temporary directory beside ``out`` and, when its block
    ends without an error, puts it in place of ``out``::

        output = atomic_output_dir(out, owned=OUTPUT_FILES, force=args.force)
        ...  # the long run
        with output as tmp:
            write_everything(tmp)
        # out now holds exactly what was written into tmp

    Args:
        out: the final directory.
        owned: names of the files a run writes (see :func:`check_output_dir`).
        force: allow replacing an earlier run's output.
        marker: see :func:`check_output_dir`.

    Raises:
        ConfigError: see :func:`check_output_dir`.
        OutputExistsError: see :func:`check_output_dir`; on entering, also while
            another run holds the lock.
    """
    out, owned = Path(out), tuple(owned)
    check_output_dir(out, owned, force=force, marker=marker)
    return _written_whole(out, owned, force, marker)


@contextmanager
def _written_whole(
    out: Path, owned: tuple[str, ...], force: bool, marker: str | None
) -> Iterator[Path]:
    with _locked(out):
        # Re-check under the lock: another run may have finished in between.
        check_output_dir(out, owned, force=force, marker=marker)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
        umask = os.umask(0)
        os.umask(umask)
        tmp.chmod(0o777 & ~umask)  # mkdtemp's 0700 would outlive the rename
        try:
            yield tmp
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.replace(out, old / "out")
        os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


@contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Hold the lock file ``OUT.lock`` (taken over from a process that died)."""
    lock = out.with_name(out.name + ".lock")
    out.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                pid = int(lock.read_text().split()[0])
            except (OSError, ValueError, IndexError):
                pid = -1
            if pid > 0 and not _pid_alive(pid):
                lock.unlink(missing_ok=True)  # left by a process that died
                continue
            raise OutputExistsError(
                f"another run is writing {out} (lock file {lock}, process "
                f"{pid if pid > 0 else 'unknown'}); wait for it, or delete the lock file "
                "if no run is going on"
            ) from None
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{os.getpid()}\n")
        break
    else:  # pragma: no cover
        raise OutputExistsError(f"could not take the lock {lock}")
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)
