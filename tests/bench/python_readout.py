"""The Python module's readout over 100,000 quaternions: one call on the
N x 4 array (the loop in C++) against a Python loop calling the bindings
once per sample, the obvious way without the array interface. Two pairs:
readout() (every readout: ISB, swing/spin, globe, helical) on the array
against readout() of each row, and isb_angles() on the array against
Rotation(w, x, y, z).isb() for each row.

Not a test (nothing is asserted on time); run it by hand:

    PYTHONPATH=build/python /usr/bin/python3 tests/bench/python_readout.py [N] [REPEATS]

It prints the median and the spread of the repeats for each, and the ratio
of the medians. On a loaded machine the spread says how far to trust them.
"""

import statistics
import sys
import time

import numpy as np

import swingspin


def timed(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 7
    rng = np.random.default_rng(1)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]

    def vectorised():
        return swingspin.readout(q)["elevation_deg"]

    def per_sample():
        readout = swingspin.readout
        return np.array([readout(row)["elevation_deg"][0] for row in q])

    # The ISB angles alone: the array function against a Rotation a sample.
    def isb_vectorised():
        return swingspin.isb_angles(q)

    def isb_per_sample():
        rotation = swingspin.Rotation
        return np.array([rotation(*row).isb() for row in q])

    print(f"swingspin {swingspin.__version__}, {n} quaternions, {repeats} repeats each")
    for label, fast, slow in (("readout (every readout)", vectorised, per_sample),
                              ("ISB angles", isb_vectorised, isb_per_sample)):
        # The same numbers either way (else the comparison means nothing).
        assert np.array_equal(fast(), slow()), f"{label}: the two ways disagree"
        v = timed(fast, repeats)
        p = timed(slow, repeats)
        mv, mp = statistics.median(v), statistics.median(p)
        print(f"{label}:")
        print(f"  one call on the N x 4 array: median {mv * 1e3:9.2f} ms  "
              f"(min {min(v) * 1e3:.2f}, max {max(v) * 1e3:.2f}; {mv / n * 1e9:.0f} ns a sample)")
        print(f"  a Python loop, one call each: median {mp * 1e3:9.2f} ms  "
              f"(min {min(p) * 1e3:.2f}, max {max(p) * 1e3:.2f}; {mp / n * 1e9:.0f} ns a sample)")
        print(f"  ratio of the medians: {mp / mv:.1f}x")


if __name__ == "__main__":
    main()
