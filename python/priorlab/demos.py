"""Demonstration files (HDF5, docs/demonstrators.md) as pandas frames, read by the host's own
reader (so every format check and error message is the C++ side's)."""
import numpy as np
import pandas as pd

from . import _priorlab


def load(path, obs=False):
    """One row per demonstrated step: ``episode``, ``step``, the episode's ``flow``, ``seed``,
    ``success``, ``style``, ``scenario``, one column per action dimension (its name, raw units
    as stored, e.g. target_speed_mps), then ``reward`` and ``done`` as the environment gave them
    (``rewards_recomputed`` True where a format 1 file had none: the sparse reward of the episode's
    success, docs/demonstrators.md). ``obs=True`` adds an ``obs`` column holding each frame (a
    numpy array). The file's attributes (env, demonstrator, obs_shape, action bounds, attempts)
    are in ``frame.attrs``. A missing, truncated or foreign file is a ValueError naming it."""
    data = _priorlab.read_demos(str(path), True)
    info = data["info"]
    names = info["action_names"] or ["action_%d" % d for d in range(len(info["action_low"]))]
    parts = []
    for e in data["episodes"]:
        n = e["length"]
        part = pd.DataFrame({
            "episode": np.full(n, e["index"], dtype=np.int64),
            "step": np.arange(n, dtype=np.int64),
            "flow": np.full(n, e["flow"], dtype=np.int64),
            "seed": np.full(n, e["seed"], dtype=np.uint64),
            "success": np.full(n, bool(e["success"])),
            "style": e["style"],
            "scenario": e["scenario"],
        })
        for d, name in enumerate(names):
            part[name] = e["actions"][:, d]
        part["reward"] = e["rewards"]
        part["done"] = e["dones"].astype(bool)
        part["rewards_recomputed"] = bool(e["rewards_recomputed"])
        if obs:
            part["obs"] = list(e["obs"])
        parts.append(part)
    columns = (["episode", "step", "flow", "seed", "success", "style", "scenario"] + list(names) +
               ["reward", "done", "rewards_recomputed"])
    frame = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=columns)
    frame.attrs.update(info)
    return frame


def episodes(path):
    """One row per episode (index, flow, seed, success, length, style, scenario), without frames."""
    data = _priorlab.read_demos(str(path), False)
    frame = pd.DataFrame(data["episodes"], columns=["index", "scenario", "style", "flow", "seed", "success", "length"])
    frame.attrs.update(data["info"])
    return frame
