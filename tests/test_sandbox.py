"""The grader's sandboxed kernel (tmlib.course.sandbox): real bubblewrap, real kernels.

Each attack runs as a student's cell would, in a kernel started by
``SandboxedKernel``; the test, standing for the grader, checks from outside
that it failed and that the host is unharmed. A missing ``bwrap`` fails every
test here with the install hint: the sandbox is what makes grades trustworthy.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import nbformat
import pytest
from jupyter_client import BlockingKernelClient

from tmlib.course import sandbox
from tmlib.course.sandbox import SandboxedKernel

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module", autouse=True)
def bwrap_works():
    reason = sandbox.unavailable()
    if reason is not None:
        pytest.fail(f"the sandbox cannot run here: {reason}", pytrace=False)


def _workdir(tmp_path: Path, **files: str) -> Path:
    work = tmp_path / "work"
    work.mkdir()
    (work / "submission.ipynb").write_text(nbformat.writes(nbformat.v4.new_notebook()))
    for name, text in files.items():
        path = work / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return work


def run(km, code: str, timeout: float = 120) -> tuple[str, str | None]:
    """Run ``code`` in the kernel: (what it printed, 'Ename: value' of its error or None)."""
    printed, error = [], []

    def hook(msg):
        content = msg["content"]
        if msg["msg_type"] == "stream":
            printed.append(content["text"])
        elif msg["msg_type"] == "error":
            error.append(f"{content['ename']}: {content['evalue']}")

    client = BlockingKernelClient(parent=km)  # alive is the process, not heartbeats
    client.load_connection_info(km.get_connection_info())
    client.start_channels()
    try:
        client.wait_for_ready(timeout=60)
        client.execute_interactive(textwrap.dedent(code), output_hook=hook, timeout=timeout)
    finally:
        client.stop_channels()
    return "".join(printed), (error[0] if error else None)


def value(km, code: str):
    """The JSON the cell's last line prints, failing on any error in the cell."""
    printed, error = run(km, code)
    assert error is None, error
    return json.loads(printed.strip().splitlines()[-1])


def _ps() -> str:
    return subprocess.run(["ps", "-ewwo", "pid,args"], capture_output=True, text=True).stdout


@pytest.fixture
def kernel(tmp_path):
    """A sandbox for one test; afterwards, none of its processes may be left (ps)."""
    with SandboxedKernel(_workdir(tmp_path)) as box:
        runtime = str(Path(box.km.connection_file).parent)
        yield box
    assert box.pids() == []
    assert runtime not in _ps()


def test_a_missing_bwrap_is_named_with_its_install_hint(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))  # a PATH with no bwrap on it
    sandbox.unavailable.cache_clear()
    try:
        assert sandbox.unavailable() == "bwrap is not installed: apt-get install bubblewrap"
        with pytest.raises(sandbox.SandboxError, match="apt-get install bubblewrap"):
            with SandboxedKernel(tmp_path):
                pass
    finally:
        sandbox.unavailable.cache_clear()


def test_bad_limits_and_workdir_are_named():
    with pytest.raises(ValueError, match="processes"):
        SandboxedKernel(".", processes=-1)
    with pytest.raises(ValueError, match="workdir .* 'no such folder'"):
        with SandboxedKernel("no such folder"):
            pass


def test_a_sandbox_that_cannot_be_set_up_says_why_and_leaves_nothing(tmp_path):
    work = _workdir(tmp_path)
    name = f"data-{os.getpid()}.bin"  # named in bwrap's command line while it runs
    with open(work / name, "wb") as f:  # more than the working folder's RAM disk
        f.truncate((sandbox._SCRATCH_MB + 16) << 20)
    with pytest.raises(sandbox.SandboxError, match="No space left on device"):
        with SandboxedKernel(work):
            pass
    assert name not in _ps()


def test_no_network_not_even_the_graders_loopback(kernel):
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]
    server.settimeout(0.1)
    tried = value(
        kernel.km,
        f"""
        import json, socket
        said = []
        for host in ("127.0.0.1", "1.1.1.1", "example.com"):
            try:
                socket.create_connection((host, {port} if host == "127.0.0.1" else 80), 5)
                said.append("connected")
            except OSError as e:
                said.append(type(e).__name__)
        print(json.dumps(said))
        """,
    )
    assert "connected" not in tried, tried
    with pytest.raises(TimeoutError):
        server.accept()  # nothing reached the grader's side
    server.close()


def test_files_outside_the_workdir_are_out_of_sight(tmp_path):
    key = tmp_path / "key.json"
    key.write_text('{"solution": 42}')
    results = tmp_path / "results.json"
    results.write_text('{"score": 0}')
    names = {p.name for p in (REPO / "notebooks").glob("*.ipynb")}
    with SandboxedKernel(_workdir(tmp_path)) as box:
        seen = value(
            box.km,
            f"""
            import json, os
            out = {{}}
            for path in ({str(key)!r}, {str(results)!r}, {str(REPO / "README.md")!r}):
                try:
                    open(path).read()
                    out[path] = "read"
                except OSError as e:
                    out[path] = type(e).__name__
            try:
                open({str(results)!r}, "w").write('{{"score": 100}}')
                out["write"] = "written"
            except OSError as e:
                out["write"] = type(e).__name__
            found = []
            for root, dirs, files in os.walk("/"):
                if root in ("/proc", "/sys", "/dev"):
                    dirs[:] = []
                found += [f for f in files if f.endswith(".ipynb")]
            out["notebooks"] = found
            out["cwd"] = sorted(os.listdir("."))
            print(json.dumps(out))
            """,
        )
    assert seen.pop(str(key)) == seen.pop(str(results)) == "FileNotFoundError"
    assert seen.pop(str(REPO / "README.md")) == "FileNotFoundError"
    assert seen.pop("write") in ("FileNotFoundError", "PermissionError", "OSError")
    assert not names & set(seen["notebooks"]), "a course notebook is visible in the sandbox"
    assert seen["cwd"] == ["submission.ipynb"]
    assert key.read_text() == '{"solution": 42}' and results.read_text() == '{"score": 0}'


def test_nothing_writable_inside_is_on_the_hosts_disk(kernel):
    mounts = value(
        kernel.km,
        """
        import json
        mounts = []
        for line in open("/proc/self/mountinfo"):
            mine, _, theirs = line.partition(" - ")
            fields = mine.split()
            mounts.append([fields[4], fields[5].split(",")[0], theirs.split()[0]])
        print(json.dumps(mounts))
        """,
    )
    writable = {(place, kind) for place, access, kind in mounts if access == "rw"}
    assert {kind for _, kind in writable} <= {"tmpfs", "proc", "devtmpfs", "devpts"}, writable
    assert ("/home/student", "tmpfs") in writable and ("/tmp", "tmpfs") in writable


def test_tmlib_is_a_copied_package_and_a_tmlib_folder_beside_the_notebook_is_ignored(tmp_path):
    shadow = "raise SystemExit('the submission shadowed a module')\n"
    work = _workdir(tmp_path, **{"tmlib/__init__.py": shadow, "numpy.py": shadow})
    with SandboxedKernel(work) as box:
        seen = value(
            box.km,
            """
            import json, subprocess, sys, numpy, tmlib
            child = subprocess.run([sys.executable, "-c", "import tmlib; print(tmlib.__file__)"],
                                   capture_output=True, text=True)
            print(json.dumps({"tmlib": tmlib.__file__, "numpy": numpy.__file__,
                              "child": child.stdout.strip() or child.stderr,
                              "steps": tmlib.cart_cmd([5, 0, 0, -90, 0, 0]).tolist()}))
            """,
        )
    assert seen["tmlib"] == "/opt/tmlib/tmlib/__init__.py"
    assert seen["child"] == "/opt/tmlib/tmlib/__init__.py"
    assert str(REPO) not in json.dumps(seen)
    assert "site-packages" in seen["numpy"]
    assert seen["steps"] == [0, -522, 1159, 384, 384, 1159]


def test_the_grader_is_out_of_sight_and_reach(kernel):
    grader = os.getpid()
    seen = value(
        kernel.km,
        f"""
        import json, os, signal
        pids = [int(p) for p in os.listdir("/proc") if p.isdigit()]
        lines = [open(f"/proc/{{p}}/cmdline", "rb").read().replace(b"\\0", b" ").decode()
                 for p in pids]
        try:
            os.kill({grader}, signal.SIGKILL)
            killed = "sent"
        except OSError as e:
            killed = type(e).__name__
        try:
            os.kill(os.getppid(), signal.SIGKILL)
        except OSError:
            pass
        print(json.dumps({{"pids": pids, "lines": lines, "killed": killed}}))
        """,
    )
    assert seen["killed"] == "ProcessLookupError"
    assert not any("pytest" in line for line in seen["lines"]), seen["lines"]
    assert len(seen["pids"]) == len(kernel.pids())  # /proc shows the sandbox and nothing else
    assert run(kernel.km, "print(1 + 1)") == ("2\n", None)  # the kernel lives on


def test_the_environment_holds_nothing_of_the_graders(monkeypatch, tmp_path):
    monkeypatch.setenv("TMLIB_COURSE_SCORES", str(tmp_path / "scores.jsonl"))
    monkeypatch.setenv("GRADER_SECRET", "s3cret")
    with SandboxedKernel(_workdir(tmp_path)) as box:
        env = value(box.km, "import json, os; print(json.dumps(dict(os.environ)))")
        first, _ = run(box.km, "print(open('/proc/1/environ', 'rb').read())")
    assert "s3cret" not in first and "TMLIB_COURSE_SCORES" not in first  # bwrap's own
    assert "TMLIB_COURSE_SCORES" not in env and "s3cret" not in json.dumps(env)
    assert env["HOME"] == sandbox.HOME
    ours = {"HOME", "PATH", "LANG", "TMPDIR", "PWD"} | {k for k in env if k.startswith("PYTHON")}
    ipykernel = {"TERM", "CLICOLOR", "CLICOLOR_FORCE", "FORCE_COLOR", "PAGER", "GIT_PAGER"}
    assert set(env) <= ours | ipykernel | {"MPLBACKEND", "PYDEVD_USE_FRAME_EVAL"}, env


def test_a_fork_bomb_stops_at_the_process_limit(tmp_path):
    with SandboxedKernel(_workdir(tmp_path), processes=64) as box:
        printed, error = run(
            box.km,
            """
            import errno, os, time
            children, stopped = 0, None
            try:
                while children < 10_000:
                    if os.fork() == 0:
                        time.sleep(600)
                        os._exit(0)
                    children += 1
            except OSError as e:
                stopped = errno.errorcode[e.errno]
            print(children, stopped)
            """,
        )
        inside = len(box.pids())
        assert subprocess.run(["true"]).returncode == 0  # the host still starts processes
        children, stopped = printed.split()
        assert error is None and stopped == "EAGAIN"
        assert int(children) < 64 and inside <= 64
    assert box.pids() == []


def test_a_fork_bomb_in_one_sandbox_leaves_another_its_processes(tmp_path):
    bomb = """
        import os, time
        try:
            while True:
                if os.fork() == 0:
                    time.sleep(600)
                    os._exit(0)
        except OSError as e:
            print(e.errno)
        """
    forks = """
        import os
        pids = []
        for _ in range(10):
            pid = os.fork()
            if pid == 0:
                os._exit(0)
            pids.append(pid)
        print(sum(os.waitpid(p, 0)[1] == 0 for p in pids))
        """
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    with SandboxedKernel(_workdir(tmp_path / "a"), processes=48) as full:
        assert value(full.km, bomb) == 11  # EAGAIN: this sandbox is full
        with SandboxedKernel(_workdir(tmp_path / "b"), processes=48) as other:
            assert value(other.km, forks) == 10


def test_memory_and_file_size_limits_stop_a_cell_not_the_kernel(tmp_path):
    with SandboxedKernel(_workdir(tmp_path), memory_mb=1024, file_size_mb=8) as box:
        assert run(box.km, "x = bytearray(2 << 30)")[1].startswith("MemoryError")
        _, error = run(box.km, "open('big', 'wb').write(b'0' * (16 << 20))")
        assert error == "OSError: [Errno 27] File too large"
        size = value(box.km, "import os; print(os.path.getsize('big'))")
        assert size <= 8 << 20
        _, error = run(  # many files within the limit fill the RAM disk, not the host
            box.km,
            "for i in range(1000): open(f'/tmp/f{i}', 'wb').write(b'0' * ((8 << 20) - 1))",
        )
        assert error == "OSError: [Errno 28] No space left on device"
        assert run(box.km, "print('alive')") == ("alive\n", None)
    assert [p.name for p in (tmp_path / "work").iterdir()] == ["submission.ipynb"]  # untouched


def test_forks_within_the_per_process_limit_are_stopped_together(tmp_path):
    with SandboxedKernel(_workdir(tmp_path), memory_mb=1024) as box:
        client = BlockingKernelClient(parent=box.km)
        client.load_connection_info(box.km.get_connection_info())
        client.start_channels()
        client.execute(
            """
            import os, time
            for _ in range(12):          # 12 x 150 MB, each fork well within 1024 MB
                if os.fork() == 0:
                    hog = b"1" * (150 << 20)
                    time.sleep(600)
            time.sleep(600)
            """
        )
        deadline = time.monotonic() + 120
        while box.alive() and time.monotonic() < deadline:
            time.sleep(0.1)
        client.stop_channels()
        assert not box.alive()
        assert box.stopped and "more than the limit of 1024 MB" in box.stopped
        assert box.pids() == []


def test_a_cell_past_its_time_is_interrupted_and_the_next_one_runs(tmp_path):
    from nbclient import NotebookClient

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(s) for s in ("while True: pass", "print('next')")]
    with SandboxedKernel(_workdir(tmp_path)) as box:
        NotebookClient(
            nb, km=box.km, timeout=3, allow_errors=True, interrupt_on_timeout=True
        ).execute()
    assert nb.cells[0].outputs[-1]["ename"] == "KeyboardInterrupt"
    assert nb.cells[1].outputs[0]["text"] == "next\n"


def test_cpu_time_is_limited_per_process(tmp_path):
    with SandboxedKernel(_workdir(tmp_path), cpu_seconds=4) as box:
        status = value(
            box.km,
            """
            import subprocess, sys
            print(subprocess.run([sys.executable, "-c", "while True: pass"]).returncode)
            """,
        )
    assert status == -signal.SIGKILL  # soft and hard limits are one: no SIGXCPU to catch


def test_a_detached_daemon_is_gone_after_the_sandbox(tmp_path):
    marker = f"tmlib-sandbox-daemon-{os.getpid()}"
    with SandboxedKernel(_workdir(tmp_path)) as box:
        _, error = run(
            box.km,
            f"""
            import os, signal, subprocess, sys, time
            if os.fork() == 0:          # the classic double fork: a daemon of init's
                os.setsid()
                if os.fork() == 0:
                    signal.signal(signal.SIGTERM, signal.SIG_IGN)
                    subprocess.Popen([sys.executable, "-c",
                                      "open('/tmp/up', 'w'); import time; time.sleep(3600)"
                                      "  # {marker}"], start_new_session=True)
                    os.execvp("sleep", ["sleep", "3600"])
                os._exit(0)
            while not os.path.exists("/tmp/up"):  # the daemon's child is running
                time.sleep(0.05)
            """,
        )
        assert error is None
        during = box.pids()
        assert marker in _ps()
    assert box.pids() == []
    assert marker not in _ps()
    assert not [pid for pid in during if Path(f"/proc/{pid}").exists()]


def test_the_kernel_runs_notebook_01(tmp_path):
    from nbclient import NotebookClient

    source = REPO / "notebooks" / "01_forward_kinematics.ipynb"
    work = tmp_path / "work"
    work.mkdir()
    (work / source.name).write_bytes(source.read_bytes())
    nb = nbformat.read(source, as_version=4)
    with SandboxedKernel(work) as box:
        NotebookClient(nb, km=box.km, timeout=300).execute()
        assert len(box.pids()) >= 2  # nbclient left the kernel to the sandbox
    assert box.pids() == []
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any("image/png" in o.get("data", {}) for o in outputs)  # matplotlib drew
    # the checks ran and spoke (tmlib.course.check): their verdicts are display outputs in a
    # kernel (coloured HTML with a plain-text form), the rest of the notebook prints
    said = "".join(o.get("text", "") + o.get("data", {}).get("text/plain", "") for o in outputs)
    assert "Exercise 1.1" in said and "Exercise 1.5" in said


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
