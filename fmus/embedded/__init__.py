"""The module controller built for a slave's microcontroller: the FMU's model sources with a
freestanding harness, cross-compiled and linked without a heap.

May import: fmus, controllers.
"""
