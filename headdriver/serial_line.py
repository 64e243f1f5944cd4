"""One ASCII line protocol over a pyserial URL, shared by the cell's serial devices: a command
line in, one reply line out. Every failure is a :class:`~headdriver.device.DeviceError`: no
reply is a timeout, a reply that does not parse is garbled, a lost port is a timeout too.
Queries are retried a bounded number of times; commands never (a repeated move is a move)."""

from __future__ import annotations

import termios
import threading
from collections.abc import Callable
from typing import Any, TypeVar

import serial

from headdriver.device import DeviceError, DeviceTimeoutError, GarbledReplyError

T = TypeVar("T")
PORT_ERRORS = (serial.SerialException, OSError, termios.error)
"""What a lost port raises: pyserial's own error, the OS's, and termios' on a pty."""
MAX_REPLY_BYTES = 256


class DeviceRefusedError(DeviceError):
    """The device understood the command and refused it (``ERR <code> <reason>``)."""

    def __init__(self, device: str, code: str, reason: str) -> None:
        super().__init__(
            device,
            f"refused the command ({code}: {reason})",
            "See the device's manual for the code.",
        )
        self.code = code


class SerialLine:
    """The line to one device at ``url`` (a port such as ``/dev/ttyUSB0``, ``socket://host:port``
    or a pty's path). ``reply_timeout_s`` bounds each reply; ``query_retries`` extra attempts
    are made for a query whose reply was lost or garbled. The constructor does no I/O."""

    def __init__(
        self,
        device: str,
        url: str,
        *,
        baudrate: int = 115200,
        reply_timeout_s: float = 0.5,
        query_retries: int = 2,
        opener: Callable[..., Any] = serial.serial_for_url,
    ) -> None:
        self.device, self.url, self.baudrate = device, url, baudrate
        self.reply_timeout_s, self.query_retries = reply_timeout_s, query_retries
        self._opener = opener
        self._port: Any = None
        self._lock = threading.Lock()

    def open(self) -> None:
        """Open the port; DeviceTimeoutError naming the URL where it cannot be opened."""
        try:
            self._port = self._opener(
                self.url, baudrate=self.baudrate, timeout=self.reply_timeout_s
            )
        except (serial.SerialException, OSError, ValueError) as exc:
            raise DeviceTimeoutError(
                self.device,
                f"cannot open {self.url} ({exc})",
                "Check the cable, the power and the port in the hardware file.",
            ) from None

    def close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except PORT_ERRORS:
                pass

    def command(self, text: str) -> None:
        """Send ``text`` once and expect ``OK``; DeviceRefusedError for ``ERR ...``."""
        reply = self._exchange(text)
        if reply != "OK":
            raise GarbledReplyError(
                self.device, f"answered {reply!r} to {text!r}, not OK", _NOISE_FIX
            )

    def query(self, text: str, parse: Callable[[list[str]], T], keyword: str) -> T:
        """Send ``text``, expect ``KEYWORD value...`` and return ``parse(values)``; a lost or
        garbled reply is asked again up to ``query_retries`` times."""
        for attempt in range(self.query_retries + 1):
            try:
                return self._parsed(self._exchange(text), parse, keyword)
            except (DeviceTimeoutError, GarbledReplyError):
                if attempt == self.query_retries or self._port is None:
                    raise
        raise AssertionError("unreachable")

    def _parsed(self, reply: str, parse: Callable[[list[str]], T], keyword: str) -> T:
        words = reply.split()
        if not words or words[0] != keyword:
            raise GarbledReplyError(
                self.device, f"answered {reply!r}, expected {keyword} ...", _NOISE_FIX
            )
        try:
            return parse(words[1:])
        except (ValueError, IndexError, KeyError) as exc:
            raise GarbledReplyError(
                self.device, f"answered {reply!r} ({exc})", _NOISE_FIX
            ) from None

    def _exchange(self, text: str) -> str:
        if self._port is None:
            raise DeviceTimeoutError(
                self.device, f"{self.url} is not open", "Connect the device first."
            )
        with self._lock:
            try:
                self._port.reset_input_buffer()
                self._port.write(text.encode("ascii") + b"\n")
                raw = self._port.readline(MAX_REPLY_BYTES)
            except PORT_ERRORS as exc:
                self.close()
                raise DeviceTimeoutError(
                    self.device,
                    f"lost {self.url} ({exc})",
                    "Check that the cable is plugged in, then reconnect.",
                ) from None
        return self._decoded(raw, text)

    def _decoded(self, raw: bytes, text: str) -> str:
        if not raw:
            raise DeviceTimeoutError(
                self.device,
                f"did not answer {text!r} within {self.reply_timeout_s:g} s",
                "Check the power, the cable and the port.",
            )
        if not raw.endswith(b"\n"):
            raise GarbledReplyError(
                self.device, f"sent a partial reply {raw!r} to {text!r}", _NOISE_FIX
            )
        try:
            reply = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise GarbledReplyError(
                self.device, f"sent bytes that are not text {raw!r}", _NOISE_FIX
            ) from None
        if reply.startswith("ERR"):
            code, _, reason = reply[3:].strip().partition(" ")
            raise DeviceRefusedError(self.device, code or "?", reason or "no reason given")
        return reply


_NOISE_FIX = "Check the cable's shielding and the baud rate in the hardware file."
