# A ready SLURM launcher for reproduce/ (hydra-submitit-launcher, pip install ".[slurm]"):
#   reproduce/fig2.sh --scale paper --launcher mates_slurm hydra.launcher.partition=<yours>
# One job per run, one GPU and 8 cores each; reproduce.threads should match cpus_per_task.
defaults:
  - submitit_slurm

timeout_min: 720
nodes: 1
tasks_per_node: 1
cpus_per_task: 8
gpus_per_node: 1
mem_gb: 32
array_parallelism: 64
# a job past timeout_min (or preempted) is requeued up to this many times and resumes from
# its newest checkpoint (reproduce.checkpoint_frames), losing at most that many frames
max_num_timeout: 5
