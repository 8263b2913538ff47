"""slowfeat for Python: the planar UR10 twin, slow features and the Q-network (docs/python.md).

    import slowfeat
    env = slowfeat.TwinEnv("primary", seed=0)
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

TwinEnv and TwinVecEnv follow Gymnasium's Env / VectorEnv API shape without depending on
Gymnasium; slowfeat.features holds PCA, SFA and IncSFA; QNetwork runs PyTorch-trained weights.
Errors from the C++ core arrive as Python exceptions carrying its message (ValueError for bad
arguments, RuntimeError otherwise); long calls release the GIL.
"""

from . import features, spaces
from ._native import (FRAME_SHAPE, MAX_STEPS, NUM_ACTIONS, QNetwork, __version__, load_configs,
                      sample_config_sets, sample_configs, save_configs)
from ._native import TwinEnv as _TwinEnv
from ._native import TwinVecEnv as _TwinVecEnv

__all__ = ["TwinEnv", "TwinVecEnv", "QNetwork", "features", "spaces", "sample_configs",
           "sample_config_sets", "save_configs", "load_configs", "NUM_ACTIONS", "MAX_STEPS",
           "FRAME_SHAPE", "__version__"]


class _EnvShape:
    """What Gymnasium's Env and VectorEnv have besides reset/step/render."""

    spec = None

    @property
    def unwrapped(self):
        return self

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class TwinEnv(_EnvShape, _TwinEnv):
    __doc__ = _TwinEnv.__doc__

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    render_mode = "rgb_array"
    reward_range = (-float("inf"), float("inf"))

    def __init__(self, task="primary", configs=None, seed=0):
        super().__init__(task, configs, seed)
        self.observation_space = spaces.Box(0, 255, FRAME_SHAPE, "uint8")
        self.action_space = spaces.Discrete(NUM_ACTIONS)

    def __repr__(self):
        return f"TwinEnv(task={self.task!r}, seed={self.seed}, configs={'sampled' if self.configs is None else len(self.configs)})"


class TwinVecEnv(_EnvShape, _TwinVecEnv):
    __doc__ = _TwinVecEnv.__doc__

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": "next_step"}
    render_mode = "rgb_array"

    def __init__(self, num_envs, task="primary", configs=None, seed=0, threads=1, copy=True):
        super().__init__(num_envs, task, configs, seed, threads, copy)
        self.single_observation_space = spaces.Box(0, 255, FRAME_SHAPE, "uint8")
        self.single_action_space = spaces.Discrete(NUM_ACTIONS)
        self.observation_space = spaces.Box(0, 255, (num_envs,) + FRAME_SHAPE, "uint8")
        self.action_space = spaces.MultiDiscrete([NUM_ACTIONS] * num_envs)

    def close(self):
        _TwinVecEnv.close(self)

    def __repr__(self):
        return f"TwinVecEnv(num_envs={self.num_envs}, task={self.task!r}, threads={self.threads}, copy={self.copy})"
