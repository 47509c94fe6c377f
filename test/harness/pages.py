"""Reading the report pages back in tests: the numbers a page carries (every ``data-value``, and the ends of each
interval, ``data-low`` and ``data-high``, in order), its cushion rows and its ``<code>`` texts (the command that
made it)."""

from __future__ import annotations

import html.parser


class PageNumbers(html.parser.HTMLParser):
    """The cushions of a page's table, every number it carries (``data-value``, in order) and its command."""

    def __init__(self) -> None:
        super().__init__()
        self.cushions: list[str] = []
        self.values: list[str] = []
        self.codes: list[str] = []
        self._code = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "tr" and "data-cushion" in a:
            self.cushions.append(a["data-cushion"])
        for key in ("data-value", "data-low", "data-high"):
            if key in a:
                self.values.append(a[key])
        self._code = tag == "code"

    def handle_data(self, data):
        if self._code:
            self.codes.append(data)
            self._code = False
