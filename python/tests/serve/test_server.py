"""The server over a real WebSocket (the ``websockets`` client): commands, answers, frames,
refusals that change nothing, subscriptions."""

from __future__ import annotations

import asyncio
import json
import math

import pytest
from serve_helpers import ask, run
from websockets.asyncio.client import connect

import respira
from respira.serve import Running, ServerSettings
from respira.serve.server import MAX_COMMAND, MAX_DEPTH


def test_a_command_makes_a_neutral_character_and_is_answered(server):
    async def go():
        async with connect(server.url) as ws:
            answer = await ask(ws, {"id": "alice", "op": "set_rate", "rate": 30, "ref": "r1"})
            assert answer["ok"] == "set_rate" and answer["id"] == "alice" and answer["ref"] == "r1"
            assert answer["t"] >= 0
            state = (await ask(ws, {"id": "alice", "op": "state"}))["state"]
            assert [la["name"] for la in state["layers"]] == ["neutral"]
            assert state["layers"][0]["rate"] == 15  # at the cycle end (the default transition)
            await ask(ws, {"id": "alice", "op": "set_rate", "rate": 30, "transition": "immediate"})
            state = (await ask(ws, {"id": "alice", "op": "state"}))["state"]
            assert state["layers"][0]["rate"] == 30

    run(go())


def test_every_engine_command_runs(server):
    async def go():
        async with connect(server.url) as ws:
            messages = [
                {"op": "set_pattern", "pattern": "panic", "transition": "immediate"},
                {"op": "set_pattern", "pattern": "surprise.event", "transition": "immediate"},
                {"op": "set_pattern", "pattern": {"layers": [{"cycle": {"kind": "sine"}, "rate": 20}]}},
                {"op": "push", "layers": {"cycle": {"kind": "sine"}, "rate": 40, "repeat": 2}},
                {"op": "push", "layers": [{"gesture": "sigh"}, {"cycle": {"kind": "linear"}}]},
                {"op": "pop"},
                {"op": "set_rate", "rate": 25},
                {"op": "set_depth", "low": 0.1, "high": 0.4, "transition": "immediate", "ramp": 1},
                {"op": "set_balance", "balance": 0.8},
                {"op": "gesture", "name": "yawn"},
                {"op": "suspend", "seconds": 0.5},
            ]
            for m in messages:
                answer = await ask(ws, {"id": "bob", **m})
                assert answer.get("ok") == m["op"], (m, answer)
            state = (await ask(ws, {"id": "bob", "op": "state"}))["state"]
            assert state["layers"][0]["name"] == "suspend"
            assert state["layers"][1]["name"] == "yawn"

    run(go())


BAD = [
    ("not json", "message: not JSON"),
    ("[1, 2]", "message: [1, 2] is not an object"),
    ('{"id": "a"}', "op: missing is not one of set_pattern"),
    ('{"id": "a", "op": "fly"}', 'op: "fly" is not one of'),
    ('{"op": "pop"}', "id: missing is not a character id"),
    ('{"id": "a b", "op": "pop"}', 'id: "a b" is not a character id'),
    ('{"id": 7, "op": "pop"}', "id: 7 is not a character id"),
    ('{"id": "*", "op": "pop"}', 'id: "*" is not a character id'),
    ('{"id": "a", "op": "set_rate"}', "set_rate: rate: missing"),
    ('{"id": "a", "op": "set_rate", "rate": 500}', "set_rate: rate: 500 is outside [1, 120] breaths/min"),
    ('{"id": "a", "op": "set_rate", "rate": "fast"}', 'set_rate: rate: "fast" is not a finite number'),
    ('{"id": "a", "op": "set_rate", "rate": true}', "set_rate: rate: true is not a finite number"),
    ('{"id": "a", "op": "set_rate", "rate": [1]}', "set_rate: rate: [1] is not a finite number"),
    ('{"id": "a", "op": "set_rate", "rate": 1e400}', "set_rate: rate: Infinity is not a finite number"),
    ('{"id": "a", "op": "set_rate", "rate": NaN}', "message: NaN is not valid JSON"),
    ('{"id": "a", "op": "set_rate", "rate": -Infinity}', "message: -Infinity is not valid JSON"),
    ('{"id": "a", "op": "set_rate", "rate": 30, "speed": 2}', 'set_rate: unknown argument "speed"'),
    ('{"id": "a", "op": "set_rate", "rate": 30, "transition": "soon"}', 'set_rate: transition: "soon"'),
    ('{"id": "a", "op": "set_depth", "low": 0.5, "high": 0.2}', "set_depth: depth: [0.5, 0.2] must rise"),
    ('{"id": "a", "op": "pop"}', "pop: the base layer cannot be popped"),
    ('{"id": "a", "op": "gesture", "name": "wave"}', 'gesture: "wave" is not one of laugh, sigh'),
    ('{"id": "a", "op": "suspend", "seconds": 0}', "suspend: seconds: 0 is outside [0.05, 60] s"),
    ('{"id": "a", "op": "set_pattern", "pattern": "calm"}', 'set_pattern: state: "calm" is not one of'),
    ('{"id": "a", "op": "set_pattern", "pattern": 3}', "set_pattern: pattern: 3 is not an affect name"),
    ('{"id": "a", "op": "set_pattern", "pattern": {"layers": []}}', "set_pattern: pattern.layers: []"),
    (
        '{"id": "a", "op": "set_pattern", "pattern": {"layers": [{"cycle": {"kind": "sine"}, "rate": 0}]}}',
        "set_pattern: pattern.layers[0].rate: 0 is outside [1, 120]",
    ),
    ('{"id": "a", "op": "push", "layers": []}', "push: layers: [] is not a layer object"),
    ('{"id": "a", "op": "push", "layers": [{"cycle": {"kind": "jump"}}]}', "push: layers[0].cycle.kind"),
    ('{"id": "a", "op": "state"}', 'state: id: no character "a"'),
    ('{"id": "a", "op": "pop", "ref": {"x": 1}}', "ref: an object is not a string"),
    ('{"id": "a", "op": "pop", "rate": 1' + "0" * 5000 + "}", "message: Exceeds the limit"),
    ("[" * 5000 + "]" * 5000, f"message: nested more than {MAX_DEPTH} deep"),
    (
        '{"id": "a", "op": "pop", "x": ' + "[" * 40 + "]" * 40 + "}",
        f"message: nested more than {MAX_DEPTH} deep",
    ),
    ("x" * (MAX_COMMAND + 1), f"message: {MAX_COMMAND + 1} characters is more than {MAX_COMMAND}"),
    ("char a breathing fly", 'smartbody: "fly" is not a breathing command'),
]


def test_bad_messages_are_answered_and_change_nothing(server):
    async def go():
        async with connect(server.url) as ws:
            await ask(ws, {"id": "keep", "op": "set_pattern", "pattern": "panic", "transition": "immediate"})
            before = (await ask(ws, {"id": "keep", "op": "state"}))["state"]
            for text, expected in BAD:
                answer = await ask(ws, text)
                assert set(answer) <= {"error", "ref"}, (text[:80], answer)
                assert expected in answer["error"], (text[:80], answer)
                assert "\n" not in answer["error"]
            await ws.send(b"\x00\x01binary")
            assert "binary frame" in json.loads(await ws.recv())["error"]
            # the same connection still works, no character "a" was made, "keep" is as it was
            assert "a" not in server.characters
            after = (await ask(ws, {"id": "keep", "op": "state"}))["state"]
            assert after["layers"] == before["layers"] and after["queued"] == before["queued"]
            assert (await ask(ws, {"id": "keep", "op": "set_rate", "rate": 20}))["ok"] == "set_rate"

    run(go())


def test_a_refused_command_echoes_the_ref(server):
    async def go():
        async with connect(server.url) as ws:
            answer = await ask(ws, {"id": "a", "op": "set_rate", "rate": 900, "ref": 12})
            assert answer == {"error": "set_rate: rate: 900 is outside [1, 120] breaths/min", "ref": 12}

    run(go())


def read_frames(messages: list[str]) -> list[dict]:
    return [m for m in map(json.loads, messages) if "t" in m and "volume" in m]


def test_subscribers_get_frames_at_the_rate_that_match_the_engine(server):
    async def go():
        async with connect(server.url) as ws:
            await ask(
                ws, {"id": "c", "op": "set_pattern", "pattern": "relaxation", "transition": "immediate"}
            )
            await ask(ws, {"id": "c", "op": "subscribe"})
            frames = []
            t_end = asyncio.get_running_loop().time() + 2.0
            while asyncio.get_running_loop().time() < t_end:
                m = json.loads(await ws.recv())
                if "volume" in m:
                    frames.append(m)
            return frames

    frames = run(go())
    assert 100 <= len(frames) <= 130  # 60 frames/s for 2 s
    t = [f["t"] for f in frames]
    assert all(b > a for a, b in zip(t, t[1:], strict=False))
    assert abs((t[-1] - t[0]) / (len(t) - 1) - 1 / 60) < 0.002
    # the frames are the engine's: a breather given the same command at the same time
    born = server.characters["c"].born
    b = respira.Breather(respira.neutral(), seed=server.characters["c"].breather.seed)
    b.set_pattern(respira.affect("relaxation"), "immediate")
    for f in frames:
        b.update(f["t"] - born - b.time)
        assert math.isclose(f["volume"], b.volume(), abs_tol=1e-9)
        assert f["weights"] == {k: b.weights()[k] for k in ("breathChest", "breathBelly")} or all(
            math.isclose(f["weights"][k], b.weights()[k], abs_tol=1e-9) for k in b.weights()
        )
        assert f["id"] == "c"


def test_events_come_in_frames_with_server_times(server):
    async def go():
        async with connect(server.url) as ws:
            await ask(ws, {"id": "e", "op": "subscribe"})
            answer = await ask(ws, {"id": "e", "op": "gesture", "name": "sigh"})
            while True:
                m = json.loads(await ws.recv())
                if any(e["layer"] == "sigh" for e in m.get("events", [])):
                    return answer, m

    answer, frame = run(go())
    pushed = [e for e in frame["events"] if e["type"] == "layer_pushed" and e["layer"] == "sigh"]
    assert len(pushed) == 1
    assert math.isclose(pushed[0]["time"], answer["t"], abs_tol=1e-6)  # applied when it arrived
    assert 0 <= frame["t"] - answer["t"] <= 1 / 60 + 0.01  # shown by the next frame


def test_subscribe_to_every_character_and_unsubscribe(server):
    async def go():
        async with connect(server.url) as ws:
            for name in ("p", "q", "r"):
                await ask(ws, {"id": name, "op": "set_rate", "rate": 20})
            await ask(ws, {"id": "*", "op": "subscribe"})
            seen = set()
            while len(seen) < 3:
                m = json.loads(await ws.recv())
                seen.add(m.get("id"))
            await ask(ws, {"id": "*", "op": "unsubscribe"})
            await asyncio.sleep(0.1)
            # drain what was already queued, then nothing more comes
            try:
                while True:
                    await asyncio.wait_for(ws.recv(), 0.2)
            except TimeoutError:
                pass
            await ask(ws, {"id": "q", "op": "remove"})
            assert "q" not in server.characters
            return seen

    assert run(go()) == {"p", "q", "r"}


def test_http_health_and_other_paths(server):
    import urllib.error
    import urllib.request

    base = server.url.replace("ws://", "http://")
    with urllib.request.urlopen(base + "health") as r:
        health = json.load(r)
    assert health["rate"] == 60 and health["ticks"] >= 0
    try:
        urllib.request.urlopen(base + "elsewhere")
        raise AssertionError("expected 404")
    except urllib.error.HTTPError as error:
        assert error.code == 404


def test_pages_of_other_origins_are_refused(server):
    async def go():
        async with connect(server.url, origin="http://localhost:5173") as ws:  # a loopback page
            assert (await ask(ws, {"id": "o", "op": "set_rate", "rate": 20}))["ok"]
        try:
            async with connect(server.url, origin="https://evil.example"):
                raise AssertionError("a foreign page connected")
        except Exception as error:  # InvalidStatus 403
            assert "403" in str(error)

    run(go())


def test_speak_and_blend_to_run_when_the_engine_has_them_and_are_refused_before(server):
    from respira.serve.commands import ARGUMENTS

    async def go():
        async with connect(server.url) as ws:
            out = {}
            out["speak"] = await ask(ws, {"id": "s", "op": "speak", "utterance": "Hello there. How are you?"})
            out["speak_words"] = await ask(
                ws,
                {
                    "id": "s",
                    "op": "speak",
                    "utterance": {"words": [{"text": "hi", "start": 0.2, "duration": 0.3}]},
                    "pause": 0.3,
                },
            )
            out["speak_bad"] = await ask(ws, {"id": "s", "op": "speak", "utterance": {"words": 3}})
            out["blend"] = await ask(ws, {"id": "s", "op": "blend_to", "pattern": "relaxation", "seconds": 2})
            out["blend_bad"] = await ask(
                ws, {"id": "s", "op": "blend_to", "pattern": "relaxation", "seconds": 0}
            )
            return out

    out = run(go())
    if "speak" in ARGUMENTS:
        assert out["speak"]["ok"] == "speak" and out["speak_words"]["ok"] == "speak"
        assert out["speak_bad"]["error"].startswith("speak: utterance")
    else:
        assert out["speak"]["error"].startswith('op: "speak" is not one of')
    if "blend_to" in ARGUMENTS:
        assert out["blend"]["ok"] == "blend_to"
        assert out["blend_bad"]["error"] == "blend_to: seconds: 0 is outside [0.05, 600] s"
    else:
        assert out["blend"]["error"].startswith('op: "blend_to" is not one of')


def test_a_point_of_the_valence_arousal_plane_is_a_pattern(server):
    async def go():
        async with connect(server.url) as ws:
            ok = await ask(
                ws,
                {
                    "id": "v",
                    "op": "set_pattern",
                    "pattern": {"valence": 0.5, "arousal": 0.9},
                    "transition": "immediate",
                },
            )
            state = (await ask(ws, {"id": "v", "op": "state"}))["state"]
            bad = await ask(ws, {"id": "v", "op": "set_pattern", "pattern": {"valence": 2, "arousal": 0}})
            return ok, state, bad

    ok, state, bad = run(go())
    expected = respira.affect_at(0.5, 0.9).layers[0]
    assert ok["ok"] == "set_pattern"
    assert state["layers"][0]["name"] == "affect" and state["layers"][0]["rate"] == expected.rate
    assert bad["error"] == "set_pattern: valence: 2 is outside [-1, 1]"


def test_a_server_of_the_second_preset_set_means_its_names():
    async def go(url):
        async with connect(url) as ws:
            await ask(ws, {"id": "ann", "op": "set_pattern", "pattern": "focus", "transition": "immediate"})
            state = (await ask(ws, {"id": "ann", "op": "state"}))["state"]
            assert state["layers"][0]["rate"] == 20  # respira2026's focus (the paper's: 35)
            answer = await ask(ws, {"id": "ann", "op": "set_pattern", "pattern": "disgust.event"})
            assert answer.get("ok") == "set_pattern"
            # the set's laugh: its nine pulses, whether pushed as a gesture or named in layers
            for m in (
                {"op": "gesture", "name": "laugh", "transition": "immediate"},
                {"op": "push", "layers": {"gesture": "laugh"}, "transition": "immediate"},
            ):
                assert (await ask(ws, {"id": "ann", **m})).get("ok") == m["op"]
            state = (await ask(ws, {"id": "ann", "op": "state"}))["state"]
            assert [la["name"] for la in state["layers"][:2]] == ["laugh", "laugh"]

    ours = respira.gestures("respira2026")["laugh"][0]
    assert ours != respira.gestures()["laugh"][0]
    with Running(ServerSettings(port=0, presets="respira2026")) as s:
        run(go(s.url))
        laughs = [e for e in s.characters["ann"].breather._stack if e.layer.name == "laugh"]
        assert len(laughs) == 2 and all(e.layer == ours for e in laughs)
    with pytest.raises(respira.UnknownNameError, match='presets: "paper2011" is not one of paper2010'):
        Running(ServerSettings(port=0, presets="paper2011"))
