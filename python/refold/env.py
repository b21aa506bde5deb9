"""FoldEnv: a fold as a step-by-step environment (docs/python.md, "The environment").

The usual reset/step shape, with no dependency on a gym package, so that a wrapper is one
line. One episode is one manipulation towards a goal: the goal is the shape the planned
manipulation reaches in the undisturbed simulator; the world may slip or be pushed while the
policy moves the hands.
"""

import numpy as np

from . import _refold


class FoldEnv:
    """One manipulation as an episode.

    reset(seed) -> (observation, info); step(action) -> (observation, reward, terminated,
    truncated, info). An action is the hands' motion over one frame, (2, 3) meters (a hand that
    holds nothing must not move). After `max_motion_frames` steps, or a step with
    release=True in `step`, both hands let go, the cloth settles for the plan's settle frames
    and the episode terminates with reward = -outcome_error(outcome, goal) (Table IV's error,
    cloth lengths, where on the table the cloth lies not counting); every other step's reward
    is 0. The observation is a dict: `mesh` (1024, 3), and
    with observe="rgbd" also `color` (H, W, 3) uint8, `depth` (H, W) uint16 and the `camera`
    (intrinsics and pose) of the simulated camera. info carries the goal, the planned motions (`plan`, the nominal policy)
    and the manipulation.
    """

    def __init__(self, manipulation=None, scenario="none", material="default", observe="mesh",
                 max_motion_frames=None):
        if observe not in ("mesh", "rgbd"):
            raise ValueError("observe must be 'mesh' or 'rgbd', not %r" % (observe,))
        self.manipulation = manipulation
        self.scenario = scenario
        self.material = material
        self.observe = observe
        self.max_motion_frames = max_motion_frames
        self._world = _refold.Simulator(material=material, scenario=scenario)
        self._camera = None

    def reset(self, seed=None):
        seed = 0 if seed is None else int(seed)
        text = self.manipulation
        if text is None:
            text = str(_refold.random_manipulation(seed, hands=1 + seed % 2))
        self._plan = _refold.plan_trajectory(text)
        goal_world = _refold.Simulator(material=self.material)
        self._goal = goal_world.run(text)["positions"][-1]
        frames = self._plan["motion_frames"]
        self._limit = frames if self.max_motion_frames is None else int(self.max_motion_frames)
        self._table = _refold.table_motions(self.scenario, text, max(self._limit, frames))
        self._world.reset()
        for hand in range(self._plan["hands"]):
            self._world.grasp(hand, self._plan["grasp_vertex"][hand])
        self._frame = 0
        self._done = False
        if self.observe == "rgbd":
            self._camera = _refold.SimulatedCamera(seed)
        info = {"goal": self._goal, "plan": self._plan["motions"][:frames], "manipulation": text,
                "grasped": self._world.grasped}
        return self._observation(), info

    def step(self, action, release=False):
        if self._done:
            raise RuntimeError("step after the episode ended: call reset")
        self._world.step(np.asarray(action, dtype=float), self._table[self._frame])
        self._frame += 1
        terminated = release or self._frame >= self._limit
        reward = 0.0
        info = {"frame": self._frame}
        if terminated:
            self._world.release(0)
            self._world.release(1)
            for _ in range(self._plan["settle_frames"]):
                self._world.step()
            error = _refold.outcome_error(self._world.positions, self._goal)
            reward = -error
            info["error"] = error
            self._done = True
        return self._observation(), reward, terminated, False, info

    def _observation(self):
        mesh = self._world.positions
        if self.observe == "mesh":
            return {"mesh": mesh}
        hands = [h for h, v in zip(self._world.hands, self._world.grasped) if v >= 0]
        color, depth, camera = self._camera.capture(mesh, hands)
        return {"mesh": mesh, "color": color, "depth": depth, "camera": camera}
