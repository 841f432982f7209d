"""The renderer and the verifier for a preset set other than the paper's: the jobs take the set's
lengths and send the page the set, the manifest records it, and ``study verify`` checks the
videos against the set their manifest names (synthetic videos; the real page is tested in
test_render_viewer.py)."""

from __future__ import annotations

import json

import pytest
from render_helpers import synthetic_video

from respira.cli import main
from respira.render import verify
from respira.render.errors import RenderError
from respira.render.render import Job
from respira.render.study import study_jobs, write_manifest


def test_jobs_take_the_sets_lengths_and_send_the_set(tmp_path):
    paper = {(j.state, j.condition): j for j in study_jobs(tmp_path)}
    ours = {(j.state, j.condition): j for j in study_jobs(tmp_path, presets="respira2026")}
    assert paper["relaxation", "control"].duration == 14.0
    assert ours["relaxation", "control"].duration == ours["relaxation", "expressive"].duration == 30.0
    assert ours["sadness", "expressive"].duration == 24.0
    assert ours["relaxation", "expressive"].stage_options()["presets"] == "respira2026"
    assert "presets" not in paper["relaxation", "expressive"].stage_options()  # the page's default
    # longest first: the set's 30 s relaxation leads
    assert study_jobs(tmp_path, presets="respira2026")[0].state == "relaxation"


def test_a_job_refuses_an_unknown_set(tmp_path):
    with pytest.raises(RenderError, match=r'presets: "paper2011" is not one of paper2010, respira2026'):
        Job("focus", "expressive", tmp_path / "x.mp4", presets="paper2011").checked()
    with pytest.raises(RenderError, match=r"outside \(0, 6\]"):
        Job("focus", "expressive", tmp_path / "x.mp4", seconds=7.0, presets="respira2026").checked()
    assert Job("relaxation", "control", tmp_path / "x.mp4", seconds=29.0, presets="respira2026").checked()


@pytest.fixture(scope="module")
def focus2026(tmp_path_factory):
    """respira2026's focus (20 breaths/min), both conditions, with a manifest naming the set."""
    folder = tmp_path_factory.mktemp("focus2026")
    for cond in ("control", "expressive"):
        synthetic_video(folder / f"focus_{cond}.mp4", "focus", cond, presets="respira2026")
    return folder


def manifest(folder, presets):
    doc = {"description": "test", **({} if presets is None else {"presets": presets}), "videos": []}
    (folder / "manifest.json").write_text(json.dumps(doc), encoding="utf-8")


def test_verify_checks_the_set_its_manifest_names(focus2026):
    manifest(focus2026, "respira2026")
    assert verify.folder_presets(focus2026) == "respira2026"
    results = verify.verify_folder(focus2026)
    expressive = next(r for r in results if r.condition == "expressive")
    assert expressive.expected_rate == pytest.approx(20.0)
    assert all(r.ok for r in results), verify.table(results)
    assert json.loads(verify.to_json(results))["videos"][0]["presets"] == "respira2026"


def test_the_same_videos_fail_as_the_papers(focus2026):
    # without a manifest the folder is paper2010's: 35 breaths/min are expected, 20 are shown
    (focus2026 / "manifest.json").unlink(missing_ok=True)
    results = verify.verify_folder(focus2026)
    expressive = next(r for r in results if r.condition == "expressive")
    assert expressive.expected_rate == pytest.approx(35.0)
    assert not expressive.ok
    assert all(r.ok for r in verify.verify_folder(focus2026, presets="respira2026"))


def test_a_set_the_manifest_contradicts_is_an_error(focus2026, capsys):
    manifest(focus2026, "respira2026")
    with pytest.raises(RenderError, match="says the videos show the respira2026 presets, not paper2010"):
        verify.verify_folder(focus2026, presets="paper2010")
    assert main(["study", "verify", str(focus2026), "--presets", "paper2010"]) == 2
    assert "not paper2010" in capsys.readouterr().err


def test_a_manifest_naming_no_set_is_named(tmp_path):
    manifest(tmp_path, "respira2030")
    with pytest.raises(RenderError, match=r'manifest.json: presets: "respira2030" is not one of'):
        verify.folder_presets(tmp_path)
    (tmp_path / "manifest.json").write_text("{", encoding="utf-8")
    with pytest.raises(RenderError, match="not a readable manifest"):
        verify.folder_presets(tmp_path)


def test_the_manifest_records_the_set(tmp_path):
    path = write_manifest(tmp_path / "manifest.json", [], presets="respira2026")
    assert verify.folder_presets(tmp_path) == "respira2026"
    assert json.loads(path.read_text())["presets"] == "respira2026"
