"""A Jupyter kernel in a sandbox: what the grader runs a student's notebook in.

On Linux the kernel runs under bubblewrap (``bwrap``, Debian's ``bubblewrap``)
in new namespaces of every kind, so that it

* has no network (its own network namespace, only a loopback that leads
  nowhere): the grader talks to it over ZeroMQ's ``ipc`` transport, through
  socket files the kernel makes in a small RAM disk of its own (``/run/kernel``),
  which the grader reaches through ``/proc/PID/root``: no folder of the host's
  is writable inside;
* sees its own processes only (its own PID namespace and ``/proc``): it cannot
  see or signal the grader, nor read the grader's command line;
* sees a read-only Python environment (the grader's interpreter and
  site-packages) with tmlib as a copied package in ``/opt/tmlib``, never the
  course repository, its notebooks, the grading key or the results;
* starts in ``/home/student/work``, a small RAM disk holding a copy of
  ``workdir``'s files (the submitted notebook) and nothing else, and runs
  IPython with ``--IPKernelApp.ignore_cwd=True`` and ``PYTHONSAFEPATH``, so a
  ``tmlib/`` folder beside the notebook is never imported; what the kernel
  writes there, in ``$HOME`` (``/home/student``), ``/tmp`` or ``/dev/shm`` stays
  in memory of a bounded size and is gone with the sandbox;
* has a minimal environment (``HOME``, ``PATH``, ``LANG``, a few ``PYTHON*``
  settings): nothing of the grader's, such as ``TMLIB_COURSE_SCORES``;
* runs under limits set before the kernel starts: address space per process
  (``memory_mb``), processes and threads (``processes``), the size of any file
  it writes (``file_size_mb``), CPU time per process (``cpu_seconds``); and a
  watchdog stops the whole sandbox when its processes together pass
  ``memory_mb`` (forks each within their own limit).

When the grader runs as root, the kernel runs as an unprivileged user id of
its own (fresh for every sandbox, so that concurrent sandboxes do not share a
process limit); otherwise as the grader's user, mapped into a user namespace.

Leaving the ``with`` block ends the kernel's whole process tree, also what it
detached or daemonised, and returns only when every process of the sandbox is
gone (they all live in its PID namespace; ending its first process ends them
all). ``unavailable()`` says why no sandbox can be had here, or ``None``.

Use it with nbclient as you would a kernel you started yourself (nbclient
then leaves the kernel's end to the sandbox)::

    with SandboxedKernel(workdir) as sandbox:
        NotebookClient(nb, km=sandbox.km, timeout=60, interrupt_on_timeout=True).execute()
    sandbox.stopped  # None, or why the sandbox was stopped before the end

``km`` is an ``AsyncKernelManager``: nbclient's time limits need one (with a
blocking client, nbclient waits on the kernel's output and no limit fires).
Interrupts reach the kernel as messages: a signal would reach bubblewrap. Its
process is ``km.provisioner.process`` (bubblewrap: killing it ends the
sandbox). The thread that enters the sandbox must outlive it: the sandbox
dies with it (bubblewrap's ``--die-with-parent``), and with the grader.

The sandbox bounds what a notebook can reach and spend, but it shares the
machine's Linux kernel (a kernel exploit is beyond it; there is no seccomp
filter), and ``/proc/self/mountinfo`` names the host folders bound into it
(their names only: nothing else of the host is there to read).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import secrets
import select
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
from pathlib import Path

from .._checks import integer
from ..errors import BadValue, TmlibError

__all__ = ["SandboxError", "SandboxedKernel", "unavailable"]

HOME = "/home/student"  #: the sandbox's $HOME
WORKDIR = "/home/student/work"  #: where the kernel starts: a copy of ``workdir``
_ENV = "/opt/python-env"  # the grader's virtual environment, when it runs in one
_TMLIB = "/opt/tmlib"  # the copied tmlib package's parent, first on sys.path
_SOCKETS = "/run/kernel"  # the kernel's connection file and ZeroMQ sockets, inside
_INSTALL_HINT = "bwrap is not installed: apt-get install bubblewrap"
_WATCH_PERIOD = 0.2  # seconds between two looks at the sandbox's memory in all
_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096  # statm counts pages
_READY_TIMEOUT = 120.0  # seconds for the kernel to answer: a loaded grading machine is slow
_EXIT_TIMEOUT = 30.0  # seconds for a killed sandbox's processes to be gone
_SCRATCH_MB = 256  # the size of each RAM disk the kernel may write to
_KEEP_OLD_COPIES = 86400.0  # seconds an older copy of tmlib may still serve a running sandbox
_FIRST_UID = 1_000_000_000  # unnamed user ids for sandboxes started by root: [first, +1e9)

# Runs first inside the sandbox: limits, then (when the grader is root) the
# sandbox's own user, then the kernel. The limits hold for every process it starts.
_LAUNCH = """\
import os, resource, sys
limits, uid = sys.argv[1], int(sys.argv[2])
for item in limits.split(","):
    name, value = item.split("=")
    resource.setrlimit(getattr(resource, "RLIMIT_" + name), (int(value), int(value)))
if uid >= 0:
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)
os.execv(sys.executable, [sys.executable] + sys.argv[3:])
"""


class SandboxError(TmlibError, RuntimeError):
    """No sandbox could be had here, or the sandboxed kernel did not start."""


def _namespace_flags(as_root: bool) -> list[str]:
    """Every namespace new; as root bwrap is privileged and the kernel changes user
    itself (see ``_LAUNCH``), otherwise a user namespace, closed to further ones."""
    flags = ["--unshare-ipc", "--unshare-pid", "--unshare-net", "--unshare-uts"]
    flags += ["--unshare-cgroup-try", "--die-with-parent", "--new-session"]
    if as_root:  # no user namespace: the kernel is a plain user of the host's
        return flags + ["--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID"]
    return flags + ["--unshare-user", "--disable-userns", "--uid", "1000", "--gid", "1000"]


def _system_binds() -> list[str]:
    """/usr read-only, and /bin, /lib... as the host has them (links into /usr or directories)."""
    args = ["--ro-bind", "/usr", "/usr"]
    for top in ("/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32"):
        if os.path.islink(top):
            args += ["--symlink", os.readlink(top), top]
        elif os.path.isdir(top):
            args += ["--ro-bind", top, top]
    for name in ("/etc/ld.so.cache", "/etc/localtime", "/etc/fonts"):
        if os.path.exists(name):
            args += ["--ro-bind", name, name]
    return args


_ARITY = {"--bind": 2, "--ro-bind": 2, "--symlink": 2, "--ro-bind-data": 2, "--file": 2,
          "--setenv": 2, "--proc": 1, "--dev": 1, "--tmpfs": 1, "--dir": 1, "--uid": 1,
          "--gid": 1, "--info-fd": 1, "--chdir": 1, "--perms": 1, "--size": 1,
          "--cap-add": 1, "--remount-ro": 1}  # fmt: skip
_MOUNTS = {"--bind", "--ro-bind", "--proc", "--dev"}  # a whole tree, folders and all
# the places: where the last argument says
_PLACES = _MOUNTS | {"--tmpfs", "--symlink", "--ro-bind-data", "--file", "--dir"}


def _with_parents(args: list[str]) -> list[str]:
    """``args`` with a ``--dir`` (mode 0755) made for each missing folder above a
    place: bwrap would make them readable by its own user only."""
    out, pending, made, mounts = [], [], {"/"}, []
    i = 0
    while i < len(args):
        op, n = args[i], _ARITY.get(args[i], 0)
        group = args[i : i + 1 + n]
        i += 1 + n
        if op in ("--perms", "--size"):  # applies to the next place: keep them together
            pending += group
            continue
        if op in _PLACES and group[-1].startswith("/"):
            place = Path(group[-1])
            for parent in reversed(place.parents):
                inside = any(parent.is_relative_to(m) for m in mounts)
                if str(parent) not in made and not inside:
                    out += ["--perms", "0755", "--dir", str(parent)]
                    made.add(str(parent))
            made.add(str(place))
            if op in _MOUNTS:
                mounts.append(place)
        out += pending + group
        pending = []
    return out + pending


@functools.cache
def unavailable() -> str | None:
    """Why no sandbox can run here, or ``None`` when one can.

    It tries one: ``bwrap`` with the namespaces the kernel gets, running ``true``.

    >>> unavailable() is None or isinstance(unavailable(), str)
    True
    """
    if not sys.platform.startswith("linux"):
        return f"the sandbox needs Linux namespaces (bubblewrap), and this is {sys.platform}"
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        return _INSTALL_HINT
    command = [bwrap, *_namespace_flags(os.geteuid() == 0), *_system_binds(), "--", "true"]
    try:
        run = subprocess.run(command, capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"bwrap could not be run: {type(e).__name__}: {e}"
    if run.returncode == 0:
        return None
    said = run.stderr.strip() or f"exit status {run.returncode}"
    if "namespace" in said.lower() or "permission" in said.lower():
        return (
            f"user namespaces are disabled (bwrap: {said}); allow them with "
            f"sysctl kernel.unprivileged_userns_clone=1 or user.max_user_namespaces"
        )
    return f"bwrap cannot make a sandbox here: {said}"


def _copy_of_tmlib() -> Path:
    """tmlib as an installed package would be: a copy of its files (no caches) in
    a per-version folder of the user's cache, so the kernel never sees where the
    grader's tmlib lives (an editable install points into the course repository)."""
    source = Path(__file__).resolve().parents[1]
    files = sorted(
        p
        for p in source.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
    )
    digest = hashlib.sha256()
    for p in files:
        st = p.stat()
        digest.update(f"{p.relative_to(source)}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "tmlib"
    target = cache / "sandbox" / f"tmlib-{digest.hexdigest()[:20]}"
    if (target / "tmlib" / "__init__.py").exists():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=target.parent))
    try:
        for p in files:
            dest = staging / "tmlib" / p.relative_to(source)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(p, dest)
        for p in [staging, *staging.rglob("*")]:  # readable by a sandbox of another user
            p.chmod(0o755 if p.is_dir() else 0o644)
        os.rename(staging, target)
        for old in target.parent.glob("tmlib-*"):  # copies of other versions, long unused
            if old != target and time.time() - old.stat().st_mtime > _KEEP_OLD_COPIES:
                shutil.rmtree(old, ignore_errors=True)
    except OSError:
        if not (target / "tmlib" / "__init__.py").exists():  # not a concurrent copy's win
            raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target


def _python_binds(empty: Path) -> tuple[list[str], str]:
    """The grader's interpreter read-only, its environment at ``_ENV``, with every
    file that points at the grader's tmlib (an editable install) bound empty.
    Returns (bwrap arguments, the interpreter's path inside)."""
    args = []
    base, prefix = Path(sys.base_prefix).resolve(), Path(sys.prefix).resolve()
    if not base.is_relative_to("/usr"):
        args += ["--ro-bind", str(base), str(base)]
    if prefix == base:
        return args, sys.executable
    args += ["--ro-bind", str(prefix), _ENV]
    source_root = str(Path(__file__).resolve().parents[2])
    sites = {Path(sysconfig.get_path(k)) for k in ("purelib", "platlib")}
    for site in sites:
        if not site.is_dir() or not site.resolve().is_relative_to(prefix):
            continue
        for path in [*site.iterdir(), *site.glob("*.dist-info/direct_url.json")]:
            editable = path.name.startswith("__editable__") and "tmlib" in path.name
            pointer = path.suffix in (".pth", ".egg-link") or path.name == "direct_url.json"
            if path.is_file() and (editable or pointer):
                text = path.read_text(encoding="utf-8", errors="replace")
                if editable or source_root in text:
                    inside = Path(_ENV) / path.resolve().relative_to(prefix)
                    args += ["--ro-bind", str(empty), str(inside)]
    return args, f"{_ENV}/bin/{Path(sys.executable).name}"


def _positive(value, name: str) -> int:
    return integer(value, name, 1, None)


class SandboxedKernel:
    """A Python kernel in a bubblewrap sandbox (see the module doc); a context manager.

    ``workdir``: a directory whose files (the submitted notebook) are copied
    into the sandbox's working directory; it is never written to. The limits:
    ``memory_mb`` of address space per process, ``processes`` (threads count),
    ``file_size_mb`` per file written, ``cpu_seconds`` per process.

    ``km`` is a started ``jupyter_client.AsyncKernelManager`` (a ``KernelManager``
    whose methods are coroutines, as nbclient wants: with a blocking one its
    time limits cannot fire) while inside ``with``; ``stopped`` says why the
    sandbox ended early (its memory in all), or is None.

    >>> SandboxedKernel(".", memory_mb=0)
    Traceback (most recent call last):
      ...
    tmlib.errors.BadValue: memory_mb must be >= 1, got 0
    """

    def __init__(self, workdir, *, memory_mb=2048, processes=256, file_size_mb=64, cpu_seconds=900):
        self.workdir = Path(workdir)
        self.memory_mb = _positive(memory_mb, "memory_mb")
        self.processes = _positive(processes, "processes")
        self.file_size_mb = _positive(file_size_mb, "file_size_mb")
        self.cpu_seconds = _positive(cpu_seconds, "cpu_seconds")
        self.km = None
        self._runtime = None
        self._process = None
        self._pid_ns = None
        self._child = None
        self._ended = threading.Event()
        self.stopped = None  #: why the sandbox ended before ``__exit__``, or None

    # -- starting ------------------------------------------------------------

    def _limits(self) -> str:
        mb = 1 << 20
        return ",".join(
            [
                f"AS={self.memory_mb * mb}",
                f"NPROC={self.processes}",
                f"FSIZE={self.file_size_mb * mb}",
                f"CPU={self.cpu_seconds}",
                "CORE=0",
                "NOFILE=1024",
            ]
        )

    def _workdir_files(self, fds: list[int]) -> list[str]:
        """bwrap arguments copying ``workdir``'s directories and regular files (never
        what a link points to) into the sandbox; the files' descriptors go to ``fds``."""
        args = []
        for root, dirs, files in os.walk(self.workdir):
            inside = Path(WORKDIR) / Path(root).relative_to(self.workdir)
            for name in sorted(dirs):
                if not os.path.islink(os.path.join(root, name)):
                    args += ["--perms", "0777", "--dir", str(inside / name)]
            dirs[:] = [d for d in dirs if not os.path.islink(os.path.join(root, d))]
            for name in sorted(files):
                try:
                    fd = os.open(os.path.join(root, name), os.O_RDONLY | os.O_NOFOLLOW)
                except OSError:  # a link, or unreadable: not part of the submission
                    continue
                if not os.path.isfile(f"/proc/self/fd/{fd}"):
                    os.close(fd)
                    continue
                fds.append(fd)
                args += ["--perms", "0666", "--file", str(fd), str(inside / name)]
        return args

    def _command(self, fds: list[int], info_fd: int, uid: int, connection: int) -> list[str]:
        """bwrap's command line; the descriptors it reads go to ``fds``
        (``connection``: the kernel's connection file, as the kernel sees it)."""
        runtime = self._runtime
        empty = runtime / "empty"
        empty.touch()
        python_binds, python = _python_binds(empty)
        scratch = ["--size", str(_SCRATCH_MB << 20)]
        data = []
        for place, text in [
            ("/etc/passwd", f"student:x:1000:1000:student:{HOME}:/bin/sh\n"),
            ("/etc/group", "student:x:1000:\n"),
        ]:
            read, write = os.pipe()
            os.write(write, text.encode())
            os.close(write)
            fds.append(read)
            data += ["--ro-bind-data", str(read), place]
        env = {
            "HOME": HOME,
            "PATH": f"{_ENV}/bin:/usr/local/bin:/usr/bin:/bin",
            "LANG": "C.UTF-8",
            "TMPDIR": "/tmp",
            "PYTHONPATH": _TMLIB,
            "PYTHONNOUSERSITE": "1",
            "PYTHONSAFEPATH": "1",
            "PYTHONDONTWRITEBYTECODE": "1",
        }
        places = [
            *_system_binds(),
            *python_binds,
            *["--ro-bind", str(_copy_of_tmlib()), _TMLIB],
            *data,
            *["--proc", "/proc", "--dev", "/dev"],
            *["--perms", "1777", *scratch, "--tmpfs", "/dev/shm"],
            *["--perms", "1777", *scratch, "--tmpfs", "/tmp"],
            *["--perms", "0777", *scratch, "--tmpfs", HOME],
            *["--perms", "0777", "--dir", WORKDIR],
            *self._workdir_files(fds),
            *["--perms", "0777", "--size", str(1 << 20), "--tmpfs", _SOCKETS],
            *["--perms", "0644", "--file", str(connection), f"{_SOCKETS}/kernel.json"],
            *["--remount-ro", "/"],
        ]
        kernel = ["-m", "ipykernel_launcher", "-f", f"{_SOCKETS}/kernel.json"]
        return [
            shutil.which("bwrap") or "bwrap",
            *_namespace_flags(uid >= 0),
            *["--info-fd", str(info_fd)],
            *_with_parents(places),
            *["--chdir", WORKDIR, "--clearenv"],
            *[a for k, v in env.items() for a in ("--setenv", k, v)],
            "--",
            *[python, "-c", _LAUNCH, self._limits(), str(uid)],
            *[*kernel, "--IPKernelApp.ignore_cwd=True"],
        ]

    def __enter__(self) -> SandboxedKernel:
        reason = unavailable()
        if reason is not None:
            raise SandboxError(f"no sandbox for the kernel: {reason}")
        if not self.workdir.is_dir():
            raise BadValue(f"workdir must be an existing directory, got {str(self.workdir)!r}")
        self._runtime = Path(tempfile.mkdtemp(prefix="tmlib-sandbox-"))
        try:
            self._start()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _start(self) -> None:
        from jupyter_client.kernelspec import KernelSpec
        from jupyter_core.utils import run_sync

        manager, one_spec = _classes()
        as_root = os.geteuid() == 0
        uid = _FIRST_UID + secrets.randbelow(1_000_000_000) if as_root else -1
        # The grader reaches the kernel's sockets, made in the sandbox's own RAM disk,
        # through this link into the sandbox (made once bwrap says where it is).
        self.km = manager(
            transport="ipc",
            ip=str(self._runtime / "sockets" / "k"),
            connection_file=str(self._runtime / "kernel.json"),
        )
        self.km.write_connection_file()
        inside = json.loads(Path(self.km.connection_file).read_text())
        inside["ip"] = f"{_SOCKETS}/k"
        connection_r, connection_w = os.pipe()
        os.write(connection_w, json.dumps(inside).encode())
        os.close(connection_w)
        fds: list[int] = [connection_r]
        info_r, info_w = os.pipe()
        try:
            argv = self._command(fds, info_w, uid, connection_r)
            self.km.kernel_spec_manager = one_spec(
                KernelSpec(
                    argv=argv,
                    display_name="Python 3 (sandbox)",
                    language="python",
                    interrupt_mode="message",  # a signal would reach bwrap, not the kernel
                    env={},
                )
            )
            self.km.kernel_name = "sandbox"
            with open(self._runtime / "stderr.log", "wb") as log:
                run_sync(self.km.start_kernel)(
                    env={"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "LANG": "C.UTF-8"},
                    stdout=subprocess.DEVNULL,
                    stderr=log,
                    pass_fds=[info_w, *fds],
                )
            self._process = self.km.provisioner.process
        finally:
            for fd in [info_w, *fds]:
                os.close(fd)
        try:
            self._read_info(info_r)
        finally:
            os.close(info_r)
        os.symlink(f"/proc/{self._child}/root{_SOCKETS}", self._runtime / "sockets")
        self._wait_ready()
        threading.Thread(target=self._watch, name="sandbox memory", daemon=True).start()

    def _failure(self, what: str) -> SandboxError:
        log = self._runtime / "stderr.log"
        said = log.read_text(errors="replace").strip()[-2000:] if log.exists() else ""
        return SandboxError(f"the sandboxed kernel {what}" + (f":\n{said}" if said else ""))

    def _wait_ready(self) -> None:
        from jupyter_client import BlockingKernelClient

        client = BlockingKernelClient(parent=self.km)  # it asks the process, not heartbeats
        client.load_connection_info(self.km.get_connection_info())
        client.start_channels()
        try:
            deadline = time.monotonic() + _READY_TIMEOUT
            while True:
                if not self.alive():
                    raise self._failure("exited while starting")
                try:
                    client.wait_for_ready(timeout=min(5.0, deadline - time.monotonic()))
                    return
                except RuntimeError:
                    if time.monotonic() >= deadline:
                        raise self._failure(f"did not answer in {_READY_TIMEOUT:g} s") from None
        finally:
            client.stop_channels()

    def _read_info(self, info_r: int) -> None:
        """bwrap's JSON: the host PID of the sandbox's first process (its PID 1)."""
        data, child = b"", None
        deadline = time.monotonic() + _READY_TIMEOUT
        while child is None and time.monotonic() < deadline:
            if not select.select([info_r], [], [], 1.0)[0]:
                continue
            chunk = os.read(info_r, 4096)
            if not chunk:
                break  # bwrap ended before the sandbox was set up
            data += chunk
            try:
                child = int(json.loads(data)["child-pid"])
            except (ValueError, KeyError, TypeError):
                continue
        if child is None:
            raise self._failure("could not be set up")
        self._child = child
        try:
            self._pid_ns = os.readlink(f"/proc/{child}/ns/pid")
        except OSError:  # the sandbox's setup failed at once
            self._process.wait()
            raise self._failure("exited while starting") from None

    # -- ending --------------------------------------------------------------

    def pids(self) -> list[int]:
        """The host's ids of every process in the sandbox (empty once it has ended)."""
        if self._pid_ns is None:
            return []
        found = []
        for entry in os.scandir("/proc"):
            if entry.name.isdigit():
                try:
                    if os.readlink(f"/proc/{entry.name}/ns/pid") == self._pid_ns:
                        found.append(int(entry.name))
                except OSError:
                    continue
        return found

    def memory(self) -> int:
        """Bytes of memory the sandbox's processes use together (their PSS: a page
        shared by several processes counts once in all)."""
        used = 0
        for pid in self.pids():
            try:
                with open(f"/proc/{pid}/smaps_rollup", "rb") as f:
                    for line in f:
                        if line.startswith(b"Pss:"):
                            used += int(line.split()[1]) << 10
                            break
            except (OSError, ValueError):
                continue  # it has just ended
        return used

    def _resident(self) -> int:
        """An upper bound of ``memory()`` that is cheap to read: the processes'
        resident sizes summed (a shared page counts once for each)."""
        used = 0
        for pid in self.pids():
            try:
                with open(f"/proc/{pid}/statm", "rb") as f:
                    used += int(f.read().split()[1]) * _PAGE
            except (OSError, ValueError, IndexError):
                continue  # it has just ended
        return used

    def _watch(self) -> None:
        """The memory limit of all processes together: each one's address space is
        limited, but a hundred forks each within it are not."""
        limit = self.memory_mb << 20
        while not self._ended.wait(_WATCH_PERIOD):
            # PSS (smaps_rollup) costs the host ~2 ms a process to add up, five times a
            # second for the whole run; it never exceeds the resident size, so it is
            # only added up when the resident sizes together pass the limit
            if self._resident() <= limit:
                continue
            used = self.memory()
            if used > limit:
                self.stopped = (
                    f"the sandbox was stopped: its processes used {used >> 20} MB of memory "
                    f"together, more than the limit of {self.memory_mb} MB"
                )
                self._kill_all()
                return

    def alive(self) -> bool:
        """Whether the sandbox is running (its kernel may still be starting)."""
        return self._process is not None and self._process.poll() is None

    def _kill_all(self) -> None:
        if self._child is not None:
            try:
                os.kill(self._child, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def __exit__(self, *exc) -> None:
        """End the sandbox: its first process is killed, which kills every other one
        in its PID namespace; return once all are gone."""
        self._ended.set()
        self._kill_all()
        if self.km is not None:
            from jupyter_core.utils import run_sync

            try:
                run_sync(self.km.shutdown_kernel)(now=True)
            except Exception:
                pass  # the kernel is ended below all the same
        if self._process is not None:
            if self._process.poll() is None:
                self._process.kill()
            self._process.wait()
        deadline = time.monotonic() + _EXIT_TIMEOUT
        while (left := self.pids()) and time.monotonic() < deadline:
            for pid in left:  # only when bwrap itself failed to end them
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            time.sleep(0.05)
        if self._runtime is not None:
            shutil.rmtree(self._runtime, ignore_errors=True)
            self._runtime = None
        if left:
            raise SandboxError(f"processes {left} of the sandbox outlived it")


@functools.cache
def _classes():
    """The kernel manager class and a spec manager of one spec, made when first
    needed: importing this module imports no Jupyter machinery."""
    from jupyter_client import AsyncKernelManager
    from jupyter_client.kernelspec import KernelSpecManager

    class OneSpec(KernelSpecManager):
        def __init__(self, spec, **kwargs):
            super().__init__(**kwargs)
            self.spec = spec

        def get_kernel_spec(self, kernel_name, *args, **kwargs):
            return self.spec

    return AsyncKernelManager, OneSpec
