"""Controllers by name: the built-in ones, installed packages' and any importable one.

A *controller factory* is a callable of an :class:`envs.config.EnvConfig` (the
env's actuator, car and timing: ``config.car`` is the plant) that returns an
object with stable-baselines3's ``predict(observation, state=None,
episode_start=None, deterministic=True) -> (action, state)`` and, optionally,
``reset()``. A controller class of :class:`controllers.base.Controller` is one.

Ways to name one (:func:`resolve`):

- a built-in name (:data:`controllers.CONTROLLERS`: sealed, passive, skyhook,
  groundhook, hybrid, lqr, lqg, hinf, preview), or a shipped agent's
  (:mod:`controllers.agents`: ppo, sac, ...);
- an entry point of an installed package in the group
  ``suspension_testbed.controllers`` (``[project.entry-points."suspension_testbed.controllers"]
  my_ctrl = "my_pkg.my_module:MyController"`` in its pyproject.toml);
- ``module:attribute``, any importable class or factory
  (``my_pkg.my_module:MyController``);
- ``agent:PATH``, an agent saved by ``python -m controllers.rl.train``, an rl-zoo3 run
  folder or a stable-baselines3 model file (:class:`controllers.rl.SB3Policy`).

A *set* of agents (one per training seed: a shipped set such as ``ppo``, or
``agent:DIR`` of a ``train --seeds`` run) is no one controller: :func:`expand` gives its
members (``ppo@1``, ...), which a benchmark runs and reports over their seeds.

An agent is refused on an actuator whose command sets another kind of thing than the one
it was trained on (a valve agent's +-1 is +-0.25 A of coil current; on a force actuator it
would be +-3.9 kN); ``transfer:NAME`` (``transfer:ppo``, ``transfer:agent:PATH``) runs it
there anyway, its actions a fraction of that actuator's range.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

ENTRY_POINT_GROUP = "suspension_testbed.controllers"

Factory = Callable[[Any], Any]


def controller_factories() -> dict[str, Factory]:
    """Every named controller: the built-in ones, the shipped agents, then installed
    packages' entry points."""
    from . import CONTROLLERS
    from .agents import shipped_agents

    out: dict[str, Factory] = dict(CONTROLLERS)
    for name, folder in shipped_agents().items():
        out.setdefault(name, _LazyAgent(folder))
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name not in out:
            out[ep.name] = _LazyEntryPoint(ep)
    return out


def every_named_controller() -> list[str]:
    """Every named controller as a benchmark runs them by default: the names of
    :func:`controller_factories`, a shipped set's members given once as the set's name
    (:func:`expand` gives them back)."""
    from .agents import shipped_sets

    member_of = {m: s for s, per in shipped_sets().items() for m in per}
    return list(dict.fromkeys(member_of.get(n, n) for n in controller_factories()))


class _LazyEntryPoint:
    """An entry point loaded when first called (listing names imports nothing)."""

    def __init__(self, ep) -> None:
        self.ep = ep

    def __call__(self, config):
        return self.ep.load()(config)


class _LazyAgent:
    """A shipped agent, loaded when first built (listing names imports no torch)."""

    def __init__(self, folder) -> None:
        self.folder = folder

    @property
    def requires(self) -> tuple[str, ...]:
        """What the agent needs of an actuator (read from its card, as data)."""
        from .rl.agent_files import read_card
        from .rl.policy import requirements_of

        return requirements_of(read_card(self.folder / "card.json"))

    def __call__(self, config):
        model = self.folder / "model.zip"
        return _agent_factory(self.folder, model.stat().st_mtime_ns)(config)


@functools.lru_cache(maxsize=16)
def _agent_factory(folder, mtime_ns: int):
    """The agent in ``folder`` loaded once per version of its model file (a benchmark builds
    it for every scenario)."""
    from .rl import SB3Policy

    return SB3Policy.factory(folder)


def expand(spec: str) -> tuple[str | None, list[str]]:
    """``(set, members)`` if ``spec`` names a set of agents, else ``(None, [spec])``.

    A set is a shipped one (:func:`controllers.agents.shipped_sets`: ``ppo`` gives
    ``ppo@1``, ..., ``ppo@5``) or ``agent:DIR`` of a ``controllers.rl.train --seeds`` run
    (its ``seeds.json``: ``agent:DIR/seed_1``, ...); a ``transfer:`` prefix carries to each
    member. A benchmark runs every member and reports the set over its training seeds
    (:mod:`benchmarks.intervals`)."""
    from pathlib import Path

    from .agents import read_set, shipped_sets

    prefix = "transfer:" if spec.startswith("transfer:") else ""
    inner = spec[len(prefix) :]
    sets = shipped_sets()
    if inner in sets:
        return spec, [prefix + m for m in sets[inner]]
    if inner.startswith("agent:"):
        d = Path(inner[len("agent:") :])
        if (d / "seeds.json").is_file() and not (d / "card.json").is_file():
            try:
                members = read_set(d / "seeds.json")
            except ValueError as e:
                raise ValueError(f"controller {spec!r}: {e}") from e
            return spec, [f"{prefix}agent:{d / m['folder']}" for m in members]
    return None, [spec]


def resolve(spec: str) -> tuple[str, Factory]:
    """``(name, factory)`` of a controller named by ``spec`` (module docstring's three ways).

    Raises
    ------
    ValueError
        Naming ``spec``, what was tried and the names known, if it resolves to
        nothing callable.
    """
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"a controller must be named by a non-empty string, got {spec!r}")
    known = controller_factories()
    if spec in known:
        return spec, known[spec]
    group, members = expand(spec)
    if group is not None:
        raise ValueError(
            f"{spec!r} is a set of {len(members)} agents ({', '.join(members)}): name one "
            "member, or give the set to the benchmark, which runs each"
        )
    if spec.startswith("transfer:"):  # an agent run on a command of another kind
        from .rl import SB3Policy

        inner = spec[len("transfer:") :]
        if isinstance(known.get(inner), _LazyAgent):
            return spec, SB3Policy.factory(known[inner].folder, transfer=True)
        if inner.startswith("agent:"):
            return spec, SB3Policy.factory(inner[len("agent:") :], transfer=True)
        raise ValueError(f"{spec!r}: transfer: prefixes an agent (a shipped agent's name or "
                         f"agent:PATH), not {inner!r}")  # fmt: skip
    if spec.startswith("agent:"):
        from .rl import SB3Policy

        return spec, SB3Policy.factory(spec[len("agent:") :])
    if ":" not in spec:
        raise ValueError(
            f"unknown controller {spec!r}: controllers are {sorted(known)}, or give "
            "module:Class for one of your own"
        )
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"controller {spec!r}: cannot import module {module_name!r} ({e})") from e
    obj = module
    for part in attr.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise ValueError(f"controller {spec!r}: module {module_name!r} has no {attr!r}")
    if not callable(obj):
        raise ValueError(f"controller {spec!r} is not a class or a factory (not callable)")
    return spec, obj


def build(spec: str, config) -> tuple[str, Any]:
    """``(name, controller)``: :func:`resolve` ``spec`` and build it for ``config``.

    The controller must have a ``predict`` method; ValueError naming it otherwise.
    """
    name, factory = resolve(spec)
    return name, checked(name, factory(config))


def checked(name: str, ctrl):
    """``ctrl`` if it has a ``predict`` method; ValueError naming the controller otherwise."""
    if not callable(getattr(ctrl, "predict", None)):
        raise ValueError(
            f"controller {name!r} built a {type(ctrl).__name__} without a predict(observation, "
            "state=None, episode_start=None, deterministic=True) method"
        )
    return ctrl
