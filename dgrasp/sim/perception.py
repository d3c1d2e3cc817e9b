"""What the perception camera renders: a copy of a World's bodies in a DIRECT client of its own, drawn cheaply.

TinyRenderer's cost is per triangle as much as per pixel, and the Panda's visual meshes (~9 MB of OBJ) cost more
than all the pixels of a 320 × 240 frame. The copy draws the arm from `RobotModel.perception` geometry: the Panda's
collision meshes (convex hulls: ~20× smaller files, a silhouette that contains the visual one, so the arm hides the
object at least wherever it really does), the Fetch's visual primitives (as cheap, and its collision shapes leave out
the base and torso). Every other body is drawn from its own visual shapes. The copy is never stepped: `sync(world)`
copies the world's poses and joints before each frame. Pictures for people (dgrasp/sim/render_frames.py) render the
World's own client, with the full meshes.

TinyRenderer transforms every triangle of every shape, in the frustum or not, but skips shapes with alpha 0: for a
window frame, `cull(camera, window)` hides the arm's links whose bounding sphere cannot reach the window (the
pixels in the window are the same; a frame costs ~7× less).
"""

from __future__ import annotations

import contextlib

import numpy as np
import pybullet as pb

from dgrasp.sim.arm import load_robot, new_client


class PerceptionScene:
    """The copy of a World for the perception camera; bodies keep the World's unique ids. Call close() when done."""

    def __init__(self, world):
        self.client = new_client()
        try:
            self._build(world)
        except BaseException:
            self.close()
            raise

    def _build(self, world) -> None:
        source, arm = world.client, world.arm
        self.bodies: list[int] = []  # every body but the arm, synced by its base pose
        for i in range(source.getNumBodies()):
            body = source.getBodyUniqueId(i)
            if body == arm.body:
                visual = arm.model.perception == "visual"
                copy, _, _ = load_robot(self.client, arm.model, visual=visual, collision=not visual)
            else:
                copy = self._copy_body(source, body)
                self.bodies.append(body)
            if copy != body:
                raise RuntimeError(f"perception copy: body {body} became {copy}; bodies must be copied in id order")
        self.arm = arm.body
        self.joints = [j.index for j in arm.joints.values() if j.kind in (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC)]
        self._bounds = self._link_spheres() if arm.model.perception == "collision" else {}
        self._colors = {s[1]: s[7] for s in self.client.getVisualShapeData(self.arm)}
        self._shown = dict.fromkeys(self._colors, True)

    def _link_spheres(self) -> dict[int, float]:
        """Radius (m) about each drawn link's frame origin of a sphere that holds its geometry (from its AABB)."""
        c, out = self.client, {}
        links = range(-1, c.getNumJoints(self.arm))
        frames = {-1: c.getBasePositionAndOrientation(self.arm)[0]}
        frames |= {i: s[4] for i, s in zip(links[1:], c.getLinkStates(self.arm, list(links[1:])), strict=True)}
        for link in links:
            lo, hi = (np.asarray(v) for v in c.getAABB(self.arm, link))
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            out[link] = float(np.linalg.norm(corners - np.asarray(frames[link]), axis=1).max())
        return out

    def cull(self, camera, window) -> None:
        """Draw only the arm links that may appear in `window` of `camera` (all of them for window None)."""
        if not self._bounds:
            return
        c = self.client
        links = [i for i in self._bounds if i >= 0]
        centres = {-1: c.getBasePositionAndOrientation(self.arm)[0]}
        centres |= {i: s[4] for i, s in zip(links, c.getLinkStates(self.arm, links), strict=True)}
        for link, radius in self._bounds.items():
            shown = window is None or camera.may_see(centres[link], radius, window)
            if shown != self._shown.get(link, True) and link in self._colors:
                rgba = self._colors[link] if shown else (1.0, 1.0, 1.0, 0.0)
                c.changeVisualShape(self.arm, link, rgbaColor=rgba)
                self._shown[link] = shown

    def _copy_body(self, source, body: int) -> int:
        """A visual-only copy of a single-link body (boxes, cylinders, spheres, meshes)."""
        if source.getNumJoints(body):
            raise ValueError(f"perception copy: body {body} has links; only the arm may")
        shapes = [s for s in source.getVisualShapeData(body) if s[1] == -1]
        if len(shapes) != 1:
            raise ValueError(f"perception copy: body {body} has {len(shapes)} visual shapes, expected 1")
        _, _, kind, dims, mesh, frame_pos, frame_orn, rgba = shapes[0]
        args = {"rgbaColor": rgba, "visualFramePosition": frame_pos, "visualFrameOrientation": frame_orn}
        if kind == pb.GEOM_BOX:
            args["halfExtents"] = [d / 2 for d in dims]
        elif kind == pb.GEOM_CYLINDER:
            args["length"], args["radius"] = dims[0], dims[1]
        elif kind == pb.GEOM_SPHERE:
            args["radius"] = dims[0]
        elif kind == pb.GEOM_MESH:
            args["fileName"], args["meshScale"] = mesh.decode(), dims
        else:
            raise ValueError(f"perception copy: body {body} has visual geometry type {kind}")
        pos, orn = source.getBasePositionAndOrientation(body)
        return self.client.createMultiBody(0.0, -1, self.client.createVisualShape(kind, **args), pos, orn)

    @contextlib.contextmanager
    def arm_hidden(self):
        """Draw nothing of the arm inside the block (renders of the object alone)."""
        c = self.client
        for link in self._colors:
            c.changeVisualShape(self.arm, link, rgbaColor=(1.0, 1.0, 1.0, 0.0))
        try:
            yield
        finally:
            for link, rgba in self._colors.items():
                if self._shown.get(link, True):
                    c.changeVisualShape(self.arm, link, rgbaColor=rgba)

    def sync(self, world) -> None:
        """Copy the world's body poses and the arm's base pose and joints (m, rad) into the copy."""
        source, copy = world.client, self.client
        for body in (*self.bodies, self.arm):
            pos, orn = source.getBasePositionAndOrientation(body)
            copy.resetBasePositionAndOrientation(body, pos, orn)
        states = source.getJointStates(self.arm, self.joints)
        copy.resetJointStatesMultiDof(self.arm, self.joints, [[s[0]] for s in states])

    def close(self) -> None:
        if getattr(self, "client", None) is not None:
            self.client.disconnect()
            self.client = None
