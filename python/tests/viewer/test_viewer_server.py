"""``respira view``'s server: routes, types, 404s, no escape from its folders, CLI errors."""

from __future__ import annotations

import socket
import subprocess
import sys

import httpx
import pytest

from respira.cli import runner
from respira.viewer.server import AVATAR_ROUTE, ViewerServer


@pytest.fixture
def site(tmp_path):
    dist = tmp_path / "dist"
    (dist / "assets").mkdir(parents=True)
    (dist / "index.html").write_text("<!doctype html><title>viewer</title>")
    (dist / "assets" / "app-1234.js").write_text("export {};")
    avatar = tmp_path / "avatar.glb"
    avatar.write_bytes(b"glTF\x02\x00\x00\x00" + b"\x00" * 8)
    models = tmp_path / "models"
    models.mkdir()
    (models / "robot.vrm").write_bytes(b"glTF-vrm")
    (tmp_path / "secret.txt").write_text("do not serve")
    with ViewerServer(dist, avatar, "127.0.0.1", 0, models) as s:
        yield s


def test_serves_the_app_the_avatar_and_models(site):
    with httpx.Client(base_url=site.url) as c:
        r = c.get("/")
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
        assert "viewer" in r.text and r.headers["cache-control"] == "no-cache"
        r = c.get("/?mode=render&state=panic")
        assert r.status_code == 200 and "viewer" in r.text
        r = c.get("/assets/app-1234.js")
        assert (
            r.headers["content-type"].startswith("text/javascript")
            and "immutable" in r.headers["cache-control"]
        )
        r = c.get(AVATAR_ROUTE)
        assert r.status_code == 200 and r.headers["content-type"] == "model/gltf-binary"
        assert r.content.startswith(b"glTF")
        r = c.head(AVATAR_ROUTE)
        assert r.status_code == 200 and r.headers["content-length"] == "16" and r.content == b""
        assert c.get("/models/robot.vrm").content == b"glTF-vrm"


@pytest.mark.parametrize(
    "path",
    [
        "/nothing.glb",
        "/models/missing.glb",
        "/assets/",
        "/models/",
        "/../secret.txt",
        "/models/../secret.txt",
        "/models/%2e%2e/secret.txt",
        "/assets/..%2f..%2fsecret.txt",
        "/avatar/other.glb",
    ],
)
def test_everything_else_is_404(site, path):
    with socket.create_connection(site.httpd.server_address[:2]) as s:  # raw: no client-side normalising
        s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n".encode())
        reply = b""
        while chunk := s.recv(65536):
            reply += chunk
    assert reply.startswith(b"HTTP/1.1 404"), (path, reply[:80])
    assert b"do not serve" not in reply


def test_writes_are_refused(site):
    assert httpx.post(site.url, content=b"x").status_code == 405


def test_a_missing_avatar_is_a_404_not_a_crash(tmp_path):
    (tmp_path / "index.html").write_text("x")
    with ViewerServer(tmp_path, tmp_path / "none.glb", "127.0.0.1", 0) as s:
        assert httpx.get(s.url + AVATAR_ROUTE.lstrip("/")).status_code == 404
        assert httpx.get(s.url + "models/x.glb").status_code == 404  # no --models


def test_cli_refuses_a_missing_build(tmp_path, capsys):
    assert runner.main(["view", "--dist", str(tmp_path), "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert "not built" in err and "npm run build -w viewer" in err


def test_cli_refuses_a_port_in_use(tmp_path, capsys):
    (tmp_path / "index.html").write_text("x")
    with ViewerServer(tmp_path, None, "127.0.0.1", 0) as s:
        port = s.httpd.server_address[1]
        assert (
            runner.main(
                ["view", "--dist", str(tmp_path), "--port", str(port), "--avatar", str(tmp_path / "a.glb")]
            )
            == 2
        )
    err = capsys.readouterr().err
    assert f"127.0.0.1:{port}" in err and "in use" in err


def test_cli_serves_and_prints_the_address(tmp_path):
    (tmp_path / "index.html").write_text("<p>hello</p>")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "respira.viewer",
            "--dist",
            str(tmp_path),
            "--port",
            "0",
            "--avatar",
            str(tmp_path / "none.glb"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert line.startswith("Respira viewer on http://127.0.0.1:"), line
        url = line.split()[3]
        assert httpx.get(url, timeout=10).text == "<p>hello</p>"
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    assert "no avatar" in proc.stderr.read()


def test_the_command_names_the_page_of_a_preset_set(tmp_path):
    (tmp_path / "index.html").write_text("<p>hello</p>")
    proc = subprocess.Popen(
        [sys.executable, "-m", "respira.viewer", "--dist", str(tmp_path), "--port", "0"]
        + ["--avatar", str(tmp_path / "none.glb"), "--presets", "respira2026"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = proc.stdout.readline().split()[3]
        assert url.endswith("?presets=respira2026"), url
        assert httpx.get(url, timeout=10).text == "<p>hello</p>"  # the page, with the set's query
    finally:
        proc.terminate()
        proc.wait(timeout=10)
