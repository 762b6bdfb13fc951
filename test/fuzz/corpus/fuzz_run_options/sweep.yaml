scenarios: [S1, S2, 3]
berms: [tri, tra2]
heights: [1, 2]
speeds: "5:30:5"
seeds: [1, 2]
max_time: 12
jobs: 1
dry_run: true
no_charts: on
backend: slurm
mem: 2G
time: "01:00:00"
sbatch_arg: [--qos=long, --nice=10]
