"""The errors of site files: a malformed file, and a name the file does not have."""

from __future__ import annotations

from cell.fields import FileFieldError


class SiteFileError(FileFieldError):
    """A site file is malformed. The message names the file, the field and what is allowed."""


class UnknownSiteName(KeyError):
    """A wall, section, platform position or lift height that the site file does not have;
    the message names the file and what it does have."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""
