import json

import pytest

from houghcore.assess.metrics import Counts, TableRow, format_table, summary

# The paper's Table I (Cow, Cheburashka, Homer); sizes in kB as printed
PAPER = [
    ("Cow", (2903, 8706, 5804, 185000), (2762, 8177, 5415, 177000)),
    ("Chueburashka", (6669, 20001, 13334, 413000), (5746, 16857, 11114, 350000)),
    ("Homer", (6002, 18000, 12000, 362000), (5899, 17587, 11690, 340000)),
]


def _rows():
    return [TableRow(n, Counts(*b), Counts(*a), 1) for n, b, a in PAPER]


def test_summary_rows_reproduce_the_papers_average_and_std_dev():
    mean, std = summary(_rows())
    # the paper prints Average 5.191 / 15.569 / 10.379 and Std. Dev. 2,009.62 / 6,027.15 / 4,018.10
    assert mean[:3] == pytest.approx([5191.33, 15569.0, 10379.33], abs=0.01)
    assert std[:3] == pytest.approx([2009.62, 6027.15, 4018.10], abs=0.01)
    assert std[4:7] == pytest.approx([1768.64, 5234.87, 3468.57], abs=0.01)


def test_percent_decrease():
    row = _rows()[0]
    assert row.decrease("bytes") == pytest.approx(100 * 8 / 185)
    assert row.decrease("faces") == pytest.approx(100 * 389 / 5804)


def test_formats():
    md = format_table(_rows(), "md")
    assert md.splitlines()[0].startswith("| Model | Orig. #V")
    assert "| Cow | 2,903 | 8,706 | 5,804 | 185kB | 2,762 | 8,177 | 5,415 | 177kB | 4.32 % |" in md
    assert md.splitlines()[-2].startswith("| Average") and md.splitlines()[-1].startswith("| Std. Dev.")
    csv = format_table(_rows(), "csv").splitlines()
    assert len(csv) == 1 + 3 + 2 and csv[1].split(",")[:4] == ["Cow", "2903", "8706", "5804"]
    js = json.loads(format_table(_rows(), "json"))
    assert js["rows"][2]["after"]["faces"] == 11690 and "std_dev" in js
    with pytest.raises(ValueError):
        format_table(_rows(), "xml")
