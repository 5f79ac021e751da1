"""Ligand-receptor neural controller of the tendon-driven hand (seed 004 §IV-V, SPEC 3.2).

Pure numpy. A `NetworkSpec` (devrobot.control.genome: the decoded genome) says which receptors
each unit expresses and which ligands the sensor neurons release; `LigandReceptorNetwork` grows
the network from it and runs one learning cycle per `step` (0.08 s on the robot):

    sense -> hidden activities -> weights (value system + Hebbian learning) -> motor output

Fields (Table II): sensorField 16 -> hiddenField 8x8 (sigmoid) -> motorField 8x8 (eq. 5) ->
motorActivities 10 (2f contracts finger f, 2f+1 extends it; `finger_commands`).

Connections (§IV-A). Unit i of one field connects to unit j of the next only if they express
matching receptors: some slot pair has affinity a = exp(-alpha (aff1 - aff2)^2) (eq. 4) >=
`affinity_threshold`. A ligand binds a unit the same way. Initial weights ~ N(0.0002, 0.0001)
clipped to [-1, 1] and zero where there is no connection; the boolean masks are kept.

Layer rules, and where the paper is silent the choice made (each one a spec parameter, so
evolution can change it):
- Hidden unit: h = sigmoid(hidden_slope * (u - hidden_threshold)), u = sum_i w_i s_i / sum_i
  |w_i|, the weighted mean of its connected sensors (inputs in [0, 1]). The paper's init weights
  (~0.0002) would make a plain weighted sum vanish, so the sensor->hidden weights act as
  relative weights; they are not learned (the paper learns hidden->motor only). The threshold
  makes silence give h ~ 0 (sigmoid(-6) = 0.0025 with the defaults), not sigmoid(0) = 0.5, so
  that with no sensory input no motor neuron can fire by itself.
- Motor neuron, eq. 5: O_i = 1 if sigma(sum_j w_ij h_j) >= theta1; else 1 if the neuron is
  allowed to fire randomly and mu_i <= theta2 (mu_i ~ U(0, 1) from `rng`, one per neuron per
  cycle); else 0. sigma(x) = 1 / (1 + e^(-sigmoid_slope x)).
- Motor activity k fires when the weighted share of its active motor inputs,
  sum_i w_ki O_i / sum_i |w_ki|, is >= `activity_threshold`, unless it binds the ligand the palm
  neuron releases at that moment (then it is silenced).

Value system (§IV-B). The palm neuron releases the explore ligand while palm > palm_threshold
and the rest ligand otherwise; motor neurons that bind the released ligand may fire randomly.
Finger f's pressure neurons (tip + middle) compare the pressure with their memory of previous
readings, b <- m b + (1 - m) p (m = pressure_memory; m = 0 is "the previous reading"); when
p - b exceeds +pressure_change_threshold they release finger f's ligand as a reward, below
-threshold as a punishment. Learning (§IV-C, Fig. 9), in cycle order (sense, activities, then
weights while the previous motor output is still acting, then the new output):
    dw_ij = learning_rate * r_i * O_i(t-1) * h_j(t),  r_i = sum_f bind_if * (+1 | -punish_ratio)
for every existing hidden->motor connection; weights are clipped to [-1, 1].

The three closed-loop targets and how the default spec (genome.default_spec) meets them:
1. Fig. 8, random share ~theta2 at first, < 10 % before removal, back up after removal. The
   random share is theta2 x (share of neurons below theta1), so > 80 % must fire by themselves
   during the hold. Reward goes to every active neuron binding the finger's ligand - contract
   and extend neurons alike - and, because the pressure neurons remember previous readings
   (m = 0.9, ~10 cycles), a new contact keeps "rising" for tens of cycles while the finger
   holds; every neuron that fires randomly in that time is rewarded and soon fires by itself.
   The hold becomes a co-contraction: contract and extend both on, the servo stays put, the
   pressure stops changing and learning stops. Motor neurons read only the contact detectors
   (hidden rows 0-4), so when the object is removed their input vanishes, sigma -> 0.5 <
   theta1 and nearly all fire randomly again (they bind the rest ligand too).
2. Grasp: at the first touch the contract neurons of that finger were the active ones (the
   finger moved in), so they are rewarded first and self-fire while touching: the finger
   keeps closing until the extend neurons catch up and the co-contraction holds it.
3. Open pose: with nothing on the palm the rest ligand silences the contract activities; the
   extend activities still fire (driven by randomly firing motor neurons: about every other
   cycle at theta2 = 0.5), so every finger can only extend until it is open, and stays open.
Other readings of the paper are reachable by evolution: e.g. motor neurons that bind only the
explore ligand (no random firing without an object), hidden rows 5-7 (palm, bend, back)
connected to motor neurons, activities silenced by the explore ligand.

On the tendon hand (devrobot.control.grasp_learning with the default ActuationSettings: 48 deg
flexor steps; experiments/grasp_tuning.py, 5 objects x seeds 1-10) the same spec holds 94 % of
the objects through the tilted test with learning (26 % with learning off), random share 0.49
at the start, 0.09 before removal and 0.49 after. Cylinders and boxes meet target 1 on their
own (0.01-0.03: all five fingers press the object with their pads and learn); on the spheres
it stays at 0.15-0.23: a ball pushed against the hypothenar ridge is out of reach of the thumb
and index pads, so those fingers' 28 motor neurons are never rewarded and keep exploring
(28/64 x theta2 = 0.22). The paper's "reward or punish the active motor neurons" is read per
finger (a motor neuron binds one finger's ligand) because the literal reading fails on the
hand: with one ligand for all fingers every finger's neurons are rewarded at the first touch of
any finger, every finger freezes where it happens to be, and only 28 % of the objects are held
(random share 0.03). Motor neurons that also read the palm row held 90 % (no gain).

State for checkpoints: `state()` / `load_state()` (plain JSON; RNG via devrobot.rng).
"""

from __future__ import annotations

import numpy as np

from devrobot.control.genome import (
    FINGERS,
    MAX_SIDE,
    RECEPTOR_RANGE,
    SCALAR_GENES,
    SENSOR_BACK,
    SENSOR_BENDS,
    SENSOR_MIDS,
    SENSOR_NAMES,
    SENSOR_PALM,
    SENSOR_TIPS,
    NetworkSpec,
    default_spec,
    gene_bounds,
    gene_names,
    spec_from_dict,
    spec_from_vector,
    spec_to_dict,
    spec_to_vector,
)
from devrobot.rng import generator_state, set_generator_state

__all__ = [
    "FINGERS",
    "MAX_SIDE",
    "RECEPTOR_RANGE",
    "SCALAR_GENES",
    "SENSOR_BACK",
    "SENSOR_BENDS",
    "SENSOR_MIDS",
    "SENSOR_NAMES",
    "SENSOR_PALM",
    "SENSOR_TIPS",
    "LigandReceptorNetwork",
    "NetworkSpec",
    "affinity",
    "binding",
    "default_spec",
    "finger_commands",
    "finger_pressure",
    "gene_bounds",
    "gene_names",
    "receptor_match",
    "spec_from_dict",
    "spec_from_vector",
    "spec_to_dict",
    "spec_to_vector",
]

STATE_FORMAT = "devrobot.ligand_state/1"


def affinity(aff1, aff2, alpha: float) -> np.ndarray:
    """Eq. 4: a = exp(-alpha (aff1 - aff2)^2), broadcast over the inputs; in (0, 1]."""
    d = np.asarray(aff1, dtype=float) - np.asarray(aff2, dtype=float)
    return np.exp(-alpha * d * d)


def receptor_match(
    receptors_a: np.ndarray, receptors_b: np.ndarray, alpha: float, threshold: float
) -> np.ndarray:
    """(n_a, n_b) bool: units a_i and b_j express a slot pair with affinity >= threshold.

    receptors_a: (n_a, slots_a), receptors_b: (n_b, slots_b) receptor values.
    """
    a = np.asarray(receptors_a, dtype=float)
    b = np.asarray(receptors_b, dtype=float)
    aff = affinity(a[:, :, None, None], b[None, None, :, :], alpha)  # (n_a, s_a, n_b, s_b)
    return aff.max(axis=(1, 3)) >= threshold


def binding(receptors: np.ndarray, ligand: float, alpha: float, threshold: float) -> np.ndarray:
    """(n,) bool: the ligand binds some receptor slot of each unit (eq. 4 affinity >= threshold)."""
    return affinity(np.asarray(receptors, dtype=float), ligand, alpha).max(axis=1) >= threshold


def finger_pressure(sensor_field: np.ndarray) -> np.ndarray:
    """(5,) pressure of each finger = tip + middle sensor (thumb: tip), from the 16-input layout."""
    s = np.asarray(sensor_field, dtype=float)
    if s.shape != (len(SENSOR_NAMES),):
        raise ValueError(
            f"finger_pressure: expected the {len(SENSOR_NAMES)}-input sensor field "
            f"(SENSOR_NAMES), got shape {s.shape}"
        )
    p = s[list(SENSOR_TIPS)].copy()
    for f, m in enumerate(SENSOR_MIDS):
        if m is not None:
            p[f] += s[m]
    return p


def finger_commands(activities: np.ndarray) -> np.ndarray:
    """(n_fingers,) int in {-1, 0, +1}: contract (2f) minus extend (2f+1) activity of finger f.

    +1 closes the finger by one servo step, -1 opens it, 0 (both or neither) holds it.
    """
    a = np.asarray(activities)
    if a.ndim != 1 or a.size % 2:
        raise ValueError(f"finger_commands: expected an even-length 1-D array, got {a.shape}")
    return a[0::2].astype(np.int64) - a[1::2].astype(np.int64)


def _initial_weights(
    rng: np.random.Generator, mask: np.ndarray, mean: float, sigma: float
) -> np.ndarray:
    w = np.clip(rng.normal(mean, sigma, size=mask.shape), -1.0, 1.0)
    return np.where(mask, w, 0.0)


def _inverse_norm(weights: np.ndarray) -> np.ndarray:
    """1 / sum_i |w_i| per row, 0 for a row with no (nonzero) weight."""
    norm = np.abs(weights).sum(axis=1)
    out = np.zeros_like(norm)
    np.divide(1.0, norm, out=out, where=norm > 0)
    return out


class LigandReceptorNetwork:
    """Sensor -> hidden -> motor -> activities network grown from a `NetworkSpec`.

    After each `step`: `fired_random` / `fired_self` (motor neurons that fired randomly / by
    themselves, eq. 5), `n_motor`, `last_motor_output` (n_motor,) float 0/1, `last_activities`,
    `hidden_activity`, `motor_sigma`, `palm_signal` (True: explore ligand released),
    `finger_signals` (n_fingers,) int +1 reward / -1 punish / 0, `cycle`.
    Masks (post x pre): `mask_sensor_hidden`, `mask_hidden_motor`, `mask_motor_activity`.
    """

    def __init__(self, spec: NetworkSpec, rng: np.random.Generator) -> None:
        if not isinstance(spec, NetworkSpec):
            raise TypeError(f"spec must be a NetworkSpec, got {type(spec).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        self.spec = spec
        self.rng = rng
        alpha, thr = spec.affinity_alpha, spec.affinity_threshold
        sensor = np.asarray(spec.sensor_receptors)
        hidden = np.asarray(spec.hidden_receptors)
        motor = np.asarray(spec.motor_receptors)
        act = np.asarray(spec.activity_receptors)
        self.mask_sensor_hidden = receptor_match(hidden, sensor, alpha, thr)
        self.mask_hidden_motor = receptor_match(motor, hidden, alpha, thr)
        self.mask_motor_activity = receptor_match(act, motor, alpha, thr)
        # value-system bindings
        self.motor_binds_finger = np.stack(
            [binding(motor, lig, alpha, thr) for lig in spec.finger_ligands], axis=1
        )  # (n_motor, n_fingers)
        self.motor_binds_explore = binding(motor, spec.explore_ligand, alpha, thr)
        self.motor_binds_rest = binding(motor, spec.rest_ligand, alpha, thr)
        self.activity_binds_explore = binding(act, spec.explore_ligand, alpha, thr)
        self.activity_binds_rest = binding(act, spec.rest_ligand, alpha, thr)
        m, s = spec.weight_mean, spec.weight_sigma
        self._w_sh = _initial_weights(rng, self.mask_sensor_hidden, m, s)
        self._w_hm = _initial_weights(rng, self.mask_hidden_motor, m, s)
        self._w_ma = _initial_weights(rng, self.mask_motor_activity, m, s)
        self._inv_sh = _inverse_norm(self._w_sh)
        self._inv_ma = _inverse_norm(self._w_ma)
        self._act_has_input = self._inv_ma > 0
        self._mask_hm_f = self.mask_hidden_motor.astype(float)
        self._binds_finger_f = self.motor_binds_finger.astype(float)
        self._random_allowed = {True: self.motor_binds_explore, False: self.motor_binds_rest}
        self._silenced = {True: self.activity_binds_explore, False: self.activity_binds_rest}
        self.n_motor = spec.n_motor
        self._pressure_baseline: np.ndarray | None = None
        self.cycle = 0
        self.last_motor_output = np.zeros(spec.n_motor)
        self.last_activities = np.zeros(spec.n_activities)
        self.hidden_activity = np.zeros(spec.n_hidden)
        self.motor_sigma = np.full(spec.n_motor, 0.5)
        self.fired_random = 0
        self.fired_self = 0
        self.palm_signal = False
        self.finger_signals = np.zeros(spec.n_fingers, dtype=np.int64)

    # -- weights ----------------------------------------------------------------------------
    @property
    def weights_hidden_motor(self) -> np.ndarray:
        """(n_motor, n_hidden) copy of the learned weights, zero where there is no connection."""
        return self._w_hm.copy()

    @property
    def weights_sensor_hidden(self) -> np.ndarray:
        return self._w_sh.copy()

    @property
    def weights_motor_activity(self) -> np.ndarray:
        return self._w_ma.copy()

    # -- value system -----------------------------------------------------------------------
    def pressure_change(self, finger_pressure: np.ndarray) -> np.ndarray:
        """(n_fingers,) change p - b of each finger's pressure against the pressure neurons'
        memory b of previous readings; then b <- m b + (1 - m) p (m = spec.pressure_memory).
        The first reading only initialises b (change 0). `step` calls this itself when it is
        not given `finger_pressure_change`."""
        p = np.asarray(finger_pressure, dtype=float)
        if p.shape != (self.spec.n_fingers,):
            raise ValueError(
                f"pressure_change: expected ({self.spec.n_fingers},) finger pressures, "
                f"got shape {p.shape}"
            )
        if self._pressure_baseline is None:
            self._pressure_baseline = p.copy()
            return np.zeros_like(p)
        change = p - self._pressure_baseline
        m = self.spec.pressure_memory
        self._pressure_baseline = m * self._pressure_baseline + (1.0 - m) * p
        return change

    # -- one learning cycle -----------------------------------------------------------------
    def step(
        self,
        sensor_field: np.ndarray,
        palm_pressed: bool | None = None,
        finger_pressure_change: np.ndarray | None = None,
    ) -> np.ndarray:
        """One learning cycle; returns the (n_activities,) motor activities as float 0/1.

        sensor_field: (sensor_size,) inputs in [0, 1] (layout SENSOR_NAMES).
        palm_pressed: None -> sensor_field[palm] > spec.palm_threshold (16-input layout).
        finger_pressure_change: (n_fingers,) change of each finger's pressure since the
          pressure neurons' memory; None -> `pressure_change(finger_pressure(sensor_field))`.
        """
        spec = self.spec
        s = np.asarray(sensor_field, dtype=float)
        if s.shape != (spec.sensor_size,):
            raise ValueError(
                f"step: sensor_field must have shape ({spec.sensor_size},), got {s.shape}"
            )
        if not np.isfinite(s).all():
            raise ValueError("step: sensor_field has non-finite values")
        if palm_pressed is None:
            if spec.sensor_size != len(SENSOR_NAMES):
                raise ValueError("step: palm_pressed is needed when the sensor layout is not 16")
            palm_pressed = bool(s[SENSOR_PALM] > spec.palm_threshold)
        palm = bool(palm_pressed)
        if finger_pressure_change is None:
            change = self.pressure_change(finger_pressure(s))
        else:
            change = np.asarray(finger_pressure_change, dtype=float)
            if change.shape != (spec.n_fingers,):
                raise ValueError(
                    f"step: finger_pressure_change must have shape ({spec.n_fingers},), "
                    f"got {change.shape}"
                )

        # hidden: weighted mean of connected sensors through a thresholded sigmoid
        u = (self._w_sh @ s) * self._inv_sh
        h = 1.0 / (1.0 + np.exp(-spec.hidden_slope * (u - spec.hidden_threshold)))

        # value system: finger ligands released on a pressure rise (reward) or fall (punish)
        thr = spec.pressure_change_threshold
        rise, fall = change > thr, change < -thr
        signal = rise.astype(float) - spec.punish_ratio * fall
        self.finger_signals = rise.astype(np.int64) - fall.astype(np.int64)
        if spec.learning_rate > 0 and (rise.any() or fall.any()):
            post = (self._binds_finger_f @ signal) * self.last_motor_output
            if post.any():
                # Fig. 9: dw_ij = lr * r_i * O_i(t-1) * h_j(t) on existing connections
                self._w_hm += spec.learning_rate * np.outer(post, h) * self._mask_hm_f
                np.clip(self._w_hm, -1.0, 1.0, out=self._w_hm)

        # motor field, eq. 5
        sigma = 1.0 / (1.0 + np.exp(-spec.sigmoid_slope * (self._w_hm @ h)))
        self_fire = sigma >= spec.theta1
        mu = self.rng.random(spec.n_motor)
        fire_random = ~self_fire & self._random_allowed[palm] & (mu <= spec.theta2)
        out = (self_fire | fire_random).astype(float)

        # motor activities: weighted share of active inputs; the palm's ligand may silence one
        share = (self._w_ma @ out) * self._inv_ma
        active = (share >= spec.activity_threshold) & self._act_has_input & ~self._silenced[palm]
        activities = active.astype(float)

        self.hidden_activity = h
        self.motor_sigma = sigma
        self.last_motor_output = out
        self.last_activities = activities
        self.fired_self = int(self_fire.sum())
        self.fired_random = int(fire_random.sum())
        self.palm_signal = palm
        self.cycle += 1
        return activities.copy()

    # -- checkpoints ------------------------------------------------------------------------
    def state(self) -> dict:
        """JSON-ready state: spec, weights, last output, pressure memory, RNG, counters."""
        b = self._pressure_baseline
        return {
            "format": STATE_FORMAT,
            "spec": spec_to_dict(self.spec),
            "cycle": self.cycle,
            "weights_sensor_hidden": self._w_sh.tolist(),
            "weights_hidden_motor": self._w_hm.tolist(),
            "weights_motor_activity": self._w_ma.tolist(),
            "last_motor_output": self.last_motor_output.tolist(),
            "last_activities": self.last_activities.tolist(),
            "hidden_activity": self.hidden_activity.tolist(),
            "motor_sigma": self.motor_sigma.tolist(),
            "fired_self": self.fired_self,
            "fired_random": self.fired_random,
            "palm_signal": self.palm_signal,
            "finger_signals": self.finger_signals.tolist(),
            "pressure_baseline": None if b is None else b.tolist(),
            "rng": generator_state(self.rng),
        }

    def load_state(self, d: dict) -> None:
        """Restore `state()` output; the spec must equal this network's."""
        if d.get("format") != STATE_FORMAT:
            raise ValueError(f"load_state: format {d.get('format')!r}, expected {STATE_FORMAT!r}")
        if spec_from_dict(d["spec"]) != self.spec:
            raise ValueError("load_state: the checkpoint was made with a different NetworkSpec")
        spec = self.spec

        def array(key: str, shape: tuple[int, ...]) -> np.ndarray:
            a = np.asarray(d[key], dtype=float)
            if a.shape != shape:
                raise ValueError(f"load_state: {key} has shape {a.shape}, expected {shape}")
            if not np.isfinite(a).all():
                raise ValueError(f"load_state: {key} has non-finite values")
            return a

        weights = {}
        for key, mask in (
            ("weights_sensor_hidden", self.mask_sensor_hidden),
            ("weights_hidden_motor", self.mask_hidden_motor),
            ("weights_motor_activity", self.mask_motor_activity),
        ):
            w = array(key, mask.shape)
            if np.abs(w).max(initial=0.0) > 1.0:
                raise ValueError(f"load_state: {key} outside [-1, 1]")
            if np.any(w[~mask] != 0):
                raise ValueError(f"load_state: {key} has weights where there is no connection")
            weights[key] = w
        out = array("last_motor_output", (spec.n_motor,))
        self._w_sh = weights["weights_sensor_hidden"]
        self._w_hm = weights["weights_hidden_motor"]
        self._w_ma = weights["weights_motor_activity"]
        self._inv_sh = _inverse_norm(self._w_sh)
        self._inv_ma = _inverse_norm(self._w_ma)
        self._act_has_input = self._inv_ma > 0
        self.last_motor_output = out
        self.last_activities = array("last_activities", (spec.n_activities,))
        self.hidden_activity = array("hidden_activity", (spec.n_hidden,))
        self.motor_sigma = array("motor_sigma", (spec.n_motor,))
        self.fired_self = int(d["fired_self"])
        self.fired_random = int(d["fired_random"])
        self.palm_signal = bool(d["palm_signal"])
        self.finger_signals = np.asarray(d["finger_signals"], dtype=np.int64)
        b = d["pressure_baseline"]
        self._pressure_baseline = (
            None if b is None else array("pressure_baseline", (spec.n_fingers,))
        )
        self.cycle = int(d["cycle"])
        set_generator_state(self.rng, d["rng"])
