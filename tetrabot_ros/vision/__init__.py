"""
Stereo vision core: side-by-side frames, calibration files, rectification, disparity, depth.

No rclpy here: the nodes in ``tetrabot_ros.ros`` (``stereo_camera``, ``stereo_depth``) are thin
adapters around these modules.

- ``camera_info``: calibration files in the camera_calibration_parsers YAML format.
- ``frames``: side-by-side split and image encodings.
- ``stereo_model``: a rectified stereo pair (as image_geometry's StereoCameraModel).
- ``depth``: matcher parameters, disparity, depth, preview and obstacle range.
- ``calibration``: checkerboard corners, stereo calibration and plausibility checks.
- ``camera_select``: which camera to use after a topple (orientation to image topics).
- ``sync``: exact-stamp pairing of left/right images and camera infos.
- ``synthetic``: pinhole renderings of known scenes, for tests and benchmarks.
"""
