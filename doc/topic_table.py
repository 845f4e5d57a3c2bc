"""Print the docs' (docs/how-to/ros.md) topic table (Markdown) from the components' declared ports.

Run: ``.venv/bin/python doc/topic_table.py [--3d]``. Each field with its port's unit (SI, also
the suffix of its name; ``1``: dimensionless), as declared (docs/reference/ports.md).
"""

import os
import sys

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))

from make_node_graph import CLASSES, edges  # noqa: E402


def fields(cls) -> str:
    """The fields of a component's state message: each port with its unit."""
    return ", ".join(f"`{p.name}` [{p.unit}]" for p in cls.declared_ports())


def main():
    if "--3d" in sys.argv:  # the two topics the 3-D tractor changes (body.multibody_3d, tyre.brixius_3d)
        from tractor_sim_ros.tractor.multibody import MultibodyBodyComponent, Tyre3dComponent

        print("| topic | type | publisher | fields used (`name[i]` → `position[i]` [unit]) |")
        print("|---|---|---|---|")
        for cls in (MultibodyBodyComponent, Tyre3dComponent):
            print(
                f"| `/tractor/{cls.name}/state` | sensor_msgs/JointState | {cls.name} ({cls.__name__}) | "
                f"{fields(cls)} |"
            )
        return
    # (the package's nodes read their inputs from the relayed bus; an external node in the place
    # of a consumer reads the state topics its component's inputs come from)
    subs = {}
    for (src, dst), _ in edges().items():
        subs.setdefault(src, []).append(dst)
    print("| topic | type | publisher | subscribers | fields used (`name[i]` → `position[i]` [unit]) |")
    print("|---|---|---|---|---|")
    print(
        "| `/clock` | rosgraph_msgs/Clock | conductor | recorder, external nodes, `use_sim_time` nodes; the "
        "conductor (another run's tick) | `clock`: tick time t_k = k·H [s, ns] |"
    )
    print(
        "| `/tractor/lockstep/bus` | sensor_msgs/JointState | conductor | every package participant | the release "
        "of t_k: `header.stamp` = t_k, `header.frame_id` = `run_id=<id>`; the fields of every state topic below that "
        "a package participant reads, as received |"
    )
    for cls in CLASSES:
        readers = sorted(subs.get(cls.name, []))
        print(
            f"| `/tractor/{cls.name}/state` | sensor_msgs/JointState | {cls.name} | conductor, recorder"
            f"{'; an external ' + ' or '.join(readers) if readers else ''} | "
            f"`header.stamp` = time the values are valid at; {fields(cls)} |"
        )
    print(
        "| `/tractor/lockstep/initial` | sensor_msgs/JointState (reliable, transient-local) | conductor | every node | "
        "the whole bus valid at t0 (stamp 0) |"
    )
    print(
        "| `/tractor/lockstep/wiring` | diagnostic_msgs/DiagnosticStatus (reliable, transient-local) | conductor | "
        "external nodes, other conductors | `protocol` (3), `step_s`, `ticks`, `run_id`, `scenario`, `conductor_pid`, "
        "`host`, `started_unix_s`, `params_digest`, `deadline_policy`, `free_running`, `<name>.outputs` / "
        "`<name>.inputs` / `<name>.optional` |"
    )
    print(
        "| `/tractor/lockstep/ack/<node>` | rosgraph_msgs/Clock | each participant; recorder | conductor | "
        "`clock`: t0 = matched and ready; the recorder also acknowledges every stored tick t_k+1 |"
    )
    print(
        "| `/tractor/lockstep/status` | diagnostic_msgs/DiagnosticStatus | conductor, nodes | every node, recorder | "
        "`level`, `name`, `message` (one line), `values`: event = done/error, node, run_id, results |"
    )
    print(
        "| `/tractor/lockstep/held/<node>` | sensor_msgs/JointState | conductor | the node's external consumers, "
        "recorder | "
        "deadline policy hold: a free-running node's command held over [t_k, t_k + H), stamped t_k |"
    )


if __name__ == "__main__":
    main()
