"""Animation of a scene for Meshcat (:mod:`meshcat.animation`), and its size.

Each animated node gets one clip of keyframe tracks, one key per display frame (key
times are frame numbers; a clip's ``fps`` turns them into seconds, so the playback
speed is a factor on it). A track is named ``.<property>`` for the node itself or
``<child>.<property>`` / ``<uuid>.material.color`` for a descendant found by name or by
its object's uuid (three.js ``PropertyBinding``).

The size of a static page grows with frames × animated objects; :func:`animation_bytes`
estimates it from the msgpack size of one key of each track type, before anything is
built, so a page that would be too large is refused up front.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import umsgpack
from meshcat.animation import Animation, AnimationClip, AnimationTrack
from meshcat.path import Path as MeshcatPath

from wristdyn.viewer.scene import split

#: a representative key of each three.js track type (frame number, value)
_SAMPLE = {
    "vector3": [0.123456789, -0.123456789, 0.5],
    "quaternion": [0.123456789, -0.123456789, 0.5, 0.7],
    "color": [0.62, 0.3, 0.1],
    "bool": True,
}
#: bytes of one packed key per track type (a 3-byte frame number, float64 values) [B]
KEY_BYTES = {k: len(umsgpack.packb({"time": 40000, "value": v})) for k, v in _SAMPLE.items()}
#: packed bytes of a track's name, type and key-list header; of a clip's path and fps [B]
TRACK_OVERHEAD = 48
CLIP_OVERHEAD = 80


class NamedTrack(AnimationTrack):
    """A track whose three.js name is given whole (``"taut.visible"``,
    ``"<uuid>.material.color"``) instead of Meshcat's ``"." + property``."""

    def lower(self) -> dict[str, object]:
        """The track as three.js JSON: name, type and keys."""
        out = super().lower()
        out["name"] = str(self.name)
        return out


@dataclass(frozen=True)
class ObjectTracks:
    """The tracks of one animated node: its path and the type of each track."""

    path: str
    types: tuple[str, ...]


def animation_bytes(n_frames: int, objects: Sequence[ObjectTracks]) -> int:
    """Estimated base64 bytes of the set_animation command [B].

    n_frames: number of display frames; objects: the animated nodes and their tracks
    Estimate: 4/3 · Σ_objects (CLIP_OVERHEAD + Σ_tracks (TRACK_OVERHEAD + n_frames ·
    KEY_BYTES[type])).
    """
    raw = 0
    for obj in objects:
        raw += CLIP_OVERHEAD + len(obj.path)
        raw += sum(TRACK_OVERHEAD + n_frames * KEY_BYTES[t] for t in obj.types)
    return (4 * raw) // 3


def new_animation(fps: float) -> Animation:
    """An empty Meshcat animation whose clips play ``fps`` frames per second [1/s]."""
    return Animation(default_framerate=float(fps))


def add_track(
    animation: Animation,
    path: str,
    name: str,
    jstype: str,
    values: Sequence[object],
    whole_name: bool = False,
) -> None:
    """Add a track with one key per frame (frames 0, 1, ...) to the clip of ``path``.

    animation: the animation; path: the animated node's Meshcat path
    name: property ("position", "quaternion", "scale", "visible") or, with
        ``whole_name``, the full three.js track name
    jstype: "vector3", "quaternion", "color" or "bool"; values: one per frame
    """
    key = MeshcatPath(split(path))
    clip = animation.clips.get(key)
    if clip is None:
        clip = AnimationClip(fps=animation.default_framerate)
        animation.clips[key] = clip
    frames = list(range(len(values)))
    track_cls = NamedTrack if whole_name else AnimationTrack
    clip.tracks[name] = track_cls(name, jstype, frames=frames, values=list(values))
