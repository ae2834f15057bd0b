"""Gymnasium ids for every environment plugin the package loads, so that
``gymnasium.make("priorlab/left_turn-v0")`` works as it does for any other suite.

The id is ``priorlab/<plugin name>-v<major>``, with <major> the major version of the plugin's
library (``env_sumo 0.1.0`` gives ``-v0``, ``env_classic 1.0.0`` ``-v1``): a library whose
environments change incompatibly bumps its major version, and with it the id. ``import priorlab``
registers them when gymnasium is importable; ``register_envs()`` does it on demand (after more
plugins were put on PRIORLAB_PLUGIN_PATH, or with another namespace) and returns the ids.
Keyword arguments of ``gymnasium.make`` reach ``priorlab.make``: ``config`` (the plugin's config
block) and ``render_size``. No ``max_episode_steps`` is registered: every plugin has its own time
cap and reports it as ``truncated``.
"""
import re

_ID = re.compile(r"^[\w:.-]+$")


def env_id(name, library_version, namespace="priorlab"):
    """The gymnasium id of environment plugin `name` from a library of version `library_version`
    ("0.1.0" gives -v0)."""
    major = str(library_version).split(".")[0]
    if not major.isdigit():
        raise ValueError("environment plugin '%s': library version '%s' has no major number" % (name, library_version))
    if not _ID.match(name):
        raise ValueError("environment plugin '%s' has no valid gymnasium name" % name)
    return "%s/%s-v%s" % (namespace, name, major)


def make_registered(name, config=None, render_size=(640, 480), render_mode=None):
    """What a registered id makes: priorlab.make(name, config), rendering rgb_array only."""
    if render_mode not in (None, "rgb_array"):
        raise ValueError("render_mode '%s': priorlab environments render rgb_array only" % render_mode)
    from . import make
    return make(name, config, render_size=render_size)


def register_envs(namespace="priorlab", gymnasium_module=None):
    """Registers every loaded environment plugin with gymnasium under `namespace`; returns the ids.
    An id already registered is left as it is. Raises ImportError without gymnasium."""
    if gymnasium_module is None:
        import gymnasium as gymnasium_module
    from . import components
    registry = getattr(gymnasium_module, "registry", {})
    ids = []
    for c in components("environment"):
        gid = env_id(c["name"], c["library_version"], namespace)
        if gid not in registry:
            gymnasium_module.register(id=gid, entry_point="priorlab.registration:make_registered",
                                      kwargs={"name": c["name"]})
        ids.append(gid)
    return ids
