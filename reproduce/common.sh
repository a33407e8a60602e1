# Shared by reproduce/fig*.sh: options, the Hydra multiruns, progress and aggregation.
# Not run on its own.
#
# Options (all optional):
#   --scale ci|mini|paper   budgets (conf/scale/*.yaml); default ci
#   --seeds 0,1,2           default: ci 0; mini 0,1,2; paper 0,1,2,3,4
#   --algorithms ippo,isac  default: ci and paper ippo,isac; mini ippo
#   --tasks vmas/navigation,vmas/discovery_lidar,pogema/lifelong
#                           default: ci and paper all three; mini vmas/navigation
#                           (the cells are algorithms x VMAS tasks, and IPPO x POGEMA)
#   --team N                training team of the VMAS cells; default 8, the paper's
#                           (BenchMARL's Navigation default is 3; POGEMA keeps its 64, but
#                           at mini: conf/scale_for_task/mini/pogema/lifelong.yaml)
#   --launcher joblib|submitit_local|mates_slurm   default joblib
#   --jobs N                parallel jobs (joblib); default 2 (1 on one core)
#   --out DIR               default reproduce/results
#   anything else           passed to every job as a Hydra override
set -euo pipefail

SCALE=ci SEEDS="" ALGORITHMS="" TASKS="" TEAM=8 LAUNCHER=joblib JOBS="" OUT=reproduce/results
EXTRA=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scale) SCALE=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    --algorithms) ALGORITHMS=$2; shift 2 ;;
    --tasks) TASKS=$2; shift 2 ;;
    --team) TEAM=$2; shift 2 ;;
    --launcher) LAUNCHER=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    -h|--help) sed -n '3,18p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) EXTRA+=("$1"); shift ;;
  esac
done
case "$SCALE" in
  ci) : "${SEEDS:=0}" "${ALGORITHMS:=ippo,isac}" "${TASKS:=vmas/navigation,vmas/discovery_lidar,pogema/lifelong}" ;;
  mini) : "${SEEDS:=0,1,2}" "${ALGORITHMS:=ippo}" "${TASKS:=vmas/navigation}" ;;
  paper) : "${SEEDS:=0,1,2,3,4}" "${ALGORITHMS:=ippo,isac}" "${TASKS:=vmas/navigation,vmas/discovery_lidar,pogema/lifelong}" ;;
  *) echo "--scale must be ci, mini or paper, got '$SCALE'" >&2; exit 2 ;;
esac

positive() {  # name value: a whole number >= 1, or stop naming the option
  if ! [[ "$2" =~ ^[0-9]+$ ]] || (( 10#$2 < 1 )); then
    echo "$1 must be a whole number of 1 or more, got '$2'" >&2; exit 2
  fi
}
[[ "$SEEDS" =~ ^[0-9]+(,[0-9]+)*$ ]] || { echo "--seeds must be comma-separated whole numbers (e.g. 0,1,2), got '$SEEDS'" >&2; exit 2; }
positive --team "$TEAM"
# --out: a folder, or one that can be made where its nearest existing parent is a writable folder
if [[ -e "$OUT" && ! -d "$OUT" ]]; then echo "--out $OUT is a file: give a folder for the runs and figures" >&2; exit 2; fi
PARENT=$OUT
while [[ ! -e "$PARENT" ]]; do PARENT=$(dirname "$PARENT"); done
if [[ ! -d "$PARENT" || ! -w "$PARENT" ]]; then
  echo "--out $OUT cannot be written (a file on its path, or no permission): give a writable folder" >&2; exit 2
fi
[[ -z "$JOBS" ]] || positive --jobs "$JOBS"
# the cores this process may use (nproc would honour OMP_NUM_THREADS instead)
CORES=$(python -c 'import os; print(len(os.sched_getaffinity(0)))')
: "${JOBS:=$(( CORES >= 2 ? 2 : 1 ))}"
# torch/OpenMP threads per job: its share of the cores (a run sharing 2 cores with three
# other jobs at default threads took 122-136 s per iteration, 14-20 s at one thread)
THREADS=$(( CORES / JOBS > 0 ? CORES / JOBS : 1 ))
case "$LAUNCHER" in
  joblib) LAUNCH=(hydra/launcher=joblib "hydra.launcher.n_jobs=$JOBS") ;;
  submitit_local) LAUNCH=(hydra/launcher=submitit_local hydra.launcher.timeout_min=600); THREADS=1 ;;
  *) LAUNCH=("hydra/launcher=$LAUNCHER") ;;  # e.g. mates_slurm: set reproduce.threads=<cpus_per_task>
esac
RUNS="$OUT/runs/$SCALE"
# at ci scale POGEMA is shrunk (64 agents on 32 x 32 maps take minutes per ci run on one thread)
POGEMA_SIZE=()
if [[ "$SCALE" == ci ]]; then POGEMA_SIZE=(task.num_agents=4 task.size=12 task.episode_length=20); fi
VMAS_TASKS=$(tr ',' '\n' <<< "$TASKS" | grep '^vmas/' | paste -sd, - || true)
POGEMA=$(tr ',' '\n' <<< "$TASKS" | grep -c '^pogema/' || true)
IPPO=$(tr ',' '\n' <<< "$ALGORITHMS" | grep -c '^ippo$' || true)

# sweep FIGURE CLASSIC_OF_VMAS CLASSIC_OF_POGEMA MODEL_OVERRIDES...: one multirun per task
# family (methods x seeds x cells; POGEMA's Classic network differs), each job as
# reproduce.job runs it; its multirun.yaml is kept for the figure's progress report.
sweep() {
  local figure=$1 vmas_classic=$2 pogema_classic=$3; shift 3
  local models=("$@")
  if [[ -n "$VMAS_TASKS" ]]; then
    run_sweep "$figure" "algorithm=$ALGORITHMS" "task=$VMAS_TASKS" "task.n_agents=$TEAM" "${models[@]//CLASSIC/$vmas_classic}"
  fi
  if [[ "$POGEMA" -gt 0 && "$IPPO" -gt 0 ]]; then
    run_sweep "$figure" algorithm=ippo task=pogema/lifelong "${models[@]//CLASSIC/$pogema_classic}" "${POGEMA_SIZE[@]}"
  fi
}

run_sweep() {
  local figure=$1; shift
  mkdir -p "$OUT/$figure/sweeps" "$RUNS"
  echo "== $figure, scale $SCALE: $* seed=$SEEDS (launcher $LAUNCHER, $JOBS jobs x $THREADS threads)"
  python -m benchmarl_mates.reproduce.progress "$RUNS" --watch 120 > "$OUT/$figure/progress.log" 2>&1 &
  local watcher=$!
  # seed last: Hydra varies the last override fastest, so parallel jobs differ in seed and
  # train their own solo phases instead of waiting for the same one
  python -m benchmarl_mates.reproduce.job -m "${LAUNCH[@]}" "scale=$SCALE" "reproduce.figure=$figure" \
    "reproduce.out=$OUT" "reproduce.threads=$THREADS" "$@" "${EXTRA[@]}" "seed=$SEEDS"
  kill "$watcher" 2>/dev/null || true
  # numbered after the figure's sweeps so far (tries.sh adds to Fig. 3's)
  local number
  number=$(( $(find "$OUT/$figure/sweeps" -name '*.yaml' | wc -l) + 1 ))
  cp "$RUNS/multirun.yaml" "$OUT/$figure/sweeps/$number.yaml"
}

# finish FIGURE: the progress of all its sweeps (exit 1 if a run failed), then its table and PNG
finish() {
  local figure=$1
  python -m benchmarl_mates.reproduce.progress "$RUNS" --sweeps "$OUT/$figure"/sweeps/*.yaml --check
  python -m benchmarl_mates.reproduce.aggregate "$figure" "$RUNS" "$OUT/$figure/$SCALE"
}
