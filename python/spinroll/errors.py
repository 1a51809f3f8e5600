"""Exceptions raised by spinroll: where (file, line, column) and what is wrong."""


class SpinrollError(Exception):
    """An error of spinroll's library. ``str(e)`` reads "file:line:column (name): message"."""

    def __init__(self, text, file="", line=0, column=0, column_name="", message=""):
        super().__init__(text)
        self.file = file
        self.line = line
        self.column = column
        self.column_name = column_name
        self.message = message or text


class InvalidDataError(SpinrollError, ValueError):
    """The input is invalid (the command line's exit status 3). For a log given as
    columns, ``file`` is "<columns>" and ``line`` the row, counted from 1."""


class FileError(SpinrollError, OSError):
    """A file could not be opened, read or written (the command line's exit status 1)."""
