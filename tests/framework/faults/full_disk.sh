#!/usr/bin/env bash
# A run whose output folder fills up in the middle of training, and one on a read-only folder: the stage
# stops naming the file it could not write, the last complete checkpoint and every flushed
# episode survive, and once there is room again the run resumes to the very metrics.csv an
# undisturbed run writes; a read-only folder is refused in one line. A real filesystem refuses the
# writes (a 96 KiB tmpfs, a read-only bind mount of it: a mount with files open for writing cannot
# be remounted read-only, so "turns read-only mid-run" is the full disk's case): root is needed
# to mount, so without it the test is skipped (exit 77).
#   full_disk.sh PRIORLAB TEST_PLUGIN_DIR
set -euo pipefail
exe=$1
plugins=$2
work=$(mktemp -d /tmp/priorlab-full-disk.XXXXXX)
disk=$work/disk
cleanup() {
  umount "$disk" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$disk"
if ! mount -t tmpfs -o size=96k tmpfs "$disk" 2>/dev/null; then
  echo "skipped: cannot mount a tmpfs here (needs root)"
  exit 77
fi
fail() {
  echo "FAIL: $*"
  exit 1
}
cat > "$work/disk.json" <<JSON
{"name": "disk", "plugin_paths": ["$plugins/good"], "env": "pendulum",
 "train": {"agent": {"name": "test_agent"}, "steps": 400000, "checkpoint_every": 20000},
 "eval": {"episodes": 1}}
JSON
"$exe" run "$work/disk.json" --out "$work/reference" -q >/dev/null 2>&1 || fail "the reference run failed"
reference=$(ls -d "$work"/reference/runs/*/)
rows() { tail -n +2 "$1" | wc -l; }

# 1. The disk fills up.
set +e
out=$("$exe" run "$work/disk.json" --out "$disk/out" 2>&1)
code=$?
set -e
echo "$out"
[ $code -eq 1 ] || fail "exit code $code, expected 1"
run=$(ls -d "$disk"/out/runs/*/)
echo "$out" | grep -q "FAILED train run: train stopped .*: $run.*: write failed: No space left on device; the last good checkpoint, at step [0-9]* (${run}checkpoint), is kept" \
  || fail "the failure does not name the file, the reason and the kept checkpoint"
step=$(sed -n 's/.*"step": \([0-9]*\),*$/\1/p' "${run}checkpoint/state.json" | tail -n 1)
episode=$(sed -n 's/.*"episode": \([0-9]*\),*$/\1/p' "${run}checkpoint/state.json" | tail -n 1)
[ "$step" -gt 0 ] || fail "no checkpoint survived"
kept=$(rows "${run}metrics.csv")
[ "$kept" -ge "$episode" ] || fail "metrics.csv has $kept episodes, the checkpoint knows $episode"
# Every row that is there is whole and is the undisturbed run's.
head -n $((kept + 1)) "${reference}metrics.csv" | cmp -s - "${run}metrics.csv" || fail "metrics.csv differs from the reference's first $kept rows"
echo "full disk: stopped with $kept episodes on disk, checkpoint at step $step (episode $episode)"

# 2. Room again: it resumes from the checkpoint and ends as the undisturbed run did.
mount -o remount,size=8m "$disk"
out=$("$exe" run "$work/disk.json" --out "$disk/out" 2>&1) || fail "the resumed run failed: $out"
echo "$out" | grep -q "resuming from its checkpoint" || fail "it did not resume"
cmp "${reference}metrics.csv" "${run}metrics.csv" || fail "the resumed metrics.csv differs from the reference"
echo "resumed: metrics.csv identical to the undisturbed run's"

# 3. A read-only folder (a bind mount of the same disk, remounted read-only): a rerun there refuses
# with one line naming what it could not write, and changes nothing.
mkdir -p "$work/ro"
mount --bind "$disk" "$work/ro"
mount -o remount,ro,bind "$work/ro"
before=$(cd "$disk/out" && find . -type f -exec sha256sum {} + | sort)
set +e
out=$("$exe" run "$work/disk.json" --out "$work/ro/out" --set train.steps=400200 2>&1)
code=$?
set -e
umount "$work/ro"
echo "$out"
[ $code -ne 0 ] || fail "read-only: exit code 0"
[ "$(echo "$out" | wc -l)" -eq 1 ] || fail "read-only: not one line"
echo "$out" | grep -q "Read-only file system" || fail "read-only: the reason is not named"
after=$(cd "$disk/out" && find . -type f -exec sha256sum {} + | sort)
[ "$before" = "$after" ] || fail "read-only: files changed"
echo "read-only: refused in one line, nothing changed"
echo PASS
