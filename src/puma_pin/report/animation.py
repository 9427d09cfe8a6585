"""See the arm move: a self-contained 3-D animation of simulation results (one HTML file).

:func:`animate` writes one HTML page that opens offline in any browser: the arm, drawn with the
shapes of :mod:`puma_pin.model.visuals`, follows each result's joint trajectory at real speed
(play, pause, scrub, slow motion), with the desired and the actual flange paths as lines and a
marker on the desired flange point; several results (repeated trials, or a non-adaptive run
beside an adaptive one) are offered in a choice of trial.

How: MeshCat's viewer (``meshcat``, the ``viz`` extra; Pinocchio's own visualiser uses it).
The page is what MeshCat's static export writes -- its viewer script inlined, then the scene as
MeshCat drawing commands, with the animation as a MeshCat animation clip -- built here without
MeshCat's server: ``Visualizer.static_html()`` asks a running ZeroMQ/websocket server for the
scene, which is a subprocess and two ports for what is a pure function of the data. The commands
are MeshCat's own (``meshcat.commands``, ``meshcat.geometry``, ``meshcat.animation``), packed as
its server packs them. A small control bar of ours drives MeshCat's animator (play, pause, time
slider, speed, trial). The page reads ``#t=0.25&trial=2`` from its address: paused at that time
(s) and trial (1-based), for stills.

The link poses are the library's forward kinematics
(:func:`~puma_pin.kinematics.forward.link_transforms`), the flange path its
:func:`~puma_pin.kinematics.forward.tool_pose`, so no Pinocchio is needed here; a test checks
that Pinocchio's visual model of the URDF puts every shape where this page does.

A result does not record its plant, so the arm's geometry and its payload are arguments
(``params``, ``payload``, ``payload_com``), as for :func:`~puma_pin.model.visuals.link_visuals`.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from .._checks import FloatArray
from .._io import write_text_atomic
from ..kinematics.forward import link_transforms
from ..model.parameters import AKB86, ArmParameters
from ..model.visuals import PEDESTAL_HEIGHT, Visual, link_visuals
from ..sim.simulate import SimulationResult

__all__ = [
    "VIZ_HINT",
    "AnimationScene",
    "AnimationTrial",
    "VizUnavailable",
    "animate",
    "animation_html",
    "animation_scene",
    "require_viz",
]

VIZ_HINT = "the animation needs meshcat: pip install 'puma_pin[viz]' (or: pip install meshcat)"
"""What to do when the ``viz`` extra is missing."""

DESIRED_COLOUR = 0x1B9E4B
ACTUAL_COLOUR = 0xD62728


class VizUnavailable(ImportError):
    """The ``viz`` extra (``meshcat``) is not installed; the message says how to install it."""


@dataclass(frozen=True)
class AnimationTrial:
    """What the page shows of one result (frame 0 of the arm, SI units).

    ============== =========== =====================================================
    field          shape       meaning
    ============== =========== =====================================================
    label          --          its name in the choice of trial
    t              (F,)        animation frame times, s (a subset of the result's)
    link_poses     (F, n, 4,4) ``T_0^i`` of every link at those times (the arm)
    target         (F, 3)      desired flange position at those times, m (the marker)
    flange         (N+1, 3)    actual flange path, ``tool_pose(q)`` at every step, m
    flange_desired (N+1, 3)    desired flange path, ``tool_pose(q_d)``, m
    ============== =========== =====================================================
    """

    label: str
    t: FloatArray
    link_poses: FloatArray
    target: FloatArray
    flange: FloatArray
    flange_desired: FloatArray

    @property
    def duration(self) -> float:
        return float(self.t[-1])


@dataclass(frozen=True)
class AnimationScene:
    """The data of a page: the trials, the shapes per link (index 0 the base), a title."""

    trials: tuple[AnimationTrial, ...]
    visuals: tuple[tuple[Visual, ...], ...]
    title: str
    payload: float = 0.0


def _flange_path(q: FloatArray, params: ArmParameters) -> FloatArray:
    """(N, 3) flange positions ``tool_pose(q_k)[:3, 3]`` in frame 0, m."""
    return np.array([link_transforms(qk, params)[-1][:3, 3] for qk in q])


def animation_scene(
    results: SimulationResult | Sequence[SimulationResult],
    labels: Sequence[str] | None = None,
    params: ArmParameters = AKB86,
    payload: float = 0.0,
    payload_com: Sequence[float] | None = None,
    fps: float = 100.0,
    title: str = "",
) -> AnimationScene:
    """The data :func:`animate` draws (no browser, no MeshCat needed).

    Parameters
    ----------
    results : SimulationResult or sequence of them
        One per trial; each brings its own time base.
    labels : sequence of str, optional
        Names in the choice of trial; default ``trial 1``, ``trial 2``, ...
    params : ArmParameters
        The arm drawn (lengths and offsets size the shapes; the kinematics place them).
    payload : float, kg
        A load drawn at the flange (the plant's; a result does not record it).
    payload_com : (3,) float, m, optional
        Where the load sits in the last link's frame (default the last link's centre of mass).
    fps : float, 1/s
        Animation frames per second of simulated time; the page interpolates between frames.
    title : str
        Shown in the page's corner and tab.

    >>> from puma_pin import AKB86, ComputedTorque, Gains, PinocchioDynamics, simulate, thesis_path
    >>> model = PinocchioDynamics(AKB86)
    >>> run = simulate(model, ComputedTorque(model, Gains.thesis()), thesis_path())
    >>> scene = animation_scene(run)
    >>> trial = scene.trials[0]
    >>> trial.t.shape, trial.link_poses.shape, trial.flange.shape  # 0.5 s at 100 frames/s
    ((51,), (51, 6, 4, 4), (501, 3))
    """
    runs = [results] if isinstance(results, SimulationResult) else list(results)
    if not runs or not all(isinstance(r, SimulationResult) for r in runs):
        raise TypeError("results must be a SimulationResult or a non-empty sequence of them")
    names = [f"trial {k}" for k in range(1, len(runs) + 1)] if labels is None else list(labels)
    if len(names) != len(runs):
        raise ValueError(f"labels has {len(names)} names for {len(runs)} results")
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0.0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    trials = []
    for run, label in zip(runs, names, strict=True):
        if run.q.shape[1] != params.n:
            raise ValueError(f"{label}: the result has {run.q.shape[1]} joints, the arm {params.n}")
        dt = float(run.t[1] - run.t[0]) if run.t.size > 1 else 1.0
        stride = max(1, round(1.0 / (fps * dt)))
        rows = np.unique(np.append(np.arange(0, run.t.size, stride), run.t.size - 1))
        flange_desired = _flange_path(run.q_d, params)
        trials.append(
            AnimationTrial(
                label=str(label),
                t=run.t[rows] - run.t[0],
                link_poses=np.array([link_transforms(run.q[k], params) for k in rows]),
                target=flange_desired[rows],
                flange=_flange_path(run.q, params),
                flange_desired=flange_desired,
            )
        )
    return AnimationScene(
        trials=tuple(trials),
        visuals=link_visuals(params, payload, payload_com),
        title=title or params.name,
        payload=float(payload),
    )


def require_viz() -> tuple[Any, Any]:
    """The ``meshcat`` and ``umsgpack`` modules, or :class:`VizUnavailable` saying what to do."""
    try:
        import meshcat
        import meshcat.animation
        import meshcat.commands
        import meshcat.geometry
        import meshcat.path
        import umsgpack
    except ImportError as exc:
        raise VizUnavailable(VIZ_HINT) from exc
    return meshcat, umsgpack


def _hex(rgba: tuple[float, float, float, float]) -> int:
    r, g, b = (round(255 * c) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
"""Rx(+90 deg): MeshCat's (three.js's) cylinders lie along their y axis, URDF's along z."""


def _commands(scene: AnimationScene, mc: Any) -> list[Any]:
    """MeshCat drawing commands: the scene, then one animation clip per animated node."""
    g, cmd, anim = mc.geometry, mc.commands, mc.animation
    path = mc.path.Path
    root = ("meshcat", "puma")
    lift, slab = np.eye(4), np.eye(4)
    lift[2, 3] = PEDESTAL_HEIGHT  # frame 0 at the shoulder, the pedestal on the floor
    slab[2, 3] = -0.005
    out: list[Any] = [
        # A floor slab instead of MeshCat's grid and axes (thin lines vanish in software GL).
        cmd.SetProperty("visible", False, path(("Axes",))),
        cmd.SetProperty("visible", False, path(("Grid",))),
        cmd.SetObject(
            g.Box([2.4, 2.4, 0.01]), g.MeshLambertMaterial(color=0xC8CCD2), path(("floor",))
        ),
        cmd.SetTransform(slab, path(("floor",))),
        cmd.SetTransform(lift, path(root)),
    ]

    def shapes(at: tuple[str, ...], visuals: Sequence[Visual]) -> None:
        for v in visuals:
            if v.kind == "box":
                geometry, pose = g.Box(list(v.size)), v.pose
            elif v.kind == "cylinder":
                geometry, pose = g.Cylinder(v.size[1], v.size[0]), v.pose @ _Y_TO_Z
            else:
                geometry, pose = g.Sphere(v.size[0]), v.pose
            material = g.MeshLambertMaterial(color=_hex(v.rgba), reflectivity=0.3)
            out.append(cmd.SetObject(geometry, material, path((*at, v.name))))
            out.append(cmd.SetTransform(pose, path((*at, v.name))))

    shapes((*root, "base"), scene.visuals[0])
    clips: dict[Any, Any] = {}

    def track(at: tuple[str, ...], t: FloatArray, poses: FloatArray) -> None:
        """Position and quaternion keys (times in s: the clip runs at 1 frame per second)."""
        quat = Rotation.from_matrix(poses[:, :3, :3]).as_quat()  # x, y, z, w as three.js
        frames = t.tolist()
        clips[path(at)] = anim.AnimationClip(
            tracks={
                "position": anim.AnimationTrack(
                    "position", "vector3", frames, poses[:, :3, 3].tolist()
                ),
                "quaternion": anim.AnimationTrack(
                    "quaternion", "quaternion", frames, quat.tolist()
                ),
            },
            fps=1,
        )

    for k, trial in enumerate(scene.trials):
        node = (*root, f"trial{k}")
        if k > 0:
            out.append(cmd.SetProperty("visible", False, path(node)))
        for i in range(1, trial.link_poses.shape[1] + 1):
            shapes((*node, f"link{i}"), scene.visuals[i])
            track((*node, f"link{i}"), trial.t, trial.link_poses[:, i - 1])
        for name, points, colour in (
            ("desired", trial.flange_desired, DESIRED_COLOUR),
            ("actual", trial.flange, ACTUAL_COLOUR),
        ):
            line = g.Line(g.PointsGeometry(points.T), g.LineBasicMaterial(color=colour))
            out.append(cmd.SetObject(line, path=path((*node, name))))
        marker = g.Sphere(0.012)
        out.append(
            cmd.SetObject(
                marker, g.MeshLambertMaterial(color=DESIRED_COLOUR), path((*node, "target"))
            )
        )
        target = np.tile(np.eye(4), (trial.target.shape[0], 1, 1))
        target[:, :3, 3] = trial.target
        track((*node, "target"), trial.t, target)
    out.append(cmd.SetAnimation(anim.Animation(clips), play=True, repetitions=math.inf))
    return out


# The view, in three.js's y-up coordinates (frame-0 x, z, -y: MeshCat turns its scene so), from
# the floor: the camera on the arm's side (+y0), a little in front (+x0), 1.05 m up, aimed just
# below the shoulder, so the thesis path's sweep is seen nearly face on.
_CAMERA = (0.9, 1.05, -1.9)
_TARGET = (0.3, PEDESTAL_HEIGHT - 0.15, -0.2)

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; font: 13px system-ui, sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#puma-bar {{ position: fixed; left: 0; right: 0; bottom: 0; display: flex; gap: 10px;
  align-items: center; padding: 6px 10px; background: rgba(255, 255, 255, 0.85); }}
#puma-time {{ flex: 1; }}
#puma-title {{ position: fixed; left: 10px; top: 8px; color: #fff; text-shadow: 0 0 3px #000; }}
.swatch {{ display: inline-block; width: 14px; height: 3px; vertical-align: middle; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="puma-title">{title}{payload}</div>
<div id="puma-bar">
  <button id="puma-play" type="button">pause</button>
  <input id="puma-time" type="range" min="0" max="{duration}" step="0.001" value="0">
  <span id="puma-clock">0.000 s</span>
  <label>speed <select id="puma-speed">
    <option value="1">1x</option><option value="0.5">0.5x</option>
    <option value="0.25">0.25x</option><option value="0.1">0.1x</option></select></label>
  <label{trial_hidden}>trial <select id="puma-trial">{options}</select></label>
  <span><span class="swatch" style="background:#{desired:06x}"></span> desired
    <span class="swatch" style="background:#{actual:06x}"></span> actual flange</span>
</div>
<script id="puma-pin-scene" type="application/json">{manifest}</script>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  function bytes(b64) {{
    return Uint8Array.from(atob(b64), function (c) {{ return c.charCodeAt(0); }});
  }}
  var scene = JSON.parse(document.getElementById("puma-pin-scene").textContent);
  scene.commands.forEach(function (c) {{ viewer.handle_command_bytearray(bytes(c)); }});
  viewer.set_property(["Cameras", "default", "rotated", "<object>"], "position", scene.camera);
  viewer.controls.target.set(scene.target[0], scene.target[1], scene.target[2]);
  viewer.controls.update();
  var animator = viewer.animator, play = document.getElementById("puma-play");
  var slider = document.getElementById("puma-time"), clock = document.getElementById("puma-clock");
  var trial = document.getElementById("puma-trial");
  function show(t) {{ slider.value = t; clock.textContent = t.toFixed(3) + " s"; }}
  function setPlaying(on) {{
    if (on) {{ animator.play(); }} else {{ animator.pause(); }}
    play.textContent = on ? "pause" : "play";
  }}
  function seek(t) {{ setPlaying(false); animator.seek(t); animator.display_progress(t); show(t); }}
  function showTrial(k) {{
    trial.value = String(k);
    for (var j = 0; j < scene.labels.length; j++) {{
      viewer.set_property(["meshcat", "puma", "trial" + j], "visible", j === k);
    }}
    viewer.set_dirty();
  }}
  play.onclick = function () {{ setPlaying(!animator.playing); }};
  slider.oninput = function () {{ seek(parseFloat(slider.value)); }};
  trial.onchange = function () {{ showTrial(parseInt(trial.value, 10)); }};
  document.getElementById("puma-speed").onchange = function (e) {{
    animator.mixer.timeScale = parseFloat(e.target.value);
  }};
  (function tick() {{
    if (animator.playing) {{ show(animator.time); }}
    requestAnimationFrame(tick);
  }})();
  var query = new URLSearchParams(location.hash.slice(1));
  if (query.has("trial")) {{ showTrial(parseInt(query.get("trial"), 10) - 1); }}
  if (query.has("t")) {{ seek(parseFloat(query.get("t"))); }}
  window.pumaPin = {{ seek: seek, showTrial: showTrial, play: setPlaying, viewer: viewer,
    time: function () {{ return animator.time; }}, ready: true }};
}})();
</script>
</body>
</html>
"""


def animation_html(scene: AnimationScene) -> str:
    """The page of a scene: MeshCat's viewer inlined, the scene as its commands, our controls.

    Raises
    ------
    VizUnavailable
        Without ``meshcat`` (the ``viz`` extra).
    """
    mc, umsgpack = require_viz()
    viewer_js = (Path(mc.__file__).parent / "viewer" / "dist" / "main.min.js").read_text(
        encoding="utf-8"
    )
    commands = [
        base64.b64encode(umsgpack.packb(c.lower())).decode("ascii") for c in _commands(scene, mc)
    ]
    manifest = {
        "labels": [t.label for t in scene.trials],
        "duration": max(t.duration for t in scene.trials),
        "camera": list(_CAMERA),
        "target": list(_TARGET),
        "commands": commands,
    }
    options = "".join(
        f'<option value="{k}">{html.escape(t.label)}</option>' for k, t in enumerate(scene.trials)
    )
    return _PAGE.format(
        title=html.escape(scene.title),
        payload=f" &middot; payload {scene.payload:g} kg" if scene.payload > 0.0 else "",
        duration=manifest["duration"],
        trial_hidden=' hidden=""' if len(scene.trials) == 1 else "",
        options=options,
        desired=DESIRED_COLOUR,
        actual=ACTUAL_COLOUR,
        manifest=json.dumps(manifest).replace("</", "<\\/"),
        viewer_js=viewer_js,
    )


def animate(
    results: SimulationResult | Sequence[SimulationResult],
    path: str | Path,
    labels: Sequence[str] | None = None,
    params: ArmParameters = AKB86,
    payload: float = 0.0,
    payload_com: Sequence[float] | None = None,
    fps: float = 100.0,
    title: str = "",
) -> Path:
    """Write a self-contained HTML animation of ``results`` to ``path`` (atomically).

    The page needs no network: MeshCat's viewer (about 0.85 MB) is inside it. The desired and
    the actual flange paths are drawn, a slider and a choice of trial let the reader scrub.

    Parameters
    ----------
    results : SimulationResult or sequence of them
        One per trial; each brings its own time base.
    path : str or pathlib.Path
        The ``.html`` file to write.
    labels : sequence of str, optional
        Names in the choice of trial; default ``trial 1``, ``trial 2``, ...
    params : ArmParameters
        The arm drawn (lengths and offsets size the shapes; the kinematics place them).
    payload : float, kg
        A load drawn at the flange (the plant's; a result does not record it).
    payload_com : (3,) float, m, optional
        Where the load sits in the last link's frame (default the last link's centre of mass).
    fps : float, 1/s
        Animation frames per second of simulated time; the page interpolates between frames.
    title : str
        Shown in the page's corner and tab.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    VizUnavailable
        Without ``meshcat`` (the ``viz`` extra); its message says how to install it.
    """
    scene = animation_scene(results, labels, params, payload, payload_com, fps, title)
    target = Path(path)
    write_text_atomic(target, animation_html(scene))
    return target
