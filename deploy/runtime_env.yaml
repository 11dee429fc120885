# Ray runtime_env for pw_ray jobs: `ray job submit --runtime-env deploy/runtime_env.yaml ...`.
# Headless MuJoCo rendering on every worker uses EGL (Mesa's CPU renderer, or a GPU's EGL).
env_vars:
  MUJOCO_GL: egl
  PYOPENGL_PLATFORM: egl
