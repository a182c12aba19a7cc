"""
``tetrabot calibrate``: calibrate the stereo camera from checkerboard views.

Calibrate the side-by-side stereo camera from checkerboard views and write
left.yaml and right.yaml (camera_calibration_parsers format). Views come from a
folder of side-by-side images (``--images``) or from a live camera (``--camera``,
index, device path or video file), one capture per Enter on the terminal, ``q``
then Enter to finish. The files are written only when the reprojection error and
the baseline are plausible.
"""

from pathlib import Path
import sys

IMAGE_SUFFIXES = ('.png', '.jpg', '.jpeg', '.bmp', '.pgm', '.ppm', '.tif', '.tiff')
FLUSH_FRAMES = 4  # frames a live camera buffers; dropped so a capture is the current view


def _board_size(text):
    try:
        cols, rows = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise ValueError(f'--size must look like 9x6 (inner corners), got {text!r}') from None
    if cols < 2 or rows < 2 or cols == rows:
        raise ValueError(f'--size {text}: need at least 2x2 inner corners and cols != rows '
                         '(a square board has no unique orientation)')
    return cols, rows


def add_arguments(p):
    """Add the options of ``calibrate``."""
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument('--images', metavar='DIR', help='folder of side-by-side images')
    source.add_argument('--camera', metavar='DEV',
                        help='live camera: index, device path or video file')
    p.add_argument('--size', default='9x6', help='inner corners COLSxROWS (default 9x6)')
    p.add_argument('--square', type=float, default=0.025,
                   help='square size in metres (default 0.025)')
    p.add_argument('--left-half', choices=('first', 'second'), default='first',
                   help='which half of the frame is the left eye (default first)')
    p.add_argument('--output', default='.', metavar='DIR',
                   help='folder for left.yaml and right.yaml (default .)')
    p.add_argument('--camera-name', default='stereo', help='camera_name prefix in the files')
    p.add_argument('-k', '--k-coefficients', type=int, choices=(2, 3, 6), default=2,
                   help='radial distortion coefficients: 2, 3 or 6 (rational); default 2')
    p.add_argument('--min-views', type=int, default=8,
                   help='views with the board in both halves needed (default 8)')
    p.add_argument('--max-rms', type=float, default=1.0,
                   help='largest accepted RMS reprojection error, pixels (default 1.0)')
    p.add_argument('--min-baseline', type=float, default=0.02,
                   help='smallest plausible baseline, metres (default 0.02)')
    p.add_argument('--max-baseline', type=float, default=0.2,
                   help='largest plausible baseline, metres (default 0.2)')
    p.add_argument('--width', type=int, default=640, help='live camera frame width (640)')
    p.add_argument('--height', type=int, default=240, help='live camera frame height (240)')
    p.add_argument('--save-images', metavar='DIR', help='also save live captures here')


def folder_frames(folder):
    """Yield (name, mono8 frame) for every image in ``folder``, sorted by name."""
    import cv2
    paths = sorted(p for p in Path(folder).iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not paths:
        raise ValueError(f'no images ({", ".join(IMAGE_SUFFIXES)}) in {folder}')
    for path in paths:
        frame = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if frame is None:
            raise ValueError(f'cannot read image {path}')
        yield path.name, frame


def camera_frames(device, width, height, lines=None, out=None, save=None):
    """Yield (name, mono8 frame) captured from a live camera, one per line typed (q ends)."""
    import cv2
    source = int(device) if device.isdigit() else device
    cap = cv2.VideoCapture(source)
    if not cap.isOpened():
        raise OSError(f'cannot open camera {device}')
    cap.set(cv2.CAP_PROP_FRAME_WIDTH, width)
    cap.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
    lines = sys.stdin if lines is None else lines
    out = out or sys.stdout
    try:
        count = 0
        print('Enter: capture a view; q, Enter: calibrate', file=out, flush=True)
        for line in lines:
            if line.strip().lower().startswith('q'):
                break
            for _ in range(FLUSH_FRAMES):
                cap.grab()
            ok, frame = cap.read()
            if not ok:
                raise OSError(f'camera {device} delivered no frame')
            count += 1
            name = f'capture-{count:03d}.png'
            if save:
                Path(save).mkdir(parents=True, exist_ok=True)
                cv2.imwrite(str(Path(save) / name), frame)
            yield name, cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if frame.ndim == 3 else frame
    finally:
        cap.release()


def calibrate_frames(frames, board, args, out=None):
    """Find the board in each frame, calibrate and check; return the StereoCalibration."""
    out = out or sys.stdout
    from ...vision.calibration import calibrate_stereo, check_plausible, find_pair
    left, right, size = [], [], None
    for name, frame in frames:
        if size is None:
            size = (frame.shape[1] // 2, frame.shape[0])
        elif (frame.shape[1] // 2, frame.shape[0]) != size:
            raise ValueError(f'{name}: frame size {frame.shape[1]}x{frame.shape[0]} differs '
                             f"from the first frame's {2 * size[0]}x{size[1]}")
        pair = find_pair(frame, board, args.left_half)
        print(f'{name}: {"board in both halves" if pair else "board not found in both halves"}',
              file=out, flush=True)
        if pair:
            left.append(pair[0])
            right.append(pair[1])
    if len(left) < args.min_views:
        raise ValueError(f'the board was found in both halves of {len(left)} views; '
                         f'--min-views is {args.min_views}')
    result = calibrate_stereo(left, right, board, size, args.k_coefficients, args.camera_name)
    print(f'views: {result.views}\nRMS reprojection error: left {result.rms_left:.3f} px, '
          f'right {result.rms_right:.3f} px, stereo {result.rms:.3f} px\n'
          f'baseline: {result.baseline * 1000:.2f} mm\n'
          f'rectified focal length: {result.right.fx:.2f} px', file=out, flush=True)
    return check_plausible(result, args.max_rms, args.min_baseline, args.max_baseline)


def run(args):
    """Calibrate from the chosen source and write left.yaml and right.yaml."""
    from ...vision.calibration import Board
    from ...vision.camera_info import write_calibration
    cols, rows = _board_size(args.size)
    if not args.square > 0:
        raise ValueError(f'--square must be > 0 metres, got {args.square}')
    board = Board(cols, rows, args.square)
    if args.images:
        frames = folder_frames(args.images)
    else:
        frames = camera_frames(args.camera, args.width, args.height, save=args.save_images)
    result = calibrate_frames(frames, board, args)
    for name, calibration in (('left.yaml', result.left), ('right.yaml', result.right)):
        path = write_calibration(Path(args.output) / name, calibration)
        print(f'wrote {path}')
    return 0
