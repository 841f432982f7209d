"""Two preset sets in the survey: one stimuli folder per set, a within-subjects design (every
participant rates all 56 videos) or a between-subjects one (each is assigned one set, balanced),
the set of every trial and rating stored and exported, and databases of schema version 2
upgraded with everything they held.

Each database test runs on SQLite and on PostgreSQL (the ``db_url`` fixture)."""

from __future__ import annotations

import csv
import io
import json
import shutil
from collections import Counter
from contextlib import contextmanager

import pytest
from survey_helpers import ADMIN, bearer, rid, start_body
from test_survey_api import play, rate, rating_body, refused, start, watch

from respira.library import CONDITIONS, PRESET_SETS, STATES
from respira.survey import codes, store
from respira.survey.config import StimuliError, folder_presets, load_stimulus_sets
from respira.survey.db import SCHEMA_VERSION, open_database

A, B = PRESET_SETS  # paper2010 (the fixture `stimuli`, no manifest), respira2026 (`stimuli_b`)


@contextmanager
def serving(make_config, **changes):
    """A client of an in-process survey app made with ``changes`` to the test configuration."""
    from starlette.testclient import TestClient

    from respira.survey.server import create_app

    with TestClient(create_app(make_config(**changes)), base_url="http://127.0.0.1:8000") as client:
        yield client  # the caller sets client.clock (the fake clock fixture)


@pytest.fixture
def within(make_config, clock, stimuli, stimuli_b):
    with serving(make_config, stimuli_dirs=(stimuli, stimuli_b), design="within") as client:
        client.clock = clock
        yield client


@pytest.fixture
def between(make_config, clock, stimuli, stimuli_b):
    with serving(make_config, stimuli_dirs=(stimuli, stimuli_b), design="between") as client:
        client.clock = clock
        yield client


def video_sets(client) -> dict[str, str]:
    """Each served video's URL → its set (what the researcher knows, never the page)."""
    survey = client.app.survey
    return {stim.url: name for (name, _, _), stim in survey.stimuli.items()}


def ratings_csv(client) -> list[dict[str, str]]:
    text = client.get("/api/admin/ratings.csv", headers=ADMIN).text
    return list(csv.DictReader(io.StringIO(text)))


def rate_all(client, code, session) -> list[dict]:
    """Rate every trial of the session in its order; the play answers."""
    plays = []
    for trial in session["trials"]:
        granted = play(client, code, trial["position"])
        watch(client, granted)
        r = client.post(
            "/api/session/ratings",
            headers=bearer(code),
            json=rating_body(trial, granted["play_id"], rating=1 + trial["position"] % 10),
        )
        assert r.status_code == 201, r.text
        plays.append(granted)
    return plays


# ----- the order of the trials --------------------------------------------------------------------
def test_one_set_keeps_the_papers_order():
    for _ in range(200):
        trials = store.random_trials()
        assert [t[0] for t in trials] == list(range(1, 29))
        assert {t[3] for t in trials} == {A}
        assert Counter((t[1], t[2]) for t in trials) == {(s, c): 1 for s in STATES for c in CONDITIONS}
        # each state's two videos one after the other
        assert all(trials[i][1] == trials[i + 1][1] for i in range(0, 28, 2))


def test_two_sets_interleaved_never_four_of_a_state_in_a_row():
    first_half_b, orders = [], set()
    for _ in range(300):
        trials = store.random_trials((A, B))
        assert [t[0] for t in trials] == list(range(1, 57))
        # never the same video twice: every (set, state, condition) once
        assert Counter((t[3], t[1], t[2]) for t in trials) == {
            (n, s, c): 1 for n in (A, B) for s in STATES for c in CONDITIONS
        }
        pairs = [(trials[i][3], trials[i][1]) for i in range(0, 56, 2)]
        # a (set, state)'s two videos together, one of each condition
        assert all(
            trials[i][1:2] + trials[i][3:] == trials[i + 1][1:2] + trials[i + 1][3:] for i in range(0, 56, 2)
        )
        assert all({trials[i][2], trials[i + 1][2]} == set(CONDITIONS) for i in range(0, 56, 2))
        # a state's two pairs (one per set) are never next to each other
        assert all(p[1] != q[1] for p, q in zip(pairs, pairs[1:], strict=False))
        first_half_b.append(sum(name == B for name, _ in pairs[:14]))
        orders.add(tuple(pairs))
    assert len(orders) == 300  # drawn, not fixed
    # the sets are interleaved at random, not in blocks: the first half holds about 7 of each
    assert 6 <= sum(first_half_b) / len(first_half_b) <= 8 and min(first_half_b) < 7 < max(first_half_b)


class _Counts:
    """A stand-in transaction that answers the between-subjects count."""

    def __init__(self, rows):
        self.rows = rows

    def all(self, sql, params=()):
        assert "design = 'between'" in sql
        return self.rows


def test_between_assignment_goes_to_the_set_fewer_have_started_ties_at_random():
    assert {store.assign_between(_Counts([(A, 3), (B, 4)]), (A, B)) for _ in range(50)} == {A}
    assert {store.assign_between(_Counts([(A, 5)]), (A, B)) for _ in range(50)} == {B}
    drawn = Counter(store.assign_between(_Counts([(A, 2), (B, 2)]), (A, B)) for _ in range(400))
    assert set(drawn) == {A, B} and min(drawn.values()) > 120  # each about 200
    drawn = Counter(store.assign_between(_Counts([]), (A, B)) for _ in range(400))
    assert set(drawn) == {A, B} and min(drawn.values()) > 120
    # a set no longer served does not count
    assert {store.assign_between(_Counts([(A, 1), ("gone", 9)]), (A, B)) for _ in range(50)} == {B}


# ----- within-subjects ----------------------------------------------------------------------------
def test_a_within_session_rates_56_videos_and_exports_both_sets(within):
    study = within.get("/api/study").json()
    assert study["n_trials"] == 56
    code, session = start(within)
    assert session["total"] == 56 and len(session["trials"]) == 56
    assert Counter(t["state"] for t in session["trials"]) == dict.fromkeys(STATES, 4)
    survey = within.app.survey
    assert session["watch_ms"] == survey.watch[A] + survey.watch[B]
    plays = rate_all(within, code, session)
    # 56 different videos, each by its content's hash: the URL names neither set nor condition
    assert len({p["video"] for p in plays}) == 56
    assert all(p["video"].removeprefix("/stimuli/").removesuffix(".mp4").isalnum() for p in plays)
    sets_of = video_sets(within)
    assert Counter(sets_of[p["video"]] for p in plays) == {A: 28, B: 28}
    done = within.post("/api/session/complete", headers=bearer(code), json={"request_id": rid()})
    assert done.status_code == 200 and done.json()["completion_code"]
    rows = ratings_csv(within)
    assert len(rows) == 56 and Counter(r["presets"] for r in rows) == {A: 28, B: 28}
    assert Counter((r["presets"], r["state"], r["condition"]) for r in rows) == {
        (n, s, c): 1 for n in (A, B) for s in STATES for c in CONDITIONS
    }
    # the set in the export is the set of the video that was played at that position
    by_position = {p["position"]: sets_of[p["video"]] for p in plays}
    assert all(r["presets"] == by_position[int(r["position"])] for r in rows)
    assert [int(r["position"]) for r in rows] == list(range(1, 57))
    people = within.get("/api/admin/participants.json", headers=ADMIN).json()
    assert [(p["design"], p["presets"], p["ratings"]) for p in people] == [("within", None, 56)]
    progress = within.get("/api/admin/progress", headers=ADMIN).json()
    assert progress["design"] == "within" and progress["ratings"]["expected_per_participant"] == 56
    assert [(s["presets"], s["ratings"], s["sessions"]) for s in progress["sets"]] == [
        (A, 28, {"started": 1, "completed": 1}),
        (B, 28, {"started": 1, "completed": 1}),
    ]
    assert progress["designs"] == [{"design": "within", "presets": None, "started": 1, "completed": 1}]
    assert all(e[c]["n"] == 1 for s in progress["sets"] for e in s["states"] for c in CONDITIONS)


def test_a_within_session_names_no_set_to_the_participant(within):
    """Nothing the page receives names a set (nor a condition)."""
    code, session = start(within)
    seen = [json.dumps(session), json.dumps(within.get("/api/study").json())]
    for trial in session["trials"][:4]:
        granted = play(within, code, trial["position"])
        seen.append(json.dumps(granted))
        watch(within, granted)
        stored = within.post(
            "/api/session/ratings", headers=bearer(code), json=rating_body(trial, granted["play_id"])
        )
        seen.append(stored.text)
    seen.append(within.get("/api/session", headers=bearer(code)).text)
    seen.append(within.post("/api/session/save", headers=bearer(code), json={"request_id": rid()}).text)
    for text in seen:
        for word in (*PRESET_SETS, "presets", *CONDITIONS):
            assert word not in text, (word, text[:200])


def test_within_save_and_resume_keeps_the_56_trials_and_the_order(within):
    code, session = start(within)
    for trial in session["trials"][:30]:
        rate(within, code, trial)
    saved = within.post("/api/session/save", headers=bearer(code), json={"request_id": rid()}).json()
    assert saved["rated"] == 30 and saved["next_position"] == 31 and saved["total"] == 56
    typed = code.lower().replace("0", "O")
    resumed = within.post("/api/session/resume", headers=bearer(typed), json={"request_id": rid()}).json()
    assert [t["state"] for t in resumed["trials"]] == [t["state"] for t in session["trials"]]
    for trial in session["trials"][30:]:
        last = rate(within, code, trial)
    assert last["rated"] == 56 and last["total"] == 56 and last["next_position"] is None


def test_within_refusals_name_the_56_positions(within):
    code, session = start(within)
    refused(
        within.post("/api/session/play", headers=bearer(code), json={"request_id": rid(), "position": 57}),
        400,
        "bad_position",
        "1 to 56",
    )
    refused(
        within.post("/api/session/play", headers=bearer(code), json={"request_id": rid(), "position": 56}),
        409,
        "out_of_order",
    )
    granted = play(within, code, 1)
    watch(within, granted)
    body = rating_body(session["trials"][0], granted["play_id"], presets=B)  # the page may not name it
    refused(within.post("/api/session/ratings", headers=bearer(code), json=body), 400, "unknown_field")
    early = within.post("/api/session/complete", headers=bearer(code), json={"request_id": rid()})
    refused(early, 409, "incomplete", "56 of the 56")


# ----- between-subjects ---------------------------------------------------------------------------
def test_between_assignment_balances_20_sessions_and_a_resumed_one_keeps_its_set(between):
    assert between.get("/api/study").json()["n_trials"] == 28
    sets_of = video_sets(between)
    people = []
    for _ in range(20):
        code, session = start(between)
        assert session["total"] == 28
        assert Counter((t["state"]) for t in session["trials"]) == dict.fromkeys(STATES, 2)
        people.append((code, session))
    exported = between.get("/api/admin/participants.json", headers=ADMIN).json()
    assigned = [p["presets"] for p in exported]
    assert Counter(assigned) == {A: 10, B: 10} and {p["design"] for p in exported} == {"between"}
    # after each pair of sessions the two sets are level: assignment balances as it goes
    assert all(Counter(assigned[: 2 * k]) == {A: k, B: k} for k in range(1, 11))
    survey = between.app.survey
    for (code, session), person in zip(people[:4], exported[:4], strict=True):
        assert session["watch_ms"] == survey.watch[person["presets"]]
        for trial in session["trials"][:3]:
            rate(between, code, trial)
        between.post("/api/session/save", headers=bearer(code), json={"request_id": rid()})
        again = between.post("/api/session/resume", headers=bearer(code), json={"request_id": rid()}).json()
        assert again["next_position"] == 4 and again["total"] == 28
        granted = play(between, code, 4)
        assert sets_of[granted["video"]] == person["presets"]  # the same set after resuming
    # one of them completes: 28 ratings, all of its set
    code, session = people[0]
    for trial in session["trials"][3:]:
        rate(between, code, trial)
    assert (
        between.post("/api/session/complete", headers=bearer(code), json={"request_id": rid()}).status_code
        == 200
    )
    rows = [r for r in ratings_csv(between) if r["participant"] == exported[0]["participant"]]
    assert len(rows) == 28 and {r["presets"] for r in rows} == {exported[0]["presets"]}
    progress = between.get("/api/admin/progress", headers=ADMIN).json()
    assert progress["design"] == "between" and progress["ratings"]["expected_per_participant"] == 28
    designs = {d["presets"]: d for d in progress["designs"]}
    assert designs[A]["started"] == designs[B]["started"] == 10
    assert sum(d["completed"] for d in designs.values()) == 1
    assert {s["presets"]: s["sessions"]["started"] for s in progress["sets"]} == {A: 10, B: 10}


def test_between_creation_sent_again_keeps_its_set(between):
    body = start_body()
    first = between.post("/api/participants", json=body).json()
    for _ in range(3):  # other participants start meanwhile
        start(between)
    again = between.post("/api/participants", json=body).json()
    assert again == first
    people = between.get("/api/admin/participants.json", headers=ADMIN).json()
    assert len(people) == 4 and Counter(p["presets"] for p in people) == {A: 2, B: 2}


def test_between_concurrent_creations_still_balance(make_config, stimuli, stimuli_b):
    """Creations that run at once (PostgreSQL: eight connections) are assigned one after the
    other: 20 at once give 10 and 10."""
    from respira.survey.server import Survey

    survey = Survey(make_config(stimuli_dirs=(stimuli, stimuli_b), design="between"))
    survey.open()
    try:
        futures = []
        for _ in range(20):
            request_id = rid()
            code = codes.resume_code_for(survey.key, request_id)
            claim = store.Claim.of(request_id, "start", None, {"n": request_id})
            args = (
                lambda: 1_000,
                claim,
                codes.code_hash(codes.normalise(code)),
                {"age": "21-30", "gender": "male", "education": "basic", "region": "asia"},
                None,
                "between",
                survey.sets,
                survey.watch,
            )
            futures.append(survey.db.submit_write(store.create_participant, args))
        for future in futures:
            future.result(60)
        people = survey.db.run(store.participant_rows)
        assert Counter(p["presets"] for p in people) == {A: 10, B: 10}
    finally:
        survey.close()


def test_a_session_of_a_set_no_longer_served_is_refused_not_crashed(make_config, clock, stimuli, stimuli_b):
    with serving(make_config, stimuli_dirs=(stimuli, stimuli_b), design="between") as client:
        client.clock = clock
        started = [start(client) for _ in range(2)]
        people = client.get("/api/admin/participants.json", headers=ADMIN).json()
    of = {p["presets"]: code for (code, _), p in zip(started, people, strict=True)}
    assert set(of) == {A, B}
    with serving(make_config, stimuli_dirs=(stimuli,)) as client:  # the server now has paper2010 only
        client.clock = clock
        assert play(client, of[A], 1)["video"].startswith("/stimuli/")
        gone = client.post(
            "/api/session/play", headers=bearer(of[B]), json={"request_id": rid(), "position": 1}
        )
        refused(gone, 409, "not_served")
        assert client.get("/api/session", headers=bearer(of[B])).json()["total"] == 28  # still readable


# ----- a database of schema version 2 ------------------------------------------------------------
SCHEMA_V2 = (
    "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    """CREATE TABLE participants (id TEXT PRIMARY KEY, code_hash TEXT NOT NULL UNIQUE, age TEXT NOT NULL,
        gender TEXT NOT NULL, education TEXT NOT NULL, region TEXT NOT NULL, platform TEXT, platform_pid TEXT,
        platform_study TEXT, platform_session TEXT, platform_sessions INTEGER, started_ms BIGINT NOT NULL,
        completed_ms BIGINT, completion_code TEXT, saves INTEGER NOT NULL DEFAULT 0,
        resumes INTEGER NOT NULL DEFAULT 0)""",
    """CREATE TABLE trials (participant TEXT NOT NULL REFERENCES participants (id),
        position INTEGER NOT NULL CHECK (position BETWEEN 1 AND 28), state TEXT NOT NULL,
        condition TEXT NOT NULL CHECK (condition IN ('control', 'expressive')), play_id TEXT, play_ms BIGINT,
        plays INTEGER NOT NULL DEFAULT 0, PRIMARY KEY (participant, position),
        UNIQUE (participant, state, condition))""",
    """CREATE TABLE ratings (participant TEXT NOT NULL, state TEXT NOT NULL, condition TEXT NOT NULL,
        position INTEGER NOT NULL, rating INTEGER NOT NULL CHECK (rating BETWEEN 1 AND 10),
        response_time_ms INTEGER NOT NULL CHECK (response_time_ms >= 0), rated_ms BIGINT NOT NULL,
        request_id TEXT NOT NULL UNIQUE, play_to_rating_ms BIGINT CHECK (play_to_rating_ms >= 0),
        PRIMARY KEY (participant, state, condition), UNIQUE (participant, position),
        FOREIGN KEY (participant, position) REFERENCES trials (participant, position))""",
    """CREATE TABLE requests (request_id TEXT PRIMARY KEY, participant TEXT, kind TEXT NOT NULL,
        at_ms BIGINT NOT NULL, fingerprint TEXT, answer TEXT)""",
)
KEY = bytes.fromhex("cd" * 32)
OLD_START = "old-start-request-v2-000001"
OLD_PLAY = "old-play-request-v2-0000002"


def _execute(db_url: str, statements) -> None:
    if db_url.startswith("sqlite:///"):
        import sqlite3

        conn = sqlite3.connect(db_url[len("sqlite:///") :])
        for statement, params in statements:
            conn.execute(statement, params)
        conn.commit()
        conn.close()
    else:
        import psycopg

        with psycopg.connect(db_url) as conn:
            for statement, params in statements:
                conn.execute(statement.replace("?", "%s"), params)


def _make_v2(db_url: str) -> str:
    """A study as schema version 2 left it: one participant (their real resume code, which is
    returned) with 28 trials, 2 of them rated, the third played — its play's answer in the
    ledger as version 2 wrote it (no set) — and a second participant who completed."""
    code = codes.resume_code_for(KEY, OLD_START)
    code_hash = codes.code_hash(codes.normalise(code))
    order = [(s, c) for s in STATES for c in CONDITIONS]
    play_claim = store.Claim.of(OLD_PLAY, "play", code_hash, {"position": 3})
    old_play = {"position": 3, "state": order[2][0], "condition": order[2][1], "play_id": "oldplay3"}
    statements = [(s, ()) for s in SCHEMA_V2]
    statements += [
        ("INSERT INTO meta VALUES ('schema_version', '2'), ('code_key', ?)", (KEY.hex(),)),
        (
            "INSERT INTO participants (id, code_hash, age, gender, education, region, started_ms) "
            "VALUES ('PV2AAAAAAAA', ?, '31-40', 'female', 'basic', 'europe', 1000)",
            (code_hash,),
        ),
        (
            "INSERT INTO participants (id, code_hash, age, gender, education, region, started_ms, "
            "completed_ms, completion_code) VALUES ('PV2BBBBBBBB', 'other', '41-50', 'male', 'phd', "
            "'asia', 500, 90000, 'DONE-CODE')",
            (),
        ),
    ]
    for pid in ("PV2AAAAAAAA", "PV2BBBBBBBB"):
        for position, (state, condition) in enumerate(order, 1):
            statements.append(
                (
                    "INSERT INTO trials (participant, position, state, condition, play_id, play_ms, plays) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?)",
                    (pid, position, state, condition, f"play{position}", 2000, 1),
                )
            )
        rated = 2 if pid == "PV2AAAAAAAA" else 28
        for position, (state, condition) in enumerate(order[:rated], 1):
            statements.append(
                (
                    "INSERT INTO ratings VALUES (?, ?, ?, ?, ?, 700, 5000, ?, 3100)",
                    (pid, state, condition, position, position % 10 + 1, f"{pid}-rating-{position:02}"),
                )
            )
    statements += [
        (
            "UPDATE trials SET play_id = 'oldplay3', play_ms = 1 "
            "WHERE participant = 'PV2AAAAAAAA' AND position = 3",
            (),
        ),
        (
            "INSERT INTO requests VALUES (?, 'PV2AAAAAAAA', 'play', 1, ?, ?)",
            (play_claim.key, play_claim.fingerprint, json.dumps(old_play)),
        ),
    ]
    _execute(db_url, statements)
    return code


def test_a_version_2_database_is_upgraded_keeps_every_rating_and_goes_on(db_url, make_config, clock, stimuli):
    code = _make_v2(db_url)
    db = open_database(db_url)
    try:
        version = db.run(lambda tx: tx.one("SELECT value FROM meta WHERE key = 'schema_version'")[0])
        assert version == str(SCHEMA_VERSION) == "3"
        rows = db.run(store.rating_rows)
        assert len(rows) == 30 and {r["presets"] for r in rows} == {A}
        assert [r["play_to_rating_ms"] for r in rows] == [3100] * 30
        people = db.run(store.participant_rows)
        assert [(p["participant"], p["design"], p["presets"], p["ratings"]) for p in people] == [
            ("PV2BBBBBBBB", "single", A, 28),
            ("PV2AAAAAAAA", "single", A, 2),
        ]
        trials = db.run(lambda tx: tx.all("SELECT DISTINCT presets FROM trials"))
        assert trials == [(A,)]
    finally:
        db.close()
    # the upgraded study goes on: the old participant resumes with their code, the play stored by
    # version 2 sent again gets its answer, and the session completes with 28 paper2010 ratings
    with serving(make_config, stimuli_dirs=(stimuli,)) as client:
        client.clock = clock
        resumed = client.post("/api/session/resume", headers=bearer(code), json={"request_id": rid()}).json()
        assert resumed["rated"] == 2 and resumed["next_position"] == 3 and resumed["total"] == 28
        again = client.post(
            "/api/session/play", headers=bearer(code), json={"request_id": OLD_PLAY, "position": 3}
        )
        assert again.status_code == 201 and again.json()["play_id"] == "oldplay3"
        assert again.json()["video"] == client.app.survey.stimuli[(A, *_order()[2])].url
        for trial in resumed["trials"][2:]:
            rate(client, code, trial)
        assert (
            client.post("/api/session/complete", headers=bearer(code), json={"request_id": rid()}).status_code
            == 200
        )
        rows = ratings_csv(client)
        assert len(rows) == 56 and {r["presets"] for r in rows} == {A}
        # and a new participant of the same (single-set) study
        new_code, session = start(client)
        assert session["total"] == 28
    reopened = open_database(db_url)  # opening an upgraded database again changes nothing
    try:
        assert len(reopened.run(store.rating_rows)) == 56
    finally:
        reopened.close()


def _order():
    return [(s, c) for s in STATES for c in CONDITIONS]


# ----- the stimuli folders ------------------------------------------------------------------------
def _copy(src, dst):
    shutil.copytree(src, dst)
    return dst


def test_a_folders_set_comes_from_its_manifest(tmp_path, stimuli, stimuli_b):
    assert folder_presets(stimuli) == A  # no manifest
    assert folder_presets(stimuli_b) == B
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / "manifest.json").write_text('{"description": "x", "videos": []}')
    assert folder_presets(folder) == A  # a manifest without the field
    sets = load_stimulus_sets([stimuli_b, stimuli])
    assert list(sets) == [B, A] and all(len(v) == 28 for v in sets.values())
    assert {s.presets for s in sets[B].values()} == {B}


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("{not json", ("manifest.json: not a readable manifest",)),
        ("[1, 2]", ("manifest.json: not a readable manifest", "JSON object")),
        ('{"presets": "respira2099"}', ('"presets" is "respira2099"', "paper2010, respira2026")),
        ('{"presets": 7}', ('"presets" is 7',)),
        (b"\xff\xfe{", ("manifest.json: not a readable manifest",)),
    ],
)
def test_a_bad_manifest_is_one_line_naming_the_file(tmp_path, stimuli_b, text, words):
    folder = _copy(stimuli_b, tmp_path / "b")
    path = folder / "manifest.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(StimuliError) as error:
        load_stimulus_sets([folder])
    message = str(error.value)
    assert str(path) in message and "\n" not in message
    for word in words:
        assert word in message, message


# the command line: each mistake one line on stderr, exit code 2
def serve(capsys, *args):
    from respira.cli import main

    code = main(["study", "serve", "--admin-token", "a-long-enough-admin-token", *args])
    return code, capsys.readouterr().err


def test_two_folders_of_one_set_are_refused(capsys, tmp_path, stimuli):
    other = _copy(stimuli, tmp_path / "again")
    code, err = serve(capsys, "--stimuli", str(stimuli), "--stimuli", str(other), "--design", "within")
    assert code == 2 and err.count("\n") == 1 and err.startswith("respira study: ")
    assert "are both of the preset set paper2010" in err and str(other) in err


def test_the_design_is_required_with_two_folders_and_refused_with_one(capsys, stimuli, stimuli_b):
    code, err = serve(capsys, "--stimuli", str(stimuli), "--stimuli", str(stimuli_b))
    assert code == 2 and "need --design within" in err and err.count("\n") == 1
    code, err = serve(capsys, "--stimuli", str(stimuli), "--design", "between")
    assert code == 2 and "--design between needs two stimuli folders" in err
    code, err = serve(capsys, "--design", "sideways", "--stimuli", str(stimuli))
    assert code == 2 and "invalid choice" in err
    code, err = serve(capsys, *["--stimuli", str(stimuli)] * 3, "--design", "within")
    assert code == 2 and "two at most" in err


def test_the_second_folder_missing_videos(capsys, tmp_path, stimuli, stimuli_b):
    folder = _copy(stimuli_b, tmp_path / "b")
    (folder / "relief_expressive.mp4").unlink()
    code, err = serve(capsys, "--stimuli", str(stimuli), "--stimuli", str(folder), "--design", "within")
    assert code == 2 and "lacks 1 of the 28 videos: relief_expressive.mp4" in err and str(folder) in err


def test_one_video_in_both_sets_is_refused(capsys, tmp_path, stimuli, stimuli_b):
    folder = _copy(stimuli_b, tmp_path / "b")
    shutil.copy(stimuli / "sadness_control.mp4", folder / "sadness_control.mp4")
    code, err = serve(capsys, "--stimuli", str(stimuli), "--stimuli", str(folder), "--design", "between")
    assert code == 2 and "are the same file" in err and "two sets must differ" in err
    assert str(stimuli / "sadness_control.mp4") in err and str(folder / "sadness_control.mp4") in err


def test_an_unknown_set_in_a_manifest_on_the_command_line(capsys, tmp_path, stimuli, stimuli_b):
    folder = _copy(stimuli_b, tmp_path / "b")
    (folder / "manifest.json").write_text('{"presets": "paper2011"}')
    code, err = serve(capsys, "--stimuli", str(stimuli), "--stimuli", str(folder), "--design", "within")
    assert code == 2 and err.count("\n") == 1
    assert f'{folder / "manifest.json"}: "presets" is "paper2011"' in err


def test_placeholders_of_the_second_set(tmp_path, capsys, stimuli):
    from respira.cli import main

    assert main(["study", "placeholders", str(tmp_path / "b"), "--seconds", "0.3", "--presets", B]) == 0
    assert "28 placeholder videos (respira2026) of 0.3 s" in capsys.readouterr().err
    assert json.loads((tmp_path / "b" / "manifest.json").read_text())["presets"] == B
    sets = load_stimulus_sets([stimuli, tmp_path / "b"])  # no file shared with the first set
    assert list(sets) == [A, B]
    assert main(["study", "placeholders", str(tmp_path / "c"), "--presets", "nope"]) == 2
    assert "--presets 'nope' is not a preset set" in capsys.readouterr().err


def test_the_start_up_line_names_the_sets_and_the_design(tmp_path, stimuli, stimuli_b):
    from survey_helpers import ServerProcess

    extra = ("--stimuli", str(stimuli_b), "--design", "between")
    with ServerProcess(f"sqlite:///{tmp_path / 's.db'}", stimuli, extra=extra) as server:
        import httpx

        assert httpx.get(server.url + "/api/study").json()["n_trials"] == 28
        r = httpx.post(server.url + "/api/participants", json=start_body())
        assert r.status_code == 201 and r.json()["session"]["total"] == 28
    log = "".join(server.log)
    assert "stimuli paper2010 and respira2026, between-subjects (28 videos each)" in log.splitlines()[0]
