"""Input devices, one file each (``base.py`` says what a device is). Every module in this folder is imported
here and its ``Device`` subclasses registered by ``kind``, so a new device is one new file: the service's
``hand`` messages and ``POST /v1/hand``, ``handretarget retarget`` of a .jsonl of readings and the recordings
take it without a change."""

from __future__ import annotations

import importlib
import pkgutil

from handretarget.errors import InvalidInput
from handretarget.human.devices.base import Device, DeviceOptions, Reading, Side

__all__ = ["DEVICES", "Device", "DeviceOptions", "Reading", "device_class", "open_device"]


def _found() -> dict[str, type[Device]]:
    for module in pkgutil.iter_modules(__path__):
        if module.name != "base":
            importlib.import_module(f"{__name__}.{module.name}")
    devices: dict[str, type[Device]] = {}
    for cls in Device.__subclasses__():
        if cls.kind in devices:
            raise RuntimeError(f"two input devices of kind {cls.kind!r}: {devices[cls.kind]} and {cls}")
        devices[cls.kind] = cls
    return dict(sorted(devices.items()))


DEVICES = _found()


def device_class(kind: str) -> type[Device]:
    """The device of ``kind``; InvalidInput naming the kinds there are."""
    if kind not in DEVICES:
        raise InvalidInput(f"device: {kind!r} is not one of {list(DEVICES)}")
    return DEVICES[kind]


def open_device(kind: str, side: Side, options: DeviceOptions | None = None) -> Device:
    """A new device of ``kind`` for one ``side``'s hand; InvalidInput naming the kinds there are."""
    return device_class(kind)(side, options)
