"""Real-browser fixtures: Debian's Chromium driven by Playwright, and a real JupyterLab.

* ``browser``: one headless Chromium for these tests, started from the Debian
  package (Playwright's own browsers are not used). Each ``page`` gets a fresh
  browser context; the profile is Playwright's own temporary directory, deleted
  when the browser closes. If Chromium cannot start, the test FAILS and says why.
* ``lab``: one JupyterLab server for these tests (``lab_server``), on
  127.0.0.1 and a free port, with a random token, every Jupyter/IPython
  directory in a temporary one, and a temporary notebook folder; each test's
  kernels are shut down after it. The server is shut down (kernels first) and
  waited for at the end; a leftover process fails the run. ``lab.open``,
  ``run_all``, ``run_cell``, ``execute``, ``value`` and ``wait_for`` drive a
  notebook in a page and read the kernel's state.
* ``shots``: a screenshot of each check, saved under ``artifacts/browser/``
  (not committed) and returned as an RGB array for the pixel checks.
* ``cpu_burners`` (on for every test here): two CPU-bound processes run beside
  the tests, as on a slow laptop or a JupyterHub node shared by many kernels, so
  a widget that starts only on an idle machine fails here. ``TMLIB_BROWSER_LOAD=0``
  turns them off (to time a test alone, not for CI).
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import psutil
import pytest

ROOT_DIR = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT_DIR / "artifacts" / "browser"

CHROMIUM_ARGS = [
    "--no-sandbox",  # CI runs as root, where Chromium's sandbox cannot start
    "--disable-gpu",  # WebGL still works: Chromium falls back to SwiftShader
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWPORT = {"width": 1280, "height": 900}


def chromium_path() -> str:
    """Debian's Chromium (``TMLIB_CHROMIUM`` overrides where it is)."""
    return os.environ.get("TMLIB_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"


# --- load: the tests run on a busy machine ---------------------------------------------

BURNERS = 2
BURN_LIMIT = 30 * 60  # s: a burner ends by itself after this, whatever becomes of pytest
# Busy until the limit, then exits; also exits when its parent (pytest) is gone.
BURN = f"""
import os, time
parent, end = os.getppid(), time.monotonic() + {BURN_LIMIT}
n = 0
while time.monotonic() < end:
    n += 1
    if n % 1_000_000 == 0 and os.getppid() != parent:
        break
"""


@pytest.fixture(scope="package", autouse=True)
def cpu_burners():
    """Two processes spinning a CPU each for as long as the browser tests run; ended
    (by their process ids) at the end, and checked gone."""
    if os.environ.get("TMLIB_BROWSER_LOAD", "1") == "0":
        yield []
        return
    started = time.monotonic()
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", BURN],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for _ in range(BURNERS)
    ]
    watched = [psutil.Process(p.pid) for p in procs]  # knows each one's start time
    yield procs
    early = [p.returncode for p in procs if p.poll() is not None]
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)
    alive = [w.pid for w in watched if w.is_running()]  # is_running: not a new process on that pid
    assert not alive, f"CPU burners still running: {alive}"
    if early and time.monotonic() - started < BURN_LIMIT:
        pytest.fail(f"a CPU burner ended early (exit {early}): the tests ran without load")


# --- the browser ---------------------------------------------------------------------


# Package scope: the browser and the lab end with the last test here. While
# Playwright's sync API runs, the main thread has a running asyncio loop, and
# later tests that call asyncio.run() would fail.
@pytest.fixture(scope="package")
def browser():
    try:
        from playwright.sync_api import Error, sync_playwright
    except ImportError:
        pytest.fail("the browser tests need Playwright: pip install -e '.[dev]'", pytrace=False)
    path = chromium_path()
    if not Path(path).is_file():
        pytest.fail(
            f"the browser tests need Debian's Chromium, not found at {path}: "
            "apt-get install chromium (or set TMLIB_CHROMIUM to its path)",
            pytrace=False,
        )
    pw = sync_playwright().start()
    chromium = error = None
    try:
        chromium = pw.chromium.launch(
            executable_path=path, args=CHROMIUM_ARGS, headless=True, timeout=60_000
        )
    except Error as e:
        error = e.message.splitlines()[0]  # the rest is Playwright's whole launch log
    if chromium is None:
        pw.stop()
        pytest.fail(
            f"Chromium ({path}) did not start: {error}. See what it says with: "
            f"{path} --headless --no-sandbox --dump-dom about:blank",
            pytrace=False,
        )
    yield chromium
    chromium.close()
    pw.stop()


class Console:
    """What a page said: console errors and uncaught exceptions, in order."""

    def __init__(self, page):
        self.errors = []
        page.on("pageerror", lambda e: self.errors.append(f"uncaught: {e}"))
        page.on("console", lambda m: m.type == "error" and self.errors.append(f"console: {m.text}"))


def new_page(browser):
    """A page in a fresh browser context (its own cookies and storage), 1280x900 CSS px
    at one device pixel each; ``page.console.errors`` collects what went wrong in it."""
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
    page = context.new_page()
    page.console = Console(page)
    return page


@pytest.fixture
def page(browser):
    page = new_page(browser)
    yield page
    page.context.close()


# --- screenshots and pixels ------------------------------------------------------------


@pytest.fixture
def shots(request):
    """``shots(page_or_locator, "label")``: save a screenshot, return it as an RGB array."""
    from PIL import Image

    module = Path(request.node.fspath).stem
    test = re.sub(r"[^\w.-]+", "_", request.node.name)
    folder = ARTIFACTS / module
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob(f"{test}--*.png"):
        old.unlink()

    def shot(target, label: str) -> np.ndarray:
        path = folder / f"{test}--{label}.png"
        target.screenshot(path=str(path))
        return np.asarray(Image.open(path).convert("RGB"))

    return shot


def changed(a: np.ndarray, b: np.ndarray, threshold: int = 30) -> np.ndarray:
    """Where two screenshots of the same size differ (a boolean mask): any channel
    by more than ``threshold`` of 255, more than anti-aliasing moves a pixel."""
    if a.shape != b.shape:
        raise ValueError(f"screenshots of different sizes: {a.shape} and {b.shape}")
    return (np.abs(a.astype(int) - b.astype(int)) > threshold).any(axis=2)


def not_background(image: np.ndarray, threshold: int = 30) -> np.ndarray:
    """Pixels unlike meshcat's background, a vertical gradient: in each row, the
    pixels far from that row's median colour (the scene covers less than half a row
    here, and the background is the same across a row)."""
    median = np.median(image, axis=1, keepdims=True)
    return (np.abs(image.astype(int) - median) > threshold).any(axis=2)


# --- the meshcat viewer in a page ----------------------------------------------------


def drag(page, canvas, points, size):
    """Draw with the mouse on ``canvas`` through ``points``, pixels of a canvas of
    ``size`` (width, height) however large the page shows it; one small mouse step
    between points, as a hand moves."""
    box = canvas.bounding_box()
    sx, sy = box["width"] / size[0], box["height"] / size[1]
    at = [(box["x"] + x * sx, box["y"] + y * sy) for x, y in points]
    page.mouse.move(*at[0])
    page.mouse.down()
    for x, y in at[1:]:
        page.mouse.move(x, y, steps=2)
    page.mouse.up()


def wait_for_webgl(page, locator, timeout=30_000):
    """Wait for the (first) WebGL canvas under ``locator``, sized and drawing; return it.

    Canvases marked ``data-tm`` (the widgets' 2D ones, as the sketch pad) are not it."""
    canvas = locator.locator("canvas:not([data-tm])").first
    canvas.wait_for(state="attached", timeout=timeout)
    canvas.scroll_into_view_if_needed()
    page.wait_for_function(
        """(c) => {
          const gl = c.getContext("webgl2") || c.getContext("webgl");
          return gl !== null && c.width > 0 && c.height > 0;
        }""",
        arg=canvas.element_handle(),
        timeout=timeout,
    )
    page.wait_for_timeout(300)  # a few animation frames
    return canvas


def write_notebook(path: Path, cells, hide_sources: bool = False) -> None:
    """Write at ``path`` a notebook of code cells with sources ``cells``, not yet run,
    for the ``python3`` kernel; ``hide_sources`` collapses each cell's code, as a course
    page shows only its widgets (Tab then goes from widget to widget, not into an editor)."""
    hidden = {"jupyter": {"source_hidden": True}} if hide_sources else {}
    cell = {"cell_type": "code", "execution_count": None, "metadata": hidden, "outputs": []}
    kernel = {"display_name": "Python 3", "language": "python", "name": "python3"}
    path.write_text(
        json.dumps(
            {
                "cells": [{**cell, "id": f"c{k}", "source": s} for k, s in enumerate(cells)],
                "metadata": {"kernelspec": kernel},
                "nbformat": 4,
                "nbformat_minor": 5,
            }
        )
    )


def wait_for_names(page) -> None:
    """Wait until the widgets' buttons have their accessible names (given in the browser)."""
    page.wait_for_function(
        """() => {
          const all = [...document.querySelectorAll('[data-tm="a11y"]')];
          return all.length > 0 && all.every((n) => Number(n.dataset.named) > 0);
        }"""
    )


# --- JupyterLab --------------------------------------------------------------------


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Lab:
    """A running JupyterLab: ``url``, ``token``, ``root`` (its notebook folder)."""

    def __init__(self, url, token, root, proc, log):
        self.url, self.token, self.root, self.proc, self.log = url, token, root, proc, log

    def api(self, method, path, body=None, timeout=10):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(
            self.url + path,
            data=data,
            method=method,
            headers={"Authorization": f"token {self.token}", "Content-Type": "application/json"},
        )
        with urllib.request.urlopen(req, timeout=timeout) as r:
            text = r.read()
        return json.loads(text) if text else None

    def shutdown_kernels(self) -> None:
        """End every session and kernel (the next test starts afresh)."""
        for session in self.api("GET", "api/sessions"):
            self.api("DELETE", f"api/sessions/{session['id']}")
        for kernel in self.api("GET", "api/kernels"):
            self.api("DELETE", f"api/kernels/{kernel['id']}")

    def log_tail(self, n=40) -> str:
        return "\n".join(self.log.read_text(errors="replace").splitlines()[-n:])

    # --- a notebook in a page -----------------------------------------------------------

    def open(self, page, name, timeout=60_000):
        """Open notebook ``name`` (in ``root``) in ``page`` and wait for its kernel."""
        if not (self.root / name).is_file():
            raise FileNotFoundError(f"no notebook {name} in {self.root}")
        page.goto(f"{self.url}lab/tree/{name}?reset&token={self.token}")
        page.wait_for_function(
            """(name) => {
              const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;
              const kernel = w && w.context && w.context.path === name &&
                w.sessionContext.session && w.sessionContext.session.kernel;
              return kernel && kernel.connectionStatus === "connected" &&
                kernel.status === "idle";
            }""",
            arg=name,
            timeout=timeout,
        )

    def run_all(self, page, timeout=120_000):
        """Run every cell (Run > Run All Cells); wait for them; return the error outputs.

        Fails if a widget did not start in the browser: anywidget gives a widget's
        model 2 s to load its JavaScript, and a model that misses it drops every
        later update from the kernel (a sketch pad that never shows the kernel's
        strokes, a 3D view that never moves) with no sign on the page."""
        self.start_run_all(page)
        return self.finish_run_all(page, timeout)

    def start_run_all(self, page):
        """Run > Run All Cells, without waiting for the cells (``finish_run_all`` does)."""
        page.evaluate(
            """() => {
              window.tmRunAllDone = false;
              window.jupyterapp.commands.execute("notebook:run-all-cells")
                .finally(() => { window.tmRunAllDone = true; });
            }"""
        )

    def finish_run_all(self, page, timeout=120_000):
        """Wait for the cells ``start_run_all`` queued; return the error outputs (as
        ``run_all``)."""
        page.wait_for_function(
            """() => {
              if (window.tmRunAllDone === false) return false;
              const w = window.jupyterapp.shell.currentWidget;
              const cells = w.content.model.cells;
              for (let i = 0; i < cells.length; i++) {
                const c = cells.get(i);
                if (c.type === "code" && c.sharedModel.source.trim() && !c.executionCount)
                  return false;
              }
              return w.sessionContext.session.kernel.status === "idle";
            }""",
            timeout=timeout,
            polling=250,
        )
        late = [e for e in page.console.errors if "[anywidget]" in e]
        if late:
            pytest.fail(f"a widget did not start in the browser (too busy?): {late}", pytrace=False)
        return page.evaluate(
            """() => {
              const cells = window.jupyterapp.shell.currentWidget.content.model.cells;
              const errors = [];
              for (let i = 0; i < cells.length; i++) {
                const c = cells.get(i);
                if (c.type !== "code") continue;
                for (let k = 0; k < c.outputs.length; k++) {
                  const o = c.outputs.get(k);
                  if (o.type === "error") {
                    const j = o.toJSON();
                    errors.push(`cell ${i}: ${j.ename}: ${j.evalue}`);
                  }
                }
              }
              return errors;
            }"""
        )

    def run_cell(self, page, source, timeout=60_000):
        """Add a cell at the notebook's end, run it, wait for it; return a locator of
        its outputs. A Python exception fails the test with its message."""
        result = page.evaluate(
            """async (source) => {
              const app = window.jupyterapp, nb = app.shell.currentWidget.content;
              nb.activeCellIndex = nb.widgets.length - 1;
              await app.commands.execute("notebook:insert-cell-below");
              const cell = nb.activeCell;
              cell.model.sharedModel.setSource(source);
              await app.commands.execute("notebook:run-cell");
              const errors = [];
              for (let k = 0; k < cell.model.outputs.length; k++) {
                const o = cell.model.outputs.get(k).toJSON();
                if (o.output_type === "error") errors.push(o.ename + ": " + o.evalue);
              }
              return { index: nb.widgets.indexOf(cell), errors };
            }""",
            source,
        )
        if result["errors"]:
            pytest.fail(f"the cell raised {result['errors']}:\n{source}", pytrace=False)
        cell = page.locator(".jp-Notebook .jp-Cell").nth(result["index"])
        return cell.locator(".jp-OutputArea")

    def value(self, page, expression: str):
        """The value of a Python ``expression`` in the open notebook's kernel, through JSON."""
        code = f"import json as _json\nprint(_json.dumps({expression}))"
        return json.loads(self.execute(page, code))

    def wait_for(self, page, expression: str, timeout: float = 30.0):
        """Poll the kernel until ``expression`` is true; return its value (fails at timeout)."""
        end = time.monotonic() + timeout
        while True:
            value = self.value(page, expression)
            if value:
                return value
            if time.monotonic() > end:
                pytest.fail(f"after {timeout} s, still false in the kernel: {expression}")
            page.wait_for_timeout(200)

    def execute(self, page, code, timeout=30_000) -> str:
        """Run ``code`` in the open notebook's kernel (not as a cell); return its stdout.

        A Python exception fails the test with its message."""
        result = page.evaluate(
            """async ([code, timeout]) => {
              const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
              const future = kernel.requestExecute({ code, store_history: false });
              let out = "", error = null;
              future.onIOPub = (msg) => {
                const t = msg.header.msg_type;
                if (t === "stream") out += msg.content.text;
                if (t === "error") error = msg.content.ename + ": " + msg.content.evalue;
              };
              const late = new Promise((_, no) =>
                setTimeout(() => no(new Error("no reply in " + timeout + " ms")), timeout));
              await Promise.race([future.done, late]);
              return { out, error };
            }""",
            [code, timeout],
        )
        if result["error"]:
            pytest.fail(f"the kernel raised {result['error']} running:\n{code}", pytrace=False)
        return result["out"]


def _lab_env(tmp: Path) -> dict:
    env = dict(os.environ)
    for var, sub in [
        ("JUPYTER_CONFIG_DIR", "config"),
        ("JUPYTER_DATA_DIR", "data"),
        ("JUPYTER_RUNTIME_DIR", "runtime"),
        ("IPYTHONDIR", "ipython"),
        ("JUPYTERLAB_SETTINGS_DIR", "settings"),
        ("JUPYTERLAB_WORKSPACES_DIR", "workspaces"),
    ]:
        (tmp / sub).mkdir()
        env[var] = str(tmp / sub)
    env["HOME"] = str(tmp / "home")
    (tmp / "home").mkdir()
    # The kernels import this checkout's tmlib, installed or not.
    env["PYTHONPATH"] = os.pathsep.join(p for p in [str(ROOT_DIR), env.get("PYTHONPATH")] if p)
    env["JUPYTER_PLATFORM_DIRS"] = "1"
    env.pop("JUPYTER_PATH", None)
    env.pop("JUPYTER_CONFIG_PATH", None)
    return env


def _lab_config(tmp: Path) -> None:
    # No announcements or update checks (no network; no toast over the notebook).
    config = {
        "LabApp": {
            "expose_app_in_browser": True,  # window.jupyterapp, to run commands
            "news_url": None,
            "check_for_updates_class": "jupyterlab.NeverCheckForUpdate",
            "extension_manager": "readonly",
        }
    }
    (tmp / "config" / "jupyter_server_config.json").write_text(json.dumps(config))
    notification = tmp / "settings" / "@jupyterlab" / "apputils-extension"
    notification.mkdir(parents=True)
    (notification / "notification.jupyterlab-settings").write_text(
        json.dumps({"fetchNews": "false", "checkForUpdates": False})
    )


@pytest.fixture
def lab(lab_server):
    """The JupyterLab server; each test's kernels are shut down after it."""
    yield lab_server
    lab_server.shutdown_kernels()


@pytest.fixture(scope="package")
def lab_server(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("jupyterlab")
    env = _lab_env(tmp)
    _lab_config(tmp)
    root = tmp / "notebooks"
    root.mkdir()
    port, token = free_port(), secrets.token_hex(16)
    log = tmp / "lab.log"
    args = [
        sys.executable,
        "-m",
        "jupyter",
        "lab",
        "--no-browser",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        f"--IdentityProvider.token={token}",
        f"--ServerApp.root_dir={root}",
        "--ServerApp.open_browser=False",
    ]
    if os.geteuid() == 0:
        args.append("--ServerApp.allow_root=True")  # CI's containers run as root
    with open(log, "wb") as out:
        proc = subprocess.Popen(
            args, cwd=root, env=env, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL
        )
    server = Lab(f"http://127.0.0.1:{port}/", token, root, proc, log)
    try:
        # Its first start reads every extension: minutes on a loaded 2-core machine.
        _wait_for_status(server, timeout=240)
    except BaseException:
        _stop(server)
        raise
    yield server
    leftovers = _stop(server)
    assert not leftovers, f"JupyterLab left processes running: {leftovers}"


def _wait_for_status(server: Lab, timeout: float) -> None:
    end = time.monotonic() + timeout
    while True:
        if server.proc.poll() is not None:
            pytest.fail(
                f"JupyterLab exited with code {server.proc.returncode}:\n{server.log_tail()}",
                pytrace=False,
            )
        try:
            server.api("GET", "api/status", timeout=2)
            return
        except (urllib.error.URLError, ConnectionError, TimeoutError):
            if time.monotonic() > end:
                pytest.fail(
                    f"JupyterLab did not answer in {timeout} s:\n{server.log_tail()}",
                    pytrace=False,
                )
            time.sleep(0.25)


def _stop(server: Lab) -> list[str]:
    """Shut JupyterLab down, kernels first; return what had to be killed."""
    try:
        family = psutil.Process(server.proc.pid).children(recursive=True)
    except psutil.NoSuchProcess:
        family = []
    if server.proc.poll() is None:
        try:
            server.api("POST", "api/shutdown", timeout=10)  # shuts its kernels down too
        except (urllib.error.URLError, ConnectionError, TimeoutError):
            server.proc.terminate()
        try:
            server.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.proc.kill()
            server.proc.wait(timeout=10)
    _, alive = psutil.wait_procs(family, timeout=10)
    killed = []
    for p in alive:
        try:
            killed.append(f"{p.pid} {' '.join(p.cmdline())}")
            p.kill()
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(alive, timeout=5)
    return killed


@pytest.fixture(scope="session")
def tools():
    """The helpers above, for the test modules (which cannot import a conftest)."""
    from types import SimpleNamespace

    return SimpleNamespace(
        changed=changed,
        not_background=not_background,
        wait_for_webgl=wait_for_webgl,
        drag=drag,
        new_page=new_page,
        write_notebook=write_notebook,
        wait_for_names=wait_for_names,
    )


# --- accessibility: axe-core in the page -------------------------------------------------

SERIOUS = ("serious", "critical")


@pytest.fixture(scope="session")
def axe():
    """``axe(page, include=[...], exclude=[...])``: run axe-core (the copy inside
    axe-playwright-python, nothing downloaded) on the page, or only within the CSS
    selectors ``include`` and outside ``exclude``; returns the violations of impact
    serious or critical, each as ``{"id", "impact", "help", "targets"}``."""
    try:
        from axe_playwright_python.sync_playwright import Axe
    except ImportError:
        pytest.fail("the accessibility tests need axe-core: pip install -e '.[dev]'", pytrace=False)
    script = Axe().axe_script

    def run(page, include=None, exclude=None):
        page.evaluate(script)
        context = None
        if include or exclude:
            context = {"include": [[s] for s in include or ["html"]]}
            context["exclude"] = [[s] for s in exclude or []]
        results = page.evaluate(
            "([context]) => axe.run(context || document, {resultTypes: ['violations']})",
            [context],
        )
        return [
            {
                "id": v["id"],
                "impact": v["impact"],
                "help": v["help"],
                "targets": [n["target"] for n in v["nodes"]][:5],
            }
            for v in results["violations"]
            if v["impact"] in SERIOUS
        ]

    return run
