"""Report rendering: every referenced image exists and is a valid PNG."""

from html.parser import HTMLParser

import numpy as np

from muarc.report import figures, timefigures
from muarc.report.document import Figure, Section, Table, render_markdown, write_documents

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.src = []
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "img":
            self.src.append(dict(attrs)["src"])


def test_html_and_markdown(tmp_path):
    w = np.logspace(0, 3, 50)
    p = figures.plot_bode(tmp_path / "b.png", w, {"a": 1 / (1j * w)}, title="t")
    sec = Section(
        "S <1>",
        paragraphs=["x & y"],
        tables=[Table("T", ["a", "b"], [["1", "2"]], note="n")],
        figures=[Figure(p.name, "cap")],
    )
    h, m = write_documents(tmp_path, "Title", [sec])
    text = h.read_text()
    assert "S &lt;1&gt;" in text and "x &amp; y" in text
    parser = _Images()
    parser.feed(text)
    assert parser.src == ["b.png"]
    for src in parser.src:
        assert (tmp_path / src).read_bytes()[:8] == PNG_MAGIC
    md = m.read_text()
    assert "| a | b |" in md and "![cap](b.png)" in md
    assert render_markdown("Title", [sec]) == md


def test_all_figure_kinds(tmp_path):
    t = np.linspace(0, 1, 100)
    w = np.logspace(0, 3, 40)
    paths = [
        figures.plot_frf(tmp_path / "f.png", w, 1 / (1j * w) ** 2, w, {"m": 1 / (1j * w) ** 2}),
        figures.plot_mu(tmp_path / "m.png", {"RS": (w, np.ones(40), 0.9 * np.ones(40))}),
        figures.plot_dk_history(tmp_path / "d.png", [("rho=1", [3, 2, 1.5], [4, 3, 2])]),
        timefigures.plot_tracking(tmp_path / "t.png", t, t, {"C1": 1e-6 * t}),
        timefigures.plot_theta(
            tmp_path / "th.png", t, np.ones((100, 4)), true=[1, 1, 1, 1], bounds=([0] * 4, [2] * 4)
        ),
    ]
    for p in paths:
        assert p.read_bytes()[:8] == PNG_MAGIC
        assert p.stat().st_size > 5000
