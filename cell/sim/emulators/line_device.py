"""A serial device's protocol emulated on loopback: a ``socket://`` server or a pty pair
that answers one line per command through a handler, and injects faults on request
(silence, garbage, a partial reply, an unplugged cable). For tests and benchmarks only."""

from __future__ import annotations

import os
import random
import select
import socket
import threading
import tty
from collections.abc import Callable
from dataclasses import dataclass, field

FAULTS = ("silence", "garbage", "partial", "unplug")
Handler = Callable[[str], str | None]


@dataclass
class FaultPlan:
    """Which commands fail and how: ``at`` maps a command's number (0-based, counted over the
    emulator's life) to a fault of :data:`FAULTS`; ``rate`` injects one at random (seeded) into
    that fraction of the others. ``injected`` records what was done, by command number."""

    at: dict[int, str] = field(default_factory=dict)
    rate: float = 0.0
    kinds: tuple[str, ...] = ("silence", "garbage", "partial")
    seed: int = 0
    injected: dict[int, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._random = random.Random(self.seed)

    def fault_for(self, index: int) -> str | None:
        kind = self.at.get(index)
        if kind is None and self.rate > 0 and self._random.random() < self.rate:
            kind = self._random.choice(self.kinds)
        if kind is not None:
            self.injected[index] = kind
        return kind


class LineDeviceEmulator:
    """Serves ``handler`` (command line -> reply line, or None for no reply) on a loopback
    address (``transport`` "socket", at ``address``) or a pty ("pty"); :attr:`url` is what a
    driver opens. ``start()`` runs it in a thread; ``stop()`` ends it."""

    def __init__(
        self,
        handler: Handler,
        *,
        transport: str = "socket",
        address: str = "127.0.0.1",
        faults: FaultPlan | None = None,
    ) -> None:
        self.handler, self.transport, self.address = handler, transport, address
        self.faults = faults or FaultPlan()
        self.commands: list[str] = []
        self.url = ""
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._unplugged = threading.Event()

    def start(self) -> LineDeviceEmulator:
        serve = self._serve_pty if self.transport == "pty" else self._serve_socket
        ready = threading.Event()
        self._thread = threading.Thread(target=serve, args=(ready,), daemon=True)
        self._thread.start()
        ready.wait(5.0)
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)

    def unplug(self) -> None:
        """Pull the cable: the connection closes and nothing answers any more."""
        self._unplugged.set()

    def _serve_socket(self, ready: threading.Event) -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as server:
            server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            server.bind((self.address, 0))
            server.listen(1)
            server.settimeout(0.05)
            self.url = f"socket://{self.address}:{server.getsockname()[1]}"
            ready.set()
            while not self._stop.is_set() and not self._unplugged.is_set():
                try:
                    connection, _ = server.accept()
                except TimeoutError:
                    continue
                with connection:
                    connection.settimeout(0.05)
                    self._talk(connection.recv, connection.sendall)

    def _serve_pty(self, ready: threading.Event) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)
        self.url = os.ttyname(slave)
        ready.set()
        try:
            self._talk(lambda n: _read_ready(master, n), lambda data: _write_all(master, data))
        finally:
            os.close(master)
            os.close(slave)

    def _talk(self, receive: Callable[[int], bytes], send: Callable[[bytes], object]) -> None:
        """Read command lines and answer them until stopped, unplugged or hung up on."""
        buffer = b""
        while not self._stop.is_set() and not self._unplugged.is_set():
            chunk = _receive(receive)
            if chunk is None:
                continue
            if chunk == b"":
                return
            buffer += chunk
            while b"\n" in buffer and not self._unplugged.is_set():
                line, buffer = buffer.split(b"\n", 1)
                self._answer(line.decode("ascii", "replace").strip(), send)

    def _answer(self, command: str, send: Callable[[bytes], object]) -> None:
        index = len(self.commands)
        self.commands.append(command)
        fault = self.faults.fault_for(index)
        reply = self.handler(command)
        if fault == "unplug":
            self.unplug()
        elif fault == "garbage":
            send(bytes(random.Random(index).randrange(128, 256) for _ in range(12)) + b"\n")
        elif fault == "partial" and reply:
            send(reply.encode("ascii")[: max(1, len(reply) // 2)])
        elif fault is None and reply is not None:
            send(reply.encode("ascii") + b"\n")


def _receive(receive: Callable[[int], bytes]) -> bytes | None:
    """Up to 1 KiB, or None after 50 ms of nothing (so that stop and unplug are seen)."""
    try:
        return receive(1024)
    except (TimeoutError, BlockingIOError):
        return None
    except OSError:
        return b""


def _read_ready(fd: int, count: int) -> bytes:
    if not select.select([fd], [], [], 0.05)[0]:
        raise TimeoutError
    return os.read(fd, count)


def _write_all(fd: int, data: bytes) -> None:
    while data:
        _, writable, _ = select.select([], [fd], [], 0.5)
        if writable:
            data = data[os.write(fd, data) :]
