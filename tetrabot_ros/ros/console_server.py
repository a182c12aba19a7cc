"""
The operator console's web server: aiohttp in a thread of its own, beside the rclpy executor.

Serves the page (package data ``tetrabot_ros/web/console``) and one WebSocket per page,
``/ws``: page input (JSON text) in; state (JSON text, at most :data:`STATE_HZ` per
second) and image frames (binary) out. Each page has one slot per image stream that
holds only the newest frame: a slow page skips frames instead of queueing them, so
its latency stays bounded, memory does not grow and other pages are not slowed.

With a token, every request needs it (``?token=`` or the cookie the page gets with it)
or gets 401; the WebSocket also checks Origin (403 for another site's page). Input is
validated by :class:`tetrabot_ros.core.console.InputGate` before the node sees it.
"""

import asyncio
import itertools
from pathlib import Path
import threading
import time

from ..core.console import BadInput, InputGate, origin_ok, token_ok

#: Folder of the page.
STATIC = Path(__file__).resolve().parents[1] / 'web' / 'console'
#: State updates per second sent to each page, at most.
STATE_HZ = 30.0
#: Cookie carrying the token for the page's own requests.
COOKIE = 'tetrabot_console_token'
#: Largest WebSocket message read at all; the gate refuses (and counts) anything above
#: its own limit, so a long message is dropped, not a reason to close the socket.
READ_LIMIT = 64 * 1024


class Page:
    """One connected page: its id, gate, socket and newest-frame slots."""

    def __init__(self, ident, ws, gate):
        """Keep the page's ``ident``, WebSocket ``ws`` and InputGate ``gate``."""
        self.id = ident
        self.ws = ws
        self.gate = gate
        self.slots = {}
        self.wake = asyncio.Event()
        self.sent_frames = 0
        self.dropped_frames = 0


class ConsoleServer:
    """
    The aiohttp application and its thread.

    ``handler`` is the node side, called in the server thread: ``join(page_id)``,
    ``leave(page_id)``, ``message(page_id, parsed)``, ``refused_input(page_id, err, counts)``
    and ``state(page_id)`` (the JSON text to send that page).
    """

    def __init__(self, host, port, token, handler, input_rate=60.0, static=STATIC):
        """Serve on ``host``:``port`` (0: any free port) with ``token`` ('' for none)."""
        self.host, self.port, self.token = host, port, token
        self.handler = handler
        self.input_rate = input_rate
        self.static = Path(static)
        self.pages = {}
        self._ids = itertools.count(1)
        self._loop = None
        self._thread = None
        self._runner = None

    # --- life cycle -------------------------------------------------------------------
    def start(self, timeout=10.0):
        """Start the server thread; return the bound port. Raise OSError if it cannot bind."""
        started = threading.Event()
        errors = []
        self._loop = asyncio.new_event_loop()

        def run():
            asyncio.set_event_loop(self._loop)
            try:
                self._loop.run_until_complete(self._start())
            except Exception as err:  # reported to start()'s caller
                errors.append(err)
                started.set()
                return
            started.set()
            self._loop.run_forever()
            self._loop.run_until_complete(self._cleanup())
            self._loop.close()

        self._thread = threading.Thread(target=run, name='operator_console_http', daemon=True)
        self._thread.start()
        started.wait(timeout)
        if errors:
            self._thread.join(timeout)
            raise errors[0]
        return self.port

    async def _start(self):
        from aiohttp import web

        @web.middleware
        async def auth(request, handler):
            return await self._auth(request, handler)

        app = web.Application(middlewares=[auth])
        app.router.add_get('/', self._index)
        app.router.add_get('/ws', self._websocket)
        app.router.add_static('/static/', self.static)
        self._runner = web.AppRunner(app, access_log=None, handle_signals=False)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        self.port = self._runner.addresses[0][1]

    async def _cleanup(self):
        from aiohttp import WSCloseCode

        for page in list(self.pages.values()):
            await page.ws.close(code=WSCloseCode.GOING_AWAY, message=b'console stopping')
        await self._runner.cleanup()

    def stop(self, timeout=5.0):
        """Close every page and stop the server thread."""
        if self._loop is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(timeout)

    # --- from the node (any thread) ---------------------------------------------------
    def publish_frame(self, kind, data):
        """Offer one binary frame of stream ``kind`` to every page (newest frame only)."""
        if self._loop is not None and self.pages:
            self._loop.call_soon_threadsafe(self._offer, kind, data)

    def _offer(self, kind, data):
        for page in self.pages.values():
            if kind in page.slots:
                page.dropped_frames += 1
            page.slots[kind] = data
            page.wake.set()

    def page_ids(self):
        """Return the ids of the connected pages."""
        return list(self.pages)

    def close_page(self, page_id):
        """Close one page's WebSocket (from any thread)."""
        page = self.pages.get(page_id)
        if page is not None and self._loop is not None:
            asyncio.run_coroutine_threadsafe(page.ws.close(), self._loop)

    # --- requests ---------------------------------------------------------------------
    async def _auth(self, request, handler):
        """Middleware: 401 for a request without the token."""
        from aiohttp import web

        given = request.query.get('token') or request.cookies.get(COOKIE)
        if not token_ok(self.token, given):
            raise web.HTTPUnauthorized(
                text='401 Unauthorized: the token is missing or wrong; open the URL '
                     'operator_console printed at start-up\n')
        return await handler(request)

    async def _index(self, request):
        from aiohttp import web

        response = web.FileResponse(self.static / 'index.html',
                                    headers={'Cache-Control': 'no-store'})
        if self.token:
            response.set_cookie(COOKIE, self.token, httponly=True, samesite='Strict')
        return response

    async def _websocket(self, request):
        from aiohttp import web, WSMsgType

        if not origin_ok(request.headers.get('Origin'), request.host):
            raise web.HTTPForbidden(text='403 Forbidden: WebSocket from another origin\n')
        ws = web.WebSocketResponse(heartbeat=2.0, max_msg_size=READ_LIMIT)
        await ws.prepare(request)
        page = Page(next(self._ids), ws, InputGate(self.input_rate))
        self.pages[page.id] = page
        self.handler.join(page.id)
        sender = asyncio.ensure_future(self._send(page))
        try:
            async for msg in ws:
                if msg.type not in (WSMsgType.TEXT, WSMsgType.BINARY):
                    continue
                try:
                    parsed = page.gate.accept(msg.data, time.monotonic())
                except BadInput as err:
                    self.handler.refused_input(page.id, err, dict(page.gate.refused))
                    continue
                self.handler.message(page.id, parsed)
        finally:
            sender.cancel()
            self.pages.pop(page.id, None)
            self.handler.leave(page.id)
        return ws

    async def _send(self, page):
        """Send the page its frames as they come (newest only) and its state at STATE_HZ."""
        loop = asyncio.get_running_loop()
        next_state = loop.time()
        ws = page.ws
        try:
            while not ws.closed:
                try:
                    await asyncio.wait_for(page.wake.wait(),
                                           max(0.0, next_state - loop.time()))
                except asyncio.TimeoutError:
                    pass
                page.wake.clear()
                while page.slots:
                    kind = next(iter(page.slots))
                    await ws.send_bytes(page.slots.pop(kind))
                    page.sent_frames += 1
                if loop.time() >= next_state:
                    await ws.send_str(self.handler.state(page.id))
                    next_state = loop.time() + 1.0 / STATE_HZ
        except (ConnectionError, RuntimeError):
            pass   # the page went away; the reader's finally cleans up
