"""Process helpers the tests that start naodrl, the agent or the stand-in share."""

import signal
import subprocess


def stop(proc, sig=signal.SIGINT, timeout=15):
    """Sends `sig` (a clean stop by default), waits up to `timeout` s, then kills; returns the
    exit status."""
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode
