# The paper's experiment over a SpaceWire-like daisy-chain bus (paper §2.1): the master polls A and
# C from each module in turn and broadcasts B and D; 100 Mbit/s, 0.6 µs per module passed, 64-bit
# numbers and a 64-bit header per frame, and computation times for the master's two steps and the
# slaves' step 4 (a PowerPC 405 master and FPGA slaves: tens of µs and a few µs).
extends: paper_3module.yaml
name: paper_3module_bus
description: The paper's experiment over a 100 Mbit/s daisy-chain bus with computation times
network:
  latency: {type: bus, bit_rate: 100.0e+6, hop_delay: 0.6e-6, header_bits: 64, word_bits: 64}
  compute_master: {type: uniform, low: 40.0e-6, high: 60.0e-6}
  compute_slave: {type: fixed, value: 5.0e-6}
  loss: 0.0
