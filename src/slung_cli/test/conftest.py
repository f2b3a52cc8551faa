"""Fixtures the CLI's tests share."""

from __future__ import annotations

import pytest


@pytest.fixture
def readgssi(monkeypatch):
    """Return readgssi, able to read a DZG under pandas 2 (0.0.22 calls ``DataFrame.append``)."""
    import pandas as pd
    import readgssi as module

    if not hasattr(pd.DataFrame, "append"):
        monkeypatch.setattr(
            pd.DataFrame,
            "append",
            lambda self, row, ignore_index=True: pd.concat(
                [self, pd.DataFrame([row])], ignore_index=ignore_index
            ),
            raising=False,
        )
    return module
