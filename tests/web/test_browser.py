"""The dashboard in a real browser: Debian's Chromium driven by Playwright against a simulated colour sorting
run served by ``armsight run color_sorting --dashboard``.

Chromium is walled off from the network (a dead proxy and a resolver that knows only localhost): Debian's
build reaches out to Google's hosts even headless. It is not in our process group, so it is ended by PID.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from armsight.web.bench import chromium_pids, dashboard_url

CHROMIUM = "/usr/bin/chromium"
pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="Debian's chromium is not installed")]
sync_api = pytest.importorskip("playwright.sync_api")

CHROMIUM_ARGS = ["--proxy-server=http://127.0.0.1:9",
                 "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1"]
TOKEN = "browser-test-token"
SHOTS = Path(os.environ.get("ARMSIGHT_SCREENSHOTS", "/tmp/armsight-dashboard-shots"))
WAIT_MS = 120_000  # a loaded 2-core machine: conditions, not sleeps, with room to spare
# Before a box is dragged around the KCF target: the arm has held it this near the image's centre (px) for
# this many frames.
CENTRED_PX = 20
SETTLED_FRAMES = 5


@pytest.fixture(scope="module")
def served():
    """A paced simulated sorting run with a dashboard on a free port; its base URL."""
    proc = subprocess.Popen([sys.executable, "-m", "armsight", "run", "color_sorting", "--sim", "--seed", "0",
                             "--duration", "900", "--dashboard", "--port", "0", "--token", TOKEN],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        url = dashboard_url(proc, 180)
        assert url, "the run did not print the dashboard's address"
        yield url
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def browser_context(tmp_path_factory):
    os.environ["PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD"] = "1"
    profile = tmp_path_factory.mktemp("chromium-profile")
    pw = sync_api.sync_playwright().start()
    context = pw.chromium.launch_persistent_context(str(profile), executable_path=CHROMIUM, headless=True,
                                                    args=CHROMIUM_ARGS, viewport={"width": 1280, "height": 900})
    try:
        yield context
    finally:
        pids = chromium_pids(str(profile))
        try:
            context.close()
        finally:
            pw.stop()
            for pid in pids:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass


@pytest.fixture
def page(browser_context, served):
    page = browser_context.new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(f"{served}/?token={TOKEN}", wait_until="load", timeout=WAIT_MS)
    page.errors = errors  # type: ignore[attr-defined]
    yield page
    page.close()


def _app_state(page) -> dict:
    text = page.locator("#app-state").text_content() or "{}"
    return json.loads(text) if text.strip() else {}


def test_page_loads_without_console_errors_and_frames_arrive(page):
    page.wait_for_function("() => window.armsight && window.armsight.framesReceived() > 3", timeout=WAIT_MS)
    page.wait_for_function("() => document.querySelector('#app-state').textContent.includes('enabled')",
                           timeout=WAIT_MS)
    # The rate is counted against the run's own clock as the page receives it: on a loaded machine the
    # simulator falls behind the wall clock, and what is asked of the dashboard is that it keeps up with the
    # camera (the latest frame winning), not that the machine is fast. The wall-clock rate is printed too.
    f0, t0, w0 = page.evaluate("[window.armsight.framesReceived(), window.armsight.simTime()]") + [time.monotonic()]
    page.wait_for_function(f"() => window.armsight.simTime() >= {t0 + 3.0}", timeout=WAIT_MS)
    f1, t1 = page.evaluate("[window.armsight.framesReceived(), window.armsight.simTime()]")
    wall = time.monotonic() - w0
    fps = (f1 - f0) / (t1 - t0)
    print(f"dashboard frames: {f1 - f0} in {t1 - t0:.2f} s of the run's clock = {fps:.1f} fps; "
          f"{(f1 - f0) / wall:.1f} per wall-clock second")
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / "dashboard.png"), full_page=True)
    assert fps >= 10.0  # the behaviour: at camera rate under the simulator, at least 10 fps
    assert page.locator("#topic option").count() >= 1
    assert "/depth_cam/rgb/image_raw" in page.locator("#topic").inner_text()
    assert page.locator("#arm tr").count() >= 5  # joints and pulses
    assert page.errors == []  # type: ignore[attr-defined]


def test_enable_sorting_pauses_and_resumes_through_the_page(page):
    row = page.locator('.service[data-service$="/enable_sorting"]')
    row.wait_for(timeout=WAIT_MS)
    toggle = row.locator("input[type=checkbox]")
    page.wait_for_function("() => document.querySelector('#app-state').textContent.includes('\"enabled\": true')",
                           timeout=WAIT_MS)
    toggle.uncheck()
    page.wait_for_function(
        "() => document.querySelector('#app-state').textContent.includes('\"enabled\": false')", timeout=WAIT_MS)
    assert "sorting off" in row.locator(".reply").inner_text()

    # A pick under way finishes; then none starts while sorting is off.
    def picks() -> int:
        return int(_app_state(page).get("events", {}).get("pick", 0))

    settled, last = time.monotonic(), picks()
    while time.monotonic() - settled < 20:
        page.wait_for_timeout(1000)
        if picks() != last:
            settled, last = time.monotonic(), picks()
    paused = picks()
    page.wait_for_timeout(6000)
    assert picks() == paused
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / "paused.png"), full_page=True)

    toggle.check()
    page.wait_for_function(
        "() => document.querySelector('#app-state').textContent.includes('\"enabled\": true')", timeout=WAIT_MS)
    page.wait_for_function(f"""() => {{
        const s = JSON.parse(document.querySelector('#app-state').textContent || '{{}}');
        return ((s.events || {{}}).pick || 0) > {paused} || (s.events || {{}}).done > 0;
    }}""", timeout=WAIT_MS)
    page.screenshot(path=str(SHOTS / "resumed.png"), full_page=True)
    assert page.errors == []  # type: ignore[attr-defined]


def test_a_wrong_token_is_refused(browser_context, served):
    try:
        urllib.request.urlopen(f"{served}/api/graph?token=wrong", timeout=60)
        status = 200
    except urllib.error.HTTPError as e:
        status = e.code
    assert status == 401
    page = browser_context.new_page()
    try:
        response = page.goto(f"{served}/?token=wrong", timeout=WAIT_MS)
        assert response is not None and response.status == 401
        outcome = page.evaluate("""(url) => new Promise((resolve) => {
            const ws = new WebSocket(url);
            ws.onopen = () => resolve("open");
            ws.onclose = (e) => resolve("closed " + e.code);
        })""", served.replace("http://", "ws://") + "/ws/state?token=wrong")
        assert outcome.startswith("closed")
        good = page.evaluate("""(url) => new Promise((resolve) => {
            const ws = new WebSocket(url);
            ws.onopen = () => { ws.close(); resolve("open"); };
            ws.onclose = (e) => resolve("closed " + e.code);
        })""", served.replace("http://", "ws://") + f"/ws/state?token={TOKEN}")
        assert good == "open"
    finally:
        page.close()


@pytest.fixture(scope="module")
def served_kcf(tmp_path_factory):
    """A paced simulated KCF tracking run (its target a red cube on the carrier) with a --config-dir holding a
    copy of the vendor's lab_config.yaml, which the tuner saves back to; (base URL, that file)."""
    from armsight.config.lab_config import default_lab_config_path

    folder = tmp_path_factory.mktemp("config")
    lab = folder / "lab_config.yaml"
    lab.write_bytes(default_lab_config_path().read_bytes())
    proc = subprocess.Popen([sys.executable, "-m", "armsight", "run", "kcf_tracking", "--sim", "--duration", "900",
                             "--dashboard", "--port", "0", "--config-dir", str(folder)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        url = dashboard_url(proc, 180)
        assert url, "the run did not print the dashboard's address"
        yield url, lab
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _open(browser_context, url):
    page = browser_context.new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url, wait_until="load", timeout=WAIT_MS)
    page.wait_for_function("() => window.armsight && window.armsight.framesReceived() > 3", timeout=WAIT_MS)
    return page, errors


MASK_WHITE = """() => {
    const img = document.querySelector('#mask');
    if (!img.naturalWidth) return -1;
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let white = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 128) white++;
    return white / (c.width * c.height);
}"""


def test_a_slider_changes_the_mask_and_save_writes_a_file_armsight_reads_back(browser_context, served_kcf):
    from armsight.config.lab_config import load_lab_config

    url, lab = served_kcf
    page, errors = _open(browser_context, url)
    try:
        page.locator("#tuner summary").click()
        page.select_option("#lab-color", "red")
        page.wait_for_function(f"() => ({MASK_WHITE})() > 0.005", timeout=WAIT_MS)  # the red cube passes
        before = page.evaluate(MASK_WHITE)
        seen = page.evaluate("window.armsight.masksReceived()")
        # L at most 10: nothing of the lit cube is that dark
        page.evaluate("""() => { const s = document.querySelector('#lab-L-max'); s.value = 10;
                                 s.dispatchEvent(new Event('input')); }""")
        page.wait_for_function(f"() => window.armsight.masksReceived() > {seen} && ({MASK_WHITE})() < 0.001",
                               timeout=WAIT_MS)
        SHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SHOTS / "tuner.png"), full_page=True)
        page.locator("#lab-save").click()
        page.wait_for_function("() => document.querySelector('#lab-reply').textContent.startsWith('saved')",
                               timeout=WAIT_MS)
        reply = page.locator("#lab-reply").inner_text()
        assert str(lab) in reply and ".bak" in reply
        saved = load_lab_config(lab)
        assert saved["red"].upper == (10, 187, 207) and saved["red"].lower == (9, 146, 146)
        assert saved["green"].lower == (72, 49, 128)  # the other colours as they were
        assert load_lab_config(lab.with_name("lab_config.yaml.bak"))["red"].upper == (160, 187, 207)
        print(f"mask white fraction {before:.4f} with the vendor's red, then under 0.001 with L <= 10")
        assert errors == []
    finally:
        page.close()


def test_a_dragged_box_starts_kcf_tracking_there(browser_context, served_kcf):
    url, _ = served_kcf
    page, errors = _open(browser_context, url)
    try:
        page.wait_for_function("() => ((window.armsight.state()?.app?.state || {}).target || []).length === 2",
                               timeout=WAIT_MS)
        assert page.locator("#drag-mode").input_value().startswith("roi:")
        # The box goes where the state put the cube, a frame or two before the app next looks. Right after the
        # target is first found the arm swings to centre it and the cube crosses the image some 12 px a frame:
        # a box drawn two frames late sits half on the table, KCF fails on it and the template of that half is
        # re-selected every frame (a pause that came that early, on a loaded machine, failed the test). Once the
        # arm holds the cube near the image's centre, it moves a pixel or two a frame.
        page.wait_for_function(f"""() => {{
            const e = window.armsight.trackingErrors().slice(-{SETTLED_FRAMES});
            return e.length === {SETTLED_FRAMES} && e.every(([, v]) => v !== null && v < {CENTRED_PX});
        }}""", timeout=WAIT_MS)
        # Paused, the cube stays where the last frame shows it while the box is drawn around it.
        page.locator("#sim-pause").click()
        page.wait_for_function("() => window.armsight.state().sim.paused === true", timeout=WAIT_MS)
        # A frame taken just before the pause may reach the app after the first paused snapshot: the next one
        # has it.
        page.evaluate("window.__firstPaused = window.armsight.state()")
        page.wait_for_function("() => window.armsight.state() !== window.__firstPaused", timeout=WAIT_MS)
        app = page.evaluate("window.armsight.state().app")
        cx, cy = app["state"]["target"]
        reselections = app["state"]["reselections"]
        frame = page.locator("#frame").bounding_box()
        natural = page.evaluate("[document.querySelector('#frame').naturalWidth, "
                                "document.querySelector('#frame').naturalHeight]")
        sx, sy = frame["width"] / natural[0], frame["height"] / natural[1]
        # A box around the whole cube with a margin, as a person draws it: the first region's size and more.
        _, _, w0, h0 = app["state"]["roi"]
        w, h = w0 + 10, h0 + 10
        x0, y0 = round(cx - w / 2), round(cy - h / 2)
        page.mouse.move(frame["x"] + x0 * sx, frame["y"] + y0 * sy)
        page.mouse.down()
        page.mouse.move(frame["x"] + (x0 + w / 2) * sx, frame["y"] + (y0 + h / 2) * sy, steps=4)
        page.mouse.move(frame["x"] + (x0 + w) * sx, frame["y"] + (y0 + h) * sy, steps=4)
        page.mouse.up()
        page.wait_for_function("() => document.querySelector('#drag-reply').textContent.startsWith('ok')",
                               timeout=WAIT_MS)
        # the app's region, as the state stream next reports it, is the dragged box (to the pixel's rounding)
        page.wait_for_function(f"""() => {{
            const roi = (window.armsight.state().app.state || {{}}).roi || [];
            return roi.length === 4 && [{x0}, {y0}, {w}, {h}].every((v, i) => Math.abs(roi[i] - v) <= 2);
        }}""", timeout=WAIT_MS)
        t0 = page.evaluate("window.armsight.simTime()")
        page.locator("#sim-pause").click()  # resume
        page.wait_for_function(f"() => window.armsight.simTime() > {t0 + 4}", timeout=WAIT_MS)
        SHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SHOTS / "kcf_dragged.png"), full_page=True)
        # KCF started from the box and holds the cube: never lost, seldom re-selected (a box on the bare table
        # is re-selected nearly every frame), kept centred.
        app = page.evaluate("window.armsight.state().app")
        assert app["state"]["tracking"] is True and app["event_counts"].get("lost", 0) == 0
        reselected = app["state"]["reselections"] - reselections
        print(f"re-selections in the 4 s after the drag: {reselected}")
        # 0-6 as a rule; 12 seen once at load 5; a box half on the table: 80-90 of the 120 frames
        assert reselected < 30
        after = [e for t, e in page.evaluate("window.armsight.trackingErrors()") if t > t0]
        assert len(after) > 10 and None not in after
        assert sorted(after)[len(after) // 2] < 60
        assert errors == []
    finally:
        page.close()
