"""Process supervisor for the orchestrator: one process per node, logs per node, clean stop.

Rules (issue #2): if any node dies, the rest are stopped (SIGTERM, then SIGKILL after 1.5 s; each
node of the stop order once the previous one has exited, typically 0.1-0.3 s each), the recorder
last so that the bag is finalized, and the orchestrator exits non-zero naming the node and its
exit code.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field


def _die_with_parent():
    """prctl(PR_SET_PDEATHSIG, SIGTERM) in the child (Linux; a no-op elsewhere)."""
    if not sys.platform.startswith('linux'):
        return
    try:
        import ctypes
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    except OSError:
        pass


#: the processes of the control path: with walk.py --rt-priority they run SCHED_FIFO in real time
CONTROL_PATH = ('sim_bridge', 'dcm_controller', 'wbc', 'composed', 'controllers')
#: the planner runs SCHED_FIFO this much below the control path: above the recorder and walk.py's
#: monitor (its replans took 14-24 ms of wall time for 4 ms of work on the normal scheduler), never
#: ahead of the loop it feeds
PLANNER_PRIORITY_BELOW = 10


def rt_priority_of(node: str, control_path_priority: int) -> int:
    """The SCHED_FIFO priority of `node` (0: the normal scheduler) when the control path runs at
    `control_path_priority` (0: nothing is real-time)."""
    if control_path_priority <= 0:
        return 0
    if node in CONTROL_PATH:
        return control_path_priority
    if node == 'planner':      # always strictly below the control path (priority 1: none left)
        return max(1, control_path_priority - PLANNER_PRIORITY_BELOW) if control_path_priority > 1 else 0
    return 0


def fifo_allowed(priority: int) -> bool:
    """Whether a child process may take SCHED_FIFO `priority` here (root, CAP_SYS_NICE or an
    rtprio limit): tried in a throwaway process, so this one's scheduling is unchanged."""
    code = 'import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(%d))' % priority
    try:
        return subprocess.run([sys.executable, '-c', code], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, timeout=30).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


def _child_setup(rt_priority: int):
    """preexec_fn: die with the parent; SCHED_FIFO before exec when rt_priority > 0, so every
    thread of the node (Fast DDS's receive threads too) inherits it."""
    def setup():
        _die_with_parent()
        if rt_priority > 0:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(rt_priority))
    return setup


def _set_process_name(name: str) -> None:
    """prctl(PR_SET_NAME): what `ps -e`, `top` and `pgrep NAME` show for a forked node (15
    characters at most; its command line stays the orchestrator's)."""
    if not sys.platform.startswith('linux'):
        return
    try:
        import ctypes
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(15, name.encode()[:15], 0, 0, 0)  # PR_SET_NAME = 15
    except OSError:
        pass


def fork_target(argv: list):
    """(module, args) when `argv` runs a module with this interpreter (`python -P -m MODULE
    ARGS`), which the orchestrator can fork instead of exec; None otherwise (a prefixed command)."""
    if len(argv) >= 3 and argv[0] == sys.executable and '-m' in argv[1:3]:
        i = argv.index('-m')
        if i + 1 < len(argv):
            return argv[i + 1], argv[i + 2:]
    return None


class ForkedChild:
    """A node process forked from the orchestrator, with subprocess.Popen's interface as the
    supervisor uses it (pid, poll, wait, send_signal, kill, returncode, args).

    The orchestrator has imported every module the nodes import (numpy, pinocchio, rclpy, osqp,
    mujoco, the node modules) for its preflight, and has not created a DDS participant yet. A
    forked node starts from there: `python -m` spent 0.5-0.85 s of CPU per node importing the
    same modules again, six processes at once on 2 cores (docs/performance.md). The child then
    does what the exec'd process would: its own session, SIGTERM when the orchestrator dies,
    SCHED_FIFO if asked, stdin from /dev/null, stdout and stderr to the log, the node's
    environment and argv, then the module's main(). It never returns into the orchestrator's
    code: it ends with os._exit (the node's main exits itself; an exception is printed and
    exits 1)."""

    def __init__(self, name: str, argv: list, env: dict, log_file, rt_priority: int, close_files=()):
        module, args = fork_target(argv)
        self.args = argv
        self.returncode = None
        for f in (sys.stdout, sys.stderr):
            f.flush()                  # else the child would write the orchestrator's buffer again
        import warnings
        with warnings.catch_warnings():
            # Python 3.12 warns on a fork with threads. The orchestrator's are LTTng-UST's two
            # listeners (loaded with rclpy; the child simply has none: no tracing session) and
            # OpenBLAS's pool (restarted in the child by its own atfork handler); none holds a
            # lock the child needs
            warnings.simplefilter('ignore', DeprecationWarning)
            pid = os.fork()
        if pid == 0:                   # the child
            code = 1
            try:
                for sig in (signal.SIGINT, signal.SIGTERM):
                    signal.signal(sig, signal.SIG_DFL)    # the orchestrator's handlers are not ours
                os.setsid()
                _set_process_name(name)
                _child_setup(rt_priority)()
                fd = os.open(os.devnull, os.O_RDONLY)
                os.dup2(fd, 0)
                os.close(fd)
                os.dup2(log_file.fileno(), 1)
                os.dup2(log_file.fileno(), 2)
                # fresh stdio on the log (the parent's objects may be a test's capture, or hold
                # the orchestrator's buffered text); line-buffered, so the log follows the node
                import io
                sys.stdout, sys.stderr = (
                    io.TextIOWrapper(io.FileIO(fd, 'w', closefd=False), encoding='utf-8',
                                     errors=errors, line_buffering=True)
                    for fd, errors in ((1, 'strict'), (2, 'backslashreplace')))
                for f in close_files:                    # the other children's logs
                    f.close()
                os.environ.clear()
                os.environ.update(env)
                sys.argv = [module] + list(args)
                import importlib
                rc = importlib.import_module(module).main()
                code = rc if isinstance(rc, int) else 0
            except SystemExit as e:   # as the interpreter does: an int is the code, text is printed
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
                if not isinstance(e.code, (int, type(None))):
                    print(e.code, file=sys.stderr)
            except BaseException:     # noqa: BLE001 - a child must never unwind into the orchestrator
                import traceback
                traceback.print_exc()
            finally:
                try:
                    sys.stdout.flush()
                    sys.stderr.flush()
                finally:
                    os._exit(code)
        self.pid = pid

    def poll(self):
        if self.returncode is None:
            done, status = os.waitpid(self.pid, os.WNOHANG)
            if done:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self, timeout=None):
        end = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if end is not None and time.monotonic() > end:
                raise subprocess.TimeoutExpired(self.args, timeout)
            time.sleep(0.005)
        return self.returncode

    def send_signal(self, sig):
        if self.poll() is None:
            os.kill(self.pid, sig)

    def kill(self):
        self.send_signal(signal.SIGKILL)


@dataclass
class Child:
    name: str
    argv: list
    log_path: str
    proc: subprocess.Popen = None          # or a ForkedChild
    log_file: object = None
    expected_exit: bool = False


@dataclass
class Supervisor:
    """`launch`: 'fork' (a node run as `python -m MODULE` is forked from this process: see
    ForkedChild; a prefixed command is exec'd all the same) or 'exec' (every node its own
    interpreter, its module in its command line)."""
    env: dict
    log_dir: str
    children: dict = field(default_factory=dict)
    launch: str = 'exec'

    def start(self, name: str, argv: list, rt_priority: int = 0) -> Child:
        os.makedirs(self.log_dir, exist_ok=True)
        log_path = os.path.join(self.log_dir, name + '.log')
        log_file = open(log_path, 'wb')
        # Own session: a Ctrl-C at the terminal reaches only the orchestrator, which then stops
        # the nodes in order (recorder last).
        # On Linux the child also gets SIGTERM when the orchestrator dies (even by SIGKILL), so
        # no node outlives it.
        if self.launch == 'fork' and fork_target(argv) is not None:
            proc = ForkedChild(name, argv, self.env, log_file, rt_priority,
                               close_files=[c.log_file for c in self.children.values() if c.log_file])
        else:
            proc = subprocess.Popen(argv, env=self.env, stdout=log_file, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL, start_new_session=True,
                                    preexec_fn=_child_setup(rt_priority))
        ch = Child(name=name, argv=argv, log_path=log_path, proc=proc, log_file=log_file)
        self.children[name] = ch
        return ch

    def dead(self):
        """First child that exited while it was expected to run: (name, returncode) or None."""
        for ch in self.children.values():
            rc = ch.proc.poll()
            if rc is not None and not ch.expected_exit:
                return ch.name, rc
        return None

    def alive(self, name: str) -> bool:
        ch = self.children.get(name)
        return ch is not None and ch.proc.poll() is None

    def stop(self, order=None, timeout_s: float = 1.5) -> dict:
        """SIGTERM every child, SIGKILL after timeout_s: first those not in `order` (together),
        then the entries of `order` one after the other (each once the previous one has exited;
        an entry is a name or a tuple of names stopped together), so that the recorder, last,
        records everything and has the CPU to finalize its bag.

        SIGTERM, not SIGINT: the nodes treat both as Ctrl-C, but OSQP (wbc, MPC) catches a SIGINT
        that arrives during a solve (the node goes on and is SIGKILLed), and a node started with
        SIGINT ignored (walk.py run as a shell script's background job) never sees it.

        Returns {name: returncode}.
        """
        groups = [[n for n in ((g,) if isinstance(g, str) else g) if n in self.children] for g in (order or [])]
        groups = [g for g in groups if g]
        ordered = {n for g in groups for n in g}
        first = [n for n in self.children if n not in ordered]
        for group in [first] + groups:
            for n in group:
                ch = self.children[n]
                ch.expected_exit = True
                if ch.proc.poll() is None:
                    try:
                        ch.proc.send_signal(signal.SIGTERM)
                    except ProcessLookupError:
                        pass
            deadline = time.monotonic() + timeout_s
            for n in group:
                ch = self.children[n]
                try:
                    ch.proc.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    ch.proc.kill()
                    ch.proc.wait()
        out = {}
        for n, ch in self.children.items():
            out[n] = ch.proc.returncode
            if ch.log_file and not ch.log_file.closed:
                ch.log_file.close()
        return out

    def tail(self, name: str, n_lines: int = 20) -> str:
        try:
            with open(self.children[name].log_path, 'rb') as f:
                lines = f.read().decode('utf-8', 'replace').splitlines()
            return '\n'.join(lines[-n_lines:])
        except OSError:
            return ''


def python_node_argv(module: str, params_files: list, overrides: dict, node_name: str = None,
                     target: str = None):
    """argv to run `python -m module --ros-args --params-file F ... -p [target:]k:=v ...`.
    With a target (the node's name), the overrides go to that node only: rcl files them under it,
    after its params-file section, so they win over it (untargeted ones go under /**, which a
    node's own section in a file overrides)."""
    # -P: the node imports the package its PYTHONPATH names (walk.py's checkout), not one in the
    # current directory that `python -m` would put first
    argv = [sys.executable, '-P', '-m', module, '--ros-args']
    if node_name:
        argv += ['-r', '__node:=' + node_name]
    for f in params_files:
        argv += ['--params-file', f]
    for k, v in overrides.items():
        if isinstance(v, bool):
            v = 'true' if v else 'false'
        argv += ['-p', '%s%s:=%s' % (target + ':' if target else '', k, v)]
    return argv
