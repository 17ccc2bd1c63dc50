"""``ppnet ros2``: the ROS 2 planner node ``ppnet_planner`` (the ``ros2`` extra; docs/ros2.md).

Thin: registration imports nothing of ROS; rclpy is imported when the command runs.
"""

from __future__ import annotations

import argparse


def register(sub) -> None:
    p = sub.add_parser("ros2", help="run the ROS 2 planner node ppnet_planner (/map in, /plan and the "
                                    "GetPlan service /ppnet_planner/make_plan out)",
                       description="Run the ROS 2 node ppnet_planner: map from /map (nav_msgs/OccupancyGrid), "
                                   "service /ppnet_planner/make_plan (nav_msgs/srv/GetPlan), RViz's /initialpose "
                                   "+ /goal_pose -> /plan, figures on /ppnet_planner/info. Parameters: clearance "
                                   "(m, 0.3), planner (ppnet_astar), model, time_limit (s, 1), occupied_thresh "
                                   "(65). Needs pip install 'ppnet[ros2]'. See docs/ros2.md.",
                       usage="ppnet ros2 [--ros-args -p NAME:=VALUE ...]")
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=None,
                   help="everything after it goes to ROS: -p NAME:=VALUE, --log-level debug, -r remaps")
    p.set_defaults(func=cmd_ros2)


def cmd_ros2(args) -> int:
    from ppnet.ros2.node import main

    ros_args = [] if args.ros_args is None else ["--ros-args", *args.ros_args]
    return main(ros_args)
