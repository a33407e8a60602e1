#!/usr/bin/env bash
# The evidence lane: the long cells (reproduce/notebook/long_budgets.md, "What the longer
# budgets left open"), one run at a time per worker, each run's own result files committed to this
# repository as soon as it finishes, so a lost machine costs only the runs in progress.
#
#   reproduce/lane.sh --venv DIR --out DIR --repo DIR [--worker K --workers N] [--cells a,b]
#
#   --venv     a non-editable install of the package (pip install -c constraints.txt
#              ".[reproduce]" from a clean copy of a commit); its commit is read from
#              DIR/package_commit, written by whoever installed it
#   --out      reproduce.out of the runs (outside the checkout: checkpoints live there)
#   --repo     the checkout the finished runs are committed to (reproduce/measured/<cell>/runs/)
#   --worker K --workers N   this worker takes every N-th run from the K-th (0-based): two
#              workers split the list without running the same run twice
#   --cells    which cells (default all, in the issues' order): isac_nav, discovery, pogema,
#              isac_discovery
#   --drop-checkpoints   delete a run's checkpoints once its files are committed (an ISAC
#              checkpoint on Discovery holds a 2.4 GB replay buffer); the solo cache is kept
#
# isac_discovery first chooses its solo budget by measurement (benchmarl_mates.reproduce.
# solo_budget: the Random policy, then Solo at 240k, 480k, ... frames until one is competent),
# then runs its methods at that budget; its run list grows as runs are committed, so the
# lane lists a cell again after each pass that changed it.
#
# A run already committed to --repo (from this machine or another) is skipped, so a new
# machine goes on where the repository stands; on this machine a rerun skips finished runs
# (the job's status.json) and resumes killed ones from their newest checkpoint. A run's
# files copied are kilobytes: its Hydra record, status.json (costs, state), team_sizes.json
# and .csv, the marl-eval json of its evaluations (episode returns and task metrics),
# prerequisites.json and the solo phase's run.json (its frames); never checkpoints.
set -uo pipefail

VENV="" OUT="" REPO="" WORKER=0 WORKERS=1 CELLS=isac_nav,discovery,pogema,isac_discovery DROP=0
need() { [[ $# -ge 2 && -n "$2" ]] || { echo "$1 needs a value (see --help)" >&2; exit 2; }; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --venv) need "$@"; VENV=$2; shift 2 ;;
    --out) need "$@"; OUT=$2; shift 2 ;;
    --repo) need "$@"; REPO=$2; shift 2 ;;
    --worker) need "$@"; WORKER=$2; shift 2 ;;
    --workers) need "$@"; WORKERS=$2; shift 2 ;;
    --cells) need "$@"; CELLS=$2; shift 2 ;;
    --drop-checkpoints) DROP=1; shift ;;
    -h|--help) sed -n '2,30p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$WORKERS" =~ ^[0-9]+$ ]] && (( 10#$WORKERS >= 1 )) || { echo "--workers $WORKERS: must be a whole number >= 1" >&2; exit 2; }
[[ "$WORKER" =~ ^[0-9]+$ ]] && (( 10#$WORKER < 10#$WORKERS )) || {
  echo "--worker $WORKER: must be a whole number in [0, --workers) = [0, $WORKERS)" >&2; exit 2; }
WORKER=$((10#$WORKER)) WORKERS=$((10#$WORKERS))  # 08 is 8, not an octal error below
for option in VENV OUT REPO; do
  [[ -n "${!option}" ]] || { echo "--${option,,} is required (see --help)" >&2; exit 2; }
done
[[ -x "$VENV/bin/python" ]] || { echo "--venv $VENV has no bin/python: install the package there first" >&2; exit 2; }
[[ -f "$VENV/package_commit" ]] || {
  echo "--venv $VENV has no package_commit file: write the commit you installed from into it" >&2; exit 2; }
COMMIT=$(cat "$VENV/package_commit")
set -f  # the overrides are split into words unquoted: a [list] in one is not a glob

# cell -> its folder in reproduce/measured and its runs (one line each: the job's overrides)
declare -A FOLDER=([isac_nav]=long_isac_navigation [discovery]=long_ippo_discovery [pogema]=long_ippo_pogema
                   [isac_discovery]=long_isac_discovery [smoke]=smoke_lane)
runs_of() {
  local base seed
  case "$1" in
    isac_nav) base="scale=long reproduce.figure=fig3 algorithm=isac task=vmas/navigation task.n_agents=8"
      for seed in 0 1 2; do
        for model in "model=solo" "model=mates" "model=mates model.lr=1e-5 critic_model.lr=5e-4" \
                     "model=layers/mlp" "model=finetune"; do echo "$base $model seed=$seed"; done
      done ;;
    discovery) base="scale=long reproduce.figure=fig3 algorithm=ippo task=vmas/discovery_lidar task.n_agents=8"
      for seed in 0 1 2; do
        for model in solo mates layers/mlp finetune; do echo "$base model=$model seed=$seed"; done
      done ;;
    pogema) base="scale=long reproduce.figure=fig3 algorithm=ippo task=pogema/lifelong"
      for seed in 0 1 2; do
        for model in solo mates mates_nh layers/pogema_resnet adapter_only; do echo "$base model=$model seed=$seed"; done
      done ;;
    isac_discovery)  # the solo budget first (solo_budget.py), then the methods at it
      base="scale=long reproduce.figure=fig3 algorithm=isac task=vmas/discovery_lidar task.n_agents=8"
      base="$base reproduce.team_sizes=[1,2,4,8,12,16]"
      local measured="$REPO/reproduce/measured/${FOLDER[$1]}"
      lane_python benchmarl_mates.reproduce.solo_budget "$measured/runs" --plan --write "$measured" \
        --base "$base" --budgets 240000 480000 960000 1920000 \
        --then solo mates mates_nh layers/mlp adapter_only finetune || return 1
      # the budget table, committed whenever a judged run changed it
      if [[ -n "$(git -C "$REPO" status --porcelain -- "$measured/solo_budget.csv" "$measured/solo_budget.md")" ]]; then
        git -C "$REPO" add -- "$measured/solo_budget.csv" "$measured/solo_budget.md" >&2 &&
          git -C "$REPO" commit -q -m "Lane: ISAC Discovery's solo-budget table after its latest run" \
            -- "$measured/solo_budget.csv" "$measured/solo_budget.md" >&2
      fi ;;
    smoke)  # one run at CI size, for CI's smoke tier (.ci/smoke): not a result
      echo "scale=ci reproduce.figure=fig3 algorithm=ippo task=vmas/navigation model=solo seed=0" ;;
    *) echo "unknown cell '$1': ${!FOLDER[*]}" >&2; exit 2 ;;
  esac
}

# the lane's bookkeeping (benchmarl_mates.reproduce.lane: find, copy, finished) from the checkout's
# package, in the venv's Python: it decides no result, and so works beside a venv of any commit
lane_python() { PYTHONPATH="$REPO${PYTHONPATH:+:$PYTHONPATH}" "$VENV/bin/python" -m "$@"; }
lane() { lane_python benchmarl_mates.reproduce.lane "$@"; }

# the scale a run's overrides name: its runs' folder under --out is runs/<scale>
scale_of() { local word; for word in $1; do [[ $word == scale=* ]] && echo "${word#scale=}"; done; }

# copies a finished run's result files into the repository and commits them
commit_run() {
  local folder=$1 cell=$2 name target message
  name=${folder#"$OUT/runs/"}; name=${name#*/}  # the run's folder under its scale's
  target="$REPO/reproduce/measured/${FOLDER[$cell]}/runs/$name"
  [[ -f "$target/status.json" ]] && return 0
  lane copy "$folder" "$target" --commit "$COMMIT" || return 1
  message="Lane run finished: ${FOLDER[$cell]} $name (package $COMMIT)"
  for attempt in 1 2 3 4 5 6; do
    if git -C "$REPO" add -- "$target" && git -C "$REPO" commit -q -m "$message" -- "$target"; then
      echo "[lane] committed $target"; return 0
    fi
    sleep 20  # another git command holds the index
  done
  echo "[lane] could not commit $target: commit it by hand" >&2
}

for cell in ${CELLS//,/ }; do
  [[ -n "${FOLDER[$cell]:-}" ]] || { echo "--cells: unknown cell '$cell': ${!FOLDER[*]}" >&2; exit 2; }
done

export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
i=0
# a cell is listed again after a pass that changed its list (isac_discovery's grows as its
# budget runs are judged); a static cell's list never changes, so it gets one pass
run_cell() {
  local cell=$1 overrides committed folder
  while read -r overrides; do
    if (( i++ % WORKERS != WORKER )); then continue; fi
    # a run committed before (from any machine) is not trained again: the repository, not
    # this machine's --out, is the record of what is finished
    # shellcheck disable=SC2086
    committed=$(lane find "$REPO/reproduce/measured/${FOLDER[$cell]}/runs" $overrides 2>/dev/null)
    if [[ -n "$committed" ]] && lane finished "$committed"; then
      echo "[lane] committed before, skipped: $overrides ($(lane commit-of "$committed"))"; continue
    fi
    # shellcheck disable=SC2086 # the overrides are words
    "$VENV/bin/python" -m benchmarl_mates.reproduce.job $overrides reproduce.out="$OUT" reproduce.threads=1
    # shellcheck disable=SC2086
    folder=$(lane find "$OUT/runs/$(scale_of "$overrides")" $overrides)
    if [[ -n "$folder" ]] && lane finished "$folder"; then
      # an if, not a chain: without --drop-checkpoints a committed run leaves the status 0
      if commit_run "$folder" "$cell" && (( DROP )); then lane drop-checkpoints "$folder"; fi
    else
      echo "[lane] not finished: $overrides" >&2
    fi
  done
}

i=0
for cell in ${CELLS//,/ }; do
  start=$i previous=""
  while list=$(runs_of "$cell") && [[ "$list" != "$previous" ]]; do
    previous=$list i=$start
    run_cell "$cell" <<< "$list"
  done
done
