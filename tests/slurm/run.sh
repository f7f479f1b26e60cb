#!/usr/bin/env bash
# The Slurm recipe on a real single-node Slurm (Debian's slurm-wlm 22.05 and munge): starts
# munged, slurmctld and slurmd on localhost (tests/slurm/cluster.sh), writes the job array of
# a small kicking-2d sweep with `naodrl slurm`, submits it with the generated `submit`, waits,
# and checks that the merged directory equals the one-process run: every file with `cmp`,
# summary.json and summary.md with their measured wall times set aside. Then `naodrl tune`
# inside an allocation (its candidates as srun steps) must write the same tuned scenario as
# the local tune. Every daemon it started is stopped on exit, failed or not.
#
# Usage: tests/slurm/run.sh  (after `cargo build --release`; NAODRL_BIN overrides the binary)
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$PWD
export PATH=$PATH:/usr/sbin  # munged, slurmctld and slurmd, for a user whose PATH lacks it
bin=${NAODRL_BIN:-$repo/target/release/naodrl}
[ -x "$bin" ] || { echo "no naodrl binary at $bin: cargo build --release first" >&2; exit 1; }
for tool in munged mungekey slurmctld slurmd sbatch srun sinfo squeue sacct; do
  command -v "$tool" >/dev/null || { echo "no $tool: scripts/setup-system installs slurm-wlm and munge" >&2; exit 1; }
done
scratch=$(mktemp -d /tmp/naodrl-slurm.XXXXXX)
source tests/slurm/cluster.sh
finish() {
  local rc=$?
  cluster_stop
  if [ $rc -eq 0 ]; then
    rm -rf "$scratch"
  else
    echo "tests/slurm/run.sh failed; the daemons are stopped, logs are in $scratch/cluster/log" >&2
  fi
  exit $rc
}
trap finish EXIT
trap 'exit 130' INT TERM

started=$(date +%s)
cluster_start "$scratch/cluster"
echo "slurm: node up ($(sinfo -h -o '%P %D %T'))"

# The sweep: 3 schemes x 2 runs of 60 episodes = 6 jobs in 3 shards.
plan=(--schemes Ind,NeASh-SrcHQ,SrcHQ --runs 2 --episodes 60 --seed 11)
scenario=scenarios/kicking-2d.toml
"$bin" run "$scenario" "${plan[@]}" --jobs 2 --quiet --out "$scratch/local" 2>/dev/null
"$bin" slurm "$scenario" "${plan[@]}" --shards 3 --time 0:10:00 --out "$scratch/sweep" >/dev/null
sh "$scratch/sweep/submit"

# Wait for the array and the merge to leave the queue.
waited=0
while [ -n "$(squeue -h -o %i)" ]; do
  sleep 1
  waited=$((waited + 1))
  if [ $waited -ge 300 ]; then
    echo "the sweep did not finish in 300 s:" >&2
    squeue >&2
    exit 1
  fi
done
for log in "$scratch"/sweep/logs/*.out; do
  if grep -qi error "$log"; then
    echo "$log:" >&2
    cat "$log" >&2
  fi
done
merged=$scratch/sweep/merged
[ -f "$merged/summary.json" ] || { echo "the merge job wrote no summary.json" >&2; cat "$scratch"/sweep/logs/* >&2; exit 1; }

for f in episodes.csv curves.csv learning-curves.png plan.json; do
  cmp "$scratch/local/$f" "$merged/$f"
done
for d in runs policies; do
  diff -r "$scratch/local/$d" "$merged/$d"
done
# The wall times: summary.json's wall_s, and the last column of summary.md's first table.
no_wall() { sed -E -e 's/("wall_s": ).*/\1W/' -e '1,/^End causes/s/\| [0-9.]+ \|$/| W |/' "$1"; }
for f in summary.json summary.md; do
  cmp <(no_wall "$scratch/local/$f") <(no_wall "$merged/$f")
done
echo "slurm: the merge of 3 array tasks equals the local run ($(wc -l < "$merged/episodes.csv") lines of episodes.csv)"

# The tune: one pass over dec, 2 runs of 40 episodes; locally, then on an allocation of two
# tasks, where each climb step's two neighbours run as two srun steps side by side.
tune=(tune "$scenario" --scheme NeASh-SrcHQ --params dec --runs 2 --episodes 40 --passes 1 --seed 11)
"$bin" "${tune[@]}" --launcher local --out "$scratch/tuned-local.toml" > "$scratch/tune-local.log"
sbatch --wait --ntasks=2 --output="$scratch/tune-slurm.log" --chdir="$repo" \
  --wrap "$(printf '%q ' "$bin" "${tune[@]}" --out "$scratch/tuned-slurm.toml")"
grep -q "candidates as srun steps" "$scratch/tune-slurm.log" || { cat "$scratch/tune-slurm.log" >&2; exit 1; }
cmp "$scratch/tuned-local.toml" "$scratch/tuned-slurm.toml"
diff <(grep '^eval\|^best' "$scratch/tune-local.log") <(grep '^eval\|^best' "$scratch/tune-slurm.log")
echo "slurm: the tune on an allocation equals the local tune ($(grep -c '^eval' "$scratch/tune-local.log") evaluations)"
echo "slurm: passed in $(( $(date +%s) - started )) s"
