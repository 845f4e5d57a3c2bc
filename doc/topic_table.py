"""Print the README topic table (Markdown) from the subsystems' declared ports.

Run: ``.venv/bin/python doc/topic_table.py``. Units are part of every signal name (SI).
"""

import os
import sys

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))

from make_node_graph import CLASSES, edges  # noqa: E402


def main():
    subs = {}
    for (src, dst), _ in edges().items():
        subs.setdefault(src, []).append(dst)
    print("| topic | type | publisher | subscribers | fields used (`name[i]` → `position[i]`, SI units in the name) |")
    print("|---|---|---|---|---|")
    print("| `/clock` | rosgraph_msgs/Clock | conductor | every node | `clock`: tick time t_k = k·H |")
    for cls in CLASSES:
        fields = ", ".join(f"`{n}`" for n in cls.outputs)
        print(f"| `/tractor/{cls.name}/state` | sensor_msgs/JointState | {cls.name} | "
              f"{', '.join(sorted(subs.get(cls.name, []))) + ', ' if subs.get(cls.name) else ''}conductor | "
              f"`header.stamp` = time the values are valid at; {fields} |")
    print("| `/tractor/lockstep/ack/<node>` | rosgraph_msgs/Clock | each participant | conductor | "
          "`clock`: time of the outputs just published |")
    print("| `/tractor/lockstep/status` | diagnostic_msgs/DiagnosticStatus | conductor, nodes | launcher | "
          "`level`, `name`, `message` (done / error naming the silent node) |")


if __name__ == "__main__":
    main()
