"""Drive JupyterLab in headless Chromium the way a student uses the notebooks.

:class:`LabServer` starts JupyterLab from the running Python environment on 127.0.0.1 (a
free port, a private token, private settings/workspace/runtime folders, autosave off) over
a folder of notebook *copies*; :func:`check_notebook` opens one notebook, runs all cells,
waits for a really idle kernel and then moves every slider and dropdown of every
top-level widget, recording whether its figure or table changed, and collects console
errors, widget error texts and tracebacks.  The kernel is shut down through the server's
REST API afterwards.  The result is a :class:`NotebookReport`; ``report.failures`` lists
everything a student would call broken.

Known traps (each handled below, see the comments): the Run All command id is
``runmenu:run-all``; the kernel indicator reads "idle" before a kernel exists, so the
kernel state comes from the server API (``execution_state`` and ``last_activity``); a
top-level widget output is a ``.jp-OutputArea-output`` with a direct ``.jupyter-widgets``
child; ``ArrowRight`` on a ``.noUi-handle`` moves a slider one step.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.parse
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")
REPO = Path(__file__).resolve().parents[2]

REPORTS: list = []  # NotebookReports, printed as a table at the end of the run


def save_reports() -> None:
    """Write :data:`REPORTS` (rows, failures, every control's moves) to the JSON file named
    by ``AGBOT_BROWSER_REPORT``, if set; called after each notebook and at the end."""
    out = os.environ.get("AGBOT_BROWSER_REPORT")
    if not out:
        return
    rows = [
        {**r.row(), "failures": r.failures, "controls_detail": [vars(c) for c in r.controls]}
        for r in REPORTS
    ]
    Path(out).write_text(json.dumps(rows, indent=1, default=str))


def chosen_notebooks() -> list[Path]:
    """The lesson notebooks to test: all, or those whose names start with one of the
    comma-separated prefixes in ``AGBOT_BROWSER_NOTEBOOKS``."""
    every = sorted((REPO / "notebooks").glob("*.ipynb"))
    wanted = [
        w.strip() for w in os.environ.get("AGBOT_BROWSER_NOTEBOOKS", "").split(",") if w.strip()
    ]
    if not wanted:
        return every
    chosen = [p for p in every if any(p.name.startswith(w) for w in wanted)]
    missing = [w for w in wanted if not any(p.name.startswith(w) for p in every)]
    if missing:
        raise ValueError(f"AGBOT_BROWSER_NOTEBOOKS: no notebook starts with {missing}")
    return chosen


# JupyterLab user settings written into the private settings folder: nothing saves the
# notebooks, nothing reaches the network, every cell is attached to the DOM.
LAB_SETTINGS = {
    "@jupyterlab/docmanager-extension/plugin": {"autosave": False},
    "@jupyterlab/apputils-extension/notification": {
        "fetchNews": "false",
        "checkForUpdates": False,
    },
    "@jupyterlab/extensionmanager-extension/plugin": {"enabled": False},
    "@jupyterlab/notebook-extension/tracker": {"windowingMode": "none"},
}

# Browser console messages that say nothing about the notebooks (JupyterLab itself).
BENIGN_CONSOLE = (
    "favicon",
    # the private settings folder has no saved workspace yet
    "/lab/api/workspaces",
)

WIDGET_ERROR_TEXTS = ("Error displaying widget", "Error rendering", "model not found")


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LabServer:
    """JupyterLab over ``root`` on 127.0.0.1 with private settings; a context manager.

    Parameters
    ----------
    root : Path
        Folder served (the notebook copies); private settings, workspaces, config and
        runtime folders are created in ``root / ".lab"``.
    env : dict, default=None
        Extra environment for the server and its kernels (e.g. ``AGBOT_STATIC_WIDGETS=0``).
    python : str, default=sys.executable
        The Python environment that runs JupyterLab and (through the ``python3`` kernel
        spec, resolved to this interpreter) the kernels.
    """

    def __init__(self, root: Path, env: dict | None = None, python: str = sys.executable):
        self.root, self.extra_env, self.python = Path(root), dict(env or {}), python
        self.port = free_port()
        self.token = secrets.token_hex(16)
        self.base = f"http://127.0.0.1:{self.port}"
        self.process: subprocess.Popen | None = None
        self.log_path = self.root / ".lab" / "server.log"

    # -- lifecycle -------------------------------------------------------------------
    def __enter__(self) -> LabServer:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self, timeout: float = 90.0) -> None:
        private = self.root / ".lab"
        settings = private / "settings"
        for plugin, values in LAB_SETTINGS.items():
            path = settings / f"{plugin.replace(':', '/')}.jupyterlab-settings"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(values))
        for sub in ("workspaces", "config", "data", "runtime"):
            (private / sub).mkdir(parents=True, exist_ok=True)
        env = dict(os.environ)
        env.update(
            JUPYTER_CONFIG_DIR=str(private / "config"),
            JUPYTER_DATA_DIR=str(private / "data"),
            JUPYTER_RUNTIME_DIR=str(private / "runtime"),
            JUPYTER_PLATFORM_DIRS="1",
            PYDEVD_DISABLE_FILE_VALIDATION="1",
        )
        env.update(self.extra_env)
        cmd = [
            self.python, "-m", "jupyterlab", "--no-browser",
            "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={self.port}",
            "--ServerApp.port_retries=0", f"--ServerApp.root_dir={self.root}",
            f"--IdentityProvider.token={self.token}",
            f"--LabApp.user_settings_dir={settings}",
            f"--LabApp.workspaces_dir={private / 'workspaces'}",
            "--LabApp.expose_app_in_browser=True",
            "--LabApp.news_url=",
            "--ServerApp.terminals_enabled=False",
        ]  # fmt: skip
        if os.geteuid() == 0:  # CI and containers run as root
            cmd.append("--allow-root")
        self._log = open(self.log_path, "w")  # noqa: SIM115 (closed in stop)
        self.process = subprocess.Popen(
            cmd, env=env, stdout=self._log, stderr=subprocess.STDOUT, cwd=self.root
        )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(
                    f"JupyterLab exited at start; see {self.log_path}:\n"
                    + self.log_path.read_text()[-2000:]
                )
            try:
                self.api("GET", "/api/status")
                return
            except (OSError, urllib.error.URLError):
                time.sleep(0.3)
        self.stop()
        raise RuntimeError(f"JupyterLab did not answer within {timeout:.0f} s; see {self.log_path}")

    def stop(self) -> None:
        if self.process is None:
            return
        try:
            self.api("POST", "/api/shutdown")
            self.process.wait(timeout=20)
        except (OSError, urllib.error.URLError, subprocess.TimeoutExpired):
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process = None
        self._log.close()

    # -- REST API ----------------------------------------------------------------------
    def api(self, method: str, path: str, body: dict | None = None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(
            self.base + path, data=data, method=method,
            headers={"Authorization": f"token {self.token}", "Content-Type": "application/json"},
        )  # fmt: skip
        with urllib.request.urlopen(req, timeout=30) as r:
            text = r.read()
        return json.loads(text) if text else None

    def session_for(self, path: str) -> dict | None:
        """The server's session (with its kernel) of the notebook at ``path``, or None."""
        for s in self.api("GET", "/api/sessions"):
            if s.get("path") == path and s.get("kernel"):
                return s
        return None

    def kernel_state(self, kernel_id: str) -> tuple[str, str]:
        """``(execution_state, last_activity)`` as the server saw the kernel's messages."""
        k = self.api("GET", f"/api/kernels/{kernel_id}")
        return k["execution_state"], k["last_activity"]

    def shutdown_session(self, session: dict) -> None:
        """Delete the session; the server shuts its kernel down."""
        try:
            self.api("DELETE", f"/api/sessions/{session['id']}")
        except urllib.error.HTTPError as error:
            if error.code != 404:
                raise

    def url(self, path: str) -> str:
        return f"{self.base}/lab/tree/{urllib.parse.quote(path)}?reset&token={self.token}"


def copy_notebooks(paths, folder: Path) -> list[str]:
    """Copy notebooks into ``folder`` (the originals are never opened); their new names."""
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for p in paths:
        shutil.copy2(p, folder / Path(p).name)
        names.append(Path(p).name)
    return names


def launch_chromium(playwright, executable: Path = CHROMIUM):
    """Headless system Chromium (Playwright never downloads a browser here)."""
    args = ["--no-sandbox"] if os.geteuid() == 0 else []  # Chromium refuses root otherwise
    args += ["--disable-gpu", "--disable-dev-shm-usage"]
    return playwright.chromium.launch(executable_path=str(executable), headless=True, args=args)


# ---------------------------------------------------------------------------------------
@dataclass
class ControlResult:
    """One slider or dropdown: how it was moved and whether its output changed."""

    widget: int  # index of the top-level widget in the notebook
    cell: int  # code cell index (0-based among all cells)
    kind: str  # "slider" | "dropdown"
    label: str
    default: str
    changed: bool = False
    moves: list = field(default_factory=list)  # (move, new value, changed?)
    restored: bool = True
    errors: list = field(default_factory=list)
    seconds: float = 0.0  # slowest redraw observed


@dataclass
class NotebookReport:
    """Everything :func:`check_notebook` saw in one notebook."""

    name: str
    run_seconds: float = 0.0
    total_seconds: float = 0.0
    cell_errors: list = field(default_factory=list)
    unexecuted_cells: list = field(default_factory=list)
    console_errors: list = field(default_factory=list)
    widget_errors: list = field(default_factory=list)
    duplicate_widgets: list = field(default_factory=list)
    widgets: int = 0
    widgets_without_output: list = field(default_factory=list)
    controls: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    @property
    def failures(self) -> list[str]:
        out = [f"cell {c}: {e}" for c, e in self.cell_errors]
        out += [f"cell {c} was not executed" for c in self.unexecuted_cells]
        out += [f"console error: {m}" for m in self.console_errors]
        out += [f"widget error: {m}" for m in self.widget_errors]
        out += [f"widget shown twice: {m}" for m in self.duplicate_widgets]
        out += [
            f"widget {w} (cell {c}) has controls but no output"
            for w, c in self.widgets_without_output
        ]
        for r in self.controls:
            for e in r.errors:
                out.append(f"{r.kind} {r.label!r} (cell {r.cell}): {e}")
            if not r.changed and not any("no output" in e for e in r.errors):
                out.append(
                    f"{r.kind} {r.label!r} (cell {r.cell}) changes nothing "
                    f"(tried {', '.join(m for m, *_ in r.moves) or 'no move'})"
                )
        return out

    def row(self) -> dict:
        return {
            "notebook": self.name,
            "widgets": self.widgets,
            "controls": len(self.controls),
            "changed": sum(r.changed for r in self.controls),
            "console errors": len(self.console_errors),
            "widget errors": len(self.widget_errors),
            "cell errors": len(self.cell_errors),
            "run all (s)": round(self.run_seconds, 1),
            "total (s)": round(self.total_seconds, 1),
            "slowest redraw (s)": round(max((r.seconds for r in self.controls), default=0), 2),
        }


# JavaScript run in the page -------------------------------------------------------------
_JS_TOP_WIDGETS = """
() => {
  // top-level widget outputs: an output area child with a direct .jupyter-widgets child,
  // not nested inside an ipywidgets Output widget
  const areas = [...document.querySelectorAll('.jp-Notebook .jp-OutputArea-output')]
    .filter(el => el.querySelector(':scope > .jupyter-widgets')
                  && !el.parentElement.closest('.widget-output'));
  const cells = [...document.querySelectorAll('.jp-Notebook .jp-Cell')];
  return areas.map((el, i) => {
    el.setAttribute('data-agbot-widget', String(i));
    return cells.indexOf(el.closest('.jp-Cell'));
  });
}
"""

_JS_SNAPSHOT = """
(i) => {
  // what a student sees change: images and text of the widget's Output areas
  const area = document.querySelector(`[data-agbot-widget="${i}"]`);
  if (!area) return null;
  const outs = [...area.querySelectorAll('.widget-output')];
  const parts = [];
  let content = 0, errors = [];
  for (const o of outs) {
    for (const img of o.querySelectorAll('img')) { parts.push(img.src); content++; }
    for (const svg of o.querySelectorAll('svg')) { parts.push(svg.outerHTML); content++; }
    const text = o.innerText || '';
    if (text.trim()) { parts.push(text); content++; }
    for (const e of o.querySelectorAll('[data-mime-type="application/vnd.jupyter.stderr"]')) {
      const t = e.innerText || '';
      if (/Traceback|Error/.test(t)) errors.push(t.trim().split('\\n').slice(-3).join(' | '));
    }
  }
  return {outputs: outs.length, content, key: parts.join('\\u0001'), errors};
}
"""

_JS_CONTROLS = """
(i) => {
  const area = document.querySelector(`[data-agbot-widget="${i}"]`);
  const label = el => (el.querySelector('.widget-label')?.innerText || '').trim();
  const sliders = [...area.querySelectorAll('.widget-slider')]
    .filter(s => s.querySelector('.noUi-handle')).map((s, k) => {
      s.setAttribute('data-agbot-control', `${i}-s${k}`);
      const h = s.querySelector('.noUi-handle');
      return {id: `${i}-s${k}`, kind: 'slider', label: label(s),
              value: h.getAttribute('aria-valuenow'),
              readout: (s.querySelector('.widget-readout')?.innerText || '').trim(),
              disabled: s.querySelector('.noUi-target')?.hasAttribute('disabled') || false};
    });
  const drops = [...area.querySelectorAll('.widget-dropdown')]
    .filter(d => d.querySelector('select')).map((d, k) => {
      d.setAttribute('data-agbot-control', `${i}-d${k}`);
      const s = d.querySelector('select');
      return {id: `${i}-d${k}`, kind: 'dropdown', label: label(d), value: s.value,
              readout: s.options[s.selectedIndex]?.text || '',
              options: [...s.options].map(o => o.value), disabled: s.disabled};
    });
  return [...sliders, ...drops];
}
"""

_JS_NOTEBOOK_STATE = """
() => {
  // the notebook model (window.jupyterapp: --LabApp.expose_app_in_browser)
  const w = window.jupyterapp?.shell?.currentWidget;
  if (!w?.content?.model) return null;
  const cells = [];
  const model = w.content.model;
  for (let k = 0; k < model.cells.length; k++) {
    const c = model.cells.get(k);
    if (c.type !== 'code') { cells.push(null); continue; }
    cells.push({count: c.executionCount, state: c.executionState ?? null,
                source: c.sharedModel.getSource().trim().length,
                outputs: c.outputs.toJSON()});
  }
  const busy = [...document.querySelectorAll('.jp-Notebook .jp-InputArea-prompt')]
    .some(p => p.innerText.includes('*'));
  return {cells, busy};
}
"""


def _widget_error_texts(page) -> list[str]:
    texts = page.evaluate(
        """(needles) => [...document.querySelectorAll('.jp-Notebook .jp-OutputArea-output')]
             .map(e => e.innerText || '').filter(t => needles.some(n => t.includes(n)))
             .map(t => t.trim().slice(0, 200))""",
        list(WIDGET_ERROR_TEXTS),
    )
    return sorted(set(texts))


class _Kernel:
    """Waits on the kernel through the server API (the page's indicator is not trusted)."""

    def __init__(self, server: LabServer, kernel_id: str):
        self.server, self.id = server, kernel_id

    def state(self):
        return self.server.kernel_state(self.id)

    def wait_idle(
        self,
        since: str | None = None,
        quiet: float = 0.6,
        timeout: float = 120.0,
        activity_grace: float = 5.0,
    ) -> bool:
        """Idle, with no new kernel message for ``quiet`` seconds (and, when ``since`` is a
        previous ``last_activity``, after at least one message newer than it, or after
        ``activity_grace`` seconds without one)."""
        t0 = time.monotonic()
        seen_activity = since is None
        last, stable_since = None, time.monotonic()
        while time.monotonic() - t0 < timeout:
            state, activity = self.state()
            if activity != last:
                last, stable_since = activity, time.monotonic()
            if since is not None and activity != since:
                seen_activity = True
            if not seen_activity and time.monotonic() - t0 > activity_grace:
                seen_activity = True
            if state == "idle" and seen_activity and time.monotonic() - stable_since >= quiet:
                return True
            time.sleep(0.1)
        return False


def _settle_snapshot(page, widget: int, quiet: float = 0.4, timeout: float = 30.0):
    """The widget's snapshot once it stopped changing for ``quiet`` seconds."""
    t0 = time.monotonic()
    snap = page.evaluate(_JS_SNAPSHOT, widget)
    since = time.monotonic()
    while time.monotonic() - t0 < timeout:
        time.sleep(0.15)
        now = page.evaluate(_JS_SNAPSHOT, widget)
        if now != snap:
            snap, since = now, time.monotonic()
        elif time.monotonic() - since >= quiet:
            break
    return snap


def _control_value(page, cid: str, kind: str) -> str:
    """The control's value as the student reads it: a slider's readout (its
    ``aria-valuenow`` is rounded to one decimal, so 0.10 and 0.15 look alike there),
    a dropdown's selected option."""
    if kind == "slider":
        slider = page.locator(f'[data-agbot-control="{cid}"]').first
        readout = slider.locator(".widget-readout").first
        text = readout.inner_text().strip() if readout.count() else ""
        return text or slider.locator(".noUi-handle").first.get_attribute("aria-valuenow")
    return page.locator(f'[data-agbot-control="{cid}"] select').first.input_value()


def _slider_key(page, cid: str, key: str) -> None:
    handle = page.locator(f'[data-agbot-control="{cid}"] .noUi-handle').first
    handle.scroll_into_view_if_needed()
    handle.focus()
    handle.press(key)


def _slider_set_readout(page, cid: str, text: str) -> None:
    """Type a value into the slider's editable readout (ipywidgets parses it on Enter).

    The readout shows a negative value with the typographic minus (U+2212), which its own
    parser does not read back: the ASCII hyphen is typed instead.
    """
    readout = page.locator(f'[data-agbot-control="{cid}"] .widget-readout').first
    readout.scroll_into_view_if_needed()
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(text.replace("\u2212", "-"))
    page.keyboard.press("Enter")


def _apply(page, kernel: _Kernel, control: dict, move, widget: int):
    """Do one move, wait for the kernel and the page; (new value, snapshot, seconds)."""
    cid, kind = control["id"], control["kind"]
    before_value = _control_value(page, cid, kind)
    _, since = kernel.state()
    t0 = time.monotonic()
    if kind == "slider":
        if move.startswith("readout:"):
            _slider_set_readout(page, cid, move.split(":", 1)[1])
        else:
            _slider_key(page, cid, move)
    else:
        page.locator(f'[data-agbot-control="{cid}"] select').first.select_option(move)
    value = _control_value(page, cid, kind)
    if value == before_value:  # at the end of the range: nothing was sent
        return value, None, 0.0
    kernel.wait_idle(since=since)
    snap = _settle_snapshot(page, widget)
    return value, snap, time.monotonic() - t0


def _exercise(page, kernel: _Kernel, control: dict, widget: int, cell: int) -> ControlResult:
    r = ControlResult(
        widget, cell, control["kind"], control["label"] or control["id"], control["readout"]
    )
    if control["disabled"]:
        r.errors.append("disabled")
        return r
    base = _settle_snapshot(page, widget)
    if base is None or base["outputs"] == 0 or base["content"] == 0:
        r.errors.append("no output to change (no figure, table or text under the control)")
    default = _control_value(page, control["id"], control["kind"])
    if control["kind"] == "slider":
        tries = ["ArrowRight", "ArrowLeft", "ArrowLeft", "End", "Home"]
    else:
        tries = [o for o in control["options"] if o != default]
    for move in tries:
        value, snap, seconds = _apply(page, kernel, control, move, widget)
        if snap is None:
            r.moves.append((move, value, None))
            continue
        r.seconds = max(r.seconds, seconds)
        changed = base is not None and snap["key"] != base["key"]
        r.moves.append((move, value, changed))
        for e in snap["errors"]:
            msg = f"exception in the redraw at {value}: {e}"
            if msg not in r.errors:
                r.errors.append(msg)
        if changed or snap["errors"]:
            r.changed = r.changed or changed
            break
    # restore the default (between controls every other control sits at its default)
    if _control_value(page, control["id"], control["kind"]) != default:
        if control["kind"] == "slider":
            _apply(page, kernel, control, f"readout:{control['readout']}", widget)
        else:
            _apply(page, kernel, control, default, widget)
        r.restored = _control_value(page, control["id"], control["kind"]) == default
        if not r.restored:
            r.errors.append(f"could not be restored to {control['readout']}")
    return r


def check_notebook(
    page, server: LabServer, name: str, run_timeout: float = 1800.0, console: list | None = None
) -> NotebookReport:
    """Open ``name`` (a path under the server's root), run all, exercise every control.

    ``console`` is the list a ``page.on("console")``/``"pageerror"`` handler appends to;
    it is emptied first and read at the end.
    """
    report = NotebookReport(name)
    console = console if console is not None else []
    console.clear()
    t0 = time.monotonic()
    page.goto(server.url(name))
    page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=60_000)
    # the kernel indicator says "idle" before a kernel exists: ask the server instead
    session = None
    deadline = time.monotonic() + 120
    while session is None and time.monotonic() < deadline:
        session = server.session_for(name)
        if session is None:
            time.sleep(0.3)
    if session is None:
        raise RuntimeError(f"{name}: no kernel session appeared within 120 s")
    kernel = _Kernel(server, session["kernel"]["id"])
    try:
        kernel.wait_idle(timeout=120)
        page.wait_for_function(
            "() => window.jupyterapp?.commands?.hasCommand('runmenu:run-all')", timeout=60_000
        )
        _, since = kernel.state()
        t_run = time.monotonic()
        page.evaluate("() => window.jupyterapp.commands.execute('runmenu:run-all')")
        _wait_run_all(page, kernel, since, run_timeout, name)
        report.run_seconds = time.monotonic() - t_run
        state = page.evaluate(_JS_NOTEBOOK_STATE)
        _read_cells(report, state)
        cells = page.evaluate(_JS_TOP_WIDGETS)
        report.widgets = len(cells)
        for w, cell in enumerate(cells):
            controls = page.evaluate(_JS_CONTROLS, w)
            snap = _settle_snapshot(page, w)
            if controls and (snap is None or snap["outputs"] == 0):
                report.widgets_without_output.append((w, cell))
            for control in controls:
                report.controls.append(_exercise(page, kernel, control, w, cell))
        report.widget_errors = _widget_error_texts(page)
    finally:
        server.shutdown_session(session)
    report.console_errors = [m for m in console if not any(b in m for b in BENIGN_CONSOLE)]
    report.total_seconds = time.monotonic() - t0
    return report


def _wait_run_all(page, kernel: _Kernel, since: str, timeout: float, name: str) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        state = page.evaluate(_JS_NOTEBOOK_STATE)
        if state is not None and not state["busy"]:
            # every cell answered or an error stopped the run; then a quiet, idle kernel
            if kernel.wait_idle(since=since, quiet=1.0, timeout=30):
                state = page.evaluate(_JS_NOTEBOOK_STATE)
                if not state["busy"]:
                    return
        time.sleep(0.5)
    raise TimeoutError(f"{name}: Run All did not finish within {timeout:.0f} s")


def _read_cells(report: NotebookReport, state: dict) -> None:
    shown: dict[str, int] = {}
    for k, c in enumerate(state["cells"]):
        if c is None or not c["source"]:
            continue
        if c["count"] is None:
            report.unexecuted_cells.append(k)
        for o in c["outputs"]:
            if o.get("output_type") == "error":
                report.cell_errors.append((k, f"{o.get('ename')}: {o.get('evalue')}"))
            view = (o.get("data") or {}).get("application/vnd.jupyter.widget-view+json")
            if view:
                mid = view.get("model_id")
                if mid in shown:
                    report.duplicate_widgets.append(f"model {mid[:8]} in cells {shown[mid]}, {k}")
                shown[mid] = k
    if report.cell_errors:  # cells after an error are not run: report the error, not them
        first = report.cell_errors[0][0]
        report.unexecuted_cells = [k for k in report.unexecuted_cells if k < first]
