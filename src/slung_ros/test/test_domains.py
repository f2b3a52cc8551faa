"""The span of ROS domains slung picks from: the environment narrows it, picks wrap inside it."""

from __future__ import annotations

import pytest

from slung_ros import domains


def test_without_a_span_the_linux_safe_ids_1_to_101(monkeypatch):
    monkeypatch.delenv(domains.ENVIRONMENT, raising=False)
    assert domains.span() == (1, 101) and domains.span_size() == 101
    assert domains.domain_at(0) == 1 and domains.domain_at(100) == 101
    assert domains.domain_at(101) == 1


def test_a_span_keeps_every_pick_inside_it(monkeypatch):
    monkeypatch.setenv(domains.ENVIRONMENT, "51-60")
    picks = {domains.domain_at(k) for k in range(-25, 1000)}
    assert picks == set(range(51, 61))


@pytest.mark.parametrize("text", ["51", "a-b", "60-51", "200-240"])
def test_a_malformed_span_is_refused_with_its_name(monkeypatch, text):
    monkeypatch.setenv(domains.ENVIRONMENT, text)
    with pytest.raises(ValueError, match=domains.ENVIRONMENT):
        domains.span()
