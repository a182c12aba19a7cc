# Stereo camera and depth (issue 5): ros2 run tetrabot_ros stereo_camera --ros-args
# --params-file config/stereo.yaml (and the same for stereo_depth).
# Calibration files: a path, file:// or package:// URL; a relative name not found
# from the working directory is looked up in the package's config folder.
/**/stereo_camera:
  ros__parameters:
    device: '0'                 # OpenCV index or /dev/videoN
    video_file: ''              # replay a side-by-side video instead (demos, tests)
    input_topic: ''             # or split the frames of another driver's Image topic
    width: 640                  # side-by-side frame asked of the camera
    height: 240
    fps: 60.0
    fourcc: MJPG                # pixel format asked of the camera ('' = driver default)
    left_half: first            # which half is the left eye: first or second
    left_calibration: stereo_left.yaml    # nominal; use tetrabot calibrate's left.yaml
    right_calibration: stereo_right.yaml
    left_frame_id: stereo_left_optical_frame
    right_frame_id: stereo_right_optical_frame
    encoding: bgr8              # bgr8 or mono8
    loop: true                  # replay video_file again at its end
    reopen_period: 1.0          # s between attempts to reopen a lost camera

/**/stereo_depth:
  ros__parameters:
    camera: stereo              # input: stereo/{left,right}/{image_raw,camera_info}
    # camera_limbs: [limb1/stereo, limb2/stereo, limb3/stereo, limb4/stereo]
    follow_orientation: false   # true: camera of the limb playing follow_role
    follow_role: front
    # stereo_image_proc's matcher parameters
    stereo_algorithm: 0         # 0 block matching, 1 semi-global block matching
    correlation_window_size: 21 # the paper's block size
    prefilter_size: 9
    prefilter_cap: 31
    min_disparity: 0
    disparity_range: 64         # nearest depth f T / 63 (about 0.25 m at f = 260 px)
    texture_threshold: 10
    speckle_size: 100
    speckle_range: 4
    uniqueness_ratio: 15.0
    P1: 200.0                   # SGBM only
    P2: 400.0
    disp12_max_diff: 0
    full_dp: false
    # obstacle_range
    range_roi_width: 0.3        # central region, fraction of the image
    range_roi_height: 0.3
    range_percentile: 5.0       # robust near distance
    range_max: 4.0              # m; farther counts as nothing seen (+inf)
    range_min_valid: 0.05       # fraction of the region that needs depth
