# The network study of the paper's experiment: tracking error against the latency of every
# message (mean of a normal jitter model) and its jitter, three seeds each. A cycle needs four
# messages, so at a mean latency near T/4 = 250 µs it stops fitting into the 1 ms period.
#   vdcsim sweep scenarios/network_study.yaml      → runs/network_study/results.csv, results.png
name: network_study
base: paper_3module.yaml
set:
  network.latency: {type: normal, mean: 0.0, std: 0.0}
  duration: 2.0
axes:
  - key: network.latency.mean
    values: [0.0, 2.5e-5, 5.0e-5, 1.0e-4, 1.5e-4, 2.0e-4, 2.5e-4]
  - key: network.latency.std
    values: [0.0, 2.0e-5, 5.0e-5]
  - key: seed
    values: [1, 2, 3]
plot: {x: network.latency.mean, y: network.latency.std, metric: max_error}
