"""slowfeat.TwinEnv / TwinVecEnv: the Gymnasium API shape, bit equality with `slowfeat rollout`,
the views TwinVecEnv(copy=False) promises, and errors for bad arguments."""

import os
import unittest

import numpy as np

import slowfeat
from support import DATA, ScratchTestCase, run_cli

INFO_KEYS = {"step", "episode", "tip", "goal", "obstacle", "obstacle_angle", "joints", "d_tip_goal",
             "d_tip_obstacle", "clearance", "path_blocked", "distractors"}
ROLLOUT_CONFIGS = os.path.join(DATA, "sim", "rollout_configs_primary.json")
ROLLOUT_ACTIONS = os.path.join(DATA, "sim", "rollout_actions_2x200.npy")  # goal reached; truncated


class ApiShape(unittest.TestCase):
    def test_reset_and_step_return_gymnasium_tuples(self):
        env = slowfeat.TwinEnv("primary", seed=3)
        obs, info = env.reset()
        self.assertIsInstance(obs, np.ndarray)
        self.assertEqual((obs.shape, obs.dtype), ((64, 64, 3), np.uint8))
        self.assertEqual(set(info), INFO_KEYS)
        self.assertEqual(info["step"], 0)
        self.assertEqual(len(info["joints"]), 6)
        self.assertEqual(np.shape(info["distractors"]), (3, 2))
        self.assertIsInstance(info["path_blocked"], bool)
        obs2, reward, terminated, truncated, info2 = env.step(2)
        self.assertEqual(obs2.shape, (64, 64, 3))
        self.assertIsInstance(reward, float)
        self.assertIsInstance(terminated, bool)
        self.assertIsInstance(truncated, bool)
        self.assertEqual(info2["step"], 1)
        self.assertTrue(np.array_equal(env.render(), obs2))
        self.assertFalse(np.shares_memory(env.render(), obs2), "render() returns a new array")

    def test_spaces_are_described_without_gymnasium(self):
        env = slowfeat.TwinEnv()
        self.assertEqual(env.observation_space.shape, (64, 64, 3))
        self.assertEqual(env.observation_space.dtype, np.uint8)
        self.assertEqual((env.observation_space.low.min(), env.observation_space.high.max()), (0, 255))
        self.assertEqual(env.action_space.n, 9)
        obs, _ = env.reset()
        self.assertTrue(env.observation_space.contains(obs))
        env.action_space.seed(1)
        a = env.action_space.sample()
        self.assertTrue(env.action_space.contains(a))
        self.assertFalse(env.action_space.contains(9))
        self.assertEqual(env.metadata["render_modes"], ["rgb_array"])

    def test_an_episode_truncates_at_200_steps_and_then_refuses_to_step(self):
        env = slowfeat.TwinEnv("secondary", seed=0)
        env.reset()
        for t in range(1, 201):
            _, _, terminated, truncated, info = env.step(8)  # no-op: never reaches the goal
            self.assertFalse(terminated)
            self.assertEqual(truncated, t == 200)
        with self.assertRaisesRegex(RuntimeError, "the episode has ended; call reset"):
            env.step(0)

    def test_sampled_episodes_are_the_sampler_stream_and_reset_seed_restarts_it(self):
        env = slowfeat.TwinEnv("secondary", seed=7)
        expected = slowfeat.sample_configs("secondary", 3, 7)
        for e in range(3):
            env.reset()
            self.assertEqual((env.episode, env.episode_seed), (e, 7 + e))
            self.assertEqual(env.config, expected[e])
        obs_a, _ = env.reset(seed=7)
        self.assertEqual((env.episode, env.config), (0, expected[0]))
        obs_b, _ = slowfeat.TwinEnv("secondary", seed=7).reset()
        self.assertTrue(np.array_equal(obs_a, obs_b))

    def test_configs_are_json_dicts_played_in_turn(self):
        configs = slowfeat.sample_configs("primary", 2, 5)
        self.assertEqual(set(configs[0]), {"task", "tip_start", "goal", "obstacle_position", "obstacle_angle",
                                           "distractors", "distractor_colour_seed"})
        env = slowfeat.TwinEnv("primary", configs=configs, seed=1)
        self.assertEqual(env.configs, configs)
        played = [env.reset()[1]["goal"] for _ in range(3)]
        self.assertEqual(played, [tuple(configs[i % 2]["goal"]) for i in range(3)])
        env.reset(options={"config_index": 1})
        self.assertEqual(env.config, configs[1])
        other = slowfeat.sample_configs("primary", 3, 9)[2]
        env.reset(options={"config": other})
        self.assertEqual(env.config, other)

    def test_config_sets_are_disjoint(self):
        sets = slowfeat.sample_config_sets("primary", 3, 20, n_validation=10, n_test=10)
        self.assertEqual([len(sets[k]) for k in ("train", "validation", "test")], [20, 10, 10])
        goals = [tuple(c["goal"]) for k in sets for c in sets[k]]
        self.assertEqual(len(set(goals)), len(goals))

    def test_configs_file_round_trip(self):
        import tempfile
        configs = slowfeat.sample_configs("secondary", 2, 1)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "c.json")
            slowfeat.save_configs(path, "secondary", configs)
            self.assertEqual(slowfeat.load_configs(path), ("secondary", configs))
            env = slowfeat.TwinEnv("secondary", configs=path)
            self.assertEqual(env.configs, configs)


class MatchesRolloutProgram(ScratchTestCase):
    """`slowfeat rollout` replays actions through the C++ Env; the Python env must give the same bits."""

    def rollout(self, seed):
        out = os.path.join(self.dir, "rollout")
        run_cli("rollout", "--task", "primary", "--configs", ROLLOUT_CONFIGS, "--actions", ROLLOUT_ACTIONS,
                "--out", out, "--seed", seed)
        return {f[:-4]: np.load(os.path.join(out, f)) for f in os.listdir(out)}

    def test_twin_env_reproduces_the_rollout_bit_for_bit(self):
        cli = self.rollout(seed=5)
        actions = np.load(ROLLOUT_ACTIONS)
        env = slowfeat.TwinEnv("primary", configs=ROLLOUT_CONFIGS, seed=5)
        rec = {k: [] for k in ("frames", "reward", "terminated", "truncated", "step", "episode", "tip", "goal",
                               "obstacle", "obstacle_angle", "joints", "d_tip_goal", "d_tip_obstacle",
                               "clearance", "path_blocked", "distractors")}

        def add(obs, reward, terminated, truncated, info):
            rec["frames"].append(obs)
            rec["reward"].append(reward)
            rec["terminated"].append(terminated)
            rec["truncated"].append(truncated)
            for k in INFO_KEYS:
                rec[k].append(info[k])

        for row in actions:
            obs, info = env.reset()
            self.assertEqual(env.episode, info["episode"])
            add(obs, 0.0, False, False, info)
            for a in row:
                if a < 0:
                    break
                add(*env.step(int(a)))
        self.assertTrue(any(rec["terminated"]) and any(rec["truncated"]), "both ends of an episode are covered")
        dtypes = {"frames": np.uint8, "reward": np.float64, "terminated": bool, "truncated": bool, "step": np.int32,
                  "episode": np.int32, "path_blocked": bool}
        for k, values in rec.items():
            self.assertBitsEqual(np.array(values, dtype=dtypes.get(k, np.float64)), cli[k], k)

    def test_vec_env_reproduces_the_rollout_bit_for_bit(self):
        cli = self.rollout(seed=5)
        actions = np.load(ROLLOUT_ACTIONS)
        vec = slowfeat.TwinVecEnv(2, "primary", configs=ROLLOUT_CONFIGS, seed=5, threads=2)
        obs, infos = vec.reset()
        for i in range(2):
            first = np.flatnonzero(cli["episode"] == i)[0]
            self.assertBitsEqual(obs[i], cli["frames"][first], f"reset frame {i}")
        live = [True, True]
        for t in range(actions.shape[1]):
            obs, reward, terminated, truncated, infos = vec.step(np.where(actions[:, t] < 0, 8, actions[:, t]))
            for i in range(2):
                if not live[i]:
                    continue
                row = np.flatnonzero(cli["episode"] == i)[t + 1]
                self.assertBitsEqual(obs[i], cli["frames"][row], f"env {i} step {t} frame")
                self.assertBitsEqual(reward[i], cli["reward"][row], f"env {i} step {t} reward")
                self.assertBitsEqual(infos["joints"][i], cli["joints"][row], f"env {i} step {t} joints")
                self.assertBitsEqual(infos["distractors"][i], cli["distractors"][row], f"env {i} step {t} distractors")
                self.assertEqual(terminated[i], cli["terminated"][row])
                live[i] = not (terminated[i] or truncated[i])
        self.assertEqual(live, [False, False])


class VecEnv(unittest.TestCase):
    def test_batched_shapes_and_spaces(self):
        vec = slowfeat.TwinVecEnv(4, "secondary", seed=2)
        obs, infos = vec.reset()
        self.assertEqual((obs.shape, obs.dtype), ((4, 64, 64, 3), np.uint8))
        self.assertEqual(set(infos), INFO_KEYS)
        self.assertEqual(infos["joints"].shape, (4, 6))
        self.assertEqual(infos["distractors"].shape, (4, 3, 2))
        self.assertEqual(infos["path_blocked"].dtype, bool)
        self.assertEqual(infos["episode"].tolist(), [0, 1, 2, 3])
        obs, rewards, terminated, truncated, infos = vec.step(vec.action_space.sample())
        self.assertEqual((rewards.shape, rewards.dtype), ((4,), np.float64))
        self.assertEqual((terminated.dtype, truncated.dtype), (bool, bool))
        self.assertEqual(vec.observation_space.shape, (4, 64, 64, 3))
        self.assertEqual(vec.single_action_space.n, 9)
        self.assertEqual(vec.action_space.nvec.tolist(), [9] * 4)
        self.assertTrue(np.array_equal(vec.render(), obs))
        self.assertEqual(vec.config(3), slowfeat.sample_configs("secondary", 4, 2)[3])

    def test_vec_episode_e_is_twin_env_episode_e(self):
        vec = slowfeat.TwinVecEnv(3, "primary", seed=4)
        single = slowfeat.TwinEnv("primary", seed=4)
        obs, _ = vec.reset()
        for i in range(3):
            self.assertTrue(np.array_equal(obs[i], single.reset()[0]), i)

    def test_copy_false_returns_read_only_views_of_one_buffer(self):
        vec = slowfeat.TwinVecEnv(2, seed=1, copy=False)
        obs0, infos0 = vec.reset()
        before = obs0.copy()
        obs1, rewards1, _, _, infos1 = vec.step([0, 1])
        self.assertTrue(np.shares_memory(obs0, obs1), "copy=False: obs is the env's own buffer every step")
        self.assertTrue(np.shares_memory(infos0["tip"], infos1["tip"]))
        self.assertFalse(obs1.flags.writeable)
        self.assertFalse(rewards1.flags.writeable)
        self.assertFalse(np.array_equal(obs0, before), "the view shows the latest step")
        with self.assertRaises(ValueError):
            obs1[0, 0, 0, 0] = 1
        # A view keeps the environment's memory alive after the environment is gone.
        del vec
        self.assertEqual(obs1.sum(), obs0.sum())

    def test_copy_true_returns_independent_arrays(self):
        vec = slowfeat.TwinVecEnv(2, seed=1)
        obs0, infos0 = vec.reset()
        obs1, *_ = vec.step([0, 1])
        self.assertFalse(np.shares_memory(obs0, obs1))
        self.assertTrue(obs1.flags.writeable)

    def test_two_threads_give_the_same_batches_as_one(self):
        a = slowfeat.TwinVecEnv(4, seed=6, threads=1)
        b = slowfeat.TwinVecEnv(4, seed=6, threads=2)
        self.assertEqual(b.threads, 2)
        a.reset(), b.reset()
        rng = np.random.default_rng(0)
        for _ in range(50):
            acts = rng.integers(0, 9, size=4)
            ra, rb = a.step(acts), b.step(acts)
            for x, y in zip(ra[:4], rb[:4]):
                self.assertTrue(np.array_equal(x, y))


class BadArguments(unittest.TestCase):
    def test_errors_carry_the_cpp_message(self):
        with self.assertRaisesRegex(ValueError, "task: unknown task 'tertiary'"):
            slowfeat.TwinEnv("tertiary")
        env = slowfeat.TwinEnv()
        with self.assertRaisesRegex(RuntimeError, r"reset\(\) has not been called"):
            env.step(0)
        env.reset()
        with self.assertRaisesRegex(ValueError, "Env::step: action 9 outside 0..8"):
            env.step(9)
        with self.assertRaises(TypeError):
            env.step(1.5)

    def test_bad_configurations_name_the_field(self):
        with self.assertRaisesRegex(ValueError, r"configs\[0\]\.tip_start: missing"):
            slowfeat.TwinEnv("primary", configs=[{"task": "primary"}])
        config = slowfeat.sample_configs("primary", 1, 0)[0]
        config["goal"] = [0.9, 0.0]
        with self.assertRaisesRegex(ValueError, r"configs\[0\]\.goal"):
            slowfeat.TwinEnv("primary", configs=[config])
        with self.assertRaisesRegex(ValueError, r"configuration for a secondary environment"):
            slowfeat.TwinEnv("secondary", configs=slowfeat.sample_configs("primary", 1, 0))
        with self.assertRaisesRegex(RuntimeError, "no-such-file.json"):
            slowfeat.TwinEnv("primary", configs="/nonexistent/no-such-file.json")
        with self.assertRaises(TypeError):
            slowfeat.TwinEnv("primary", configs=42)

    def test_bad_reset_options(self):
        env = slowfeat.TwinEnv("primary", configs=slowfeat.sample_configs("primary", 2, 0))
        with self.assertRaisesRegex(ValueError, "unknown option 'bogus'"):
            env.reset(options={"bogus": 1})
        with self.assertRaisesRegex(IndexError, r"config_index'\] = 2 outside 0..1"):
            env.reset(options={"config_index": 2})
        self.assertIsNone(env.episode, "a refused reset changes nothing")
        with self.assertRaisesRegex(ValueError, "needs an environment made with configs"):
            slowfeat.TwinEnv().reset(options={"config_index": 0})

    def test_bad_vec_env_calls(self):
        with self.assertRaisesRegex(ValueError, "num_envs must be at least 1"):
            slowfeat.TwinVecEnv(0)
        vec = slowfeat.TwinVecEnv(2)
        with self.assertRaisesRegex(RuntimeError, r"call reset\(\) first"):
            vec.step([0, 0])
        vec.reset()
        with self.assertRaisesRegex(ValueError, "expected 2 actions"):
            vec.step([0, 0, 0])
        with self.assertRaisesRegex(TypeError, "actions must be integers"):
            vec.step(np.array([0.5, 1.0]))
        with self.assertRaisesRegex(ValueError, "action 9 of environment 1 outside 0..8"):
            vec.step([0, 9])
        with self.assertRaisesRegex(ValueError, "options are not supported"):
            vec.reset(options={"config_index": 0})
        vec.close()
        with self.assertRaisesRegex(RuntimeError, "closed"):
            vec.step([0, 0])


if __name__ == "__main__":
    unittest.main()
