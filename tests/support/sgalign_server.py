"""A real sgalign-server process for the Python tests: embedded queue, loopback only, ports the
server picks itself (--listen 127.0.0.1:0, read back from --port-file), stopped with SIGTERM by
pid, its log kept for the failure message."""

import os
import signal
import subprocess
import tempfile
import time
from typing import List, Optional


class SgalignServer:
    def __init__(self, binary: str, extra_args: Optional[List[str]] = None,
                 start_timeout_s: float = 120.0):
        self._dir = tempfile.TemporaryDirectory(prefix="sgalign-server-")
        self.log_path = os.path.join(self._dir.name, "server.log")
        ports = os.path.join(self._dir.name, "ports")
        self._log = open(self.log_path, "w")
        self._proc = subprocess.Popen(
            [binary, "--listen", "127.0.0.1:0", "--rest-listen", "127.0.0.1:0", "--port-file",
             ports, "--workers", "2", *(extra_args or [])],
            stdout=self._log, stderr=subprocess.STDOUT, cwd=self._dir.name)
        deadline = time.monotonic() + start_timeout_s
        while not (os.path.exists(ports) and os.path.getsize(ports) > 0):
            if self._proc.poll() is not None:
                raise RuntimeError(f"sgalign-server exited with {self._proc.returncode}:\n"
                                   + self.log())
            if time.monotonic() > deadline:
                self.stop()
                raise RuntimeError("sgalign-server did not come up:\n" + self.log())
            time.sleep(0.05)
        time.sleep(0.05)  # the port file is written in one go; let it be closed
        with open(ports) as f:
            values = dict(line.split() for line in f.read().splitlines() if line.strip())
        self.grpc_address = f"127.0.0.1:{values['grpc']}"
        self.rest_url = f"http://127.0.0.1:{values['rest']}"

    def log(self) -> str:
        if not self._log.closed:
            self._log.flush()
        with open(self.log_path) as f:
            return f.read()

    def stop(self) -> None:
        """Stops the server (SIGTERM, SIGKILL after 60 s) and removes its folder; idempotent."""
        if self._proc.poll() is None:
            self._proc.send_signal(signal.SIGTERM)
            try:
                self._proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        if not self._log.closed:
            self._log.close()
        self._dir.cleanup()

    def __enter__(self) -> "SgalignServer":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
