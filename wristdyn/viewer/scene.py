"""The Meshcat scene a viewer builds: recorded locally, and sent to a live server if any.

Every command (set_object, set_transform, set_property, set_animation, delete) goes
through one :class:`Scene`. It keeps its own copy of the scene tree, filled by the rules
the Meshcat server applies (:mod:`meshcat.servers.tree`), so the scene can be inspected
and exported as a static page without a server (``WRISTDYN_NO_VIEWER=1``, CI,
notebooks). With a live :class:`meshcat.Visualizer` the same commands are also sent to
its server, which forwards them to the browsers.
"""

from __future__ import annotations

import base64
from collections.abc import Iterator
from typing import Any

import meshcat
import numpy as np
import umsgpack
from meshcat.commands import Delete, SetAnimation, SetObject, SetProperty, SetTransform
from meshcat.path import Path as MeshcatPath
from meshcat.servers.tree import SceneTree, find_node, walk
from numpy.typing import NDArray

#: where the animation command is stored in the tree. The Meshcat server (and a static
#: page) replays the tree depth first in insertion order; stored at the root (Meshcat's
#: default) the animation would be replayed before the objects it animates exist, and
#: three.js would bind its tracks on descendants (a tendon's colour, its rod's
#: visibility) to nothing. Stored on a node created after the rig's, it comes last.
ANIMATION_PATH = "/meshcat/wristdyn_animation"


class SetAnimationAt(SetAnimation):
    """Meshcat's set_animation command, filed under a given tree path."""

    __slots__ = ("at",)

    def __init__(self, animation: Any, at: str, play: bool = True, repetitions: int = 1) -> None:
        super().__init__(animation, play=play, repetitions=repetitions)
        self.at = at

    def lower(self) -> dict[str, Any]:
        """The command as Meshcat's viewer takes it, with the storage path."""
        out: dict[str, Any] = super().lower()
        out["path"] = self.at
        return out


def split(path: str) -> tuple[str, ...]:
    """A Meshcat path "/meshcat/a/b" as its entries ("meshcat", "a", "b")."""
    return tuple(p for p in path.split("/") if p)


class Scene:
    """A recorded Meshcat scene, mirrored to a live visualizer when one is given.

    live: a connected :class:`meshcat.Visualizer`, or None for no server
    """

    def __init__(self, live: meshcat.Visualizer | None = None) -> None:
        self.live = live
        self.tree = SceneTree()
        self.n_commands = 0

    # ---- sending --------------------------------------------------------------------

    def _send(self, cmd: Any, path: tuple[str, ...], kind: str) -> None:
        data = umsgpack.packb(cmd.lower())
        node = find_node(self.tree, list(path))
        if kind == "set_object":
            node.object = data
            node.properties = []
        elif kind == "set_transform":
            node.transform = data
        elif kind == "set_property":
            node.properties.append(data)
        elif kind == "set_animation":
            node.animation = data
        self.n_commands += 1
        if self.live is not None:
            self.live.window.send(cmd)

    def set_object(self, path: str, obj: Any) -> None:
        """Put a Meshcat object (geometry with material) at ``path``."""
        p = split(path)
        self._send(SetObject(obj, path=MeshcatPath(p)), p, "set_object")

    def set_transform(self, path: str, matrix: NDArray[np.float64]) -> None:
        """Set the 4×4 homogeneous transform of ``path`` in its parent [m]."""
        p = split(path)
        self._send(
            SetTransform(np.asarray(matrix, dtype=float), MeshcatPath(p)), p, "set_transform"
        )

    def set_property(self, path: str, key: str, value: Any) -> None:
        """Set a property ("visible", "color", "position", ...) of the object at ``path``."""
        p = split(path)
        self._send(SetProperty(key, value, MeshcatPath(p)), p, "set_property")

    def set_animation(
        self, animation: meshcat.animation.Animation, play: bool = True, repetitions: int = 1
    ) -> None:
        """Load an animation (replaces any previous one), filed at :data:`ANIMATION_PATH`."""
        cmd = SetAnimationAt(animation, ANIMATION_PATH, play=play, repetitions=repetitions)
        self._send(cmd, split(ANIMATION_PATH), "set_animation")

    def delete(self, path: str) -> None:
        """Remove ``path`` and everything below it."""
        p = split(path)
        self.n_commands += 1
        if p:
            parent = find_node(self.tree, list(p[:-1]))
            parent.pop(p[-1], None)
        else:
            self.tree = SceneTree()
        if self.live is not None:
            self.live.window.send(Delete(MeshcatPath(p)))

    # ---- reading --------------------------------------------------------------------

    def paths(self) -> tuple[str, ...]:
        """Every path of the tree that holds an object, a transform or properties."""
        out: list[str] = []

        def visit(node: Any, prefix: tuple[str, ...]) -> None:
            if node.object is not None or node.transform is not None or node.properties:
                out.append("/" + "/".join(prefix))
            for k, child in node.items():
                visit(child, (*prefix, k))

        visit(self.tree, ())
        return tuple(out)

    def children(self, path: str) -> tuple[str, ...]:
        """Names of the children of ``path`` (without creating it)."""
        node = self.tree
        for p in split(path):
            if p not in node:
                return ()
            node = node[p]
        return tuple(node.keys())

    def node(self, path: str) -> Any:
        """The tree node at ``path`` (object, transform, properties, animation as packed
        Meshcat commands), or None if absent."""
        node = self.tree
        for p in split(path):
            if p not in node:
                return None
            node = node[p]
        return node

    def decoded(self, path: str) -> dict[str, Any]:
        """The commands stored at ``path``, unpacked: {"object", "transform",
        "properties", "animation"} (None or [] where absent)."""
        node = self.node(path)
        if node is None:
            return {"object": None, "transform": None, "properties": [], "animation": None}

        def un(b: bytes | None) -> Any:
            return None if b is None else umsgpack.unpackb(b)

        return {
            "object": un(node.object),
            "transform": un(node.transform),
            "properties": [un(p) for p in node.properties],
            "animation": un(node.animation),
        }

    def packed_commands(self) -> Iterator[bytes]:
        """Every stored command, packed, in the order the Meshcat server replays them."""
        for node in walk(self.tree):
            if node.object is not None:
                yield node.object
            yield from node.properties
            if node.transform is not None:
                yield node.transform
            if node.animation is not None:
                yield node.animation

    def encoded_size(self) -> int:
        """Bytes of the base64 text of every stored command (what a static page embeds)."""
        return sum(4 * ((len(b) + 2) // 3) for b in self.packed_commands())

    def encoded_commands(self) -> Iterator[str]:
        """Every stored command as base64 text, in replay order."""
        for b in self.packed_commands():
            yield base64.b64encode(b).decode("ascii")
