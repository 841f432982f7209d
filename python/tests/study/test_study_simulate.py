"""The simulation: calibration against Table 2, independent checks of its computations,
reproducibility, and the long format it writes."""

from __future__ import annotations

import io
import math
from collections import Counter

import numpy as np
import pytest
from scipy import stats
from scipy.integrate import quad
from study_helpers import study_cli as cli

from respira.library import STATES
from respira.study import data, simulate
from respira.study import stats as st
from respira.study.paper import TABLE2, N


def test_marginals_reproduce_the_published_means_and_sds_exactly():
    for state, pop in simulate.population().items():
        row = TABLE2[state]
        m = pop.moments
        assert m["control_mean"] == pytest.approx(row.control_mean, abs=1e-8)
        assert m["control_sd"] == pytest.approx(row.control_sd, abs=1e-8)
        assert m["expressive_mean"] == pytest.approx(row.expressive_mean, abs=1e-8)
        assert m["expressive_sd"] == pytest.approx(row.expressive_sd, abs=1e-8)
        assert pop.joint.sum() == pytest.approx(1.0) and np.all(pop.joint >= 0)


def test_population_effects_reproduce_the_published_r():
    for state, pop in simulate.population().items():
        row = TABLE2[state]
        assert abs(pop.r(row.test)) == pytest.approx(row.r, abs=1e-6), state
        assert np.sign(pop.dz) == row.direction or row.direction == 0
    assert simulate.population()["disgust"].source == "median"
    assert {p.source for s, p in simulate.population().items() if s != "disgust"} == {"t", "wilcoxon"}


def test_published_r_and_p_agree_for_the_t_test_rows():
    """The derivation t = r·√(df/(1−r²)) is consistent with the printed two-sided p."""
    for row in TABLE2.values():
        if row.test != "t" or row.r == 0:
            continue
        p = 2 * stats.t.sf(abs(row.implied_t()), N - 1)
        assert p == pytest.approx(row.p, abs=0.004 if row.p > 0 else 0.0005), row.state


def test_rating_probs_equal_a_monte_carlo_of_round_and_clip():
    rng = np.random.default_rng(0)
    x = np.clip(np.rint(rng.normal(2.2, 2.3, 400_000)), 1, 10)
    freq = np.array([np.mean(x == k) for k in range(1, 11)])
    assert simulate.rating_probs(2.2, 2.3) == pytest.approx(freq, abs=0.003)


def test_joint_probs_equal_an_independent_plackett_integration():
    """P(X ≤ a, Y ≤ b) = Φ(a)Φ(b) + ∫₀^ρ φ₂(a, b; r) dr, for a few cells."""
    mu_c, s_c, mu_e, s_e, rho = 5.1, 2.2, 6.3, 2.6, 0.7
    joint = simulate.joint_probs(mu_c, s_c, mu_e, s_e, rho)

    def cdf(a, b):
        if a == -np.inf or b == -np.inf:
            return 0.0
        if a == np.inf:
            return stats.norm.cdf(b)
        if b == np.inf:
            return stats.norm.cdf(a)

        def f(r):
            return math.exp(-(a * a - 2 * r * a * b + b * b) / (2 * (1 - r * r))) / (
                2 * math.pi * math.sqrt(1 - r * r)
            )

        return stats.norm.cdf(a) * stats.norm.cdf(b) + quad(f, 0, rho, epsabs=1e-13)[0]

    def cut(k, mu, s):  # upper cut of rating k
        return np.inf if k == 10 else (k + 0.5 - mu) / s

    def lower(k, mu, s):
        return -np.inf if k == 1 else (k - 0.5 - mu) / s

    for i, j in ((1, 1), (3, 7), (5, 5), (10, 10), (10, 1), (6, 9)):
        a0, a1 = lower(i, mu_c, s_c), cut(i, mu_c, s_c)
        b0, b1 = lower(j, mu_e, s_e), cut(j, mu_e, s_e)
        p = cdf(a1, b1) - cdf(a0, b1) - cdf(a1, b0) + cdf(a0, b0)
        assert joint[i - 1, j - 1] == pytest.approx(p, abs=1e-10)


@pytest.mark.parametrize("state", ["relaxation", "fear", "excitement"])
def test_wilcoxon_limit_equals_a_large_sample_scipy_wilcoxon(state):
    pop = simulate.population()[state]
    x = simulate.draw_ratings(200_000, seed=9)[state]
    z = st.wilcoxon_spss(x[:, 0], x[:, 1]).z
    ref = stats.wilcoxon(x[:, 1], x[:, 0], zero_method="wilcox", correction=False, method="approx")
    assert abs(z) == pytest.approx(abs(ref.zstatistic))
    for convention, n_r in (
        ("pairs", len(x)),
        ("nonzero", int(np.sum(x[:, 0] != x[:, 1]))),
        ("observations", 2 * len(x)),
    ):
        # SE of Z/√N is about 1/√N ≤ 0.0023 here
        assert z / math.sqrt(n_r) == pytest.approx(simulate.wilcoxon_r_limit(pop.joint, convention), abs=0.01)


def test_large_samples_give_the_published_means_sds_and_effects():
    """20 000 participants: SE of a mean ≤ 2.5/√20000 ≈ 0.018 and of an SD ≈ 0.013, so the
    ±0.1 of the brief is more than 5 SE; SE of r ≈ (1 − r²)/√N ≤ 0.007, so ±0.03 is over 4 SE
    (plus the < 0.005 between r at N = 41 and its large-N limit)."""
    ratings = simulate.draw_ratings(20_000, seed=4)
    for state, x in ratings.items():
        row = TABLE2[state]
        c, e = x[:, 0], x[:, 1]
        assert c.min() >= 1 and e.max() <= 10
        assert c.mean() == pytest.approx(row.control_mean, abs=0.1)
        assert e.mean() == pytest.approx(row.expressive_mean, abs=0.1)
        assert np.std(c, ddof=1) == pytest.approx(row.control_sd, abs=0.1)
        assert np.std(e, ddof=1) == pytest.approx(row.expressive_sd, abs=0.1)
        if row.test == "t":
            t = stats.ttest_rel(e, c).statistic
            r = math.sqrt(t * t / (t * t + len(c) - 1))
        else:
            r = st.wilcoxon_spss(c, e).r
        assert r == pytest.approx(row.r, abs=0.03), state


def test_same_seed_same_data_other_seed_other_data_and_prefixes():
    a, b = simulate.simulate(30, seed=3), simulate.simulate(30, seed=3)
    assert a == b
    assert a != simulate.simulate(30, seed=4)
    small, large = simulate.draw_ratings(50, seed=5), simulate.draw_ratings(500, seed=5)
    for state in STATES:
        assert np.array_equal(small[state], large[state][:50])  # a larger sample extends a smaller one


def test_written_format_orders_are_randomised_and_complete():
    rows = simulate.simulate(400, seed=1)
    buf = io.StringIO()
    data.write(rows, buf)
    d = data.read(io.StringIO(buf.getvalue()), "sim.csv")
    assert len(d.participants) == 400 and d.incomplete == ()
    per: dict[str, list[data.Rating]] = {}
    for r in d.ratings:
        per.setdefault(r.participant, []).append(r)
    first_states, control_first = Counter(), 0
    for ratings in per.values():
        ratings.sort(key=lambda r: r.position)
        assert [r.position for r in ratings] == list(range(1, 29))
        assert {(r.state, r.condition) for r in ratings} == {(s, c) for s in STATES for c in data.CONDITIONS}
        for k in range(0, 28, 2):
            assert ratings[k].state == ratings[k + 1].state  # a state's two videos follow each other
            control_first += ratings[k].condition == "control"
        times = [r.rated_at for r in ratings]
        assert times == sorted(times)
        first_states[ratings[0].state] += 1
    assert len(first_states) == 14 and max(first_states.values()) < 60  # about 400/14 ≈ 29 each
    assert 0.45 < control_first / (400 * 14) < 0.55
    assert all(r.rated_at.tzinfo is not None for r in d.ratings)
    assert buf.getvalue().splitlines()[1].endswith("Z")


def test_simulate_cli_writes_csv_and_parameters(tmp_path, capsys):
    assert cli.main(["simulate", "--participants", "3", "--seed", "2"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == ",".join(data.COLUMNS) and len(out.splitlines()) == 1 + 3 * 28
    path = tmp_path / "s.csv"
    assert cli.main(["simulate", "--participants", "3", "--seed", "2", "-o", str(path)]) == 0
    assert path.read_text() == out
    assert cli.main(["simulate", "--parameters"]) == 0
    table = capsys.readouterr().out
    assert table.count("\n") == 16 and "| fear | wilcoxon |" in table
    assert cli.main(["simulate", "--participants", "3", "-o", str(tmp_path / "no" / "s.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
