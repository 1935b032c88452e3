"""Starts the real toonstyle services for the tests, as
tests/integration/cluster.cc does: each binary on 127.0.0.1:0 with
--port_file, a temporary --data_dir, then waits until the health check
says SERVING. The binaries come from $TOONSTYLE_EXTRACTOR_BIN, ..._MODEL_BIN,
..._RENDERER_BIN (CTest sets them), default build/release/services; missing
ones fail the tests, never skip. Missing shared data (../shared/data,
$TOONSTYLE_SHARED_DIR) skips the tests that need it with the reason, as
the C++ tests do, and fails them under CI=true.
"""

import ctypes
import os
import signal
import subprocess
import sys
import time

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
# The package sources, then the generated stubs (CTest sets
# TOONSTYLE_PYTHON_STUBS; default: the release build's).
STUBS = os.environ.get("TOONSTYLE_PYTHON_STUBS") or os.path.join(
    REPO, "build", "release", "clients", "python", "gen")
if not os.path.exists(os.path.join(STUBS, "toonstyle", "v1", "model_pb2.py")):
    raise RuntimeError(f"generated stubs missing under {STUBS}: build the "
                       "toonstyle_python_stubs target or set TOONSTYLE_PYTHON_STUBS")
PACKAGE_PATH = [os.path.dirname(HERE), STUBS]
sys.path[:0] = PACKAGE_PATH
import toonstyle  # noqa: E402

SERVICES = ("extractor", "model", "renderer")


def shared_dir():
    return (os.environ.get("TOONSTYLE_SHARED_DIR") or
            os.environ.get("TOONSTYLE_DEFAULT_SHARED_DIR") or os.path.join(REPO, "..", "shared"))


def binary(name):
    """$TOONSTYLE_<NAME>_BIN (CTest sets them), default the release build's."""
    return (os.environ.get(f"TOONSTYLE_{name.upper()}_BIN") or
            os.path.join(REPO, "build", "release", "services", name, f"toonstyle-{name}"))


def _die_with_parent():
    """In the child before exec: SIGKILL when pytest dies (a CTest timeout,
    a crash), so no server outlives the run (PR_SET_PDEATHSIG, as
    tests/integration/cluster.cc does)."""
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # 1 = PR_SET_PDEATHSIG


class Cluster:
    """flags: extra flags for every service (e.g. --tls_cert=...);
    client_kwargs: what client() passes to toonstyle.Client (e.g. ca_file)."""

    def __init__(self, work, flags=(), client_kwargs=None):
        self.work = work
        self.flags = list(flags)
        self.client_kwargs = dict(client_kwargs or {})
        self.data_dir = os.path.join(work, "data")
        self.procs = {}
        self.addresses = {}

    def start(self, timeout=30.0):
        missing = [binary(n) for n in SERVICES if not os.access(binary(n), os.X_OK)]
        if missing:
            pytest.fail("service binaries missing (build them first: cmake --build "
                        "build/release --target toonstyle-extractor toonstyle-model "
                        "toonstyle-renderer, or set TOONSTYLE_<NAME>_BIN): " + ", ".join(missing),
                        pytrace=False)
        os.makedirs(self.data_dir, exist_ok=True)
        for name in SERVICES:
            port_file = os.path.join(self.work, f"{name}.port")
            argv = [binary(name), "--address=127.0.0.1:0", f"--port_file={port_file}",
                    "--grace_ms=3000", "--log_level=debug"]
            if name in ("model", "renderer"):
                argv.append(f"--data_dir={self.data_dir}")
            if name == "model":
                argv.append("--training_threads=2")
            argv += self.flags
            log = open(os.path.join(self.work, f"{name}.log"), "wb")
            self.procs[name] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                                stdin=subprocess.DEVNULL,
                                                preexec_fn=_die_with_parent)
            log.close()
        deadline = time.monotonic() + timeout
        for name in SERVICES:
            port_file = os.path.join(self.work, f"{name}.port")
            while not os.path.exists(port_file) or not open(port_file).read().strip():
                if time.monotonic() > deadline or self.procs[name].poll() is not None:
                    self.stop()
                    pytest.fail(f"{name} did not start; log:\n{self.log(name)}", pytrace=False)
                time.sleep(0.02)
            self.addresses[name] = "127.0.0.1:" + open(port_file).read().strip()
        with self.client() as c:
            for name in SERVICES:
                while True:
                    try:
                        if c.health(name) == "SERVING":
                            break
                    except toonstyle.ServiceError:
                        pass
                    if time.monotonic() > deadline:
                        self.stop()
                        pytest.fail(f"{name} never reported SERVING; log:\n{self.log(name)}",
                                    pytrace=False)
                    time.sleep(0.05)

    def client(self, **kwargs):
        return toonstyle.Client(self.addresses["extractor"], self.addresses["model"],
                                self.addresses["renderer"], **{**self.client_kwargs, **kwargs})

    def log(self, name):
        try:
            with open(os.path.join(self.work, f"{name}.log"), errors="replace") as f:
                return f.read()[-4000:]
        except OSError:
            return "(no log)"

    def stop(self):
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        codes = {}
        for name, proc in self.procs.items():
            try:
                codes[name] = proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                codes[name] = proc.wait()
        self.procs = {}
        return codes


@pytest.fixture(scope="session")
def cluster(tmp_path_factory):
    c = Cluster(str(tmp_path_factory.mktemp("cluster")))
    c.start()
    yield c
    codes = c.stop()
    assert all(code == 0 for code in codes.values()), f"services exited with {codes}"


def shared_data(name):
    path = os.path.join(shared_dir(), "data", name)
    if not os.path.exists(path):
        reason = f"shared data not found at {path} (set TOONSTYLE_SHARED_DIR)"
        if os.environ.get("CI") == "true":
            pytest.fail(reason, pytrace=False)
        pytest.skip(reason)
    return path


@pytest.fixture(scope="session")
def bandai():
    """The Bandai-1 BVH folder of the shared data."""
    return shared_data("bandai1")


@pytest.fixture(scope="session")
def keypoints():
    """The COCO and OpenPose keypoint samples of the shared data."""
    return shared_data("keypoints")


@pytest.fixture(scope="session")
def pythonpath():
    """PYTHONPATH for a subprocess that imports the package."""
    return os.pathsep.join(PACKAGE_PATH)


@pytest.fixture
def client(cluster):
    with cluster.client() as c:
        yield c
