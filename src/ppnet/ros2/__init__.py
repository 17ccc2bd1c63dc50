"""ppnet in ROS 2 (the ``ros2`` extra, ``pip install 'ppnet[ros2]'``): the node ``ppnet_planner``
(``ppnet ros2``) plans on the map from ``/map`` and serves ``nav_msgs/srv/GetPlan``.

* :mod:`ppnet.ros2.convert`: message contents <-> grids, frames, poses (numpy only);
* :mod:`ppnet.ros2.planning`: one map, one planner, the answer to a request (no rclpy);
* :mod:`ppnet.ros2.node`: the rclpy node around them (the only module that imports rclpy).

See docs/ros2.md.
"""
