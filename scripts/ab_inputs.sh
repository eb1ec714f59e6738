# Sourced by the exact-A/B scripts (repr_tries_ab.sh, repr_steps_ab.sh): copies what an A/B arm
# DEST shares with a finished experiment SRC.
#
#   ab_copy_inputs SRC DEST     experts, reference experts, data and reference.json
#   ab_copy_baselines SRC DEST  GAIL's and TPIL's runs (they read no representation), where SRC has them
#   ab_checkpoint FROM TO DATA [STEPS]
#                               a representation's checkpoint.json FROM written to TO, naming DATA
#                               (DEST's copy of SRC's repr.safetensors, the same bytes) as its data
#                               file; with STEPS (≥ its finished step count) training resumes to STEPS
#
# Sets `bin` (IRGAIL_BIN, default target/release/irgail) and `jobs` (JOBS, default 2).

bin=${IRGAIL_BIN:-target/release/irgail}
jobs=${JOBS:-2}

ab_copy_inputs() {
  local src=$1 dest=$2 d
  [ -f "$src/results.json" ] || { echo "$src: no results.json (not a finished experiment)" >&2; exit 1; }
  mkdir -p "$dest/repr/full" "$dest/runs"
  for d in experts references data; do
    [ -e "$dest/$d" ] || cp -r "$src/$d" "$dest/$d"
  done
  cp -n "$src/reference.json" "$dest/"
}

ab_copy_baselines() {
  local src=$1 dest=$2 cell c v
  for cell in "$src"/runs/*; do
    c=$(basename "$cell")
    for v in gail tpil; do
      mkdir -p "$dest/runs/$c"
      [ -e "$dest/runs/$c/$v" ] || [ ! -e "$cell/$v" ] || cp -r "$cell/$v" "$dest/runs/$c/$v"
    done
  done
}

ab_checkpoint() {
  python3 - "$@" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
m["run"]["data"] = sys.argv[3]
if len(sys.argv) > 4:
    steps = int(sys.argv[4])
    assert m["trainer"]["step"] == m["trainer"]["cfg"]["steps"], "SRC's representation did not finish"
    assert m["trainer"]["step"] <= steps, "STEPS is below SRC's steps"
    m["trainer"]["cfg"]["steps"] = steps
json.dump(m, open(sys.argv[2], "w"))
PY
}
