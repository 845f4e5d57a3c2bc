"""Which nodes a run needs, with their parameters: the one plan behind ``tractor-sim launch`` and
``launch/tractor.launch.py`` (which ``tractor.launch.xml`` includes).

The nodes follow the scenario: one per component (the plant's and every added one: the hitch,
an implement, a PTO, a user's ``module:Class``), except external participants (the user's own
nodes: the scenario's ``external: true`` entries and those left out with ``without``); and the
conductor, which hosts the recorder when a bag is asked for (or a recorder node of its own).
Every node is the one executable ``tractor_sim_node`` under the node name of its role::

    ros2 run tractor_sim_ros tractor_sim_node --ros-args -r __node:=hitch -r __ns:=/tractor \\
        --params-file run.yaml

Parameters come in two parts: ``common`` (every node: the scenario, the run's id, the timeouts,
the physics overrides as nested keys) and each node's own (the conductor's pacing, outputs and
bag). :func:`params_file_data` writes them as a ROS params file: a ``/**`` block and a block per
role.
"""

from __future__ import annotations

import os
import uuid
from dataclasses import dataclass, field

import yaml

EXECUTABLE = "tractor_sim_node"
NAMESPACE = "/tractor"


@dataclass
class NodeSpec:
    """One node of a run: its name (its role), the executable, namespace, its own parameters."""

    name: str
    executable: str = EXECUTABLE
    namespace: str = NAMESPACE
    parameters: dict = field(default_factory=dict)

    def ros_args(self, params_files: list[str] = (), common: dict | None = None) -> list[str]:
        """The ``--ros-args`` a ``ros2 run`` of this node takes: the remaps, the params files,
        then ``common`` and its own parameters as ``-p`` (nested keys dotted)."""
        args = ["--ros-args", "-r", f"__node:={self.name}", "-r", f"__ns:={self.namespace}"]
        for path in params_files:
            args += ["--params-file", path]
        for key, value in flatten({**(common or {}), **self.parameters}).items():
            args += ["-p", f"{key}:={ros_value(value)}"]
        return args


@dataclass
class RunPlan:
    """The nodes a run starts, the parameters all of them read, and who is left to the user."""

    nodes: list[NodeSpec]
    common: dict
    external: tuple[str, ...]
    run_id: str
    #: the parameters a launch file's caller gave as arguments (they outrank a user's params file)
    given: frozenset = frozenset()

    def node(self, name: str) -> NodeSpec:
        return next(n for n in self.nodes if n.name == name)


def flatten(values: dict, prefix: str = "") -> dict:
    """Nested parameter mappings as ROS parameter names (``{"vehicle": {"a": 1}}`` -> ``vehicle.a``)."""
    out = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def nest(dotted: dict) -> dict:
    """Dotted physics overrides (``--set vehicle.front_ballast_kg=1500``) as the nested mapping a
    params file holds; a list of numbers becomes all floats when any is one (a ROS array has one type)."""
    out: dict = {}
    for key, value in dotted.items():
        parts = key.split(".")
        d = out
        for part in parts[:-1]:
            d = d.setdefault(part, {})
        if isinstance(value, (list, tuple)):
            value = list(value)
            if any(isinstance(v, float) for v in value) and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
            ):
                value = [float(v) for v in value]
        d[parts[-1]] = value
    return out


def ros_value(value) -> str:
    """A parameter value as ``-p name:=VALUE`` takes it (YAML)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(ros_value(v) for v in value) + "]"
    if isinstance(value, str):
        # ROS reads the value as YAML with its own typing ("4947e8" is a double there, "on" a
        # bool): a string is always quoted
        return "'" + value.replace("'", "''") + "'"
    return repr(value)


def new_run_id() -> str:
    """A fresh run id: short, unique enough to tell two runs on one ROS domain apart; it starts
    with a letter, so that no YAML reader takes it for a number."""
    return "r" + uuid.uuid4().hex[:11]


class _Quoted(str):
    """A string value a params file holds in quotes."""


class _ParamsDumper(yaml.SafeDumper):
    pass


_ParamsDumper.add_representer(
    _Quoted, lambda dumper, v: dumper.represent_scalar("tag:yaml.org,2002:str", str(v), style="'")
)


def dump_params_file(data: dict, stream) -> None:
    """Write a ROS params file with every string value quoted: ROS types an unquoted value
    itself (a run id ``4947893316e4``, a path ``123`` would become numbers)."""

    def quoted(node):
        if isinstance(node, dict):
            return {k: quoted(v) for k, v in node.items()}
        if isinstance(node, list):
            return [quoted(v) for v in node]
        return _Quoted(node) if isinstance(node, str) else node

    yaml.dump(quoted(data), stream, Dumper=_ParamsDumper, sort_keys=False)


@dataclass(frozen=True)
class RunRequest:
    """One run of ``tractor-sim launch`` as its user asks for it, built once from the command
    line (``cli.launch``) and handed to :class:`tractor_sim_ros.launcher.Launcher`, which turns it
    into the run's nodes and parameters (:meth:`plan`, the plan a launch file gets from the same
    :func:`plan`). Paths are absolute; times in s; ``duration_s`` 0 is the scenario's own."""

    scenario_path: str
    #: dotted physics overrides (``--set``), in the parameter file's units
    overrides: dict = field(default_factory=dict)
    duration_s: float = 0.0
    #: the nodes not started here: ``--without`` and the scenario's ``external`` entries
    without: tuple[str, ...] = ()
    composed: bool = False
    rtf: float = 0.0  # 0: as fast as possible
    deadline_policy: str = "strict"
    timeout_s: float = 5.0  # a silent node is named after it; 0: wait forever
    startup_timeout_s: float = 60.0
    views_rate_hz: float = 30.0  # the views' rate of simulated time (cosim.views.views_every_ticks); 0: none
    views_every_ticks: int = -1  # deprecated since 0.3.0 (the nodes warn): every N ticks; -1: not given
    timeseries_csv: str = ""  # "" : none
    bag_path: str = ""  # "" : no bag
    bag_storage: str = "mcap"
    recorder_process: bool = False
    run_id: str = ""
    #: the scenario as the command loaded it from these values (the plan reuses it; not compared)
    scenario: object = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("scenario_path", "timeseries_csv", "bag_path"):
            value = getattr(self, name)
            if value:
                object.__setattr__(self, name, os.path.abspath(value))
        object.__setattr__(self, "without", tuple(self.without))

    @property
    def mode(self) -> str:
        """The ``mode`` the results carry."""
        return "ros-composed" if self.composed else "ros-processes"

    def plan(self, work_dir: str) -> RunPlan:
        """The run's nodes and parameters; the conductor's results and every node's statistics
        go into ``work_dir`` (``results.json``, ``stats/``)."""
        conductor = {
            "rtf": float(self.rtf),
            "results_json": os.path.join(work_dir, "results.json"),
            "timeseries_csv": self.timeseries_csv,
            "mode": self.mode,
            "bag_storage": self.bag_storage,
            "views_rate_hz": float(self.views_rate_hz),
            **({} if self.views_every_ticks < 0 else {"views_every_ticks": float(self.views_every_ticks)}),
        }
        run = {
            "timeout_s": float(self.timeout_s),
            "startup_timeout_s": float(self.startup_timeout_s),
            "stats_dir": os.path.join(work_dir, "stats"),
            "deadline_policy": self.deadline_policy,
        }
        return plan(
            self.scenario_path,
            bag=self.bag_path,
            without=self.without,
            duration_s=self.duration_s,
            physics=self.overrides,
            run=run,
            conductor=conductor,
            recorder_process=self.recorder_process,
            run_id=self.run_id,
            scenario=self.scenario,
        )


def plan(
    scenario_path: str,
    *,
    bag: str = "",
    without: tuple[str, ...] = (),
    use_sim_time: bool = True,
    duration_s: float = 0.0,
    physics: dict | None = None,
    run: dict | None = None,
    conductor: dict | None = None,
    recorder_process: bool = False,
    run_id: str = "",
    user_params_file: str = "",
    given: frozenset | set | None = None,
    scenario=None,
) -> RunPlan:
    """The nodes of a run of ``scenario_path`` (module doc). ``physics``: dotted overrides;
    ``run``: more common run parameters (timeouts, ``deadline_policy``); ``conductor``: more of
    the conductor's (``rtf``, ``results_json``, ...). ``given``: the parameters given as launch
    arguments (:func:`given_launch_arguments`; None: all of them); the others yield to
    ``user_params_file``, whose ``/**`` scenario and duration then also choose the nodes.
    ``scenario``: the scenario already loaded from these arguments (not loaded again)."""
    from ..cosim.errors import ConfigError
    from ..plants import load_scenario
    from .config import resolve_scenario

    given = frozenset(PARAMETER_NAMES) if given is None else frozenset(given)
    user = _wildcard_block(user_params_file)
    if "scenario" not in given and isinstance(user.get("scenario"), str) and user["scenario"]:
        scenario_path, scenario = user["scenario"], None
    if "duration_s" not in given and isinstance(user.get("duration_s"), (int, float)):
        duration_s, scenario = float(user["duration_s"]), None
    path = resolve_scenario(scenario_path)
    if scenario is None:
        scenario = load_scenario(path, physics or {}, duration_s or None)
    for key, value in (physics or {}).items():
        if isinstance(value, (list, tuple)) and not value:
            raise ConfigError(
                "an empty list cannot travel as a ROS parameter (ROS types an array by its elements); "
                "`tractor-sim run` takes it, or leave the key at its file value",
                file="--set",
                key=key,
            )
    unknown = [n for n in without if n not in scenario.subsystems]
    if unknown:
        raise ConfigError(f"unknown node; valid: {', '.join(scenario.subsystems)}", file="without", key=unknown[0])
    external = tuple(dict.fromkeys(tuple(without) + tuple(e.name for e in scenario.entries if e.external)))
    run_id = run_id or new_run_id()
    common = {
        "use_sim_time": bool(use_sim_time),
        "scenario": os.path.abspath(path),
        "run_id": run_id,
        "duration_s": float(duration_s or 0.0),
        "participants": list(scenario.subsystems),
        "external": list(external) or [""],
        **(run or {}),
        **nest(physics or {}),
    }
    nodes = [NodeSpec(name) for name in scenario.subsystems if name not in external]
    cond = {}
    if bag:
        cond.update({"bag_path": os.path.abspath(bag), "recorder_host": "own" if recorder_process else "conductor"})
    cond.update(conductor or {})
    nodes.insert(0, NodeSpec("conductor", parameters=cond))
    if bag and recorder_process:
        rec = {
            k: cond[k] for k in ("bag_path", "bag_storage", "views_rate_hz", "views_every_ticks", "mode") if k in cond
        }
        nodes.insert(1, NodeSpec("recorder", parameters=rec))
    return RunPlan(nodes, common, external, run_id, given)


def params_file_data(run_plan: RunPlan, keys=None) -> dict:
    """The run's ROS params file: the common parameters for ``/**``, each node's own in its
    block; only the parameter names ``keys`` pick (a physics key by its section) when given."""

    def pick(values: dict) -> dict:
        return {k: v for k, v in values.items() if keys is None or k in keys}

    data = {"/**": {"ros__parameters": pick(run_plan.common)}}
    for node in run_plan.nodes:
        if pick(node.parameters):
            data[f"{node.namespace}/{node.name}"] = {"ros__parameters": pick(node.parameters)}
    return data


#: launch argument -> the run parameters it sets
LAUNCH_ARGUMENT_PARAMETERS = {
    "scenario": ("scenario",),
    "bag": ("bag_path", "recorder_host"),
    "without": ("external",),
    "duration": ("duration_s",),
    "rtf": ("rtf",),
    "deadline_policy": ("deadline_policy",),
    "json": ("results_json",),
    "timeseries": ("timeseries_csv",),
    "use_sim_time": ("use_sim_time",),
    "run_id": ("run_id",),
}
PARAMETER_NAMES = frozenset(n for names in LAUNCH_ARGUMENT_PARAMETERS.values() for n in names)


def given_launch_arguments(values: dict, defaults: dict) -> frozenset:
    """The run parameters set by the launch arguments a caller gave (``name:=value`` other than
    its default: a launch file cannot tell a default given explicitly from none)."""
    return frozenset(
        p
        for name, params in LAUNCH_ARGUMENT_PARAMETERS.items()
        if name in values and values[name] != defaults.get(name)
        for p in params
    )


def _wildcard_block(path: str) -> dict:
    """The ``/**`` parameters of a user's params file ({} without one)."""
    if not path:
        return {}
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh) or {}
    except (OSError, yaml.YAMLError):
        return {}  # the nodes refuse it with the file named
    block = data.get("/**") if isinstance(data, dict) else None
    params = block.get("ros__parameters") if isinstance(block, dict) else None
    return params if isinstance(params, dict) else {}


def run_params_files(run_plan: RunPlan, shipped: str, user_file: str = "") -> list[str]:
    """The params files every node of a launch-file run reads, lowest first: the shipped one,
    the run's defaults, the user's, then what the launch arguments gave (rcl would let any
    node's own block outrank a later ``/**`` one; the nodes read them in this order,
    ``nodes.config._given``). Written into one temporary directory that goes when the process
    that launches ends (``ros2 launch`` exits after its last node)."""
    import atexit
    import shutil
    import tempfile

    tmp = tempfile.mkdtemp(prefix="tractor_run_")
    atexit.register(shutil.rmtree, tmp, True)

    def write(name: str, data: dict) -> str:
        path = os.path.join(tmp, name)
        with open(path, "w", encoding="utf-8") as fh:
            dump_params_file(data, fh)
        return path

    if not user_file:
        return [shipped, write("run.yaml", params_file_data(run_plan))]
    names = {k for values in [run_plan.common, *(n.parameters for n in run_plan.nodes)] for k in values}
    given = set(run_plan.given)
    return [
        shipped,
        write("defaults.yaml", params_file_data(run_plan, names - given)),
        user_file,
        write("given.yaml", params_file_data(run_plan, given)),
    ]
