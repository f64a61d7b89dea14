# The network study of the drive damping: paper_3module_compliant_damped.yaml against the mean
# latency of every message (a normal jitter model) and its jitter, one seed — the grid of
# network_study_compliant.yaml, so the two maps read side by side.
#   vdcsim sweep scenarios/network_study_damped.yaml   → runs/network_study_damped/results.csv, results.png
name: network_study_damped
base: paper_3module_compliant_damped.yaml
set:
  network.latency: {type: normal, mean: 0.0, std: 0.0}
  duration: 2.0
axes:
  - key: network.latency.mean
    values: [0.0, 5.0e-5, 1.0e-4, 1.5e-4, 2.0e-4, 2.25e-4, 2.5e-4, 2.75e-4]
  - key: network.latency.std
    values: [0.0, 2.5e-5, 5.0e-5]
plot: {x: network.latency.mean, y: network.latency.std, metric: max_error}
