"""Run folders (docs/run_folder.md) as pandas frames: an output folder of `priorlab run`, a
results ledger, or one run's folder.

    r = priorlab.runs.load("runs/paper")
    r.runs      # one row per run: run, the config flattened ("train.agent.name", "seed", ...),
                # status and the test aggregate (success_rate, ...)
    r.metrics   # metrics.csv of every run, with the run's config columns
    r.updates   # updates.csv of every run, with the same columns
    r.eval      # eval.json's episodes (no per-step dynamics), with the same columns
"""
import collections
import json
import os

import pandas as pd

Runs = collections.namedtuple("Runs", ["runs", "metrics", "updates", "eval"])


def _run_folders(folder):
    if os.path.isfile(os.path.join(folder, "config.json")):
        return [folder]
    runs = os.path.join(folder, "runs")
    if not os.path.isdir(runs):
        raise ValueError("%s: neither a run folder (config.json) nor an output folder or ledger (runs/)" % folder)
    return sorted(os.path.join(runs, d) for d in os.listdir(runs)
                  if os.path.isfile(os.path.join(runs, d, "config.json")))


def _read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise ValueError("%s: not valid JSON (%s)" % (path, e)) from None


def _flatten(config):
    flat = pd.json_normalize(config, sep=".").iloc[0].to_dict()
    # Lists (sweep values, action bounds) stay cells, not columns.
    return flat


def _with_config(frame, run, flat):
    frame.insert(0, "run", run)
    for k, v in flat.items():
        frame[k] = [v] * len(frame) if isinstance(v, list) else v
    return frame


def load(folder):
    """Every run under ``folder``; frames are empty (with their columns) where nothing was written."""
    rows, metrics, updates, evals = [], [], [], []
    for path in _run_folders(str(folder)):
        run = os.path.basename(os.path.normpath(path))
        config = _read_json(os.path.join(path, "config.json"))
        flat = _flatten(config)
        row = {"run": run, **flat}
        provenance = os.path.join(path, "provenance.json")
        if os.path.isfile(provenance):
            row["status"] = _read_json(provenance).get("status")
        eval_file = os.path.join(path, "eval.json")
        if os.path.isfile(eval_file):
            ev = _read_json(eval_file)
            for k, v in ev.get("aggregate", {}).items():
                if not isinstance(v, dict):
                    row[k] = v
            row["policy"] = ev.get("policy")
            episodes = pd.DataFrame([{k: v for k, v in e.items() if k != "dynamics"} for e in ev.get("episodes", [])])
            evals.append(_with_config(episodes, run, flat))
        rows.append(row)
        for name, out in (("metrics.csv", metrics), ("updates.csv", updates)):
            f = os.path.join(path, name)
            if os.path.isfile(f) and os.path.getsize(f) > 0:
                out.append(_with_config(pd.read_csv(f), run, flat))

    def concat(parts):
        return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()

    return Runs(pd.DataFrame(rows), concat(metrics), concat(updates), concat(evals))
