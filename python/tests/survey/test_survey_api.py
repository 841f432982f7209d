"""The survey's API, in process, on both databases: the participant's path and every refusal.

Each refusal is a 4xx answer with a message, and leaves the database exactly as it was.
"""

from __future__ import annotations

import json
import re
from collections import Counter

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from survey_helpers import ADMIN, DEMOGRAPHICS, bearer, rid, snapshot, start_body

from respira.library import STATES
from respira.survey import codes, store


def start(client, **extra):
    r = client.post("/api/participants", json=start_body(**extra))
    assert r.status_code == 201, r.text
    return r.json()["resume_code"], r.json()["session"]


def play(client, code, position):
    r = client.post(
        "/api/session/play", headers=bearer(code), json={"request_id": rid(), "position": position}
    )
    assert r.status_code == 201, r.text
    return r.json()


def rating_body(trial, play_id, /, rating=7, rt=850, **changes):
    body = {
        "request_id": rid(),
        "position": trial["position"],
        "state": trial["state"],
        "play_id": play_id,
        "rating": rating,
        "response_time_ms": rt,
    }
    body.update(changes)
    return body


def watch(client, granted):
    """Let the video play to its end (on the server's clock)."""
    client.clock.advance(granted["min_watch_ms"])


def rate(client, code, trial, rating=7, rt=850):
    granted = play(client, code, trial["position"])
    watch(client, granted)
    r = client.post(
        "/api/session/ratings", headers=bearer(code), json=rating_body(trial, granted["play_id"], rating, rt)
    )
    assert r.status_code == 201, r.text
    return r.json()


def post_json(client, path, body, headers=None):
    """POST ``body`` as a JSON encoder with ``\\u`` escapes writes it (lone surrogates included)."""
    headers = {**(headers or {}), "Content-Type": "application/json"}
    return client.post(path, headers=headers, content=json.dumps(body).encode())


def refused(response, status, code, *words):
    assert response.status_code == status, response.text
    body = response.json()
    assert body["error"] == code, body
    assert isinstance(body["message"], str) and body["message"]
    for word in words:
        assert word in body["message"], body["message"]
    return body


# ----- the path ---------------------------------------------------------------------------
def test_study_description(client):
    study = client.get("/api/study").json()
    assert study["states"] == list(STATES)
    assert study["n_trials"] == 28
    assert study["scale"] == {
        "min": 1,
        "max": 10,
        "low": "not experiencing the affective state at all",
        "high": "perfectly experiencing the affective state",
    }
    fields = {q["field"]: [o["value"] for o in q["options"]] for q in study["demographics"]}
    assert fields["age"][:6] == ["11-20", "21-30", "31-40", "41-50", "51-60", "61-70"]
    assert set(fields["education"]) >= {"basic", "college", "masters", "phd"}
    assert set(fields["region"]) >= {"america", "europe", "asia", "africa"}
    assert set(fields["gender"]) >= {"female", "male"}


def test_randomised_assignment_is_recorded(client, db):
    orders, firsts = set(), Counter()
    for _ in range(12):
        _, session = start(client)
        shown = session["trials"]
        assert [t["position"] for t in shown] == list(range(1, 29))
        assert all(not t["rated"] for t in shown) and session["next_position"] == 1
        trials = db.run(
            lambda tx, p=session["participant"]: tx.all(
                "SELECT position, state, condition FROM trials WHERE participant = ? ORDER BY position", (p,)
            )
        )
        assert [(t["position"], t["state"]) for t in shown] == [(pos, state) for pos, state, _ in trials]
        # each state twice, its two conditions one after the other
        assert sorted(state for _, state, _ in trials) == sorted(STATES * 2)
        for a, b in zip(trials[0::2], trials[1::2], strict=True):
            assert a[1] == b[1] and {a[2], b[2]} == {"control", "expressive"}
        orders.add(tuple(state for _, state, _ in trials[0::2]))
        firsts.update(condition for _, _, condition in trials[0::2])
    assert len(orders) == 12  # 14! orders: repeats would be a broken shuffle
    assert firsts["control"] > 20 and firsts["expressive"] > 20  # of 168 pairs; p(fail) < 1e-30


def test_the_whole_path(client, db):
    code, session = start(
        client,
        platform={
            "platform": "prolific",
            "pid": "5f1a2b3c4d5e6f7a8b9c0d1e",
            "study": "S123",
            "session": "X9",
        },
    )
    assert client.get("/api/session", headers=bearer(code)).json() == session
    given = {}
    for i, trial in enumerate(session["trials"]):
        stored = rate(client, code, trial, rating=1 + i % 10, rt=100 + i)
        given[trial["position"]] = (trial["state"], 1 + i % 10, 100 + i)
        assert stored["rated"] == i + 1
        assert stored["next_position"] == (trial["position"] + 1 if i < 27 else None)
        # every rating is stored when given
        assert db.run(lambda tx: tx.one("SELECT COUNT(*) FROM ratings")[0]) == i + 1
    done = client.post("/api/session/complete", headers=bearer(code), json={"request_id": rid()})
    assert done.status_code == 200
    completion = done.json()["completion_code"]
    again = client.get("/api/session", headers=bearer(code)).json()
    assert again["completed"] and again["completion_code"] == completion and again["rated"] == 28
    rows = client.get("/api/admin/ratings.json", headers=ADMIN).json()
    assert len(rows) == 28
    for row in rows:
        assert row["participant"] == session["participant"]
        assert (row["state"], row["rating"], row["response_time_ms"]) == given[row["position"]]
    people = client.get("/api/admin/participants.json", headers=ADMIN).json()
    assert len(people) == 1
    person = people[0]
    assert {k: person[k] for k in DEMOGRAPHICS} == DEMOGRAPHICS
    assert (
        person["platform"],
        person["platform_pid"],
        person["platform_study"],
        person["platform_session"],
    ) == ("prolific", "5f1a2b3c4d5e6f7a8b9c0d1e", "S123", "X9")
    assert person["completion_code"] == completion and person["ratings"] == 28


def test_save_and_resume_on_another_device(client, db):
    code, session = start(client)
    for trial in session["trials"][:3]:
        rate(client, code, trial)
    saved = client.post("/api/session/save", headers=bearer(code), json={"request_id": rid()})
    assert saved.status_code == 200 and saved.json()["rated"] == 3
    # another device: the code typed by hand, lower case and without dashes
    typed = code.replace("-", "").lower()
    resumed = client.post("/api/session/resume", headers=bearer(typed), json={"request_id": rid()})
    assert resumed.status_code == 200
    body = resumed.json()
    assert (
        body["rated"] == 3
        and body["next_position"] == 4
        and body["trials"] == [{**t, "rated": t["position"] <= 3} for t in session["trials"]]
    )
    rate(client, typed, session["trials"][3])
    progress = client.get("/api/admin/progress", headers=ADMIN).json()
    assert progress["participants"] == {
        "started": 1,
        "completed": 0,
        "in_progress": 1,
        "saved": 1,
        "resumed": 1,
        "repeated_platform_ids": 0,
    }
    assert progress["ratings"]["total"] == 4


def test_a_reload_mid_video_plays_it_again(client):
    code, session = start(client)
    first = play(client, code, 1)
    second = play(client, code, 1)  # the page was reloaded: a new play of the same trial
    assert first["play_id"] != second["play_id"]
    watch(client, second)
    trial = session["trials"][0]
    r = client.post("/api/session/ratings", headers=bearer(code), json=rating_body(trial, first["play_id"]))
    refused(r, 409, "stale_play", "played again")
    r = client.post("/api/session/ratings", headers=bearer(code), json=rating_body(trial, second["play_id"]))
    assert r.status_code == 201


def test_an_unfinished_session_cannot_complete(client, db):
    code, session = start(client)
    rate(client, code, session["trials"][0])
    before = snapshot(db)
    r = client.post("/api/session/complete", headers=bearer(code), json={"request_id": rid()})
    refused(r, 409, "incomplete", "27 of the 28")
    assert snapshot(db) == before


# ----- refusals: nothing stored -----------------------------------------------------------
@pytest.fixture
def ready(client):
    """A participant whose first video has played to the end: (code, trial, play id)."""
    code, session = start(client)
    rate(client, code, session["trials"][0])
    trial = session["trials"][1]
    granted = play(client, code, trial["position"])
    watch(client, granted)
    return code, trial, granted["play_id"], session


BAD_RATINGS = [0, 11, -1, 5.5, "5", True, None, [5], 1e9]


@pytest.mark.parametrize("value", BAD_RATINGS, ids=[repr(v) for v in BAD_RATINGS])
def test_rating_outside_1_to_10(client, db, ready, value):
    code, trial, play_id, _ = ready
    before = snapshot(db)
    r = client.post(
        "/api/session/ratings", headers=bearer(code), json=rating_body(trial, play_id, rating=value)
    )
    refused(r, 400, "bad_rating", "'rating'", "from 1 to 10")
    assert snapshot(db) == before


@pytest.mark.parametrize(
    "field,value,status,error",
    [
        ("state", "happiness", 400, "unknown_state"),
        ("state", "", 400, "unknown_state"),
        ("state", None, 400, "unknown_state"),
        ("condition", "control", 400, "unknown_field"),
        ("position", 0, 400, "bad_position"),
        ("position", 29, 400, "bad_position"),
        ("position", "2", 400, "bad_position"),
        ("response_time_ms", -5, 400, "bad_response_time_ms"),
        ("response_time_ms", 12.5, 400, "bad_response_time_ms"),
        ("play_id", 42, 400, "bad_play_id"),
        ("request_id", "short", 400, "bad_request_id"),
        ("request_id", None, 400, "bad_request_id"),
        ("extra", 1, 400, "unknown_field"),
    ],
)
def test_bad_fields(client, db, ready, field, value, status, error):
    code, trial, play_id, _ = ready
    before = snapshot(db)
    r = client.post(
        "/api/session/ratings", headers=bearer(code), json=rating_body(trial, play_id, **{field: value})
    )
    body = refused(r, status, error)
    assert repr(field) in body["message"]
    assert snapshot(db) == before


@pytest.mark.parametrize(
    "field", ["request_id", "position", "state", "play_id", "rating", "response_time_ms"]
)
def test_missing_field(client, db, ready, field):
    code, trial, play_id, _ = ready
    body = rating_body(trial, play_id)
    del body[field]
    before = snapshot(db)
    refused(
        client.post("/api/session/ratings", headers=bearer(code), json=body),
        400,
        "missing_field",
        repr(field),
    )
    assert snapshot(db) == before


def test_another_trials_state(client, db, ready):
    code, trial, play_id, session = ready
    other = next(t for t in session["trials"] if t["state"] != trial["state"])
    before = snapshot(db)
    r = client.post(
        "/api/session/ratings", headers=bearer(code), json=rating_body(trial, play_id, state=other["state"])
    )
    refused(r, 409, "wrong_trial", f"trial {trial['position']}", other["state"])
    assert snapshot(db) == before


def test_a_replayed_request_gets_the_same_answer(client, db, ready):
    """A request sent again (its answer was lost) is answered as the first time and changes
    nothing; every kind of request."""
    code, trial, play_id, _ = ready
    h = bearer(code)
    body = rating_body(trial, play_id)
    first = client.post("/api/session/ratings", headers=h, json=body)
    assert first.status_code == 201
    after_first = snapshot(db)
    again = client.post("/api/session/ratings", headers=h, json=body)
    assert (again.status_code, again.json()) == (201, first.json())
    assert snapshot(db) == after_first
    # a new request for a rated video: refused, the rating cannot change
    r = client.post("/api/session/ratings", headers=h, json={**body, "request_id": rid(), "rating": 2})
    refused(r, 409, "already_rated")
    assert snapshot(db) == after_first
    for path, extra in (("play", {"position": 3}), ("save", {}), ("resume", {})):
        request = {"request_id": rid(), **extra}
        first = client.post(f"/api/session/{path}", headers=h, json=request)
        assert first.status_code in (200, 201), first.text
        after = snapshot(db)
        again = client.post(f"/api/session/{path}", headers=h, json=request)
        assert (again.status_code, again.json()) == (first.status_code, first.json()), path
        assert snapshot(db) == after


def test_a_replayed_creation_returns_the_same_resume_code(client, db):
    """The answer to creating a participant was lost: the retry gets the same resume code and
    session, and no second (orphan) participant exists."""
    body = start_body(platform={"platform": "prolific", "pid": "5f1a2b3c4d5e6f7a8b9c0d1e"})
    first = client.post("/api/participants", json=body)
    assert first.status_code == 201
    after = snapshot(db)
    for _ in range(2):
        again = client.post("/api/participants", json=body)
        assert (again.status_code, again.json()) == (201, first.json())
    assert snapshot(db) == after
    code = first.json()["resume_code"]
    assert (
        client.get("/api/session", headers=bearer(code)).json()["participant"]
        == first.json()["session"]["participant"]
    )
    assert client.get("/api/admin/progress", headers=ADMIN).json()["participants"]["started"] == 1


def test_a_replayed_completion_returns_the_same_code(client, db):
    code, session = start(client)
    for trial in session["trials"]:
        rate(client, code, trial)
    request = {"request_id": rid()}
    first = client.post("/api/session/complete", headers=bearer(code), json=request)
    again = client.post("/api/session/complete", headers=bearer(code), json=request)
    assert first.status_code == again.status_code == 200 and first.json() == again.json()


def test_a_request_id_used_for_another_request_is_refused(client, db, ready):
    """The same request id with other content, or from another participant: refused, and the
    answer tells nothing of the first request."""
    code, trial, play_id, _ = ready
    body = rating_body(trial, play_id)
    first = client.post("/api/session/ratings", headers=bearer(code), json=body)
    assert first.status_code == 201
    after = snapshot(db)
    r = client.post("/api/session/ratings", headers=bearer(code), json={**body, "rating": 2})
    refused(r, 409, "reused_request_id", body["request_id"])
    other, _ = start(client)
    after = snapshot(db)
    for path, request in (
        ("ratings", body),
        ("play", {"request_id": body["request_id"], "position": 1}),
        ("save", {"request_id": body["request_id"]}),
    ):
        answer = refused(
            client.post(f"/api/session/{path}", headers=bearer(other), json=request), 409, "reused_request_id"
        )
        assert set(answer) == {"error", "message"} and trial["state"] not in answer["message"]
    creation = start_body()
    assert client.post("/api/participants", json=creation).status_code == 201
    after = snapshot(db)
    refused(
        client.post("/api/participants", json={**creation, "demographics": {**DEMOGRAPHICS, "age": "71+"}}),
        409,
        "reused_request_id",
    )
    refused(client.post("/api/session/save", headers=bearer(code), json=creation), 400, "unknown_field")
    refused(
        client.post("/api/session/save", headers=bearer(code), json={"request_id": creation["request_id"]}),
        409,
        "reused_request_id",
    )
    assert snapshot(db) == after


def test_the_ledger_holds_no_request_id_and_no_resume_code(client, db):
    """A copy of the database does not give the resume codes back: the ledger keeps a hash of
    each request id (the creation's id would give its code), the participants a hash of the code."""
    body = start_body()
    r = client.post("/api/participants", json=body)
    code = r.json()["resume_code"]
    h = bearer(code)
    save = {"request_id": rid()}
    assert client.post("/api/session/save", headers=h, json=save).status_code == 200
    stored = repr(snapshot(db)) + repr(db.run(lambda tx: tx.all("SELECT * FROM meta")))
    for secret in (body["request_id"], save["request_id"], code, code.replace("-", "")):
        assert secret not in stored


def test_rating_before_the_video_has_played(client, db):
    code, session = start(client)
    trial = session["trials"][0]
    before = snapshot(db)
    r = client.post("/api/session/ratings", headers=bearer(code), json=rating_body(trial, "made-up-play-id"))
    refused(r, 409, "not_played", "has not been played")
    assert snapshot(db) == before
    granted = play(client, code, 1)
    before = snapshot(db)
    r = client.post("/api/session/ratings", headers=bearer(code), json=rating_body(trial, granted["play_id"]))
    refused(r, 409, "too_early", "has not finished")
    r = client.post("/api/session/ratings", headers=bearer(code), json=rating_body(trial, "forged-play-id"))
    refused(r, 409, "stale_play")
    assert snapshot(db) == before
    # the same request may come again once the video has played: refused requests are not "seen"
    body = rating_body(trial, granted["play_id"])
    refused(client.post("/api/session/ratings", headers=bearer(code), json=body), 409, "too_early")
    watch(client, granted)
    assert client.post("/api/session/ratings", headers=bearer(code), json=body).status_code == 201


def test_trials_play_in_their_order(client, db):
    code, session = start(client)
    before = snapshot(db)
    r = client.post("/api/session/play", headers=bearer(code), json={"request_id": rid(), "position": 5})
    refused(r, 409, "out_of_order", "trial 5", "trial 1")
    assert snapshot(db) == before
    rate(client, code, session["trials"][0])
    before = snapshot(db)
    r = client.post("/api/session/play", headers=bearer(code), json={"request_id": rid(), "position": 1})
    refused(r, 409, "already_rated", "trial 1")
    assert snapshot(db) == before


def test_only_ones_own_trials(client, db):
    code_a, session_a = start(client)
    code_b, session_b = start(client)
    granted = play(client, code_a, 1)
    watch(client, granted)
    trial_a = session_a["trials"][0]
    before = snapshot(db)
    # B replays A's rating request with B's own code: B's trial 1 has no such play
    r = client.post(
        "/api/session/ratings", headers=bearer(code_b), json=rating_body(trial_a, granted["play_id"])
    )
    assert r.status_code == 409 and r.json()["error"] in ("wrong_trial", "not_played"), r.text
    trial_b = session_b["trials"][0]
    r = client.post(
        "/api/session/ratings", headers=bearer(code_b), json=rating_body(trial_b, granted["play_id"])
    )
    refused(r, 409, "not_played")
    assert snapshot(db) == before


def test_forged_and_foreign_resume_codes(client, app, db):
    code, session = start(client)
    key = app.survey.key
    canonical = codes.normalise(code)
    flipped = canonical[:3] + ("A" if canonical[3] != "A" else "B") + canonical[4:]
    cases = [
        (None, 401, "missing_code"),
        ("Basic dXNlcjpwdw==", 401, "bad_resume_code"),
        (f"Bearer {codes.new_resume_code(b'another survey key, 32 bytes...')}", 403, "foreign_code"),
        (f"Bearer {flipped}", 403, "foreign_code"),  # a typo, or a guess
        ("Bearer 0000000000000000000", 400, "malformed_code"),
        ("Bearer not-a-code-at-all", 400, "malformed_code"),
        (f"Bearer {codes.new_resume_code(key)}", 404, "unknown_code"),  # well-formed, no such participant
    ]
    before = snapshot(db)
    for header, status, error in cases:
        headers = {} if header is None else {"Authorization": header}
        for method, path, body in (
            ("GET", "/api/session", None),
            ("POST", "/api/session/play", {"position": 1}),
            ("POST", "/api/session/ratings", rating_body(session["trials"][0], "x")),
            ("POST", "/api/session/resume", {}),
            ("POST", "/api/session/save", {}),
            ("POST", "/api/session/complete", {}),
        ):
            payload = None if body is None else {"request_id": rid(), **body}
            r = client.request(method, path, headers=headers, json=payload)
            refused(r, status, error)
    assert snapshot(db) == before


def test_bad_starts(client, db):
    before = snapshot(db)
    cases = [
        ({**start_body(), "consent": False}, "no_consent"),
        ({**start_body(), "consent": "yes"}, "no_consent"),
        ({k: v for k, v in start_body().items() if k != "consent"}, "missing_field"),
        ({**start_body(), "demographics": {**DEMOGRAPHICS, "age": "30"}}, "bad_age"),
        ({**start_body(), "demographics": {**DEMOGRAPHICS, "region": "Mars"}}, "bad_region"),
        (
            {**start_body(), "demographics": {k: v for k, v in DEMOGRAPHICS.items() if k != "gender"}},
            "bad_gender",
        ),
        ({**start_body(), "demographics": {**DEMOGRAPHICS, "name": "Ada"}}, "bad_demographics"),
        ({**start_body(), "demographics": "21-30"}, "bad_demographics"),
        ({**start_body(), "platform": {"platform": "facebook", "pid": "x"}}, "bad_platform"),
        ({**start_body(), "platform": {"platform": ["mturk"], "pid": "x"}}, "bad_platform"),
        ({**start_body(), "platform": "prolific"}, "bad_platform"),
        ({**start_body(), "demographics": {**DEMOGRAPHICS, "age": ["21-30"]}}, "bad_age"),
        ({**start_body(), "platform": {"platform": "mturk", "pid": "a b"}}, "bad_platform"),
        ({**start_body(), "platform": {"platform": "mturk", "pid": "A1", "ip": "1.2.3.4"}}, "bad_platform"),
    ]
    for body, error in cases:
        refused(client.post("/api/participants", json=body), 400, error)
    assert snapshot(db) == before


def test_bodies_that_are_not_json_objects(client, db, ready):
    code, trial, play_id, _ = ready
    before = snapshot(db)
    h = bearer(code)
    refused(
        client.post("/api/session/ratings", headers={**h, "Content-Type": "text/plain"}, content=b"{}"),
        415,
        "not_json",
    )
    refused(
        client.post(
            "/api/session/ratings", headers={**h, "Content-Type": "application/json"}, content=b"{oops"
        ),
        400,
        "bad_json",
    )
    refused(
        client.post(
            "/api/session/ratings", headers={**h, "Content-Type": "application/json"}, content=b"[1, 2]"
        ),
        400,
        "bad_json",
    )
    refused(
        client.post(
            "/api/session/ratings", headers={**h, "Content-Type": "application/json"}, content=b"\xff\xfe"
        ),
        400,
        "bad_json",
    )
    for hostile in (b'{"rating": ' + b"9" * 5000 + b"}", b"[" * 4000 + b"]" * 4000):
        r = client.post(
            "/api/session/ratings", headers={**h, "Content-Type": "application/json"}, content=hostile
        )
        refused(r, 400, "bad_json")
    assert snapshot(db) == before


def test_oversized_requests(client, db, ready):
    code, trial, play_id, _ = ready
    before = snapshot(db)
    body = rating_body(trial, play_id)
    big = {**body, "padding": "x" * 9000}
    refused(client.post("/api/session/ratings", headers=bearer(code), json=big), 413, "too_large", "8192")
    refused(
        client.post("/api/participants", json={**start_body(), "padding": "x" * 100_000}), 413, "too_large"
    )

    def chunks():  # no Content-Length: the server counts what arrives
        for _ in range(20):
            yield b" " * 1000

    r = client.post(
        "/api/session/ratings", headers={**bearer(code), "Content-Type": "application/json"}, content=chunks()
    )
    refused(r, 413, "too_large")
    assert snapshot(db) == before
    assert client.post("/api/session/ratings", headers=bearer(code), json=body).status_code == 201


def test_unknown_paths_and_methods(client):
    refused(client.get("/api/nothing"), 404, "not_found", "/api/nothing")
    refused(client.post("/api/session/delete", json={}), 404, "not_found")
    refused(client.delete("/api/session"), 405, "method_not_allowed")
    refused(client.get("/stimuli/0123456789abcdef.mp4"), 404, "not_found")


def test_answers_are_not_cached_and_carry_security_headers(client):
    r = client.get("/api/study")
    assert r.headers["cache-control"] == "no-store"
    assert r.headers["referrer-policy"] == "no-referrer"
    assert r.headers["x-content-type-options"] == "nosniff"
    assert "default-src 'self'" in r.headers["content-security-policy"]
    assert "server" not in r.headers


def test_videos_are_served_by_content_and_support_ranges(client, app, stimuli):
    code, session = start(client)
    granted = play(client, code, 1)
    (condition,) = app.survey.db.run(
        lambda tx: tx.one(
            "SELECT condition FROM trials WHERE participant = ? AND position = 1", (session["participant"],)
        )
    )
    video = granted["video"]
    assert re.fullmatch(r"/stimuli/[0-9a-f]{32}\.mp4", video)
    r = client.get(video)
    assert r.status_code == 200 and r.headers["content-type"] == "video/mp4"
    assert r.content == (stimuli / f"{granted['state']}_{condition}.mp4").read_bytes()
    part = client.get(video, headers={"Range": "bytes=0-99"})
    assert part.status_code == 206 and len(part.content) == 100
    urls = {s.url for s in app.survey.stimuli.values()}
    assert len(urls) == 28 and video in urls


def test_wrong_admin_token(client, db):
    start(client)
    before = snapshot(db)
    for path in (
        "/api/admin/progress",
        "/api/admin/ratings.csv",
        "/api/admin/ratings.json",
        "/api/admin/participants.csv",
        "/api/admin/participants.json",
    ):
        refused(client.get(path), 401, "missing_admin_token")
        refused(
            client.get(path, headers={"Authorization": "Bearer wrong-token-wrong-token"}),
            403,
            "wrong_admin_token",
        )
        refused(
            client.get(path, headers={"Authorization": ADMIN["Authorization"][:-1]}), 403, "wrong_admin_token"
        )
        refused(
            client.get(path, headers={"Authorization": "Token " + ADMIN["Authorization"][7:]}),
            401,
            "bad_admin_token",
        )
        assert client.get(path, headers=ADMIN).status_code == 200
    refused(client.get("/api/admin/trials.csv", headers=ADMIN), 404, "not_found")
    refused(client.get("/api/admin/ratings.xml", headers=ADMIN), 404, "not_found")
    assert snapshot(db) == before


def test_the_store_refuses_what_the_checks_let_through(db):
    """The database's own constraints: a rating out of range never lands, even past the API."""

    def bad(tx):
        tx.execute(
            "INSERT INTO ratings (participant, state, condition, position, rating, response_time_ms, "
            "rated_ms, request_id, presets) "
            "VALUES ('P', 'joy', 'control', 1, 11, 0, 0, 'r-0123456789abcdef', 'paper2010')"
        )

    before = snapshot(db)
    with pytest.raises(Exception):  # noqa: B017 - sqlite3.IntegrityError or psycopg's CheckViolation
        db.run(bad)
    assert snapshot(db) == before
    assert store.RATING_COLUMNS == (
        "participant",
        "state",
        "condition",
        "position",
        "rating",
        "response_time_ms",
        "rated_at",
        "play_to_rating_ms",
        "presets",
    )


#: Text as a client may send it: any code point, lone surrogates ("\\ud800", which JSON can
#: carry and Python decodes to a str that cannot be encoded) drawn often, not once in 300.
TEXT = (
    st.text(max_size=30)
    | st.text(st.characters(min_codepoint=0xD780, max_codepoint=0xE080, exclude_categories=()), max_size=6)
    | st.sampled_from(["\ud800", "\udfff", "a\udc00b", "\ud83d", "\ud83d\ude00"])
)
JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False, allow_infinity=False) | TEXT,
    lambda children: st.lists(children, max_size=4) | st.dictionaries(TEXT, children, max_size=4),
    max_leaves=12,
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    field=st.sampled_from(["position", "state", "play_id", "rating", "response_time_ms", "request_id"]),
    value=JSON,
)
def test_any_json_in_a_rating_field_is_a_4xx_or_stored(client, db, ready, field, value):
    code, trial, play_id, _ = ready
    before = snapshot(db)
    r = post_json(client, "/api/session/ratings", rating_body(trial, play_id, **{field: value}), bearer(code))
    assert r.status_code in (201, 400, 409), r.text
    assert r.json()["message" if r.status_code >= 400 else "rating"]
    if r.status_code != 201:
        assert snapshot(db) == before


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    body=st.dictionaries(
        st.sampled_from(["request_id", "consent", "demographics", "platform", "x"]) | TEXT, JSON
    )
)
def test_any_json_as_a_start_is_a_4xx(client, db, body):
    before = snapshot(db)
    r = post_json(client, "/api/participants", body)
    assert r.status_code in (400, 409), r.text
    assert r.json()["message"] and snapshot(db) == before


# ----- a write that cannot begin in time (issue 12, point 2) ---------------------------------------
@pytest.fixture
def impatient(make_config, clock):
    """A client of a server whose writes may wait at most 0.5 s to begin."""
    from starlette.testclient import TestClient

    from respira.survey.server import create_app

    app = create_app(make_config(write_timeout=0.5))
    with TestClient(app, base_url="http://127.0.0.1:8000") as test_client:
        test_client.clock = clock
        test_client.db = app.survey.db
        yield test_client


def test_a_write_that_cannot_begin_in_time_is_answered_503(impatient, db_url):
    from survey_helpers import HeldWrites

    client = impatient
    code, session = start(client)
    trial = session["trials"][0]
    granted = play(client, code, 1)
    watch(client, granted)
    body = rating_body(trial, granted["play_id"])
    before = snapshot(client.db)
    with HeldWrites(client.db, session["participant"], db_url):
        r = client.post("/api/session/ratings", headers=bearer(code), json=body)
    refused(r, 503, "busy", "nothing was stored")
    assert r.headers["retry-after"] == "1"
    assert snapshot(client.db) == before  # not applied, not even after the hold ended
    # sent again with the same request id: applied now, once
    assert client.post("/api/session/ratings", headers=bearer(code), json=body).status_code == 201


# ----- lone surrogates (issue 12, point 3) ---------------------------------------------------------
LONE = "\ud800"


def surrogate_requests(code: str, trial: dict, play_id: str):
    """(method, path, headers, body): a lone surrogate in each field of each request, as a value
    and as a key."""
    good_start = start_body(platform={"platform": "prolific", "pid": "P1", "study": "S1", "session": "X1"})
    for field in ("request_id", "consent", "demographics", "platform"):
        yield "POST", "/api/participants", {}, {**good_start, field: LONE}
    for field in ("age", "gender", "education", "region", LONE):
        yield "POST", "/api/participants", {}, {**good_start, "demographics": {**DEMOGRAPHICS, field: LONE}}
    for field in ("platform", "pid", "study", "session", LONE):
        yield (
            "POST",
            "/api/participants",
            {},
            {**good_start, "platform": {**good_start["platform"], field: LONE}},
        )
    yield "POST", "/api/participants", {}, {**good_start, LONE: 1}
    h = bearer(code)
    rating = rating_body(trial, play_id)
    for field in (*rating, LONE):
        yield "POST", "/api/session/ratings", h, {**rating, field: LONE}
    for path, body in (
        ("play", {"request_id": rid(), "position": trial["position"]}),
        ("save", {"request_id": rid()}),
        ("resume", {"request_id": rid()}),
        ("complete", {"request_id": rid()}),
    ):
        for field in (*body, LONE):
            yield "POST", f"/api/session/{path}", h, {**body, field: LONE}
    yield "GET", "/api/%ED%A0%80", {}, None  # the UTF-8 of a surrogate, percent-encoded
    yield "GET", "/api/session", {"Authorization": "Bearer \xed\xa0\x80".encode("latin-1")}, None


def test_a_lone_surrogate_in_any_field_is_a_4xx(client, db, ready):
    code, trial, play_id, _ = ready
    before = snapshot(db)
    n = 0
    for method, path, headers, body in surrogate_requests(code, trial, play_id):
        content = None if body is None else json.dumps(body).encode()  # "\ud800" as JSON writes it
        h = {**headers, "Content-Type": "application/json"} if body is not None else headers
        r = client.request(method, path, headers=h, content=content)
        assert 400 <= r.status_code < 500, (path, body, r.status_code, r.text)
        answer = r.json()
        assert answer["error"] and answer["message"], answer
        n += 1
    assert n > 30
    assert snapshot(db) == before


def test_a_bug_is_a_500_in_json_and_one_line_once(client, monkeypatch, capfd):
    """A failure the server does not expect: a 500 JSON answer, one line (type and place, nothing
    of the request) the first time, nothing the next times."""
    from respira.survey import server

    def broken(tx, *args):
        raise ValueError("secret input \ud800")

    code, _ = start(client)
    monkeypatch.setattr(store, "session", broken)
    monkeypatch.setattr(server, "_crashes", set())
    capfd.readouterr()
    for _ in range(3):
        refused(client.get("/api/session", headers=bearer(code)), 500, "internal")
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and "internal error ValueError at " in err and "secret" not in err, err


# ----- blinding (issue 12, point 6) ---------------------------------------------------------------
def _names_a_condition(value) -> list:
    """Every place in a JSON value that names a condition (as a key or as a value)."""
    found = []
    if isinstance(value, dict):
        for k, v in value.items():
            if k in ("condition", "conditions") or k in ("control", "expressive"):
                found.append(k)
            found += _names_a_condition(v)
    elif isinstance(value, list):
        for v in value:
            found += _names_a_condition(v)
    elif isinstance(value, str) and ("control" in value or "expressive" in value):
        found.append(value)
    return found


def test_nothing_a_participant_receives_names_a_condition(client, db):
    """Every answer of the participant's whole path: positions, states and play ids, never a
    condition; the session lists no video (the play answer gives the one to play)."""
    answers = [client.get("/api/study").json()]
    r = client.post("/api/participants", json=start_body())
    code, session = r.json()["resume_code"], r.json()["session"]
    answers.append(r.json())
    assert all(set(t) == {"position", "state", "rated"} for t in session["trials"])
    h = bearer(code)
    for path in ("save", "resume"):
        answers.append(client.post(f"/api/session/{path}", headers=h, json={"request_id": rid()}).json())
    for trial in session["trials"]:
        granted = play(client, trial_code := code, trial["position"])
        assert set(granted) == {"position", "state", "play_id", "video", "min_watch_ms"}
        watch(client, granted)
        body = {
            "request_id": rid(),
            "position": trial["position"],
            "state": trial["state"],
            "play_id": granted["play_id"],
            "rating": 5,
            "response_time_ms": 700,
        }
        stored = client.post("/api/session/ratings", headers=bearer(trial_code), json=body)
        assert stored.status_code == 201, stored.text
        answers += [granted, stored.json()]
        answers.append(client.get("/api/session", headers=h).json())
    answers.append(client.post("/api/session/complete", headers=h, json={"request_id": rid()}).json())
    assert [_names_a_condition(a) for a in answers] == [[] for _ in answers]
    # the researcher's side still has them all
    rows = client.get("/api/admin/ratings.json", headers=ADMIN).json()
    assert {r["condition"] for r in rows} == {"control", "expressive"} and len(rows) == 28


def test_a_rating_does_not_name_its_condition(client, db, ready):
    code, trial, play_id, _ = ready
    before = snapshot(db)
    body = {**rating_body(trial, play_id), "condition": "control"}
    refused(client.post("/api/session/ratings", headers=bearer(code), json=body), 400, "unknown_field")
    assert snapshot(db) == before


# ----- timing (issue 12, point 7) ----------------------------------------------------------------
def test_the_watch_time_counts_from_the_grant_not_from_the_request(client, db, db_url):
    """A play request that waited (a busy writer, a held lock) is granted when its transaction
    runs: a rating sent the moment the grant arrives is too early, however long the wait."""
    from concurrent.futures import ThreadPoolExecutor

    from survey_helpers import HeldWrites

    code, session = start(client)
    trial = session["trials"][0]
    with ThreadPoolExecutor(1) as pool, HeldWrites(db, session["participant"], db_url) as held:
        asked = pool.submit(play, client, code, 1)
        held.wait_for_waiter()
        client.clock.advance(10_000)  # the request waits 10 s, longer than the video
    granted = asked.result(30)
    before = snapshot(db)
    r = client.post("/api/session/ratings", headers=bearer(code), json=rating_body(trial, granted["play_id"]))
    refused(r, 409, "too_early", "has not finished")
    assert snapshot(db) == before
    watch(client, granted)
    assert (
        client.post(
            "/api/session/ratings", headers=bearer(code), json=rating_body(trial, granted["play_id"])
        ).status_code
        == 201
    )


def test_the_server_keeps_its_own_play_to_rating_time(client, db):
    """Beside the page's response_time_ms (from the video's end to the click), the server's
    play_to_rating_ms: from the play's grant to the rating's arrival, on the server's clock."""
    code, session = start(client)
    waited = []
    for trial, extra in zip(session["trials"][:3], (0, 1234, 60_000), strict=True):
        granted = play(client, code, trial["position"])
        watch(client, granted)
        client.clock.advance(extra)
        waited.append(granted["min_watch_ms"] + extra)
        r = client.post(
            "/api/session/ratings", headers=bearer(code), json=rating_body(trial, granted["play_id"], rt=999)
        )
        assert r.status_code == 201
    rows = client.get("/api/admin/ratings.json", headers=ADMIN).json()
    assert [r["response_time_ms"] for r in rows] == [999, 999, 999]
    for row, least in zip(rows, waited, strict=True):
        # the fake clock adds what the test skipped to real time, which goes on a few ms
        assert least <= row["play_to_rating_ms"] < least + 5000, (row, least)
    csv_head = client.get("/api/admin/ratings.csv", headers=ADMIN).text.splitlines()[0]
    assert csv_head.split(",") == list(store.RATING_COLUMNS) and ",play_to_rating_ms," in csv_head


def test_the_docs_define_response_time_ms_alike():
    """docs/survey.md and docs/study-data.md say the same of response_time_ms and play_to_rating_ms."""
    from survey_helpers import REPO

    survey = (REPO / "docs" / "survey.md").read_text(encoding="utf-8")
    data = (REPO / "docs" / "study-data.md").read_text(encoding="utf-8")
    for column, words in (
        ("response_time_ms", "from the end of the video (when the rating buttons open) to the click"),
        ("play_to_rating_ms", "from the grant of the video's play to the rating's arrival"),
    ):
        assert words in survey and words in data, column
    assert "from the video's start to the rating" not in data


# ----- platform ids: pseudonymous, kept for a stated time, flagged when repeated (point 4) ---------
def prolific(pid: str) -> dict:
    return {"platform": "prolific", "pid": pid, "study": "S1", "session": "X" + pid}


def test_the_study_says_how_long_platform_ids_are_kept(client):
    study = client.get("/api/study").json()
    assert study["platform_id_days"] == 30
    assert study["platform_labels"] == {"prolific": "Prolific ID", "mturk": "MTurk Worker ID"}


def test_a_platform_id_that_started_more_than_one_session_is_flagged(client, db):
    first, _ = start(client, platform=prolific("5f1a2b3c4d5e6f7a8b9c0d1e"))
    start(client, platform=prolific("aaaaaaaaaaaaaaaaaaaaaaaa"))
    start(client)
    again, _ = start(client, platform=prolific("5f1a2b3c4d5e6f7a8b9c0d1e"))  # the same person, again
    people = client.get("/api/admin/participants.json", headers=ADMIN).json()
    assert [p["platform_sessions"] for p in people] == [2, 1, None, 2]
    csv_head = client.get("/api/admin/participants.csv", headers=ADMIN).text.splitlines()[0]
    assert csv_head.split(",") == list(store.PARTICIPANT_COLUMNS) and "platform_sessions" in csv_head
    progress = client.get("/api/admin/progress", headers=ADMIN).json()
    assert progress["participants"]["repeated_platform_ids"] == 1


def test_platform_ids_are_erased_after_payment(client, db):
    """The admin view's "erase the platform ids of completed sessions": their ids go, the
    sessions in progress keep theirs (they are not paid yet), the repeat flag stays."""
    done, session = start(client, platform=prolific("5f1a2b3c4d5e6f7a8b9c0d1e"))
    for trial in session["trials"]:
        rate(client, done, trial)
    assert (
        client.post("/api/session/complete", headers=bearer(done), json={"request_id": rid()}).status_code
        == 200
    )
    start(client, platform=prolific("5f1a2b3c4d5e6f7a8b9c0d1e"))
    start(client, platform=prolific("bbbbbbbbbbbbbbbbbbbbbbbb"))
    refused(client.post("/api/admin/forget-platform-ids", json={}), 401, "missing_admin_token")
    r = client.post("/api/admin/forget-platform-ids", headers=ADMIN, json={})
    assert r.status_code == 200 and r.json() == {"erased": 1}
    people = client.get("/api/admin/participants.json", headers=ADMIN).json()
    assert [
        (p["platform"], p["platform_pid"], p["platform_study"], p["platform_session"]) for p in people
    ] == [
        ("prolific", None, None, None),
        ("prolific", "5f1a2b3c4d5e6f7a8b9c0d1e", "S1", "X5f1a2b3c4d5e6f7a8b9c0d1e"),
        ("prolific", "bbbbbbbbbbbbbbbbbbbbbbbb", "S1", "Xbbbbbbbbbbbbbbbbbbbbbbbb"),
    ]
    assert [p["platform_sessions"] for p in people] == [2, 2, 1]
    assert client.post("/api/admin/forget-platform-ids", headers=ADMIN, json={}).json() == {"erased": 0}


def test_platform_ids_are_erased_when_their_time_is_up(make_config, clock, db_url):
    """No platform id outlives what the consent page promised: at start (and every hour) the
    server erases those of sessions started more than --platform-id-days ago."""
    from starlette.testclient import TestClient

    from respira.survey.server import create_app

    day = 24 * 3600 * 1000
    with TestClient(create_app(make_config()), base_url="http://127.0.0.1:8000") as client:
        client.clock = clock
        start(client, platform=prolific("cccccccccccccccccccccccc"))
        clock.advance(-9 * day)
        start(client, platform=prolific("dddddddddddddddddddddddd"))
        clock.advance(9 * day)
    clock.advance(25 * day)  # 25 days after the first, 34 after the second
    with TestClient(create_app(make_config(platform_id_days=30)), base_url="http://127.0.0.1:8000") as client:
        people = client.get("/api/admin/participants.json", headers=ADMIN).json()
    assert [p["platform_pid"] for p in people] == [None, "cccccccccccccccccccccccc"]


# ----- shutdown (issue 12, point 8) --------------------------------------------------------------
def test_a_write_still_queued_at_shutdown_is_dropped_and_answered_503(stimuli, clock, tmp_path):
    """Shutdown begins while a rating waits behind the SQLite writer: after the drain's grace
    (3 s, less than the 10 s write timeout) it is answered 503 shutting_down and never applied;
    a new request is refused the same way at once."""
    import time
    from concurrent.futures import ThreadPoolExecutor

    from starlette.testclient import TestClient
    from survey_helpers import ADMIN_TOKEN, DIST, HeldWrites

    from respira.survey.config import Config
    from respira.survey.server import create_app

    db_url = f"sqlite:///{tmp_path / 'survey.sqlite3'}"
    app = create_app(Config(db_url=db_url, stimuli_dir=stimuli, admin_token=ADMIN_TOKEN, dist_dir=DIST))
    with TestClient(app, base_url="http://127.0.0.1:8000") as client:
        client.clock = clock
        code, session = start(client)
        trial = session["trials"][0]
        granted = play(client, code, 1)
        watch(client, granted)
        db = app.survey.db
        before = snapshot(db)
        body = rating_body(trial, granted["play_id"])
        with ThreadPoolExecutor(1) as pool, HeldWrites(db, session["participant"], db_url) as held:
            asked = pool.submit(client.post, "/api/session/ratings", headers=bearer(code), json=body)
            held.wait_for_waiter()
            t0 = time.monotonic()
            client.portal.call(app.survey.begin_drain)
            r = asked.result(20)
            took = time.monotonic() - t0
        refused(r, 503, "shutting_down", "send the request again")
        assert 2.5 < took < 8, took
        assert snapshot(db) == before
        refused(client.post("/api/session/ratings", headers=bearer(code), json=body), 503, "shutting_down")
        assert snapshot(db) == before


# ----- small ones (issue 12, point 9) -----------------------------------------------------------
@pytest.mark.parametrize("pid", ["-1", "-abc", "_x", "=HYPERLINK(1)", "+1", "@SUM(A1)"])
def test_a_platform_id_must_begin_with_a_letter_or_digit(client, db, pid):
    """A spreadsheet reads a cell that begins with - = + @ as a formula: no platform id may."""
    before = snapshot(db)
    refused(
        client.post("/api/participants", json=start_body(platform={"platform": "mturk", "pid": pid})),
        400,
        "bad_platform",
        "'platform.pid'",
    )
    assert snapshot(db) == before


def test_no_csv_cell_begins_like_a_formula(client, db):
    """Defence in depth: a value stored before that rule (or by hand) is written with a leading
    apostrophe in the CSV exports (the JSON ones keep it as it is)."""
    start(client, platform={"platform": "mturk", "pid": "A1B2C3"})
    db.run(lambda tx: tx.execute("UPDATE participants SET platform_pid = '-2+3', platform_study = '=1+1'"))
    text = client.get("/api/admin/participants.csv", headers=ADMIN).text
    row = text.splitlines()[1].split(",")
    assert "'-2+3" in row and "'=1+1" in row
    assert client.get("/api/admin/participants.json", headers=ADMIN).json()[0]["platform_pid"] == "-2+3"


@pytest.mark.parametrize(
    "method,path", [("GET", "/"), ("GET", "/api/study"), ("POST", "/api/participants"), ("GET", "/assets")]
)
def test_a_request_for_another_host_is_refused(client, db, method, path):
    """DNS rebinding: a page on evil.example whose name now points here reaches nothing."""
    before = snapshot(db)
    body = start_body() if method == "POST" else None
    for host in ("evil.example", "evil.example:8000", "127.0.0.1.evil.example"):
        r = client.request(method, path, headers={"Host": host}, json=body)
        refused(r, 421, "unknown_host", "--allowed-host")
        assert "location" not in r.headers
    assert snapshot(db) == before
    for host in ("127.0.0.1:8000", "localhost", "LOCALHOST:8000", "[::1]:8000"):
        assert client.request("GET", "/api/health", headers={"Host": host}).status_code == 200


def test_assets_never_redirect_and_hashed_ones_are_cached_for_a_year(client, dist):
    for path in ("/assets", "/assets/", "/assets/../index.html"):
        r = client.get(path, follow_redirects=False)
        assert r.status_code == 404 and "location" not in r.headers, (path, r.status_code, r.headers)
    page = client.get("/")
    assert page.headers["cache-control"] == "no-cache"
    scripts = re.findall(r'(?:src|href)="(/assets/[^"]+)"', page.text)
    assert scripts
    for asset in scripts:
        r = client.get(asset)
        assert r.status_code == 200 and r.headers["cache-control"] == "public, max-age=31536000, immutable"
