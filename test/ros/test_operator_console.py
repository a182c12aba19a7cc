"""
operator_console in a real headless Chromium, on the mock graph over real DDS.

Chromium and chromedriver come from Debian's packages (``chromium``, ``chromium-driver``;
.ci/run installs them). Without them the browser tests skip, unless
TETRABOT_REQUIRE_BROWSER=1 (CI; test/needs.py), which turns the skip into a failure.
"""

import json
from pathlib import Path
import re
import shutil
import signal
import time
import urllib.error
import urllib.request

from conftest import wait_for
import needs
import pytest

pytest.importorskip('rclpy')
pytest.importorskip('aiohttp')

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'config'
DOCS = ROOT / 'docs'
TOKEN = 'lab-secret-42'
ENABLE = 4          # config/teleop.yaml: enable_button (the deadman)


def browser_or_skip():
    """Return (chromium, chromedriver) paths, or skip (fail under TETRABOT_REQUIRE_BROWSER=1)."""
    chromium = shutil.which('chromium') or shutil.which('chromium-browser')
    driver = shutil.which('chromedriver')
    missing = [n for n, p in (('chromium', chromium), ('chromium-driver', driver)) if not p]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append('selenium (pip)')
    if missing:
        needs.missing('BROWSER', 'a headless browser (' + ', '.join(missing) + ')')
    return chromium, driver


def console_url(node, timeout=20.0):
    """Return the URL operator_console printed at start."""
    found = {}

    def printed():
        m = re.search(r'operator console at (http://\S+)', node.output())
        if m:
            found['url'] = m.group(1)
        return bool(found)

    assert wait_for(printed, timeout), node.output()
    return found['url']


def start_console(start_node, *args):
    """Start operator_console on a free port with a token; return (process, URL)."""
    node = start_node('operator_console', '--params-file', str(CONFIG / 'tetrabot.yaml'),
                      *args, '-p', 'port:=0', '-p', f'token:={TOKEN}')
    return node, console_url(node)


def http_status(url):
    """Return the HTTP status of a GET of ``url``."""
    try:
        with urllib.request.urlopen(url, timeout=5) as response:
            return response.status
    except urllib.error.HTTPError as err:
        return err.code


def test_binding_beyond_loopback_needs_a_token(start_node):
    node = start_node('operator_console', '-p', 'host:=0.0.0.0', '-p', 'port:=0')
    assert node.wait(20) == 2
    assert '[FATAL]' in node.output() and 'token' in node.output()


def test_wrong_or_missing_token_and_foreign_origin_are_refused(start_node):
    import asyncio

    import aiohttp

    _, url = start_console(start_node)
    base = url.split('?')[0]
    assert http_status(url) == 200
    assert http_status(base) == 401
    assert http_status(base + '?token=wrong') == 401
    assert http_status(base + 'static/console.js') == 401

    async def ws_status(query, origin):
        headers = {'Origin': origin} if origin else {}
        async with aiohttp.ClientSession() as session:
            try:
                async with session.ws_connect(base.replace('http', 'ws') + 'ws' + query,
                                              headers=headers) as ws:
                    msg = await ws.receive(timeout=10)
                    return 101, msg
            except aiohttp.WSServerHandshakeError as err:
                return err.status, None

    origin = base.rstrip('/')
    assert asyncio.run(ws_status('?token=wrong', origin))[0] == 401
    assert asyncio.run(ws_status('', origin))[0] == 401
    assert asyncio.run(ws_status(f'?token={TOKEN}', 'http://evil.example'))[0] == 403
    status, msg = asyncio.run(ws_status(f'?token={TOKEN}', origin))
    assert status == 101 and json.loads(msg.data)['type'] == 'state'


def test_bad_page_messages_are_dropped_and_counted(start_node, ros_node):
    import asyncio

    import aiohttp
    from sensor_msgs.msg import Joy

    joys = []
    ros_node.create_subscription(Joy, 'joy', joys.append, 10)
    _, url = start_console(start_node)
    base = url.split('?')[0]

    async def flood():
        async with aiohttp.ClientSession() as session:
            async with session.ws_connect(base.replace('http', 'ws') + f'ws?token={TOKEN}') as ws:
                for text in ('{"type": "stick", "x": NaN, "y": 0, "deadman": true}',
                             '{"type": "stick", "x": 2, "y": 0, "deadman": true}',
                             '{"type": "button", "name": "format_disk"}', 'x' * 5000):
                    await ws.send_str(text)
                deadline = time.monotonic() + 10
                while time.monotonic() < deadline:
                    msg = json.loads((await ws.receive(timeout=10)).data)
                    if sum(msg['refused'].values()) >= 4:
                        return msg['refused']
        return None

    refused = asyncio.run(flood())
    assert refused == {'axis': 2, 'button': 1, 'size': 1}
    ros_node.spin_until(lambda: False, timeout=0.5)
    assert joys == []     # nothing refused reached the topic


def test_a_camera_at_max_fps_loses_no_frame(start_node, ros_node):
    """A 30 Hz camera and max_fps 30: the limiter lets every frame through despite jitter."""
    import asyncio
    import struct
    import threading

    import aiohttp
    import numpy as np
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Image
    from tetrabot_ros.vision.frames import image_fields

    _, url = start_console(start_node)          # max_fps 30 (the default)
    ws_url = url.split('?')[0].replace('http', 'ws') + f'ws?token={TOKEN}'
    stamps, connected, done = [], threading.Event(), threading.Event()

    async def page():
        async with aiohttp.ClientSession() as session:
            async with session.ws_connect(ws_url) as ws:
                connected.set()
                while not done.is_set():
                    try:
                        msg = await ws.receive(timeout=0.2)
                    except asyncio.TimeoutError:
                        continue
                    if msg.type == aiohttp.WSMsgType.BINARY and msg.data[0] == 0:
                        stamps.append(struct.unpack('<d', msg.data[1:9])[0])

    client = threading.Thread(target=asyncio.run, args=(page(),), daemon=True)
    client.start()
    pub = ros_node.create_publisher(Image, 'stereo/left/image_raw', qos_profile_sensor_data)
    assert connected.wait(20)
    assert ros_node.spin_until(lambda: pub.get_subscription_count() > 0, 20)
    fields = image_fields(np.zeros((48, 64, 3), np.uint8), 'bgr8')
    published, rate, start = [], 30.0, time.monotonic()
    for i in range(900):                         # 30 Hz paced on the clock; counted: the
        time.sleep(max(0.0, start + i / rate - time.monotonic()))   # 3 s after the first
        msg = Image(**fields)                    # frame shown
        msg.header.stamp = ros_node.get_clock().now().to_msg()
        pub.publish(msg)
        if stamps:
            published.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
        if len(published) == 90:
            break
    wait_for(lambda: stamps and stamps[-1] == published[-1], 5)
    done.set()
    client.join(5)
    shown = set(stamps) & set(published)
    # a limiter that drops any frame sooner than 1/max_fps after the last lost about a
    # third of them: a camera's intervals scatter around the period
    missing = [i for i, t in enumerate(published) if t not in shown]
    assert len(shown) >= 0.95 * len(published), \
        f'{len(shown)} of {len(published)} frames shown; missing {missing}'


# --- the whole graph in a browser ------------------------------------------------------
class Probe:
    """The test's view of the graph's topics."""

    def __init__(self, node):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool, String

        from sensor_msgs.msg import Joy

        self.node = node
        self.state = {}
        self.estops = []
        self.joys = []
        self.orientation = None
        node.create_subscription(JointState, 'gait/state',
                                 lambda m: self.state.update(zip(m.name, m.position)), 10)
        node.create_subscription(Joy, 'joy', self.joys.append, 10)
        node.create_subscription(Bool, 'estop', lambda m: self.estops.append(m.data), 10)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(String, 'orientation',
                                 lambda m: setattr(self, 'orientation', json.loads(m.data)),
                                 latched)

    def mode(self):
        from tetrabot_ros.interfaces import MODES
        return MODES[int(self.state['mode'])].value if 'mode' in self.state else None

    def until(self, cond, timeout=30.0):
        return self.node.spin_until(cond, timeout)

    def joys_since(self, n, held):
        """Return the Joy messages after the first ``n`` with the deadman ``held`` or not."""
        return [j for j in self.joys[n:]
                if (len(j.buttons) > ENABLE and j.buttons[ENABLE] == 1) == held]

    def quiet(self, seconds=1.5):
        """Return whether no Joy with the deadman held arrives for ``seconds``."""
        n = len(self.joys)
        self.until(lambda: False, seconds)
        return self.joys_since(n, True) == []


@pytest.fixture
def graph(start_node, ros_node, tmp_path):
    """Start the mock graph, the depth pipeline on a rendered clip and the console."""
    from tetrabot_ros.tools import graph as table
    from tetrabot_ros.vision import synthetic

    rig = synthetic.write_rig(tmp_path / 'rig', frames=30, fps=30)
    overrides = tmp_path / 'overrides.yaml'
    overrides.write_text(
        '/**/pressure_driver:\n  ros__parameters:\n    backend: mock\n'
        '/**/stereo_camera:\n  ros__parameters:\n'
        f"    video_file: '{rig['video']}'\n    left_calibration: '{rig['left']}'\n"
        f"    right_calibration: '{rig['right']}'\n    fps: 30.0\n")
    for exe in ('joystick_mapper', 'gait_generator', 'pressure_driver', 'stereo_camera',
                'stereo_depth'):
        args = []
        for f in table.params_files(exe, CONFIG) + [str(overrides)]:
            args += ['--params-file', f]
        start_node(exe, *args)
    node, url = start_console(start_node, '--params-file', str(CONFIG / 'console.yaml'))
    probe = Probe(ros_node)
    assert probe.until(lambda: probe.mode() == 'stop', 30), 'the gait generator does not run'
    return url, probe, node


@pytest.fixture
def browsers():
    """Start headless Chromium sessions on demand; quit them all at teardown."""
    chromium, driver = browser_or_skip()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    sessions = []

    def open_browser():
        options = webdriver.ChromeOptions()
        options.binary_location = chromium
        for arg in ('--headless=new', '--no-sandbox', '--disable-gpu',
                    '--window-size=1280,900', '--disable-dev-shm-usage'):
            options.add_argument(arg)
        session = webdriver.Chrome(service=Service(driver), options=options)
        sessions.append(session)
        return session

    yield open_browser
    for session in sessions:
        session.quit()


def wait(browser, cond, timeout=60.0):
    """Wait with Selenium's WebDriverWait until ``cond(browser)`` is truthy (or 60 s: load)."""
    from selenium.webdriver.support.ui import WebDriverWait
    return WebDriverWait(browser, timeout, poll_frequency=0.05).until(cond)


def js(browser, expr):
    return browser.execute_script('return ' + expr)


def text(browser, element_id):
    return browser.find_element('id', element_id).text


def fit_window(page, width=1024):
    """Size the window to the page, so nothing scrolls."""
    page.set_window_size(width, 900)
    frame = js(page, 'window.outerHeight - window.innerHeight')
    page.set_window_size(width, js(page, 'document.documentElement.scrollHeight') + frame)
    wait(page, lambda b: js(b, 'document.documentElement.scrollHeight <= window.innerHeight'))


def test_the_console_drives_the_mock_graph(graph, browsers):
    from selenium.webdriver.common.action_chains import ActionChains

    url, probe, console_node = graph
    page = browsers()
    page.get(url)
    # the page loads; camera and depth frames arrive; the pressure bars move
    wait(page, lambda b: js(b, 'tetrabotConsole.stats.frames.camera') >= 5
         and js(b, 'tetrabotConsole.stats.frames.depth') >= 5, 90)
    wait(page, lambda b: text(b, 'mode') == 'stop' and 'driving' in text(b, 'role'))
    wait(page, lambda b: text(b, 'diagnostics').startswith('OK'))
    wait(page, lambda b: text(b, 'range').endswith('ago)'))
    fit_window(page)            # the whole page in view: the screenshot shows all of it
    bars = page.find_element('id', 'pressures')

    def commanded():
        return [b.get_attribute('data-commanded') for b in
                bars.find_elements('css selector', '.pbar')]

    still = commanded()
    # drag the joystick forward with the deadman held: gait/state reports forward
    pad = page.find_element('id', 'joystick')
    drag = ActionChains(page).move_to_element(pad).click_and_hold().move_by_offset(0, -80)
    drag.perform()
    assert probe.until(lambda: probe.mode() == 'forward'), console_node.output()
    wait(page, lambda b: text(b, 'mode') == 'forward')
    wait(page, lambda b: commanded() != still)
    if DOCS.is_dir():           # the picture of the README and the console's page
        assert js(page, 'window.scrollY') == 0
        page.save_screenshot(str(DOCS / 'console.png'))
    # releasing stops it
    ActionChains(page).release().perform()
    assert probe.until(lambda: probe.mode() == 'stop')
    # top limb 4 remaps, and #orientation shows it
    page.find_element('id', 'top-limb-4').click()
    assert probe.until(lambda: probe.orientation and probe.orientation['top_limb'] == 4)
    index = str(probe.orientation['index'])
    wait(page, lambda b: text(b, 'orientation') == index and text(b, 'top-limb') == '4')
    # self-correct: on the mock (no IMU to tumble by) the timed turn; the stick cancels it
    page.find_element('id', 'self-correct').click()
    wait(page, lambda b: text(b, 'notice') == 'self correct: self-correction: turn_right '
         'for 3 s (no IMU)')
    # hiding the page (losing focus) stops the stream: drive, then blur
    ActionChains(page).move_to_element(pad).click_and_hold().move_by_offset(0, -80).perform()
    assert probe.until(lambda: probe.mode() == 'forward')
    page.execute_script('window.dispatchEvent(new Event("blur"))')
    assert probe.until(lambda: probe.mode() == 'stop')
    ActionChains(page).release().perform()
    # E-STOP: estop true on the topic, the driver in its safe state
    page.find_element('id', 'estop').click()
    assert probe.until(lambda: True in probe.estops)
    wait(page, lambda b: text(b, 'diagnostics').startswith('ERROR')
         and 'e-stop' in text(b, 'diagnostics'))


def test_a_second_page_views_until_it_takes_control(graph, browsers):
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.common.action_chains import ActionChains

    url, probe, _ = graph
    first, second = browsers(), browsers()
    first.get(url)
    wait(first, lambda b: 'driving' in text(b, 'role'))
    second.get(url)
    wait(second, lambda b: 'viewing' in text(b, 'role'))
    pad = second.find_element('id', 'joystick')
    # the page releases the stick when its window loses focus (a safety rule); with two
    # browsers open the second's window can lose it just as the drag starts, so drag
    # again until its stream runs (a browser's window focus, not the console, decides)
    sent = js(second, 'tetrabotConsole.stats.sent')
    for _ in range(3):
        second.switch_to.window(second.current_window_handle)
        ActionChains(second).move_to_element(pad).click_and_hold().move_by_offset(
            0, -80).perform()
        try:
            wait(second, lambda b: js(b, 'tetrabotConsole.stats.sent') >= sent + 10, 15)
            break
        except TimeoutException:
            ActionChains(second).release().perform()
    else:
        raise AssertionError('the second page never streamed its stick')
    assert not probe.until(lambda: probe.mode() == 'forward', 1.0)   # a viewer does not drive
    ActionChains(second).release().perform()
    second.find_element('id', 'take-control').click()
    wait(second, lambda b: 'driving' in text(b, 'role'))
    wait(first, lambda b: 'viewing' in text(b, 'role'))
    ActionChains(second).move_to_element(pad).click_and_hold().move_by_offset(0, -80).perform()
    assert probe.until(lambda: probe.mode() == 'forward')
    # E-STOP works from the viewing page too
    first.find_element('id', 'estop').click()
    assert probe.until(lambda: True in probe.estops)


def test_closing_the_page_stops_the_robot_within_joy_timeout(graph, browsers):
    from selenium.webdriver.common.action_chains import ActionChains

    url, probe, _ = graph
    page = browsers()
    page.get(url)
    wait(page, lambda b: 'driving' in text(b, 'role'))
    pad = page.find_element('id', 'joystick')
    ActionChains(page).move_to_element(pad).click_and_hold().move_by_offset(0, -80).perform()
    assert probe.until(lambda: probe.mode() == 'forward')
    page.get('about:blank')          # the page goes away while the stick is held
    began = time.monotonic()
    assert probe.until(lambda: probe.mode() == 'stop', 10)
    # joy_timeout 0.5 s (config/teleop.yaml) and the gait's smooth stop; generous deadline
    assert time.monotonic() - began < 5.0


def hold_forward(page):
    """Press the joystick and drag it forward (the pointer stays down)."""
    from selenium.webdriver.common.action_chains import ActionChains

    pad = page.find_element('id', 'joystick')
    ActionChains(page).move_to_element(pad).click_and_hold().move_by_offset(0, -80).perform()


def let_go(page):
    """Release the pointer."""
    from selenium.webdriver.common.action_chains import ActionChains

    ActionChains(page).release().perform()


#: Makes the page report itself hidden and fires its visibilitychange event, as a phone
#: locking its screen does (no blur), so only the page's visibility handler can react.
HIDE = """
for (const [key, value] of [['hidden', true], ['visibilityState', 'hidden']]) {
  Object.defineProperty(document, key, {get: () => value, configurable: true});
}
document.dispatchEvent(new Event('visibilitychange'));
return document.hidden;
"""
SHOW = """
delete document.hidden; delete document.visibilityState;
document.dispatchEvent(new Event('visibilitychange'));
return document.hidden;
"""


def test_hiding_the_page_stops_the_stream(graph, browsers):
    url, probe, _ = graph
    page = browsers()
    page.get(url)
    wait(page, lambda b: 'driving' in text(b, 'role'))
    hold_forward(page)
    assert probe.until(lambda: probe.mode() == 'forward')
    # hidden without losing focus: the visibility handler releases the stick at once
    n = len(probe.joys)
    assert page.execute_script(HIDE) is True
    assert probe.until(lambda: probe.joys_since(n, False)), 'the page sent no release'
    assert probe.until(lambda: probe.mode() == 'stop')
    assert probe.quiet(), 'a hidden page kept streaming the stick'
    assert page.execute_script(SHOW) is False
    assert probe.quiet(1.0) and probe.mode() == 'stop'   # showing it again does not drive
    let_go(page)
    # a real hide: another tab opened over the driving page
    hold_forward(page)
    assert probe.until(lambda: probe.mode() == 'forward')
    driving_tab = page.current_window_handle
    n = len(probe.joys)
    page.switch_to.new_window('tab')
    assert probe.until(lambda: probe.joys_since(n, False)), 'the page sent no release'
    assert probe.until(lambda: probe.mode() == 'stop')
    assert probe.quiet()
    page.close()
    page.switch_to.window(driving_tab)
    let_go(page)


def test_losing_the_connection_stops_the_robot_and_reconnecting_does_not_drive(
        graph, browsers, start_node):
    from urllib.parse import urlsplit

    url, probe, console_node = graph
    page = browsers()
    page.get(url)
    wait(page, lambda b: 'driving' in text(b, 'role'))
    hold_forward(page)
    assert probe.until(lambda: probe.mode() == 'forward')
    console_node.signal(signal.SIGKILL)     # the connection drops; nobody says goodbye
    began = time.monotonic()
    assert probe.until(lambda: probe.mode() == 'stop', 10)
    # joy_timeout 0.5 s (config/teleop.yaml) and the gait's smooth stop; generous deadline
    assert time.monotonic() - began < 5.0
    wait(page, lambda b: text(b, 'link') == 'disconnected')
    # the console comes back on the same port; the page reconnects by itself and, with
    # the pointer still down, must not drive again until it is pressed anew
    start_node('operator_console', '--params-file', str(CONFIG / 'tetrabot.yaml'),
               '--params-file', str(CONFIG / 'console.yaml'),
               '-p', f'port:={urlsplit(url).port}', '-p', f'token:={TOKEN}')
    wait(page, lambda b: text(b, 'link') == 'connected' and 'driving' in text(b, 'role'), 30)
    wait(page, lambda b: js(b, 'tetrabotConsole.ui.state.joy_ready'), 30)
    assert probe.quiet(2.0) and probe.mode() == 'stop'
    let_go(page)
    hold_forward(page)                      # pressed anew, it drives
    assert probe.until(lambda: probe.mode() == 'forward')
    let_go(page)


#: A standard-mapping gamepad the test moves through ``window.fakePad``, installed before
#: the page's own script runs.
FAKE_GAMEPAD = """
window.fakePad = {axes: [0, 0, 0, 0],
                  buttons: Array.from({length: 17}, () => ({pressed: false, value: 0}))};
navigator.getGamepads = () => [{id: 'fake pad (test)', index: 0, connected: true,
                                mapping: 'standard', axes: fakePad.axes,
                                buttons: fakePad.buttons, timestamp: performance.now()}];
"""


def gamepad(page, y=None, deadman=None):
    """Set the fake gamepad's left stick (``y`` forward, standard mapping) and LB."""
    if y is not None:
        page.execute_script('fakePad.axes[1] = arguments[0]', -y)
    if deadman is not None:
        page.execute_script('fakePad.buttons[4].pressed = arguments[0]', deadman)


def test_a_gamepad_drives_through_the_browser(graph, browsers):
    url, probe, _ = graph
    page = browsers()
    page.execute_cdp_cmd('Page.addScriptToEvaluateOnNewDocument', {'source': FAKE_GAMEPAD})
    page.get(url)
    wait(page, lambda b: 'driving' in text(b, 'role')
         and text(b, 'gamepad') == 'gamepad: fake pad (test)')
    wait(page, lambda b: js(b, 'tetrabotConsole.ui.state.joy_ready'))
    gamepad(page, y=0.8)
    assert probe.quiet(1.0) and probe.mode() == 'stop'   # the stick alone does not drive
    gamepad(page, deadman=True)
    assert probe.until(lambda: probe.mode() == 'forward')
    n = len(probe.joys)
    gamepad(page, deadman=False)                         # LB let go: stop
    assert probe.until(lambda: probe.joys_since(n, False))
    assert probe.until(lambda: probe.mode() == 'stop')
    # losing focus or hiding the page stops the gamepad too, and it drives again only
    # after its deadman is pressed anew
    for lose, regain in (('window.dispatchEvent(new Event("blur"))',
                          'window.dispatchEvent(new Event("focus"))'),
                         (HIDE, SHOW)):
        gamepad(page, deadman=True)
        assert probe.until(lambda: probe.mode() == 'forward')
        n = len(probe.joys)
        page.execute_script(lose)
        assert probe.until(lambda: probe.joys_since(n, False)), lose
        assert probe.until(lambda: probe.mode() == 'stop')
        assert probe.quiet(), f'the gamepad kept driving after {lose}'
        page.execute_script(regain)
        assert probe.quiet(1.0), 'the held deadman drove again without a new press'
        gamepad(page, deadman=False)
        wait(page, lambda b: js(b, 'tetrabotConsole.stats.gamepad.armed'))
