# The image that deploy/rayjob.yaml and deploy/cluster.yaml run: pw_ray, its Python
# dependencies (Ray included) and Mesa's EGL for headless MuJoCo rendering on the CPU.
#   docker build -t pw-ray:latest .            # then tag and push it where your cluster pulls from
# Without Docker Hub, scripts/build-image.sh makes an equivalent base from the Debian mirror and
# passes it as BASE_IMAGE (docs/operations.md). Any base works whose `pip` is a Python 3.11 pip
# outside Debian's externally-managed system Python, on Debian bookworm for the apt step.
ARG BASE_IMAGE=python:3.11-slim
FROM ${BASE_IMAGE}

# Mesa's EGL: MuJoCo renders offscreen with MUJOCO_GL=egl (llvmpipe on CPU nodes, the
# vendor's EGL where a GPU is mapped in), and libGL, which PyOpenGL loads on EGL too.
# The same packages scripts/ensure-system-deps.sh installs.
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 \
    && rm -rf /var/lib/apt/lists/*

# One rasterizer thread per simulator actor (each actor is single-threaded; see docs/operations.md).
ENV MUJOCO_GL=egl \
    PYOPENGL_PLATFORM=egl \
    LP_NUM_THREADS=1 \
    RAY_AUTH_MODE=token \
    PIP_NO_CACHE_DIR=1

WORKDIR /opt/pw_ray
COPY pyproject.toml README.md ./
COPY pw_ray ./pw_ray
RUN pip install .
# The run configs, so `python -m pw_ray bench --config configs/bench/<name>.yaml` works in the image.
COPY configs ./configs
