"""optuna's TPE sampler and Hyperband pruner with what they read of the finished trials kept.

The paper's route asks optuna for 5000 trials per case. At every trial optuna's
:class:`~optuna.samplers.TPESampler` reads every earlier trial again in Python (its state, its
value or last intermediate value, its parameters) to split them into the better ``gamma(n)``
and the rest, and the :class:`~optuna.pruners.HyperbandPruner` reads them again (and hashes each
trial's number to its bracket) to compare the first state's error with theirs. That is O(n) of
Python per trial, O(n^2) per study: at 5000 trials it is nearly all the fit's time, and the
objective a small part.

A finished trial never changes. :class:`CachedTPESampler` and :class:`CachedHyperbandPruner`
read each finished trial once, keep the numbers they need in arrays, and read again only the
trials that are still running (the other processes' trials of a shared study). Their decisions
are optuna's, computed from the same numbers in the same order: the same splits (stable sorts,
as Python's ``sorted``), the same Parzen estimators, the same random draws, so a study proposes
the same parameters and prunes the same trials, bit for bit (tests/test_tpe.py checks this
against optuna's own classes, trial by trial).

Where a study is one they do not hold (several objectives, constraints, the grouped sampler,
more than one Hyperband bracket, an optuna whose internals differ), they do what optuna's
classes do: they call them.
"""

from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np
import optuna
from optuna.pruners import HyperbandPruner
from optuna.samplers import TPESampler
from optuna.trial import TrialState

__all__ = ["CachedHyperbandPruner", "CachedTPESampler", "optunas_own", "paper_pruner", "paper_sampler"]

try:  # the internals the cached split mirrors (optuna >= 3.5)
    from optuna.pruners._successive_halving import _get_current_rung, _is_trial_promotable_to_next_rung
    from optuna.samplers._tpe.sampler import _get_infeasible_trial_score, _split_trials, default_gamma

    _INTERNALS = (
        callable(_get_infeasible_trial_score)
        and all(hasattr(TPESampler, a) for a in ("_sample", "_compare", "_build_parzen_estimator", "_get_params"))
        and callable(_split_trials)
    )
except ImportError:  # pragma: no cover - another optuna: the plain classes' behaviour
    _INTERNALS = False

_COMPLETE, _PRUNED, _RUNNING = TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING


class _Rows:
    """What the sampler reads of each finished trial, by trial number: its kind (0 complete, 1
    pruned), its sort keys and its parameters' internal values (NaN row: a parameter missing),
    in arrays that grow by doubling (a trial added is one row written)."""

    def __init__(self, names: tuple[str, ...]):
        self.names = names
        self.at: dict[int, int] = {}
        self.n = 0
        self._grow(64)

    def _grow(self, cap: int) -> None:
        old = getattr(self, "_cols", None)
        cols = (
            np.empty(cap, dtype=np.int64),  # number
            np.empty(cap, dtype=np.int8),  # kind
            np.empty(cap),  # a complete trial's value
            np.empty(cap),  # a pruned trial's key: (-last step, its value or inf)
            np.empty(cap),
            np.empty((cap, len(self.names))),  # the parameters' internal values
            np.empty(cap, dtype=bool),  # every parameter of the search space present
        )
        if old is not None:
            for a, b in zip(cols, old, strict=True):
                a[: self.n] = b[: self.n]
        self._cols = cols

    def add(self, sampler, study, t, space) -> bool:
        """Keep finished trial ``t``; False where it is one the cache does not hold (infeasible)."""
        if _get_infeasible_trial_score(t) > 0:
            return False
        if t.state == _COMPLETE:
            kind, value, step, last = 0, float(t.value), 0.0, 0.0
        else:
            kind, value = 1, 0.0
            if len(t.intermediate_values) > 0:
                s, v = max(t.intermediate_values.items())
                step, last = -s, (math.inf if math.isnan(v) else v)
            else:
                step, last = 1.0, 0.0
        params = sampler._get_params(t, study)
        whole = space.keys() <= params.keys()
        row = [space[n].to_internal_repr(params[n]) if whole else math.nan for n in self.names]
        if self.n == self._cols[0].size:
            self._grow(2 * self.n)
        i = self.at[t.number] = self.n
        for col, x in zip(self._cols, (t.number, kind, value, step, last, row, whole), strict=True):
            col[i] = x
        self.n += 1
        return True

    def arrays(self):
        return tuple(c[: self.n] for c in self._cols)


class CachedTPESampler(TPESampler):
    """:class:`optuna.samplers.TPESampler` that reads each finished trial once (see the module
    docstring); the same arguments, the same proposals."""

    #: The sampler's own attributes the cached split reads (optuna's; checked once).
    _READS = (
        "_group",
        "_constraints_func",
        "_constant_liar",
        "_gamma",
        "_parzen_estimator_cls",
        "_parzen_estimator_parameters",
        "_n_ei_candidates",
        "_rng",
    )

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._rows: dict[tuple[str, ...], _Rows] = {}  # per search space (one per parameter when independent)
        self._study_id: int | None = None
        self._known = _INTERNALS and all(hasattr(self, a) for a in self._READS)

    def _holds(self, study) -> bool:
        return (
            self._known
            and not self._group
            and self._constraints_func is None
            and not study._is_multi_objective()
            and study.direction == optuna.study.StudyDirection.MINIMIZE
            and type(self)._build_parzen_estimator is TPESampler._build_parzen_estimator
        )

    def _sample(self, study, trial, search_space):
        if not self._holds(study):
            return super()._sample(study, trial, search_space)
        states = [_COMPLETE, _PRUNED, _RUNNING] if self._constant_liar else [_COMPLETE, _PRUNED]
        trials = study._get_trials(deepcopy=False, states=states, use_cache=not self._constant_liar)
        # (with the constant liar, without this trial: it is running)
        split = self._split(study, trials, search_space, trial.number if self._constant_liar else -1)
        if split is None:  # a trial the cache does not hold
            return super()._sample(study, trial, search_space)
        below, above = split
        cls, par = self._parzen_estimator_cls, self._parzen_estimator_parameters
        mpe_below, mpe_above = cls(below, search_space, par), cls(above, search_space, par)
        samples_below = mpe_below.sample(self._rng.rng, self._n_ei_candidates)
        acq = self._compute_acquisition_func(samples_below, mpe_below, mpe_above)
        ret = TPESampler._compare(samples_below, acq)
        for name, dist in search_space.items():
            ret[name] = dist.to_external_repr(ret[name])
        return ret

    def _split(self, study, trials, space, skip: int):
        """The observations (internal values per parameter) of the better trials and of the rest,
        each in trial-number order: what optuna's ``_split_trials`` and ``_get_internal_repr``
        give, or None where a trial is one the cache does not hold. Trial number ``skip`` is
        left out."""
        names = tuple(space)
        if self._study_id != study._study_id:
            self._rows, self._study_id = {}, study._study_id
        rows = self._rows.get(names)
        if rows is None:
            rows = self._rows[names] = _Rows(names)
        at = rows.at
        idx: list[int] = []
        running: list = []
        for t in trials:
            num = t.number
            i = at.get(num)
            if i is None:
                if num == skip:
                    continue
                if t.state == _RUNNING:
                    running.append(t)
                    continue
                if not rows.add(self, study, t, space):
                    return None
                i = at[num]
            idx.append(i)
        if self._gamma is None:
            self._gamma = default_gamma
        n_below = self._gamma(len(idx))
        number, kind, value, step, last, params, whole = rows.arrays()
        sel = np.asarray(idx, dtype=np.int64)
        comp, pruned = sel[kind[sel] == 0], sel[kind[sel] == 1]
        comp = comp[np.argsort(value[comp], kind="stable")]
        nb = min(n_below, comp.size)
        below = [comp[:nb]]
        above = [comp[nb:]]
        n_below = max(0, n_below - nb)
        pruned = pruned[np.lexsort((last[pruned], step[pruned]))]
        nb = min(n_below, pruned.size)
        below.append(pruned[:nb])
        above.append(pruned[nb:])
        out = []
        for part, extra in ((np.concatenate(below), []), (np.concatenate(above), running)):
            part = part[np.argsort(number[part])]
            part = part[whole[part]]
            obs = {n: params[part, j] for j, n in enumerate(names)}
            if extra:  # running trials (a shared study's constant liar): read as optuna does
                obs = self._with_running(study, part, number, obs, extra, space)
            out.append(obs)
        return out[0], out[1]

    def _with_running(self, study, part, number, obs, running, space):
        """``obs`` with the running trials' parameters, all in trial-number order."""
        nums = list(number[part])
        cols = {n: list(v) for n, v in obs.items()}
        for t in running:
            p = self._get_params(t, study)
            if not space.keys() <= p.keys():
                continue
            k = int(np.searchsorted(nums, t.number))
            nums.insert(k, t.number)
            for n, d in space.items():
                cols[n].insert(k, d.to_internal_repr(p[n]))
        return {n: np.asarray(v, dtype=float) for n, v in cols.items()}


class CachedHyperbandPruner(HyperbandPruner):
    """:class:`optuna.pruners.HyperbandPruner` that keeps the finished trials' rung values (see
    the module docstring); the same arguments, the same decisions. It holds one bracket (every
    trial in it); with more it is optuna's."""

    #: The successive-halving pruner's attributes the cached decision reads (optuna's).
    _READS = ("_min_resource", "_reduction_factor", "_min_early_stopping_rate", "_bootstrap_count")

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._rung_values: dict[str, dict[int, float]] = {}
        self._final: set[int] = set()
        self._study_id: int | None = None
        self._known = _INTERNALS and all(hasattr(self, a) for a in ("_pruners", "_n_brackets", "_try_initialization"))

    def prune(self, study, trial) -> bool:
        if not self._known:
            return super().prune(study, trial)
        if len(self._pruners) == 0:
            self._try_initialization(study)
            if len(self._pruners) == 0:
                return False
        sh = self._pruners[0]
        if self._n_brackets != 1 or not all(hasattr(sh, a) for a in self._READS) or sh._min_resource is None:
            return super().prune(study, trial)
        if self._study_id != study._study_id:
            self._rung_values, self._final, self._study_id = {}, set(), study._study_id
        step = trial.last_step
        if step is None:
            return False
        rung = _get_current_rung(trial)
        value = trial.intermediate_values[step]
        trials = None
        while True:
            promotion = sh._min_resource * (sh._reduction_factor ** (sh._min_early_stopping_rate + rung))
            if step < promotion:
                return False
            if math.isnan(value):
                return True
            if trials is None:
                trials = study._get_trials(deepcopy=False)
            key = f"completed_rung_{rung}"
            study._storage.set_trial_system_attr(trial._trial_id, key, value)
            competing = self._competing(trials, key)
            competing.append(value)
            if len(competing) <= sh._bootstrap_count:
                return True
            if not _is_trial_promotable_to_next_rung(value, competing, sh._reduction_factor, study.direction):
                return True
            rung += 1

    def _competing(self, trials, key: str) -> list[float]:
        """The values at rung ``key`` of ``trials``: the finished ones' kept, the others read."""
        kept = self._rung_values.setdefault(key, {})
        out: list[float] = []
        for t in trials:
            n = t.number
            if n in self._final:
                if n in kept:
                    out.append(kept[n])
                continue
            attrs = t.system_attrs
            if key in attrs:
                out.append(attrs[key])
            if t.state.is_finished():
                self._final.add(n)
                for k, v in attrs.items():
                    if k.startswith("completed_rung_"):
                        self._rung_values.setdefault(k, {})[n] = v
        return out


_OWN = [False]  # optuna's own classes in place of the cached ones (optunas_own)


def paper_sampler(seed: int) -> TPESampler:
    """The paper route's sampler: TPE with optuna's defaults, seeded."""
    return (TPESampler if _OWN[0] else CachedTPESampler)(seed=seed)


def paper_pruner() -> HyperbandPruner:
    """The paper route's pruner: Hyperband from the first state (step 1) to both (step 2)."""
    return (HyperbandPruner if _OWN[0] else CachedHyperbandPruner)(min_resource=1, max_resource=2, reduction_factor=3)


@contextmanager
def optunas_own():
    """Within it, the paper route samples and prunes with optuna's own TPESampler and
    HyperbandPruner (the reference the cached classes are measured and tested against)."""
    before = _OWN[0]
    _OWN[0] = True
    try:
        yield
    finally:
        _OWN[0] = before
