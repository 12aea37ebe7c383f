"""Outputs unchanged by a refactor: decks, analysis CSVs and the report's numbers.csv against tests/golden/.

tests/golden/make_golden.py wrote the fixtures with the code before the refactor; here the same functions run the
current code. Decks must be byte-identical; tables must have the same columns and rows, text cells equal and
numbers equal to rtol 1e-9 (issue 19's rule for the analysis: "tables equal to today's to 1e-9 relative"), so that
the correlation kernel may change its arithmetic (shared transforms, block lengths) but not its numbers. Where the
fixture holds an exact 0 (an MSD at lag 0, r_lo of the first bin) the value may differ from 0 by 1e-12 of its
column's largest |value|. The report's value columns (paper_value, simulated_value) mix numbers and text: each
cell's text around its numbers must be equal and the numbers equal to rtol 1e-9.

Iterative fits are the exception: v_theta(r)'s exponential and gaussian fits (profile_fit.csv and their rows of
numbers.csv) and the random walk's fitted c1, c2 and everything made from them (the numbers.csv rows named
"walk ...") stop at the optimiser's tolerance (scipy's curve_fit: ftol = xtol = 1.5e-8), so their last digits move
with scipy's version (1.17.1 against the fixtures' scipy: up to 1e-7 in the profile fits, 1.4e-5 in the walk's
D_rtheta). They are held to FIT_RTOL = 1e-4, far below any error bar they carry.
"""
from __future__ import annotations

import importlib.util
import io
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

GOLDEN = Path(__file__).resolve().parent / "golden"
_spec = importlib.util.spec_from_file_location("make_golden", GOLDEN / "make_golden.py")
make_golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_golden)


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    work = tmp_path_factory.mktemp("golden")
    return work, make_golden.build(work)


RTOL = 1e-9  # issue 19: tables equal to today's to 1e-9 relative
FIT_RTOL = 1e-4  # iterative fits (module docstring)
FIT_TABLES = ("profile_fit.csv",)
FIT_ROWS = re.compile(r"^(exponential|gaussian) fit\b|^walk\b")  # numbers.csv quantities that come from an iterative fit
ZERO_ATOL = 1e-12  # where the fixture is exactly 0: |value| <= this x the column's largest |value|
VALUE_COLUMNS = ("paper_value", "simulated_value")  # numbers.csv's columns of numbers mixed with text
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def assert_close(got: np.ndarray, want: np.ndarray, what: str, rtol: float = RTOL) -> None:
    """got equal to want to rtol (NaN where NaN); where want is exactly 0, |got| <= ZERO_ATOL x max |want|."""
    got, want = np.asarray(got, float), np.asarray(want, float)
    finite = want[np.isfinite(want)]
    scale = np.max(np.abs(finite)) if finite.size else 0.0
    atol = np.where(want == 0, ZERO_ATOL * scale, 0.0)
    bad = ~((np.isnan(got) & np.isnan(want)) | (got == want) | (np.abs(got - want) <= atol + rtol * np.abs(want)))
    assert not bad.any(), (f"{what}: {int(bad.sum())} of {bad.size} values differ by more than rtol {rtol:g}, e.g. "
                           f"{got[bad][:3].tolist()} against {want[bad][:3].tolist()}")


def assert_same_cells(got: pd.Series, want: pd.Series, what: str, rtol: float = RTOL) -> None:
    """Text cells with numbers in them: the text around the numbers equal, the numbers equal to rtol."""
    g, w = got.fillna("").astype(str).tolist(), want.fillna("").astype(str).tolist()
    assert [_NUMBER.sub("#", x) for x in g] == [_NUMBER.sub("#", x) for x in w], f"{what}: text differs"
    num = lambda cells: [float(v) for x in cells for v in _NUMBER.findall(x)]  # noqa: E731
    assert_close(num(g), num(w), what, rtol)


def assert_same_table(got: pd.DataFrame, want: pd.DataFrame, name: str, rtol: float = RTOL) -> None:
    """Same columns, same rows, text equal, numbers equal to rtol (NaN where NaN; see the module docstring)."""
    assert list(got.columns) == list(want.columns), f"{name}: columns differ"
    assert got.shape == want.shape, f"{name}: shape {got.shape} != {want.shape}"
    for c in want.columns:
        g, w = got[c], want[c]
        if pd.api.types.is_numeric_dtype(w) and pd.api.types.is_numeric_dtype(g):
            assert_close(g.to_numpy(float), w.to_numpy(float), f"{name}: column {c}", rtol)
        elif c in VALUE_COLUMNS:
            assert_same_cells(g, w, f"{name}: column {c}", rtol)
        else:
            assert g.fillna("").astype(str).tolist() == w.fillna("").astype(str).tolist(), f"{name}: column {c}"


@pytest.mark.parametrize("name", sorted(make_golden.DECKS))
def test_rendered_decks_are_byte_identical(made, name):
    _, out = made
    for f in make_golden.DECK_FILES:
        assert (out["decks"][name] / f).read_bytes() == (GOLDEN / "decks" / name / f).read_bytes(), f"{name}/{f}"


def test_analysis_csvs_equal_the_golden(made):
    _, out = made
    want = sorted(p.name for p in (GOLDEN / "analysis").glob("*.csv"))
    assert sorted(p.name for p in out["analysis"].glob("*.csv")) == want
    assert len(want) == 12
    for f in want:
        assert_same_table(pd.read_csv(out["analysis"] / f), pd.read_csv(GOLDEN / "analysis" / f), f,
                          FIT_RTOL if f in FIT_TABLES else RTOL)


def test_report_numbers_equal_the_golden(made):
    work, out = made
    got = pd.read_csv(io.StringIO(make_golden.normalised(out["report"] / "numbers.csv", work)))
    want = pd.read_csv(GOLDEN / "report" / "numbers.csv")
    assert len(want) > 40
    fit = want["quantity"].str.contains(FIT_ROWS).to_numpy()
    assert 10 <= fit.sum() < len(want) - 30, want["quantity"][fit].tolist()  # the kernel's rows stay at 1e-9
    assert (got["quantity"] == want["quantity"]).all()
    assert_same_table(got[~fit].reset_index(drop=True), want[~fit].reset_index(drop=True), "numbers.csv")
    assert_same_table(got[fit].reset_index(drop=True), want[fit].reset_index(drop=True), "numbers.csv fits", FIT_RTOL)


@pytest.mark.parametrize("table,column", [("diffusivity.csv", "D_rr"), ("vacf.csv", "c_rr"), ("msd.csv", "msd_tt")])
def test_the_comparison_fails_on_a_1e8_relative_change(table, column):
    want = pd.read_csv(GOLDEN / "analysis" / table)
    assert_same_table(want.copy(), want, table)
    ok = want.copy()
    ok.loc[2, column] *= 1 + 1e-10
    assert_same_table(ok, want, table)
    bad = want.copy()
    bad.loc[2, column] *= 1 + 1e-8
    with pytest.raises(AssertionError):
        assert_same_table(bad, want, table)


def test_the_comparison_fails_off_an_exact_zero():
    want = pd.read_csv(GOLDEN / "analysis" / "msd.csv")
    assert want.loc[0, "msd_rr"] == 0
    ok, bad = want.copy(), want.copy()
    ok.loc[0, "msd_rr"] = 1e-13 * want["msd_rr"].abs().max()
    assert_same_table(ok, want, "msd.csv")
    bad.loc[0, "msd_rr"] = 1e-10 * want["msd_rr"].abs().max()
    with pytest.raises(AssertionError):
        assert_same_table(bad, want, "msd.csv")


def test_the_report_comparison_fails_on_a_1e8_change_of_a_number_in_text():
    want = pd.read_csv(GOLDEN / "report" / "numbers.csv")
    row = want.index[want["simulated_value"] == "1.1904761904761902"][0]
    assert_same_table(want.copy(), want, "numbers.csv")
    bad = want.copy()
    bad.loc[row, "simulated_value"] = repr(float(want.loc[row, "simulated_value"]) * (1 + 1e-8))
    with pytest.raises(AssertionError):
        assert_same_table(bad, want, "numbers.csv")
    ok = want.copy()
    ok.loc[row, "simulated_value"] = repr(float(want.loc[row, "simulated_value"]) * (1 + 1e-10))
    assert_same_table(ok, want, "numbers.csv")
    text = want.copy()
    text.loc[row, "note"] = "changed"
    with pytest.raises(AssertionError):
        assert_same_table(text, want, "numbers.csv")
    span = want.copy()
    span.loc[want["simulated_value"] == "5–30 s", "simulated_value"] = "5-30 s"
    with pytest.raises(AssertionError):
        assert_same_table(span, want, "numbers.csv")
