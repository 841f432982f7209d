"""The survey's repository: every operation on the study's data, written once for both databases.

Each function here is an *operation* (see ``db.py``): it runs inside one transaction and either
returns or raises :class:`Refusal`, in which case nothing it did is kept. Every mutating request
carries a client-generated ``request_id``, claimed in the ``requests`` table (the replay ledger)
in the same transaction as its effect, together with its answer. The same request sent again
(a retry whose answer was lost, a replay) raises :class:`Replayed` with that answer, which the
server sends as the first time, and changes nothing; the id with another request (other
content, another participant) is refused with ``409 reused_request_id``. The ledger keeps the
SHA-256 of each id, never the id (a creation's id gives its resume code: ``codes.resume_code_for``).

Rules the operations enforce (the participant is the one whose resume code came with the request):

* ratings only for the participant's own assigned trials (28 per preset set they rate), in their
  order: a play is granted only for the first trial not rated yet, and a rating needs the id of
  that trial's latest play;
* a rating only once the video has had time to play: ``min_watch_ms`` (its length less
  ``PLAY_SLACK_MS``) must have passed on the server's clock between the play's grant and the
  rating's arrival. The grant's time is taken when its transaction runs, after the
  participant's row is locked and just before the commit — never when the request arrived,
  which may be long before under load; so no client can hold a play id for longer than
  the server counts;
* one rating per (participant, set, state, condition), never changed afterwards.

A participant's set comes with them: ``single`` (the one set the survey serves), ``within``
(every set, interleaved) or ``between`` (one set each, to the set fewer have started); stored
when they are created, so a resumed session keeps it. The participant never learns it: the
trials, plays and ratings name positions and states, and the server finds the set and the
condition of a rating from its trial.
"""

from __future__ import annotations

import json
import secrets
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from ..library import DEFAULT_PRESETS, STATES
from . import codes
from .config import CONDITIONS
from .db import Tx

RATING_COLUMNS = (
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
PARTICIPANT_COLUMNS = (
    "participant",
    "started_at",
    "completed_at",
    "duration_s",
    "age",
    "gender",
    "education",
    "region",
    "ratings",
    "saves",
    "resumes",
    "platform",
    "platform_pid",
    "platform_study",
    "platform_session",
    "platform_sessions",
    "completion_code",
    "design",
    "presets",
)


class Refusal(Exception):
    """A request the survey refuses: an HTTP status, a short machine-readable code, a message."""

    def __init__(self, status: int, code: str, message: str, **extra: Any):
        super().__init__(message)
        self.status = status
        self.code = code
        self.message = message
        self.extra = extra


def iso(ms: int | None) -> str | None:
    """Milliseconds since the epoch → ISO 8601 in UTC, e.g. ``2026-01-05T12:34:56.789Z``."""
    if ms is None:
        return None
    return datetime.fromtimestamp(ms / 1000, UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


Trial = tuple[int, str, str, str]  # (position, state, condition, preset set)


def random_trials(sets: tuple[str, ...] | list[str] = (DEFAULT_PRESETS,)) -> list[Trial]:
    """A participant's trials ``(position, state, condition, set)``, 28 per set, drawn with
    :mod:`secrets`: the pairs (set, state) in a random order, each pair's two videos (control
    and expressive) one after the other in a random order. With one set this is the paper's
    order: the 14 states shuffled, a state's two videos together. With two, the sets are
    interleaved at random, and a state's two pairs are never next to each other (no four videos
    of one state in a row): orders with such a neighbour are drawn again (about 3 draws)."""
    rng = secrets.SystemRandom()
    pairs = [(name, state) for name in sets for state in STATES]
    while True:
        rng.shuffle(pairs)
        if len(sets) == 1 or all(a[1] != b[1] for a, b in zip(pairs, pairs[1:], strict=False)):
            break
    trials: list[Trial] = []
    for name, state in pairs:
        pair = list(CONDITIONS)
        rng.shuffle(pair)
        for condition in pair:
            trials.append((len(trials) + 1, state, condition, name))
    return trials


def assign_between(tx: Tx, sets: tuple[str, ...]) -> str:
    """The set of a new participant of a between-subjects design: the one that fewer sessions of
    that design have started, ties broken at random. (The caller holds the assignment lock.)"""
    started = dict.fromkeys(sets, 0)
    for name, n in tx.all(
        "SELECT presets, COUNT(*) FROM participants WHERE design = 'between' GROUP BY presets"
    ):
        if name in started:
            started[name] = n
    fewest = min(started.values())
    return secrets.choice([name for name in sets if started[name] == fewest])


# ----- keys and requests ----------------------------------------------------------------------
def code_key(tx: Tx) -> bytes:
    """The survey's key for resume-code tags, made on first use and kept in ``meta``."""
    tx.execute(
        "INSERT INTO meta (key, value) VALUES ('code_key', ?) ON CONFLICT DO NOTHING",
        (codes.new_key().hex(),),
    )
    return bytes.fromhex(tx.one("SELECT value FROM meta WHERE key = 'code_key'")[0])


@dataclass(frozen=True)
class Claim:
    """A mutating request as the ledger knows it: the id the client made (only for messages),
    its key (``codes.request_key``) and its fingerprint (``codes.fingerprint``)."""

    request_id: str
    key: str
    fingerprint: str

    @classmethod
    def of(cls, request_id: str, kind: str, who: str | None, params: dict) -> Claim:
        return cls(request_id, codes.request_key(request_id), codes.fingerprint(kind, who, params))


class Replayed(Exception):
    """The request was applied before: ``answer`` is what it returned then."""

    def __init__(self, answer: Any):
        super().__init__("replayed")
        self.answer = answer


def _claim(tx: Tx, claim: Claim) -> None:
    """Before anything else: raise Replayed (the same request again) or 409 (its id reused)
    if the ledger has the request. Two requests of one participant never run at once (its
    row is locked first), nor two creations with one id (``create_participant``), so the
    request cannot be entered by another transaction between this and ``_answer``."""
    row = tx.one("SELECT fingerprint, answer FROM requests WHERE request_id = ?", (claim.key,))
    if row is None:
        return
    fingerprint, answer = row
    if fingerprint is not None and fingerprint != claim.fingerprint:
        raise Refusal(
            409,
            "reused_request_id",
            f"request id {claim.request_id} was already used for another request; make a new one",
        )
    if answer is None:  # applied by schema version 1, which kept no answers
        raise Refusal(
            409, "replay", f"request {claim.request_id} was already received; it is not applied twice"
        )
    raise Replayed(json.loads(answer))


def _answer(tx: Tx, claim: Claim, participant: str | None, kind: str, now: int, result: Any) -> Any:
    """Enter the request in the ledger with its result, in the transaction of its effect; the
    result. (Another participant's request with the same id, at the same moment: 409.)"""
    if (
        tx.execute(
            "INSERT INTO requests (request_id, participant, kind, at_ms, fingerprint, answer) "
            "VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT DO NOTHING",
            (claim.key, participant, kind, now, claim.fingerprint, json.dumps(result, separators=(",", ":"))),
        )
        != 1
    ):
        raise Refusal(
            409,
            "reused_request_id",
            f"request id {claim.request_id} was already used for another request; make a new one",
        )
    return result


@dataclass(frozen=True)
class Participant:
    id: str
    completed_ms: int | None
    completion_code: str | None


def _participant(tx: Tx, code_hash: str, lock: bool) -> Participant:
    sql = "SELECT id, completed_ms, completion_code FROM participants WHERE code_hash = ?"
    row = tx.lock(sql, (code_hash,)) if lock else tx.one(sql, (code_hash,))
    if row is None:
        raise Refusal(404, "unknown_code", "no participant has this resume code")
    return Participant(*row)


# ----- the participant's path -----------------------------------------------------------------
Clock = Callable[[], int]  # milliseconds since the epoch; read by an operation when it runs


def create_participant(
    tx: Tx,
    clock: Clock,
    claim: Claim,
    code_hash: str,
    demographics: dict[str, str],
    platform: dict[str, str | None] | None,
    design: str,
    sets: tuple[str, ...],
    watch: dict[str, int],
) -> dict[str, Any]:
    """Store a consenting participant and their randomised trials; their session. ``design``
    and ``sets`` are the survey's (``config.DESIGNS``; the sets it serves, in order): a
    ``single`` or ``within`` participant rates every set, a ``between`` one is assigned one
    (:func:`assign_between`). ``watch``: each set's videos' length in all (ms)."""
    pseudonym = codes.new_pseudonym()
    while tx.one("SELECT 1 FROM participants WHERE id = ?", (pseudonym,)):  # 2^-50: for form's sake
        pseudonym = codes.new_pseudonym()
    tx.lock_name(f"respira-request:{claim.key}")  # two creations with one id: one after the other
    _claim(tx, claim)
    if design == "between":
        tx.lock_name("respira-assign")  # two creations at once count the same sessions one after the other
        rated = (assign_between(tx, sets),)
    else:
        rated = tuple(sets)
    trials = random_trials(rated)
    now = clock()
    platform = platform or {}
    sessions = None
    if platform.get("pid") is not None:  # how many sessions this platform id started, this one too
        tx.lock_name(f"respira-platform:{platform['platform']}:{platform['pid']}")
        same = "platform = ? AND platform_pid = ?"
        ids = (platform["platform"], platform["pid"])
        sessions = tx.one(f"SELECT COUNT(*) FROM participants WHERE {same}", ids)[0] + 1
        if sessions > 1:
            tx.execute(f"UPDATE participants SET platform_sessions = ? WHERE {same}", (sessions, *ids))
    tx.execute(
        "INSERT INTO participants (id, code_hash, age, gender, education, region, platform, "
        "platform_pid, platform_study, platform_session, platform_sessions, started_ms, design, presets) "
        "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        (
            pseudonym,
            code_hash,
            demographics["age"],
            demographics["gender"],
            demographics["education"],
            demographics["region"],
            platform.get("platform"),
            platform.get("pid"),
            platform.get("study"),
            platform.get("session"),
            sessions,
            now,
            design,
            rated[0] if len(rated) == 1 else None,
        ),
    )
    for position, state, condition, name in trials:
        tx.execute(
            "INSERT INTO trials (participant, position, state, condition, presets) VALUES (?, ?, ?, ?, ?)",
            (pseudonym, position, state, condition, name),
        )
    session = _session(tx, Participant(pseudonym, None, None), watch)
    return _answer(tx, claim, pseudonym, "start", now, session)


def session(tx: Tx, code_hash: str, watch: dict[str, int]) -> dict[str, Any]:
    """Where the participant stands: their trials (rated or not), the next one, completion."""
    p = _participant(tx, code_hash, lock=False)
    return _session(tx, p, watch)


def _session(tx: Tx, p: Participant, watch: dict[str, int]) -> dict[str, Any]:
    rated = {
        pos: rating
        for pos, rating in tx.all("SELECT position, rating FROM ratings WHERE participant = ?", (p.id,))
    }
    rows = tx.all(
        "SELECT position, state, presets FROM trials WHERE participant = ? ORDER BY position", (p.id,)
    )
    # positions and states only: nothing the participant receives names a condition or a set
    trials = [{"position": pos, "state": state, "rated": pos in rated} for pos, state, _ in rows]
    pending = [t["position"] for t in trials if not t["rated"]]
    return {
        "participant": p.id,
        "trials": trials,
        "rated": len(rated),
        "total": len(trials),
        "next_position": pending[0] if pending else None,
        "completed": p.completed_ms is not None,
        "completion_code": p.completion_code,
        # the videos' length in all (for the time the survey takes): each of its sets' once
        "watch_ms": sum(watch.get(name, 0) for name in sorted({r[2] for r in rows})),
    }


def note_visit(
    tx: Tx, clock: Clock, claim: Claim, code_hash: str, kind: str, watch: dict[str, int]
) -> dict[str, Any]:
    """``kind`` ``save`` (the participant chose to stop and come back) or ``resume`` (they came
    back with their code); counted for the progress view. Returns the session."""
    p = _participant(tx, code_hash, lock=True)
    _claim(tx, claim)
    column = {"save": "saves", "resume": "resumes"}[kind]
    tx.execute(f"UPDATE participants SET {column} = {column} + 1 WHERE id = ?", (p.id,))
    return _answer(tx, claim, p.id, kind, clock(), _session(tx, p, watch))


def _standing(tx: Tx, participant: str) -> tuple[int | None, int, int]:
    """(the first position not rated yet or None, how many are rated, how many trials), in one
    query."""
    nxt, rated, total = tx.one(
        "SELECT MIN(CASE WHEN r.position IS NULL THEN t.position END), COUNT(r.position), COUNT(*) "
        "FROM trials t LEFT JOIN ratings r ON r.participant = t.participant AND r.position = t.position "
        "WHERE t.participant = ?",
        (participant,),
    )
    return nxt, rated, total


def grant_play(
    tx: Tx, clock: Clock, claim: Claim, code_hash: str, position: int, served: tuple[str, ...]
) -> dict[str, Any]:
    """Start (or restart) the video of trial ``position``, which must be the next one to rate.
    The result names the trial's set and condition (to find its video): the server does not
    pass them on. ``served``: the sets whose videos the server has (a session of a set it no
    longer serves is refused). The grant's time is read now, with the participant's row locked,
    just before the commit."""
    p = _participant(tx, code_hash, lock=True)
    _claim(tx, claim)
    now = clock()
    nxt, _, _ = _standing(tx, p.id)
    if nxt is None:
        raise Refusal(409, "all_rated", "every video of this session is already rated")
    if position != nxt:
        if position < nxt:
            raise Refusal(
                409,
                "already_rated",
                f"trial {position} is already rated; the next is {nxt}",
                next_position=nxt,
            )
        raise Refusal(
            409,
            "out_of_order",
            f"trial {position} cannot be played before trial {nxt} is rated",
            next_position=nxt,
        )
    (name,) = tx.one("SELECT presets FROM trials WHERE participant = ? AND position = ?", (p.id, position))
    if name not in served:
        raise Refusal(
            409,
            "not_served",
            "the videos of this session are not on this server now (it was started with other stimuli); "
            "please try again later",
        )
    play_id = codes.new_token()
    state, condition = tx.one(
        "UPDATE trials SET play_id = ?, play_ms = ?, plays = plays + 1 "
        "WHERE participant = ? AND position = ? RETURNING state, condition",
        (play_id, now, p.id, position),
    )
    answer = {
        "position": position,
        "state": state,
        "condition": condition,
        "presets": name,
        "play_id": play_id,
    }
    return _answer(tx, claim, p.id, "play", now, answer)


def record_rating(
    tx: Tx,
    arrived: int,
    clock: Clock,
    claim: Claim,
    code_hash: str,
    position: int,
    state: str,
    play_id: str,
    rating: int,
    response_time_ms: int,
    min_watch_ms: dict[tuple[str, str, str], int],
) -> dict[str, Any]:
    """Store one rating of the participant's trial ``position`` (which shows ``state``; its
    condition is the trial's, never named by the participant), given after its play
    ``play_id`` had time to finish: at least ``min_watch_ms`` between the play's grant and
    ``arrived``, when the rating reached the server (``min_watch_ms``: per (set, state,
    condition))."""
    p = _participant(tx, code_hash, lock=True)
    _claim(tx, claim)
    now = clock()
    row = tx.one(
        "SELECT t.state, t.condition, t.play_id, t.play_ms, r.rating, t.presets FROM trials t "
        "LEFT JOIN ratings r ON r.participant = t.participant AND r.position = t.position "
        "WHERE t.participant = ? AND t.position = ?",
        (p.id, position),
    )
    if row is None:  # positions are checked before; kept for a database that lacks trials
        raise Refusal(404, "unknown_trial", f"this session has no trial {position}")
    t_state, condition, t_play, t_play_ms, done, name = row
    if t_state != state:
        raise Refusal(409, "wrong_trial", f"trial {position} of this session shows {t_state}, not {state}")
    if done is not None:
        raise Refusal(
            409,
            "already_rated",
            f"trial {position} ({state}) is already rated; a rating cannot be changed",
        )
    if t_play is None:
        raise Refusal(409, "not_played", f"trial {position} has not been played yet")
    if play_id != t_play:
        raise Refusal(
            409,
            "stale_play",
            f"play {play_id} is not the latest play of trial {position} (it was played again since)",
        )
    needed = min_watch_ms.get((name, state, condition))
    if needed is None:  # the play was granted by a server that had its videos
        raise Refusal(409, "not_served", "the videos of this session are not on this server now")
    watched = arrived - t_play_ms
    if watched < needed:
        raise Refusal(
            409,
            "too_early",
            f"the video of trial {position} has not finished: {max(watched, 0)} ms "
            f"since it started, it plays for at least {needed} ms",
        )
    inserted = tx.execute(
        "INSERT INTO ratings (participant, state, condition, position, rating, response_time_ms, rated_ms, "
        "request_id, play_to_rating_ms, presets) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?) "
        "ON CONFLICT DO NOTHING",
        (p.id, state, condition, position, rating, response_time_ms, now, claim.key, watched, name),
    )
    if inserted != 1:
        raise Refusal(409, "already_rated", f"trial {position} ({state}) is already rated")
    nxt, rated, total = _standing(tx, p.id)
    return _answer(
        tx,
        claim,
        p.id,
        "rating",
        now,
        {
            "position": position,
            "state": state,
            "rating": rating,
            "rated_at": iso(now),
            "rated": rated,
            "total": total,
            "next_position": nxt,
        },
    )


def complete(tx: Tx, clock: Clock, claim: Claim, code_hash: str) -> dict[str, Any]:
    """Close the session once all its videos (28 per set) are rated; the completion code (the
    same each time)."""
    p = _participant(tx, code_hash, lock=True)
    _claim(tx, claim)
    now = clock()
    _, rated, total = _standing(tx, p.id)
    if rated < total:
        raise Refusal(409, "incomplete", f"{total - rated} of the {total} videos are not rated yet")
    code = p.completion_code
    if code is None:
        code = codes.new_completion_code()
        tx.execute(
            "UPDATE participants SET completed_ms = ?, completion_code = ? WHERE id = ?", (now, code, p.id)
        )
    return _answer(tx, claim, p.id, "complete", now, {"completion_code": code})


# ----- the researcher's view ------------------------------------------------------------------
def forget_platform_ids(
    tx: Tx, clock: Clock, older_than_days: int | None = None, completed: bool = False
) -> int:
    """Erase the platform ids (``platform_pid``, ``_study``, ``_session``; the platform's name
    and the repeat count stay) of the sessions that completed (``completed``: after payment) or
    started more than ``older_than_days`` days ago; how many were erased."""
    where = []
    params: list[Any] = []
    if completed:
        where.append("completed_ms IS NOT NULL")
    if older_than_days is not None:
        where.append("started_ms < ?")
        params.append(clock() - older_than_days * 24 * 3600 * 1000)
    if not where:
        return 0
    return tx.execute(
        "UPDATE participants SET platform_pid = NULL, platform_study = NULL, platform_session = NULL "
        f"WHERE (platform_pid IS NOT NULL OR platform_study IS NOT NULL OR platform_session IS NOT NULL) "
        f"AND ({' OR '.join(where)})",
        params,
    )


def progress(tx: Tx, sets: tuple[str, ...] = (DEFAULT_PRESETS,), expected: int = 28) -> dict[str, Any]:
    """The admin view's counts: participants, ratings, and per preset set (``sets``: those the
    survey serves; a set found in the data is shown too) the sessions that rate it and the
    ratings per state and condition. ``expected``: a participant's ratings in this design."""
    started, completed, saved, resumed, repeated = tx.one(
        "SELECT COUNT(*), COUNT(completed_ms), "
        "COALESCE(SUM(CASE WHEN saves > 0 THEN 1 ELSE 0 END), 0), "
        "COALESCE(SUM(CASE WHEN resumes > 0 THEN 1 ELSE 0 END), 0), "
        # an id with n sessions: n rows of 1/n, so the sum counts ids (erased ones too)
        "COALESCE(SUM(CASE WHEN platform_sessions > 1 THEN 1.0 / platform_sessions ELSE 0 END), 0) "
        "FROM participants"
    )
    durations = sorted(
        r[0]
        for r in tx.all("SELECT completed_ms - started_ms FROM participants WHERE completed_ms IS NOT NULL")
    )
    total, last = tx.one("SELECT COUNT(*), MAX(rated_ms) FROM ratings")
    cells = {
        (name, s, c): (n, mean)
        for name, s, c, n, mean in tx.all(
            "SELECT presets, state, condition, COUNT(*), AVG(rating) FROM ratings "
            "GROUP BY presets, state, condition"
        )
    }
    # the sessions that rate each set (a within session rates every set of its trials)
    sessions = {
        name: (n, done)
        for name, n, done in tx.all(
            "SELECT t.presets, COUNT(*), COUNT(p.completed_ms) FROM participants p JOIN "
            "(SELECT DISTINCT participant, presets FROM trials) t ON t.participant = p.id GROUP BY t.presets"
        )
    }
    designs = [
        {"design": design, "presets": name, "started": n, "completed": done}
        for design, name, n, done in tx.all(
            "SELECT design, presets, COUNT(*), COUNT(completed_ms) FROM participants "
            "GROUP BY design, presets ORDER BY design, presets"
        )
    ]
    names = list(dict.fromkeys([*sets, *sorted({c[0] for c in cells} | set(sessions))]))
    per_set = []
    for name in names:
        states = []
        for state in STATES:
            entry: dict[str, Any] = {"state": state}
            for condition in CONDITIONS:
                n, mean = cells.get((name, state, condition), (0, None))
                entry[condition] = {"n": n, "mean": None if mean is None else round(float(mean), 3)}
            states.append(entry)
        started_n, completed_n = sessions.get(name, (0, 0))
        per_set.append(
            {
                "presets": name,
                "served": name in sets,
                "sessions": {"started": started_n, "completed": completed_n},
                "ratings": sum(e[c]["n"] for e in states for c in CONDITIONS),
                "states": states,
            }
        )
    median = None
    if durations:
        mid = len(durations) // 2
        median = durations[mid] if len(durations) % 2 else (durations[mid - 1] + durations[mid]) / 2
    return {
        "participants": {
            "started": started,
            "completed": completed,
            "in_progress": started - completed,
            "saved": saved,
            "resumed": resumed,
            "repeated_platform_ids": round(float(repeated)),
        },
        "ratings": {"total": total, "expected_per_participant": expected, "last_rated_at": iso(last)},
        "median_duration_s": None if median is None else round(median / 1000, 1),
        "designs": designs,
        "sets": per_set,
    }


def rating_rows(tx: Tx) -> list[dict[str, Any]]:
    """Every rating in long format (``RATING_COLUMNS``), by participant then position."""
    rows = tx.all(
        "SELECT r.participant, r.state, r.condition, r.position, r.rating, r.response_time_ms, "
        "r.rated_ms, r.play_to_rating_ms, r.presets FROM ratings r "
        "JOIN participants p ON p.id = r.participant "
        "ORDER BY p.started_ms, r.participant, r.position"
    )
    return [dict(zip(RATING_COLUMNS, (*row[:6], iso(row[6]), *row[7:]), strict=True)) for row in rows]


def participant_rows(tx: Tx) -> list[dict[str, Any]]:
    """One row per participant (``PARTICIPANT_COLUMNS``): demographics, timing, platform ids."""
    rows = tx.all(
        "SELECT p.id, p.started_ms, p.completed_ms, p.age, p.gender, p.education, p.region, "
        "(SELECT COUNT(*) FROM ratings r WHERE r.participant = p.id), p.saves, p.resumes, "
        "p.platform, p.platform_pid, p.platform_study, p.platform_session, p.platform_sessions, "
        "p.completion_code, p.design, p.presets "
        "FROM participants p ORDER BY p.started_ms, p.id"
    )
    out = []
    for (
        pid,
        started,
        completed,
        age,
        gender,
        education,
        region,
        n,
        saves,
        resumes,
        platform,
        ppid,
        pstudy,
        psession,
        psessions,
        ccode,
        design,
        assigned,
    ) in rows:
        duration = None if completed is None else round((completed - started) / 1000, 1)
        out.append(
            dict(
                zip(
                    PARTICIPANT_COLUMNS,
                    (
                        pid,
                        iso(started),
                        iso(completed),
                        duration,
                        age,
                        gender,
                        education,
                        region,
                        n,
                        saves,
                        resumes,
                        platform,
                        ppid,
                        pstudy,
                        psession,
                        psessions,
                        ccode,
                        design,
                        assigned,
                    ),
                    strict=True,
                )
            )
        )
    return out
