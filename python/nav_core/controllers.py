"""The one registry of controllers: what a controller spec names and how it is built.

A spec is a registered planner name (:data:`PLANNERS`: ``dwa``, ``rl``, ``rl+dwa``, ``e2td3``,
``random``) or the folder (or ``actor.pt2``) of an exported policy, optionally followed by
``+supervisor`` (the fuzzy supervisor around it). Every command reads specs here:
``nav-core evaluate`` (``--algos``), ``tune-supervisor`` (``--policy``), ``safety-check``
(``random+supervisor``) and the robot navigator (its ``policy`` parameter, always supervised).

:func:`parse` checks a spec without loading anything; :func:`build` loads it (torch is imported
only there, and only for a learned policy). Registering a planner is one :func:`register` call.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nav_core.errors import ConfigError

__all__ = [
    "PEOPLE_AWARE_SUPERVISOR",
    "PLANNERS",
    "SOCIAL_DWA_TASK",
    "SOCIAL_HANDOVERS",
    "SUPERVISED",
    "Controller",
    "ControllerSpec",
    "Planner",
    "build",
    "build_supervisor",
    "env_people",
    "env_task",
    "load_learned",
    "parse",
    "policy_source",
    "register",
    "slug",
    "unknown_message",
]

SUPERVISED = "+supervisor"
"""Suffix of a supervised spec."""

# (obs, info) -> actions (N, 2) for a batch (or (2,) for one observation)
ProposalFn = Callable[[Mapping[str, Any], Mapping[str, Any]], Any]


@dataclass(frozen=True)
class Planner:
    """A registered controller name.

    ``kind``: ``"expert"`` (the env's DWA action, ``info["expert_action"]``), ``"learned"`` (an
    exported policy: the folder given by the option ``option``, else the bundled policy
    ``bundled``) or ``"random"`` (uniform proposals over the action box, seeded).
    """

    name: str
    kind: str
    doc: str
    option: str | None = None
    """Name of the option (``EvalConfig`` field) that gives the policy folder."""
    bundled: str | None = None
    """Bundled policy (``nav_core.policy.BUNDLED_POLICIES``) used when the option is unset."""
    local_planner: str | None = None
    """For an ``expert`` name: the engine's local planner the env runs as its expert (the task
    key ``local_planner``); None: whatever the env's task names (DWA by default)."""
    task: Mapping[str, float] | None = None
    """Further task settings its env runs with: an ``expert`` name's planner settings
    (``dwa_social``: the social costmap layer, ``people_cost.*``); for a ``learned`` name,
    those of the env's expert its supervisor hands over to (:data:`SOCIAL_HANDOVERS`)."""
    supervisor: Mapping[str, float] | None = None
    """``SupervisorParams`` fields set over the supervisor's parameters under ``+supervisor``
    (``e2td3_yielding``: the people-aware test, ``people_ttc``)."""


PLANNERS: dict[str, Planner] = {}
"""Registered names, in the order error messages list them."""


def register(planner: Planner) -> Planner:
    """Add ``planner`` to :data:`PLANNERS` (a new name is one call)."""
    if planner.kind not in ("expert", "learned", "random"):
        raise ConfigError(f"planner kind must be expert, learned or random, got {planner.kind!r}")
    if planner.name.endswith(SUPERVISED) or planner.name in PLANNERS:
        raise ConfigError(f"cannot register planner name {planner.name!r}")
    PLANNERS[planner.name] = planner
    return planner


register(
    Planner("dwa", "expert", "the env's DWA expert (info['expert_action'])", local_planner="dwa")
)
register(Planner("rl", "learned", "the exported RL (td3) actor of --rl-policy", "rl_policy"))
register(
    Planner(
        "rl+dwa",
        "learned",
        "the exported E2TD3 actor of --rl-dwa-policy, else the bundled one",
        "rl_dwa_policy",
        "e2td3",
    )
)
register(Planner("e2td3", "learned", "the bundled E2TD3 actor", bundled="e2td3"))
SOCIAL_DWA_TASK: dict[str, float] = {
    "people_cost.amplitude": 200.0,
    "dwa.occdist_scale": 0.5,
    "people_cost.path_clearance": 1.0,
}
"""What ``dwa_social`` runs DWA with (docs/social.md): the social layer in its costmap, an
obstacle weight at which that layer's cost counts beside the path terms, and its local path
bent round people."""
register(
    Planner(
        "dwa_social",
        "expert",
        "the env's DWA expert with the people cost (social costmap layer; docs/social.md)",
        local_planner="dwa",
        task=SOCIAL_DWA_TASK,
    )
)
PEOPLE_AWARE_SUPERVISOR: dict[str, float] = {"people_ttc": 2.0}
"""What ``e2td3_yielding+supervisor`` sets over the bundled supervisor (docs/social.md)."""
register(
    Planner(
        "e2td3_yielding",
        "learned",
        "the bundled E2TD3 actor; +supervisor also yields to people (people_ttc, docs/social.md)",
        bundled="e2td3",
        supervisor=PEOPLE_AWARE_SUPERVISOR,
    )
)
register(
    Planner(
        "e2td3_social",
        "learned",
        "the bundled people-aware E2TD3 actor (social reward, dwa_social expert; docs/social.md)",
        bundled="e2td3_social",
    )
)
SOCIAL_HANDOVERS: dict[str, tuple[dict[str, float], str]] = {
    "e2td3_social_dwa_safe": (
        {"expert_safe_speed": 1.5},
        "hands over to dwa_social instead of pure pursuit",
    ),
    "e2td3_social_dwa_near_people": (
        {"expert_safe_speed": 1.5, "expert_safe_people_within": 1.0},
        "hands over to dwa_social while someone is within 1 m, else to pure pursuit",
    ),
    "e2td3_social_dwa_nearest_people": (
        {
            "expert_safe_speed": 1.5,
            "expert_safe_people_within": 1.0,
            "expert_safe_nearest_tolerance": 0.1,
        },
        "hands over to dwa_social while the person within 1 m is also the nearest obstacle",
    ),
}
"""The bundled ``e2td3_social`` actor with a supervisor whose SAFE mode executes
``dwa_social``'s action (uncapped: 1.5 m/s is the top speed) in place of pure pursuit, always
or near people only; its env's expert runs ``dwa_social``'s people cost (docs/social.md,
section 4). Name -> (the ``SupervisorParams`` set over ``e2td3_social``'s, what it does)."""
for _name, (_params, _what) in SOCIAL_HANDOVERS.items():
    register(
        Planner(
            _name,
            "learned",
            f"the bundled e2td3_social actor; +supervisor {_what} (docs/social.md)",
            bundled="e2td3_social",
            task=SOCIAL_DWA_TASK,
            supervisor=_params,
        )
    )
del _name, _params, _what
register(
    Planner(
        "e2td3_randomized",
        "learned",
        "the bundled E2TD3 actor trained with domain randomisation (docs/robustness.md)",
        bundled="e2td3_randomized",
    )
)
register(Planner("random", "random", "uniform random commands over the action box"))


def _register_engine_planners() -> None:
    """Every local planner the engine has is an ``expert`` name: a planner added in Rust
    (docs/design.md, "Add a local planner") needs no Python to be evaluated by name."""
    from nav_core import _core

    for name in _core.local_planners():
        if name not in PLANNERS:
            doc = f"the engine's {name} local planner as the env's expert"
            register(Planner(name, "expert", doc, local_planner=name))


_register_engine_planners()


def env_task(spec: ControllerSpec) -> dict[str, Any]:
    """The env task settings ``spec`` needs: its local planner as the env's expert and that
    planner's own settings. A learned or random spec keeps the env's own expert (DWA, the
    reference of MSE), with the settings its name carries (``e2td3_social_dwa_safe``: the
    people cost of the expert its supervisor hands over to)."""
    planner = spec.planner
    if planner is None:
        return {}
    if planner.local_planner is None:
        return dict(planner.task or {})
    return {"local_planner": planner.local_planner, **(planner.task or {})}


@dataclass(frozen=True)
class ControllerSpec:
    """A parsed spec: ``planner`` (None: ``path`` is a policy folder), supervised or not."""

    text: str
    base: str
    supervised: bool
    planner: Planner | None
    path: Path | None = None

    @property
    def needs_option(self) -> str | None:
        """The option a learned name cannot run without (``rl``: ``rl_policy``), else None."""
        p = self.planner
        if p is None or p.kind != "learned" or p.bundled is not None:
            return None
        return p.option

    @property
    def learned(self) -> bool:
        """Whether building it loads an exported policy (needs torch)."""
        return self.planner is None or self.planner.kind == "learned"


def unknown_message(text: str, kinds: Sequence[str] | None = None) -> str:
    """The one-line refusal of a spec that is neither registered (among the planners of
    ``kinds``; None: all) nor an existing path."""
    names = ", ".join(n for n, p in PLANNERS.items() if kinds is None or p.kind in kinds)
    return (
        f"unknown algorithm {text!r}: expected {names}, or the folder of an exported policy, "
        f"each optionally followed by {SUPERVISED!r}"
    )


def parse(
    text: str, root: Path | None = None, kinds: Sequence[str] | None = None
) -> ControllerSpec:
    """Read a spec; ConfigError (:func:`unknown_message`) for an unknown one.

    Names match after stripping blanks and lower-casing (``" DWA "`` is ``dwa``); anything
    else must be an existing path, read against ``root`` when relative (default: the cwd).
    ``kinds``: the planner kinds the caller runs (None: all); a policy folder is ``learned``.
    """
    base = text[: -len(SUPERVISED)] if text.endswith(SUPERVISED) else text
    supervised = len(base) < len(text)
    planner = PLANNERS.get(base.strip().lower())
    if planner is not None and (kinds is None or planner.kind in kinds):
        return ControllerSpec(text, planner.name, supervised, planner)
    path = Path(base) if root is None else root / base
    usable = planner is None and (kinds is None or "learned" in kinds)
    if not usable or not base.strip() or not path.exists():
        raise ConfigError(unknown_message(text, kinds))
    return ControllerSpec(text, base, supervised, None, path)


def slug(text: str, depth: int = 1) -> str:
    """A folder name for a spec (a path becomes its last ``depth`` components joined by ``_``;
    ``+`` becomes ``_``)."""
    base = text[: -len(SUPERVISED)] if text.endswith(SUPERVISED) else text
    sup = text[len(base) :]
    if base not in PLANNERS:
        base = "_".join(Path(base).parts[-depth:]).lstrip("/") or "policy"
    return (base + sup).replace("+", "_")


def folder_names(specs: Sequence[str]) -> dict[str, str]:
    """A distinct folder name for each spec: its :func:`slug`, with as many of its path's
    parent folders as it takes to tell apart specs that share one (``runs/a/export`` and
    ``runs/b/export`` become ``a_export`` and ``b_export``), then ``-2``, ``-3``, ...
    for specs no folder tells apart."""
    names = {s: slug(s) for s in specs}
    for depth in range(2, 1 + max((len(Path(s).parts) for s in specs), default=1)):
        clash = [s for s in names if list(names.values()).count(names[s]) > 1]
        if not clash:
            return names
        names.update({s: slug(s, depth) for s in clash})
    taken: set[str] = set()
    for s, name in names.items():
        k, unique = 1, name
        while unique in taken:
            k += 1
            unique = f"{name}-{k}"
        taken.add(unique)
        names[s] = unique
    return names


def policy_source(spec: ControllerSpec, options: Mapping[str, Any] | None = None) -> Path | None:
    """The folder a learned spec loads (an option's, or a bundled policy's); None for the others.

    ``options``: the values of the planners' options (``{"rl_policy": Path, ...}``); a
    planner whose option is unset and that has no bundled policy is a ConfigError.
    """
    if spec.planner is None:
        return spec.path
    p = spec.planner
    if p.kind != "learned":
        return None
    value = (options or {}).get(p.option) if p.option else None
    if value is not None:
        return Path(value)
    if p.bundled is not None:
        from nav_core.policy import bundled_policy  # (imports torch: a learned spec needs it)

        return bundled_policy(p.bundled)
    flag = (p.option or "policy").replace("_", "-")
    raise ConfigError(
        f"algorithm {spec.text!r} needs --{flag} <exported actor folder> "
        f"(the 'export' folder of a `nav-core train` run)"
    )


def env_people(spec: ControllerSpec, options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The env keyword arguments a learned spec's observation needs: ``people_source`` and
    ``people_k`` when its policy reads people rows, ``clearance_sectors`` when it reads the
    clearances (its ``policy.json`` says so), else ``{}``. Reads the metadata only (no torch
    for a spec that is not learned)."""
    if not spec.learned:
        return {}
    source = policy_source(spec, options)
    if source is None:
        return {}
    from nav_core.policy import METADATA_FILE, policy_folder

    meta_file = policy_folder(source) / METADATA_FILE
    if not meta_file.is_file():
        return {}  # load_learned says what is missing
    meta = json.loads(meta_file.read_text())
    observation = meta.get("observation", {})
    people, clearance = observation.get("people"), observation.get("clearance")
    kwargs: dict[str, Any] = {}
    if people:
        kwargs["people_source"] = str(meta.get("people_source", "tracker"))
        kwargs["people_k"] = int(people["shape"][0])
    if clearance:
        kwargs["clearance_sectors"] = int(clearance["shape"][0])
    return kwargs


def load_learned(
    spec: ControllerSpec,
    options: Mapping[str, Any] | None = None,
    costmap_shape: Sequence[int] | None = None,
) -> Any:
    """The exported policy a learned spec names (a ``nav_core.policy.TorchPolicy``), or None.

    ``costmap_shape``: the env's, which the policy must read (a PolicyError otherwise; None:
    not checked). Imports torch, so only a learned spec pays for it.
    """
    source = policy_source(spec, options)
    if source is None:
        return None
    from nav_core.policy import check_costmap, load_policy

    try:
        policy = load_policy(source)
    except FileNotFoundError as err:
        raise ConfigError(str(err)) from None
    if costmap_shape is not None:
        check_costmap(policy, costmap_shape, source)
    return policy


def build_supervisor(
    spec: ControllerSpec,
    num_envs: int = 1,
    params_file: str | Path | None = None,
    options: Mapping[str, Any] | None = None,
    v_max: float | None = None,
) -> Any:
    """The ``nav_core.supervisor.Supervisor`` for ``spec``: ``params_file`` when given, else the
    one tuned for its policy (a folder's ``supervisor.json``), else the default params.

    ``num_envs``: worlds (1 also serves single-world ``decide``); ``v_max`` [m/s] the top of the
    fuzzy velocity universe (None: the engine's default robot's).
    """
    from nav_core.supervisor import Supervisor, params_for_policy

    source = policy_source(spec, options) if spec.learned else None
    folder = None
    if source is not None:  # (nav_core.policy imports torch: only for a learned spec)
        from nav_core.policy import policy_folder

        folder = policy_folder(source)
    params = params_for_policy(folder, params_file or None)
    if spec.planner is not None and spec.planner.supervisor:
        params = dataclasses.replace(params, **spec.planner.supervisor)
    return Supervisor(params, num_envs, v_max=v_max)


class Controller:
    """A built spec: ``controller(obs, info) -> (actions float32 (N, 2), modes int8 (N,))``.

    ``proposal(obs, info)`` is the planner's own action (the expert's, the policy's or a random
    one), ``supervisor`` the supervisor around it (None unsupervised). :meth:`episode_end` is
    the episode loop's hook (:func:`nav_core.rollout.run_episodes` calls it).
    """

    def __init__(
        self,
        spec: ControllerSpec,
        proposal: ProposalFn,
        num_envs: int,
        supervisor: Any = None,
        command_clearance: Callable[[Any, float], Any] | None = None,
    ) -> None:
        from nav_core.supervisor import SupervisedPolicy

        self.spec = spec
        self.proposal = proposal
        self.supervisor = supervisor
        self._zeros = np.zeros(num_envs, np.int8)
        self._info: Mapping[str, Any] = {}
        self._supervised = None
        if supervisor is not None:
            # SupervisedPolicy calls policy(obs); the planner may read info too (the expert)
            self._supervised = SupervisedPolicy(
                lambda obs: self.proposal(obs, self._info), supervisor, command_clearance
            )

    def __call__(
        self, obs: Mapping[str, Any], info: Mapping[str, Any]
    ) -> tuple[np.ndarray, np.ndarray]:
        if self._supervised is None:
            return np.asarray(self.proposal(obs, info), np.float32), self._zeros
        self._info = info
        actions, modes = self._supervised.act(obs, info)
        return np.asarray(actions, np.float32), np.asarray(modes, np.int8)

    def episode_end(self, ended: np.ndarray) -> None:
        """The worlds of ``ended`` (bool (N,)) begin new episodes: their supervisor rows start
        unlatched, with zeroed counters."""
        if self.supervisor is not None:
            self.supervisor.reset(np.asarray(ended, bool))


def _expert(obs: Mapping[str, Any], info: Mapping[str, Any]) -> Any:
    return np.asarray(info["expert_action"], np.float32)


def build(
    text: str | ControllerSpec,
    num_envs: int,
    *,
    options: Mapping[str, Any] | None = None,
    supervisor: str | Path | None = None,
    root: Path | None = None,
    command_clearance: Callable[[Any, float], Any] | None = None,
    costmap_shape: Sequence[int] | None = None,
    wrap: Callable[[Any], Callable[[Mapping[str, Any]], Any]] | None = None,
    action_box: tuple[Any, Any] | None = None,
    seed: int = 0,
    v_max: float | None = None,
    kinds: Sequence[str] | None = None,
) -> Controller:
    """Build a spec for a batch of ``num_envs`` worlds.

    ``options``: the planners' option values (``rl_policy``, ``rl_dwa_policy``);
    ``supervisor``: a params file for a supervised spec; ``root``: where a relative policy path
    is read from; ``command_clearance``: the env's method (an action-aware supervisor needs
    it); ``costmap_shape``: the env's (checked against a learned policy); ``wrap``: how the
    caller runs a loaded torch policy (the trainer's fixed tiles), default as loaded;
    ``action_box`` (low, high) and ``seed``: the ``random`` planner's; ``v_max``: the
    supervisor's top speed; ``kinds``: the planner kinds the caller accepts (see :func:`parse`).
    """
    spec = text if isinstance(text, ControllerSpec) else parse(text, root, kinds)
    proposal: ProposalFn
    if spec.planner is not None and spec.planner.kind == "expert":
        proposal = _expert
    elif spec.planner is not None and spec.planner.kind == "random":
        if action_box is None:
            raise ConfigError(f"algorithm {spec.text!r} needs the env's action box")
        low, high = action_box
        rng = np.random.default_rng(seed)

        def proposal(obs: Mapping[str, Any], info: Mapping[str, Any]) -> Any:
            return rng.uniform(low, high, size=(num_envs, 2)).astype(np.float32)

    else:
        loaded = load_learned(spec, options, costmap_shape)
        actor = loaded if wrap is None else wrap(loaded)

        def proposal(obs: Mapping[str, Any], info: Mapping[str, Any]) -> Any:
            return actor(obs)

    sup = None
    if spec.supervised:
        sup = build_supervisor(spec, num_envs, supervisor, options, v_max)
    return Controller(spec, proposal, num_envs, sup, command_clearance)
