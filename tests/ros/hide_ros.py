"""A pytest plugin (``-p hide_ros``) that makes the ROS 2 Python packages unimportable.

Used by test_ros_extra.py to run the ROS tests as on a machine without the ``ros`` extra.
"""

from __future__ import annotations

import importlib.abc
import sys
from typing import Any

HIDDEN = (
    "rclpy", "rosgraph_msgs", "builtin_interfaces", "geometry_msgs", "nav_msgs", "std_msgs",
    "visualization_msgs",
)


class _Hide(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> None:
        if fullname.split(".")[0] in HIDDEN:
            raise ModuleNotFoundError(f"No module named {fullname!r} (hidden)", name=fullname)


for _name in [m for m in sys.modules if m.split(".")[0] in HIDDEN]:
    del sys.modules[_name]
sys.meta_path.insert(0, _Hide())
