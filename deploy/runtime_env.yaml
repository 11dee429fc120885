# Ray runtime_env for pw_ray jobs on a cluster whose nodes do not have pw_ray installed:
#   ray job submit --address http://<head>:8265 --working-dir . --runtime-env deploy/runtime_env.yaml -- \
#       python -m pw_ray bench --config configs/bench/full.yaml --out /shared/runs/full
# `--working-dir .` uploads the repository, which puts the pw_ray package on every worker's path;
# `pip` installs its dependencies into the job's environment on each node (Ray itself comes from
# the node). The list is pyproject.toml's dependencies without ray (tests/test_deploy.py keeps
# them equal). Nodes built from the Dockerfile already have all of it: drop `pip` there.
# The nodes still need Mesa's EGL (libegl1 libegl-mesa0 libgl1-mesa-dri libgl1) for headless rendering.
pip:
  - mujoco>=3.3
  - numpy>=1.26
  - httpx>=0.27
  - pydantic>=2.7
  - msgpack>=1.0
  - pyyaml>=6.0
  - pillow>=10.0
  - matplotlib>=3.8
  - rich>=13
env_vars:
  MUJOCO_GL: egl
  PYOPENGL_PLATFORM: egl
  LP_NUM_THREADS: "1"
