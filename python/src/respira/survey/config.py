"""What the survey asks and shows: the rating scale, the demographic categories, the stimuli.

The categories are those the paper reports (Study → Participants), completed where the paper's
list is open-ended (the 61–70 age band, Oceania) and with "prefer not to say" for every question.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..library import CONDITIONS, DEFAULT_PRESETS, PRESET_SETS, STATES

#: the trials of one preset set: each state in each condition
N_TRIALS = 2 * len(STATES)
#: the most trials a participant can have: every set (a within-subjects design)
MAX_TRIALS = N_TRIALS * len(PRESET_SETS)

#: how a survey serves its sets: ``single`` (one set for everyone), ``within`` (every
#: participant rates every set) or ``between`` (each participant is assigned one set)
DESIGNS = ("single", "within", "between")

RATING_MIN, RATING_MAX = 1, 10
RATING_LOW = "not experiencing the affective state at all"
RATING_HIGH = "perfectly experiencing the affective state"
MAX_RESPONSE_TIME_MS = 2**31 - 1

#: A rating is accepted only once this much less than the video's length has passed on the
#: server's clock since the play was granted (frame timing, MP4 duration rounding).
PLAY_SLACK_MS = 250

#: Largest request body accepted (bytes); larger requests get 413 and are not read further.
MAX_BODY = 8 * 1024

DEMOGRAPHICS: dict[str, tuple[str, tuple[tuple[str, str], ...]]] = {
    "age": (
        "Your age",
        (
            ("11-20", "11–20 years"),
            ("21-30", "21–30 years"),
            ("31-40", "31–40 years"),
            ("41-50", "41–50 years"),
            ("51-60", "51–60 years"),
            ("61-70", "61–70 years"),
            ("71+", "more than 70 years"),
            ("undisclosed", "prefer not to say"),
        ),
    ),
    "gender": ("Your gender", (("female", "female"), ("male", "male"), ("undisclosed", "prefer not to say"))),
    "education": (
        "Your highest education degree (expected or awarded)",
        (
            ("basic", "basic"),
            ("college", "college"),
            ("masters", "Masters"),
            ("phd", "PhD or above"),
            ("undisclosed", "prefer not to say"),
        ),
    ),
    "region": (
        "Where you come from",
        (
            ("america", "America"),
            ("europe", "Europe"),
            ("asia", "Asia"),
            ("africa", "Africa"),
            ("oceania", "Oceania"),
            ("undisclosed", "prefer not to say"),
        ),
    ),
}

#: Optional recruitment-platform identifiers read from the survey URL's query string:
#: platform → (participant id, study id, session id) parameter names.
PLATFORMS = {
    "prolific": ("PROLIFIC_PID", "STUDY_ID", "SESSION_ID"),
    "mturk": ("workerId", "hitId", "assignmentId"),
}
#: What the consent page calls a platform's participant id.
PLATFORM_LABELS = {"prolific": "Prolific ID", "mturk": "MTurk Worker ID"}
#: Platform ids are kept at most this many days after the session began (the consent page says
#: so): Prolific approves a submission within 21 days, MTurk within 30 at the most.
PLATFORM_ID_DAYS = 30


class StimuliError(ValueError):
    """A stimuli folder is missing videos, holds one that is not a playable MP4, or has a
    manifest that cannot be read; two folders are of one set, or share a video."""


@dataclass(frozen=True)
class Stimulus:
    state: str
    condition: str
    path: Path
    duration_ms: int
    key: str  # the URL name: the file's SHA-256 (content-addressed, reveals no condition or set)
    presets: str = DEFAULT_PRESETS  # the preset set the video shows

    @property
    def url(self) -> str:
        return f"/stimuli/{self.key}.mp4"

    @property
    def min_watch_ms(self) -> int:
        return max(0, self.duration_ms - PLAY_SLACK_MS)


def mp4_duration_ms(path: Path) -> int:
    """The length of an MP4 file (its movie header), in milliseconds."""
    from mutagen import MutagenError
    from mutagen.mp4 import MP4

    try:
        length = MP4(path).info.length
    except (MutagenError, OSError) as error:
        raise StimuliError(f"{path}: not a readable MP4 file ({error})") from None
    if not length or length <= 0:
        raise StimuliError(f"{path}: the MP4 file has no duration")
    return round(length * 1000)


def folder_presets(folder: Path) -> str:
    """The preset set of a stimuli folder: its ``manifest.json``'s ``"presets"`` field (a
    manifest without the field, or a folder without a manifest, is ``paper2010``)."""
    path = Path(folder) / "manifest.json"
    if not path.exists():
        return DEFAULT_PRESETS
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as error:
        reason = getattr(error, "strerror", None) or error
        raise StimuliError(f"{path}: not a readable manifest ({reason})") from None
    if not isinstance(doc, dict):
        raise StimuliError(f"{path}: not a readable manifest (a JSON object was expected)")
    name = doc.get("presets", DEFAULT_PRESETS)
    if name not in PRESET_SETS:
        shown = json.dumps(name, ensure_ascii=False)
        shown = shown if len(shown) <= 40 else shown[:37] + "..."
        raise StimuliError(
            f'{path}: "presets" is {shown}, not the name of a preset set ({", ".join(PRESET_SETS)})'
        )
    return name


def load_stimuli(folder: Path, presets: str | None = None) -> dict[tuple[str, str], Stimulus]:
    """The 28 videos ``<state>_<condition>.mp4`` of ``folder``: checked, timed and keyed. Their
    set is ``presets``, else the folder's manifest's (:func:`folder_presets`)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise StimuliError(f"stimuli folder {str(folder)!r} does not exist")
    if presets is None:
        presets = folder_presets(folder)
    missing = [f"{s}_{c}.mp4" for s in STATES for c in CONDITIONS if not (folder / f"{s}_{c}.mp4").is_file()]
    if missing:
        raise StimuliError(
            f"stimuli folder {str(folder)!r} lacks {len(missing)} of the {N_TRIALS} videos: "
            + ", ".join(missing)
        )
    stimuli: dict[tuple[str, str], Stimulus] = {}
    seen: dict[str, str] = {}
    for state in STATES:
        for condition in CONDITIONS:
            path = folder / f"{state}_{condition}.mp4"
            key = hashlib.sha256(path.read_bytes()).hexdigest()[:32]
            if key in seen:
                raise StimuliError(
                    f"{path.name} and {seen[key]} are the same file: the conditions must differ"
                )
            seen[key] = path.name
            stimuli[state, condition] = Stimulus(state, condition, path, mp4_duration_ms(path), key, presets)
    return stimuli


def load_stimulus_sets(folders: tuple[Path, ...] | list[Path]) -> dict[str, dict[tuple[str, str], Stimulus]]:
    """The videos of one folder per preset set: set → (state, condition) → Stimulus, in the
    order of ``folders``. Two folders of one set, or one video in two sets, are refused."""
    folders = [Path(f) for f in folders]
    if not folders:
        raise StimuliError("no stimuli folder was given")
    if len(folders) > len(PRESET_SETS):
        raise StimuliError(
            f"{len(folders)} stimuli folders were given; there are {len(PRESET_SETS)} preset sets "
            f"({', '.join(PRESET_SETS)}), one folder each"
        )
    sets: dict[str, dict[tuple[str, str], Stimulus]] = {}
    where: dict[str, Path] = {}
    for folder in folders:
        if not folder.is_dir():
            raise StimuliError(f"stimuli folder {str(folder)!r} does not exist")
        name = folder_presets(folder)
        if name in sets:
            raise StimuliError(
                f"stimuli folders {str(where[name])!r} and {str(folder)!r} are both of the preset set "
                f'{name} (manifest.json\'s "presets"; none means {DEFAULT_PRESETS}): give one folder per set'
            )
        where[name] = folder
        sets[name] = load_stimuli(folder, name)
    seen: dict[str, Path] = {}
    for stimuli in sets.values():
        for stim in stimuli.values():
            if stim.key in seen and seen[stim.key] != stim.path:
                raise StimuliError(
                    f"{seen[stim.key]} and {stim.path} are the same file: "
                    "the videos of the two sets must differ"
                )
            seen[stim.key] = stim.path
    return sets


def default_db_url(stimuli: Path) -> str:
    """SQLite in a file next to the stimuli folder: ``out/stimuli`` → ``out/survey.sqlite3``."""
    return "sqlite:///" + str(Path(stimuli).resolve().parent / "survey.sqlite3")


@dataclass
class Config:
    """Everything ``respira study serve`` is started with."""

    db_url: str
    stimuli_dir: Path  # the first (or only) stimuli folder
    admin_token: str
    #: every stimuli folder, one per preset set (empty: ``stimuli_dir`` alone)
    stimuli_dirs: tuple[Path, ...] = ()
    #: ``within`` or ``between`` with two folders; ``single`` (or None) with one
    design: str | None = None
    completion_url: str | None = None
    consent_html: str | None = None  # the consent page's text (HTML); None: the built-in one
    dist_dir: Path = field(default_factory=lambda: default_dist())
    max_body: int = MAX_BODY
    write_timeout: float = 10.0  # seconds an operation may wait to begin before it is refused (503)
    platform_id_days: int = PLATFORM_ID_DAYS  # platform ids are erased this long after the session began
    read_timeout: float = 10.0  # seconds for a request's head, and again for its body (408)
    #: the Host header's names this server answers for (DNS rebinding: anything else is 421)
    allowed_hosts: tuple[str, ...] = ("127.0.0.1", "localhost", "::1")
    drain_grace: float = 3.0  # seconds a write may still begin once shutdown has begun

    def folders(self) -> tuple[Path, ...]:
        """The stimuli folders, one per preset set."""
        return tuple(Path(f) for f in self.stimuli_dirs) or (Path(self.stimuli_dir),)


def check_design(design: str | None, n_sets: int) -> str:
    """The survey's design for ``n_sets`` sets of stimuli: ``single`` for one, the given
    ``within`` or ``between`` for two; StimuliError otherwise."""
    if n_sets == 1:
        if design not in (None, "single"):
            raise StimuliError(
                f"--design {design} needs two stimuli folders (one per preset set); one was given"
            )
        return "single"
    if design not in ("within", "between"):
        raise StimuliError(
            f"{n_sets} stimuli folders need --design within (every participant rates both sets) "
            "or --design between (each participant is assigned one set)"
        )
    return design


def default_dist() -> Path:
    """The built front end: ``$RESPIRA_SURVEY_DIST``; else the copy an installed package carries
    (``respira/_survey``, put there when the wheel is built); else the repository's ``survey/dist``."""
    env = os.environ.get("RESPIRA_SURVEY_DIST")
    if env:
        return Path(env)
    packaged = Path(__file__).resolve().parents[1] / "_survey"
    if (packaged / "index.html").is_file():
        return packaged
    return Path(__file__).resolve().parents[4] / "survey" / "dist"
