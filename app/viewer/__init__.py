"""The browser viewer (viser): ``viewer`` draws one frame — the robot at a command, the human keypoints, the
colliding links, the joints, the camera image; ``live`` feeds it a session's newest frame; ``playback`` a
recorded trajectory. ``hand_scene`` and ``human_scene`` build the two hands in the scene."""
