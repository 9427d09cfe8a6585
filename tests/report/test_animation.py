"""The animation page: its embedded data against the kinematics, and the page in a real browser.

The browser test needs headless Chromium (Debian: ``apt-get install -y chromium``); without it
the test fails and says so, it is not skipped.

The animation page's MeshCat commands and manifest, decoded, against the scene they draw:
the floor and hidden grid, every visual's shape, colour and pose, one hidden node per trial
after the first, each link's and the target's keys at the scene's times, the animation
playing on a loop; the page's title line and trial selector. A 20 ms run keeps it small.
"""

from __future__ import annotations

import base64
import json
import math
import re
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import umsgpack
from scipy.spatial.transform import Rotation

from browser import Browser, find_chromium
from puma_pin import (
    AKB86,
    ComputedTorque,
    ExplicitConstants,
    ExplicitDynamics,
    Gains,
    SimulationResult,
    SimulationSettings,
    link_transforms,
    simulate,
    thesis_path,
    tool_pose,
)
from puma_pin.cli.main import main
from puma_pin.model.visuals import PEDESTAL_HEIGHT, payload_radius
from puma_pin.report.animation import (
    ACTUAL_COLOUR,
    DESIRED_COLOUR,
    VIZ_HINT,
    AnimationScene,
    VizUnavailable,
    _hex,
    animate,
    animation_html,
    animation_scene,
)


@pytest.fixture(scope="module")
def runs() -> list[SimulationResult]:
    """Computed torque with the exact model and with the +10 % model, 2.3 kg on the plant."""
    plant = ExplicitDynamics.from_parameters(AKB86.with_payload(2.3))
    exact = ExplicitDynamics.from_parameters(AKB86)
    biased = ExplicitDynamics(ExplicitConstants.from_parameters(AKB86).scaled(0.1))
    return [
        simulate(plant, ComputedTorque(model, Gains.thesis()), thesis_path())
        for model in (exact, biased)
    ]


@pytest.fixture(scope="module")
def page(runs: list[SimulationResult], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("animation") / "arm.html"
    return animate(runs, out, labels=["exact model", "+10 % model"], payload=2.3)


def _commands(page: Path) -> list[dict[str, Any]]:
    """The MeshCat commands embedded in the page, decoded as the viewer decodes them."""
    text = page.read_text(encoding="utf-8")
    manifest = re.search(
        r'<script id="puma-pin-scene" type="application/json">(.*?)</script>', text
    )
    assert manifest is not None
    blobs = json.loads(manifest.group(1))["commands"]
    ext = {0x17: lambda e: np.frombuffer(e.data, dtype=np.float32)}  # Float32Array
    return [umsgpack.unpackb(base64.b64decode(b), ext_handlers=ext) for b in blobs]


def _objects(commands: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def test_the_drawn_flange_paths_are_tool_pose(page: Path, runs: list[SimulationResult]) -> None:
    objects = _objects(_commands(page))
    for k, run in enumerate(runs):
        for name, q in (("actual", run.q), ("desired", run.q_d)):
            geometry = objects[f"/meshcat/puma/trial{k}/{name}"]["geometries"][0]
            drawn = geometry["data"]["attributes"]["position"]["array"].reshape(-1, 3)
            expected = np.array([tool_pose(qk)[:3, 3] for qk in q])
            assert drawn.shape == (run.t.size, 3)
            np.testing.assert_allclose(drawn, expected, atol=1e-6)  # float32 in the page


def test_the_arm_moves_with_the_link_transforms(page: Path, runs: list[SimulationResult]) -> None:
    from scipy.spatial.transform import Rotation

    (anim,) = [c for c in _commands(page) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    for k, run in enumerate(runs):
        for i in (1, 3, 6):
            clip = clips[f"/meshcat/puma/trial{k}/link{i}"]
            assert clip["fps"] == 1  # key times are seconds: the page plays at real speed
            tracks = {t["name"]: t["keys"] for t in clip["tracks"]}
            times = np.array([key["time"] for key in tracks[".position"]])
            assert times[0] == 0.0 and times[-1] == pytest.approx(run.t[-1])
            rows = np.searchsorted(run.t, times - 1e-9)
            poses = np.array([link_transforms(run.q[r])[i - 1] for r in rows])
            positions = np.array([key["value"] for key in tracks[".position"]])
            np.testing.assert_allclose(positions, poses[:, :3, 3], atol=1e-12)
            quats = np.array([key["value"] for key in tracks[".quaternion"]])
            np.testing.assert_allclose(
                Rotation.from_quat(quats).as_matrix(), poses[:, :3, :3], atol=1e-12
            )
    lift = next(c for c in _commands(page) if c["path"] == "/meshcat/puma")
    assert lift["matrix"][14] == pytest.approx(PEDESTAL_HEIGHT)  # the pedestal on the floor


def test_the_geometry_follows_the_parameters(runs: list[SimulationResult], tmp_path: Path) -> None:
    links = list(AKB86.links)
    links[2] = replace(links[2], a=0.6)
    longer = AKB86.with_links(links, "long upper arm")
    plain = _objects(_commands(animate(runs[0], tmp_path / "a.html")))
    drawn = _objects(_commands(animate(runs[0], tmp_path / "b.html", params=longer)))
    arm = "/meshcat/puma/trial0/link2/upper_arm"
    assert plain[arm]["geometries"][0]["width"] == pytest.approx(0.4318)
    assert drawn[arm]["geometries"][0]["width"] == pytest.approx(0.6)
    assert not any(p.endswith("/payload") for p in plain)


def test_a_payload_is_drawn_at_the_flange(page: Path) -> None:
    commands = _commands(page)
    for k in (0, 1):
        ball = _objects(commands)[f"/meshcat/puma/trial{k}/link6/payload"]["geometries"][0]
        assert ball["type"] == "SphereGeometry"
        assert ball["radius"] == pytest.approx(payload_radius(2.3))
        pose = next(
            c
            for c in commands
            if c["path"] == f"/meshcat/puma/trial{k}/link6/payload" and c["type"] == "set_transform"
        )
        np.testing.assert_allclose(pose["matrix"][12:15], AKB86.links[5].com)
    assert "payload 2.3 kg" in page.read_text(encoding="utf-8")


def test_the_page_needs_no_network(page: Path) -> None:
    text = page.read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)
    assert "<script src" not in text and "<link " not in text
    assert [p.name for p in page.parent.iterdir()] == ["arm.html"]  # written atomically


def test_scene_arguments_are_checked(runs: list[SimulationResult]) -> None:
    with pytest.raises(ValueError, match="labels has 1 names for 2 results"):
        animation_scene(runs, labels=["one"])
    with pytest.raises(ValueError, match="fps"):
        animation_scene(runs, fps=0.0)
    with pytest.raises(TypeError, match="SimulationResult"):
        animation_scene([])
    with pytest.raises(ValueError, match="joints"):
        animation_scene(runs[0], params=AKB86.with_links(AKB86.links[:5], "five"))


def test_cli_writes_the_page(runs: list[SimulationResult], tmp_path: Path, capsys: Any) -> None:
    files = [r.save(tmp_path / f"run{k}.npz") for k, r in enumerate(runs)]
    out = tmp_path / "page.html"
    assert main(["animate", *map(str, files), "--out", str(out), "--payload", "2.3"]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    text = out.read_text(encoding="utf-8")
    assert '<option value="1">run1</option>' in text


def test_without_meshcat_the_cli_says_how_to_install(
    runs: list[SimulationResult], tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "meshcat", None)  # import meshcat now raises ImportError
    with pytest.raises(VizUnavailable, match="pip install"):
        animate(runs[0], tmp_path / "x.html")
    f = runs[0].save(tmp_path / "run.npz")
    assert main(["animate", str(f), "--out", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert err == f"puma-pin animate: error: viz extra: {VIZ_HINT}\n"
    assert not (tmp_path / "x.html").exists()


# -- the page in a real browser -----------------------------------------------------------


@pytest.fixture(scope="module")
def browser() -> Any:
    exe = find_chromium()
    if exe is None:
        pytest.fail(
            "the animation's browser test needs headless Chromium and found none: install it "
            "(Debian: apt-get install -y chromium) or set PUMA_PIN_CHROMIUM to its path"
        )
    with Browser(exe) as b:
        yield b


def _pixels(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int16)


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels whose colour differs by more than 24 levels in some channel."""
    return float(np.mean(np.abs(a - b).max(axis=2) > 24))


@pytest.mark.slow
def test_the_page_in_a_browser(browser: Browser, page: Path, tmp_path: Path) -> None:
    browser.open(page.as_uri() + "#t=0")
    assert browser.evaluate("window.pumaPin && window.pumaPin.ready") is True
    start = _pixels(browser.screenshot(tmp_path / "start.png"))
    browser.evaluate(f"pumaPin.seek({runs_end(page)})")
    end = _pixels(browser.screenshot(tmp_path / "end.png"))
    browser.evaluate(
        "pumaPin.seek(0); pumaPin.viewer.set_property(['meshcat', 'puma'], 'visible', false)"
    )
    empty = _pixels(browser.screenshot(tmp_path / "empty.png"))
    assert _changed(start, empty) > 0.01, "the arm is not drawn: the screenshot is background"
    assert _changed(start, end) > 0.002, "the arm did not move between t = 0 and the end"
    # Real speed (here at the 0.5x setting): after w s of wall time the animation is w / 2 s on,
    # less at most the drawing of one frame (software WebGL on a busy machine: up to 0.2 s).
    played, wall = browser.evaluate(
        "(async () => { pumaPin.seek(0); const speed = document.getElementById('puma-speed');"
        " speed.value = '0.5'; speed.dispatchEvent(new Event('change'));"
        " const t0 = performance.now(); pumaPin.play(true);"
        " await new Promise(r => setTimeout(r, 300));"
        " await new Promise(r => requestAnimationFrame(r));"
        " const t = pumaPin.time(), wall = (performance.now() - t0) / 1e3;"
        " pumaPin.play(false); return [t, wall]; })()"
    )
    assert wall / 2 - 0.1 <= played <= wall / 2 + 0.01, (played, wall)
    # The choice of trial shows one arm at a time.
    browser.evaluate("pumaPin.showTrial(1)")
    shown = browser.evaluate(
        "[0, 1].map(k => pumaPin.viewer.scene_tree.find(['meshcat', 'puma', 'trial' + k])"
        ".object.visible)"
    )
    assert shown == [False, True]
    assert browser.console_errors() == []
    offline = [u for u in browser.requested_urls() if not u.startswith(("file:", "data:"))]
    assert offline == []


def runs_end(page: Path) -> float:
    text = page.read_text(encoding="utf-8")
    m = re.search(r'<script id="puma-pin-scene" type="application/json">(.*?)</script>', text)
    assert m is not None
    return float(json.loads(m.group(1))["duration"])


# --- The animation page's MeshCat commands and manifest, decoded, against the scene they draw: the
# floor and hidden grid, every visual's shape, colour and pose, one hidden node per trial after the
# first, each link's and the target's keys at the scene's times, the animation playing on a loop;
# the page's title line and trial selector. A 20 ms run keeps it small.


@pytest.fixture(scope="module")
def scene() -> AnimationScene:
    plant = ExplicitDynamics.from_parameters(AKB86)
    short = SimulationSettings(duration=0.02)
    run = simulate(plant, ComputedTorque(plant, Gains.thesis()), thesis_path(), short)
    return animation_scene([run, run], ["first </script>", "second"], payload=1.5, title="T")


@pytest.fixture(scope="module")
def page_html(scene: AnimationScene) -> str:
    return animation_html(scene)


def _manifest(page_html: str) -> dict[str, Any]:
    found = re.search(
        r'<script id="puma-pin-scene" type="application/json">(.*?)</script>', page_html
    )
    assert found is not None
    return dict(json.loads(found.group(1)))


def _decoded_commands(page_html: str) -> list[dict[str, Any]]:
    ext = {0x17: lambda e: np.frombuffer(e.data, dtype=np.float32)}
    return [
        umsgpack.unpackb(base64.b64decode(b), ext_handlers=ext)
        for b in _manifest(page_html)["commands"]
    ]


def _matrix(c: dict[str, Any]) -> np.ndarray:
    return np.asarray(c["matrix"], dtype=float).reshape(4, 4).T  # column-major


def test_hex_packs_the_rgb_bytes() -> None:
    assert _hex((1.0, 0.0, 0.0, 1.0)) == 0xFF0000
    assert _hex((0.0, 1.0, 0.0, 0.5)) == 0x00FF00
    assert _hex((0.0, 0.0, 1.0, 1.0)) == 0x0000FF
    assert _hex((0.2, 0.4, 0.6, 1.0)) == (51 << 16) + (102 << 8) + 153


def test_the_floor_replaces_the_grid_and_the_arm_stands_on_its_pedestal(page_html: str) -> None:
    cs = _decoded_commands(page_html)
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
    page_html: str, scene: AnimationScene
) -> None:
    objects = {c["path"]: c for c in _decoded_commands(page_html) if c["type"] == "set_object"}
    poses = {
        c["path"]: _matrix(c) for c in _decoded_commands(page_html) if c["type"] == "set_transform"
    }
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
    page_html: str, scene: AnimationScene
) -> None:
    cs = _decoded_commands(page_html)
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
    page_html: str, scene: AnimationScene
) -> None:
    (animate,) = [c for c in _decoded_commands(page_html) if c["type"] == "set_animation"]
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


def test_the_manifest_and_the_page_name_the_trials(page_html: str, scene: AnimationScene) -> None:
    m = _manifest(page_html)
    assert m["labels"] == ["first </script>", "second"]
    assert m["duration"] == max(t.duration for t in scene.trials)
    assert m["camera"] == [0.9, 1.05, -1.9]
    assert m["target"] == pytest.approx([0.3, PEDESTAL_HEIGHT - 0.15, -0.2])
    assert "first <\\/script>" in page_html  # the label cannot end the script element
    assert "&middot; payload 1.5 kg" in page_html
    assert ' hidden=""' not in page_html  # two trials: the selector shows
    assert '<option value="1">second</option>' in page_html
    assert "<title>T</title>" in page_html


def test_one_trial_hides_the_selector_and_no_payload_says_none(scene: AnimationScene) -> None:
    from dataclasses import replace

    alone = animation_html(replace(scene, trials=scene.trials[:1], payload=0.0))
    assert ' hidden=""' in alone and "payload" not in alone.split("<script")[0]
