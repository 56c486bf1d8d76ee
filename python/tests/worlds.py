"""A small tabletop written in Python against vireskill.Environment: a red
block and a plate, a gripper that goes to each waypoint it is given, grasps
what lies within 3 cm of its fingertips when it closes and drops what it
holds onto whatever is below (the same world as tests/capi/c_world.h)."""

from __future__ import annotations

import numpy as np

import vireskill

TASK = vireskill.Task("py/block_on_plate", "put the red block on the plate", suite="py", group="object")


class TableWorld(vireskill.Environment):
    def __init__(self, fail_reset_with: Exception | None = None, frame_size: int = 8):
        super().__init__()
        self.fail_reset_with = fail_reset_with
        self.frame_size = frame_size
        self.resets = 0
        self._reset_state()

    def _reset_state(self) -> None:
        self.boxes = {"red block": [np.array([0.10, 0.10, 0.0]), np.array([0.14, 0.14, 0.04])],
                      "plate": [np.array([-0.20, -0.20, 0.0]), np.array([-0.05, -0.05, 0.01])]}
        self.ee = np.array([0.0, 0.0, 0.3])
        self.gripper = 1.0
        self.held: str | None = None
        self._frames: list[vireskill.Frame] = []

    # ---- vireskill.Environment ----
    def reset(self, task, seed):
        if self.fail_reset_with is not None:
            raise self.fail_reset_with
        self.resets += 1
        self._reset_state()
        return vireskill.SceneInfo(list(self.boxes), self.workspace())

    def object_names(self):
        return list(self.boxes)

    def workspace(self):
        return vireskill.Aabb([-0.5, -0.5, 0.0], [0.5, 0.5, 0.6])

    def detect(self, name):
        if name not in self.boxes:
            return None  # not_found
        lo, hi = self.boxes[name]
        grid = np.stack(np.meshgrid(*[np.linspace(lo[a], hi[a], 3) for a in range(3)], indexing="ij"), -1).reshape(-1, 3)
        return vireskill.ObjectObservation(name, (lo + hi) / 2, vireskill.Aabb(lo, hi), points=grid)

    def end_effector(self):
        # The measured jaw gap: the held block's width over the 8 cm jaws (> 0 while holding).
        opening = self.gripper
        if self.held:
            lo, hi = self.boxes[self.held]
            opening = float(hi[1] - lo[1]) / 0.08
        return vireskill.EndEffectorState(vireskill.Pose(self.ee), opening, self.held)

    def follow(self, trajectory, step_index):
        for w in trajectory.waypoints:
            pos = np.asarray(w.pose.position)
            if self.held:
                for corner in self.boxes[self.held]:
                    corner += pos - self.ee
            self.ee = pos.copy()
            close = w.gripper < 0.5
            if close and self.held is None and self.gripper >= 0.5:
                lo, hi = self.boxes["red block"]
                if np.all(self.ee >= lo - 0.03) and np.all(self.ee <= hi + 0.03):
                    self.held = "red block"
            elif not close and self.held:
                self._drop(self.held)
                self.held = None
            self.gripper = 0.0 if close else 1.0
        shade = min(255, 40 * (step_index + 1))
        self._frames.append(vireskill.Frame(np.full((self.frame_size, self.frame_size, 3), shade, np.uint8), step_index,
                                            0.1 * len(self._frames)))
        return vireskill.FollowReport(["reached"] * len(trajectory.waypoints), True)

    def frames(self):
        return list(self._frames)

    def frame_count(self):
        return len(self._frames)

    def success(self):
        lo, hi = self.boxes["red block"]
        plo, phi = self.boxes["plate"]
        c = (lo + hi) / 2
        return bool(self.held is None and plo[0] <= c[0] <= phi[0] and plo[1] <= c[1] <= phi[1] and abs(lo[2] - phi[2]) < 0.005)

    def _drop(self, name):
        lo, hi = self.boxes[name]
        c = (lo + hi) / 2
        support = 0.0
        for other, (olo, ohi) in self.boxes.items():
            if other != name and olo[0] <= c[0] <= ohi[0] and olo[1] <= c[1] <= ohi[1] and ohi[2] <= lo[2] + 1e-9:
                support = max(support, ohi[2])
        height = hi[2] - lo[2]
        lo[2], hi[2] = support, support + height


class SeeingTableWorld(TableWorld):
    """TableWorld seen by an RGB-D camera with an instance segmenter (what the
    perception reflector needs), whose block bounces off the plate when it is
    released more than `bounce_cm` above it: a physical failure the camera
    sees and a lower release repairs. `depth=False` gives RGB frames only."""

    LABELS = ["red block", "plate"]
    CAMERA_AT = np.array([0.4, 0.0, 0.6])
    TARGET = np.array([-0.03, -0.03, 0.0])
    FOVY = 50.0

    def __init__(self, depth: bool = True, bounce_cm: float = 3.0, size=(160, 120)):
        self.depth = depth
        self.bounce_cm = bounce_cm
        self.size = size
        back = self.CAMERA_AT - self.TARGET
        back /= np.linalg.norm(back)
        right = np.cross([0.0, 0.0, 1.0], back)
        right /= np.linalg.norm(right)
        self.rotation = np.stack([right, np.cross(back, right), back], axis=1)
        super().__init__()

    def sensors(self):
        return vireskill.Sensors(frames=True, perception=self.depth, state=False)

    def reset(self, task, seed):
        info = super().reset(task, seed)
        self._record(-1)
        return info

    def follow(self, trajectory, step_index):
        report = super().follow(trajectory, step_index)
        self._frames.pop()  # the plain world's grey frame
        self._record(step_index)
        return report

    def _drop(self, name):
        lo, hi = self.boxes[name]
        before = lo[2]
        super()._drop(name)
        if self.bounce_cm > 0 and before - lo[2] > 0.01 * self.bounce_cm:
            height = hi[2] - lo[2]
            lo[0] += 0.15
            hi[0] += 0.15
            lo[2], hi[2] = 0.0, height

    def _record(self, step_index):
        w, h = self.size
        f = 0.5 * h / np.tan(np.radians(0.5 * self.FOVY))
        cols, rows = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
        d_cam = np.stack([(cols - 0.5 * w) / f, (0.5 * h - rows) / f, -np.ones_like(cols)], -1)
        dirs = d_cam @ self.rotation.T  # t along a ray = depth along the optical axis
        best = np.full((h, w), np.inf)
        owner = np.zeros((h, w), np.uint8)
        with np.errstate(divide="ignore", invalid="ignore"):
            for k, name in enumerate(self.LABELS, start=1):
                lo, hi = self.boxes[name]
                ta = (lo - self.CAMERA_AT) / dirs
                tb = (hi - self.CAMERA_AT) / dirs
                t0 = np.nanmax(np.minimum(ta, tb), -1)
                t1 = np.nanmin(np.maximum(ta, tb), -1)
                hit = (t0 <= t1) & (t0 > 0) & (t0 < best)
                best[hit] = t0[hit]
                owner[hit] = k
            table = -self.CAMERA_AT[2] / dirs[..., 2]
            floor = (table > 0) & (table < best)
        best[floor] = table[floor]
        rgb = np.zeros((h, w, 3), np.uint8)
        rgb[floor] = (120, 100, 80)
        rgb[owner == 1] = (200, 30, 30)
        rgb[owner == 2] = (235, 235, 235)
        frame = vireskill.Frame(rgb, step_index, 0.1 * len(self._frames))
        if self.depth:
            depth = np.where(np.isfinite(best), np.rint(best * 1000.0), 0).astype(np.uint16)
            frame.set_perception(depth, owner, self.LABELS,
                                 vireskill.FrameCamera(self.CAMERA_AT, self.rotation, self.FOVY))
        self._frames.append(frame)


def mujoco_world():
    """The MuJoCo world at a small camera size: a picklable factory for Dask workers."""
    return vireskill.sim.MujocoEnvironment(image_width=64, image_height=64, frame_rate_hz=2.0)


class DieOnce:
    """An environment factory that kills its worker process the first time it
    is called for `task_id` (a marker file remembers), then builds the MuJoCo
    world: a worker lost in the middle of a unit."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __call__(self):
        import os

        if not os.path.exists(self.marker):
            with open(self.marker, "w") as f:
                f.write(str(os.getpid()))
            os._exit(9)
        return mujoco_world()
