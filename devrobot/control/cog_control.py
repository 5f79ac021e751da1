"""Cog's low level (seed 002, section 4.1): DC motors, PID finger position control, reflexes.

What the MC6811 on the dorsum does, as numpy (no pybullet): it reads each motor's 8-bit
potentiometer, runs a PID loop on it (eq. 4.3) and drives the motor with a PWM duty cycle; the
reflexes overwrite the normal commands.

Motor (eq. 4.1, with the motor's time constant tau -> 0: a geared DC motor on its torque-speed
line): spool speed w = w0 (u - T_l / T_s) rad/s for a duty cycle u in [-1, 1], load torque
T_l = cable tension x spool radius (N m) and stall torque T_s: it runs at its no-load speed w0
when free, slows as the load grows and stalls (w = 0) where T_l = u T_s -- the slowing phase
that tells a compliant object from a hard one (eq. 4.6). `CogMotors.update` turns the duties
into servo targets of the tendon drive (`devrobot.sim.hands.tendon.TendonDrive`) every
physics step; the drive's stall back-drive keeps T_l <= T_s.

PID (eq. 4.3): u = G (e + (1/T_I) int e dt + T_D de/dt), e = target - pot in counts, the
derivative on the measurement (no kick when the target steps), the integral clamped to
+-`integral_limit` of the output and frozen while the output saturates (anti-windup); u is
clipped to +-`duty_limit` (a grasp action's strength).

Reflexes (section 4.1.2): curling -- the palm FSR weakly stimulated (a reading in
[`curl_low`, `curl_high`]) commands every finger to curl until its own FSR reading reaches
`curl_stop` (30, the thesis' number); releasing -- an FSR above `release_level` (an
intolerable force) moves its finger away from the stimulus (its target backs off by
`release_step` counts per control step while the stimulus lasts). Reflex commands overwrite
the normal targets.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

POT_COUNTS = 255  # 8-bit potentiometers and current sensors (the 6811's A/D converter)

try:  # the per-step kernel; the numpy code below gives the same numbers (tested)
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False


def _pid_numpy(gain, ti, td, limit_i, duty_limit, integral, last, target, measured, dt, out):
    """`PID.step` in numpy, in place on integral, last, out (the reference)."""
    error = target - measured
    rate = np.where(np.isnan(last), 0.0, (measured - last) / dt)
    last[:] = measured
    trial = np.clip(integral + error * dt, -limit_i, limit_i)
    raw = gain * (error + trial / ti - td * rate)  # eq. 4.3
    hold = (np.abs(raw) > duty_limit) & (np.sign(error) == np.sign(raw))  # anti-windup
    integral[:] = np.where(hold, integral, trial)
    u = gain * (error + integral / ti - td * rate)
    out[:] = np.clip(u, -duty_limit, duty_limit)


if HAVE_NUMBA:

    @njit(cache=True, nogil=True)
    def _pid_kernel(gain, ti, td, limit_i, duty_limit, integral, last, target, measured, dt, out):
        """`_pid_numpy` per motor, compiled (the same operations in the same order)."""
        for k in range(target.shape[0]):
            error = target[k] - measured[k]
            rate = 0.0 if np.isnan(last[k]) else (measured[k] - last[k]) / dt
            last[k] = measured[k]
            trial = min(max(integral[k] + error * dt, -limit_i), limit_i)
            raw = gain * (error + trial / ti - td * rate)
            if not (abs(raw) > duty_limit[k] and np.sign(error) == np.sign(raw)):
                integral[k] = trial
            u = gain * (error + integral[k] / ti - td * rate)
            out[k] = min(max(u, -duty_limit[k]), duty_limit[k])

    _pid_step = _pid_kernel
else:  # pragma: no cover
    _pid_step = _pid_numpy


@dataclass(frozen=True)
class PIDGains:
    """Eq. 4.3: feedback gain G (duty per count), integral time T_I (s), derivative time
    T_D (s); `integral_limit` bounds the integral's share of the duty cycle."""

    gain: float = 0.02
    integral_time: float = 0.3
    derivative_time: float = 0.02
    integral_limit: float = 0.5

    def __post_init__(self) -> None:
        if self.gain <= 0 or self.integral_time <= 0 or self.derivative_time < 0:
            raise ValueError(
                f"PID needs gain > 0, integral_time > 0, derivative_time >= 0; got {self}"
            )


@dataclass
class PID:
    """One PID loop per motor (vectorized over the motors), on potentiometer counts."""

    n: int
    gains: PIDGains = field(default_factory=PIDGains)
    duty_limit: np.ndarray | None = None  # (n,) |u| <= this (default 1)

    def __post_init__(self) -> None:
        self.integral = np.zeros(self.n)  # int e dt (counts s)
        self.last = np.full(self.n, np.nan)  # last measurement (counts)
        self.duty_limit = np.ones(self.n) if self.duty_limit is None else np.asarray(
            self.duty_limit, np.float64)  # fmt: skip

    def reset(self) -> None:
        self.integral[:] = 0.0
        self.last[:] = np.nan

    def step(self, target: np.ndarray, measured: np.ndarray, dt: float) -> np.ndarray:
        """Duty cycles (n,) for `target` and `measured` potentiometer counts, `dt` s later."""
        g = self.gains
        limit_i = g.integral_limit / g.gain * g.integral_time  # |int e dt| that gives the limit
        out = np.empty(self.n)
        _pid_step(
            g.gain, g.integral_time, g.derivative_time, limit_i,
            np.asarray(self.duty_limit, np.float64), self.integral, self.last,
            np.asarray(target, np.float64), np.asarray(measured, np.float64), float(dt), out,
        )  # fmt: skip
        return out

    def state(self) -> dict:
        return {"integral": self.integral.tolist(),
                "last": [None if np.isnan(v) else float(v) for v in self.last],
                "duty_limit": self.duty_limit.tolist()}  # fmt: skip

    def load_state(self, state: dict) -> None:
        self.integral = np.array(state["integral"], float)
        self.last = np.array([np.nan if v is None else v for v in state["last"]], float)
        self.duty_limit = np.array(state["duty_limit"], float)


class CogMotors:
    """The four geared DC motors on their torque-speed lines, driving the tendon drive.

    `duty` (n,) in [-1, 1] is set by the controller; `update(drive)` is called before every
    physics step and moves each spool by w dt (rad), w = w0 (u - T_l / T_s)."""

    def __init__(self, no_load_speed: np.ndarray, stall_torque: np.ndarray,
                 spool_radius: np.ndarray, physics_dt: float) -> None:  # fmt: skip
        self.w0 = np.asarray(no_load_speed, float)  # rad/s
        self.stall = np.asarray(stall_torque, float)  # N m
        self.spool = np.asarray(spool_radius, float)  # m
        self.dt = physics_dt
        self.duty = np.zeros(len(self.w0))

    def load_torque(self, tension: np.ndarray) -> np.ndarray:
        """N m at each spool for cable tensions (N)."""
        return tension * self.spool

    def update(self, drive) -> None:
        """Servo targets of `drive` (a TendonDrive, one tendon per motor) for the coming step."""
        speed = self.w0 * (self.duty - drive.tension * self.spool / self.stall)  # eq. 4.1, tau->0
        target = drive.servo_angle + speed * self.dt
        np.minimum(np.maximum(target, drive.servo_range[:, 0]), drive.servo_range[:, 1],
                   out=target)  # fmt: skip
        drive.servo_target = target

    def current_counts(self, tension: np.ndarray) -> np.ndarray:
        """Motor current sensor (L293E), counts 0..255: proportional to the load torque, full
        scale at the stall torque."""
        ratio = np.clip(self.load_torque(tension) / self.stall, 0.0, 1.0)
        return np.rint(POT_COUNTS * ratio).astype(np.int64)


@dataclass(frozen=True)
class ReflexConfig:
    """Thresholds (FSR counts 0..255) and speeds of the two reflexes (section 4.1.2)."""

    curl_low: int = 1  # palm reading that counts as a weak stimulus ...
    curl_high: int = 60  # ... up to this
    curl_stop: int = 30  # a finger curls until its FSR reading reaches this (the thesis)
    curl_rate: float = 120.0  # counts/s the curling target advances
    release_level: int = 140  # an FSR reading (8-bit) above this is intolerable. On the FSR film
    # (`devrobot.sim.cog_scene`: 255 F_e / (F_e + 2.2 N), F_e = F / (1 + F / (20 kPa x A))) it
    # takes about 4 N pressed over a whole FSR (A = 20 x 25 mm) or 6 N over half of one (a
    # squashed soft object); a hard object's line contact (F_e <= about 1.5 N) stays below it,
    # and so does the full-strength hardness curl on the sponge (about 122). 200 needed about
    # 38 N on a whole FSR (unreachable for the fingers)
    release_step: float = 6.0  # counts the finger's target backs off per control step


class Reflexes:
    """Curling and releasing reflexes: `apply(targets, pot, fsr_by_finger, palm, dt)` returns
    the targets with the reflex commands written over them, and which reflex fired."""

    def __init__(self, config: ReflexConfig | None = None) -> None:
        self.config = config or ReflexConfig()
        self.curling = False

    def apply(
        self,
        targets: np.ndarray,
        pot: np.ndarray,
        finger_fsr: np.ndarray,
        palm: float,
        dt: float,
        fingers: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`targets`, `pot` (n,) counts; `finger_fsr` (n,) the highest FSR reading of each
        motor's finger; `palm` the palm FSR reading; `fingers` (n,) bool: the motors the curling
        reflex moves (default all). Returns (targets, curled (n,) bool, released (n,) bool)."""
        c = self.config
        out = np.asarray(targets, float).copy()
        fingers = np.ones(len(out), bool) if fingers is None else np.asarray(fingers, bool)
        if c.curl_low <= palm <= c.curl_high:
            self.curling = True
        curled = np.zeros(len(out), bool)
        if self.curling:
            going = fingers & (finger_fsr < c.curl_stop)
            # a curling finger's target advances; one whose FSR reached 30 keeps its target
            out = np.where(going, np.maximum(out, pot) + c.curl_rate * dt, out)
            curled = going
        released = finger_fsr > c.release_level
        out = np.where(released, pot - c.release_step, out)  # away from the stimulus
        return np.clip(out, 0.0, POT_COUNTS), curled, released
