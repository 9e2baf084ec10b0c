"""Teseo's controller: a modular, growing actor-critic (Millán & Torras, §§4–6; SPEC §7).

The chapter's loop, step by step: :meth:`Controller.decide` classifies the situation (§4.1)
and either lets the winning module's output unit act (§4.2, eqs. 6.1–6.3) or the reflexes act
while growth puts the situation into a module (§6.1, §5.2); :meth:`Controller.learn` takes the
reinforcement and the next situation, computes the TD error and applies the learning
opportunity it falls into (§6.2 within expectations, §6.3 rather badly; §5.1 the critic, §5.3
tuning, §5.4 the weights); :meth:`Controller.end_trial` replays the path in reverse when the
goal was reached (§6.4). Each rule is a function of :mod:`teseo_bullet.learner.rules`; the
exemplars and modules live in :class:`teseo_bullet.learner.store.Store`; our extensions are
parts (:mod:`teseo_bullet.learner.extensions`) called through a few hooks, none in ``paper``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from teseo_bullet.angles import wrap_deg
from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import extensions, rules, snapshot
from teseo_bullet.learner.config import LearnerConfig
from teseo_bullet.learner.records import Decision, DecisionKind, Greedy, Learning, Opportunity, Pending
from teseo_bullet.learner.store import Store

# The opportunity a reflex step is reported as, by the reason the reflexes acted.
_REFLEX_OPPORTUNITY = {DecisionKind.REFLEX: Opportunity.UNEXPERIENCED, DecisionKind.TAKEOVER: Opportunity.TAKEOVER,
                       DecisionKind.VETO: Opportunity.VETOED}
_HOOKS = ("on_decide", "takes_over", "keeps_prototype", "vetoes", "holds", "pass_on", "defers", "judge",
          "on_penalty", "on_badly", "on_step", "end_trial_first", "before_replay", "replay_run", "replay_judge",
          "after_replay", "trial_closed")


class Controller:
    """The modular growing actor-critic.

    Call order per trial: ``decide`` → ``learn`` for every step, then ``end_trial``.
    """

    def __init__(self, config: LearnerConfig | None = None, rng: np.random.Generator | None = None) -> None:
        self._config = LearnerConfig() if config is None else config
        if not isinstance(self._config, LearnerConfig):
            raise ConfigError(f"Controller: config must be a LearnerConfig, got {type(config).__name__}")
        # None means a fixed seed, never OS entropy: the learner is reproducible by default.
        self._rng = np.random.default_rng(0) if rng is None else rng
        self.store = Store(self._config)
        # §6.4's triples (j(t), α(t), z(t+1)) of the current trial.
        self.path_module: list[int] = []
        self.path_action: list[float] = []
        self.path_z: list[float] = []
        self._pending: Pending | None = None
        self._parts = extensions.parts_for(self._config, self.store)
        self._hooks: dict[str, list[Callable[..., Any]]] = {
            name: [getattr(p, name) for p in self._parts if hasattr(p, name)] for name in _HOOKS}
        self.store.masks = [p.mask for p in self._parts if hasattr(p, "mask")]
        self._carry = self.part(extensions.ModuleTransitions)
        self._settle = self.part(extensions.SettledRoutes)
        rate = self.part(extensions.ReplayRate)
        self._replay_beta = None if rate is None else rate.replay_rate
        self._x_shape = (self._config.n_inputs,)

    def part(self, cls: type) -> Any:
        """The extension of class ``cls`` this controller runs, or None."""
        return next((p for p in self._parts if isinstance(p, cls)), None)

    # ------------------------------------------------------------------ read-only state
    @property
    def config(self) -> LearnerConfig:
        return self._config

    @property
    def rng(self) -> np.random.Generator:
        """The exploration generator (eq. 6.2)."""
        return self._rng

    @property
    def parts(self) -> tuple[str, ...]:
        """The config fields of the extensions this controller runs (none in ``paper``)."""
        return tuple(p.field for p in self._parts)

    @property
    def n_exemplars(self) -> int:
        """Number of exemplars, including those that belong to no module."""
        return self.store.n_e

    @property
    def n_modules(self) -> int:
        return self.store.n_m

    @staticmethod
    def _ro(a: np.ndarray) -> np.ndarray:
        view = a.view()
        view.flags.writeable = False
        return view

    @property
    def centres(self) -> np.ndarray:
        """(n_exemplars, n_inputs) exemplar centres v_jk (read-only view)."""
        return self._ro(self.store.centres[: self.store.n_e])

    @property
    def exemplar_module(self) -> np.ndarray:
        """(n_exemplars,) module of each exemplar, −1 for none (read-only view)."""
        return self._ro(self.store.ex_module[: self.store.n_e])

    @property
    def weights(self) -> np.ndarray:
        """(n_exemplars,) weights w_jk, degrees (read-only view)."""
        return self._ro(self.store.weights[: self.store.n_e])

    @property
    def radius(self) -> np.ndarray:
        """(n_exemplars,) receptive-field width of each exemplar (read-only view)."""
        return self._ro(self.store.radius[: self.store.n_e])

    @property
    def b(self) -> np.ndarray:
        return self._ro(self.store.b[: self.store.n_m])

    @property
    def d(self) -> np.ndarray:
        return self._ro(self.store.d[: self.store.n_m])

    @property
    def c(self) -> np.ndarray:
        return self._ro(self.store.c[: self.store.n_m])

    @property
    def settled(self) -> np.ndarray:
        """(n_modules,) whether each module has settled (``LearnerConfig.settle_factor``; read-only view)."""
        if self._settle is None:
            return self._ro(np.zeros(self.store.n_m, dtype=bool))
        return self._ro(self.store.settled[: self.store.n_m])

    @property
    def pa_deg(self) -> np.ndarray:
        """(n_modules,) prototypical actions, degrees in [−180, 180)."""
        return self._idx_to_deg(self.store.pa[: self.store.n_m])

    @property
    def path_length(self) -> int:
        """Number of (j, α, z) triples stored for the current trial's replay."""
        return len(self.path_module)

    def path(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The current trial's (j(t), α(t), z(t+1)) triples, oldest first, as copies."""
        return (np.array(self.path_module, dtype=np.int64), np.array(self.path_action, dtype=np.float64),
                np.array(self.path_z, dtype=np.float64))

    def tables(self) -> dict[str, dict[str, np.ndarray]]:
        """Plain copies of the state: ``{"modules": {...}, "exemplars": {...}}`` for DataFrames.

        modules: id, b, d, c, pa_deg, settled, n_exemplars. exemplars: id, module, weight, radius,
        centre (an (n, n_inputs) array) and v_00 … v_{n_inputs−1} (its columns).
        """
        st = self.store
        n_e, n_m = st.n_e, st.n_m
        module = st.ex_module[:n_e].copy()
        counts = np.bincount(module[module >= 0], minlength=n_m)[:n_m].astype(np.int64)
        centre = st.centres[:n_e].copy()
        exemplars: dict[str, np.ndarray] = {
            "id": np.arange(n_e, dtype=np.int64),
            "module": module,
            "weight": st.weights[:n_e].copy(),
            "radius": st.radius[:n_e].copy(),
            "centre": centre,
        }
        for k in range(self._config.n_inputs):
            exemplars[f"v_{k:02d}"] = centre[:, k].copy()
        modules = {
            "id": np.arange(n_m, dtype=np.int64),
            "b": st.b[:n_m].copy(),
            "d": st.d[:n_m].copy(),
            "c": st.c[:n_m].copy(),
            "pa_deg": self.pa_deg.copy(),
            "settled": self.settled.copy(),
            "n_exemplars": counts,
        }
        return {"modules": modules, "exemplars": exemplars}

    # ------------------------------------------------------------------ helpers
    def _idx_to_deg(self, idx: np.ndarray) -> np.ndarray:
        return wrap_deg(idx.astype(np.float64) * self._config.direction_step_deg)

    def _reflex_idx(self, reflex_action_deg: float) -> int:
        idx = rules.nearest_direction(reflex_action_deg, self._config)
        off = abs(wrap_deg(reflex_action_deg - idx * self._config.direction_step_deg))
        if not math.isfinite(reflex_action_deg) or off > 1e-6:
            raise ValueError(
                f"reflex_action_deg must be one of the {self._config.n_directions} prototypical directions "
                f"(multiples of {self._config.direction_step_deg}°), got {reflex_action_deg!r}")
        return idx

    def _check_x(self, x: Any, name: str) -> np.ndarray:
        arr = np.asarray(x, dtype=np.float64)
        if arr.shape != self._x_shape:
            raise ValueError(f"{name} must have shape ({self._config.n_inputs},), got {arr.shape}")
        if not math.isfinite(float(arr.sum())):  # one reduction catches NaN and infinity
            raise ValueError(f"{name} contains NaN or infinity")
        return arr

    def keeps_prototype(self, j: int) -> bool:
        """Whether module j keeps pa_j whatever happens (a settled module, ``settle_factor``)."""
        hooks = self._hooks["keeps_prototype"]
        return bool(hooks) and any(hook(j) for hook in hooks)

    def critic(self, j: int, delta: float, beta: float | None = None) -> None:
        """Eq. 6.5 on module j, with β(δ) unless given: the only place b changes."""
        if beta is None:
            beta = rules.critic_rate(delta, self._config)
        self.store.b[j] = rules.critic(float(self.store.b[j]), delta, beta)

    def _shrink(self, j: int) -> None:
        """§6.2 penalty, §6.3: d_j −= 0.1 while d_j > k_d/2."""
        if self.store.d[j] > self._config.d_floor:
            self.store.set_d(j, rules.shrink(float(self.store.d[j]), self._config))

    def activations(self, x: Any) -> np.ndarray:
        """(n_exemplars,) activation a_jk ∈ [0, 1] of every exemplar for situation x (no side effects)."""
        x = self._check_x(x, "x")
        st = self.store
        out = np.zeros(st.n_e)
        cand, dist = st.near(x, 0.0)
        out[cand] = rules.activation(dist, st.radius[cand], self._config.activation)
        return out

    # ------------------------------------------------------------------ decide (§4, §6.1)
    def decide(self, x: Any, reflex_action_deg: float, reflex: str | None, b_estimate: float) -> Decision:
        """Choose the action for situation ``x`` (§4, §6.1).

        ``reflex_action_deg`` and ``reflex`` are the reflexes' proposal for this situation
        (used only when no module classifies it); ``b_estimate`` is the no-module estimate of
        b for it (initialises b of a module founded by growth).
        """
        if self._pending is not None:
            raise RuntimeError("Controller.decide called twice without learn in between")
        x = self._check_x(x, "x")
        cfg, st = self._config, self.store
        for hook in self._hooks["on_decide"]:
            hook(self, b_estimate)
        # §4.1, screened wide enough for growth's overlap test too (one pass serves both).
        extra = 0.0 if cfg.growth_overlap == "centre" else cfg.k_d
        cl = st.classify(x, extra, cached=True)
        j = int(st.ex_module[cl.winner]) if cl.winner >= 0 else -1
        if self._hooks["takes_over"] and any(hook(self) for hook in self._hooks["takes_over"]):
            return self._reflex_step(x, reflex_action_deg, reflex, b_estimate, cl.cand, cl.dist, -1,
                                     DecisionKind.TAKEOVER)
        if j < 0:
            return self._reflex_step(x, reflex_action_deg, reflex, b_estimate, cl.cand, cl.dist, cl.winner,
                                     DecisionKind.REFLEX)
        # §4.2: the winner's active exemplars feed the output unit.
        active_mod, members, a_j = st.members(cl, j)
        if self.keeps_prototype(j):
            source = j
        else:
            source = rules.prototype_module(int(st.c[j]), j, active_mod, st.b, cfg)   # the k_exp rule
        pa_idx = int(st.pa[source])
        pa_deg = wrap_deg(pa_idx * cfg.direction_step_deg)
        mu = rules.output_mean(st.weights[members], a_j)                # eq. 6.1
        sigma = cfg.sigma_of(int(st.c[j]))                               # σ (or σ²) ∝ c_j
        l = rules.sample_l(mu, sigma, self._rng)                         # eq. 6.2
        s = rules.deviation(l, cfg.s_max_deg)                            # eq. 6.3
        action = rules.action(pa_deg, s)
        if self._hooks["vetoes"] and any(hook(self, x, action) for hook in self._hooks["vetoes"]):
            return self._reflex_step(x, reflex_action_deg, reflex, b_estimate, cl.cand, cl.dist, -1,
                                     DecisionKind.VETO)
        self._pending = Pending(DecisionKind.NETWORK, j, action, x.copy(), members, a_j, l, mu, sigma)
        return Decision(action_deg=action, prototype_deg=pa_deg, exploration_deg=s, mu=mu, sigma=sigma, l=l,
                        module=j, source="network", reflex=None, b_value=float(st.b[j]), prototype_module=source)

    def _reflex_step(self, x: np.ndarray, reflex_action_deg: float, reflex: str | None, b_estimate: float,
                     cand: np.ndarray, dist: np.ndarray, winner: int, kind: DecisionKind) -> Decision:
        """§6.1 / §5.2: the reflex acts and growth puts the situation into a module."""
        cfg, st = self._config, self.store
        reflex_action_deg = float(reflex_action_deg)
        pa_idx = self._reflex_idx(reflex_action_deg)
        if not math.isfinite(float(b_estimate)):
            raise ValueError(f"b_estimate must be finite, got {b_estimate!r}")
        if winner >= 0:
            # The most active exemplar belongs to no module (§6.3): it is the one growth assigns.
            new_v = st.centres[winner].copy()
            new_r = float(st.radius[winner])
            cand, dist = st.near(new_v, 0.0 if cfg.growth_overlap == "centre" else new_r)
        else:
            new_v, new_r = x, cfg.k_d
        # §6.3: an e_u left by module j's 'rather badly' step "needs to be classified into a
        # different module", so growth does not put it back into j (reclassify_elsewhere).
        exclude = int(st.ex_judged[winner]) if winner >= 0 and cfg.reclassify_elsewhere else -1
        m = rules.growth_target(cand, dist, st.ex_module, st.d, st.pa, pa_idx, new_r, cfg, exclude,   # §5.2
                                lambda j: st.member_distances(j, new_v))
        if m < 0:
            m = st.add_module(float(b_estimate), pa_idx)
        if winner >= 0:
            st.ex_module[winner] = m
            st.radius[winner] = st.d[m]
        else:
            st.add_exemplar(new_v, m, float(st.d[m]))
        action = wrap_deg(reflex_action_deg)
        self._pending = Pending(kind, m, action, x.copy(), np.empty(0, dtype=np.int64), np.empty(0),
                                math.nan, math.nan, math.nan)
        return Decision(action_deg=action, prototype_deg=wrap_deg(pa_idx * cfg.direction_step_deg),
                        exploration_deg=0.0, mu=math.nan, sigma=math.nan, l=math.nan, module=-1,
                        source="reflex", reflex=reflex, b_value=float(st.b[m]), prototype_module=-1)

    # ------------------------------------------------------------------ learn (§5, §6.1–6.3)
    def learn(self, z: float, x_next: Any, b_estimate_next: float) -> Learning:
        """Learn from the reinforcement z(t+1) of the last decision and the next situation (§5, §6)."""
        p = self._pending
        if p is None:
            raise RuntimeError("Controller.learn called without a decision to learn from")
        z = float(z)
        if not math.isfinite(z):
            raise ValueError(f"z must be finite, got {z!r}")
        x_next = self._check_x(x_next, "x_next")
        st = self.store
        j = p.module
        b_decided = float(st.b[j])   # b_j(t) as decided, before this step's learning
        # b_i(t): b of the module i winning the next situation, else the no-module estimate (§5.1).
        winner = st.classify(x_next, keep=True).winner
        i = int(st.ex_module[winner]) if winner >= 0 else -1
        if not math.isfinite(float(b_estimate_next)):
            raise ValueError(f"b_estimate_next must be finite, got {b_estimate_next!r}")
        b_next = float(st.b[i]) if i >= 0 else float(b_estimate_next)
        if self._hooks["holds"] and any(hook(self, p, z, i) for hook in self._hooks["holds"]):
            return self._close_step(p, z, z, Opportunity.CONTINUED, b_decided)
        z_total = z + (self._carry.take() if self._carry is not None else 0.0)
        for hook in self._hooks["pass_on"]:
            hook(self, p, z_total, b_next, i, x_next)
        if self._hooks["defers"] and any(hook(self, p, z_total, i) for hook in self._hooks["defers"]):
            return self._close_step(p, z, math.nan, Opportunity.BRIDGED, b_decided)
        delta = rules.td_error(z_total, b_next, float(st.b[j]))   # eq. 6.5's bracket
        if p.kind != DecisionKind.NETWORK:
            # §6.1: the module growth put the situation into is j(t); only its b learns.
            self.critic(j, delta)                                                       # eq. 6.5
            opportunity = _REFLEX_OPPORTUNITY[p.kind]
        else:
            opportunity = self.judge(p, delta, x_next)
        return self._close_step(p, z, delta, opportunity, b_decided)

    def judge(self, p: Pending, delta: float, x_next: np.ndarray | None) -> Opportunity:
        """§6.2 / §6.3 for a network decision p with TD error δ; returns the opportunity."""
        cfg, st = self._config, self.store
        j = p.module
        for hook in self._hooks["judge"]:
            replaced = hook(self, p, delta)
            if replaced is not None:
                return replaced
        if delta >= cfg.k_z:
            # §6.2, performing within expectations: (i) tune, (ii) AS weights, (iii) TD(0), (iv) d, c, pa.
            opportunity = Opportunity.WITHIN
            members, a = p.members, p.act
            v = rules.tune(st.centres[members], a, p.x, cfg.eta)                      # eq. 6.6
            st.centres[members] = v
            st.sqnorm[members] = np.add.reduce(v * v, axis=1)
            st.refresh_distances(x_next, members, v)
            if p.sigma > 0.0:   # σ = 0: l = μ, eq. 6.8's numerator is 0; ε = 0 (its limit in mean)
                st.weights[members] += rules.weight_step(a, p.l, p.mu, p.sigma, delta, cfg)   # eqs. 6.7–6.8
            self.critic(j, delta)                                                       # eq. 6.5
            if rules.is_reward(delta, cfg):
                st.set_d(j, rules.widen(float(st.d[j]), cfg))
                st.c[j] = 0
                st.pa[j] = rules.closer_prototype(p.action_deg, int(st.pa[j]), cfg)
            else:
                st.c[j] += 1
                self._shrink(j)
                for hook in self._hooks["on_penalty"]:
                    opportunity = hook(self, p) or opportunity
        else:
            # §6.3, performing rather badly: shrink the module, leave an exemplar of no module at x.
            opportunity = Opportunity.BADLY
            if cfg.critic_when_badly:
                self.critic(j, delta)                                                   # eq. 6.5 (§5.1)
            self._shrink(j)
            width = float(st.d[j]) if cfg.unassigned_radius == "module" else cfg.u_radius
            e = st.add_exemplar(p.x, -1, width, judged=j)
            for hook in self._hooks["on_badly"]:
                hook(self, e, j)
        return opportunity

    def _close_step(self, p: Pending, z: float, delta: float, opportunity: Opportunity, b_decided: float) -> Learning:
        """Record the step on the replay path, clear the pending decision, report it."""
        for hook in self._hooks["on_step"]:
            hook(self, p, b_decided)
        j = p.module
        self.path_module.append(j)
        self.path_action.append(p.action_deg)
        self.path_z.append(z)
        self._pending = None
        return Learning(td_error=delta, opportunity=opportunity, b_value=float(self.store.b[j]), module=j)

    # ------------------------------------------------------------------ end of trial (§6.4)
    def end_trial(self, reached: bool) -> None:
        """Close a trial: on reaching the goal replay the path in reverse (§6.4); clear it."""
        for hook in self._hooks["end_trial_first"]:
            hook(self, reached)
        if reached:
            for hook in self._hooks["before_replay"]:
                hook(self)
            self._replay()
            for hook in self._hooks["after_replay"]:
                hook(self)
        self.path_module.clear()
        self.path_action.clear()
        self.path_z.clear()
        self._pending = None
        for hook in self._hooks["trial_closed"]:
            hook(self)

    def _replay(self) -> None:
        """§6.4, from the last step back to the first, pa_j before b_j at every step.

        δ = z(t+1) + b_{j(t+1)} − b_{j(t)} with b_{j(t+1)} already replayed (0 after the last
        step: the goal ends the task). If δ ≥ k_z, pa_j moves to the prototype α(t) is closer
        to; then b_j ← b_j + β δ (eq. 6.5).
        """
        cfg, st = self._config, self.store
        run = self._hooks["replay_run"][0] if self._hooks["replay_run"] else None
        judge = self._hooks["replay_judge"][0] if self._hooks["replay_judge"] else None
        v_next = 0.0
        t = len(self.path_module) - 1
        while t >= 0:
            j = self.path_module[t]
            last = t
            if run is None:
                z = self.path_z[t]
            else:
                t, z = run(self, t)
            delta = rules.td_error(z, v_next, float(st.b[j]))
            if judge is None:
                judged, action = delta, self.path_action[t]
            else:
                judged, action = judge(self, t, last, z, v_next)
            if judged >= cfg.k_z and not self.keeps_prototype(j):
                st.pa[j] = rules.closer_prototype(action, int(st.pa[j]), cfg)
            self.critic(j, delta, self._replay_beta)                                    # eq. 6.5
            v_next = float(st.b[j])
            t -= 1

    # ------------------------------------------------------------------ maps
    def greedy(self, X: Any) -> Greedy:
        """Exploration-free answers for N situations (N, n_inputs), without side effects.

        Each row is classified by ``Store.classify``, as ``decide`` classifies, and μ is eq.
        6.1 over the winner's active exemplars; the action is pa_j + clip(μ) (the k_exp
        prototype switch and σ are exploration, so they are left out). Rows where the reflexes
        would act get module −1 and NaN angles.
        """
        X = np.asarray(X, dtype=np.float64)
        n_in = self._config.n_inputs
        if X.ndim != 2 or X.shape[1] != n_in:
            raise ValueError(f"X must have shape (N, {n_in}), got {X.shape}")
        st = self.store
        module = np.full(X.shape[0], -1, dtype=np.int64)
        mu = np.full(X.shape[0], np.nan)
        for k in range(X.shape[0]):
            cl = st.classify(np.ascontiguousarray(X[k]))
            j = int(st.ex_module[cl.winner]) if cl.winner >= 0 else -1
            if j >= 0:
                _, members, a_j = st.members(cl, j)
                module[k], mu[k] = j, rules.output_mean(st.weights[members], a_j)   # eq. 6.1
        ok = module >= 0
        proto = np.full(X.shape[0], np.nan)
        proto[ok] = self._idx_to_deg(st.pa[module[ok]])
        s = np.clip(mu, -self._config.s_max_deg, self._config.s_max_deg)
        action = np.where(ok, wrap_deg(proto + s), np.nan)
        return Greedy(module=module, prototype_deg=proto, mu_deg=mu, action_deg=action)

    # ------------------------------------------------------------------ construction from arrays
    @classmethod
    def from_arrays(cls, config: LearnerConfig | None = None, *, centres: Any, exemplar_module: Any, weights: Any,
                    b: Any, d: Any, c: Any, pa_deg: Any, settled: Any = None,
                    rng: np.random.Generator | None = None) -> Controller:
        """A controller with the given exemplars and modules (e.g. for hand-built maps in tests).

        centres (n, n_inputs) in any real values; exemplar_module (n,) ints in [−1, n_modules);
        weights (n,) degrees; b, d, c, pa_deg (n_modules,) with d > 0, c ≥ 0 integers and
        pa_deg multiples of 360/n_directions; settled (n_modules,) booleans, default all False
        (True needs a config with settled routes). Exemplars of module −1 get width ``u_radius``
        (k_d when ``unassigned_radius`` is ``"module"``: no module judged them).
        Raises ``ConfigError`` naming the offending argument.
        """
        ctl = cls(config, rng)
        ctl._load_arrays(centres, exemplar_module, weights, b, d, c, pa_deg, where="Controller.from_arrays")
        if settled is not None:
            ctl.set_settled(settled, where="Controller.from_arrays")
        return ctl

    def set_settled(self, settled: Any, *, where: str, error: type[Exception] = ConfigError) -> None:
        """The settled flags of every module (``settle_factor``), checked; ``error`` on bad input."""
        arr = np.asarray(settled)
        n_m = self.store.n_m
        if arr.shape != (n_m,) or not (arr.dtype == bool or arr.size == 0):
            raise error(f"{where}: settled must be {n_m} booleans, got shape {arr.shape} dtype {arr.dtype}")
        if self._settle is None:
            if arr.any():
                raise error(f"{where}: settled modules need settle_factor, settle_anchor or settle_reclaim")
            return
        self.store.settled[:n_m] = arr

    def _load_arrays(self, centres: Any, exemplar_module: Any, weights: Any, b: Any, d: Any, c: Any, pa_deg: Any,
                     *, where: str) -> None:
        self.store.load_checked(centres, exemplar_module, weights, b, d, c, pa_deg, where=where)
        defer = self.part(extensions.DeferNewExemplars)
        if defer is not None:
            defer.first = self.store.n_e   # given exemplars count as learned before this trial

    # ------------------------------------------------------------------ snapshots
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the whole learner to one ``.npz`` file (no pickle), atomically
        (:func:`teseo_bullet.learner.snapshot.save`)."""
        snapshot.save(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Controller:
        """Read a snapshot written by :meth:`save`; it continues exactly as the saved one would.

        Raises ``DatasetError`` naming the file when it is missing or malformed.
        """
        return snapshot.load(cls, path)
