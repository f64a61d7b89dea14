# The network study (network_study.yaml: 63 runs of 2 s) on a coarse grid that runs in seconds:
# 6 runs of 0.5 s, one seed.
#   vdcsim sweep scenarios/network_study_quick.yaml   → runs/network_study_quick/results.csv, results.png
name: network_study_quick
base: paper_3module.yaml
set:
  network.latency: {type: normal, mean: 0.0, std: 0.0}
  duration: 0.5
axes:
  - key: network.latency.mean
    values: [0.0, 1.0e-4, 2.5e-4]
  - key: network.latency.std
    values: [0.0, 5.0e-5]
plot: {x: network.latency.mean, y: network.latency.std, metric: max_error}
