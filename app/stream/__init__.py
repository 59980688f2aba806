"""One stream from a hand to the robot, whatever the device and whoever serves it: ``Stream`` owns a stream's
state (the mappers' sessions, the tracking detector, its outputs); ``seen`` is an image's outcome and the one
place that says why an image gave no command; ``outputs`` are where a stream's frames go."""

from handretarget.stream.outputs import CommandOutput, Into, Output, Shown, Written
from handretarget.stream.seen import NO_HAND, Seen, look
from handretarget.stream.stream import Stream

__all__ = ["NO_HAND", "CommandOutput", "Into", "Output", "Seen", "Shown", "Stream", "Written", "look"]
