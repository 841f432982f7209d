"""``respira study serve|export|placeholders``: bad input ends with exit code 2 and a message."""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import httpx
import pytest
from survey_helpers import ADMIN, DIST, READY, ServerProcess, bearer, rid, start_body

from respira.cli import main as respira_main


def main(argv: list[str]) -> int:
    """``respira study …``."""
    return respira_main(["study", *argv])


def serve(capsys, *args):
    code = main(["serve", "--admin-token", "a-long-enough-admin-token", *args])
    return code, capsys.readouterr().err


def test_missing_stimuli_folder(capsys, tmp_path):
    code, err = serve(capsys, "--stimuli", str(tmp_path / "nowhere"))
    assert code == 2 and "does not exist" in err and err.startswith("respira study: ")


def test_incomplete_stimuli(capsys, tmp_path, stimuli):
    folder = tmp_path / "some"
    shutil.copytree(stimuli, folder)
    (folder / "joy_control.mp4").unlink()
    (folder / "fear_expressive.mp4").unlink()
    code, err = serve(capsys, "--stimuli", str(folder))
    assert code == 2 and "lacks 2 of the 28 videos" in err
    assert "fear_expressive.mp4" in err and "joy_control.mp4" in err


def test_identical_conditions(capsys, tmp_path, stimuli):
    folder = tmp_path / "same"
    shutil.copytree(stimuli, folder)
    shutil.copy(folder / "anger_control.mp4", folder / "anger_expressive.mp4")
    code, err = serve(capsys, "--stimuli", str(folder))
    assert code == 2 and "are the same file" in err


def test_not_a_video(capsys, tmp_path, stimuli):
    folder = tmp_path / "broken"
    shutil.copytree(stimuli, folder)
    (folder / "pain_control.mp4").write_bytes(b"this is not an MP4 file")
    code, err = serve(capsys, "--stimuli", str(folder))
    assert code == 2 and "pain_control.mp4: not a readable MP4" in err


def test_bad_database(capsys, stimuli):
    code, err = serve(capsys, "--stimuli", str(stimuli), "--db", "mysql://root@127.0.0.1/x")
    assert code == 2 and "unsupported database URL" in err


def test_short_admin_token(capsys, stimuli):
    assert main(["serve", "--stimuli", str(stimuli), "--admin-token", "short"]) == 2
    assert "at least 16 characters" in capsys.readouterr().err


def test_port_in_use(capsys, tmp_path, stimuli):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code, err = serve(
            capsys, "--stimuli", str(stimuli), "--db", f"sqlite:///{tmp_path / 'x.db'}", "--port", str(port)
        )
    assert code == 2 and f"cannot listen on 127.0.0.1:{port}" in err


def test_usage_errors(capsys):
    assert main(["serve", "--port", "nine"]) == 2
    assert main(["frobnicate"]) == 2
    assert main(["placeholders", "/tmp/x", "--seconds", "0"]) == 2


def _serve_defaults(folder: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "respira.survey",
            "serve",
            "--stimuli",
            str(folder),
            "--port",
            "0",
            "--dist",
            str(DIST),
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={k: v for k, v in os.environ.items() if k != "RESPIRA_ADMIN_TOKEN"},
    )


def test_defaults_a_made_token_and_sigterm(tmp_path, stimuli):
    """Only --stimuli: SQLite next to the folder; an admin token made and written to a file of
    its own (mode 0600) beside it — never to the log (stderr goes to journald) — and used again
    on the next start; a clean stop."""
    folder = tmp_path / "study" / "stimuli"
    shutil.copytree(stimuli, folder)
    token_file = tmp_path / "study" / "admin-token"
    tokens = []
    for _run in range(2):
        proc = _serve_defaults(folder)
        try:
            first = proc.stdout.readline()
            second = proc.stdout.readline()
            port = int(READY.search(first).group(1))
            assert f"database sqlite:///{tmp_path / 'study' / 'survey.sqlite3'}" in first
            assert f"admin token in {token_file}" in second, second
            token = token_file.read_text().strip()
            assert len(token) >= 16 and token not in first + second
            assert token_file.stat().st_mode & 0o777 == 0o600
            tokens.append(token)
            base = f"http://127.0.0.1:{port}"
            assert httpx.get(base + "/api/admin/progress", headers=bearer(token)).status_code == 200
            assert httpx.get(base + "/api/admin/progress", headers=ADMIN).status_code == 403
            assert httpx.get(base + "/").status_code == 200
        finally:
            proc.terminate()
            # uvicorn shuts down, then ends by the signal it caught (as an unhandled SIGTERM would)
            assert proc.wait(15) in (0, -15)
        assert proc.stdout.read() == ""  # no traceback, nothing else
    assert tokens[0] == tokens[1]  # kept: the admin's tab goes on working after a restart
    assert (tmp_path / "study" / "survey.sqlite3").is_file()
    assert not (tmp_path / "study" / "survey.sqlite3-wal").exists()  # closed cleanly: WAL checkpointed


def test_a_token_file_others_can_read_is_refused(capsys, tmp_path, stimuli, monkeypatch):
    monkeypatch.delenv("RESPIRA_ADMIN_TOKEN", raising=False)
    folder = tmp_path / "study" / "stimuli"
    shutil.copytree(stimuli, folder)
    token_file = tmp_path / "study" / "admin-token"
    token_file.write_text("a-token-of-twenty-chars\n")
    token_file.chmod(0o644)
    assert main(["serve", "--stimuli", str(folder), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert "readable by others" in err and "chmod 600" in err and err.count("\n") == 1


def test_the_front_end_missing(tmp_path, stimuli):
    with ServerProcess(
        f"sqlite:///{tmp_path / 's.db'}", stimuli, extra=("--dist", str(tmp_path / "no-dist"))
    ) as srv:
        r = httpx.get(srv.url + "/")
        assert r.status_code == 503 and "npm --prefix survey" in r.text
        assert httpx.get(srv.url + "/api/health").json() == {"ok": True}
    assert any("the front end is not built" in line for line in srv.log)


def test_export_matches_the_admin_view(client, db_url, capsys, tmp_path):
    r = client.post("/api/participants", json=start_body())
    code, session = r.json()["resume_code"], r.json()["session"]
    for trial in session["trials"][:4]:
        granted = client.post(
            "/api/session/play",
            headers=bearer(code),
            json={"request_id": rid(), "position": trial["position"]},
        ).json()
        client.clock.advance(granted["min_watch_ms"])
        assert (
            client.post(
                "/api/session/ratings",
                headers=bearer(code),
                json={
                    "request_id": rid(),
                    "position": trial["position"],
                    "state": trial["state"],
                    "play_id": granted["play_id"],
                    "rating": 3,
                    "response_time_ms": 1200,
                },
            ).status_code
            == 201
        )
    assert main(["export", "--db", db_url]) == 0
    assert capsys.readouterr().out == client.get("/api/admin/ratings.csv", headers=ADMIN).text
    out = tmp_path / "people.json"
    assert (
        main(["export", "--db", db_url, "--table", "participants", "--format", "json", "-o", str(out)]) == 0
    )
    assert json.loads(out.read_text()) == client.get("/api/admin/participants.json", headers=ADMIN).json()
    csv_lines = client.get("/api/admin/ratings.csv", headers=ADMIN).text.splitlines()
    assert (
        csv_lines[0]
        == "participant,state,condition,position,rating,response_time_ms,rated_at,play_to_rating_ms,presets"
        and len(csv_lines) == 5
    )
    assert re.fullmatch(
        r"P\w{10},[a-z]+,(control|expressive),1,3,1200,\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z,\d+,paper2010",
        csv_lines[1],
    )
    # the analysis reads the export as it is (the extra column is allowed)
    from respira.study.data import load

    exported = tmp_path / "ratings.csv"
    assert main(["export", "--db", db_url, "-o", str(exported)]) == 0
    assert len(load(exported).ratings) == 4


def test_placeholders(tmp_path, capsys):
    assert main(["placeholders", str(tmp_path / "v"), "--seconds", "0.3"]) == 0
    from respira.survey.config import load_stimuli

    stimuli = load_stimuli(tmp_path / "v")
    assert len(stimuli) == 28 and all(250 <= s.duration_ms <= 400 for s in stimuli.values())


@pytest.mark.parametrize("seconds", [0.2])
def test_short_videos_need_no_wait(tmp_path, seconds):
    from respira.survey.config import PLAY_SLACK_MS, load_stimuli
    from respira.survey.placeholders import make_stimuli

    stimuli = load_stimuli(make_stimuli(tmp_path / "v", seconds))
    assert all(s.min_watch_ms == max(0, s.duration_ms - PLAY_SLACK_MS) for s in stimuli.values())


def test_own_consent_text(tmp_path, stimuli, capsys):
    page = tmp_path / "consent.html"
    page.write_text("<h2>Informed consent</h2><p>Ethics approval 2026/17.</p>", encoding="utf-8")
    with ServerProcess(f"sqlite:///{tmp_path / 's.db'}", stimuli, extra=("--consent", str(page))) as srv:
        assert httpx.get(srv.url + "/api/study").json()["consent_html"] == page.read_text()
    code, err = serve(capsys, "--stimuli", str(stimuli), "--consent", str(tmp_path / "missing.html"))
    assert code == 2 and "missing.html" in err
