import os

# MuJoCo picks its offscreen GL backend when first imported; EGL renders on the CPU here.
os.environ.setdefault("MUJOCO_GL", "egl")
