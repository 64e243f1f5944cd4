"""Pre-flight of a UR controller in pure Python, before any ur-rtde constructor runs (those
block for ever, holding the GIL, on a controller that accepts and never answers; see
docs/library-traps.md): each check has a short deadline and says what is wrong."""

from __future__ import annotations

import socket
import struct
from dataclasses import dataclass

from headdriver.device import DeviceError, DeviceTimeoutError

RTDE_PORT, DASHBOARD_PORT, SCRIPT_PORT = 30004, 29999, 30003
RTDE_PROTOCOL_VERSION = 2
REQUEST_PROTOCOL_VERSION = 86  # "V"
DASHBOARD_BANNER = "Connected: Universal Robots Dashboard Server"


@dataclass(frozen=True)
class ControllerFacts:
    """What the controller answered: the dashboard's banner, PolyScope version and serial."""

    banner: str
    polyscope_version: str
    serial_number: str


def preflight(host: str, *, deadline_s: float = 1.0, device: str = "arm") -> ControllerFacts:
    """Check the RTDE handshake, the dashboard and the script port of the controller at
    ``host``, each within ``deadline_s``; DeviceTimeoutError or DeviceError naming the port."""
    _rtde_handshake(host, deadline_s, device)
    facts = _dashboard(host, deadline_s, device)
    _connect(host, SCRIPT_PORT, deadline_s, device, "script").close()
    return facts


def _connect(host: str, port: int, deadline_s: float, device: str, what: str) -> socket.socket:
    try:
        connection = socket.create_connection((host, port), timeout=deadline_s)
    except OSError as exc:
        raise DeviceTimeoutError(
            device,
            f"cannot reach the {what} port {host}:{port} ({exc})",
            "Check the controller's power, its network cable and its address in the hardware file.",
        ) from None
    connection.settimeout(deadline_s)
    return connection


def _receive_exactly(connection: socket.socket, count: int, device: str, what: str) -> bytes:
    data = b""
    while len(data) < count:
        try:
            chunk = connection.recv(count - len(data))
        except TimeoutError:
            raise DeviceTimeoutError(
                device,
                f"the {what} port accepts but does not answer",
                "Restart the controller's software (PolyScope), then try again.",
            ) from None
        if not chunk:
            raise DeviceError(
                device, f"the {what} port closed the connection", "Check the controller's log."
            )
        data += chunk
    return data


def _rtde_handshake(host: str, deadline_s: float, device: str) -> None:
    with _connect(host, RTDE_PORT, deadline_s, device, "RTDE") as connection:
        connection.sendall(struct.pack(">HBH", 5, REQUEST_PROTOCOL_VERSION, RTDE_PROTOCOL_VERSION))
        size, kind = struct.unpack(">HB", _receive_exactly(connection, 3, device, "RTDE"))
        payload = _receive_exactly(connection, max(size - 3, 0), device, "RTDE")
        if kind != REQUEST_PROTOCOL_VERSION or not payload or payload[0] != 1:
            raise DeviceError(
                device,
                f"RTDE refused protocol version {RTDE_PROTOCOL_VERSION}",
                "Update the controller's software (RTDE protocol 2 is needed).",
            )


def _dashboard(host: str, deadline_s: float, device: str) -> ControllerFacts:
    with _connect(host, DASHBOARD_PORT, deadline_s, device, "dashboard") as connection:
        reader = connection.makefile("rb")

        def line(command: str | None = None) -> str:
            if command is not None:
                connection.sendall(command.encode("ascii") + b"\n")
            try:
                raw = reader.readline(512)
            except TimeoutError:
                raw = b""
            if not raw:
                raise DeviceTimeoutError(
                    device,
                    f"the dashboard did not answer {command or 'on connect'} "
                    f"within {deadline_s:g} s",
                    "Restart PolyScope, then try again.",
                )
            return raw.decode("ascii", "replace").strip()

        banner = line()
        if not banner.startswith(DASHBOARD_BANNER):
            raise DeviceError(
                device,
                f"port {DASHBOARD_PORT} is not a UR dashboard ({banner!r})",
                "Check the arm's address in the hardware file.",
            )
        facts = ControllerFacts(banner, line("PolyscopeVersion"), line("get serial number"))
        return facts
