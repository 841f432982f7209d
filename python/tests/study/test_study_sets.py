"""Two preset sets: the ``presets`` column, Table 2 per set, the comparison of the sets per state
(within and between subjects) checked number by number against scipy on an independent reading
of the file, the degenerate cases, the simulation of two sets and the command end to end."""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats
from statsmodels.stats.diagnostic import lilliefors
from statsmodels.stats.multitest import multipletests
from study_helpers import study_cli as cli

from respira.library import PRESET_SETS, STATES
from respira.study import compare, data, simulate, table
from respira.study import stats as st

FIRST, SECOND = PRESET_SETS
EXACT = {"rel": 1e-12, "abs": 1e-14}  # machine precision, as far as the same doubles go


# ----- helpers ------------------------------------------------------------------------------
def sim_rows(participants: int, seed: int, design: str = "within", presets=PRESET_SETS) -> list[data.Rating]:
    return simulate.simulate(participants, seed, tuple(presets), design)


def write_rows(path: Path, ratings, presets: bool | None = None) -> Path:
    with open(path, "w", encoding="utf-8", newline="") as f:
        data.write(ratings, f, presets)
    return path


def table_of(ratings, presets: bool | None = None) -> list[list[str]]:
    buf = io.StringIO()
    data.write(ratings, buf, presets)
    return list(csv.reader(io.StringIO(buf.getvalue())))


def write_table(path: Path, rows: list[list[str]]) -> Path:
    with open(path, "w", encoding="utf-8", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)
    return path


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def independent_d(path: Path) -> dict[str, dict[str, dict[str, float]]]:
    """set → state → participant → expressive − control, read with the csv module."""
    by: dict[tuple[str, str, str], dict[str, int]] = {}
    order: list[str] = []
    with open(path, encoding="utf-8", newline="") as f:
        for row in csv.DictReader(f):
            key = (row.get("presets") or FIRST, row["state"], row["participant"])
            by.setdefault(key, {})[row["condition"]] = int(row["rating"])
            if row["participant"] not in order:
                order.append(row["participant"])
    out: dict[str, dict[str, dict[str, float]]] = {}
    for p in order:
        for (ps, state, who), c in by.items():
            if who == p and len(c) == 2:
                out.setdefault(ps, {}).setdefault(state, {})[p] = float(c["expressive"] - c["control"])
    return out


def lilliefors_passes(x: np.ndarray, alpha: float = 0.05) -> bool:
    """The main table's normality rule: Lilliefors p (Dallal–Wilkinson, or statsmodels' table
    where the two fall on different sides of α) ≥ α; fewer than 4 values or constant: fails."""
    x = np.asarray(x, float)
    if len(x) < 4 or np.ptp(x) == 0:
        return False
    approx = lilliefors(x, dist="norm", pvalmethod="approx")[1]
    tab = lilliefors(x, dist="norm", pvalmethod="table")[1]
    return (tab if (approx < alpha) != (tab < alpha) else approx) >= alpha


def within_expected(d1: np.ndarray, d2: np.ndarray, test: str | None = None) -> dict[str, float | str]:
    diff = d2 - d1
    if test is None:
        test = "t" if lilliefors_passes(diff) else "wilcoxon"
    if test == "t":
        res = stats.ttest_rel(d2, d1)
        t = float(res.statistic)
        return {
            "test": "t",
            "statistic": t,
            "df": float(res.df),
            "p": res.pvalue,
            "r": math.sqrt(t * t / (t * t + res.df)),
        }
    res = stats.wilcoxon(d2, d1, zero_method="wilcox", correction=False, method="approx")
    nonzero = diff[diff != 0]
    ranks = stats.rankdata(np.abs(nonzero))
    lead = ranks[nonzero > 0].sum() - ranks[nonzero < 0].sum()  # + when the second set's d is larger
    return {
        "test": "wilcoxon",
        "statistic": math.copysign(abs(float(res.zstatistic)), lead) if lead else 0.0,
        "p": res.pvalue,
        "r": abs(float(res.zstatistic)) / math.sqrt(len(d1)),
    }


def between_expected(d1: np.ndarray, d2: np.ndarray, test: str | None = None) -> dict[str, float | str]:
    if test is None:
        test = "welch" if lilliefors_passes(d1) and lilliefors_passes(d2) else "mann-whitney"
    if test == "welch":
        res = stats.ttest_ind(d2, d1, equal_var=False)
        t = float(res.statistic)
        return {
            "test": "welch",
            "statistic": t,
            "df": float(res.df),
            "p": res.pvalue,
            "r": math.sqrt(t * t / (t * t + res.df)),
        }
    res = stats.mannwhitneyu(d2, d1, alternative="two-sided", method="asymptotic", use_continuity=False)
    z = math.copysign(stats.norm.isf(res.pvalue / 2), res.statistic - len(d1) * len(d2) / 2)
    return {
        "test": "mann-whitney",
        "statistic": z,
        "p": res.pvalue,
        "r": abs(z) / math.sqrt(len(d1) + len(d2)),
        "u": float(res.statistic),
    }


def check(res: compare.StateComparison, expected: dict[str, float | str]) -> None:
    assert res.test == expected["test"], (res.state, res.reason)
    assert res.p == pytest.approx(expected["p"], **EXACT), res.state
    assert res.r == pytest.approx(expected["r"], **EXACT), res.state
    if res.test in ("t", "welch"):
        assert res.statistic == pytest.approx(expected["statistic"], **EXACT)
        assert res.df == pytest.approx(expected["df"], **EXACT)
    else:  # Z from the p: as exact as the inverse normal is
        assert res.statistic == pytest.approx(expected["statistic"], rel=1e-9, abs=1e-12), res.state
    if "u" in expected:
        assert res.u == expected["u"]


@pytest.fixture(scope="module")
def within41(tmp_path_factory) -> Path:
    return write_rows(tmp_path_factory.mktemp("within") / "within.csv", sim_rows(41, 17))


@pytest.fixture(scope="module")
def between40(tmp_path_factory) -> Path:
    return write_rows(tmp_path_factory.mktemp("between") / "between.csv", sim_rows(40, 2, "between"))


# ----- the column -----------------------------------------------------------------------------
def test_bad_presets_values_are_errors_with_their_line(tmp_path, capsys):
    rows = table_of(sim_rows(2, 1, presets=(FIRST,)), presets=True)
    assert rows[0][-1] == "presets"
    rows[3][-1] = "paper2011"
    rows[5][-1] = ""
    rows[7][-1] = " Respira2026 "
    code, out, err = run(capsys, "analyze", str(write_table(tmp_path / "bad.csv", rows)))
    assert code == 2 and out == "" and "Traceback" not in err
    assert "bad.csv line 4: unknown presets 'paper2011' (one of paper2010, respira2026)" in err
    assert "bad.csv line 6: unknown presets ''" in err
    assert "bad.csv line 8: unknown presets 'Respira2026'" in err  # spaces stripped, case kept


def test_a_file_without_the_column_is_paper2010_and_reads_as_before(tmp_path, capsys):
    ratings = simulate.simulate(6, 3)
    old = write_rows(tmp_path / "old.csv", ratings)
    assert old.read_text().splitlines()[0] == ",".join(data.COLUMNS)  # all paper2010: no column
    new = write_rows(tmp_path / "new.csv", ratings, presets=True)
    assert new.read_text().splitlines()[0] == ",".join(data.COLUMNS) + ",presets"
    a, b = data.load(old), data.load(new)
    assert a.presets == b.presets == (FIRST,)
    assert {r.presets for r in a.ratings} == {FIRST}
    assert [(r.participant, r.state, r.condition, r.rating) for r in a.ratings] == [
        (r.participant, r.state, r.condition, r.rating) for r in b.ratings
    ]
    code1, out1, err1 = run(capsys, "analyze", str(old))
    code2, out2, err2 = run(capsys, "analyze", str(new))
    assert code1 == code2 == 0
    assert out1.replace("old.csv", "X") == out2.replace("new.csv", "X")
    assert out1.startswith("**Table 2. Descriptive") and "Table 3" not in out1
    assert err1.replace("old.csv", "X") == err2.replace("new.csv", "X")


def test_one_set_of_respira2026_is_labelled_and_otherwise_the_same(tmp_path, capsys):
    ratings = sim_rows(41, 4, presets=(SECOND,))
    path = write_rows(tmp_path / "r.csv", ratings)
    code, out, _ = run(capsys, "analyze", str(path))
    assert code == 0 and "Table 3" not in out
    assert out.startswith("**Table 2 (preset set respira2026). Descriptive statistics")
    # the same ratings as paper2010 rows: the same table but for the label
    relabelled = [data.Rating(*(getattr(r, f) for f in data.Rating.__slots__[:-1]), FIRST) for r in ratings]
    other = write_rows(tmp_path / "p.csv", relabelled, presets=False)
    code, plain, _ = run(capsys, "analyze", str(other))
    assert out.replace(" (preset set respira2026)", "").replace("r.csv", "p.csv") == plain


def test_duplicates_and_pairs_are_per_set(tmp_path, capsys):
    rows = table_of(sim_rows(3, 5), presets=True)
    d = data.load(write_table(tmp_path / "ok.csv", rows))
    assert d.presets == PRESET_SETS and len(d.ratings) == 3 * 56 and d.incomplete == ()
    # the same (participant, state, condition) in the other set is not a duplicate; in the same set it is
    i = next(k for k, r in enumerate(rows[1:], 1) if r[-1] == FIRST)
    copy = list(rows[i])
    copy[3] = "99"  # a free position
    code, _, err = run(capsys, "analyze", str(write_table(tmp_path / "dup.csv", [*rows, copy])))
    assert code == 2
    assert (
        f"dup.csv line {len(rows) + 1}: duplicate rating of participant {copy[0]!r}, {copy[1]}, {copy[2]} "
        f"({FIRST}) (first on line {i + 1})"
    ) in err
    # one condition missing in one set: incomplete in that set only
    j = next(k for k, r in enumerate(rows[1:], 1) if r[-1] == SECOND and r[0] == "P002")
    gone = rows[j]
    inc = data.load(write_table(tmp_path / "inc.csv", rows[:j] + rows[j + 1 :]))
    (only,) = inc.incomplete
    assert (only.participant, only.state, only.presets) == ("P002", gone[1], SECOND)
    assert inc.subset(FIRST).incomplete == ()
    code, _, err = run(capsys, "analyze", str(write_table(tmp_path / "inc.csv", rows[:j] + rows[j + 1 :])))
    assert code == 0
    assert (
        f"rated only the {'control' if gone[2] == 'expressive' else 'expressive'} condition "
        f"of {gone[1]} ({SECOND})" in err
    )
    code, _, err = run(capsys, "analyze", str(tmp_path / "inc.csv"), "--require-complete")
    assert code == 2 and f"rated {gone[1]} ({SECOND})" in err


def test_analyze_refuses_a_file_of_two_sets_and_pairs_needs_a_subset(within41):
    d = data.load(within41)
    with pytest.raises(ValueError, match="analyze_sets"):
        st.analyze(d)
    with pytest.raises(ValueError, match="subset"):
        d.pairs("joy")
    assert d.subset(FIRST).pairs("joy").n == 41
    with pytest.raises(ValueError, match="two preset sets"):
        compare.compare(d.subset(FIRST))


# ----- the comparison against scipy -------------------------------------------------------------
def test_within_every_number_matches_scipy(within41):
    analysis = st.analyze_sets(data.load(within41))
    c = analysis.comparison
    assert c.design == "within" and (c.in_both, c.left_out) == (41, 0)
    assert [a.presets for a in analysis.sets] == list(PRESET_SETS)
    ind = independent_d(within41)
    tests = set()
    for res in c.results:
        a, b = ind[FIRST][res.state], ind[SECOND][res.state]
        ids = [p for p in a if p in b]
        d1, d2 = np.array([a[p] for p in ids]), np.array([b[p] for p in ids])
        assert res.n == 41 and res.participants == tuple(ids)
        assert res.first_mean == pytest.approx(d1.mean(), **EXACT)
        assert res.second_mean == pytest.approx(d2.mean(), **EXACT)
        assert res.difference == pytest.approx(d2.mean() - d1.mean(), **EXACT)
        check(res, within_expected(d1, d2))
        tests.add(res.test)
    assert tests == {"t", "wilcoxon"}  # both branches of the choice are exercised
    finite = [r.p for r in c.results if math.isfinite(r.p)]
    assert [r.p_holm for r in c.results] == pytest.approx(
        list(multipletests(finite, method="holm")[1]), **EXACT
    )
    # each set's Table 2 is the analysis of that set alone
    for a in analysis.sets:
        alone = st.analyze(data.load(within41).subset(a.presets))
        assert [r.p for r in a.results] == [r.p for r in alone.results]


@pytest.mark.parametrize("forced", ["t", "wilcoxon"])
def test_within_forced_tests_match_scipy(within41, forced):
    c = compare.compare(data.load(within41), st.Settings(test=forced))
    ind = independent_d(within41)
    for res in c.results:
        a, b = ind[FIRST][res.state], ind[SECOND][res.state]
        d1, d2 = np.array(list(a.values())), np.array([b[p] for p in a])
        check(res, within_expected(d1, d2, forced))
        assert res.reason == "forced (--test)"


def test_between_every_number_matches_scipy(between40):
    c = compare.compare(data.load(between40))
    assert c.design == "between" and (c.in_both, c.only_first, c.only_second) == (0, 20, 20)
    ind = independent_d(between40)
    tests = set()
    for res in c.results:
        d1 = np.array(list(ind[FIRST][res.state].values()))
        d2 = np.array(list(ind[SECOND][res.state].values()))
        assert (res.n_first, res.n_second, res.n) == (20, 20, 40)
        assert res.first_mean == pytest.approx(d1.mean(), **EXACT)
        assert res.second_mean == pytest.approx(d2.mean(), **EXACT)
        check(res, between_expected(d1, d2))
        tests.add(res.test)
    assert tests == {"welch", "mann-whitney"}


@pytest.mark.parametrize("forced", ["t", "wilcoxon"])
def test_between_forced_tests_match_scipy(between40, forced):
    c = compare.compare(data.load(between40), st.Settings(test=forced))
    ind = independent_d(between40)
    for res in c.results:
        d1 = np.array(list(ind[FIRST][res.state].values()))
        d2 = np.array(list(ind[SECOND][res.state].values()))
        expected = between_expected(d1, d2, {"t": "welch", "wilcoxon": "mann-whitney"}[forced])
        check(res, expected)
        if forced == "wilcoxon":  # U of either orientation, as scipy gives it
            assert res.u + stats.mannwhitneyu(d1, d2).statistic == len(d1) * len(d2)


def test_mann_whitney_with_ties_against_scipy():
    rng = np.random.default_rng(5)
    for n1, n2 in ((3, 3), (5, 9), (30, 17), (200, 150)):
        x = rng.integers(-4, 5, n1).astype(float)
        y = rng.integers(-3, 6, n2).astype(float)
        mw = compare.mann_whitney(x, y)
        ref = stats.mannwhitneyu(y, x, alternative="two-sided", method="asymptotic", use_continuity=False)
        assert mw.u == ref.statistic and mw.p == pytest.approx(ref.pvalue, **EXACT)
        assert abs(mw.z) == pytest.approx(stats.norm.isf(ref.pvalue / 2), rel=1e-9)


def test_mixed_design_tests_those_in_both_and_says_how_many_are_left_out(tmp_path, capsys):
    within = sim_rows(30, 8)
    extra = [r for r in sim_rows(36, 8, "between") if r.participant > "P030"]  # 6 in one set only
    path = write_rows(tmp_path / "mixed.csv", within + extra)
    c = compare.compare(data.load(path))
    assert (
        c.design == "within"
        and c.mixed
        and (c.in_both, c.only_first, c.only_second, c.left_out) == (30, 3, 3, 6)
    )
    assert all(r.n == 30 for r in c.results)
    code, out, err = run(capsys, "analyze", str(path))
    assert code == 0
    assert (
        "respira study: comparison: within subjects on the 30 participants who rated both sets; 6 left out "
        "(3 rated only paper2010, 3 rated only respira2026)"
    ) in err
    assert "30 participants rated both sets, 6 rated one only and are left out" in out


# ----- degenerate data ----------------------------------------------------------------------------
def test_one_participant_says_too_few_in_the_table_and_on_stderr(tmp_path, capsys):
    path = write_rows(tmp_path / "one.csv", sim_rows(1, 2))
    code, out, err = run(capsys, "analyze", str(path))
    assert code == 0
    t3 = out[out.index("**Table 3") :]
    assert t3.count("| – | – | – (–) | 1 |") == 14
    assert "too few pairs for a test (n = 1; at least 3)" in t3
    assert err.count("respira study: comparison, ") == 14
    path = write_rows(tmp_path / "two.csv", sim_rows(4, 2, "between"))
    c = compare.compare(data.load(path))
    assert all(r.test == "" and "too few participants for a test (n = 2 and 2" in r.reason for r in c.results)


def _set_state(ratings, state: str, presets: str, control: int, expressive: int) -> list[data.Rating]:
    """The ratings with every rating of the state in the set replaced: d = expressive − control."""
    value = {"control": control, "expressive": expressive}
    return [
        data.Rating(
            r.participant,
            r.state,
            r.condition,
            r.position,
            value[r.condition],
            r.response_time_ms,
            r.rated_at,
            0,
            r.presets,
        )  # fmt: skip
        if (r.state, r.presets) == (state, presets)
        else r
        for r in ratings
    ]


def test_all_equal_paired_differences(tmp_path, capsys):
    base = sim_rows(12, 6)
    # joy: d = 0 in the first set, d = 2 in the second for everyone → every difference is 2
    rows = _set_state(_set_state(base, "joy", FIRST, 4, 4), "joy", SECOND, 4, 6)
    # fear: d = 1 in both sets for everyone → every difference is 0
    rows = _set_state(_set_state(rows, "fear", FIRST, 3, 4), "fear", SECOND, 5, 6)
    path = write_rows(tmp_path / "equal.csv", rows)
    c = compare.compare(data.load(path))
    joy, fear = c["joy"], c["fear"]
    assert (
        joy.difference == 2.0
        and joy.test == "wilcoxon"
        and joy.reason.startswith("every difference is the same")
    )
    ref = stats.wilcoxon(np.full(12, 2.0), zero_method="wilcox", correction=False, method="approx")
    assert joy.p == pytest.approx(ref.pvalue, **EXACT) and joy.p < 0.001
    assert fear.test == "" and fear.reason.startswith("every difference is 0")
    code, out, err = run(capsys, "analyze", str(path))
    assert code == 0
    t3 = out[out.index("**Table 3") :]
    assert "| Joy<sup>*bc</sup> |" in t3 and "| Fear<sup>c</sup> |" in t3
    assert "Joy: every difference is the same: no variance for the t-test." in t3
    assert "respira study: comparison, fear: every difference is 0" in err
    # forced t: no test where the differences have no variance
    forced = compare.compare(data.load(path), st.Settings(test="t"))
    assert forced["joy"].test == "" and "t-test not computable" in forced["joy"].reason


def test_all_equal_differences_between_subjects():
    same = compare.compare_between("joy", (("a",) * 5, np.full(5, 1.0)), (("b",) * 5, np.full(5, 1.0)))
    assert same.test == "" and "every difference is the same" in same.reason and math.isnan(same.p)
    apart = compare.compare_between("joy", (("a",) * 5, np.full(5, 0.0)), (("b",) * 6, np.full(6, 2.0)))
    assert apart.test == "mann-whitney" and apart.reason.startswith(
        "every difference is the same within each set"
    )
    ref = stats.mannwhitneyu(np.full(6, 2.0), np.full(5, 0.0), method="asymptotic", use_continuity=False)
    assert apart.p == pytest.approx(ref.pvalue, **EXACT) and apart.u == 30.0


# ----- the simulation ---------------------------------------------------------------------------
def test_simulated_designs_have_the_documented_shape():
    within = sim_rows(5, 1)
    assert len(within) == 5 * 56
    for p in {r.participant for r in within}:
        mine = sorted((r for r in within if r.participant == p), key=lambda r: r.position)
        assert [r.position for r in mine] == list(range(1, 57))
        blocks = [r.presets for r in mine]
        assert len(set(blocks[:28])) == 1 and len(set(blocks[28:])) == 1 and set(blocks) == set(PRESET_SETS)
    between = sim_rows(6, 1, "between")
    assert len(between) == 6 * 28
    assert {r.participant: r.presets for r in between} == {
        f"P00{i}": PRESET_SETS[(i - 1) % 2] for i in range(1, 7)
    }
    # paper2010's ratings are those of the one-set simulation; seeded and deterministic
    one = {(r.participant, r.state, r.condition): r.rating for r in simulate.simulate(5, 1)}
    assert {(r.participant, r.state, r.condition): r.rating for r in within if r.presets == FIRST} == one
    assert sim_rows(5, 1) == within and sim_rows(5, 2) != within
    with pytest.raises(ValueError, match="distinct names"):
        simulate.simulate(3, 0, ("paper2010", "paper2010"))
    with pytest.raises(ValueError, match="design"):
        simulate.simulate(3, 0, PRESET_SETS, "crossover")


def test_the_second_sets_model_shifts_the_changed_states_only():
    n = 4000
    first, second = simulate.draw_ratings(n, 3, FIRST), simulate.draw_ratings(n, 3, SECOND)
    for state in STATES:
        d1 = first[state][:, 1] - first[state][:, 0]
        d2 = second[state][:, 1] - second[state][:, 0]
        gain = d2.mean() - d1.mean()
        if state in simulate.SECOND_SET_SHIFT:
            assert gain > 0.25, state
        else:
            assert abs(gain) < 0.12, state
        assert abs(second[state][:, 0].mean() - first[state][:, 0].mean()) < 0.12  # control unchanged
        corr = np.corrcoef(first[state][:, 0], second[state][:, 0])[0, 1]
        assert 0.45 < corr < 0.65, state  # a participant's two sets are alike (latent ρ 0.6)


# ----- the command end to end ---------------------------------------------------------------------
def test_simulate_cli_presets_and_design(tmp_path, capsys):
    code, plain, _ = run(capsys, "simulate", "--participants", "3", "--seed", "4")
    assert code == 0 and plain.splitlines()[0] == ",".join(data.COLUMNS)
    code, explicit, _ = run(
        capsys, "simulate", "--participants", "3", "--seed", "4", "--presets", "paper2010"
    )
    assert explicit.splitlines()[0] == ",".join(data.COLUMNS) + ",presets"
    assert [line.rsplit(",", 1)[0] for line in explicit.splitlines()[1:]] == plain.splitlines()[1:]
    code, both, _ = run(
        capsys, "simulate", "--participants", "3", "--seed", "4", "--presets", "paper2010,respira2026"
    )
    assert code == 0 and len(both.splitlines()) == 1 + 3 * 56
    code, betw, _ = run(
        capsys, "simulate", "--participants", "3", "--presets", "respira2026,paper2010", "--design", "between"
    )
    assert code == 0 and betw.splitlines()[1].endswith(",respira2026")  # P001: the first set named
    for argv, message in (
        (["--presets", "paper2010,paper2010"], "names a set twice"),
        (["--presets", "respira"], "unknown preset set 'respira' (one of paper2010, respira2026)"),
        (["--design", "within"], "--design needs two preset sets"),
        (["--design", "crossover", "--presets", "paper2010,respira2026"], "invalid choice"),
    ):
        code, out, err = run(capsys, "simulate", "--participants", "3", *argv)
        assert code == 2 and out == "" and message in err and "Traceback" not in err


def test_simulate_then_analyze_with_outputs(tmp_path, capsys):
    path = tmp_path / "two.csv"
    code, _, _ = run(
        capsys,
        "simulate",
        "--participants",
        "41",
        "--seed",
        "9",
        "--presets",
        "paper2010,respira2026",
        "-o",
        str(path),
    )
    assert code == 0
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, "analyze", str(path), "-o", str(out_dir))
    assert code == 0
    assert out.count("**Table 2 (preset set ") == 2 and out.index("paper2010). Desc") < out.index(
        "respira2026). Desc"
    )
    t3 = out[out.index("**Table 3. The preset sets compared per state") :]
    assert (
        "| Variables | Mean d paper2010 | Mean d respira2026 | Difference | Test | Statistic | "
        "Sig. 2-sd (r) | N |" in t3
    )
    assert len([line for line in t3.splitlines() if line.startswith("| ") and line.endswith(" 41 |")]) == 14
    c = st.analyze_sets(data.load(path)).comparison
    # comparison.csv: every number at full precision
    rows = list(csv.DictReader(open(out_dir / "comparison.csv", encoding="utf-8")))
    assert tuple(rows[0]) == table.SETS_COLUMNS and [r["state"] for r in rows] == list(STATES)
    for row, res in zip(rows, c.results, strict=True):
        assert row["design"] == "within" and row["test"] == res.test and int(row["n_first"]) == res.n
        for column, value in (
            ("p", res.p),
            ("r", res.r),
            ("statistic", res.statistic),
            ("difference", res.difference),
            ("p_holm", res.p_holm),
        ):
            assert float(row[column]) == value
    # the other files: per-set tables with the set named, plots per set, the comparison in the report
    assert (out_dir / "table2.md").read_text(encoding="utf-8") == out
    t2 = list(csv.reader(open(out_dir / "table2.csv", encoding="utf-8")))
    assert t2[0][0] == "Presets" and [r[0] for r in t2[1:]] == [FIRST] * 14 + [SECOND] * 14
    results = list(csv.DictReader(open(out_dir / "results.csv", encoding="utf-8")))
    assert len(results) == 28 and results[14]["presets"] == SECOND
    for ps in PRESET_SETS:
        assert sorted(p.stem for p in (out_dir / "plots" / ps).glob("*.png")) == sorted([*STATES, "all"])
    assert (out_dir / "plots" / "comparison.png").stat().st_size > 10_000
    html = (out_dir / "report.html").read_text(encoding="utf-8")
    assert (
        html.index("<h2>The preset sets compared</h2>")
        < html.index('<h2 id="set-paper2010">')
        < html.index('<h2 id="set-respira2026">')
    )
    # Table 3, then per set Table 2, the details and the comparison with the paper: 15 rows each
    assert 'id="comparison"' in html and html.count("<tr>") == 7 * 15
    assert "Table 3. The preset sets compared per state" in (out_dir / "report.md").read_text(
        encoding="utf-8"
    )


def test_mann_whitney_is_not_run_where_no_exact_p_could_be_below_alpha():
    # 3 + 3: the exact test's smallest two-sided p is 2/C(6, 3) = 0.1; the normal approximation
    # would say 0.043 for these (a review found it reported as significant)
    first, second = (
        (("a", "b", "c"), np.array([-1.0, 1.0, 1.0])),
        (("d", "e", "f"), np.array([4.0, 2.0, 2.0])),
    )
    small = compare.compare_between("anger", first, second)
    assert compare.mann_whitney(first[1], second[1]).p < 0.05
    assert stats.mannwhitneyu(second[1], first[1], method="exact").pvalue == pytest.approx(0.1)
    assert small.test == "" and "smallest exact two-sided p is 0.1" in small.reason
    assert not small.significant(0.05)
    # 4 + 4: 2/C(8, 4) = 0.029 < 0.05, so the rank test runs (forced: these pass normality)
    rank = dataclasses.replace(compare.DEFAULTS, test="wilcoxon")
    four = compare.compare_between(
        "anger",
        (("a",) * 4, np.array([-1.0, 1.0, 1.0, 0.0])),
        (("b",) * 4, np.array([4.0, 2.0, 2.0, 3.0])),
        rank,
    )
    assert four.test == "mann-whitney" and math.isfinite(four.p)
