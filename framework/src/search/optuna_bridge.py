# priorlab's bridge to Optuna for a manifest's sweep.search (docs/manifests.md, "Adaptive search").
# The host runs it as `python3 -c <this file> COMMAND REQUEST`, the request one JSON argument, the
# answer one JSON line on stdout; a failure is one line on stderr and exit code 1. Every call opens the study
# afresh, so that any number of priorlab workers (processes, Slurm array tasks) share one study
# through its storage, and a worker killed between calls loses nothing the storage holds.
import contextlib
import copy
import fcntl
import json
import math
import os
import socket
import sys


def fail(message):
    sys.stderr.write(" ".join(str(message).split()) + "\n")
    sys.exit(1)


try:
    import optuna
except ImportError as e:  # the host says which package to install
    fail("cannot import optuna (%s): install python3-optuna (tools/bootstrap)" % e)

optuna.logging.set_verbosity(optuna.logging.ERROR)
import warnings  # noqa: E402

warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)


def storage_of(search):
    url = search["storage"]
    if "://" in url:
        return url
    # JournalFileOpenLock: an O_EXCL lock file, which works on the shared file systems of a
    # cluster, where the default symlink lock may not.
    lock = optuna.storages.JournalFileOpenLock(url)
    return optuna.storages.JournalStorage(optuna.storages.JournalFileStorage(url, lock_obj=lock))


@contextlib.contextmanager
def claim_lock(search):
    # Counting the study's trials and asking for new ones is one step under this lock, so that
    # workers started together never ask for more trials than the search has.
    fd = os.open(search["lock"], os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def sampler_of(search, existing):
    s = search["sampler"]
    # Each call builds its sampler again: seeded with the base seed plus the number of trials the
    # study already has, the sequence of proposals is the same on every rerun of one worker, and
    # two workers never draw with the same seed.
    seed = None if s.get("seed") is None else int(s["seed"]) + existing
    if s["name"] == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=int(s.get("startup_trials", 10)),
                                      constant_liar=True)


def open_study(search, existing=0):
    return optuna.create_study(study_name=search["study"], storage=storage_of(search),
                               direction=search["direction"], sampler=sampler_of(search, existing),
                               load_if_exists=True)


def suggest(trial, name, p):
    if "choices" in p:
        return trial.suggest_categorical(name, p["choices"])
    if p["type"] == "int":
        return trial.suggest_int(name, int(p["low"]), int(p["high"]), step=int(p.get("step", 1)),
                                 log=bool(p.get("log", False)))
    step = p.get("step")
    return trial.suggest_float(name, float(p["low"]), float(p["high"]),
                               step=None if step is None else float(step), log=bool(p.get("log", False)))


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def reclaimable(attrs, me):
    # A RUNNING trial is this worker's to finish when it was asked for by the same Slurm array
    # task (a requeued job), or on this machine by a process that is gone (killed).
    worker = attrs.get("priorlab_worker")
    if not isinstance(worker, dict):
        return False
    if me.get("slurm") and worker.get("slurm") == me["slurm"]:
        return worker.get("pid") != me["pid"] or worker.get("host") != me["host"]
    return worker.get("host") == me["host"] and worker.get("pid") != me["pid"] and not alive(int(worker["pid"]))


def claim(request):
    search, me, count = request["search"], request["worker"], int(request["count"])
    me.setdefault("host", socket.gethostname())
    out = []
    with claim_lock(search):
        study = open_study(search)
        trials = study.get_trials(deepcopy=False)
        storage = study._storage
        for t in trials:
            if len(out) >= count:
                break
            if t.state == optuna.trial.TrialState.RUNNING and reclaimable(t.user_attrs, me):
                storage.set_trial_user_attr(t._trial_id, "priorlab_worker", me)
                out.append({"number": t.number, "params": t.params, "reclaimed": True})
        existing = len(trials)
        # What the pruner compares a new trial with: the trials complete when it was asked for.
        # Fixed here, a trial's pruning depends on its own curve and on that set only, not on
        # when a worker looks or on what other workers finish meanwhile.
        reference = [t.number for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
        while len(out) < count and existing < int(search["trials"]):
            study = open_study(search, existing)
            trial = study.ask()
            params = {name: suggest(trial, name, p) for name, p in search["parameters"].items()}
            trial.set_user_attr("priorlab_worker", me)
            trial.set_user_attr("priorlab_prune_reference", reference)
            out.append({"number": trial.number, "params": params, "reclaimed": False})
            existing += 1
    return {"trials": out, "existing": existing}


def pruner_of(search):
    p = search.get("pruner")
    if not p:
        return None
    # Steps are environment steps on the grid of interval_steps: each reported step is a check.
    return optuna.pruners.MedianPruner(n_startup_trials=int(p.get("startup_trials", 5)),
                                       n_warmup_steps=int(p.get("warmup_steps", 0)), interval_steps=1,
                                       n_min_trials=int(p.get("min_trials", 1)))


class ReferenceView:
    """The study as the pruner is to see it for one trial: its reference trials only."""

    def __init__(self, study, numbers):
        self._study = study
        self._numbers = set(numbers)

    @property
    def direction(self):
        return self._study.direction

    def get_trials(self, deepcopy=True, states=None):
        trials = [t for t in self._study.get_trials(deepcopy=False) if t.number in self._numbers]
        return [t for t in trials if states is None or t.state in states]


def replay(study, number, curve):
    """Stores the curve's values the trial lacks, step by step, and asks Optuna's median pruner at
    each step as if the curve had been reported up to there; the first step it prunes at, or None.
    The values after that step are not stored: the record is the curve the pruner judged."""
    storage = study._storage
    trial_id = storage.get_trial_id_from_study_id_trial_number(study._study_id, number)
    frozen = storage.get_trial(trial_id)
    pruner = pruner_of(study._priorlab_search)
    reference = frozen.user_attrs.get("priorlab_prune_reference")
    if reference is None:  # asked for before priorlab kept one: the trials complete now, before it
        reference = [t.number for t in study.get_trials(deepcopy=False)
                     if t.state == optuna.trial.TrialState.COMPLETE and t.number < number]
        if frozen.state == optuna.trial.TrialState.RUNNING:
            storage.set_trial_user_attr(trial_id, "priorlab_prune_reference", reference)
    view = ReferenceView(study, reference)
    values = {}
    for step, value in sorted((int(s), float(v)) for s, v in curve):
        if not math.isfinite(value):
            continue
        if step not in frozen.intermediate_values and frozen.state == optuna.trial.TrialState.RUNNING:
            storage.set_trial_intermediate_value(trial_id, step, value)
        values[step] = value
        if pruner is not None:
            seen = copy.copy(frozen)
            seen.intermediate_values = dict(values)
            if pruner.prune(view, seen):
                return step
    return None


def report(request):
    # A running trial's curve so far (the watcher's): stored, and whether the pruner stops it.
    study = open_study(request["search"])
    study._priorlab_search = request["search"]
    return {"number": int(request["number"]), "pruned_at": replay(study, int(request["number"]),
                                                                   request.get("curve", []))}


def tell(request):
    search = request["search"]
    study = open_study(search)
    study._priorlab_search = search
    number = int(request["number"])
    trial_id = study._storage.get_trial_id_from_study_id_trial_number(study._study_id, number)
    for key, value in request.get("attrs", {}).items():
        study._storage.set_trial_user_attr(trial_id, key, value)
    state = request["state"]
    pruned_at = None
    if state in ("complete", "pruned") and not study._storage.get_trial(trial_id).state.is_finished():
        # The whole curve judged again: a trial whose run finished between two looks of the watcher
        # (or whose worker was killed after the pruner spoke) ends as the pruner says.
        pruned_at = replay(study, number, request.get("curve", []))
    if pruned_at is not None:
        study._storage.set_trial_user_attr(trial_id, "priorlab_pruned_at", pruned_at)
        state = "pruned"
    elif state == "pruned":
        # Stopped while running, but its whole curve does not prune: the curve changed on resume.
        study._storage.set_trial_user_attr(
            trial_id, "priorlab_failure", "stopped by the pruner, but its recorded curve does not prune it")
        state = "fail"
    if state == "complete":
        value = float(request["value"])
        if not math.isfinite(value):
            state = "fail"
    if state == "complete":
        frozen = study.tell(number, value, skip_if_finished=True)
    elif state == "pruned":
        frozen = study.tell(number, state=optuna.trial.TrialState.PRUNED, skip_if_finished=True)
    else:
        frozen = study.tell(number, state=optuna.trial.TrialState.FAIL, skip_if_finished=True)
    return {"number": number, "state": frozen.state.name.lower(), "pruned_at": pruned_at}


def step(request):
    # The results of the trials a worker finished, then the trials it is to run next: one call
    # (Optuna's import is most of a call's second), the tells before the asks so that the sampler
    # sees them.
    told = [tell(dict(t, search=request["search"])) for t in request.get("tells", [])]
    answer = claim(request) if int(request.get("count", 0)) > 0 else {"trials": [], "existing": None}
    answer["told"] = told
    return answer


def trial_json(t):
    return {"number": t.number, "state": t.state.name.lower(), "value": t.value, "params": t.params,
            "runs": t.user_attrs.get("priorlab_runs", []),
            "why": t.user_attrs.get("priorlab_failure"),
            "pruned_at": t.user_attrs.get("priorlab_pruned_at"),
            "curve": [[s, v] for s, v in sorted(t.intermediate_values.items())],
            "start": t.datetime_start.isoformat() if t.datetime_start else None,
            "end": t.datetime_complete.isoformat() if t.datetime_complete else None}


def summary(request):
    search = request["search"]
    try:
        study = optuna.load_study(study_name=search["study"], storage=storage_of(search))
    except KeyError:
        return {"study": search["study"], "trials": [], "best": None, "importance": {},
                "importance_note": "the study has no trials yet"}
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    answer = {"study": search["study"], "direction": search["direction"],
              "trials": [trial_json(t) for t in trials], "best": None, "importance": {},
              "importance_note": ""}
    if complete:
        answer["best"] = trial_json(study.best_trial)
    try:
        evaluator = optuna.importance.FanovaImportanceEvaluator(seed=0)
        answer["importance"] = {k: float(v) for k, v in
                                optuna.importance.get_param_importances(study, evaluator=evaluator).items()}
    except Exception as e:  # too few finished trials, or a parameter that never varied
        answer["importance_note"] = " ".join(str(e).split())
    return answer


def main():
    commands = {"step": step, "report": report, "summary": summary}
    if len(sys.argv) != 3 or sys.argv[1] not in commands:
        fail("usage: optuna_bridge (step|report|summary) REQUEST_JSON")
    request = json.loads(sys.argv[2])
    answer = commands[sys.argv[1]](request)
    json.dump(answer, sys.stdout)
    sys.stdout.write("\n")


try:
    main()
except SystemExit:
    raise
except Exception as e:
    fail("%s: %s" % (type(e).__name__, e))
