"""How busy the machine is right now, for the few tests that must bound a time (a watchdog, a
signal, a refusal that must not block): a bound that holds on a quiet machine is multiplied by
the machine's present slowness, so a correct program passes on a loaded laptop and a hang still
fails. No test asserts speed itself: the benchmarks measure it, as ratios."""
import time

QUIET = 0.022  # s: the reference work below on a quiet 2-core machine of this project's kind (the median of 3)


def _work() -> float:
    start = time.perf_counter()
    total = 0
    for i in range(400_000):  # interpreter work, as the program's own set-up and bookkeeping are
        total += i * i % 7
    return time.perf_counter() - start


def pace() -> float:
    """How many times slower than QUIET the machine runs the reference work now (at least 1)."""
    return max(1.0, sorted(_work() for _ in range(3))[1] / QUIET)  # the median: one lucky slice is no pace


def bound(seconds: float) -> float:
    """A wall-clock bound of `seconds` on a quiet machine, stretched by the present pace."""
    return seconds * pace()
