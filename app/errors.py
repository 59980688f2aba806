"""One root exception per project, a subclass per area.

Input problems subclass ``ValueError`` as well, so callers that only know the standard library still catch
them; the HTTP layer maps each class to a status code in one place.
"""

from __future__ import annotations


class RetargetError(Exception):
    """Root of every error this package raises on purpose."""


class InvalidInput(RetargetError, ValueError):
    """Keypoints, joint angles or files that cannot be used: the message names the field and the problem."""


class ConfigError(RetargetError, ValueError):
    """A robot config that is malformed or names links/joints the URDF does not have."""


class UnknownRobot(ConfigError, LookupError):
    """A config name that is neither in ``models/`` nor a readable path; the message lists the known names."""


class UrdfMissing(ConfigError):
    """A config whose URDF the user brings (``${urdf_dir}/…``) where that URDF is not: the message names the
    file expected and how to say where it is."""


class InvalidImage(InvalidInput):
    """Bytes that are not a decodable JPEG/PNG image, or an image outside the size limits."""


class MissingInput(InvalidInput):
    """A mapper needs a part of the human hand (keypoints, joint angles, fingertip poses) the input lacks."""


class StorageError(RetargetError, OSError):
    """What was to be stored could not be written (an unwritable directory, a full disk); nothing was stored."""


class UnknownCalibration(RetargetError, LookupError):
    """A calibration id that no stored calibration has."""


class UnknownRecording(RetargetError, LookupError):
    """A recording id, or an episode index in one, that no stored recording has."""


class MissingExtra(RetargetError, ImportError):
    """A feature whose packages are an optional extra that is not installed: the message names the extra."""
