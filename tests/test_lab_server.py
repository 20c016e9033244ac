"""JupyterLab as a reader uses it: a real server on 127.0.0.1, its REST API and a kernel.

The test starts ``jupyter lab`` headless on a free loopback port with a token, lists
``book/problems`` through the contents API, opens a problem notebook, starts a kernel for
it (a session, so the kernel runs in the notebook's folder, as in JupyterLab), runs the
notebook's code cells in order over the kernel's websocket, and checks that the numbers
they print are the stored outputs' numbers. Then it shuts the kernel and the server down
and checks that no process is left. Everything is bounded in time.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
import uuid
from pathlib import Path

import pytest

websocket = pytest.importorskip("websocket", reason="websocket-client comes with jupyter_server")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = "book/problems/p6_05_ssr_step_lsim.ipynb"
JUPYTER = Path(sys.executable).with_name("jupyter")
START_TIMEOUT = 60.0
CELL_TIMEOUT = 60.0
NUMBER = re.compile(r"-?\d+\.\d+(?:e[-+]?\d+)?")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Lab:
    def __init__(self, tmp: Path) -> None:
        self.port = _free_port()
        self.token = secrets.token_hex(16)
        self.base = f"http://127.0.0.1:{self.port}"
        env = dict(os.environ, JUPYTER_RUNTIME_DIR=str(tmp / "runtime"),
                   JUPYTER_CONFIG_DIR=str(tmp / "config"), JUPYTER_PLATFORM_DIRS="1",
                   PYTHONWARNINGS="ignore")
        cmd = [str(JUPYTER), "lab", "--no-browser", "--ip=127.0.0.1", f"--port={self.port}",
               "--ServerApp.port_retries=0", f"--IdentityProvider.token={self.token}",
               f"--ServerApp.root_dir={ROOT}", "--ServerApp.open_browser=False"]
        if os.geteuid() == 0:
            cmd.append("--allow-root")          # CI runs as root; JupyterLab refuses otherwise
        self.log = open(tmp / "lab.log", "wb")
        self.proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=self.log,
                                     stderr=subprocess.STDOUT, start_new_session=True)

    def request(self, method: str, path: str, body: dict | None = None, timeout: float = 10.0):
        data = json.dumps(body).encode() if body is not None else None
        req = urllib.request.Request(f"{self.base}{path}", data=data, method=method,
                                     headers={"Authorization": f"token {self.token}",
                                              "Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=timeout) as resp:
            text = resp.read()
            return json.loads(text) if text else None

    def wait_ready(self) -> None:
        deadline = time.monotonic() + START_TIMEOUT
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited with {self.proc.returncode}")
            try:
                self.request("GET", "/api/status", timeout=2.0)
                return
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                time.sleep(0.25)
        raise TimeoutError(f"jupyter lab did not answer within {START_TIMEOUT:.0f} s")

    def stop(self) -> None:
        if self.proc.poll() is None:
            try:
                self.request("POST", "/api/shutdown", timeout=5.0)
                self.proc.wait(timeout=15)
            except Exception:
                pass
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=10)
        self.log.close()


def _execute(ws, session: str, code: str) -> list[dict]:
    """Run ``code`` on the kernel; return its iopub outputs (stream, results, errors)."""
    msg_id = uuid.uuid4().hex
    ws.send(json.dumps({
        "header": {"msg_id": msg_id, "username": "test", "session": session,
                   "msg_type": "execute_request", "version": "5.3", "date": ""},
        "parent_header": {}, "metadata": {}, "channel": "shell", "buffers": [],
        "content": {"code": code, "silent": False, "store_history": True, "user_expressions": {},
                    "allow_stdin": False, "stop_on_error": True},
    }))
    outputs: list[dict] = []
    deadline = time.monotonic() + CELL_TIMEOUT
    while time.monotonic() < deadline:
        ws.settimeout(max(0.1, deadline - time.monotonic()))
        msg = json.loads(ws.recv())
        if msg.get("parent_header", {}).get("msg_id") != msg_id or msg.get("channel") != "iopub":
            continue
        kind = msg["msg_type"]
        if kind in ("stream", "execute_result", "display_data", "error"):
            outputs.append({"output_type": kind, **msg["content"]})
        elif kind == "status" and msg["content"]["execution_state"] == "idle":
            return outputs
    raise TimeoutError(f"a cell did not finish within {CELL_TIMEOUT:.0f} s")


def _numbers(outputs: list[dict]) -> list[str]:
    text = []
    for o in outputs:
        if o["output_type"] == "stream":
            text.append("".join(o["text"]))
        elif "data" in o and "text/plain" in o["data"]:
            text.append("".join(o["data"]["text/plain"]))
    return NUMBER.findall("".join(text))


def test_jupyterlab_runs_a_problem_notebook_like_a_reader(tmp_path):
    start = time.monotonic()
    lab = Lab(tmp_path)
    kernel_id = None
    try:
        lab.wait_ready()
        listing = lab.request("GET", "/api/contents/book/problems?content=1")
        names = {item["name"] for item in listing["content"]}
        assert Path(NOTEBOOK).name in names and len(names) >= 9
        nb = lab.request("GET", f"/api/contents/{NOTEBOOK}?content=1&type=notebook")["content"]
        code_cells = [c for c in nb["cells"] if c["cell_type"] == "code"]

        sess = lab.request("POST", "/api/sessions", {"path": NOTEBOOK, "type": "notebook",
                                                     "name": "", "kernel": {"name": "python3"}})
        kernel_id = sess["kernel"]["id"]
        ws = websocket.create_connection(
            f"ws://127.0.0.1:{lab.port}/api/kernels/{kernel_id}/channels?token={lab.token}",
            timeout=30)
        try:
            session = uuid.uuid4().hex
            for i, cell in enumerate(code_cells):
                got = _execute(ws, session, "".join(cell["source"]))
                errors = [o for o in got if o["output_type"] == "error"]
                assert not errors, f"cell {i} raised {errors[0]['ename']}: {errors[0]['evalue']}"
                assert _numbers(got) == _numbers(cell["outputs"]), (
                    f"cell {i}: numbers differ from the stored ones")
        finally:
            ws.close()
        # the check has numbers to check
        assert sum(len(_numbers(c["outputs"])) for c in code_cells) >= 10
        lab.request("DELETE", f"/api/sessions/{sess['id']}")
        kernel_id = None
        assert lab.request("GET", "/api/kernels") == []
    finally:
        if kernel_id is not None:
            try:
                lab.request("DELETE", f"/api/kernels/{kernel_id}")
            except Exception:
                pass
        lab.stop()
    assert lab.proc.returncode is not None
    leftover = subprocess.run(["pgrep", "-f", f"--port={lab.port}"], capture_output=True,
                              text=True).stdout.split()
    assert not leftover, f"processes left behind: {leftover}"
    assert time.monotonic() - start < 180
