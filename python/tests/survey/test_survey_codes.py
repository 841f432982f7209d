"""Resume codes: format, forgiving reading, tags that catch typos and codes of other surveys."""

import re

import pytest

from respira.survey import codes

KEY = bytes(range(32))
OTHER = bytes(range(1, 33))


def test_format_and_entropy():
    made = {codes.new_resume_code(KEY) for _ in range(2000)}
    assert len(made) == 2000
    for code in made:
        assert re.fullmatch(r"[0-9A-HJKMNP-TV-Z]{5}(-[0-9A-HJKMNP-TV-Z]{5}){3}", code), code
        assert codes.check(KEY, code) == code.replace("-", "")


def test_typing_is_forgiving():
    code = codes.new_resume_code(KEY)
    canonical = code.replace("-", "")
    assert codes.check(KEY, code.lower()) == canonical
    assert codes.check(KEY, " " + canonical[:7] + " " + canonical[7:] + "\t") == canonical
    # Crockford: O reads as 0, I and L as 1
    typed = canonical.replace("0", "O").replace("1", "l")
    assert codes.check(KEY, typed) == canonical


@pytest.mark.parametrize(
    "text", ["", "ABC", "0" * 19, "0" * 21, "UUUUU-UUUUU-UUUUU-UUUUU", "7KQ2M-X9DRA-3VWPT-H8C4!"]
)
def test_malformed(text):
    with pytest.raises(codes.CodeError) as error:
        codes.check(KEY, text)
    assert error.value.reason == "malformed"
    assert "expected 20 letters and digits" in str(error.value)


def test_not_a_string():
    with pytest.raises(codes.CodeError) as error:
        codes.normalise(123)  # type: ignore[arg-type]
    assert error.value.reason == "malformed"


def test_code_of_another_survey_is_foreign():
    code = codes.new_resume_code(OTHER)
    with pytest.raises(codes.CodeError) as error:
        codes.check(KEY, code)
    assert error.value.reason == "foreign"


def test_every_single_typo_of_a_code_is_caught():
    # a changed character passes the 20-bit tag with probability 2^-20; for this code none of
    # the 20 × 31 single-character changes does
    body = "7KQ2MX9DRA3VWPTH"
    code = body + codes._tag(KEY, body)
    assert codes.check(KEY, code) == code
    for index in range(len(code)):
        for replacement in codes.ALPHABET:
            typo = code[:index] + replacement + code[index + 1 :]
            if typo != code:
                with pytest.raises(codes.CodeError):
                    codes.check(KEY, typo)


def test_hash_is_stable_and_not_the_code():
    code = codes.check(KEY, codes.new_resume_code(KEY))
    assert codes.code_hash(code) == codes.code_hash(code)
    assert code not in codes.code_hash(code)
    assert len(codes.code_hash(code)) == 64


def test_request_ids():
    assert codes.valid_request_id("0b5a7f52-4b7c-4b1e-9a53-1f0a8a4c3d21")
    assert codes.valid_request_id("a" * 64)
    for bad in ("", "short", "a" * 65, "has space in it!!", None, 12345678901234567, "-leading-dash-xxxxxx"):
        assert not codes.valid_request_id(bad)


def test_pseudonyms_and_completion_codes():
    assert re.fullmatch(r"P[0-9A-HJKMNP-TV-Z]{10}", codes.new_pseudonym())
    assert re.fullmatch(r"[0-9A-HJKMNP-TV-Z]{5}-[0-9A-HJKMNP-TV-Z]{5}", codes.new_completion_code())


def test_a_creation_s_code_comes_from_its_request_id():
    """The same creation request gets the same code; another request, or another survey, another."""
    code = codes.resume_code_for(KEY, "2f0c4a3e-8b61-4f7e-9d55-0a1b2c3d4e5f")
    assert code == codes.resume_code_for(KEY, "2f0c4a3e-8b61-4f7e-9d55-0a1b2c3d4e5f")
    assert codes.check(KEY, code) == code.replace("-", "")
    made = {codes.resume_code_for(KEY, f"request-{i:012d}") for i in range(2000)}
    assert len(made) == 2000
    assert codes.resume_code_for(OTHER, "2f0c4a3e-8b61-4f7e-9d55-0a1b2c3d4e5f") != code
    with pytest.raises(codes.CodeError):
        codes.check(OTHER, code)
