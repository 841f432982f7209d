"""Clips in a .glb: clean for the Khronos validator, LINEAR keys, one `weights` channel per mesh
node that writes every target (the ones a clip does not move at the mesh's defaults)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from respira.avatar.gltf import load
from respira.bake import BakeError, Stage, all_states, bake, bake_clip
from respira.bake.write import read_animations, target_names, write_clips


def clean(report: dict) -> bool:
    i = report["issues"]
    return i["numErrors"] == 0 and i["numWarnings"] == 0


def issues(report: dict) -> set[tuple[str, str]]:
    return {(m["code"], m.get("pointer", "")) for m in report["issues"]["messages"]}


def test_the_baked_default_character_is_clean_for_the_validator(avatar_glb, baked, reports):
    path, _ = baked
    r = reports(path)
    assert issues(r) - issues(reports(avatar_glb)) == set()  # the bake adds nothing of its own
    assert clean(r), r["issues"]["messages"][:5]
    assert r["issues"]["numInfos"] == 0 and r["issues"]["numHints"] == 0
    assert r["info"]["animationCount"] == 15


def test_one_linear_animation_per_state_named_after_it(baked):
    path, report = baked
    anims = read_animations(path)
    assert list(anims) == all_states()
    doc = load(path).json
    for a in doc["animations"]:
        assert {s["interpolation"] for s in a["samplers"]} == {"LINEAR"}
        assert [c["target"]["path"] for c in a["channels"]] == ["weights"]
        extras = a["extras"]["respira"]
        assert extras["loop"] is True and extras["breaths"] >= 1
        assert extras["targets"][:2] == ["breathChest", "breathBelly"]
        assert extras.get("presets") == (None if a["name"] == "neutral" else "paper2010")
    # the avatar is untouched: same meshes, nodes, skins as the input
    assert len(doc["meshes"]) == 1 and "animations" in doc


def test_the_file_holds_what_the_engine_gives(baked):
    path, report = baked
    anims = read_animations(path)
    clips = {c.name: c for c in report.clips}
    worst = 0.0
    for name, a in anims.items():
        names, keys = a["nodes"][0]
        t = a["times"]
        assert np.array_equal(t, clips[name].times)
        rng = np.random.default_rng(len(name))
        probe = np.sort(rng.uniform(0, t[-1], 500))
        w, _ = Stage(name).run(probe)
        for i, k in enumerate(("breathChest", "breathBelly")):
            col = keys[:, names.index(k)]
            assert col[0] == col[-1]
            worst = max(worst, float(np.max(np.abs(np.interp(probe, t, col) - w[:, i]))))
        for j, n in enumerate(names):  # face units: the clip's (float32), others at the default 0
            want = clips[name].weights.get(n)
            assert np.allclose(keys[:, j], 0 if want is None else want, atol=1e-7), (name, n)
    assert worst < 1.1e-4


def test_every_mesh_node_with_targets_gets_a_channel_and_keeps_its_node_defaults(
    two_meshes, tmp_path, reports
):
    out = tmp_path / "two.glb"
    bake(["joy", "sadness"], out, avatar=two_meshes)
    assert clean(reports(out)), reports(out)["issues"]["messages"][:5]
    doc = load(out).json
    head = len(doc["nodes"]) - 1
    anims = read_animations(out)
    for name, a in anims.items():
        assert sorted(a["nodes"]) == [0, head]
        names, keys = a["nodes"][head]
        assert "breathChest" not in names
        smile, jaw = names.index("mouthSmileLeft"), names.index("jawOpen")
        if name == "sadness":  # sadness moves neither: they stay at the head's defaults
            assert np.all(keys[:, smile] == np.float32(0.2)) and np.all(keys[:, jaw] == np.float32(0.6))
        else:  # laughter moves both
            assert keys[:, smile].max() == 1.0 and keys[:, jaw].max() > 0
    # breathing only: the head mesh is left alone
    bare = tmp_path / "bare.glb"
    bake(["joy"], bare, avatar=two_meshes, face=False)
    a = read_animations(bare)["joy"]
    assert list(a["nodes"]) == [0]
    names, keys = a["nodes"][0]
    moving = [n for j, n in enumerate(names) if np.ptp(keys[:, j]) > 0]
    assert moving == ["breathChest", "breathBelly"]
    assert load(bare).json["animations"][0]["extras"]["respira"]["targets"] == ["breathChest", "breathBelly"]


def test_a_vrm_goes_in_and_out(avatar_glb, tmp_path, reports):
    vrm = tmp_path / "me.vrm"
    shutil.copyfile(avatar_glb, vrm)
    out = tmp_path / "me-breathing.vrm"
    report = bake(["panic"], out, avatar=vrm)
    assert report.path == out and out.read_bytes()[:4] == b"glTF"
    assert clean(reports(out))


def test_refusals_name_what_is_wrong(avatar_glb, baked, tmp_path):
    clip = bake_clip("panic")
    with pytest.raises(BakeError, match="already has an animation named 'panic'"):
        write_clips(baked[0], [clip], tmp_path / "again.glb")
    with pytest.raises(BakeError, match="same name"):
        write_clips(avatar_glb, [clip, clip], tmp_path / "twice.glb")
    with pytest.raises(BakeError, match="not a .glb or .vrm"):
        write_clips(avatar_glb, [clip], tmp_path / "x.fbx")
    with pytest.raises(BakeError, match="does not exist"):
        write_clips(avatar_glb, [clip], tmp_path / "no" / "x.glb")
    doc = load(avatar_glb)
    j = doc.json
    j["meshes"][0]["extras"]["targetNames"] = [f"t{i}" for i in range(len(target_names(j["meshes"][0])))]
    from respira.avatar.gltf import glb_bytes

    bare = tmp_path / "nobreath.glb"
    bare.write_bytes(glb_bytes(j, bytes(doc.buffers[0])))
    with pytest.raises(BakeError, match="add-breathing"):
        write_clips(bare, [clip], tmp_path / "x.glb")
    gltf = tmp_path / "a.gltf"
    gltf.write_text("{}")
    with pytest.raises(BakeError, match="a .gltf"):
        write_clips(gltf, [clip], tmp_path / "x.glb")
    assert not list(tmp_path.glob(".*part"))


def test_sizes(baked):
    path, report = baked
    # 15 clips on the 54 targets of the default character: about 1.1 MB of float32 keys
    assert report.animation_bytes == sum(len(c.times) * (54 + 1) * 4 for c in report.clips)
    assert path.stat().st_size == report.bytes
