"""Output directories of runs: nothing overwritten by surprise, nothing half-written left behind.

A run is recorded into a staging directory beside its output directory and moved into place
only when it has ended. A refused or failed run removes its staging directory and leaves the
output directory byte for byte as it was; an earlier run is replaced only when asked.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import tempfile

#: What ``slung run`` writes into an output directory (the figures are the *.png files).
RUN_ITEMS = ("bag", "summary.json", "report.md")


class RunDirectory:
    """The output directory of one run (``slung run --out``)."""

    def __init__(self, path: pathlib.Path):
        self.path = pathlib.Path(path)

    def holds_run(self) -> bool:
        """Whether the directory holds the outputs of an earlier run."""
        return any((self.path / item).exists() for item in RUN_ITEMS)

    def staging(self) -> pathlib.Path:
        """Create and return an empty staging directory beside the output directory."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        return pathlib.Path(
            tempfile.mkdtemp(prefix=f".{self.path.name}.staging-", dir=self.path.parent)
        )

    def discard(self, staging: pathlib.Path) -> None:
        """Remove a staging directory (a refused or failed run)."""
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
        for item in staging.iterdir():
            os.replace(item, self.path / item.name)
        staging.rmdir()

    def _run_outputs(self) -> list[pathlib.Path]:
        items = [self.path / name for name in RUN_ITEMS if (self.path / name).exists()]
        return items + sorted(self.path.glob("*.png"))
