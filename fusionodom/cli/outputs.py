"""Output directories that are checked before the work and replaced whole after it.

:class:`AtomicOutputDir` is how ``fusionodom run`` writes ``--out``:

* **before the first scan**, the path is checked: not an existing file, not under a
  file, writable, and (without ``--force``) not holding an earlier run; a directory
  that is neither empty nor an earlier run's output (it has ``run.json``, or only
  files a run writes) is never replaced;
* a lock file ``OUT.lock`` beside it makes a second run into the same ``--out``
  refuse while the first is running (a lock left by a dead process is taken over);
* everything is written into a fresh temporary directory beside ``OUT`` and renamed
  into place at the end; the previous output is removed only then. An interrupted
  run leaves the previous output untouched (or none), never a mix of two runs.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType

from fusionodom.errors import ConfigError, OutputExistsError

__all__ = ["AtomicOutputDir", "check_output_dir"]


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


class AtomicOutputDir:
    """A temporary directory beside ``out`` that replaces ``out`` on success.

    Use as a context manager; it yields the temporary directory to write into::

        with AtomicOutputDir(out, owned=OUTPUT_FILES, force=args.force) as tmp:
            write_everything(tmp)
        # out now holds exactly what was written into tmp

    Args:
        out: the final directory.
        owned: names of the files a run writes (see :func:`check_output_dir`).
        force: allow replacing an earlier run's output.
        marker: see :func:`check_output_dir`.
    """

    def __init__(
        self,
        out: str | Path,
        *,
        owned: Iterable[str],
        force: bool = False,
        marker: str | None = None,
    ) -> None:
        self.out = Path(out)
        self.owned = tuple(owned)
        self.force = force
        self.marker = marker
        check_output_dir(self.out, self.owned, force=force, marker=marker)
        self.lock = self.out.with_name(self.out.name + ".lock")
        self.tmp: Path | None = None

    def _acquire(self) -> None:
        self.out.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(2):
            try:
                fd = os.open(self.lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    pid = int(self.lock.read_text().split()[0])
                except (OSError, ValueError, IndexError):
                    pid = -1
                if pid > 0 and not _pid_alive(pid):
                    self.lock.unlink(missing_ok=True)  # left by a process that died
                    continue
                raise OutputExistsError(
                    f"another run is writing {self.out} (lock file {self.lock}, process "
                    f"{pid if pid > 0 else 'unknown'}); wait for it, or delete the lock file "
                    "if no run is going on"
                ) from None
            with os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()}\n")
            return
        raise OutputExistsError(f"could not take the lock {self.lock}")  # pragma: no cover

    def __enter__(self) -> Path:
        self._acquire()
        try:
            # Re-check under the lock: another run may have finished in between.
            check_output_dir(self.out, self.owned, force=self.force, marker=self.marker)
            self.tmp = Path(
                tempfile.mkdtemp(prefix=f".{self.out.name}.partial-", dir=self.out.parent)
            )
            umask = os.umask(0)
            os.umask(umask)
            self.tmp.chmod(0o777 & ~umask)  # mkdtemp's 0700 would outlive the rename
        except BaseException:
            self.lock.unlink(missing_ok=True)
            raise
        return self.tmp

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self.tmp is None:  # __enter__ failed before creating it
            return
        try:
            if exc_type is not None:
                shutil.rmtree(self.tmp, ignore_errors=True)
                return
            old = None
            if self.out.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.old-", dir=self.out.parent))
                os.replace(self.out, old / "out")
            os.replace(self.tmp, self.out)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        finally:
            self.lock.unlink(missing_ok=True)
