"""cad-label in a real headless browser (Debian's chromium and its driver) at 1400 x 900: open, drag,
paint, snap, undo, copy to the next frame, a second writer, reload, un-label; the label files hold
what was drawn; a page of another origin cannot write through a refused request."""

import json
import shutil
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from cad_train.cli.label import Prefill, SessionOptions, open_session
from cad_train.data.labels import DYNAMIC, OTHER, THIN, read_categories, read_depths
from cad_train.label.server import LabelServer
from tests.tiny import tiny_dataset

N, R = 96, 15.0
DRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    if DRIVER is None:
        pytest.fail("chromedriver not found: `make setup` installs Debian's chromium and chromium-driver")
    folder = tiny_dataset(tmp_path_factory.mktemp("browser") / "data", frames=4)
    for f in list((folder / "cad").glob("*.data")) + list((folder / "cad").glob("*.category")):
        f.unlink()
    session = open_session(folder, SessionOptions(Prefill.ground_fit, directions=N, radius=R))
    server = LabelServer(session, port=0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1400,900"):
        options.add_argument(arg)
    browser = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield session, server, browser
    browser.quit()
    server.shutdown()
    server.server_close()


def _until(browser, script, timeout=15.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = browser.execute_script(script)
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for: {script}; status: {browser.find_element(By.ID, 'status').text}")


def _saved(browser):
    return _until(browser, "return cadLabel.state === 'saved' && !cadLabel.dirty && !cadLabel.saving")


def _at(browser, x, y):
    """Offsets from the overlay canvas's centre (selenium's origin) of world point x, y (m)."""
    sx, sy, w, h = browser.execute_script(
        "const p = cadLabel.toScreen(arguments[0], arguments[1]); const c = document.getElementById('overlay');"
        "return [p[0], p[1], c.width, c.height];",
        x,
        y,
    )
    return int(round(sx - w / 2)), int(round(sy - h / 2))


def _ray(j, depth):
    a = -np.pi + (j + 0.5) * 2 * np.pi / N
    return depth * np.cos(a), depth * np.sin(a)


def _files(session, index):
    name = session.name(index)
    return read_depths(session.cad_dir / f"{name}.data", N), read_categories(session.cad_dir / f"{name}.category", N)


def test_edit_save_reload_in_a_real_browser(app):
    session, server, browser = app
    browser.get(server.url)
    _until(browser, "return cadLabel.ready")
    assert browser.execute_script("return cadLabel.index") == 0
    prefill = session.label(0).depths
    overlay = browser.find_element(By.ID, "overlay")
    scale = browser.execute_script("return cadLabel.view.scale")  # px per m

    # drag one blocked ray's end 1.5 m nearer
    j = int(np.flatnonzero(prefill < R - 3)[0])
    start, end = _at(browser, *_ray(j, prefill[j])), _at(browser, *_ray(j, prefill[j] - 1.5))
    chain = ActionChains(browser).move_to_element_with_offset(overlay, *start).click_and_hold()
    chain.move_to_element_with_offset(overlay, *end).release().perform()
    _saved(browser)
    assert "from labels" in browser.find_element(By.ID, "where").text  # no longer "from <the pre-fill>"
    depths, cats = _files(session, 0)
    assert depths[j] == pytest.approx(prefill[j] - 1.5, abs=2 / scale)
    assert cats[j] == OTHER
    np.testing.assert_allclose(np.delete(depths, j), np.delete(prefill, j), atol=1e-4)

    # thin category, Shift-drag from ray a to ray b at 3 m: a..b painted to 3 m, thin
    a, b = (j + N // 2) % N, (j + N // 2 + 6) % N
    ActionChains(browser).send_keys("2").perform()
    chain = ActionChains(browser).move_to_element_with_offset(overlay, *_at(browser, *_ray(a, 3.0)))
    chain.key_down(Keys.SHIFT).click_and_hold().move_to_element_with_offset(overlay, *_at(browser, *_ray(b, 3.0)))
    chain.release().key_up(Keys.SHIFT).perform()
    _saved(browser)
    depths, cats = _files(session, 0)
    painted = [(a + k) % N for k in range(7)]
    np.testing.assert_allclose(depths[painted], 3.0, atol=2 / scale)
    assert (cats[painted] == THIN).all()

    # dynamic category, Alt-drag over three of those rays: their category changes, not their depth
    ActionChains(browser).send_keys("3").perform()
    chain = ActionChains(browser).move_to_element_with_offset(overlay, *_at(browser, *_ray(a, 5.0)))
    chain.key_down(Keys.ALT).click_and_hold().move_to_element_with_offset(overlay, *_at(browser, *_ray(a + 2, 5.0)))
    chain.release().key_up(Keys.ALT).perform()
    _saved(browser)
    recoloured, cats = _files(session, 0)
    np.testing.assert_array_equal(recoloured, depths)
    assert (cats[painted[:3]] == DYNAMIC).all() and (cats[painted[3:]] == THIN).all()

    # snap a ray to the nearest current point above the step height (with a second one within 0.3 m)
    cloud = session.cloud(0)
    vehicle = session.vehicle
    band = (cloud[:, 4] == 0) & (cloud[:, 3] > vehicle.step_height) & (cloud[:, 3] < vehicle.vehicle_height)
    angle = np.arctan2(cloud[band, 1], cloud[band, 0])
    rays = np.floor((angle + np.pi) / (2 * np.pi / N)).astype(int) % N
    ranges = np.hypot(cloud[band, 0], cloud[band, 1])
    k = int(np.flatnonzero(np.bincount(rays, minlength=N) > 1)[3])
    ray = np.sort(ranges[rays == k])
    pairs = np.flatnonzero(np.diff(ray) <= 0.3)  # a return with a second within 0.3 m: not a speck
    expected = min(ray[pairs[0]], R) if len(pairs) else R
    ActionChains(browser).send_keys("5").move_to_element_with_offset(overlay, *_at(browser, *_ray(k, 1.0))).perform()
    before = _files(session, 0)[0][k]
    ActionChains(browser).send_keys("s").perform()
    _saved(browser)
    assert _files(session, 0)[0][k] == pytest.approx(expected, abs=1e-3)

    # undo brings the ray back, in the file too
    ActionChains(browser).key_down(Keys.CONTROL).send_keys("z").key_up(Keys.CONTROL).perform()
    _saved(browser)
    assert _files(session, 0)[0][k] == pytest.approx(before, abs=1e-4)
    drawn = _files(session, 0)

    # copy to the next frame through the poses: frame 1's file is frame 0's border carried
    ActionChains(browser).send_keys("n").perform()
    _until(browser, "return cadLabel.index === 1 && !cadLabel.loading")
    _saved(browser)
    carried = session.carry(0, *drawn)
    np.testing.assert_allclose(_files(session, 1)[0], carried["depths"], atol=1e-4)

    # another writer saves frame 1; this tab's next edit is refused, not written over it
    other = session.save(1, np.full(N, 7.0), np.full(N, OTHER), session.revision(1))
    ActionChains(browser).key_down(Keys.SHIFT).send_keys("s").key_up(Keys.SHIFT).perform()  # snap every ray
    _until(browser, "return cadLabel.state === 'conflict'")
    assert (_files(session, 1)[0] == 7.0).all() and session.revision(1) == other
    assert browser.execute_script("return localStorage.length") >= 1  # the edit is kept in the tab
    ActionChains(browser).send_keys("l").perform()  # load the other version
    _until(browser, "return !cadLabel.loading && cadLabel.state === 'saved' && cadLabel.depths[0] === 7")

    # reload the page, go back to frame 0: it shows what the files hold
    browser.refresh()
    # it opens the first unlabelled frame
    _until(browser, "return cadLabel.ready && cadLabel.index === 2 && !cadLabel.loading")
    for index in (1, 0):
        ActionChains(browser).send_keys(Keys.ARROW_LEFT).perform()
        _until(browser, f"return cadLabel.index === {index} && !cadLabel.loading && cadLabel.source === 'labels'")
    shown = np.array(browser.execute_script("return Array.from(cadLabel.depths)"))
    np.testing.assert_allclose(shown, drawn[0], atol=1e-4)
    assert "labelled 2 of 4" in browser.find_element(By.ID, "progress").text


def test_a_label_file_of_another_size_is_shown_as_an_error_and_kept(app):
    session, server, browser = app
    path = session.cad_dir / f"{session.name(3)}.data"
    path.write_bytes(np.full(32, 2.0).tobytes())
    browser.get(server.url)
    _until(browser, "return cadLabel.ready")
    browser.execute_script("cadLabel.loadFrame(3)")
    _until(browser, "return cadLabel.index === 3 && !cadLabel.loading && cadLabel.state === 'error'")
    message = browser.find_element(By.ID, "message").text
    assert "holds 32 directions, expected 96" in message
    ActionChains(browser).send_keys("s").perform()  # editing is off: no edit, so no save is scheduled
    assert browser.execute_script("return cadLabel.dirty === false && cadLabel.undo.length === 0")
    assert path.stat().st_size == 32 * 8


def test_the_legend_is_in_view_and_the_status_keeps_its_height(app):
    session, server, browser = app
    browser.get(server.url)
    _until(browser, "return cadLabel.ready && !cadLabel.loading")
    view = browser.execute_script("return window.innerHeight")
    legend = browser.execute_script("return document.querySelector('.legend').getBoundingClientRect().bottom")
    assert legend <= view, f"the legend ends at {legend} px in a {view} px view"
    heights = []
    for text in ("saved", "This frame was saved from another tab or tool since it was opened. " * 3):
        browser.execute_script("document.getElementById('status').textContent = arguments[0]", text)
        heights.append(browser.execute_script("return document.getElementById('status').offsetHeight"))
    assert heights[0] == heights[1]
    keys = browser.find_element(By.ID, "keys").get_attribute("textContent")
    assert "reload the frame" in keys and "un-label" in keys


def test_unlabel_removes_the_file_and_undo_brings_the_border_back(app):
    session, server, browser = app
    browser.get(server.url)
    _until(browser, "return cadLabel.ready")
    browser.execute_script("cadLabel.loadFrame(1)")
    _until(browser, "return cadLabel.index === 1 && !cadLabel.loading && cadLabel.source === 'labels'")
    drawn = _files(session, 1)[0]
    ActionChains(browser).send_keys("u").perform()
    _until(browser, "return cadLabel.index === 1 && !cadLabel.loading && cadLabel.source !== 'labels'")
    assert not session.labelled()[1]
    ActionChains(browser).key_down(Keys.CONTROL).send_keys("z").key_up(Keys.CONTROL).perform()
    _saved(browser)
    np.testing.assert_allclose(_files(session, 1)[0], drawn, atol=1e-4)


class _Attacker(BaseHTTPRequestHandler):
    page = b""

    def do_GET(self):  # noqa: N802
        self.send_response(200)
        self.send_header("Content-Type", "text/html")
        self.send_header("Content-Length", str(len(self.page)))
        self.end_headers()
        self.wfile.write(self.page)

    def log_message(self, *args):
        pass


def test_a_page_of_another_origin_cannot_write_through_a_refused_request(app):
    session, server, browser = app
    target = 2
    assert not session.labelled()[target]
    own = server.url.split("/")[2]
    body = json.dumps({"base": "none", "depths": [0.5] * N, "categories": [2] * N})
    smuggled = (
        f"PUT /api/frames/{target}/label HTTP/1.1\\r\\nHost: {own}\\r\\nOrigin: http://{own}\\r\\n"
        f"Content-Type: application/json\\r\\nContent-Length: {len(body)}\\r\\n\\r\\n{body}"
    )
    _Attacker.page = (
        "<!doctype html><script>window.done = false;"
        f"fetch('{server.url}api/frames/{target}/label', {{method: 'POST', mode: 'no-cors', body: `{smuggled}`}})"
        ".finally(() => { window.done = true; });</script>"
    ).encode()
    attacker = ThreadingHTTPServer(("127.0.0.1", 0), _Attacker)
    threading.Thread(target=attacker.serve_forever, daemon=True).start()
    try:
        browser.get(f"http://127.0.0.1:{attacker.server_address[1]}/")
        _until(browser, "return window.done === true")
        time.sleep(0.5)  # a smuggled request, had one got through, would be handled by now
        assert not session.labelled()[target]
    finally:
        attacker.shutdown()
        attacker.server_close()
