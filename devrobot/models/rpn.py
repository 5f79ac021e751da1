"""The classified reinforced probability net (RPN) of seed 002 §4.2.3 (Figs. 4-14, 4-15).

Two layers and a neuron selector: the hardness class H(x) (from the competitive network)
selects one set of z action neurons; action neuron j of class h has the merit

    M_h(a_j) = σ(w_hj)                         σ the logistic sigmoid (eq. 4.8)

and the stochastic action selector (SAS) draws action j with probability M_h(a_j) / Σ_k M_h(a_k).
Weights start at 0, so every action starts at M = 0.5, equally likely (as in the thesis). One
learning step (the algorithm of §4.2.3):

    a  <- SAS(M_h(A));  perform a;  S(x) <- slip network output on the grasp's sensing
    r  =  -2 S(x) + 1                                            (reward in [-1, 1])
    RC =  M_h(A) + ξ r e_a        (the reinforced correction: only the chosen action's
                                   component moves; ξ is the damping constant)
    w_hj <- w_hj + η (RC_j - M_hj) M_hj (1 - M_hj)   (back-propagating RC through σ, eq. 4.11)

i.e. Δw_ha = η ξ r M_ha (1 - M_ha). Grasping is one-way (open -> close), so there is no next
state: this is the one-step case (γ = 0) of the Q-learning update of eqs. 4.17-4.18, with the
gain β_n = η M (1 - M), which shrinks as a merit saturates.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["ClassifiedRPN", "reward_from_slip"]


def reward_from_slip(slip_output: float) -> float:
    """r = -2 S(x) + 1 for a slip network output S(x) in [0, 1]."""
    if not 0.0 <= slip_output <= 1.0:
        raise ValueError(f"slip output must be in [0, 1], got {slip_output}")
    return -2.0 * float(slip_output) + 1.0


class ClassifiedRPN:
    """Per hardness class, `n_actions` merits; `learning_rate` η, `damping` ξ.

    `weights` (n_classes, n_actions) are the synaptic weights of Fig. 4-17; `merits()` their
    sigmoids; `probabilities(h)` the SAS distribution; `update(h, a, r)` one learning step.
    """

    def __init__(
        self, n_classes: int = 6, n_actions: int = 8, learning_rate: float = 1.0,
        damping: float = 1.0,
    ) -> None:  # fmt: skip
        if n_classes < 1 or n_actions < 1:
            raise ValueError("n_classes and n_actions must be >= 1")
        self.n_classes = n_classes
        self.n_actions = n_actions
        self.learning_rate = learning_rate
        self.damping = damping
        self.weights = np.zeros((n_classes, n_actions))

    def merits(self, h: int | None = None) -> np.ndarray:
        """M(A) = σ(w) of class `h` (n_actions,), or of every class."""
        w = self.weights if h is None else self.weights[self._check(h)]
        return 1.0 / (1.0 + np.exp(-w))

    def probabilities(self, h: int) -> np.ndarray:
        """The stochastic action selector's distribution M_h(a_j) / Σ_k M_h(a_k)."""
        m = self.merits(h)
        return m / m.sum()

    def choose(self, h: int, rng: np.random.Generator) -> int:
        return int(rng.choice(self.n_actions, p=self.probabilities(h)))

    def choose_learned(self, h: int, rng: np.random.Generator, margin: float = 0.05) -> int:
        """After learning: one of the actions whose merit is within `margin` of the best, drawn
        equally ("if multiple actions can accomplish the grasp, the output actions are equally
        divided among them", §4.2.3)."""
        m = self.merits(h)
        candidates = np.flatnonzero(m >= m.max() - margin)
        return int(rng.choice(candidates))

    def best(self, h: int) -> int:
        """The action of largest merit (ties: the lowest index)."""
        return int(np.argmax(self.weights[self._check(h)]))

    def update(self, h: int, action: int, reward: float) -> np.ndarray:
        """One step: RC = M(A) + ξ r e_a back-propagated through σ; returns Δw of class h."""
        h = self._check(h)
        if not 0 <= action < self.n_actions:
            raise ValueError(f"action must be in 0..{self.n_actions - 1}, got {action}")
        m = self.merits(h)
        rc = m.copy()
        rc[action] += self.damping * reward  # RC = M(A) + ξ r (on the chosen action)
        change = self.learning_rate * (rc - m) * m * (1.0 - m)  # δ of eq. 4.11, input 1
        self.weights[h] += change
        return change

    def learn(
        self, h: int, trials: int, act: Callable[[int, int], float], rng: np.random.Generator
    ) -> dict:
        """`trials` steps on class h; `act(action, trial)` performs the action, returns r.
        Returns {"actions", "rewards", "weights" (trials + 1, n_actions)} of the run."""
        actions, rewards, weights = [], [], [self.weights[h].copy()]
        for trial in range(trials):
            action = self.choose(h, rng)
            reward = float(act(action, trial))
            self.update(h, action, reward)
            actions.append(action)
            rewards.append(reward)
            weights.append(self.weights[h].copy())
        return {"actions": actions, "rewards": rewards, "weights": np.array(weights)}

    def _check(self, h: int) -> int:
        if not 0 <= int(h) < self.n_classes:
            raise ValueError(f"hardness class must be in 0..{self.n_classes - 1}, got {h}")
        return int(h)

    def to_dict(self) -> dict:
        return {
            "n_classes": self.n_classes, "n_actions": self.n_actions,
            "learning_rate": self.learning_rate, "damping": self.damping,
            "weights": self.weights.tolist(),
            "probabilities": [self.probabilities(h).tolist() for h in range(self.n_classes)],
        }  # fmt: skip
