"""Our extensions of the chapter's learner, each one part (docs/learner.md, "Extensions (ours)").

Every extension is off in the ``paper`` preset. An extension is a small class that implements
only the hooks it needs; the controller (:mod:`teseo_bullet.learner.controller`) calls a hook
only on the parts that define it, in the order :func:`parts_for` builds them. A part owns its
state and writes and reads its own snapshot arrays and metadata keys.

The hooks (all optional; ``ctl`` is the controller, ``p`` the pending decision):

- ``on_decide(ctl, b)``: a decision starts; b is the no-module estimate b̂ for it.
- ``takes_over(ctl)``: True, the reflexes act whatever the network knows.
- ``keeps_prototype(j)``: True, module j keeps pa_j (no k_exp switch, no pa change).
- ``vetoes(ctl, x, α)``: True, the network's move α is refused and the reflexes act.
- ``mask(store, cand, act)``: zero the activations of exemplars that may not classify yet.
- ``holds(ctl, p, z, i)``: True, no transition yet (the step is 'continued'); ``take()`` then
  gives the z held to the step that closes it.
- ``pass_on(ctl, p, z, b_i, i, x')``: before the TD error of a step.
- ``defers(ctl, p, z, i)``: True, the step is judged later (it is 'bridged').
- ``judge(ctl, p, δ)``: an opportunity to replace §6.2/§6.3's judgement, or None.
- ``on_penalty(ctl, p)``: after §6.2's penalty; an opportunity to report instead, or None.
- ``on_badly(ctl, e, j)``: §6.3 left exemplar e after module j's step.
- ``on_step(ctl, p, b)``: the step goes on the replay path (b: b_j as decided).
- ``end_trial_first(ctl, reached)``: the trial ends, before anything else.
- ``before_replay(ctl)`` / ``after_replay(ctl)``: the goal is reached, around §6.4's replay.
- ``replay_run(ctl, t)``: (first t, z) of the replayed transition ending at step t.
- ``replay_judge(ctl, first, last, z, v)``: (judged δ, action) for §6.4's pa rule.
- ``replay_rate`` (an attribute): β of the replay's eq. 6.5, instead of β(δ).
- ``trial_closed(ctl)``: the trial's bookkeeping is cleared.
- ``save(meta, arrays)`` / ``load(ctl, meta, arrays, where)``: its snapshot keys.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from teseo_bullet.errors import DatasetError
from teseo_bullet.learner import rules
from teseo_bullet.learner.config import LearnerConfig
from teseo_bullet.learner.records import DecisionKind, Opportunity, Pending
from teseo_bullet.task import reflexes as _reflexes
from teseo_bullet.task.situation import SituationConfig, ranges_m

if TYPE_CHECKING:
    from teseo_bullet.learner.controller import Controller
    from teseo_bullet.learner.store import Store


class Part:
    """Base of the extensions: its name is the config field that turns it on."""

    field = ""

    def save(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Add this part's metadata keys and arrays to a snapshot."""

    def load(self, ctl: Controller, meta: dict[str, Any], arrays: dict[str, np.ndarray], where: str) -> None:
        """Restore this part's state from a snapshot (keys it does not find: a fresh state)."""


# ---------------------------------------------------------------------------------------------
class ModuleTransitions(Part):
    """``td_mode = 'module'``: a transition is a change of module, not a step.

    While the same module wins the next situation (and the step did not alone cost less than
    k_z: a collision or an emergency always ends it), nothing is judged and z accumulates; the
    step that changes module is judged with the summed z. The goal replay does the same with
    each run of one module's steps. Why: a module that wins consecutive steps would otherwise
    judge itself at each, δ = z ≤ 0, a penalty per step that grows c_j along straight runs.
    """

    field = "td_mode"

    def __init__(self, config: LearnerConfig) -> None:
        self.k_z = config.k_z
        self.carry_z = 0.0

    def holds(self, ctl: Controller, p: Pending, z: float, i: int) -> bool:
        if i == p.module and z >= self.k_z:
            self.carry_z += z
            return True
        return False

    def take(self) -> float:
        """The z held so far, for the step that closes the transition (and hold nothing)."""
        carry, self.carry_z = self.carry_z, 0.0
        return carry

    def replay_run(self, ctl: Controller, t: int) -> tuple[int, float]:
        path_module, path_z = ctl.path_module, ctl.path_z
        j, z = path_module[t], path_z[t]
        while t > 0 and path_module[t - 1] == j:
            t -= 1
            z += path_z[t]
        return t, z

    def trial_closed(self, ctl: Controller) -> None:
        self.carry_z = 0.0

    def save(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        meta["carry_z"] = self.carry_z

    def load(self, ctl: Controller, meta: dict[str, Any], arrays: dict[str, np.ndarray], where: str) -> None:
        self.carry_z = float(meta.get("carry_z", 0.0))


# ---------------------------------------------------------------------------------------------
class BridgeReflexes(Part):
    """``bridge_reflexes``: a network step into a situation no module knows is judged when the
    reflexes hand the robot back to a module (δ = the reflex steps' z summed + b of that module
    − b_j), not at once against b̂. Why: b̂ of unknown ground is a guess that made most such
    steps 'rather badly'."""

    field = "bridge_reflexes"

    def __init__(self) -> None:
        self.waiting: Pending | None = None
        self.z = 0.0

    def _close(self, ctl: Controller, b_next: float, x_next: np.ndarray | None) -> None:
        q, self.waiting = self.waiting, None
        delta = rules.td_error(self.z, b_next, float(ctl.store.b[q.module]))
        self.z = 0.0
        ctl.judge(q, delta, x_next)

    def pass_on(self, ctl: Controller, p: Pending, z_total: float, b_next: float, i: int,
                x_next: np.ndarray) -> None:
        if self.waiting is None:
            return
        # The reflex steps cost the waiting transition too; it ends when a module wins the
        # next situation (or this step is itself the network's).
        if p.kind == DecisionKind.NETWORK:
            self._close(ctl, float(ctl.store.b[p.module]), None)
        else:
            self.z += z_total
            if i >= 0:
                self._close(ctl, b_next, x_next)

    def defers(self, ctl: Controller, p: Pending, z_total: float, i: int) -> bool:
        if p.kind == DecisionKind.NETWORK and i < 0:
            self.waiting, self.z = p, z_total
            return True
        return False

    def end_trial_first(self, ctl: Controller, reached: bool) -> None:
        if self.waiting is not None:
            if reached:   # the goal ends the task (b = 0 beyond it); a cut trial judges nothing past its end
                self._close(ctl, 0.0, None)
            self.waiting, self.z = None, 0.0

    def save(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        q = self.waiting
        meta["bridge"] = None if q is None else {**q.meta(), "z": self.z}
        if q is not None:
            arrays.update(q.arrays("bridge"))

    def load(self, ctl: Controller, meta: dict[str, Any], arrays: dict[str, np.ndarray], where: str) -> None:
        bridge = meta.get("bridge")
        if bridge is not None:
            if not all(f"bridge_{k}" in arrays for k in ("x", "members", "act")):
                raise DatasetError(f"{where}: a waiting transition without its arrays")
            self.waiting, self.z = Pending.from_snapshot(bridge, arrays, "bridge"), float(bridge["z"])


# ---------------------------------------------------------------------------------------------
class ReflexTakeover(Part):
    """``reflexes_after`` = n: from the n-th decision of a trial on, the reflexes act (each
    situation they meet becomes an exemplar of their action, §6.1). Why: a trial this long is
    going round in circles, and the reflexes alone reach the goal."""

    field = "reflexes_after"

    def __init__(self, after: int) -> None:
        self.after = after

    def takes_over(self, ctl: Controller) -> bool:
        return self.after <= ctl.path_length


# ---------------------------------------------------------------------------------------------
# The reflexes' lane test with their default geometry (the Nomad's radius, one step) and no
# margins, on the 40-vector's ranges.
_LANE_REFLEXES = _reflexes.ReflexConfig(front_margin_m=0.0, side_margin_m=0.0)
_LANE_SITUATION = SituationConfig()


class VetoBlocked(Part):
    """``veto_blocked``: a network move into a lane the situation shows blocked (the reflexes'
    own lane test: the disc's width, one step plus its radius long) is refused; the reflexes act
    and the step is learned as an unexperienced one. Why: avoid collision subsumes every other
    behaviour in the chapter's architecture, and copied moves near walls collide."""

    field = "veto_blocked"

    def vetoes(self, ctl: Controller, x: np.ndarray, action_deg: float) -> bool:
        ir_m, sonar_m = ranges_m(x, _LANE_SITUATION)
        points = _reflexes.obstacle_points(ir_m, sonar_m, _LANE_SITUATION, _LANE_REFLEXES.robot_radius_m)
        free, _ = _reflexes.free_directions(points, _LANE_REFLEXES)
        return not bool(free[_reflexes.direction_index(action_deg)])


# ---------------------------------------------------------------------------------------------
class DeferNewExemplars(Part):
    """``defer_new_exemplars``: exemplars growth adds to a module during a trial classify
    nothing until the trial ends (an exemplar of no module acts at once). Why: in trial 1 the
    network's copies of the reflexes' decisions, which used memory the network cannot see,
    acted in place of the reflexes."""

    field = "defer_new_exemplars"

    def __init__(self) -> None:
        self.first = 0   # exemplars from this index on were made in the current trial

    def mask(self, store: Store, cand: np.ndarray, act: np.ndarray) -> None:
        if self.first < store.n_e:
            act[(cand >= self.first) & (store.ex_module[cand] >= 0)] = 0.0

    def trial_closed(self, ctl: Controller) -> None:
        self.first = ctl.store.n_e

    def save(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        meta["trial_first_exemplar"] = self.first

    def load(self, ctl: Controller, meta: dict[str, Any], arrays: dict[str, np.ndarray], where: str) -> None:
        self.first = int(meta.get("trial_first_exemplar", 0))


# ---------------------------------------------------------------------------------------------
class SettledRoutes(Part):
    """``settle_factor`` = κ (with ``settle_anchor`` and ``settle_reclaim``): a trial whose total
    reinforcement is at least κ · b̂ of its first situation settles every module on its path.
    A settled module keeps its prototype (no k_exp switch, no pa, d or c change, no tuning or
    weight step); only b follows the returns; its first 'rather badly' step unsettles it.
    ``settle_anchor`` a: a settling trial also adds an exemplar where its network step won with
    an activation below a. ``settle_reclaim``: a settling trial gives back to their modules the
    exemplars its own 'rather badly' steps left. Why: a route found is otherwise lost to the
    exploration that the penalties of a converging critic keep raising."""

    field = "settle_factor"

    def __init__(self, config: LearnerConfig, store: Store) -> None:
        self.factor = config.settle_factor
        self.anchor = config.settle_anchor
        self.reclaim = config.settle_reclaim
        self.settled = store.add_module_column("settled", bool, False)
        self.store = store
        self.trial_b_hat: float | None = None   # b̂ of the trial's first situation
        self.path_anchor: list[tuple[np.ndarray, int]] = []   # weakly won steps
        self.path_badly: list[tuple[int, int]] = []   # (e_u left by §6.3, module judged)

    def on_decide(self, ctl: Controller, b_estimate: float) -> None:
        if self.trial_b_hat is None:
            self.trial_b_hat = float(b_estimate)

    def keeps_prototype(self, j: int) -> bool:
        return bool(self.store.settled[j])

    def judge(self, ctl: Controller, p: Pending, delta: float) -> str | None:
        j = p.module
        if not self.store.settled[j]:
            return None
        if delta >= ctl.config.k_z:
            ctl.critic(j, delta)                                                        # eq. 6.5
            return Opportunity.WITHIN
        self.store.settled[j] = False   # the first 'rather badly' step unsettles it; the next is §6.3's
        return Opportunity.BADLY

    def on_badly(self, ctl: Controller, e: int, j: int) -> None:
        if self.reclaim:
            self.path_badly.append((e, j))

    def on_step(self, ctl: Controller, p: Pending, b_decided: float) -> None:
        if self.anchor > 0.0 and p.kind == DecisionKind.NETWORK and p.act.size and float(p.act.max()) < self.anchor:
            self.path_anchor.append((p.x, p.module))

    def after_replay(self, ctl: Controller) -> None:
        if self.factor <= 0.0 or self.trial_b_hat is None or not ctl.path_module:
            return
        total = 0.0
        for z in ctl.path_z:   # left to right, as sum() did before Python 3.12's compensated sum
            total += z
        if total >= self.factor * self.trial_b_hat:
            st = self.store
            for x, j in self.path_anchor:
                st.add_exemplar(x, j, float(st.d[j]))
            for e, j in self.path_badly:
                if st.ex_module[e] < 0:   # not taken by growth since
                    st.ex_module[e] = j
                    st.radius[e] = st.d[j]
            mods = np.unique(np.asarray(ctl.path_module, dtype=np.int64))
            st.settled[mods] = True
            st.c[mods] = 0

    def trial_closed(self, ctl: Controller) -> None:
        self.trial_b_hat = None
        self.path_anchor.clear()
        self.path_badly.clear()

    def save(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        n_in = self.store.config.n_inputs
        meta["trial_b_hat"] = self.trial_b_hat
        arrays["settled"] = self.store.settled[: self.store.n_m]
        arrays["anchor_x"] = np.array([x for x, _ in self.path_anchor], dtype=np.float64).reshape(-1, n_in)
        arrays["anchor_module"] = np.array([j for _, j in self.path_anchor], dtype=np.int64)
        arrays["badly"] = np.array(self.path_badly, dtype=np.int64).reshape(-1, 2)

    def load(self, ctl: Controller, meta: dict[str, Any], arrays: dict[str, np.ndarray], where: str) -> None:
        st = self.store
        if "settled" in arrays:
            ctl.set_settled(arrays["settled"], where=where, error=DatasetError)
        tb = meta.get("trial_b_hat")
        self.trial_b_hat = None if tb is None else float(tb)
        if "anchor_x" in arrays and "anchor_module" in arrays:
            ax = np.asarray(arrays["anchor_x"], dtype=np.float64)
            am = np.asarray(arrays["anchor_module"], dtype=np.int64)
            if ax.shape != (am.shape[0], st.config.n_inputs):
                raise DatasetError(f"{where}: anchor_x has shape {ax.shape}, "
                                   f"expected ({am.shape[0]}, {st.config.n_inputs})")
            self.path_anchor = [(ax[k].copy(), int(am[k])) for k in range(am.shape[0])]
        if "badly" in arrays:
            bad = np.asarray(arrays["badly"], dtype=np.int64)
            if bad.ndim != 2 or bad.shape[1] != 2 or (bad.size and not (
                    (bad[:, 0] >= 0).all() and (bad[:, 0] < st.n_e).all()
                    and (bad[:, 1] >= 0).all() and (bad[:, 1] < st.n_m).all())):
                raise DatasetError(f"{where}: badly has shape {bad.shape} or indices out of range")
            self.path_badly = [(int(e), int(j)) for e, j in bad]


# ---------------------------------------------------------------------------------------------
class StuckModules(Part):
    """``stuck_c`` = n: a module penalised n times without a reward hands its situation back to
    the reflexes as §6.3 does (an exemplar of no module at x) and counts again from 0. Why: a
    diagnostic for modules whose σ keeps growing; measured never to fire in ``office``."""

    field = "stuck_c"

    def __init__(self, stuck_c: int, u_radius: float, module_width: bool = False) -> None:
        self.stuck_c = stuck_c
        self.u_radius = u_radius
        self.module_width = module_width   # unassigned_radius "module": the exemplar takes d_j

    def on_penalty(self, ctl: Controller, p: Pending) -> str | None:
        st = ctl.store
        if st.c[p.module] >= self.stuck_c:
            st.c[p.module] = 0
            st.add_exemplar(p.x, -1, float(st.d[p.module]) if self.module_width else self.u_radius)
            return Opportunity.STUCK
        return None


# ---------------------------------------------------------------------------------------------
class ReplayRuns(Part):
    """``replay_runs``: the goal replay judges each step's pa rule against b_j as it was when
    the decision was taken, and moves pa towards the mean direction of the module's run of
    steps. Why: the replay otherwise judges a run's first step against a b that its own later
    steps already raised."""

    field = "replay_runs"

    def __init__(self) -> None:
        self.path_b: list[float] = []   # b_j(t) when decision t was taken

    def on_step(self, ctl: Controller, p: Pending, b_decided: float) -> None:
        self.path_b.append(b_decided)

    def replay_judge(self, ctl: Controller, first: int, last: int, z: float, v_next: float) -> tuple[float, float]:
        return rules.td_error(z, v_next, self.path_b[first]), self._run_direction(ctl.path_action, first, last)

    @staticmethod
    def _run_direction(actions: list[float], first: int, last: int) -> float:
        """The circular mean of the path's actions first..last (degrees); the first action when
        they cancel out (a run that went back the way it came)."""
        if last == first:
            return actions[first]
        rad = np.deg2rad(np.asarray(actions[first:last + 1], dtype=np.float64))
        c, s = float(np.cos(rad).sum()), float(np.sin(rad).sum())
        if math.hypot(c, s) < 1e-9:
            return actions[first]
        return math.degrees(math.atan2(s, c))

    def trial_closed(self, ctl: Controller) -> None:
        self.path_b.clear()

    def save(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        arrays["path_b"] = np.array(self.path_b, dtype=np.float64)

    def load(self, ctl: Controller, meta: dict[str, Any], arrays: dict[str, np.ndarray], where: str) -> None:
        if "path_b" in arrays:
            self.path_b = [float(v) for v in arrays["path_b"]]
            if len(self.path_b) != len(ctl.path_module):
                raise DatasetError(f"{where}: path arrays differ in length")
        else:   # written before replay_runs: the values as saved stand in for those at decision time
            self.path_b = [float(ctl.store.b[j]) for j in ctl.path_module]


# ---------------------------------------------------------------------------------------------
class SplitValues(Part):
    """``split_values`` = g: at the goal, before the replay, a module whose later stretches of
    the path have returns to go more than g away from its first stretch's loses the exemplars
    that won those stretches to a new module (same b, pa and d), and the path's steps there are
    relabelled. Why: one module's field may cover places whose futures differ, and its single b
    is then right for none. Settled modules stay whole."""

    field = "split_values"

    def __init__(self, gap: float) -> None:
        self.gap = gap
        self.path_winner: list[int] = []   # the exemplar that won decision t (−1: a reflex acted)

    def on_step(self, ctl: Controller, p: Pending, b_decided: float) -> None:
        self.path_winner.append(int(p.members[rules.most_active(p.act)]) if p.act.size else -1)

    def before_replay(self, ctl: Controller) -> None:
        st, gap = ctl.store, self.gap
        path_module, path_z = ctl.path_module, ctl.path_z
        runs_part = ctl.part(ReplayRuns)
        n = len(path_module)
        to_go = np.cumsum(np.asarray(path_z[::-1], dtype=np.float64))[::-1]   # G(t) = Σ_{k ≥ t} z
        stretches: dict[int, list[tuple[int, int]]] = {}
        t = 0
        while t < n:
            j, u = path_module[t], t
            while u + 1 < n and path_module[u + 1] == j:
                u += 1
            stretches.setdefault(j, []).append((t, u))
            t = u + 1
        for j, runs in stretches.items():
            if len(runs) < 2 or ctl.keeps_prototype(j):
                continue
            ref = to_go[runs[0][0]]
            alike = {e for a, b in runs if abs(to_go[a] - ref) <= gap for e in self.path_winner[a:b + 1] if e >= 0}
            for a, b in runs[1:]:
                if abs(to_go[a] - ref) <= gap:
                    continue
                moved = sorted({e for e in self.path_winner[a:b + 1]
                                if e >= 0 and e not in alike and st.ex_module[e] == j})
                if not moved:
                    continue
                m = st.add_module(float(st.b[j]), int(st.pa[j]))
                st.d[m] = st.d[j]
                st.ex_module[np.asarray(moved, dtype=np.int64)] = m
                for k in range(a, b + 1):
                    path_module[k] = m
                    if runs_part is not None:
                        runs_part.path_b[k] = float(st.b[j])

    def trial_closed(self, ctl: Controller) -> None:
        self.path_winner.clear()

    def save(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        arrays["path_winner"] = np.array(self.path_winner, dtype=np.int64)

    def load(self, ctl: Controller, meta: dict[str, Any], arrays: dict[str, np.ndarray], where: str) -> None:
        if "path_winner" in arrays:
            self.path_winner = [int(v) for v in arrays["path_winner"]]
            if len(self.path_winner) != len(ctl.path_module) or any(
                    not -1 <= e < ctl.store.n_e for e in self.path_winner):
                raise DatasetError(f"{where}: path_winner differs in length or names no exemplar")
        else:   # written before split_values: no stretch can be split this trial
            self.path_winner = [-1] * len(ctl.path_module)


# ---------------------------------------------------------------------------------------------
class ReplayRate(Part):
    """``replay_beta`` = β: the goal replay's eq. 6.5 uses this one rate whatever δ's sign
    (1: b_j set to the return replayed). Why: a test of the critic's optimism; measured worse
    on every suite."""

    field = "replay_beta"

    def __init__(self, beta: float) -> None:
        self.replay_rate = beta


def parts_for(config: LearnerConfig, store: Store) -> list[Part]:
    """The extensions a config turns on, in hook order."""
    out: list[Part] = []
    if config.td_mode == "module":
        out.append(ModuleTransitions(config))
    if config.bridge_reflexes:
        out.append(BridgeReflexes())
    if config.reflexes_after > 0:
        out.append(ReflexTakeover(config.reflexes_after))
    if config.veto_blocked:
        out.append(VetoBlocked())
    if config.defer_new_exemplars:
        out.append(DeferNewExemplars())
    if config.settle_factor > 0.0 or config.settle_anchor > 0.0 or config.settle_reclaim:
        out.append(SettledRoutes(config, store))
    if config.stuck_c > 0:
        out.append(StuckModules(config.stuck_c, config.u_radius, config.unassigned_radius == "module"))
    if config.replay_runs:
        out.append(ReplayRuns())
    if config.split_values > 0.0:
        out.append(SplitValues(config.split_values))
    if config.replay_beta is not None:
        out.append(ReplayRate(config.replay_beta))
    return out
