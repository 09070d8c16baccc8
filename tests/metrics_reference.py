"""Reference numbers for tests/metrics.rs, from the independent oracle (../shared/oracle, docs/method.md §5).

Run: python3 tests/metrics_reference.py ../shared/oracle   (numpy + scipy)
epsilon_l1 and primitive_wrenches are the oracle's own functions (qhull); eps_linf and the volume use
scipy's qhull the same way; min_mu is bracketed by LPs on inscribed / circumscribed 512-sided pyramids.
"""
import itertools, json, math, sys
import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull
sys.path.insert(0, sys.argv[1])
import verify as v
import optimum as o

MU = 0.36
np.set_printoptions(precision=17)

def eps_linf(P, N, mu, m, com, rmax):
    W = v.primitive_wrenches(P, N, mu, m, com, rmax).reshape(len(P), m, 6)
    sums = [np.sum([([np.zeros(6)] + list(W[i]))[c[i]] for i in range(len(P))], axis=0)
            for c in itertools.product(range(m + 1), repeat=len(P))]
    return v.epsilon_l1(np.array(sums))

def volume(P, N, mu, m, com, rmax):
    return ConvexHull(v.primitive_wrenches(P, N, mu, m, com, rmax)).volume

def fc_pyramid(P, N, mu, m, com, rmax):
    return v.force_closure_lp(v.primitive_wrenches(P, N, mu, m, com, rmax))[0]

def min_mu_bracket(P, N, com, rmax, m=512):
    """exact closure at mu  =>  circumscribed pyramid (mu / cos(pi/m)) closes; inscribed closes => exact closes."""
    def root(scale):
        lo, hi = 0.0, 10.0
        for _ in range(40):
            mid = (lo + hi) / 2
            if fc_pyramid(P, N, mid * scale, m, com, rmax): hi = mid
            else: lo = mid
        return hi
    return root(1.0 / math.cos(math.pi / m)), root(1.0)

def report(name, P, N, com, rmax):
    P = [np.array(p, float) for p in P]; N = [np.array(n, float) for n in N]
    out = {"eps_l1_m4": v.epsilon_l1(v.primitive_wrenches(P, N, MU, 4, com, rmax)),
           "eps_l1_m8": v.epsilon_l1(v.primitive_wrenches(P, N, MU, 8, com, rmax)),
           "eps_linf_m4": eps_linf(P, N, MU, 4, com, rmax),
           "volume_m8": volume(P, N, MU, 8, com, rmax),
           "min_mu_bracket": min_mu_bracket(P, N, com, rmax)}
    print(name, json.dumps(out))

# Regular tetrahedron of tetrahedron.obj: centroid 0, r_max sqrt(3); faces (outward CCW) and inward normals.
T = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
tfaces = [[1, 2, 0], [3, 0, 2], [3, 2, 1], [3, 1, 0]]
tpoly = [T[f] for f in tfaces]
tn = [-np.cross(p[1] - p[0], p[2] - p[0]) / np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0])) for p in tpoly]
com, rmax = np.zeros(3), math.sqrt(3)
report("tet_centroids", [p.mean(0) for p in tpoly], tn, com, rmax)
off = [p.mean(0) + 0.3 * (p[0] - p.mean(0)) + 0.1 * (p[1] - p.mean(0)) for p in tpoly]
report("tet_offset", off, tn, com, rmax)
# Cube [-1,1]^3, contacts on the four side faces x=+-1, y=+-1, not symmetric; com 0, r_max sqrt(3).
cp = [[1, 0.2, 0.1], [-1, -0.3, 0.4], [0.1, 1, -0.5], [-0.2, -1, 0.3]]
cn = [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]]
report("cube_sides", cp, cn, com, rmax)
# Same cube, centre of mass moved off the middle, torque scale 2.5 (frame handling).
report("cube_sides_shifted_com", cp, cn, np.array([0.3, -0.2, 0.1]), 2.5)
for K in (3, 8):
    cand = [o.lattice(p, K) for p in tpoly]
    best = 0.0
    for combo in itertools.product(*[range(len(c)) for c in cand]):
        best = max(best, v.epsilon_l1(v.primitive_wrenches([cand[j][combo[j]] for j in range(4)], tn, MU, 4, com, rmax)))
    print("tet_brute_force K=%d" % K, repr(best))
print("lattice K=8 face0", repr(o.lattice(tpoly[0], 8).tolist()))
print("lattice K=5 square", repr(o.lattice([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], 5).tolist()))
