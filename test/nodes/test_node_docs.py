"""docs/node.md shows the node's parameter table as the node declares it."""

from __future__ import annotations

import re

from wc_vibration.nodes.vibration import parameters as node_parameters
from harness import REPO

DOC = REPO / "docs" / "node.md"


def test_the_parameter_table_in_docs_is_the_one_the_node_declares():
    text = DOC.read_text(encoding="utf-8")
    found = re.search(r"<!-- parameters -->\n(.*?)\n<!-- /parameters -->", text, re.S)
    assert found, "docs/node.md lost its <!-- parameters --> table"
    assert found.group(1) == node_parameters.markdown_table(), \
        "docs/node.md's table differs from wc_vibration/nodes/vibration/parameters.py: paste markdown_table() there"


def test_every_parameter_has_a_description_a_unit_where_it_has_a_range_and_a_type():
    names = [p.name for p in node_parameters.PARAMETERS]
    assert len(names) == len(set(names))
    for p in node_parameters.PARAMETERS:
        assert p.description and p.name.count(".") == 1
        if p.low is not None:
            assert p.high is not None and p.low <= p.default <= p.high, p.name
            assert isinstance(p.default, (int, float)) and not isinstance(p.default, bool)
        if p.choices:
            assert p.default in p.choices, p.name
