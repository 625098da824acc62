"""How every benchmark times: the best of several repeats (shared, noisy machines)."""

import time


def best(fn, repeat=5, number=1):
    """Best wall time of one call of fn, seconds: the least over ``repeat`` runs of ``number``
    calls."""
    return best_with_result(fn, repeat, number)[0]


def best_with_result(fn, repeat=3, number=1):
    """(best wall time of one call s, the last result) of fn."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            result = fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times), result
