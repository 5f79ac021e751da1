"""The one physics backend: owns a PyBullet client, the clock, and save/restore of state.

Every other module receives a `Backend` (or an object holding one) and never imports pybullet
itself, except the other modules of `devrobot.sim`. Each instance owns its own client, so two
simulations in one process never share state. Simulated time is the only clock: it advances by
`physics_dt` per `step()` and is kept as an integer step count so it never drifts.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from devrobot.config import PhysicsConfig
from devrobot.sim._bullet import BulletClient, pybullet, quiet_stdout


@dataclass(frozen=True)
class Camera:
    """A look-at camera on a sphere around `target`.

    `target` (x, y, z) in metres, world frame; `distance` in metres; `yaw` degrees about world z
    (PyBullet convention: 0 looks along +y, 90 looks along -x, i.e. from the front of the
    robot); `pitch` degrees (negative looks down); `fov` vertical field of view in degrees;
    `width`, `height` in pixels; `near`, `far` clip distances in metres.
    """

    target: tuple[float, float, float] = (0.12, 0.0, 0.78)
    distance: float = 0.72
    yaw: float = 100.0
    pitch: float = -30.0
    fov: float = 45.0
    width: int = 320
    height: int = 320
    near: float = 0.02
    far: float = 5.0

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")
        if not (0 < self.near < self.far) or self.distance <= 0:
            raise ValueError("camera needs 0 < near < far and distance > 0")


def steps_per_period(period_s: float, physics_dt: float, what: str) -> int:
    """Whole number of physics steps in `period_s`; raises if it is not a whole multiple."""
    ratio = period_s / physics_dt
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > 1e-6:
        raise ValueError(
            f"{what} ({period_s} s) must be a whole multiple of the physics step "
            f"({physics_dt} s); got {ratio:.6f} steps"
        )
    return steps


class Backend:
    """A PyBullet world in DIRECT mode (or GUI) with an integer step clock."""

    def __init__(self, config: PhysicsConfig | None = None, gui: bool = False) -> None:
        self.config = config or PhysicsConfig()
        self.gui = gui
        with quiet_stdout():
            self.client = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        self.client_id: int = self.client._client  # for the few hot calls made without wrapper
        c = self.client
        c.setTimeStep(self.config.physics_dt)
        c.setGravity(0.0, 0.0, -self.config.gravity)
        c.setPhysicsEngineParameter(
            numSolverIterations=self.config.solver_iterations,
            deterministicOverlappingPairs=1,
            contactBreakingThreshold=self.config.contact_breaking_threshold,
        )
        if gui:
            c.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0)
            c.resetDebugVisualizerCamera(0.9, 150, -25, [0.1, 0.0, 0.2])
        self.step_count = 0
        self._state_dir: tempfile.TemporaryDirectory | None = None  # file snapshots live here
        self._file_states: dict[int, Path] = {}
        self._n_file_states = 0

    @property
    def physics_dt(self) -> float:
        return self.config.physics_dt

    @property
    def time(self) -> float:
        """Simulated time in seconds since the start of the session."""
        return self.step_count * self.config.physics_dt

    def load_urdf(self, path: Path, **kwargs) -> int:
        """Load a URDF quietly; returns the body id."""
        with quiet_stdout():
            return self.client.loadURDF(str(path), **kwargs)

    def step(self, n: int = 1) -> None:
        """Advance the physics by `n` steps."""
        cid = self.client_id
        step = pybullet.stepSimulation
        for _ in range(n):
            step(physicsClientId=cid)
        self.step_count += n

    def detect_collisions(self) -> None:
        """Update contact points without advancing time (kinematic mode)."""
        pybullet.performCollisionDetection(physicsClientId=self.client_id)

    # -- state ----------------------------------------------------------------------------------
    def save_state(self, *, to_file: bool = False) -> int:
        """Snapshot the world; returns an id for `restore_state` and `remove_state`.

        In memory (default): PyBullet parses the serialized world when saving (~3 ms), so a
        restore takes microseconds. `to_file=True`: the same serialized world is written to a
        private temp file (~0.1 ms) and parsed only if it is restored (~3 ms, as a .bullet
        checkpoint is): for snapshots that are rarely restored (blow-up recovery). Both restore
        the same state (tests/sim/test_health.py)."""
        if not to_file:
            return self.client.saveState()
        if self._state_dir is None:
            self._state_dir = tempfile.TemporaryDirectory(prefix="devrobot-states-")
        self._n_file_states += 1
        state_id = -self._n_file_states  # PyBullet's own ids are >= 0
        path = Path(self._state_dir.name) / f"state-{self._n_file_states}.bullet"
        self.client.saveBullet(str(path))
        self._file_states[state_id] = path
        return state_id

    def restore_state(self, state_id: int, step_count: int) -> None:
        if state_id < 0:
            self.client.restoreState(fileName=str(self._file_states[state_id]))
        else:
            self.client.restoreState(stateId=state_id)
        self.step_count = step_count

    def remove_state(self, state_id: int) -> None:
        if state_id < 0:
            self._file_states.pop(state_id).unlink(missing_ok=True)
        else:
            self.client.removeState(state_id)

    def save_state_file(self, path: Path) -> None:
        """Write the world state to a .bullet file (used by checkpoints for resume)."""
        self.client.saveBullet(str(path))

    def restore_state_file(self, path: Path, step_count: int) -> None:
        self.client.restoreState(fileName=str(path))
        self.step_count = step_count

    def render(self, camera: Camera) -> np.ndarray:
        """The world as it is now: (height, width, 3) uint8 RGB, ER_TINY_RENDERER (no GPU/GUI)."""
        c = self.client
        view = c.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=list(camera.target), distance=camera.distance, yaw=camera.yaw,
            pitch=camera.pitch, roll=0.0, upAxisIndex=2,
        )  # fmt: skip
        projection = c.computeProjectionMatrixFOV(
            fov=camera.fov, aspect=camera.width / camera.height, nearVal=camera.near,
            farVal=camera.far,
        )  # fmt: skip
        _, _, rgba, _, _ = c.getCameraImage(
            camera.width, camera.height, viewMatrix=view, projectionMatrix=projection,
            renderer=pybullet.ER_TINY_RENDERER,
        )  # fmt: skip
        image = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)
        return image[:, :, :3].copy()

    def close(self) -> None:
        try:
            self.client.disconnect()
        except pybullet.error:
            pass
        if self._state_dir is not None:
            self._state_dir.cleanup()
            self._state_dir = None
            self._file_states.clear()

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
