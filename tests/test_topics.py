"""The topics page and index entries (book/_ext/ch6_topics.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import ch6_pages
import ch6_topics

ROOT = Path(__file__).resolve().parents[1]


def _nb(path: Path, topics) -> Path:
    meta = {} if topics is None else {"ch6": {"topics": topics}}
    path.write_text(json.dumps({"cells": [], "metadata": meta, "nbformat": 4,
                                "nbformat_minor": 5}), encoding="utf-8")
    return path


def test_every_problem_of_the_book_declares_known_topics() -> None:
    problems = ch6_pages.toc_problems(ROOT)
    assert len(problems) == 28
    used = {t for p in problems for t in ch6_topics.topics_of(p)}
    assert used == set(ch6_topics.TOPICS), "a topic no problem shows, or one missing"


def test_the_page_lists_each_topic_with_its_problems(tmp_path: Path) -> None:
    a = _nb(tmp_path / "p6_02_disk.ipynb", ["chatter", "energy"])
    b = _nb(tmp_path / "p6_13_friction.ipynb", ["chatter"])
    text = ch6_topics.page([a, b])
    chatter = text.split("## Dry friction and chatter", 1)[1].split("##", 1)[0]
    assert "[6.2](../problems/p6_02_disk.ipynb), [6.13](../problems/p6_13_friction.ipynb)" \
        in chatter
    assert "## Energy balances" in text and "## Resonance" not in text  # none shows it
    assert text.index("(topic-chatter)=") < text.index("(topic-energy)=")  # TOPICS order
    assert ch6_topics.index_entries(a) == ["Dry friction and chatter; Problem 6.2",
                                           "Energy balances; Problem 6.2"]


@pytest.mark.parametrize("topics, match", [(None, "declares no topics"),
                                           ([], "declares no topics"),
                                           (["chatter", "stifness"],
                                            r"unknown topic\(s\) \['stifness'\]")])
def test_missing_or_unknown_topics_stop_the_build(tmp_path: Path, topics, match) -> None:
    bad = _nb(tmp_path / "p6_05_x.ipynb", topics)
    with pytest.raises(ch6_topics.TopicError, match=match):
        ch6_topics.page([bad])
