"""The Meshcat viewer: scene contents, tension drawing, traces, static export, browser.

Two ways agree throughout: link placements in the scene (Pinocchio) against yourdfpy's
forward kinematics of the same URDF; tendon geometry against the coupling matrix's
signs; tensions from the plant state against the CasADi plant outputs; the offline
scene against the one a real Meshcat server holds; and, in headless Chromium (Debian's
/usr/bin/chromium), the three.js scene graph the page built against Pinocchio.
"""

from __future__ import annotations

import argparse
import base64
import io
import re
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
import yourdfpy
from PIL import Image

from wristdyn.exceptions import SpecError, TraceError, WristdynError
from wristdyn.model import load_rig
from wristdyn.plant import Plant
from wristdyn.rigs import get_rig
from wristdyn.trace import Trace
from wristdyn.view_cli import add_parser
from wristdyn.viewer import ROOT, RigViewer, TensionStyle, segments
from wristdyn.viewer import page as page_mod
from wristdyn.viewer.browser import HeadlessChromium, chromium_path
from wristdyn.viewer.playback import joint_angles, tendon_tensions

RIGS = ("tendon_rig_1dof", "spherical_wrist_3dof")
needs_chromium = pytest.mark.skipif(
    chromium_path() is None, reason="no /usr/bin/chromium (install Debian's chromium package)"
)


@pytest.fixture(scope="module", params=RIGS)
def viewer(request: pytest.FixtureRequest) -> RigViewer:
    """An offline viewer of each rig (no server)."""
    return RigViewer(request.param, mode="offline")


def _urdf_links(path: Path) -> dict[str, int]:
    """link name → number of <visual> elements, read straight from the URDF XML."""
    root = ET.parse(path).getroot()
    return {lk.get("name", ""): len(lk.findall("visual")) for lk in root.findall("link")}


def _transform(viewer: RigViewer, path: str) -> np.ndarray:
    cmd = viewer.scene.decoded(path)["transform"]
    assert cmd is not None, f"no transform at {path}"
    return np.array(cmd["matrix"], dtype=float).reshape(4, 4).T


def _props(viewer: RigViewer, path: str) -> dict[str, object]:
    out: dict[str, object] = {}
    for p in viewer.scene.decoded(path)["properties"]:
        out[p["property"]] = p["value"]
    return out


def _wrist_trace(seconds: float, rate: float = 100.0, seed: int = 0) -> Trace:
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate) + 1) / rate
    amp = rng.uniform(0.2, 0.6, 3)
    q = np.column_stack([amp[k] * np.sin((k + 1) * t) for k in range(3)])
    tension = np.column_stack([np.maximum(0.0, 4.0 * np.sin(2 * t + k)) for k in range(6)])
    return Trace(
        time=t,
        channels={"q": q, "tension": tension},
        units={"q": "rad", "tension": "N"},
        source="test: sinusoids",
    )


# ---- scene contents ---------------------------------------------------------------------


def test_scene_holds_a_node_per_link_joint_and_tendon(viewer: RigViewer) -> None:
    links = _urdf_links(viewer.rig.urdf_path)
    assert set(viewer.scene.children(f"{ROOT}/links")) == set(links)
    for name, n_visuals in links.items():
        assert len(viewer.scene.children(f"{ROOT}/links/{name}")) == n_visuals
        for child in viewer.scene.children(f"{ROOT}/links/{name}"):
            obj = viewer.scene.decoded(f"{ROOT}/links/{name}/{child}")["object"]
            assert obj is not None and obj["object"]["object"]["type"] == "Mesh"
    tendons = get_rig(viewer.rig.name).drive_train().coupling.tendon_names
    assert viewer.scene.children(f"{ROOT}/tendons") == tuple(tendons)
    assert viewer.scene.children(f"{ROOT}/motor_pulleys") == tuple(tendons)
    for t in tendons:
        assert set(viewer.scene.children(f"{ROOT}/tendons/{t}")) == {"taut", "slack"}
    assert viewer.scene.children(f"{ROOT}/joint_axes") == viewer.rig.joint_names
    has_xyz = viewer.scene.node(f"{ROOT}/axis_xyz") is not None
    assert has_xyz == (viewer.rig.kind == "spherical")


def test_link_placements_agree_with_yourdfpy(viewer: RigViewer) -> None:
    """Pinocchio's frames sent to the scene vs yourdfpy's forward kinematics, 1e-9 m."""
    robot = yourdfpy.URDF.load(str(viewer.rig.urdf_path), load_meshes=False)
    base = robot.base_link
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(viewer.rig.lower, viewer.rig.upper)
        viewer.show_pose(q)
        robot.update_cfg(dict(zip(viewer.rig.joint_names, q, strict=True)))
        for link in viewer.link_names:
            expected = robot.get_transform(frame_to=link, frame_from=base)
            np.testing.assert_allclose(
                _transform(viewer, f"{ROOT}/links/{link}"), expected, atol=1e-9
            )


def test_axis_xyz_lies_on_every_joint_axis() -> None:
    """The marked AXIS_xyz is on each joint axis (distance < 1e-9 m) in random poses."""
    v = RigViewer("spherical_wrist_3dof", mode="offline")
    assert v.axis_xyz is not None
    np.testing.assert_allclose(_transform(v, f"{ROOT}/axis_xyz")[:3, 3], v.axis_xyz, atol=0)
    urdf_axes = {
        j.get("name"): np.array([float(x) for x in j.find("axis").get("xyz").split()])
        for j in ET.parse(v.rig.urdf_path).getroot().findall("joint")
        if j.find("axis") is not None
    }
    rng = np.random.default_rng(5)
    for _ in range(4):
        q = rng.uniform(v.rig.lower, v.rig.upper)
        v.show_pose(q)
        for j in v.rig.joint_names:
            M = _transform(v, f"{ROOT}/joint_axes/{j}")
            axis = M[:3, :3] @ urdf_axes[j]
            d = v.axis_xyz - M[:3, 3]
            assert np.linalg.norm(d - np.dot(d, axis) * axis) < 1e-9


def test_tendons_leave_their_joint_pulleys_on_the_winding_side(viewer: RigViewer) -> None:
    """Each tendon ends on its pulley's rim, tangent to it, and turning its joint by +δ
    (end point carried by the pulley, motor fixed) changes its free length with the sign
    of R[t, j] and at most |R[t, j]| δ."""
    rig, paths = viewer.rig, viewer.paths
    cm = viewer.drive.coupling if viewer.drive is not None else None
    assert cm is not None and paths
    rng = np.random.default_rng(11)
    delta = 1e-6
    for _ in range(3):
        q = rng.uniform(rig.lower + 0.1, rig.upper - 0.1)
        starts, ends = segments(rig, paths, q)
        data = rig.data()
        pin.framesForwardKinematics(rig.model, data, q)
        for k, p in enumerate(paths):
            oMf = data.oMf[rig.model.getFrameId(p.joint_pulley.link)]
            c = oMf.act(np.array(p.joint_pulley.center))
            a = np.asarray(oMf.rotation) @ np.array(p.joint_pulley.axis)
            r = ends[k] - c
            assert abs(np.dot(r, a)) < 1e-12  # in the pulley plane
            assert abs(np.linalg.norm(r) - p.joint_pulley.radius) < 1e-12  # on the rim
            u = starts[k] - ends[k]
            u_plane = u - np.dot(u, a) * a
            assert abs(np.dot(r, u_plane)) < 1e-9 * np.linalg.norm(u_plane)  # tangent
            j = cm.joint_index(p.joint)
            q2 = q.copy()
            q2[j] += delta
            data2 = rig.data()
            pin.framesForwardKinematics(rig.model, data2, q2)
            anchor = data2.oMf[rig.model.getFrameId(p.joint_pulley.link)].act(oMf.actInv(ends[k]))
            change = (np.linalg.norm(starts[k] - anchor) - np.linalg.norm(u)) / delta
            R_tj = cm.R[k, j]
            assert np.sign(change) == np.sign(R_tj), (p.name, change, R_tj)
            assert abs(change) <= abs(R_tj) * (1 + 1e-4)


# ---- tension drawing --------------------------------------------------------------------


def test_colour_and_width_are_monotonic_in_tension() -> None:
    style = TensionStyle()
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(0.0, 20.0, 200))
    t_max = 12.0
    col = style.colour(t, t_max)
    w = style.width(t, t_max)
    dist = np.linalg.norm(col - np.asarray(style.zero_colour), axis=1)
    assert np.all(np.diff(dist) >= 0) and np.all(np.diff(w) >= 0)
    assert np.all(np.diff(col[:, 0] - col[:, 1]) >= 0)  # redder as T grows
    np.testing.assert_allclose(style.colour(0.0, t_max), style.zero_colour, atol=0)
    np.testing.assert_allclose(style.colour(t_max, t_max), style.max_colour, atol=1e-15)
    assert (
        style.width(0.0, t_max) == style.width_min and style.width(50.0, t_max) == style.width_max
    )
    assert bool(style.is_slack(0.0)) and not bool(style.is_slack(1e-3))


def test_scene_draws_tension_and_slack() -> None:
    """In the recorded scene: rod width (scale of the tendon node) grows with tension,
    colour follows the map, and a zero-tension tendon shows its dashed line only."""
    v = RigViewer("spherical_wrist_3dof", mode="offline", style=TensionStyle(t_max=10.0))
    tension = np.array([0.0, 1.0, 3.0, 5.0, 8.0, 0.0])
    v.show_pose([0.1, 0.2, -0.3], tension=tension)
    widths = []
    for k, name in enumerate(v.tendon_names):
        base = f"{ROOT}/tendons/{name}"
        M = _transform(v, base)
        widths.append(np.linalg.norm(M[:3, 1]))
        taut, slack = _props(v, f"{base}/taut"), _props(v, f"{base}/slack")
        assert taut["visible"] is bool(tension[k] > 0)
        assert slack["visible"] is bool(tension[k] == 0)
        np.testing.assert_allclose(taut["color"][:3], v.style.colour(tension[k], 10.0), atol=1e-12)
    order = np.argsort(tension, kind="stable")
    assert np.all(np.diff(np.array(widths)[order]) >= -1e-15)  # rounding of the norm
    assert widths[4] > widths[1]


def test_tensions_from_plant_state_match_the_plant_outputs() -> None:
    """Viewer tensions from θ_m, v, ω_m channels vs Plant.outputs() (CasADi), 1e-9 N."""
    rig = load_rig("spherical_wrist_3dof")
    drive = get_rig(rig.name).drive_train()
    plant = Plant(rig, drive)
    rng = np.random.default_rng(7)
    n_s = 40
    x0 = plant.initial_state(np.zeros(3))
    xs = np.tile(x0, (n_s, 1))
    xs[:, :3] = rng.uniform(-0.5, 0.5, (n_s, 3))
    xs[:, 3:6] = rng.uniform(-1, 1, (n_s, 3))
    xs[:, 6:12] = (xs[:, :3] @ drive.coupling.R.T) / drive.r_m + rng.uniform(-0.05, 0.05, (n_s, 6))
    xs[:, 12:18] = rng.uniform(-2, 2, (n_s, 6))
    chans = {name: xs[:, i] for i, name in enumerate(plant.state_names)}
    units = dict(zip(plant.state_names, plant.state_units, strict=True))
    trace = Trace(time=np.arange(n_s) * 0.01, channels=chans, units=units, source="test")
    q = joint_angles(trace, rig.joint_names)
    got = tendon_tensions(trace, drive, q)
    assert got.origin == "plant state"
    g = plant.outputs()
    p = plant.parameters().array
    expected = np.array([np.asarray(g(x, np.zeros(6), p)[0]).ravel() for x in xs])
    assert (expected == 0).any() and (expected > 0).any()  # both slack and taut samples
    np.testing.assert_allclose(got.tension, expected, atol=1e-9, rtol=0)


# ---- traces: bad input ------------------------------------------------------------------


def test_trace_with_wrong_joint_count_or_names_is_refused() -> None:
    v = RigViewer("spherical_wrist_3dof", mode="offline")
    before = list(v.scene.packed_commands())
    t = np.linspace(0, 1, 11)
    two = Trace(time=t, channels={"q": np.zeros((11, 2))}, units={"q": "rad"}, source="t")
    with pytest.raises(TraceError, match=r"2 column\(s\).*3 joints \(Y, Z, X\)"):
        v.play(two)
    named = Trace(
        time=t,
        channels={"q.Y": t, "q.Z": t, "q.W": t},
        units={"q.Y": "rad", "q.Z": "rad", "q.W": "rad"},
        source="t",
    )
    with pytest.raises(TraceError, match=r"unknown: W.*missing: X"):
        v.play(named)
    tens = Trace(
        time=t,
        channels={"q": np.zeros((11, 3)), "tension": np.zeros((11, 4))},
        units={"q": "rad", "tension": "N"},
        source="t",
    )
    with pytest.raises(TraceError, match=r"4 column\(s\).*6 tendons"):
        v.play(tens)
    with pytest.raises(SpecError, match="2 joint angle"):
        v.show_pose([0.0, 0.1])
    assert list(v.scene.packed_commands()) == before  # scene untouched
    assert v.playback is None


def test_too_long_trace_is_refused_for_static_export(tmp_path: Path) -> None:
    v = RigViewer("spherical_wrist_3dof", mode="offline")
    trace = _wrist_trace(seconds=20.0)
    out = tmp_path / "long.html"
    n_obj = len(v.animated_objects())
    refused = rf"601 frames × {n_obj} animated objects.*limit of 1\.0 MB"
    with pytest.raises(TraceError, match=refused):
        v.play(trace, fps=30, max_bytes=1_000_000)
    assert v.playback is None
    v.play(trace, fps=30)
    with pytest.raises(TraceError, match=rf"601 frames × {n_obj} animated objects"):
        v.save_html(out, max_bytes=1_000_000)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_size_estimate_matches_the_written_page(tmp_path: Path) -> None:
    """estimate_html_bytes (frames × objects × key sizes) vs the page written, within 3 %."""
    v = RigViewer("spherical_wrist_3dof", mode="offline")
    v.play(_wrist_trace(seconds=20.0), fps=30)
    size = v.save_html(tmp_path / "w.html").stat().st_size
    est = v.estimate_html_bytes()
    assert abs(est - size) < 0.03 * size
    assert size > 2 * page_mod.script_size()  # the animation is in it


# ---- static export ----------------------------------------------------------------------


def test_static_page_is_self_contained(tmp_path: Path) -> None:
    v = RigViewer("spherical_wrist_3dof", mode="offline")
    v.play(_wrist_trace(seconds=2.0), fps=20)
    text = v.save_html(tmp_path / "w.html").read_text(encoding="utf-8")
    assert not re.search(r"<(script|img|link|iframe)[^>]+(src|href)\s*=", text, re.I)
    urls = set(re.findall(r"https?://[^\s\"'`)<>]+", text))
    assert urls <= {"http://www.w3.org/1999/xhtml"}  # an XML namespace name, not a load
    assert "viewer.connect" not in text  # no websocket back to a server
    assert "fetch(" not in text.split("wristdynCommands", 1)[1]
    embedded = re.findall(r'^"([A-Za-z0-9+/=]+)",$', text, re.M)
    assert [base64.b64decode(e) for e in embedded] == list(v.scene.packed_commands())
    cmds = [umsgpack.unpackb(base64.b64decode(e)) for e in embedded]
    kinds = [c["type"] for c in cmds]
    assert kinds.count("set_animation") == 1
    # replayed after every command on the rig, so its tracks find their nodes
    last_rig = max(i for i, c in enumerate(cmds) if c["path"].startswith(ROOT + "/"))
    assert kinds.index("set_animation") > last_rig


def test_static_page_is_written_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    v = RigViewer("tendon_rig_1dof", mode="offline")
    out = tmp_path / "rig.html"
    out.write_text("old page", encoding="utf-8")
    real = page_mod.page_chunks

    def failing(title: str, commands: object) -> object:
        gen = real(title, commands)  # type: ignore[arg-type]
        yield next(gen)
        yield next(gen)
        raise OSError("disk full")

    monkeypatch.setattr(page_mod, "page_chunks", failing)
    with pytest.raises(OSError, match="disk full"):
        v.save_html(out)
    assert out.read_text(encoding="utf-8") == "old page"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.html"]
    monkeypatch.setattr(page_mod, "page_chunks", real)
    v.save_html(out)
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.html"]


def test_cli_writes_the_page_and_refuses_an_oversized_one(tmp_path: Path) -> None:
    trace_file = _wrist_trace(seconds=3.0).save(tmp_path / "trace.parquet")
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "view.html"
    args = parser.parse_args(
        [
            "view",
            "spherical_wrist_3dof",
            "--trace",
            str(trace_file),
            "--html",
            str(out),
            "--offline",
        ]
    )
    assert args.func(args) == 0 and out.stat().st_size > page_mod.script_size()
    big = tmp_path / "big.html"
    args = parser.parse_args(
        ["view", "spherical_wrist_3dof", "--trace", str(trace_file), "--html", str(big),
         "--offline", "--fps", "200", "--max-mb", "1"]
    )  # fmt: skip
    with pytest.raises(WristdynError, match=r"601 frames × 12 animated objects"):
        args.func(args)
    assert not big.exists()


# ---- a real Meshcat server and a real browser -------------------------------------------


@pytest.fixture(scope="module")
def chrome() -> HeadlessChromium:
    if chromium_path() is None:
        pytest.skip("no /usr/bin/chromium (install Debian's chromium package)")
    with HeadlessChromium(width=800, height=600) as c:
        yield c


_JS_TREE = """(function () {
  var out = {};
  function walk(node, path) {
    for (var k in node.children) {
      var c = node.children[k];
      var p = path + '/' + k;
      out[p] = c.object.type;
      walk(c, p);
    }
  }
  walk(viewer.scene_tree, '');
  return out;
})()"""

_JS_STATE = """(function () {
  viewer.scene.updateMatrixWorld(true);
  var w = viewer.scene_tree.children.meshcat.children.wristdyn;
  var inv = w.object.matrixWorld.clone().invert();
  function rel(n) { return inv.clone().multiply(n.object.matrixWorld).elements; }
  var out = {links: {}, tendons: {}};
  for (var k in w.children.links.children) { out.links[k] = rel(w.children.links.children[k]); }
  for (var k in w.children.tendons.children) {
    var t = w.children.tendons.children[k];
    out.tendons[k] = {m: rel(t), taut: t.children.taut.object.visible,
      slack: t.children.slack.object.visible,
      colour: t.children.taut.children['<object>'].object.material.color.toArray()};
  }
  return out;
})()"""


def _js_matrix(elements: list[float]) -> np.ndarray:
    return np.array(elements, dtype=float).reshape(4, 4).T


def _png(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=float)


@needs_chromium
def test_live_server_scene_in_headless_chromium(chrome: HeadlessChromium) -> None:
    """A real Meshcat server and Chromium: the page's three.js scene holds every link,
    tendon and axis; link placements equal Pinocchio's (1e-6 m); two poses give two
    different, non-blank screenshots; the server's static_html() embeds exactly the
    offline scene's commands."""
    v = RigViewer("spherical_wrist_3dof", mode="live")
    try:
        assert v.url is not None and v.url.startswith("http://127.0.0.1:")
        server_cmds = re.findall(r"base64,([A-Za-z0-9+/=]+)\"", v.static_html())
        assert [base64.b64decode(c) for c in server_cmds] == list(v.scene.packed_commands())

        chrome.navigate(v.url)
        chrome.wait_until(
            "typeof viewer !== 'undefined' && viewer.scene_tree.children.meshcat !== undefined"
            " && viewer.scene_tree.children.meshcat.children.wristdyn !== undefined"
            " && Object.keys(viewer.scene_tree.children.meshcat.children.wristdyn"
            ".children.tendons.children).length == 6"
        )
        tree = chrome.evaluate(_JS_TREE)
        for link in v.link_names:
            assert tree[f"{ROOT}/links/{link}"] == "Group"
        for path in v.scene.paths():
            if v.scene.node(path).object is not None:
                assert tree.get(f"{path}/<object>") in ("Mesh", "LineSegments"), path
        for t in v.tendon_names:
            assert tree[f"{ROOT}/tendons/{t}/taut/<object>"] == "Mesh"

        def shot_at(q: list[float]) -> np.ndarray:
            v.show_pose(q)
            data = v.rig.data()
            pin.framesForwardKinematics(v.rig.model, data, np.array(q))
            hand = data.oMf[v.rig.model.getFrameId("hand")].homogeneous
            deadline = time.monotonic() + 10
            while True:  # until the browser has applied the pose
                got = _js_matrix(chrome.evaluate(_JS_STATE)["links"]["hand"])
                if np.abs(got - hand).max() < 1e-6 or time.monotonic() > deadline:
                    break
                time.sleep(0.05)
            np.testing.assert_allclose(got, hand, atol=1e-6)
            time.sleep(0.3)
            return _png(chrome.screenshot())

        a = shot_at([0.0, 0.0, 0.0])
        b = shot_at([0.9, 0.6, -0.8])
        v.scene.set_property(ROOT, "visible", False)
        time.sleep(0.4)
        empty = _png(chrome.screenshot())
        v.scene.set_property(ROOT, "visible", True)
        for img in (a, b):
            drawn = np.abs(img - empty).sum(axis=2) > 30
            assert drawn.mean() > 0.05  # the rig covers > 5 % of the view
        changed = np.abs(a - b).sum(axis=2) > 30
        assert changed.mean() > 0.005  # the pose moved > 0.5 % of the pixels
    finally:
        v.close()


@needs_chromium
def test_static_animation_in_headless_chromium(chrome: HeadlessChromium, tmp_path: Path) -> None:
    """The static page loads from a file with no other request; seeking its animation to
    frame k gives Pinocchio's link placements (1e-6 m), the tendon placements, colours
    and slack of frame k."""
    v = RigViewer("spherical_wrist_3dof", mode="offline")
    trace = _wrist_trace(seconds=3.0)
    pb = v.play(trace, fps=10)
    page = v.save_html(tmp_path / "anim.html")
    chrome.navigate(page.as_uri())
    chrome.wait_until("window.wristdynLoaded === true")
    urls = chrome.requested_urls()
    assert urls and all(u.startswith(("file:", "data:")) for u in urls), urls
    q = joint_angles(trace, v.rig.joint_names)
    T = trace["tension"]
    seen_slack = seen_taut = False
    for k in (3, 17, 26):
        tk = k / pb.fps
        chrome.evaluate(f"viewer.animator.pause(); viewer.animator.seek({tk + 1e-6}); true")
        got = chrome.evaluate(_JS_STATE)
        qk = np.array([np.interp(tk, trace.time, q[:, j]) for j in range(3)])
        Tk = np.array([np.interp(tk, trace.time, T[:, j]) for j in range(6)])
        state = v.pose_state(qk, Tk, pb.t_max)
        data = v.rig.data()
        pin.framesForwardKinematics(v.rig.model, data, qk)
        for link in ("turntable", "cross_block", "hand"):
            expected = data.oMf[v.rig.model.getFrameId(link)].homogeneous
            np.testing.assert_allclose(_js_matrix(got["links"][link]), expected, atol=1e-6)
        for i, name in enumerate(v.tendon_names):
            g = got["tendons"][name]
            np.testing.assert_allclose(_js_matrix(g["m"]), state.tendons[name], atol=1e-5)
            assert g["slack"] is bool(state.slack[i]) and g["taut"] is not bool(state.slack[i])
            if not state.slack[i]:
                np.testing.assert_allclose(g["colour"], state.colour[i], atol=1e-6)
            seen_slack |= bool(state.slack[i])
            seen_taut |= not bool(state.slack[i])
    assert seen_slack and seen_taut


@needs_chromium
def test_cli_png_screenshot(tmp_path: Path) -> None:
    """``wristdyn view RIG --pose ... --png FILE`` writes a non-blank picture of the rig."""
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "rig1.png"
    args = parser.parse_args(
        ["view", "tendon_rig_1dof", "--pose", "30", "--png", str(out), "--offline"]
    )
    assert args.func(args) == 0
    img = _png(out.read_bytes())
    assert img.shape == (750, 1000, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 200  # shaded solids, not a flat page
