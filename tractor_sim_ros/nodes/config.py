"""ROS parameters of the tractor nodes (read from ``--ros-args --params-file`` and ``-p``).

Each node declares the run parameters of its role (:data:`PARAMETERS`: every node the common
ones, the conductor and the recorder theirs), so a params file has a ``/**`` block for what every
node reads and a ``/tractor/conductor`` block for the conductor (the shipped
``config/ros/tractor_nodes.yaml``; the launcher writes one such file per run). Physics parameters
are real ROS parameters: nested keys of the parameter file, in a params file's ``/**`` block
(``vehicle: {front_ballast_kg: 1500.0}``) or ``-p vehicle.front_ballast_kg:=1500.0``, checked like
``tractor-sim --set``; every node that hosts a component declares every key of the sections it
reads, with its value in the file's units (``ros2 param list /tractor/<node>``).

Everything read once at start-up is declared read-only (``ros2 param set`` is refused with
"Trying to set a read-only parameter"; the description says it is read once); the conductor's
``rtf`` can change during a run. A key no node knows, a key of another role, a wrong type or an
unreadable scenario is a one-line ``ConfigError`` before t0. Only public rclpy API is used here.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import sys
from dataclasses import dataclass

from ..cosim.errors import ConfigError
from ..cosim.scenario import Scenario, step_count

PACKAGE = "tractor_sim_ros"
T0_FILE = "t0"  # the conductor writes it into stats_dir when it publishes t0 (the launcher watches for it)
#: A process writes ``<its roles joined by "-">`` + this into stats_dir: the exit code its run
#: ended with, before the middleware's teardown (where a teardown hang ends the process with
#: faulthandler's exit 1, the launcher reads the conductor's and a recorder's own code there:
#: nodes.teardown, launcher.Launcher._hung_after_its_run)
RUN_CODE_SUFFIX = ".code"
DEADLINE_POLICIES = ("strict", "hold")
RECORDER_HOSTS = ("conductor", "own")


@dataclass(frozen=True)
class RunParameter:
    """One run parameter: its ROS type, default, description, the roles that read it (``all``,
    or some of ``conductor``/``recorder``) and whether it may change during the run."""

    kind: str  # double | string | string_array
    default: object
    text: str
    roles: tuple[str, ...] = ("all",)
    live: bool = False


_C, _R, _CR = ("conductor",), ("recorder",), ("conductor", "recorder")

#: name -> RunParameter, in the order ``--help`` and docs/how-to/ros.md list them
PARAMETERS: dict[str, RunParameter] = {
    "scenario": RunParameter(
        "string",
        "",
        "scenario YAML: absolute, relative to the working directory, or to the "
        "package's share directory (e.g. config/scenarios/plough_1d.yaml)",
    ),
    "duration_s": RunParameter("double", 0.0, "simulated time in s; 0 = the scenario's"),
    "step_s": RunParameter("double", 0.0, "macro step H in s; 0 = the scenario's"),
    "participants": RunParameter(
        "string_array",
        [""],
        "who must acknowledge every tick (built-in or a user's node "
        "speaking the same topics); empty: the scenario's components",
    ),
    "external": RunParameter(
        "string_array",
        [""],
        "participants that are not built-in nodes of this run (a user's "
        "controller): with deadline_policy hold they run free",
    ),
    "deadline_policy": RunParameter(
        "string",
        "strict",
        "paced runs: 'strict' (the plant waits for every participant) "
        "or 'hold' (the plant keeps real time; an external "
        "participant's command missing at a tick is held)",
    ),
    "run_id": RunParameter(
        "string",
        "",
        "this run's id: nodes ignore another run's start-up messages (empty: join the first conductor seen)",
    ),
    "timeout_s": RunParameter(
        "double", 5.0, "a participant silent for longer is named and the run stops; 0 = wait forever"
    ),
    "startup_timeout_s": RunParameter("double", 60.0, "how long to wait for matching before t0; 0 = wait forever"),
    "stats_dir": RunParameter("string", "", "write per-process CPU statistics into this directory"),
    "rtf": RunParameter(
        "double",
        0.0,
        "real-time factor to pace to (1.0 = wall clock); 0 = as fast as possible. May change during the run",
        _C,
        live=True,
    ),
    "results_json": RunParameter("string", "", "write the cycle results here (a failed run too, with its status)", _C),
    "timeseries_csv": RunParameter(
        "string", "", "write the recorded time series here (a failed run: up to the failure)", _C
    ),
    "views_rate_hz": RunParameter(
        "double",
        30.0,
        "publish the standard views (/tractor/odom, /tf, /tractor/joint_states, /tractor/wrench/*, "
        "/diagnostics) at this rate of simulated time [Hz], on whole ticks: every "
        "max(1, floor(1 / (rate H))) ticks (30 Hz at H = 10 ms: every 3rd, 33.3 Hz); 0 = none",
        _CR,
    ),
    "views_every_ticks": RunParameter(
        "double",
        0.0,
        "deprecated since 0.3.0, use views_rate_hz (removed in 0.5.0): the views every N ticks "
        "(0 = none); read only where given",
        _CR,
    ),
    "bag_path": RunParameter(
        "string", "", "record the run into this new bag directory (must not exist); empty: no bag", _CR
    ),
    "bag_storage": RunParameter("string", "mcap", "mcap (default) or sqlite3", _CR),
    "recorder_host": RunParameter(
        "string",
        "conductor",
        "where the recorder runs when bag_path is set: "
        "'conductor' (in its process, fed with the bytes it takes) "
        "or 'own' (a recorder node of its own)",
        _C,
    ),
    "mode": RunParameter("string", "ros", "the `mode` written into the results", _CR),
}
_ROS_OWN = {"use_sim_time", "start_type_description_service"}


def role_of(name: str) -> str:
    """A node's role for its parameters: ``conductor``, ``recorder`` or a component (``all``)."""
    return name if name in ("conductor", "recorder") else "all"


def parameters_of(name: str) -> dict[str, RunParameter]:
    """The run parameters the node ``name`` declares (the common ones and its role's; the
    conductor also those of the recorder it hosts)."""
    role = role_of(name)
    roles = {"all", role} | ({"recorder"} if role == "conductor" else set())
    return {k: p for k, p in PARAMETERS.items() if set(p.roles) & roles}


@dataclass
class RunConfig:
    scenario: Scenario
    participants: tuple[str, ...]
    steps: int
    timeout_s: float
    startup_timeout_s: float
    rtf: float
    results_json: str
    timeseries_csv: str
    mode: str
    stats_dir: str
    use_sim_time: bool
    bag_path: str = ""
    bag_storage: str = "mcap"
    recorder_host: str = "conductor"
    #: the views' period in ticks, from views_rate_hz (cosim.views.views_every_ticks); 0: none
    views_every_ticks: int = 3
    external: tuple[str, ...] = ()
    deadline_policy: str = "strict"
    run_id: str = ""
    params_digest: str = ""

    @property
    def observers(self) -> tuple[str, ...]:
        """Nodes without a state topic that acknowledge every tick: a recorder of its own."""
        return ("recorder",) if self.bag_path and self.recorder_host == "own" else ()

    @property
    def free_running(self) -> tuple[str, ...]:
        """The participants the conductor does not wait for (deadline_policy hold, paced)."""
        return self.external if self.deadline_policy == "hold" else ()


def resolve_scenario(text: str) -> str:
    """The scenario file a ``scenario`` parameter names (see PARAMETERS)."""
    if not text:
        raise ConfigError("no scenario given", file="--params-file", key="scenario")
    text = os.path.expanduser(text)
    if os.path.isabs(text):
        return text
    candidates = [os.path.abspath(text)]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(os.path.join(get_package_share_directory(PACKAGE), text))
    except Exception:  # not installed in an ament prefix
        pass
    candidates.append(os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), text))
    for path in candidates:
        if os.path.isfile(path):
            return path
    return candidates[0]


def _value(value, name: str, kind: str, source: str):
    if kind == "double":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise ConfigError(f"expected a number >= 0, got {value!r}", file=source, key=name)
        return float(value)
    if kind == "string":
        if not isinstance(value, str):
            raise ConfigError(f"expected a string, got {value!r}", file=source, key=name)
        return value
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"expected a list of names, got {value!r}", file=source, key=name)
    return tuple(v for v in value if v)


def make_node(name: str, context=None):
    """A tractor node (namespace /tractor) that declares every parameter it was given, so that
    :func:`read_config` finds them through the public API."""
    from rclpy.node import Node

    from ..wire import NAMESPACE
    from .ros_logging import install as install_ros_logging

    node = Node(name, namespace=NAMESPACE, context=context, automatically_declare_parameters_from_overrides=True)
    install_ros_logging(node)  # the package's logging records to this node's ROS logger (nodes.ros_logging)
    return node


def check_namespace(node) -> None:
    """Refuse a node started in another namespace than ``/tractor`` (``-r __ns:=/t2``, a launch
    file's ``namespace=``, ``PushRosNamespace``): every topic of the run is absolute under
    /tractor and /clock is one per ROS domain, so a namespaced node would join whatever run holds
    the domain while its user believes it apart. One line, exit 2, before anything else."""
    from ..wire import NAMESPACE

    namespace = node.get_namespace()
    if namespace != NAMESPACE:
        raise ConfigError(
            f"node {node.get_name()} started in namespace {namespace}: a tractor run lives under {NAMESPACE} "
            "only (its topics are absolute and /clock is one per ROS domain); start it without a namespace "
            "and give a second run a ROS_DOMAIN_ID of its own",
            file="--ros-args",
            key=f"__ns:={namespace}",
        )


def _descriptor(text: str, read_only: bool = False):
    from rcl_interfaces.msg import ParameterDescriptor

    return ParameterDescriptor(description=text, dynamic_typing=True, read_only=read_only)


READ_ONCE = " (read once at start-up: set it before the run)"


def ros_argument_sections(argv: list[str]) -> list[str]:
    """The arguments inside every ``--ros-args ... [--]`` section of ``argv``, in order."""
    out, inside = [], False
    for arg in argv:
        if arg == "--ros-args":
            inside = True
        elif arg == "--" and inside:
            inside = False
        elif inside:
            out.append(arg)
    return out


def _block_matches(block: str, fqn: str) -> bool:
    """Whether a params file's node block (``/**``, ``/tractor/conductor``, ``tractor/*``,
    ``/**/conductor``) names the node ``fqn`` (rcl's wildcards: ``*`` one token, ``**`` any)."""
    block = block if block.startswith("/") else "/" + block
    if "*" not in block:
        return block == fqn
    pattern = re.escape(block).replace(r"/\*\*/", "(?:/.*)?/").replace(r"\*\*", ".*").replace(r"\*", "[^/]*")
    return re.fullmatch(pattern, fqn) is not None


def _flat(values: dict, prefix: str = "") -> dict:
    """A params block's nested keys as the dotted names rclpy gives them."""
    out = {}
    for key, value in values.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


@dataclass(frozen=True)
class ParameterLayer:
    """One source of a node's parameters: where it comes from, its place on the command line,
    whether rcl files it as a wildcard block (``/**``, and every ``-p``), name -> value (YAML)."""

    source: str
    position: int
    wildcard: bool
    values: dict


def parameter_layers(argv: list[str], fqn: str) -> list[ParameterLayer]:
    """Every source of parameters the node ``fqn`` reads from its command line, lowest first
    (the order of :func:`_given`): each ``--params-file`` in order, in one file its wildcard
    blocks and then its own, then every ``-p name:=value`` rule in order."""
    import yaml

    ros = ros_argument_sections(argv)
    files, rules = [], []
    for i, arg in enumerate(ros[:-1]):
        if arg == "--params-file":
            files.append((i, ros[i + 1]))
        elif arg in ("-p", "--param"):
            rules.append((i, ros[i + 1]))
    layers = []
    for pos, path in files:
        try:
            with open(path, encoding="utf-8") as fh:
                data = yaml.safe_load(fh) or {}
        except (OSError, yaml.YAMLError):
            continue  # rcl has refused it already at rclpy.init
        blocks = [(str(b), v) for b, v in data.items() if isinstance(v, dict) and _block_matches(str(b), fqn)]
        for wild in (True, False):
            for block, body in blocks:
                if ("*" in block) == wild and isinstance(body.get("ros__parameters"), dict):
                    layers.append(ParameterLayer(f"{path} [{block}]", pos, wild, _flat(body["ros__parameters"])))
    for pos, rule in rules:
        key, sep, text = rule.partition(":=")
        if not sep:
            continue
        if ":" in key:  # node:name:=value
            node, key = key.split(":", 1)
            if node not in (fqn.rsplit("/", 1)[-1], fqn):
                continue
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            continue
        layers.append(ParameterLayer(f"-p {key}", pos, True, {key: value}))
    return layers


def _given(node, argv: list[str] | None = None) -> dict:
    """Every parameter the node was given, name -> value, in the order a ROS user expects:
    the shipped defaults < each ``--params-file`` in command-line order (the package's, then a
    user's, then a launch file's inline parameters; each file block by block, ``/**`` then the
    node's own) < ``-p`` on the command line. rcl puts a node's own block above every wildcard
    block whatever file it is in, ``-p`` included (the shipped ``/tractor/conductor`` block
    outranked a user's inline ``results_json``): where rcl picked another source than this
    order, the value of this order's source is used and the node's parameter set to it."""
    names = node.list_parameters([], 0).names
    given = {n: node.get_parameter(n).value for n in names}
    layers = parameter_layers(sys.argv if argv is None else argv, node.get_fully_qualified_name())
    for key in given:
        ours = [layer for layer in layers if key in layer.values]
        if not ours:
            continue
        rcl = sorted(ours, key=lambda layer: (not layer.wildcard, layer.position))
        if ours[-1] is rcl[-1]:
            continue  # rcl picked the same source: keep its typing of the value
        value = ours[-1].values[key]
        if isinstance(value, list):
            value = _ros_list(value)
        given[key] = value
        if key == "use_sim_time":
            from rclpy.parameter import Parameter

            node.set_parameters([Parameter(key, value=bool(value))])
        else:
            node.undeclare_parameter(key)
            node.declare_parameter(key, value, _descriptor(f"given by {ours[-1].source}"), ignore_override=True)
    return given


def _ros_list(values: list) -> list:
    """A YAML list as a ROS array holds it: numbers all floats when any is one."""
    if any(isinstance(v, float) for v in values) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in values
    ):
        return [float(v) for v in values]
    return values


def params_digest(scenario: Scenario) -> str:
    """A short digest of every parameter value the scenario resolved (with its overrides): the
    conductor sends it, a node that loaded other values refuses to run with it. A file the
    parameters name (the fuel map, the cycle) counts by its content, not its path: an installed
    copy and a checkout's are the same parameters; bookkeeping keys (``_source``) do not count."""

    def by_content(value):
        if isinstance(value, dict):
            return {k: by_content(v) for k, v in value.items() if not str(k).startswith("_")}
        if isinstance(value, str) and os.path.isfile(value):
            with open(value, "rb") as fh:
                return "sha256:" + hashlib.sha256(fh.read()).hexdigest()
        return value

    text = json.dumps(
        {"params": by_content(scenario.params), "duration_s": scenario.duration_s, "step_s": scenario.step_s},
        sort_keys=True,
        default=lambda o: o.tolist() if hasattr(o, "tolist") else repr(o),
    )
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def read_config(node, source: str = "--params-file", argv: list[str] | None = None) -> RunConfig:
    """Declare and check the run parameters of ``node``'s role (created with
    ``automatically_declare_parameters_from_overrides=True``), given in the order of
    :func:`_given` on the command line ``argv`` (default ``sys.argv``); load the scenario."""
    from ..plants import load_scenario  # the plant the scenario names

    check_namespace(node)
    name = node.get_name()
    mine = parameters_of(name)
    given = _given(node, argv)
    for key in sorted(given):
        if key in mine or key in _ROS_OWN or "." in key:
            continue
        if key in PARAMETERS:
            roles = " and ".join(PARAMETERS[key].roles)
            raise ConfigError(
                f"a parameter of the {roles}, not of {name}: give it in the /tractor/{PARAMETERS[key].roles[0]} "
                "block of the params file",
                file=source,
                key=key,
            )
        raise ConfigError(
            f"unknown parameter; valid for {name}: {', '.join(mine)}, use_sim_time, or a dotted physics "
            "parameter key (vehicle.front_ballast_kg)",
            file=source,
            key=key,
        )
    v = {}
    for key, p in PARAMETERS.items():
        value = given.get(key, p.default)
        if key in mine:
            if key in given:
                node.undeclare_parameter(key)  # declared from the overrides: again with its description
            node.declare_parameter(  # its value already the override's, in the order of _given
                key,
                value,
                _descriptor(p.text + ("" if p.live else READ_ONCE), read_only=not p.live),
                ignore_override=True,
            )
        v[key] = _value(value, key, p.kind, source)
    # physics parameters as nested ROS parameters: `-p vehicle.front_ballast_kg:=1500`, or the
    # same keys nested in a --params-file (rclpy flattens them to dotted names); checked below by
    # the scenario loader exactly like `tractor-sim --set` (a wrong key is named with a suggestion)
    physics = {
        n: (list(val) if isinstance(val, (list, tuple)) else val)
        for n, val in given.items()
        if "." in n and not n.startswith("qos_overrides.")
    }
    for key, allowed in (
        ("recorder_host", RECORDER_HOSTS),
        ("deadline_policy", DEADLINE_POLICIES),
        ("bag_storage", ("mcap", "sqlite3")),
    ):
        if v[key] not in allowed:
            raise ConfigError(f"expected {' or '.join(allowed)}, got {v[key]!r}", file=source, key=key)
    scenario = load_scenario(
        resolve_scenario(v["scenario"]),
        physics,
        v["duration_s"] or None,
        v["step_s"] or None,
        override_sources={k: source for k in physics},
    )
    for key in ("participants", "external"):
        names = v[key]
        bad = [p for p in names if p not in scenario.subsystems]
        if bad or len(set(names)) != len(names):
            raise ConfigError(
                f"expected distinct names among {', '.join(scenario.subsystems)}, got {list(names)}",
                file=source,
                key=key,
            )
    participants = v["participants"] or scenario.subsystems
    external = tuple(dict.fromkeys(v["external"] + tuple(e.name for e in scenario.entries if e.external)))
    if any(e not in participants for e in external):
        raise ConfigError(f"expected participants, got {list(external)}", file=source, key="external")
    if name == "conductor" and v["deadline_policy"] == "hold":
        if v["rtf"] <= 0:
            raise ConfigError(
                "deadline policy hold keeps the plant on the wall clock: give rtf > 0 (e.g. 1.0)",
                file=source,
                key="deadline_policy",
            )
        if v["bag_path"] and v["recorder_host"] == "own":
            raise ConfigError(
                "deadline policy hold records with the conductor's recorder: recorder_host conductor",
                file=source,
                key="recorder_host",
            )
    try:
        steps = step_count(scenario.duration_s, scenario.step_s)
    except ValueError as exc:
        raise ConfigError(str(exc), file=source, key="duration_s") from None
    return RunConfig(
        scenario,
        participants,
        steps,
        v["timeout_s"],
        v["startup_timeout_s"],
        v["rtf"],
        v["results_json"],
        v["timeseries_csv"],
        v["mode"],
        v["stats_dir"],
        bool(node.get_parameter("use_sim_time").value),
        v["bag_path"],
        v["bag_storage"],
        v["recorder_host"],
        _views_every_ticks(node, v, scenario.step_s, source, "views_every_ticks" in given),
        external,
        v["deadline_policy"],
        v["run_id"],
        params_digest(scenario),
    )


def _views_every_ticks(node, v: dict, step_s: float, source: str, old_given: bool) -> int:
    """The views' period in ticks: ``views_rate_hz`` on whole ticks (cosim.views.views_every_ticks),
    or the deprecated ``views_every_ticks`` where it is given (``old_given``), with its
    DeprecationWarning (also in the node's log: a node's warnings are not shown)."""
    from ..cosim.deprecation import renamed_message
    from ..cosim.views import views_every_ticks

    every = v["views_every_ticks"]
    if old_given:
        message = renamed_message(
            "tractor_sim_ros.nodes run parameter views_every_ticks",
            "views_rate_hz (a rate of simulated time)",
            since="0.3.0",
            removed_in="0.5.0",
        )
        import warnings

        warnings.warn(message, DeprecationWarning, stacklevel=2)
        node.get_logger().warning(message)
        if every != int(every):
            raise ConfigError(f"expected a whole number of ticks, got {every!r}", file=source, key="views_every_ticks")
        return int(every)
    try:
        return views_every_ticks(v["views_rate_hz"], step_s)
    except ValueError:
        raise ConfigError(
            f"expected a rate >= 0 Hz, got {v['views_rate_hz']!r}", file=source, key="views_rate_hz"
        ) from None


def declare_component_parameters(node, scenario: Scenario, name: str) -> list[str]:
    """Declare, read-only, every parameter key the hosted component ``name`` reads, with its
    value in the file's units (an override given on the command line stays as given)."""
    values = scenario.raw_parameters_of(name)
    declared = []
    for key, value in values.items():
        if isinstance(value, list):
            value = [float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x for x in value]
        if node.has_parameter(key):
            current = node.get_parameter(key).value
            node.undeclare_parameter(key)
            value = list(current) if isinstance(current, (list, tuple)) else current
        node.declare_parameter(  # an override's value already taken above, in the order of _given
            key,
            value,
            _descriptor(f"{name}: physics parameter of the parameter file" + READ_ONCE, read_only=True),
            ignore_override=True,
        )
        declared.append(key)
    return declared


def rtf_refusal(value) -> str | None:
    """Why ``value`` cannot be the conductor's ``rtf`` (a real-time factor: a finite number >= 0),
    or None if it can."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0 or value == float("inf"):
        return f"rtf: expected a number >= 0, got {value!r}"
    return None


def check_rtf_set(params):
    """``ros2 param set`` on the conductor from the moment its node exists: rclpy answers the
    parameter services whenever the node is spun, and start-up spins it (the domain probe while
    the start is solved) before the conductor's own callback is registered (nodes/conductor.py
    ``on_set_parameters``, which applies the value; a value set before it is the pace from t0:
    nodes/executables.py ``attach_parameters``). A bad ``rtf`` is refused here, as during the run."""
    from rcl_interfaces.msg import SetParametersResult

    for p in params:
        if p.name == "rtf" and (reason := rtf_refusal(p.value)) is not None:
            return SetParametersResult(successful=False, reason=reason)
    return SetParametersResult(successful=True)


def check_participants(cfg: RunConfig) -> None:
    listed = set(cfg.participants)
    graph = cfg.scenario.graph
    for name in cfg.participants:
        needs = set(graph.sources_of[name])
        if needs - listed:
            raise ConfigError(
                f"{name} needs the outputs of {', '.join(sorted(needs - listed))}, which is not a participant",
                file="--params-file",
                key="participants",
            )
