"""The animation page's MeshCat commands and manifest, decoded, against the scene they draw:
the floor and hidden grid, every visual's shape, colour and pose, one hidden node per trial
after the first, each link's and the target's keys at the scene's times, the animation
playing on a loop; the page's title line and trial selector. A 20 ms run keeps it small."""

from __future__ import annotations

import base64
import json
import math
import re
from typing import Any

import numpy as np
import pytest
import umsgpack
from scipy.spatial.transform import Rotation

from puma_pin import (
    AKB86,
    ComputedTorque,
    ExplicitDynamics,
    Gains,
    SimulationSettings,
    simulate,
    thesis_path,
)
from puma_pin.model.visuals import PEDESTAL_HEIGHT
from puma_pin.report.animation import (
    ACTUAL_COLOUR,
    DESIRED_COLOUR,
    AnimationScene,
    _hex,
    animation_html,
    animation_scene,
)


@pytest.fixture(scope="module")
def scene() -> AnimationScene:
    plant = ExplicitDynamics.from_parameters(AKB86)
    short = SimulationSettings(duration=0.02)
    run = simulate(plant, ComputedTorque(plant, Gains.thesis()), thesis_path(), short)
    return animation_scene([run, run], ["first </script>", "second"], payload=1.5, title="T")


@pytest.fixture(scope="module")
def page(scene: AnimationScene) -> str:
    return animation_html(scene)


def _manifest(page: str) -> dict[str, Any]:
    found = re.search(r'<script id="puma-pin-scene" type="application/json">(.*?)</script>', page)
    assert found is not None
    return dict(json.loads(found.group(1)))


def _commands(page: str) -> list[dict[str, Any]]:
    ext = {0x17: lambda e: np.frombuffer(e.data, dtype=np.float32)}
    return [
        umsgpack.unpackb(base64.b64decode(b), ext_handlers=ext) for b in _manifest(page)["commands"]
    ]


def _matrix(c: dict[str, Any]) -> np.ndarray:
    return np.asarray(c["matrix"], dtype=float).reshape(4, 4).T  # column-major


def test_hex_packs_the_rgb_bytes() -> None:
    assert _hex((1.0, 0.0, 0.0, 1.0)) == 0xFF0000
    assert _hex((0.0, 1.0, 0.0, 0.5)) == 0x00FF00
    assert _hex((0.0, 0.0, 1.0, 1.0)) == 0x0000FF
    assert _hex((0.2, 0.4, 0.6, 1.0)) == (51 << 16) + (102 << 8) + 153


def test_the_floor_replaces_the_grid_and_the_arm_stands_on_its_pedestal(page: str) -> None:
    cs = _commands(page)
    assert cs[0] == {"type": "set_property", "path": "/Axes", "property": "visible", "value": False}
    assert cs[1] == {"type": "set_property", "path": "/Grid", "property": "visible", "value": False}
    floor = cs[2]
    assert floor["type"] == "set_object" and floor["path"] == "/floor"
    (box,) = floor["object"]["geometries"]
    assert (box["type"], box["width"], box["height"], box["depth"]) == (
        "BoxGeometry",
        2.4,
        2.4,
        0.01,
    )
    assert floor["object"]["materials"][0]["color"] == 0xC8CCD2
    assert cs[3]["path"] == "/floor"
    np.testing.assert_allclose(_matrix(cs[3])[:3, 3], [0, 0, -0.005])
    assert cs[4]["path"] == "/meshcat/puma"
    lift = np.eye(4)
    lift[2, 3] = PEDESTAL_HEIGHT
    np.testing.assert_allclose(_matrix(cs[4]), lift)


def test_every_visual_is_drawn_with_its_shape_colour_and_pose(
    page: str, scene: AnimationScene
) -> None:
    objects = {c["path"]: c for c in _commands(page) if c["type"] == "set_object"}
    poses = {c["path"]: _matrix(c) for c in _commands(page) if c["type"] == "set_transform"}
    where = [("base", scene.visuals[0])]
    where += [(f"trial{k}/link{i}", scene.visuals[i]) for k in (0, 1) for i in range(1, 7)]
    y_to_z = Rotation.from_euler("x", 90, degrees=True).as_matrix()
    for node, visuals in where:
        assert visuals
        for v in visuals:
            at = f"/meshcat/puma/{node}/{v.name}"
            obj = objects[at]["object"]
            (geometry,) = obj["geometries"]
            assert obj["materials"][0]["color"] == _hex(v.rgba)
            if v.kind == "cylinder":
                assert geometry["type"] == "CylinderGeometry"
                assert (geometry["radiusTop"], geometry["height"]) == (v.size[0], v.size[1])
                np.testing.assert_allclose(poses[at][:3, :3], v.pose[:3, :3] @ y_to_z, atol=1e-12)
            elif v.kind == "box":
                assert geometry["type"] == "BoxGeometry"
                assert [geometry["width"], geometry["height"], geometry["depth"]] == list(v.size)
                np.testing.assert_allclose(poses[at], v.pose)
            else:
                assert (geometry["type"], geometry["radius"]) == ("SphereGeometry", v.size[0])
            np.testing.assert_allclose(poses[at][:3, 3], v.pose[:3, 3], atol=1e-12)


def test_only_the_first_trial_shows_and_each_has_its_paths_and_target(
    page: str, scene: AnimationScene
) -> None:
    cs = _commands(page)
    hidden = [c["path"] for c in cs if c["type"] == "set_property" and c["value"] is False]
    assert hidden == ["/Axes", "/Grid", "/meshcat/puma/trial1"]
    objects = {c["path"]: c["object"] for c in cs if c["type"] == "set_object"}
    for k in (0, 1):
        for name, colour in (("desired", DESIRED_COLOUR), ("actual", ACTUAL_COLOUR)):
            assert objects[f"/meshcat/puma/trial{k}/{name}"]["materials"][0]["color"] == colour
        target = objects[f"/meshcat/puma/trial{k}/target"]
        assert target["geometries"][0]["radius"] == 0.012
        assert target["materials"][0]["color"] == DESIRED_COLOUR


def test_the_animation_plays_each_links_and_the_targets_keys_on_a_loop(
    page: str, scene: AnimationScene
) -> None:
    (animate,) = [c for c in _commands(page) if c["type"] == "set_animation"]
    assert animate["options"]["play"] is True
    assert animate["options"]["repetitions"] == math.inf
    clips = {a["path"]: a["clip"] for a in animate["animations"]}
    for k, trial in enumerate(scene.trials):
        for i in range(1, 7):
            clip = clips[f"/meshcat/puma/trial{k}/link{i}"]
            assert clip["fps"] == 1
            tracks = {t["name"]: t for t in clip["tracks"]}
            position, quaternion = tracks[".position"], tracks[".quaternion"]
            assert (position["type"], quaternion["type"]) == ("vector3", "quaternion")
            poses = trial.link_poses[:, i - 1]
            assert [key["time"] for key in position["keys"]] == list(trial.t)
            np.testing.assert_allclose([key["value"] for key in position["keys"]], poses[:, :3, 3])
            quat = Rotation.from_matrix(poses[:, :3, :3]).as_quat()
            np.testing.assert_allclose([key["value"] for key in quaternion["keys"]], quat)
        target = {t["name"]: t for t in clips[f"/meshcat/puma/trial{k}/target"]["tracks"]}
        np.testing.assert_allclose(
            [key["value"] for key in target[".position"]["keys"]], trial.target
        )
    assert len(clips) == 2 * 7


def test_the_manifest_and_the_page_name_the_trials(page: str, scene: AnimationScene) -> None:
    m = _manifest(page)
    assert m["labels"] == ["first </script>", "second"]
    assert m["duration"] == max(t.duration for t in scene.trials)
    assert m["camera"] == [0.9, 1.05, -1.9]
    assert m["target"] == pytest.approx([0.3, PEDESTAL_HEIGHT - 0.15, -0.2])
    assert "first <\\/script>" in page  # the label cannot end the script element
    assert "&middot; payload 1.5 kg" in page
    assert ' hidden=""' not in page  # two trials: the selector shows
    assert '<option value="1">second</option>' in page
    assert "<title>T</title>" in page


def test_one_trial_hides_the_selector_and_no_payload_says_none(scene: AnimationScene) -> None:
    from dataclasses import replace

    alone = animation_html(replace(scene, trials=scene.trials[:1], payload=0.0))
    assert ' hidden=""' in alone and "payload" not in alone.split("<script")[0]
