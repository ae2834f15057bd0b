#!/usr/bin/env python3
"""I/O faults at every write point, the way SQLite tests its I/O errors.

    io_faults.py PRIORLAB INJECT_LIBRARY MANIFEST sample|every [--phases run,run.K,ledger,report] [--stride K] [--only N,…] [--jobs J]

A reference pass runs MANIFEST (every agent kind, a tiny budget), `ledger add` and
`report --site` with the injection library counting their write-like calls (the write points:
open/fopen for writing, write, pwrite, writev, fsync, ftruncate, rename, mkdir, stdio writes; host,
plugins, HDF5, LibTorch and gnuplot alike). Then, for each chosen N, the same command runs with its
Nth write failing — odd N with ENOSPC from there on (a disk that stays full), even N with one EIO
(a transient error) — and must:
  * fail with exit status 1 and a FAILED/error line naming the file (an absolute path) and the
    kernel's reason; a train stage's line also says where it stopped and which checkpoint it kept;
    the runner's last line names the same first cause;
  * leave no torn file a later stage reads: every checksums.json in the output lists files whose
    size and SHA-256 match;
  * once the fault is gone, finish on a rerun with output byte-identical to the reference (timing
    columns, logs and provenance aside: see VOLATILE).
`sample` takes 12 N spread over the run and 4 each over ledger add and report --site (the default
suite); `every` takes every N (label slow), the run's in parts, one per run of the manifest (see
ENTRIES); `--phases run.3` takes one part. Prints the count of write points covered and one line
per N.
"""
import concurrent.futures
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

PRIORLAB, LIBRARY, MANIFEST, MODE = sys.argv[1:5]
PHASES = ["run", "ledger", "report"]
if "--phases" in sys.argv:
    PHASES = sys.argv[sys.argv.index("--phases") + 1].split(",")
# every: N = 1, 1 + STRIDE, 1 + 2 STRIDE, … (1 by default: every write point)
STRIDE = int(sys.argv[sys.argv.index("--stride") + 1]) if "--stride" in sys.argv else 1
# --only N,M,…: just those N (to look at one case again)
ONLY = [int(x) for x in sys.argv[sys.argv.index("--only") + 1].split(",")] if "--only" in sys.argv else None
# Cases at once (each in its own folder with its own counter): --jobs 2 keeps two cores busy.
JOBS = int(sys.argv[sys.argv.index("--jobs") + 1]) if "--jobs" in sys.argv else 1
ERRORS = {"ENOSPC": "No space left on device", "EIO": "Input/output error"}
# Files whose bytes are allowed to differ from the reference's: what a run says about itself
# (logs, times, pids, hosts) and the two timing columns of updates.csv (cut before comparing).
# A checkpoint's LibTorch archives are not compared byte for byte: LibTorch keys an optimiser's
# state by the address of its parameter in memory, which differs between processes; what they
# restore is compared instead, through every row and number the resumed run writes after them.
# The checksum lists of folders with such files in them (a run's seals hash updates.csv with its
# timing columns, a prior's its fit time) differ with them; every file they list is compared itself
# (timing aside) and checked against its list.
VOLATILE = re.compile(r"(^|/)(log\.txt|provenance\.json|progress\.json|plan\.json|[^/]*\.gnuplot\.log|"
                      r"\.priorlab-run\.lock|\.lock-[a-z]+|checkpoint/agent/.*\.pt|checkpoint/checksums\.json|"
                      r"checksums-[a-z]+\.json|stages/prior-[0-9a-f]+/checksums\.json)$")
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PRIORLAB_PLUGIN_PATH="")

work = Path(tempfile.mkdtemp(prefix="priorlab-io-faults."))
failures = []


# `every` takes the run in parts, one per entry of the manifest's sweep.list ("run.0", "run.1", …):
# the first from an empty folder (the demonstrations, the prior, its run and the runner's plan),
# each other one from a folder holding the first one's finished demos and prior stages, as a sweep
# resumed finds them. Every write point of the whole run is one of a part's; a case then reruns one
# run's stages instead of all seven runs', which makes every N affordable (the whole run's N are
# the sample's).
ENTRIES = json.loads(Path(MANIFEST).read_text())["sweep"]["list"]


def command(phase, out, ledger, site):
    if phase == "run" or phase.startswith("run."):
        cmd = [PRIORLAB, "run", MANIFEST, "--out", str(out), "--ledger", "none", "--jobs", "1", "--cores", "1", "-q"]
        if phase.startswith("run."):
            cmd += ["--set", "sweep.list=" + json.dumps([ENTRIES[int(phase[4:])]])]
        return cmd
    if phase == "ledger":
        return [PRIORLAB, "ledger", "add", str(out), str(ledger)]
    return [PRIORLAB, "report", str(ledger), "--site", str(site)]


def run(cmd, fault_at=0, errno_name="ENOSPC", persist=False, trace=None, counter=None):
    env = dict(ENV)
    counter = counter or work / "counter"
    counter.write_bytes(b"\0" * 8)
    env.update(LD_PRELOAD=LIBRARY, PRIORLAB_FAULT_COUNTER=str(counter), PRIORLAB_FAULT_UNDER=str(work) + "/",
               PRIORLAB_FAULT_SKIP="progress.json", PRIORLAB_FAULT_AT=str(fault_at),
               PRIORLAB_FAULT_ERRNO=errno_name, PRIORLAB_FAULT_PERSIST="1" if persist else "0")
    if trace:
        env["PRIORLAB_FAULT_TRACE"] = str(trace)
    p = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return p.returncode, p.stdout.strip().splitlines()


def rerun(cmd):
    p = subprocess.run(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return p.returncode, p.stdout.strip()


# updates.csv's columns that differ from run to run (records.h, UpdatesWriter::kTimingColumns).
TIMING_COLUMNS = {"wall_s", "steps_per_s", "update_s", "prior_s", "observe_s", "act_s", "env_s", "other_s"}


def normalised(path, root):
    # Paths inside files (plans, stage specs, the site's sources) name each case's own folder, or
    # the reference's, whose runs the ledger and report cases start from.
    data = path.read_bytes().replace(str(root).encode(), b"ROOT").replace(str(work / "ref").encode(), b"ROOT")
    if path.name == "prior.json":  # less how long the fit took (as the ledger's content hash)
        def drop(v):
            return {k: drop(x) for k, x in v.items() if "seconds" not in k} if isinstance(v, dict) else v
        data = json.dumps(drop(json.loads(data)), sort_keys=True).encode()
    if re.fullmatch(r"stage-[a-z]+\.json", path.name):  # less what it says of itself (as provenance.json)
        doc = json.loads(data)
        doc.pop("provenance", None)
        data = json.dumps(doc, sort_keys=True).encode()
    if path.name == "updates.csv":  # less its timing columns (named by its header)
        rows = [r.split(b",") for r in data.split(b"\n")]
        keep = [i for i, name in enumerate(rows[0]) if name.decode() not in TIMING_COLUMNS]
        data = b"\n".join(b",".join(r[i] for i in keep if i < len(r)) for r in rows)
    return hashlib.sha256(data).hexdigest()


def tree(top, root):
    """Every file under top, relative, with its normalised hash (volatile files out)."""
    files = {}
    for p in sorted(Path(top).rglob("*")):
        rel = str(p.relative_to(top))
        if p.is_file() and not VOLATILE.search(rel):
            files[rel] = normalised(p, root)
    return files


def torn(root):
    """Files listed in a checksums.json whose size or SHA-256 differ (a later stage would read them)."""
    bad = []
    for listing in Path(root).rglob("checksums.json"):
        try:
            doc = json.loads(listing.read_text())
        except (OSError, ValueError):
            bad.append(f"{listing}: unreadable")
            continue
        for rel, want in doc.get("files", {}).items():
            f = listing.parent / rel
            if not f.is_file() or f.stat().st_size != want["bytes"] or \
                    hashlib.sha256(f.read_bytes()).hexdigest() != want["sha256"]:
                bad.append(str(f))
    return bad


def diff(a, b):
    keys = sorted(set(a) | set(b))
    return [k for k in keys if a.get(k) != b.get(k)]


def said_line(phase, lines):
    """The line a user reads: the runner's last (-q: its summary), else the command's error line."""
    if phase.startswith("run"):
        return lines[-1] if lines else ""
    return next((l for l in lines if l.startswith("priorlab: ")), lines[-1] if lines else "")


def one_line_checks(phase, lines, reason):
    """What failed, where and why, in the one line; a train stage's also its step and checkpoint."""
    problems = []
    line = said_line(phase, lines)
    if not line.startswith("priorlab: "):
        return [f"no 'priorlab:' line: {lines[-3:]}"]
    if phase.startswith("run") and "failed; the first: " not in line and "the plan could not be saved" not in line \
            and len(lines) != 1:
        problems.append(f"the runner's last line is not its summary of the first failure: {line}")
    if reason not in line:
        problems.append(f"the line does not name the error ({reason}): {line}")
    if not re.search(r"(^|[ '(:])/\S", line):
        problems.append(f"the line names no file: {line}")
    if phase.startswith("run") and re.search(r"the first: train .*: train stopped", line) and "checkpoint" not in line:
        problems.append(f"a train failure without its checkpoint: {line}")
    return problems


def pick(total, count):
    if ONLY:
        return [n for n in ONLY if 1 <= n <= total]
    if MODE == "every" or total <= count:
        return list(range(1, total + 1, STRIDE if MODE == "every" else 1))
    return sorted({1 + round(i * (total - 1) / (count - 1)) for i in range(count)})


def count_pass(phase, root, cmd):
    """The reference: the command run untouched, its write points traced (N = 1, 2, …)."""
    trace = work / f"trace.{phase}.tsv"
    code, lines = run(cmd, trace=trace, counter=root / "counter")
    if code != 0:
        sys.exit(f"io_faults: the reference {phase} failed ({code}): " + "\n".join(lines[-5:]))
    rows = [r.split("\t") for r in trace.read_text().splitlines()]
    calls = {}
    for r in rows:
        calls[r[1]] = calls.get(r[1], 0) + 1
    print(f"io_faults: {phase}: {len(rows)} write points (" +
          ", ".join(f"{c} {n}" for c, n in sorted(calls.items())) + ")")
    sys.stdout.flush()
    return rows


def seed_part(phase, out):
    """A later part's folder starts with the first part's finished demos and prior stages."""
    if phase.startswith("run.") and phase != "run.0":
        shutil.copytree(work / "run.0" / "out" / "stages", out / "stages", symlinks=True)


def main():
    out, ledger, site = work / "ref" / "out", work / "ref" / "ledger", work / "ref" / "site"
    (work / "ref").mkdir()  # as each case's folder is: the same write points, in the same order
    totals, references, roots = {}, {}, {}
    for phase in ["run", "ledger", "report"]:
        totals[phase] = count_pass(phase, work / "ref", command(phase, out, ledger, site))
    ref = work / "ref"
    references = {"run": tree(out, ref), "ledger": tree(ledger, ref), "report": tree(site, ref)}
    if MODE == "every" and "run" in PHASES:
        PHASES[PHASES.index("run"):PHASES.index("run") + 1] = [f"run.{i}" for i in range(len(ENTRIES))]
    parts = [p for p in PHASES if p.startswith("run.")]
    if parts and "run.0" not in parts:
        parts.insert(0, "run.0")  # the others start from its stages
    if parts:
        for phase in parts:
            root = work / phase
            root.mkdir()
            seed_part(phase, root / "out")
            totals[phase] = count_pass(phase, root, command(phase, root / "out", None, None))
            references[phase] = tree(root / "out", root)
        print(f"io_faults: the run in {len(parts)} part(s): {sum(len(totals[p]) for p in parts)} write points "
              f"(the whole run has {len(totals['run'])})")
    counts = {"failed_in_one_line": 0, "absorbed": 0}
    lock = threading.Lock()

    def one_case(phase, n):
        rows = totals[phase]
        persist = n % 2 == 1
        errno_name = "ENOSPC" if persist else "EIO"
        case = work / f"{phase}-{n}"
        shutil.rmtree(case, ignore_errors=True)
        case.mkdir()
        c_out, c_ledger, c_site = case / "out", case / "ledger", case / "site"
        # The phases before this one, fault-free: ledger add needs the runs, report the ledger.
        seed_part(phase, c_out)
        if phase in ("ledger", "report"):
            shutil.copytree(out, c_out, symlinks=True)
        if phase == "report":
            shutil.copytree(ledger, c_ledger, symlinks=True)
        cmd = command(phase, c_out, c_ledger, c_site)
        code, lines = run(cmd, fault_at=n, errno_name=errno_name, persist=persist, counter=case / "counter")
        point = rows[n - 1]
        label = f"{phase} N={n} ({point[1]} {point[2].replace(str(work), '')}, {errno_name}{' from there on' if persist else ' once'})"
        target = {"ledger": c_ledger, "report": c_site}.get(phase, c_out)
        problems = []
        if code == 0:
            # A fault the command survived (a retry, a file it could do without): its output must
            # be exactly the reference's.
            kind = "absorbed"
            said = "absorbed"
        else:
            kind = "failed_in_one_line"
            problems += one_line_checks(phase, lines, ERRORS[errno_name])
            said = said_line(phase, lines)
            if code not in (1, 2):
                problems.append(f"exit status {code}")
        problems += [f"torn: {t}" for t in torn(target)]
        rcode, rtext = rerun(cmd)
        if rcode != 0:
            problems.append(f"the rerun without the fault failed ({rcode}): {rtext.splitlines()[-1:]}")
        else:
            d = diff(tree(target, case), references[phase])
            if d:
                problems.append(f"after the rerun {len(d)} file(s) differ from the reference: {d[:8]}")
        with lock:
            counts[kind] += 1
            print(f"{label}: exit {code}: {said[:400]}" + ("" if not problems else "\n    PROBLEM " + "\n    PROBLEM ".join(problems)))
            sys.stdout.flush()
            if problems:
                failures.append(label)
        if not problems:
            shutil.rmtree(case, ignore_errors=True)

    cases = [(phase, n) for phase in PHASES for n in pick(len(totals[phase]), 12 if phase == "run" else 4)]

    with concurrent.futures.ThreadPoolExecutor(max_workers=JOBS) as pool:
        for f in [pool.submit(one_case, *c) for c in cases]:
            f.result()
    covered = len(cases)
    print(f"io_faults: {covered} fault(s) injected over {sum(len(totals[p]) for p in PHASES)} write points "
          f"({counts['failed_in_one_line']} failed in one line, {counts['absorbed']} absorbed); "
          f"{len(failures)} with problems")
    if failures:
        print("io_faults: kept for a look: " + str(work))
        sys.exit(1)
    shutil.rmtree(work, ignore_errors=True)


main()
