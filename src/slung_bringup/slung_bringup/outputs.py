"""Output directories of runs: nothing overwritten by surprise, nothing half-written left behind.

A run is recorded into a staging directory beside its output directory (``.NAME.staging-XXXX``)
and moved into place only when it has ended. A refused run removes its staging directory and
leaves the output directory byte for byte as it was; an earlier run is replaced only when asked.
A staging directory keeps the pid of the run that owns it, so that one left behind by a run that
was killed outright (``kill -9``, a power cut) can be told from one in use, named by the next run
into the same output directory, and recovered (``slung bag recover DIR``).
"""

from __future__ import annotations

import os
import pathlib
import shutil
import tempfile

#: What ``slung run`` writes into an output directory (the figures are the *.png files).
RUN_ITEMS = ("bag", "summary.json", "report.md")
#: The file in a staging directory that names the process recording into it.
OWNER_FILE = ".owner"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: alive
        return True
    return True


class RunDirectory:
    """The output directory of one run (``slung run --out``)."""

    def __init__(self, path: pathlib.Path):
        self.path = pathlib.Path(path)

    def holds_run(self) -> bool:
        """Whether the directory holds the outputs of an earlier run."""
        return any((self.path / item).exists() for item in RUN_ITEMS)

    @property
    def _staging_prefix(self) -> str:
        return f".{self.path.name}.staging-"

    def staging(self) -> pathlib.Path:
        """Create and return a staging directory beside the output directory, owned by us."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        staging = pathlib.Path(tempfile.mkdtemp(prefix=self._staging_prefix, dir=self.path.parent))
        (staging / OWNER_FILE).write_text(f"{os.getpid()}\n")
        return staging

    def leftovers(self) -> list[pathlib.Path]:
        """Return the staging directories of runs into this directory that died, newest first.

        A staging directory is left over when the process named in its owner file is gone (or
        it names none).
        """
        found = []
        for candidate in self.path.parent.glob(self._staging_prefix + "*"):
            owner = candidate / OWNER_FILE
            try:
                pid = int(owner.read_text().strip())
            except (OSError, ValueError):
                pid = None
            if candidate.is_dir() and (pid is None or not _alive(pid)):
                found.append(candidate)
        return sorted(found, key=lambda p: p.stat().st_mtime, reverse=True)

    def discard(self, staging: pathlib.Path) -> None:
        """Remove a staging directory (a refused run)."""
        shutil.rmtree(staging, ignore_errors=True)

    def replace_with(self, staging: pathlib.Path) -> None:
        """Move the staged run into the output directory, replacing an earlier run's outputs.

        Other files in the output directory stay where they are.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        for item in self._run_outputs():
            if item.is_dir():
                shutil.rmtree(item)
            else:
                item.unlink()
        (staging / OWNER_FILE).unlink(missing_ok=True)
        for item in staging.iterdir():
            os.replace(item, self.path / item.name)
        staging.rmdir()

    def _run_outputs(self) -> list[pathlib.Path]:
        items = [self.path / name for name in RUN_ITEMS if (self.path / name).exists()]
        return items + sorted(self.path.glob("*.png"))
