"""ROS domain ids of the runs slung starts, within a span the environment may narrow.

Every domain slung picks for itself — ``slung run``'s default ``--domain-id``, the Dask graph
tasks', the in-process test harness's — lies in ``SLUNG_DOMAINS`` = ``first-last`` (default
1-101: the ids Linux serves without clashing with its ephemeral ports). Processes given disjoint
spans (two users on one network, two test workers on one machine) never share a domain.
"""

from __future__ import annotations

import os

#: The default span: ROS 2's domain ids whose ports stay below Linux's ephemeral range.
DEFAULT_SPAN = (1, 101)
ENVIRONMENT = "SLUNG_DOMAINS"


def span() -> tuple[int, int]:
    """Return the first and last domain id slung may pick (``SLUNG_DOMAINS``, else 1-101)."""
    text = os.environ.get(ENVIRONMENT, "").strip()
    if not text:
        return DEFAULT_SPAN
    try:
        first, last = (int(v) for v in text.split("-"))
    except ValueError:
        raise ValueError(f"{ENVIRONMENT} must read first-last (e.g. 1-50), got {text!r}") from None
    if not 0 <= first <= last <= 232:
        raise ValueError(f"{ENVIRONMENT} must lie within ROS 2's domain ids 0-232, got {text!r}")
    return first, last


def span_size() -> int:
    """Return how many domain ids the span holds."""
    first, last = span()
    return last - first + 1


def domain_at(offset: int) -> int:
    """Return the span's domain ``offset`` places after its first, wrapping around."""
    return span()[0] + offset % span_size()
