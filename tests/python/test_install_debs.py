"""scripts/install-debs (which setup-system, setup-python, kick and test install through) waits
for another install's package locks with a message and a bound.

The tests point the script at their own lock files (NAODRL_APT_LOCK_ROOT) and put a fake
apt-get (and sudo) first on PATH, which only records its arguments: nothing is installed and
the machine's own dpkg locks are never touched. The locks are held the two ways a process
can: flock, and fcntl's record lock (lockf), which is what dpkg and apt take."""

import fcntl
import os
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "install-debs"
FRONTEND = "var/lib/dpkg/lock-frontend"
LISTS = "var/lib/apt/lists/lock"


@pytest.fixture
def rig(tmp_path):
    """A lock root with empty lock files and a bin directory with a recording apt-get."""
    root = tmp_path / "root"
    for lock in (FRONTEND, LISTS, "var/lib/dpkg/lock", "var/cache/apt/archives/lock"):
        (root / lock).parent.mkdir(parents=True, exist_ok=True)
        (root / lock).touch()
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    log = tmp_path / "apt-get.log"
    (bin_dir / "apt-get").write_text(f'#!/bin/sh\necho "$*" >> {log}\n')
    (bin_dir / "sudo").write_text('#!/bin/sh\nexec "$@"\n')
    for tool in ("apt-get", "sudo"):
        (bin_dir / tool).chmod(0o755)
    env = dict(os.environ, PATH=f"{bin_dir}:{os.environ['PATH']}",
               NAODRL_APT_LOCK_ROOT=str(root), NAODRL_APT_LOCK_TIMEOUT="60")
    return root, env, log


def calls(log):
    return log.read_text().splitlines() if log.exists() else []


def hold(path, how):
    """Opens `path` and locks it the given way; closing the file frees it."""
    f = open(path, "w")
    (fcntl.flock if how == "flock" else fcntl.lockf)(f, fcntl.LOCK_EX)
    return f


def wait_for(predicate, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("how", ["flock", "lockf"])
@pytest.mark.parametrize("lock", [FRONTEND, LISTS])
def test_a_held_lock_is_waited_for_then_the_install_goes_on(rig, tmp_path, how, lock):
    root, env, log = rig
    err = tmp_path / "err"
    held = hold(root / lock, how)
    with open(err, "w") as e:
        p = subprocess.Popen([str(SCRIPT), "gcc", "munge"], env=env, stderr=e,
                             stdout=subprocess.DEVNULL)
    try:
        assert wait_for(lambda: "waiting for" in err.read_text(), 10), err.read_text()
        said = err.read_text()
        assert str(root / lock) in said and f"held by process {os.getpid()}" in said, said
        assert "up to 60 s" in said, said
        time.sleep(1.5)
        assert p.poll() is None, "the script did not wait"
        done = calls(log)
        assert not any(c.endswith("install -y -qq gcc munge") for c in done), done
        if lock == LISTS:
            assert done == [], "apt-get update ran while the lists lock was held"
    finally:
        held.close()
    assert p.wait(timeout=15) == 0, err.read_text()
    assert "the lock is free" in err.read_text()
    assert calls(log) == ["-o DPkg::Lock::Timeout=60 update -qq",
                          "-o DPkg::Lock::Timeout=60 install -y -qq gcc munge"]


def test_a_lock_held_past_the_bound_stops_with_a_clear_message(rig):
    root, env, log = rig
    with hold(root / FRONTEND, "lockf"):
        r = subprocess.run([str(SCRIPT), "gcc"], env=dict(env, NAODRL_APT_LOCK_TIMEOUT="2"),
                           capture_output=True, text=True, timeout=30)
    assert r.returncode == 1, r.stderr
    assert "still held by process" in r.stderr and "after 2 s" in r.stderr, r.stderr
    assert not any("install" in c for c in calls(log)), calls(log)


def test_free_locks_install_at_once_and_no_packages_call_nothing(rig):
    root, env, log = rig
    start = time.monotonic()
    r = subprocess.run([str(SCRIPT), "gcc"], env=env, capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 0 and "waiting" not in r.stderr, r.stderr
    assert time.monotonic() - start < 5
    assert len(calls(log)) == 2
    log.unlink()
    r = subprocess.run([str(SCRIPT)], env=env, capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and calls(log) == []
