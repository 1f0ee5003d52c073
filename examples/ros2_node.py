"""EXAMPLE (not run by the tests): a ROS 2 node that searches with ``slim-fg serve``.

ROS 2 cannot be installed on slim-fg's build machines, so this node is an example to adapt,
not a tested part of the package. Its logic lives in :class:`slim_fg.service.SearchController`
and the pose helpers of :mod:`slim_fg.service.client`, which the test suite covers; the node
only converts messages around them.

What it does:

* subscribes to the camera pose (``geometry_msgs/PoseStamped`` on ``camera_pose``, world frame,
  the camera looking along its +x axis with z up; convert from an optical frame first) and the
  robot's base pose (``geometry_msgs/PoseStamped`` on ``base_pose``);
* subscribes to the detector (``vision_msgs/Detection3DArray`` on ``detections``, positions in
  the world frame, the class id as the hypothesis' ``class_id``);
* on ``look`` (``std_msgs/Empty``: the robot has arrived, tilted its head and let the detector
  run; send one at the start too) posts the view with the latest detections, then publishes
  the next goal (``geometry_msgs/PoseStamped`` on ``goal_pose``, e.g. for Nav2) and the head
  tilt (``std_msgs/Float64`` on ``head_tilt``), or logs that the target is found.

Run (with the service on the robot's computer or reachable with a token)::

    slim-fg serve --data-dir ~/slim_maps &        # ~/slim_maps/maps/home.yaml: your scene
    python3 examples/ros2_node.py --ros-args -p target:=cup -p scene:=home -p url:=http://127.0.0.1:8765
"""

from __future__ import annotations

import sys


def main() -> int:
    import rclpy  # ROS 2; not installable on slim-fg's build machines
    from geometry_msgs.msg import PoseStamped
    from rclpy.node import Node
    from std_msgs.msg import Empty, Float64
    from vision_msgs.msg import Detection3DArray

    from slim_fg.service import Client, SearchController, pose_matrix, yaw_quaternion
    from slim_fg.service.client import yaw_of_quaternion
    from slim_fg.service.models import Pose2D

    class SlimSearchNode(Node):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__("slim_search")
            url = self.declare_parameter("url", "http://127.0.0.1:8765").value
            token = self.declare_parameter("token", "").value or None
            target = self.declare_parameter("target", "cup").value
            scene = self.declare_parameter("scene", "apartment").value
            self.frame_id = self.declare_parameter("frame_id", "map").value
            self.client = Client(url, token=token)
            session = self.client.create_session(target, scene=scene)
            self.controller = SearchController(self.client, session)
            self.get_logger().info(f"searching for {target}; page: {self.client.view_url(session.id)}")
            self.camera_pose: list[list[float]] | None = None
            self.base_pose: Pose2D | None = None
            self.detections: list[dict[str, object]] = []
            self.create_subscription(PoseStamped, "camera_pose", self.on_camera, 10)
            self.create_subscription(PoseStamped, "base_pose", self.on_base, 10)
            self.create_subscription(Detection3DArray, "detections", self.on_detections, 10)
            self.create_subscription(Empty, "look", self.on_look, 10)
            self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 10)
            self.tilt_pub = self.create_publisher(Float64, "head_tilt", 10)

        def on_camera(self, msg: PoseStamped) -> None:
            p, q = msg.pose.position, msg.pose.orientation
            self.camera_pose = pose_matrix([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])

        def on_base(self, msg: PoseStamped) -> None:
            p, q = msg.pose.position, msg.pose.orientation
            self.base_pose = Pose2D(x=p.x, y=p.y, yaw=yaw_of_quaternion([q.x, q.y, q.z, q.w]))

        def on_detections(self, msg: Detection3DArray) -> None:
            self.detections = [
                {
                    "class_name": d.results[0].hypothesis.class_id,
                    "position": [d.bbox.center.position.x, d.bbox.center.position.y,
                                 d.bbox.center.position.z],
                    "score": max(0.0, min(1.0, d.results[0].hypothesis.score)),
                }
                for d in msg.detections
                if d.results
            ]

        def on_look(self, _: Empty) -> None:
            if self.controller.done or self.camera_pose is None or self.base_pose is None:
                return
            step = self.controller.step(self.camera_pose, self.detections, self.base_pose)
            if step.observation.found:
                self.get_logger().info(f"found: {step.observation.detection}")
                return
            if step.goal is None:
                self.get_logger().info("the search ended without the target (belief converged)")
                return
            goal = PoseStamped()
            goal.header.frame_id = self.frame_id
            goal.header.stamp = self.get_clock().now().to_msg()
            goal.pose.position.x, goal.pose.position.y = step.goal.pose.x, step.goal.pose.y
            qx, qy, qz, qw = yaw_quaternion(step.goal.pose.yaw)
            o = goal.pose.orientation
            o.x, o.y, o.z, o.w = qx, qy, qz, qw
            self.goal_pub.publish(goal)
            self.tilt_pub.publish(Float64(data=step.goal.pose.tilt))

    rclpy.init()
    node = SlimSearchNode()
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
