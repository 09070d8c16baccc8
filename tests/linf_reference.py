"""Reference ε_L∞ of the near-degenerate grasps of tests/linf.rs, by the oracle's qhull.

Run: python3 tests/linf_reference.py ../shared/oracle   (numpy + scipy)
The grasps are rebuilt from the same splitmix64 sequence as the test; ε_L∞ is the oracle's epsilon_l1
(qhull) of the 625 sums of one choice per contact; NaN where qhull refuses the input (QhullError: it
finds it flat to its precision, also on sets that span 6-D).
"""
import itertools, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import verify as v
from scipy.spatial import ConvexHull, QhullError

MASK = (1 << 64) - 1

class Rng:
    def __init__(self, seed):
        self.x = seed
    def next(self):
        self.x = (self.x + 0x9e3779b97f4a7c15) & MASK
        z = self.x
        z = ((z ^ (z >> 30)) * 0xbf58476d1ce4e5b9) & MASK
        z = ((z ^ (z >> 27)) * 0x94d049bb133111eb) & MASK
        z ^= z >> 31
        return (z >> 11) / float(1 << 53) * 2.0 - 1.0
    def vec(self, s):
        return np.array([self.next(), self.next(), self.next()]) * s

FAMILIES = [
    [([1, 0, 0], [-1, 0, 0]), ([-1, 0, 0], [1, 0, 0]), ([1, 0, 0], [-1, 0, 0]), ([-1, 0, 0], [1, 0, 0])],
    [([1, .2, .1], [-1, 0, 0]), ([1, .2, .1], [-1, 0, 0]), ([-1, .2, .1], [1, 0, 0]), ([.1, 1, 0], [0, -1, 0])],
    [([1, .5, .5], [-1, 0, 0]), ([1, -.5, .5], [-1, 0, 0]), ([-1, .5, -.5], [1, 0, 0]), ([-1, -.5, -.5], [1, 0, 0])],
]

rng, out = Rng(23), []
for k in range(60):
    noise = 1e-7 if k % 2 == 0 else 1e-12
    P, N = [], []
    for p, n in FAMILIES[k % 3]:
        P.append(np.array(p, float) + rng.vec(noise))
        n = np.array(n, float) + rng.vec(noise)
        N.append(n / np.linalg.norm(n))
    W = v.primitive_wrenches(P, N, 0.36, 4, np.zeros(3), 1.0).reshape(4, 4, 6)
    sums = [np.sum([([np.zeros(6)] + list(W[i]))[c[i]] for i in range(4)], axis=0)
            for c in itertools.product(range(5), repeat=4)]
    try:
        ConvexHull(np.array(sums))
        out.append(v.epsilon_l1(np.array(sums)))
    except QhullError:
        out.append(float("nan"))
fmt = lambda x: "f64::NAN" if x != x else repr(float(x))
print(",\n".join(", ".join(fmt(x) for x in out[i:i + 4]) for i in range(0, 60, 4)))
