"""The errors and the warning of axxb.detect (the image front end).

    axxb.Error
    +-- DetectError                root of what axxb.detect raises on purpose
        +-- InputFileError         (also ValueError) a CAMERA, TARGET or ROBOT file that
        |                          cannot be used at all: the command exits 2
        +-- ImageError             one image (or one robot line) that gives no pose: it
                                   is skipped by detect_poses, raised by detect_target

DetectWarning (a UserWarning) is what detect_poses issues, by default, for each image or
robot line it skips; str() is the command's stderr line.
"""
from __future__ import annotations

from typing import Any, Optional

from ._errors import Error

__all__ = ["DetectError", "InputFileError", "ImageError", "DetectWarning", "SKIP_KINDS",
           "PROG"]

#: The command's name, the prefix of its messages.
PROG = "axxb-detect"

#: Why an image or a robot line is skipped (ImageError.kind, DetectWarning.kind).
SKIP_KINDS = (
    "bad_robot_line",   # a ROBOT line that is not "name x y z qx qy qz qw"
    "duplicate",        # a second ROBOT line naming an image already named
    "no_image",         # a ROBOT line whose image does not exist or was not given
    "no_robot_line",    # an image given on the command line that no ROBOT line names
    "unreadable",       # the file exists but OpenCV cannot decode it as an image
    "size_mismatch",    # the image's size is not the camera's width x height
    "not_found",        # the target was not found in the image
    "over_threshold",   # the pose's reprojection RMS is over max_rms_px
    "ambiguous",        # the two planar solutions fit about equally (reject_ambiguous)
)


class DetectError(Error):
    """Root of the exceptions of axxb.detect."""


class InputFileError(DetectError, ValueError):
    """A camera, target or robot file that cannot be read or does not describe what it
    should. Attributes path (the file, or None for a mapping given in code) and line
    (1-based, or None)."""

    def __init__(self, message: str, *, path: Optional[str] = None,
                 line: Optional[int] = None) -> None:
        where = path or "<target>"
        if line is not None:
            where += f":{line}"
        super().__init__(f"{where}: {message}", argument=path)
        self.path = path
        self.line = line
        self.reason = message


class ImageError(DetectError):
    """An image (or a robot line) that gives no pose. Attributes name (the image, or
    "ROBOT:LINE" for a robot line), kind (one of SKIP_KINDS) and reason (the sentence)."""

    def __init__(self, name: str, kind: str, reason: str) -> None:
        super().__init__(f"{name}: {reason}")
        self.name = name
        self.kind = kind
        self.reason = reason


class DetectWarning(UserWarning):
    """An image or robot line skipped by detect_poses (or an ambiguous pose kept).
    str() is the command's report, "axxb-detect: <name>: <reason>"."""

    def __init__(self, name: str, kind: str, reason: str) -> None:
        super().__init__(f"{PROG}: {name}: {reason}")
        self.name = name
        self.kind = kind
        self.reason = reason

    def __reduce__(self) -> Any:
        # pickle calls cls(*self.args), and args holds the message only (as StreamWarning)
        return (type(self), (self.name, self.kind, self.reason), self.__dict__)
