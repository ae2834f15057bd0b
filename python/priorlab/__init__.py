"""priorlab from Python: any environment plugin the host can load, with the Gymnasium API, and
the files priorlab writes (demonstrations, run folders) as pandas frames.

    import priorlab
    env = priorlab.make("left_turn", {"reward": "shaped"})
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

libsumo holds one simulation per process: one live SUMO environment per process (a second one
takes the simulation over). For several, use priorlab.vector.SubprocVectorEnv, which runs one
environment per subprocess. With gymnasium importable, every environment plugin is also
registered as gymnasium id "priorlab/<name>-v<major>" (priorlab.register_envs). docs/python.md has
the rest.
"""
import os as _os

from . import _priorlab

__all__ = ["make", "components", "plugin_folders", "Env", "demos", "runs", "vector", "register_envs"]


def plugin_folders():
    """The plugin folders this package loads: the one beside it (in the build tree,
    build/python/priorlab -> build/lib/priorlab/plugins; in an install,
    P/lib/python3/dist-packages/priorlab -> P/lib/priorlab/plugins), then PRIORLAB_PLUGIN_PATH's."""
    here = _os.path.dirname(_os.path.abspath(__file__))
    folders = []
    for relative in (("..", "..", "lib", "priorlab", "plugins"), ("..", "..", "..", "priorlab", "plugins")):
        candidate = _os.path.normpath(_os.path.join(here, *relative))
        if _os.path.isdir(candidate):
            folders.append(candidate)
            break
    folders += [p for p in _os.environ.get("PRIORLAB_PLUGIN_PATH", "").split(":") if p]
    return folders


_loaded = False


def _ensure_plugins():
    global _loaded
    if not _loaded:
        errors = _priorlab.load_plugins(plugin_folders())
        _loaded = True
        for e in errors:
            import warnings
            warnings.warn("priorlab: " + e)


def components(kind=None):
    """The loaded components (kind, name, description, library, library_version, schema), as `priorlab plugins` lists them."""
    import json
    _ensure_plugins()
    out = []
    for c in _priorlab.components():
        if kind is None or c["kind"] == kind:
            c = dict(c)
            c["schema"] = json.loads(c["schema"])
            out.append(c)
    return out


from .env import Env  # noqa: E402  (needs _ensure_plugins)
from . import demos, runs, vector  # noqa: E402
from .registration import register_envs  # noqa: E402
from .spaces import HAVE_GYMNASIUM as _HAVE_GYMNASIUM  # noqa: E402


def make(name, config=None, render_size=(640, 480)):
    """An environment plugin's environment with the Gymnasium API (priorlab.Env). `config` is its
    config block without the name (defaults from its schema; a bad key is a ValueError naming it)."""
    return Env(name, config, render_size=render_size)


if _HAVE_GYMNASIUM:  # pragma: no cover - depends on the machine
    try:
        register_envs()
    except Exception as _e:  # a broken plugin folder must not break the import
        import warnings
        warnings.warn("priorlab: gymnasium ids not registered: %s" % _e)
