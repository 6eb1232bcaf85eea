"""ROS 2 message definitions (the `.msg` text with its dependencies, as `ros2 bag record` stores
it in an MCAP schema) for the reference scripts that write bags with `mcap-ros2-support`
(ros2_reference_bag.py, poses_to_tf_mcap.py)."""

SEPARATOR = "\n" + "=" * 80 + "\n"


def with_dependencies(top: str, *dependencies: tuple[str, str]) -> str:
    """A message's definition followed by each dependency's, as `MSG: name` sections."""
    return SEPARATOR.join([top] + [f"MSG: {name}\n{text}" for name, text in dependencies])


HEADER = ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id")
TIME = ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec")
XYZ = "float64 x\nfloat64 y\nfloat64 z"
QUATERNION = ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1")

POSE_STAMPED = with_dependencies(
    "std_msgs/Header header\ngeometry_msgs/Pose pose",
    HEADER,
    TIME,
    ("geometry_msgs/Pose", "Point position\nQuaternion orientation"),
    ("geometry_msgs/Point", XYZ),
    QUATERNION,
)

TF_MESSAGE = with_dependencies(
    "geometry_msgs/TransformStamped[] transforms",
    ("geometry_msgs/TransformStamped", "std_msgs/Header header\nstring child_frame_id\nTransform transform"),
    HEADER,
    TIME,
    ("geometry_msgs/Transform", "Vector3 translation\nQuaternion rotation"),
    ("geometry_msgs/Vector3", XYZ),
    QUATERNION,
)
