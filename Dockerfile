# handretarget: the retargeter, its CLI and its HTTP/WebSocket service in one image.
#   docker build -t handretarget .
#   docker run --rm -p 8000:8000 -e HANDRETARGET_TOKEN=change-me handretarget   # the service on port 8000
#   docker run --rm handretarget handretarget demo     # the offline demo
#   docker run --rm -v "$PWD:/data" handretarget handretarget retarget /data/in.npz -o /data/out.npz
#   docker run --rm -v ~/dex-urdf/robots/hands:/urdf:ro -e HANDRETARGET_URDF_DIR=/urdf -e HANDRETARGET_TOKEN=… \
#       -p 8000:8000 handretarget          # the hands whose URDFs you bring (inspire_right, shadow_right, …)

# Python 3.11: mediapipe 0.10.21 ships wheels for it; slim keeps the image small.
FROM python:3.11-slim

# No pip cache in the layers; unbuffered output so the demo's lines and progress bars show as they happen.
ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PYTHONUNBUFFERED=1

# mediapipe imports OpenCV, which loads libGL and GLib at import time; the slim image has neither.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libgl1 libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /app

# The heavy, rarely changing pins first, in their own layer, so editing the code does not reinstall them:
# torch as tested; numpy<2 because mediapipe 0.10.21 is built against numpy 1.x; mediapipe 0.10.21 is the
# last release whose wheel carries the hand-landmark models. (The default Linux torch wheel brings CUDA
# libraries the CPU solver never uses; a smaller image would install torch from a CPU-only wheel index first.)
RUN pip install torch==2.13.0 'numpy<2' mediapipe==0.10.21

# Only what the package is built from, named one by one so a local .venv or out/ never enters the image:
# the code, the robot configs and URDFs they point to, the generated fixtures (the demo's input when
# shared/ is absent, as it is here) and the three files setuptools reads.
COPY pyproject.toml setup.py README.md ./
COPY app ./app
COPY models ./models
COPY urdf ./urdf
COPY fixtures ./fixtures

# Installed as a user installs it, with the viewer and export extras (ray is left out: a cluster installs it): the configs, URDFs and fixtures
# are package data inside site-packages/handretarget, so the image needs no checkout beside it.
RUN pip install '.[viewer,export]'

# The numba kernels compile on the first solve and cache beside handretarget/solver/ (writable here), so only
# the first run of a container pays for the compilation.
# Inside a container the service must listen on 0.0.0.0 to be reachable, and any address but 127.0.0.1
# needs a bearer token: the server refuses to start without HANDRETARGET_TOKEN (pass it with -e).
EXPOSE 8000
CMD ["handretarget", "serve", "--host", "0.0.0.0", "--port", "8000"]
