"""Every number that ppnet.bench.paper quotes equals the paper's LaTeX (tests/data/paper/figures.tex:
the tables and captions, copied from the paper's source)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ppnet.bench import paper

TEX = (Path(__file__).parent / "data" / "paper" / "figures.tex").read_text()
NUM = re.compile(r"\d+(?:\.\d+)?")


def _table(label: str) -> dict[str, list[float]]:
    """Rows of the tabular whose \\label is ``label``: first cell -> the numbers of the other cells."""
    end = TEX.index(f"\\label{{{label}}}")
    start = TEX.rindex("\\begin{tabular}", 0, end)
    rows = {}
    for line in TEX[start:end].split("\\\\"):
        cells = [c.strip() for c in line.replace("\\hline", "").split("&")]
        name = cells[0].split("}")[-1].strip()
        if len(cells) > 1 and name and name != "Model" and name != "Methods":
            rows[name] = [float(v) for v in NUM.findall("&".join(cells[1:]))]
    return rows


def _caption_times(marker: str) -> tuple[list[float], list[float]]:
    caption = next(line for line in TEX.splitlines() if marker in line)
    return ([float(v) for v in re.findall(r"t=(\d+\.\d+)", caption)],
            [float(v) for v in re.findall(r"c=(\d+\.\d+)", caption)])


def test_tables_one_and_two():
    t1, t2 = _table("tab:encoder"), _table("tab:decoder")
    assert {k: tuple(v) for k, v in t1.items()} == paper.TABLE1
    assert {k: tuple(v) for k, v in t2.items()} == paper.TABLE2


def test_table_three():
    t3 = _table("tab:data")
    assert set(t3) == set(paper.TABLE3)
    for name, (gen, _, _, cost, std, success) in paper.TABLE3.items():
        row = t3[name]
        assert row[-3:] == [cost, std, success], name
        assert [float(v) for v in NUM.findall(gen)] == row[:2], name


def test_table_four():
    t4 = _table("tab:mpnet")
    for name, (time, time_std, cost, cost_std, success) in paper.TABLE4.items():
        want = [v for v in (time, time_std, cost, cost_std, success) if v is not None]
        assert t4[name] == want, name


def test_table_five_and_ppnets_cell():
    t5 = _table("tab:algo")
    for name, cells in paper.TABLE5.items():
        assert t5[name] == [v for pair in cells for v in pair], name
    assert t5["PPNet"][-1] == paper.PPNET_TIME_S == 0.015
    assert "15.3ms" in TEX and paper.PPNET_TEXT_TIME_S == 0.0153


@pytest.mark.parametrize("marker, quoted, cost", [
    ("random $ \\mathbb{R}^{2}$ world", paper.FIG5, paper.FIG5_COST),
    ("u-turn environment", paper.FIG6, paper.FIG6_COST),
])
def test_figures_five_and_six(marker, quoted, cost):
    times, costs = _caption_times(marker)
    assert times == [quoted[k] for k in ("PPNet", "RRT*", "IRRT*", "BIT*", "ABIT*")]
    assert costs == [cost]


def test_figure_one():
    times, costs = _caption_times("near-optimal solution in an end-to-end way")
    assert times == [t for t, _ in paper.FIG1.values()] and costs == [c for _, c in paper.FIG1.values()]
