"""``evaluate``: a policy's score on a test set, with the bench-suite's rules
and statistics (``bench-suite run``'s ``summary.json`` for one set)."""

from __future__ import annotations

import os
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Union

from . import _core
from ._options import check_seed, rule_options
from .data import TestSet, load_testset

Policy = Union[str, Callable[[Any], Any]]


def evaluate(
    policy: Union[Policy, Sequence[Policy]],
    testset: Union[TestSet, str, "os.PathLike[str]"],
    epsilon: float = 0.1,
    seed: Union[int, Iterable[int]] = 0,
    *,
    history: str = "none",
    visit_trace: bool = False,
    seen_map: Optional[Dict[str, Any]] = None,
    batched: bool = False,
    max_steps: int = 500,
    **rules: Any,
) -> Dict[str, Any]:
    """Scores ``policy`` on every start of ``testset``, once per evaluation seed.

    ``policy``: a callable ``observation -> action`` (the observation as the
    environments give it with the same ``history``, ``visit_trace``,
    ``seen_map`` and rules;
    with ``batched=True`` it gets a batch of the still-running starts and returns
    one action per row), the name of a reference policy (``"random"``,
    ``"oracle"``, ``"follow"``, ``"guided"``, ``"shortcut"``,
    ``"frontier"``, ``"frontier-sweep"``, ``"planner"``, ``"planner-sweep"``),
    or one of those per seed (for example one
    trained agent per training seed). A callable may have a ``reset(info)``
    method, called at the start of each episode with ``start``, ``world``,
    ``position``, ``distance`` and ``world_seed`` (with ``batched=True``: once,
    with the list of every start's info).

    ``testset``: a :class:`TestSet`, a test-set file or a built-in name.

    Rules as bench-suite scores: a callable as a trained agent (start ``i``
    draws from ChaCha stream ``2^32 + i`` of the seed; each step, with
    probability ``epsilon``, a random action replaces the policy's), a
    reference policy as ``bench-suite run --agent NAME`` (stream ``i``, no
    exploration, so only ``epsilon=0``).

    Returns bench-suite's summary of the set over the seeds (sorted):
    ``success_mean``, ``success_std`` (population), ``success_iqm``,
    ``success_iqm_lo``, ``success_iqm_hi`` (95% stratified bootstrap),
    ``steps_mean`` (successful episodes; None if none), ``steps_all_mean``,
    ``starts``, plus ``set``, ``epsilon``, ``seeds`` and ``per_seed`` (each
    seed's ``success``, ``steps_success``, ``steps_all`` and the per-start
    arrays ``successes``, ``steps``, ``outcomes``).
    """
    if isinstance(seed, (str, bytes)):
        raise ValueError(f"seed must be an integer or a list of integers, got {seed!r}")
    try:
        seeds: List[int] = [check_seed(seed)]  # type: ignore[arg-type]
        single_seed = True
    except ValueError:
        if not isinstance(seed, Iterable):
            raise
        seeds = [check_seed(s) for s in seed]
        single_seed = False
    if isinstance(policy, (list, tuple)):
        policies = list(policy)
        if single_seed:
            seeds = [seeds[0] + k for k in range(len(policies))]
        elif len(seeds) != len(policies):
            raise ValueError(f"{len(policies)} policies for {len(seeds)} seeds")
    else:
        policies = [policy] * len(seeds)
    if not seeds:
        raise ValueError("no seeds given")
    ts = testset if isinstance(testset, TestSet) else load_testset(testset)
    options = {
        "history": history,
        "visit_trace": visit_trace,
        "rules": rule_options(max_steps, rules),
    }
    if seen_map is not None:
        options["seen_map"] = seen_map
    per_seed = [
        _core.score(p, ts._core, float(epsilon), s, options, bool(batched))
        for p, s in zip(policies, seeds)
    ]
    per_seed.sort(key=lambda r: r["seed"])
    summary = _core.summarize(
        [(r["success"], r["steps_success"], r["steps_all"], r["starts"]) for r in per_seed]
    )
    summary.update(
        {
            "set": ts.name,
            "epsilon": float(epsilon),
            "seeds": [r["seed"] for r in per_seed],
            "per_seed": per_seed,
        }
    )
    return summary
