"""Resume codes, completion codes, pseudonyms and request ids.

A **resume code** is the participant's only credential: 20 characters of Crockford's base32
(digits and capitals without I, L, O, U), shown as four groups of five: ``7KQ2M-X9DRA-3VWPT-H8C4E``.
The first 16 characters are random (80 bits from :mod:`secrets`); the last 4 are a tag, an HMAC
of the first 16 under the study's key (20 bits). The tag catches typing mistakes and codes made
by another survey (another key) before any database lookup; guessing a valid code means
guessing 80 random bits. The database stores only the SHA-256 of a code, never the code.

Typing is forgiving: case, spaces and hyphens are ignored, and ``O``, ``I``, ``L`` are read as
``0``, ``1``, ``1`` (Crockford's rule).
"""

from __future__ import annotations

import hashlib
import hmac
import re
import secrets

ALPHABET = "0123456789ABCDEFGHJKMNPQRSTVWXYZ"  # Crockford's base32
BODY_LENGTH = 16  # random characters: 80 bits
TAG_LENGTH = 4  # HMAC characters: 20 bits
CODE_LENGTH = BODY_LENGTH + TAG_LENGTH
GROUP = 5

_READ_AS = str.maketrans({"O": "0", "I": "1", "L": "1", "-": None, " ": None, "\t": None})
REQUEST_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{15,63}")


class CodeError(ValueError):
    """A resume code that is malformed (``reason == "malformed"``) or whose tag does not match
    this survey's key (``reason == "foreign"``: mistyped, forged, or made by another survey)."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


def _random(n: int) -> str:
    return "".join(secrets.choice(ALPHABET) for _ in range(n))


def _tag(key: bytes, body: str) -> str:
    digest = hmac.new(key, body.encode("ascii"), hashlib.sha256).digest()
    value = int.from_bytes(digest[:4], "big") >> (32 - 5 * TAG_LENGTH)
    return "".join(ALPHABET[(value >> (5 * (TAG_LENGTH - 1 - i))) & 31] for i in range(TAG_LENGTH))


def format_code(code: str) -> str:
    """``7KQ2MX9DRA3VWPTH8C4E`` → ``7KQ2M-X9DRA-3VWPT-H8C4E``."""
    return "-".join(code[i : i + GROUP] for i in range(0, len(code), GROUP))


def new_resume_code(key: bytes) -> str:
    """A fresh resume code for the survey whose key is ``key``, formatted in groups."""
    body = _random(BODY_LENGTH)
    return format_code(body + _tag(key, body))


def resume_code_for(key: bytes, request_id: str) -> str:
    """The resume code of the participant created by the request ``request_id``: 80 bits of an
    HMAC of the request id under the survey's key, and the tag. Derived, not drawn, so that the
    creation sent again (its answer was lost) gets the same code back — while the database keeps
    neither the code nor the request id (only their hashes), so a copy of it gives no code back.
    The request id is as secret as the code it makes (the page uses ``crypto.randomUUID()``)."""
    digest = hmac.new(key, b"respira-resume-code:" + request_id.encode("ascii"), hashlib.sha256).digest()
    value = int.from_bytes(digest[:10], "big")  # 80 bits
    body = "".join(ALPHABET[(value >> (5 * (BODY_LENGTH - 1 - i))) & 31] for i in range(BODY_LENGTH))
    return format_code(body + _tag(key, body))


def normalise(text: str) -> str:
    """The 20 canonical characters of a typed code; :class:`CodeError` if it cannot be one."""
    if not isinstance(text, str):
        raise CodeError("malformed", "the resume code must be a string")
    code = text.strip().upper().translate(_READ_AS)
    if len(code) != CODE_LENGTH or any(c not in ALPHABET for c in code):
        shown = text if len(text) <= 40 else text[:40] + "…"
        raise CodeError(
            "malformed",
            f"resume code {shown!r} is malformed: expected {CODE_LENGTH} letters "
            f"and digits, like {format_code('7KQ2MX9DRA3VWPTH8C4E')}",
        )
    return code


def check(key: bytes, text: str) -> str:
    """Normalise ``text`` and verify its tag under ``key``; the canonical code, or CodeError."""
    code = normalise(text)
    if not hmac.compare_digest(_tag(key, code[:BODY_LENGTH]), code[BODY_LENGTH:]):
        raise CodeError(
            "foreign", "this resume code does not belong to this survey (check it for typing mistakes)"
        )
    return code


def code_hash(code: str) -> str:
    """What the database stores of a (canonical) resume code."""
    return hashlib.sha256(("respira-resume:" + code).encode("ascii")).hexdigest()


def new_key() -> bytes:
    """A survey's key for resume-code tags (kept in the database's ``meta`` table)."""
    return secrets.token_bytes(32)


def new_pseudonym() -> str:
    """A participant's public id in the exported data: ``P`` and 10 random characters (50 bits);
    it is not derived from anything about the person."""
    return "P" + _random(10)


def new_completion_code() -> str:
    """The code shown at the end of the survey (for Prolific / MTurk payment checks)."""
    return format_code(_random(10))


def new_token() -> str:
    """A random token (play ids), 128 bits, URL-safe."""
    return secrets.token_urlsafe(16)


def request_key(request_id: str) -> str:
    """What the replay ledger keeps of a request id: its SHA-256 (hex)."""
    return hashlib.sha256(("respira-request:" + request_id).encode("ascii")).hexdigest()


def fingerprint(kind: str, who: str | None, params: dict) -> str:
    """What a request asks, to tell the same request sent again from another one that reuses its
    id: the SHA-256 of its kind, its participant (the code's hash) and its parameters."""
    import json

    text = json.dumps([kind, who, params], sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def valid_request_id(value: object) -> bool:
    """A client-generated request id: 16–64 characters of ``A-Z a-z 0-9 _ -`` (a UUID fits)."""
    return isinstance(value, str) and REQUEST_ID.fullmatch(value) is not None
