"""A UR controller's ports as far as the pre-flight reaches (RTDE's protocol handshake, the
dashboard's banner and replies, the script port), on one loopback address with UR's fixed
ports; ``mode`` "silent" accepts and never answers, as a hung controller does."""

from __future__ import annotations

import socket
import struct
import threading
from collections.abc import Callable

RTDE_PORT, DASHBOARD_PORT, SCRIPT_PORT = 30004, 29999, 30003
DASHBOARD_REPLIES = {
    "PolyscopeVersion": "URSoftware 5.17.0.1234 (Jan 01 2026)",
    "get serial number": "20235500001",
    "is in remote control": "true",
}


class URControllerEmulator:
    """Serves the three ports on ``address`` (a 127.0.0.N of its own) until :meth:`stop`."""

    def __init__(self, address: str, *, mode: str = "ok") -> None:
        self.address, self.mode = address, mode
        self._stop = threading.Event()
        self._servers: list[socket.socket] = []
        self._threads: list[threading.Thread] = []

    def start(self) -> URControllerEmulator:
        for port, serve in (
            (RTDE_PORT, self._rtde),
            (DASHBOARD_PORT, self._dashboard),
            (SCRIPT_PORT, _idle),
        ):
            server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            server.bind((self.address, port))
            server.listen(4)
            server.settimeout(0.05)
            self._servers.append(server)
            thread = threading.Thread(target=self._accept, args=(server, serve), daemon=True)
            thread.start()
            self._threads.append(thread)
        return self

    def stop(self) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join(2.0)
        for server in self._servers:
            server.close()

    def _accept(
        self, server: socket.socket, serve: Callable[[socket.socket, threading.Event], None]
    ) -> None:
        while not self._stop.is_set():
            try:
                connection, _ = server.accept()
            except TimeoutError:
                continue
            connection.settimeout(0.05)
            if self.mode == "silent":
                threading.Thread(target=self._hold, args=(connection,), daemon=True).start()
            else:
                threading.Thread(target=serve, args=(connection, self._stop), daemon=True).start()

    def _hold(self, connection: socket.socket) -> None:
        with connection:
            self._stop.wait()

    def _rtde(self, connection: socket.socket, stop: threading.Event) -> None:
        with connection:
            header = _read(connection, 3, stop)
            size, kind = struct.unpack(">HB", header)
            _read(connection, size - 3, stop)
            if kind == 86:
                connection.sendall(struct.pack(">HBB", 4, 86, 1))

    def _dashboard(self, connection: socket.socket, stop: threading.Event) -> None:
        with connection:
            connection.sendall(b"Connected: Universal Robots Dashboard Server\n")
            buffer = b""
            while not stop.is_set():
                chunk = _read_some(connection, stop)
                if not chunk:
                    return
                buffer += chunk
                while b"\n" in buffer:
                    line, buffer = buffer.split(b"\n", 1)
                    reply = DASHBOARD_REPLIES.get(line.decode().strip(), "could not understand")
                    connection.sendall(reply.encode() + b"\n")


def _idle(connection: socket.socket, stop: threading.Event) -> None:
    with connection:
        stop.wait()


def _read_some(connection: socket.socket, stop: threading.Event, most: int = 1024) -> bytes:
    while not stop.is_set():
        try:
            return connection.recv(most)
        except TimeoutError:
            continue
    return b""


def _read(connection: socket.socket, count: int, stop: threading.Event) -> bytes:
    data = b""
    while len(data) < count and not stop.is_set():
        chunk = _read_some(connection, stop, count - len(data))
        if not chunk:
            break
        data += chunk
    return data
