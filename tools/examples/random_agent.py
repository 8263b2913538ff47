#!/usr/bin/env python3
"""A uniformly random agent in the twin, written the Gymnasium way.

    PYTHONPATH=build/host/python /usr/bin/python3 tools/examples/random_agent.py --episodes 3

Prints, per episode, its length, return and the share of the start-goal distance it covered
(the paper's "percentage of path covered", SPEC section 6), then a batched run of the same
policy in TwinVecEnv; --frame PATH saves the last frame as an .npy array.
"""

import argparse

import numpy as np

import slowfeat


def path_covered(d_start, d_end, reached):
    return 100.0 if reached else float(np.clip(100.0 * (d_start - d_end) / d_start, 0.0, 100.0))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="primary", choices=["primary", "secondary"])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--envs", type=int, default=8, help="environments of the batched run (0: skip it)")
    parser.add_argument("--frame", help="write the last frame here (.npy)")
    args = parser.parse_args()

    env = slowfeat.TwinEnv(args.task, seed=args.seed)  # a fresh sampled configuration per episode
    env.action_space.seed(args.seed)
    for _ in range(args.episodes):
        obs, info = env.reset()
        d_start, total = info["d_tip_goal"], 0.0
        while True:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            total += reward
            if terminated or truncated:
                break
        print(f"episode {env.episode}: {info['step']} steps, return {total:+.3f}, path covered "
              f"{path_covered(d_start, info['d_tip_goal'], terminated):5.1f} %"
              f"{' (goal reached)' if terminated else ''}")
    if args.frame:
        np.save(args.frame, obs)

    if args.envs > 0:
        vec = slowfeat.TwinVecEnv(args.envs, args.task, seed=args.seed, threads=2)
        vec.action_space.seed(args.seed)
        obs, infos = vec.reset()
        ended = 0
        for _ in range(slowfeat.MAX_STEPS):
            obs, rewards, terminated, truncated, infos = vec.step(vec.action_space.sample())
            ended += int(np.count_nonzero(terminated | truncated))
        print(f"TwinVecEnv({args.envs}): {slowfeat.MAX_STEPS} steps of {args.envs} environments, {ended} episodes "
              f"ended, batch obs {obs.shape} {obs.dtype}")


if __name__ == "__main__":
    main()
