"""Without the ROS message packages, the test files that import them are not collected (an
import error there would be a collection error that stops the whole run); test_ros_extra.py
then fails (``CI=true``) or is skipped with the reason."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from ros_support import missing_ros_module

NEEDS_ROS_AT_IMPORT = ["test_ros_core.py", "test_ros_messages.py", "test_ros_cli.py",
                       "test_ros_scored.py",
                       "test_ros_discovery.py"]

# hide_ros.py hides the ROS packages as soon as it is imported: --doctest-modules must not
collect_ignore = ["hide_ros.py"]
if missing_ros_module() is not None:
    collect_ignore += NEEDS_ROS_AT_IMPORT
