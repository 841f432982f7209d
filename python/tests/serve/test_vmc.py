"""VMC over OSC/UDP, decoded by python-osc's own server: per frame and character, the two
``/VMC/Ext/Blend/Val`` messages then ``/VMC/Ext/Blend/Apply``, with the frames' weights."""

from __future__ import annotations

import asyncio
import json
import threading
import time

import pytest
from pythonosc.dispatcher import Dispatcher
from pythonosc.osc_server import BlockingOSCUDPServer
from serve_helpers import ask, run
from websockets.asyncio.client import connect

from respira.serve import Running, ServerSettings
from respira.serve.vmc import Template, bundle, parse_target


class Receiver:
    """A VMC receiver (as VSeeFace or EVMC4U would be): python-osc on a free UDP port."""

    def __init__(self) -> None:
        self.messages: list[tuple[float, str, tuple]] = []
        d = Dispatcher()
        d.map(
            "/VMC/Ext/Blend/*", lambda address, *args: self.messages.append((time.monotonic(), address, args))
        )
        self.server = BlockingOSCUDPServer(("127.0.0.1", 0), d)  # one datagram at a time, in order
        self.port = self.server.server_address[1]
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.server.shutdown()
        self.server.server_close()


def test_the_template_is_python_oscs_bundle():
    t = Template()
    for chest, belly in [(0.0, 0.0), (0.123, 0.987), (1.0, 0.5)]:
        assert t.fill(chest, belly) == bundle({"breathChest": chest, "breathBelly": belly})


def test_targets_are_parsed():
    assert parse_target("127.0.0.1:39539") == (None, ("127.0.0.1", 39539))
    assert parse_target("alice=localhost:39540") == ("alice", ("localhost", 39540))
    assert parse_target("[::1]:39539") == (None, ("::1", 39539))
    for bad in ("localhost", "h:0", "h:port", ":39539"):
        with pytest.raises(ValueError):
            parse_target(bad)


def test_frames_reach_a_vmc_receiver_with_the_streamed_weights():
    with Receiver() as rx, Receiver() as only_bob:
        targets = [(None, ("127.0.0.1", rx.port)), ("bob", ("127.0.0.1", only_bob.port))]
        with Running(ServerSettings(port=0, vmc=targets)) as server:

            async def go():
                async with connect(server.url) as ws:
                    await ask(ws, {"id": "alice", "op": "set_balance", "balance": 0.9, "ramp": 0.05})
                    # alice breathes far above bob's panic (5–20 %), so a frame of hers is known by its value
                    depth = {
                        "op": "set_depth",
                        "low": 0.6,
                        "high": 0.9,
                        "transition": "immediate",
                        "ramp": 0.05,
                    }
                    await ask(ws, {"id": "alice", **depth})
                    await asyncio.sleep(0.2)  # her glide over before bob exists and frames are kept
                    await ask(
                        ws, {"id": "bob", "op": "set_pattern", "pattern": "panic", "transition": "immediate"}
                    )
                    await ask(ws, {"id": "*", "op": "subscribe"})
                    frames = []
                    end = asyncio.get_running_loop().time() + 1.5
                    while asyncio.get_running_loop().time() < end:
                        m = json.loads(await ws.recv())
                        if "volume" in m:
                            frames.append(m)
                    return frames

            frames = run(go())
            time.sleep(0.2)
            health = server.health()
    assert health["vmc"]["lost"] == 0
    messages = rx.messages
    # per frame and character: Val breathChest, Val breathBelly, Apply — in that order
    groups = [messages[i : i + 3] for i in range(0, len(messages) - len(messages) % 3, 3)]
    assert len(groups) >= 2 * 60  # two characters for 1.5 s at 60 frames/s
    for g in groups:
        assert [m[1] for m in g] == ["/VMC/Ext/Blend/Val", "/VMC/Ext/Blend/Val", "/VMC/Ext/Blend/Apply"]
        assert g[0][2][0] == "breathChest" and g[1][2][0] == "breathBelly" and g[2][2] == ()
    # the values are the frames' weights (as 32-bit floats)
    streamed = {
        (round(f["weights"]["breathChest"], 5), round(f["weights"]["breathBelly"], 5)) for f in frames
    }
    received = {(round(g[0][2][1], 5), round(g[1][2][1], 5)) for g in groups}
    assert len(streamed & received) >= 0.5 * len(streamed)  # (UDP may lose some on a loaded machine)
    # the receiver named for bob gets bob's frames only: panic's, deeper than alice's neutral
    bob = [(m[2][1]) for m in only_bob.messages if m[1] == "/VMC/Ext/Blend/Val" and m[2][0] == "breathChest"]
    bob_frames = {round(f["weights"]["breathChest"], 5) for f in frames if f["id"] == "bob"}
    alice_frames = {round(f["weights"]["breathChest"], 5) for f in frames if f["id"] == "alice"}
    got = {round(v, 5) for v in bob}
    assert got & bob_frames
    # none of alice's: her chest weight is ≥ 0.6 once her 0.05 s glide is over (before bob exists;
    # a receiver sent every character would get hundreds of hers), bob's at most 0.2 (matching
    # values by equality was flaky: at 5 decimals two breathers' values coincide now and then, and
    # VMC sends frames outside the subscription's 1.5 s too)
    assert min(alice_frames) > 0.5 and max(got) <= 0.2 + 1e-6, (min(alice_frames), max(got))


def test_no_receiver_listening_loses_frames_quietly():
    with Running(ServerSettings(port=0, vmc=[(None, ("127.0.0.1", 9))])) as server:

        async def go():
            async with connect(server.url) as ws:
                await ask(ws, {"id": "a", "op": "set_rate", "rate": 20})
                await asyncio.sleep(0.5)
                return await ask(ws, {"id": "a", "op": "state"})

        assert run(go())["ok"] == "state"
        assert server.health()["vmc"]["sent"] + server.health()["vmc"]["lost"] > 10
