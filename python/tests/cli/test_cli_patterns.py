"""The command line, run in-process through main(argv) (plus one real subprocess)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import pytest

import respira
from respira.cli import main
from respira.cli import patterns as cli
from respira.timeline import stimulus as curve

ORDER = [
    "neutral",
    "excitement",
    "relaxation",
    "focus",
    "pain",
    "relief",
    "boredom",
    "anger",
    "fear",
    "panic",
    "disgust",
    "surprise",
    "startle",
    "sadness",
    "joy",
]


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def bad(capsys, *argv: str) -> str:
    """Run a command that must be refused: exit code 2, one message, no traceback, no output."""
    code, out, err = run(capsys, *argv)
    assert code == 2, (code, out, err)
    assert out == ""
    assert "Traceback" not in err
    assert err.startswith("respira")
    return err


# ----- affects ---------------------------------------------------------------------------
def table_rows(out: str) -> dict[str, list[list[str]]]:
    """State -> its rows (cells split on runs of 2+ spaces), from the text table."""
    import re

    lines = out.splitlines()
    assert lines[0].split() == [
        "state",
        "layer",
        "kind",
        "rate/bpm",
        "length/s",
        "depth/%",
        "pauses/s",
        "repeat",
        "balance",
        "event/s",
        "video/s",
        "face",
    ]
    rows: dict[str, list[list[str]]] = {}
    current = None
    for line in lines[2:]:
        if not line.strip():
            break
        if not line.startswith(" "):
            current = line.split()[0]
            rows[current] = []
        rows[current].append(re.split(r"\s{2,}", line.strip()))
    return rows


def test_affects_lists_the_15_patterns_in_paper_order(capsys):
    code, out, err = run(capsys, "affects")
    assert code == 0 and err == ""
    rows = table_rows(out)
    assert list(rows) == ORDER
    assert rows["panic"][0][:9] == ["panic", "panic", "linear", "60", "1", "5-20", "-", "inf", "-"]
    assert rows["panic"][0][-2:] == ["6", "fear (constant)"]
    assert rows["pain"][0][1:8] == ["pain pause", "linear", "40", "2.5", "5-40", "in 1", "1"]
    assert rows["pain"][1][:7] == ["pain", "linear", "40", "1.5", "5-40", "-", "inf"]
    assert rows["relaxation"][0][-3:] == ["-", "14", "joy 0.35 (constant)"]
    assert rows["neutral"][0][1:8] == ["neutral", "linear", "15", "4", "5-25", "-", "inf"]
    # surprise: neutral until the event at 2 s, then hold 1 s, expiration 1.2 s, 27 bpm
    surprise = rows["surprise"]
    assert surprise[0][-3:] == ["2", "10", "surprise (event)"]
    assert surprise[1][:6] == ["@ suspension", "hold", "-", "1", "-", "-"]
    assert surprise[2][:5] == ["expiration", "keyframe (abs)", "(50)", "1.2", "5-25"]
    assert surprise[3][:5] == ["surprise", "linear", "27", "2.222", "5-25"]
    assert rows["startle"][1][:6] == ["@ startle", "keyframe (abs)", "(80)", "1.75", "5-35", "in 1"]
    assert rows["startle"][2][:5] == ["startle breathing", "linear", "35", "1.714", "5-35"]
    assert rows["joy"][0][1:] == [
        "laugh",
        "keyframe (abs)",
        "(23.08)",
        "2.6",
        "5-55",
        "-",
        "1",
        "-",
        "-",
        "3",
        "laughter (gesture)",
    ]
    videos = [int(r[0][-2]) for name, r in rows.items() if name != "neutral"]
    assert sum(videos) == 108


def test_affects_is_derived_from_the_loaded_patterns(capsys, monkeypatch):
    fast = respira.load_pattern(
        {
            "name": "neutral",
            "layers": [
                {
                    "name": "neutral",
                    "cycle": {"kind": "sine", "post_expiratory_pause": 0.5},
                    "rate": 12,
                    "depth": [0.1, 0.3],
                }
            ],
        }
    )
    panic = respira.state("panic")
    changed = dataclasses.replace(
        panic,
        duration=8.0,
        event_time=None,
        pattern=respira.load_pattern(
            {"name": "panic", "layers": [{"cycle": {"kind": "linear"}, "rate": 70, "depth": [0.05, 0.22]}]}
        ),
    )
    table = dict(respira.affects(), panic=changed)
    monkeypatch.setattr(cli, "neutral", lambda: fast)
    monkeypatch.setattr(cli, "affects", lambda presets="paper2010": table)
    code, out, _ = run(capsys, "affects")
    assert code == 0
    rows = table_rows(out)
    assert rows["neutral"][0][1:7] == ["neutral", "sine", "12", "5.5", "10-30", "ex 0.5"]
    assert rows["panic"][0][1:5] == ["panic", "linear", "70", "0.857"]
    assert rows["panic"][0][5] == "5-22" and rows["panic"][0][-2] == "8"


def test_affects_json(capsys):
    code, out, _ = run(capsys, "affects", "--format", "json")
    assert code == 0
    rows = json.loads(out)
    assert [r["state"] for r in rows] == ORDER
    by = {r["state"]: r for r in rows}
    excitement = by["excitement"]["layers"][0]
    assert excitement["rate"] == 40 and excitement["depth"] == [0.05, 0.4]
    assert by["surprise"]["event_time"] == 2.0
    assert [x["layer"] for x in by["surprise"]["event_layers"]] == ["suspension", "expiration", "surprise"]
    assert by["pain"]["layers"][0]["post_inspiratory_pause"] == 1.0
    assert by["relief"]["face"] == {"preset": "sigh", "weight": 1.0, "timing": "gesture"}


def test_python_dash_m_respira_affects():
    done = subprocess.run(
        [sys.executable, "-m", "respira", "affects"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    assert list(table_rows(done.stdout)) == ORDER


# ----- curve -----------------------------------------------------------------------------
def test_curve_csv(capsys):
    code, out, err = run(capsys, "curve", "panic")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == "t,volume,breathChest,breathBelly"
    assert len(lines) == 1 + 6 * 30 + 1  # the 6 s video at 30 fps, both ends included
    tl = curve.timeline("panic")
    for i in (0, 15, 30, 180):
        t, v, c, b = (float(x) for x in lines[1 + i].split(","))
        assert (t, v, c, b) == pytest.approx(
            (tl.t[i], tl.volume[i], tl.weights["breathChest"][i], tl.weights["breathBelly"][i]), abs=1e-9
        )
    assert float(lines[-1].split(",")[0]) == 6.0


def test_curve_options(capsys):
    code, out, _ = run(capsys, "curve", "relaxation", "--seconds", "2.5", "--fps", "8")
    assert code == 0
    lines = out.splitlines()
    assert len(lines) == 1 + 21 and lines[-1].startswith("2.5,")
    code, out, _ = run(capsys, "curve", "surprise", "--condition", "control", "--fps", "10")
    rows = [line.split(",") for line in out.splitlines()[1:]]
    assert len(rows) == 101
    ref = curve.timeline("neutral", seconds=10, fps=10)
    assert [float(r[1]) for r in rows] == pytest.approx(ref.volume.tolist(), abs=1e-9)


def test_curve_json_round_trip(capsys):
    code, out, _ = run(capsys, "curve", "startle", "--format", "json", "--fps", "25")
    assert code == 0
    doc = json.loads(out)
    tl = curve.timeline("startle", fps=25)
    assert doc["state"] == "startle" and doc["condition"] == "expressive" and doc["fps"] == 25
    assert doc["seconds"] == 6 and doc["duration"] == 6 and doc["event_time"] == 1.0
    assert len(doc["samples"]) == 151
    assert [s["t"] for s in doc["samples"]] == tl.t.tolist()
    assert [s["volume"] for s in doc["samples"]] == tl.volume.tolist()  # exact: full precision
    assert [s["breathBelly"] for s in doc["samples"]] == tl.weights["breathBelly"].tolist()
    assert doc["events"] == [e.to_json() for e in tl.events]
    assert {"time": 1.0, "type": "layer_pushed", "layer": "startle", "completed": 0} in doc["events"]
    assert set(doc["samples"][0]) == {"t", "volume", "breathChest", "breathBelly"}


def test_curve_of_a_pattern_file(capsys, tmp_path):
    path = tmp_path / "slow.json"
    path.write_text(json.dumps({"layers": [{"cycle": {"kind": "sine"}, "rate": 6, "depth": [0.1, 0.5]}]}))
    code, out, err = run(capsys, "curve", str(path), "--fps", "5", "--format", "json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["state"] == "slow" and doc["seconds"] == 10 and doc["duration"] is None
    assert len(doc["samples"]) == 51
    volumes = [s["volume"] for s in doc["samples"]]
    assert min(volumes) == pytest.approx(0.1) and max(volumes) == pytest.approx(0.5)
    assert volumes[25] == pytest.approx(0.5)  # 6 bpm: the peak at 5 s
    # a file may use the library's gestures
    path.write_text(
        json.dumps({"name": "sighing", "layers": [{"gesture": "sigh"}, {"cycle": {"kind": "linear"}}]})
    )
    code, out, _ = run(capsys, "curve", str(path), "--format", "json")
    assert code == 0 and json.loads(out)["state"] == "sighing"
    assert max(s["volume"] for s in json.loads(out)["samples"]) == pytest.approx(0.72, abs=1e-3)


# ----- bad input -------------------------------------------------------------------------
def test_unknown_state(capsys):
    err = bad(capsys, "curve", "x")
    assert err == 'respira curve: state: "x" is not one of ' + ", ".join(ORDER) + "\n"
    err = bad(capsys, "plot", "joy", "happiness", "-o", "never.png")
    assert err.startswith('respira plot: state: "happiness" is not one of neutral, excitement, ')
    assert err.count("\n") == 1


def test_missing_pattern_file(capsys, tmp_path):
    missing = tmp_path / "nope.json"
    err = bad(capsys, "curve", str(missing))
    assert err.count("\n") == 1
    assert str(missing) in err and "No such file" in err


def test_pattern_file_that_is_not_json(capsys, tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{\n  "layers": [\n    {"cycle": {"kind": "linear"},}\n  ]\n}\n')
    err = bad(capsys, "curve", str(path))
    assert err.count("\n") == 1
    assert str(path) in err and "line 3" in err and "not valid JSON" in err


def test_invalid_pattern_file_lists_every_problem(capsys, tmp_path):
    path = tmp_path / "wrong.json"
    path.write_text(
        json.dumps(
            {
                "layers": [
                    {"cycle": {"kind": "linear"}, "rate": 200, "depth": [0.3, 0.1]},
                    {
                        "cycle": {
                            "kind": "keyframe",
                            "keyframes": [{"time": 0, "volume": 0.1}, {"time": 0.5, "volume": 2}],
                        },
                        "repeat": 3,
                    },
                ]
            }
        )
    )
    err = bad(capsys, "curve", str(path))
    assert err.splitlines() == [
        f"respira curve: {path}: not a valid pattern (5 problems)",
        "  layers[0].rate: 200 is outside [1, 120] breaths/min",
        "  layers[0].depth: [0.3, 0.1] must rise (low < high)",
        "  layers[1].cycle.keyframes[1].time: 0.5 must be 1 (the end of a relative cycle)",
        "  layers[1].cycle.keyframes[1].volume: 2 is outside [0, 1]",
        '  layers[1].repeat: 3 ends the pattern: the last layer must repeat "infinite"',
    ]


def test_a_folder_is_not_a_pattern_file(capsys, tmp_path):
    err = bad(capsys, "curve", str(tmp_path) + "/")
    assert err.count("\n") == 1 and str(tmp_path) in err


@pytest.mark.parametrize(
    "flag, value",
    [
        ("--fps", "0"),
        ("--fps", "-30"),
        ("--fps", "1001"),
        ("--fps", "nan"),
        ("--seconds", "0"),
        ("--seconds", "-2"),
        ("--seconds", "3601"),
        ("--seconds", "inf"),
    ],
)
def test_bad_sampling(capsys, flag, value):
    for command in (["curve", "panic"], ["plot", "panic", "-o", "never.png"]):
        err = bad(capsys, *command, flag, value)
        assert err.count("\n") == 1
        assert err.startswith(f"respira {command[0]}: {flag}: ")


def test_bad_usage(capsys):
    for argv in (
        [],
        ["breathe"],
        ["curve"],
        ["curve", "panic", "--format", "xml"],
        ["curve", "panic", "--fps", "fast"],
        ["curve", "panic", "--condition", "later"],
        ["plot", "panic"],
    ):
        err = bad(capsys, *argv)
        assert err.count("\n") == 1, err
    for argv in (["plot", "-o", "x.png"], ["plot", "joy", "--figure1", "-o", "x.png"]):
        err = bad(capsys, *argv)
        assert err == "respira plot: give STATE… or --all or --figure1 (exactly one of them)\n"


def test_help_exits_zero(capsys):
    code, out, _ = run(capsys, "curve", "--help")
    assert code == 0 and "--condition" in out and "STATE" in out


def test_a_preset_set_for_affects_curve_and_plot(capsys, tmp_path):
    code, out, _ = run(capsys, "affects", "--presets", "respira2026", "--format", "json")
    rows = {r["state"]: r for r in json.loads(out)}
    assert code == 0 and rows["relaxation"]["duration"] == 30 and rows["relaxation"]["layers"][0]["rate"] == 8
    assert rows["surprise"]["still"] == ["suspension"] and rows["excitement"]["change"] is None
    code, out, _ = run(capsys, "affects")
    assert "still" not in out and "respira2026" not in out  # the paper's table, as before
    code, out, _ = run(capsys, "affects", "--presets", "respira2026")
    assert "respira2026 changes from paper2010" in out and "surprise (still: suspension)" in out
    code, out, _ = run(capsys, "curve", "relaxation", "--presets", "respira2026", "--fps", "10")
    assert code == 0 and float(out.splitlines()[-1].split(",")[0]) == 30  # the set's 30 s video
    code, out, _ = run(capsys, "curve", "relaxation", "--fps", "10")
    assert float(out.splitlines()[-1].split(",")[0]) == 14
    err = bad(capsys, "curve", "joy", "--presets", "paper2011")
    assert "--presets: invalid choice: 'paper2011'" in err
    path = tmp_path / "joy.png"
    code, _, _ = run(capsys, "plot", "joy", "--presets", "respira2026", "--with-control", "-o", str(path))
    assert code == 0 and path.stat().st_size > 10_000


def test_a_pattern_files_gestures_are_the_sets(capsys, tmp_path):
    path = tmp_path / "laugh.json"
    path.write_text(json.dumps({"layers": [{"gesture": "laugh"}, {"cycle": {"kind": "linear"}}]}))
    outs = {}
    for presets in ("paper2010", "respira2026"):
        code, out, _ = run(capsys, "curve", str(path), "--presets", presets, "--fps", "100", "--seconds", "3")
        assert code == 0
        outs[presets] = out
    assert outs["paper2010"] != outs["respira2026"]
    # respira2026's laugh peaks at 42 % (the paper's at 55 %)
    peak = {p: max(float(r.split(",")[1]) for r in o.splitlines()[1:]) for p, o in outs.items()}
    assert peak == {"paper2010": pytest.approx(0.55), "respira2026": pytest.approx(0.42)}
