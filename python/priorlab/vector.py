"""Several environments at once, one per subprocess (libsumo holds one simulation per process).

    envs = priorlab.vector.SubprocVectorEnv("left_turn", {}, num_envs=2)
    obs, infos = envs.reset(seed=0)          # env i gets episode seed 0 + i
    obs, rewards, terminated, truncated, infos = envs.step(actions)   # actions: (num_envs, n)

An environment whose episode ended is reset at once (Gymnasium's same-step autoreset): its row
of ``obs`` is the new episode's first observation, and ``infos[i]["final_observation"]`` and
``infos[i]["final_info"]`` hold the last step's. Workers are started with the "spawn" method, so
nothing of the parent's simulation is inherited.
"""
import multiprocessing as _mp

import numpy as np


def _worker(conn, name, config, render_size):
    import priorlab
    try:
        env = priorlab.make(name, config, render_size=render_size)
    except Exception as e:  # the parent raises it
        conn.send(("error", "%s: %s" % (type(e).__name__, e)))
        conn.close()
        return
    conn.send(("ok", (env.observation_space, env.action_space, env.priorlab_spec)))
    while True:
        command, arg = conn.recv()
        try:
            if command == "reset":
                conn.send(("ok", env.reset(seed=arg[0], options=arg[1])))
            elif command == "step":
                obs, reward, terminated, truncated, info = env.step(arg)
                if terminated or truncated:
                    final_obs, final_info = obs, info
                    obs, reset_info = env.reset()
                    info = dict(reset_info, final_observation=final_obs, final_info=final_info)
                conn.send(("ok", (obs, reward, terminated, truncated, info)))
            elif command == "render":
                conn.send(("ok", env.render()))
            elif command == "close":
                env.close()
                conn.send(("ok", None))
                conn.close()
                return
        except Exception as e:
            conn.send(("error", "%s: %s" % (type(e).__name__, e)))


class SubprocVectorEnv:
    def __init__(self, name, config=None, num_envs=2, render_size=(640, 480)):
        ctx = _mp.get_context("spawn")
        self.num_envs = num_envs
        self._conns, self._procs = [], []
        for _ in range(num_envs):
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(child, name, config, render_size), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        first = [self._receive(c) for c in self._conns]
        self.single_observation_space, self.single_action_space, self.priorlab_spec = first[0]
        self._closed = False

    @staticmethod
    def _receive(conn):
        status, value = conn.recv()
        if status != "ok":
            raise RuntimeError("priorlab worker: " + value)
        return value

    def _call(self, command, args):
        for conn, arg in zip(self._conns, args):
            conn.send((command, arg))
        return [self._receive(c) for c in self._conns]

    def reset(self, *, seed=None, options=None):
        seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        results = self._call("reset", [(s, options) for s in seeds])
        return np.stack([r[0] for r in results]), [r[1] for r in results]

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)
        results = self._call("step", list(actions))
        obs, rewards, terminated, truncated, infos = zip(*results)
        return (np.stack(obs), np.asarray(rewards, dtype=np.float64), np.asarray(terminated),
                np.asarray(truncated), list(infos))

    def render(self):
        return self._call("render", [None] * self.num_envs)

    def close(self):
        if self._closed:
            return
        self._call("close", [None] * self.num_envs)
        for p in self._procs:
            p.join(timeout=10)
        self._closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
