"""The dashboard's HTTP API and WebSockets (FastAPI), and the uvicorn server that runs them in a thread of
their own while the run's executor keeps the main thread.

- ``GET /`` the page, ``GET /static/...`` its files (shipped in the package), ``GET /favicon.ico``
- ``GET /api/graph``: nodes, topics with their types, services
- ``GET /api/topics/{name}``: the topic's latest message as JSON (images are refused: use the WebSocket)
- ``WS /ws/image?topic=NAME``: binary JPEG frames, the latest one each time the client is ready for one
- ``WS /ws/state``: JSON, every ``STATE_PERIOD_S``: arm state, the app's state, new events, new log records
- ``POST /api/services/{name}``: the request as JSON, checked against the service type (400 with the reason,
  nothing sent, when it does not fit); the response as JSON
- ``GET /api/lab_config``, ``PUT /api/lab_config``: the run's LAB thresholds; a PUT saves them (the vendor's
  format, the old file kept as ``.bak``) and the app goes on with them at once; ``POST /api/lab_config/sample``
  a proposed range from a box of the latest frame; ``WS /ws/mask?topic=NAME`` the mask of the latest frame
  for the range the client last sent (JSON ``{"min": [L, a, b], "max": [L, a, b]}``)
- under the simulator: ``GET /api/sim``, ``POST /api/sim/pause``, ``/api/sim/resume``, ``/api/sim/scene``
  (``{"seed": N}``), ``/api/sim/path`` (``{"path": KIND, "speed": M_S, "radius": M}``)

With a token, every HTTP request and WebSocket must carry it (``Authorization: Bearer T``, an
``X-Armsight-Token`` header, ``?token=T``, or the cookie set when the page was opened with it); a refusal is
logged and gets 401 (a WebSocket is closed with 1008 before it is accepted, which the browser sees as a refused
handshake).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import hmac
import logging
import secrets
import threading
import time
from importlib import resources
from typing import Any

import cv2
import numpy as np
from fastapi import FastAPI, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import JSONResponse, Response

from armsight.errors import ConfigError
from armsight.web import lab_tuner
from armsight.web.bridge import CALL_TIMEOUT_S, IMAGE_TYPE, GraphBridge, Slot, plain
from armsight.wire.image import image_array

STATE_PERIOD_S = 0.2
COOKIE = "armsight_token"
JPEG_QUALITY = 80
log = logging.getLogger("armsight.web")


THREAD_NAME = "armsight-web"  # the server's threads, as `top -H` and armsight bench dashboard see them


def name_os_thread(name: str = THREAD_NAME) -> None:
    """Give the calling thread its name in the OS too (Linux; Python's own names stay inside Python)."""
    import ctypes
    import sys

    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None).prctl(15, name.encode()[:15], 0, 0, 0)  # PR_SET_NAME
        except (OSError, AttributeError):
            pass


def new_token() -> str:
    return secrets.token_urlsafe(18)


def _static(name: str) -> bytes:
    return resources.files("armsight.web").joinpath("static", name).read_bytes()


def jpeg(msg: Any, quality: int = JPEG_QUALITY) -> bytes:
    """An Image message as JPEG bytes (bgr8, rgb8 or mono8)."""
    data = image_array(msg)
    if msg.encoding == "rgb8":
        data = cv2.cvtColor(data, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".jpg", data, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def stamp_seconds(msg: Any) -> float:
    """A message's header stamp (builtin_interfaces/Time) in seconds."""
    stamp = msg.header.stamp
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def build_request(srv_type: type, body: Any) -> Any:
    """The service's request from JSON, checked against the service type: unknown fields, wrong types and
    out-of-range values raise ConfigError naming the field."""
    from armsight.wire.convert import from_dict

    return from_dict(srv_type.Request, body, f"{srv_type.TYPE_NAME} request")


def create_app(bridge: GraphBridge, token: str | None = None) -> FastAPI:
    app = FastAPI(title="armsight dashboard", docs_url=None, redoc_url=None, openapi_url=None)
    # JPEG encoding and file writes leave the event loop for these threads (named, so their CPU can be told).
    workers = concurrent.futures.ThreadPoolExecutor(max_workers=4, thread_name_prefix=THREAD_NAME,
                                                    initializer=name_os_thread)

    async def off_loop(fn: Any, *args: Any) -> Any:
        return await asyncio.get_running_loop().run_in_executor(workers, fn, *args)

    def token_ok(headers: Any, query: Any, cookies: Any) -> bool:
        if token is None:
            return True
        given = query.get("token") or headers.get("x-armsight-token") or cookies.get(COOKIE) or ""
        auth = headers.get("authorization") or ""
        if not given and auth.lower().startswith("bearer "):
            given = auth[7:].strip()
        return hmac.compare_digest(given.encode(), token.encode())

    @app.middleware("http")
    async def check_token(request: Request, call_next: Any) -> Any:
        if not token_ok(request.headers, request.query_params, request.cookies):
            client = request.client.host if request.client else "?"
            log.warning("refused %s %s from %s: no valid token", request.method, request.url.path, client)
            return JSONResponse({"detail": "a valid token is required"}, status_code=401)
        response = await call_next(request)
        if token is not None and request.cookies.get(COOKIE) != token:
            # The page's own files, its favicon and its WebSockets then carry the token the page was opened with.
            response.set_cookie(COOKIE, token, httponly=True, samesite="strict")
        return response

    async def ws_allowed(ws: WebSocket) -> bool:
        if token_ok(ws.headers, ws.query_params, ws.cookies):
            return True
        client = ws.client.host if ws.client else "?"
        log.warning("refused WebSocket %s from %s: no valid token", ws.url.path, client)
        await ws.close(code=1008)
        return False

    async def wait(fut: Any, timeout: float = CALL_TIMEOUT_S) -> Any:
        try:
            return await asyncio.wait_for(asyncio.wrap_future(fut), timeout)
        except TimeoutError:
            raise HTTPException(504, "the graph did not answer in time") from None
        except Exception as exc:  # noqa: BLE001 - the graph closed, a service raised: the client hears why
            if isinstance(exc, HTTPException):
                raise
            if isinstance(exc, ConfigError):  # a request the graph refused, changing nothing
                raise HTTPException(400, str(exc)) from None
            raise HTTPException(503, f"{type(exc).__name__}: {exc}") from None

    @app.get("/")
    async def page() -> Response:
        return Response(_static("index.html"), media_type="text/html; charset=utf-8")

    @app.get("/favicon.ico")
    async def favicon() -> Response:
        return Response(_static("favicon.svg"), media_type="image/svg+xml")

    @app.get("/static/{name}")
    async def static(name: str) -> Response:
        kinds = {".js": "text/javascript", ".css": "text/css", ".svg": "image/svg+xml", ".html": "text/html"}
        kind = next((v for k, v in kinds.items() if name.endswith(k)), None)
        if kind is None or "/" in name or name.startswith("."):
            raise HTTPException(404, "no such file")
        try:
            return Response(_static(name), media_type=f"{kind}; charset=utf-8" if "svg" not in kind else kind)
        except FileNotFoundError:
            raise HTTPException(404, "no such file") from None

    @app.get("/api/graph")
    async def graph() -> Any:
        d = await wait(bridge.describe())
        return {"nodes": d["nodes"], "topics": [{"name": t["name"], "type": t["type"]} for t in d["topics"]],
                "services": d["services"], "labels": list(bridge.labels),
                # what this run offers beyond the graph (the page asks for nothing that is not there)
                "features": {"lab_config": bridge.lab is not None, "sim": bridge.sim is not None}}

    @app.get("/api/topics/{name:path}")
    async def topic(name: str) -> Any:
        name = "/" + name.lstrip("/")
        slot = await wait(bridge.subscribe(name))
        if slot is None:
            raise HTTPException(404, f"no topic {name}")
        deadline = time.monotonic() + 3.0
        while slot.msg is None and time.monotonic() < deadline:
            await asyncio.sleep(0.05)
        if slot.msg is None:
            raise HTTPException(404, f"no message on {name} yet")
        if getattr(slot.msg, "TYPE_NAME", "") == IMAGE_TYPE:
            raise HTTPException(400, f"{name} carries images: use /ws/image?topic={name}")
        return {"topic": name, "type": getattr(slot.msg, "TYPE_NAME", type(slot.msg).__name__),
                "count": slot.count, "message": plain(slot.msg)}

    async def body_of(request: Request) -> Any:
        try:
            return await request.json() if await request.body() else {}
        except ValueError as exc:
            raise HTTPException(400, f"the request is not JSON: {exc}") from None

    async def latest_frame(topic: str) -> np.ndarray:
        slot = await wait(bridge.subscribe(topic or "/depth_cam/rgb/image_raw"))
        if slot is None:
            raise HTTPException(404, f"no topic {topic}")
        deadline = time.monotonic() + 3.0
        while slot.msg is None and time.monotonic() < deadline:
            await asyncio.sleep(0.05)
        msg = slot.msg
        if msg is None or getattr(msg, "TYPE_NAME", "") != IMAGE_TYPE or getattr(msg, "encoding", "bgr8") != "bgr8":
            raise HTTPException(400, f"{topic} has no colour image to sample")
        return image_array(msg)

    def lab_or_404() -> Any:
        if bridge.lab is None:
            raise HTTPException(404, "this run has no LAB thresholds to tune")
        return bridge.lab

    @app.get("/api/lab_config")
    async def get_lab() -> Any:
        return lab_tuner.as_json(lab_or_404(), bridge.lab_path)

    @app.put("/api/lab_config")
    async def put_lab(request: Request) -> Any:
        cfg = lab_or_404()
        body = await body_of(request)
        if bridge.lab_path is None:
            raise HTTPException(400, "this run has nowhere to save lab_config.yaml")
        try:
            new = lab_tuner.updated(cfg, body, str(bridge.lab_path))
        except ConfigError as exc:
            raise HTTPException(400, str(exc)) from None
        path = bridge.lab_path
        had = path.exists()
        try:
            saved = await off_loop(lab_tuner.save, new, path)
        except ConfigError as exc:
            raise HTTPException(400, str(exc)) from None
        except OSError as exc:
            raise HTTPException(400, f"cannot write {path}: {exc.strerror or exc}") from None
        log.info("saved LAB thresholds to %s", path)
        applied = await wait(bridge.use_lab(saved))
        return {**lab_tuner.as_json(saved, path), "backup": str(path.with_name(path.name + ".bak")) if had else None,
                "applied": applied}

    @app.post("/api/lab_config/sample")
    async def sample_lab(request: Request) -> Any:
        body = await body_of(request)
        if not isinstance(body, dict):
            raise HTTPException(400, 'expected {"topic": NAME, "box": [x, y, w, h]}')
        bgr = await latest_frame(str(body.get("topic") or ""))
        try:
            return lab_tuner.propose(bgr, body.get("box"))
        except ConfigError as exc:
            raise HTTPException(400, str(exc)) from None

    def sim_or_404() -> Any:
        if bridge.sim is None:
            raise HTTPException(404, "this run is not under the simulator")
        return bridge.sim

    async def sim_call(fn: Any) -> Any:
        return await wait(bridge.run_in_graph(fn))

    @app.get("/api/sim")
    async def sim_status() -> Any:
        sim = sim_or_404()
        return await sim_call(sim.status)

    @app.post("/api/sim/pause")
    async def sim_pause() -> Any:
        sim = sim_or_404()
        return await sim_call(lambda: sim.pause(True))

    @app.post("/api/sim/resume")
    async def sim_resume() -> Any:
        sim = sim_or_404()
        return await sim_call(lambda: sim.pause(False))

    @app.post("/api/sim/scene")
    async def sim_scene(request: Request) -> Any:
        sim = sim_or_404()
        body = await body_of(request)
        if not isinstance(body, dict) or set(body) != {"seed"}:
            raise HTTPException(400, 'expected {"seed": N}')
        return await sim_call(lambda: sim.new_scene(body["seed"]))

    @app.post("/api/sim/path")
    async def sim_path(request: Request) -> Any:
        sim = sim_or_404()
        body = await body_of(request)
        if not isinstance(body, dict) or not body or set(body) - {"path", "speed", "radius"}:
            raise HTTPException(400, 'expected {"path": KIND, "speed": M_PER_S, "radius": M} (any of them)')
        return await sim_call(lambda: sim.set_path(body.get("path"), body.get("speed"), body.get("radius")))

    @app.post("/api/services/{name:path}")
    async def service(name: str, request: Request) -> Any:
        name = "/" + name.lstrip("/")
        body = await body_of(request)
        srv_type = await wait(bridge.service_type(name))
        if srv_type is None:
            raise HTTPException(404, f"no service {name}")
        try:
            req = build_request(srv_type, body)
        except (ConfigError, TypeError, ValueError) as exc:
            raise HTTPException(400, str(exc)) from None
        response = await wait(bridge.call_service(name, req))
        return {"service": name, "type": srv_type.TYPE_NAME, "response": plain(response, None)}

    @app.websocket("/ws/image")
    async def image(ws: WebSocket) -> None:
        if not await ws_allowed(ws):
            return
        name = ws.query_params.get("topic", "")
        stamps = ws.query_params.get("stamps") == "1"
        await ws.accept()
        slot = await open_slot(ws, name)
        if slot is None:
            return
        loop = asyncio.get_running_loop()
        fresh = asyncio.Event()
        slot.watch(loop, fresh)
        sent = 0
        try:
            if slot.msg is not None:
                fresh.set()
            while True:
                await fresh.wait()
                fresh.clear()
                msg, count, wall = slot.msg, slot.count, slot.wall
                if msg is None or count == sent:
                    continue
                # Only the latest frame is encoded; those that arrived while the last was being sent are gone.
                data = await off_loop(jpeg, msg)
                if stamps:  # the frame's camera stamp and when it was published (wall clock), then the frame
                    await ws.send_json({"stamp": stamp_seconds(msg), "published": wall})
                await ws.send_bytes(data)
                sent = count
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            slot.unwatch(loop, fresh)

    async def open_slot(ws: WebSocket, name: str) -> Slot | None:
        try:
            slot = await wait(bridge.subscribe(name))
        except HTTPException as exc:
            await ws.close(code=1011, reason=str(exc.detail)[:120])
            return None
        if slot is None:
            await ws.close(code=1008, reason=f"no topic {name}"[:120])
        return slot

    @app.websocket("/ws/mask")
    async def mask(ws: WebSocket) -> None:
        if not await ws_allowed(ws):
            return
        await ws.accept()
        slot = await open_slot(ws, ws.query_params.get("topic", "") or "/depth_cam/rgb/image_raw")
        if slot is None:
            return
        loop = asyncio.get_running_loop()
        fresh = asyncio.Event()
        wanted: dict[str, Any] = {}

        async def read_ranges() -> None:
            while True:
                wanted.update(range=await ws.receive_json())
                fresh.set()

        reader = asyncio.create_task(read_ranges())
        slot.watch(loop, fresh)
        try:
            while not reader.done():
                waiter = asyncio.create_task(fresh.wait())
                await asyncio.wait({waiter, reader}, return_when=asyncio.FIRST_COMPLETED)
                waiter.cancel()
                fresh.clear()
                rng, msg = wanted.get("range"), slot.msg
                if rng is None or msg is None or getattr(msg, "encoding", "bgr8") != "bgr8":
                    continue
                try:
                    m = await off_loop(lab_tuner.mask, image_array(msg), rng.get("min"), rng.get("max"))
                except (ConfigError, AttributeError) as exc:
                    await ws.send_json({"error": str(exc)})
                    continue
                ok, buf = await off_loop(cv2.imencode, ".jpg", m, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
                if ok:
                    await ws.send_bytes(buf.tobytes())
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            reader.cancel()
            slot.unwatch(loop, fresh)

    @app.websocket("/ws/state")
    async def state(ws: WebSocket) -> None:
        if not await ws_allowed(ws):
            return
        await ws.accept()
        since_log = since_event = since_error = 0
        try:
            while True:
                snap = await asyncio.wait_for(asyncio.wrap_future(bridge.state(since_log, since_event, since_error)),
                                              CALL_TIMEOUT_S)
                since_log, since_event, since_error = snap["log_seq"], snap["event_seq"], snap["error_seq"]
                await ws.send_json(snap)
                await asyncio.sleep(STATE_PERIOD_S)
        except (WebSocketDisconnect, RuntimeError, TimeoutError):
            pass
        except Exception:  # noqa: BLE001 - the graph closed under us: the run is over
            pass

    return app


class DashboardServer:
    """uvicorn in a daemon thread. ``start`` returns once it listens (or raises why it could not)."""

    def __init__(self, bridge: GraphBridge, host: str = "127.0.0.1", port: int = 8080,
                 token: str | None = None) -> None:
        import uvicorn

        self.host, self.token = host, token
        config = uvicorn.Config(create_app(bridge, token), host=host, port=port, log_level="warning",
                                access_log=False, lifespan="off", ws_max_size=1 << 20)
        self._server = uvicorn.Server(config)
        self._server.install_signal_handlers = lambda: None  # type: ignore[method-assign]  # main thread's
        self._thread = threading.Thread(target=self._serve, name=THREAD_NAME, daemon=True)

    def _serve(self) -> None:
        name_os_thread()
        self._server.run()

    @property
    def port(self) -> int:
        servers = getattr(self._server, "servers", None) or []
        for s in servers:
            for sock in s.sockets:
                return int(sock.getsockname()[1])
        return int(self._server.config.port)

    @property
    def url(self) -> str:
        host = self.host if ":" not in self.host else f"[{self.host}]"
        return f"http://{host}:{self.port}/" + (f"?token={self.token}" if self.token else "")

    def start(self, timeout: float = 20.0) -> DashboardServer:
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self._server.started:
            if not self._thread.is_alive():
                raise ConfigError(f"the dashboard could not listen on {self.host}:{self._server.config.port}",
                                  key="--port", value=self._server.config.port)
            if time.monotonic() > deadline:
                raise ConfigError("the dashboard server did not start in time", key="--port",
                                  value=self._server.config.port)
            time.sleep(0.02)
        return self

    def stop(self) -> None:
        self._server.should_exit = True
        self._thread.join(timeout=5.0)
