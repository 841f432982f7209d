"""The survey's long-format ratings CSV: reading, validating, writing (see docs/study-data.md).

Raw → validated: :func:`load` reads the file once, checks every row and every cross-row rule,
and raises :class:`DataError` listing each problem as ``FILE line N: what (the value)``; what it
returns is immutable. :meth:`StudyData.pairs` gives the per-state paired arrays the tests need.
Incomplete pairs (a participant who rated only one condition of a state) are not an error: that
participant is left out of that state's test only, and :attr:`StudyData.incomplete` lists them.

The optional column ``presets`` names the preset set of the stimulus rated (one of
``library.PRESET_SETS``; a file without it is all ``paper2010``). Pairs, completeness and
duplicates are per (participant, presets, state); :meth:`StudyData.subset` gives one set's ratings.
"""

from __future__ import annotations

import csv
import datetime as dt
import re
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TextIO

import numpy as np

from ..errors import RespiraError
from ..library import CONDITIONS, DEFAULT_PRESETS, PRESET_SETS, STATES

COLUMNS = ("participant", "state", "condition", "position", "rating", "response_time_ms", "rated_at")
PRESETS = "presets"  # the optional column: the preset set of the stimulus rated (default paper2010)

RATING_MIN, RATING_MAX = 1, 10
MAX_LISTED = 20  # problems listed before "… and N more"

_INT = re.compile(r"[0-9]+")


class DataError(RespiraError):
    """A ratings file that failed validation; ``problems`` lists ``FILE line N: message``."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


@dataclass(frozen=True, slots=True)  # slots: a 20,000-participant file holds 560,000 of them
class Rating:
    """One rating: who rated which state's video in which condition, when, and how."""

    participant: str  # the survey's anonymous id, non-empty
    state: str  # one of the 14 states (library.STATES)
    condition: str  # "control" or "expressive"
    position: int  # order of presentation within the participant's session, 1-based
    rating: int  # 1 ("not experiencing the affective state at all") … 10 ("perfectly")
    response_time_ms: int  # from the video's end (the rating buttons open) to the click, ms, ≥ 0
    rated_at: dt.datetime  # when the rating was saved, UTC
    line: int  # line in the file it was read from (0: not read from a file)
    presets: str = DEFAULT_PRESETS  # the preset set of the stimulus rated (library.PRESET_SETS)


@dataclass(frozen=True)
class Pairs:
    """A state's complete pairs, in participant order (as first seen in the file)."""

    state: str
    participants: tuple[str, ...]
    control: np.ndarray  # int ratings, one per participant
    expressive: np.ndarray

    @property
    def n(self) -> int:
        return len(self.participants)


@dataclass(frozen=True)
class Incomplete:
    """A participant who rated only one condition of a state (left out of that state's test)."""

    participant: str
    state: str
    present: str  # the condition that was rated
    line: int
    presets: str = DEFAULT_PRESETS


@dataclass(frozen=True)
class StudyData:
    """A validated data set."""

    source: str  # the file name as given (used in messages and reports)
    ratings: tuple[Rating, ...]

    @cached_property
    def participants(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r.participant for r in self.ratings))

    @cached_property
    def presets(self) -> tuple[str, ...]:
        """The preset sets the file holds, in ``library.PRESET_SETS`` order."""
        present = {r.presets for r in self.ratings}
        return tuple(p for p in PRESET_SETS if p in present)

    def subset(self, presets: str) -> StudyData:
        """The ratings of one preset set (the same source name)."""
        if self.presets == (presets,):
            return self
        return StudyData(self.source, tuple(r for r in self.ratings if r.presets == presets))

    @cached_property
    def _by_state(self) -> dict[str, dict[str, dict[str, int]]]:
        """state → participant → condition → rating, in one pass over the ratings."""
        by: dict[str, dict[str, dict[str, int]]] = {}
        for r in self.ratings:
            by.setdefault(r.state, {}).setdefault(r.participant, {})[r.condition] = r.rating
        return by

    def pairs(self, state: str) -> Pairs:
        """The state's complete pairs (of a file with one preset set: take :meth:`subset` first
        when it holds several)."""
        if len(self.presets) > 1:
            raise ValueError(f"{self.source} holds the preset sets {', '.join(self.presets)}: take a subset")
        by = self._by_state.get(state, {})
        ids = tuple(p for p, c in by.items() if len(c) == 2)
        return Pairs(
            state,
            ids,
            np.array([by[p]["control"] for p in ids], dtype=int),
            np.array([by[p]["expressive"] for p in ids], dtype=int),
        )

    @cached_property
    def incomplete(self) -> tuple[Incomplete, ...]:
        seen: dict[tuple[str, str, str], list[Rating]] = {}
        for r in self.ratings:
            seen.setdefault((r.participant, r.presets, r.state), []).append(r)
        return tuple(
            Incomplete(p, s, rs[0].condition, rs[0].line, ps)
            for (p, ps, s), rs in seen.items()
            if len(rs) == 1
        )


# ----- reading ----------------------------------------------------------------------------
def load(path: str | Path, require_complete: bool = False) -> StudyData:
    """Read and validate a ratings CSV file (UTF-8, a byte-order mark is allowed)."""
    name = str(path)
    raw = Path(path).read_bytes()  # OSError: missing, unreadable
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = raw.count(b"\n", 0, error.start) + 1
        column = error.start - (raw.rfind(b"\n", 0, error.start) + 1) + 1
        raise DataError(
            [f"{name} line {line}: not UTF-8 text (byte {column} of the line: {error.reason})"]
        ) from None
    del raw
    return read(_lines(text), name, require_complete)


def _lines(text: str) -> Iterable[str]:
    """The lines of ``text`` with their ends, one at a time (no second copy of the file)."""
    start, n = 0, len(text)
    while start < n:
        end = text.find("\n", start)
        end = n if end < 0 else end + 1
        yield text[start:end]
        start = end


def _parse_time(value: str) -> dt.datetime | None:
    if not value or "T" not in value:
        return None
    try:
        t = dt.datetime.fromisoformat(value)
    except ValueError:
        return None
    if t.tzinfo is None or t.utcoffset() != dt.timedelta(0):
        return None
    return t.astimezone(dt.UTC)


def _csv_error(name: str, start: int, error: csv.Error) -> str:
    """A CSV error at the record that begins on line ``start`` (the reader has read past it)."""
    if "unexpected end of data" in str(error):  # strict mode at the end of the file, inside quotes
        return f"{name} line {start}: not valid CSV (a quoted field opened on this line is never closed)"
    return f"{name} line {start}: not valid CSV ({error})"


def read(stream: Iterable[str], name: str = "<data>", require_complete: bool = False) -> StudyData:
    """Validate a ratings CSV from a text stream (or lines); ``name`` is used in the messages.
    Lines are those where a record begins (a quoted field may span several)."""
    problems: list[str] = []
    reader = csv.reader(stream, strict=True)
    try:
        header = next(reader, None)
    except csv.Error as error:
        raise DataError([_csv_error(name, 1, error)]) from None
    if header is None or not any(h.strip() for h in header):
        raise DataError([f"{name}: empty file (expected the header {','.join(COLUMNS)})"])
    header = [h.strip() for h in header]
    dupes = sorted({h for h in header if header.count(h) > 1})
    missing = [c for c in COLUMNS if c not in header]
    if dupes:
        problems.append(f"{name} line 1: column {', '.join(map(repr, dupes))} appears more than once")
    if missing:
        problems.append(
            f"{name} line 1: missing column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(map(repr, missing))} (the header is {','.join(header)!r}; "
            f"expected {','.join(COLUMNS)})"
        )
    if problems:
        raise DataError(problems)
    index = {c: header.index(c) for c in COLUMNS + ((PRESETS,) if PRESETS in header else ())}

    ratings: list[Rating] = []
    line = reader.line_num + 1  # where the next record begins
    try:
        for fields in reader:
            line, after = line, reader.line_num + 1
            if not any(f.strip() for f in fields):
                line = after
                continue  # blank line
            if len(fields) != len(header):
                problems.append(f"{name} line {line}: {len(fields)} fields, the header has {len(header)}")
                line = after
                continue
            rating = _row(fields, index, name, line, problems)
            if rating is not None:
                ratings.append(rating)
            line = after
    except csv.Error as error:
        problems.append(_csv_error(name, line, error))
    if not problems and not ratings:
        problems.append(f"{name}: no ratings (only the header)")
    problems += _cross_checks(ratings, name, require_complete)
    if problems:
        if len(problems) > MAX_LISTED:
            extra = len(problems) - MAX_LISTED
            problems = problems[:MAX_LISTED] + [f"… and {extra} more problem{'s' if extra > 1 else ''}"]
        raise DataError(problems)
    return StudyData(name, tuple(ratings))


def _row(
    fields: list[str], index: dict[str, int], name: str, line: int, problems: list[str]
) -> Rating | None:
    v = {c: fields[i].strip() for c, i in index.items()}
    where = f"{name} line {line}"
    before = len(problems)
    if not v["participant"]:
        problems.append(f"{where}: participant is empty")
    if v["state"] not in STATES:
        problems.append(f"{where}: unknown state {v['state']!r} (one of {', '.join(STATES)})")
    if v["condition"] not in CONDITIONS:
        problems.append(f"{where}: unknown condition {v['condition']!r} (control or expressive)")
    if not _INT.fullmatch(v["position"]) or int(v["position"]) < 1:
        problems.append(f"{where}: position {v['position']!r} is not an integer ≥ 1")
    if not _INT.fullmatch(v["rating"]) or not RATING_MIN <= int(v["rating"]) <= RATING_MAX:
        kind = (
            "outside 1–10"
            if _INT.fullmatch(v["rating"]) or re.fullmatch(r"-[0-9]+", v["rating"])
            else "not an integer"
        )
        problems.append(f"{where}: rating {v['rating']!r} is {kind} (an integer from 1 to 10)")
    if not _INT.fullmatch(v["response_time_ms"]):
        problems.append(f"{where}: response_time_ms {v['response_time_ms']!r} is not an integer ≥ 0")
    presets = v.get(PRESETS, DEFAULT_PRESETS)
    if presets not in PRESET_SETS:
        problems.append(f"{where}: unknown presets {presets!r} (one of {', '.join(PRESET_SETS)})")
    rated_at = _parse_time(v["rated_at"])
    if rated_at is None:
        problems.append(
            f"{where}: rated_at {v['rated_at']!r} is not an ISO-8601 UTC time (like 2010-03-01T09:15:02.481Z)"
        )
    if len(problems) > before:
        return None
    return Rating(
        v["participant"],
        v["state"],
        v["condition"],
        int(v["position"]),
        int(v["rating"]),
        int(v["response_time_ms"]),
        rated_at,
        line,
        presets,
    )  # type: ignore[arg-type]


def _cross_checks(ratings: list[Rating], name: str, require_complete: bool) -> list[str]:
    problems = []
    first: dict[tuple[str, str, str, str], Rating] = {}
    position: dict[tuple[str, str, int], Rating] = {}
    several = len({r.presets for r in ratings}) > 1
    for r in ratings:
        key = (r.participant, r.presets, r.state, r.condition)
        of_set = f" ({r.presets})" if several else ""
        if key in first:
            problems.append(
                f"{name} line {r.line}: duplicate rating of participant {r.participant!r}, "
                f"{r.state}, {r.condition}{of_set} (first on line {first[key].line})"
            )
        else:
            first[key] = r
        pkey = (r.participant, r.presets, r.position)  # a set's session may number from 1 again
        if pkey in position:
            problems.append(
                f"{name} line {r.line}: position {r.position} of participant "
                f"{r.participant!r}{of_set} is already used on line {position[pkey].line}"
            )
        else:
            position[pkey] = r
    if require_complete and not problems:
        for inc in StudyData(name, tuple(ratings)).incomplete:
            other = CONDITIONS[1 - CONDITIONS.index(inc.present)]
            of_set = f" ({inc.presets})" if several else ""
            problems.append(
                f"{name} line {inc.line}: participant {inc.participant!r} rated {inc.state}{of_set} "
                f"{inc.present} but not {other} (incomplete pair)"
            )
    return problems


# ----- writing ----------------------------------------------------------------------------
def format_time(t: dt.datetime) -> str:
    """ISO-8601 UTC with milliseconds and ``Z``, as JavaScript's ``Date.toISOString()``."""
    t = t.astimezone(dt.UTC)
    return t.strftime("%Y-%m-%dT%H:%M:%S.") + f"{t.microsecond // 1000:03d}Z"


def write(ratings: Iterable[Rating], stream: TextIO, presets: bool | None = None) -> None:
    """Write ratings in the long format (header first, ``\\n`` line ends).

    The column ``presets`` comes last: always with ``presets=True``, never with False, and by
    default whenever a rating belongs to a set other than paper2010 (a file of paper2010
    ratings only reads the same without it, and stays byte for byte what it was before the
    column existed).
    """
    ratings = list(ratings) if presets is None else ratings
    if presets is None:
        presets = any(r.presets != DEFAULT_PRESETS for r in ratings)
    w = csv.writer(stream, lineterminator="\n")
    w.writerow(COLUMNS + ((PRESETS,) if presets else ()))
    for r in ratings:
        row = (
            r.participant,
            r.state,
            r.condition,
            r.position,
            r.rating,
            r.response_time_ms,
            format_time(r.rated_at),
        )
        w.writerow(row + ((r.presets,) if presets else ()))
