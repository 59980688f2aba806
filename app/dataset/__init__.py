"""Dataset-scale retargeting: many videos, one task each, on a local process pool or a Ray cluster.

- ``tasks``: the videos a directory or a list names, their output names, whether each is done;
- ``trajectory``: one video's frames → detections and commands, as ``handretarget video`` writes them;
- ``worker``: ``process_video``, one task → its output, the same function on either executor;
- ``executors``: the process pool and Ray, behind one interface;
- ``run``: resume, retry and progress; ``lerobot``: the finished videos as one LeRobot dataset;
- ``summary``: the table and the JSON line.
"""
