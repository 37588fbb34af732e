"""An independent finite-element model of plain track, for testing the twin against data it did not make.

Nothing here imports turnout_twin: the track, the solver and the load model are written
from the textbook, so a shared mistake with `turnout_twin.vti` is unlikely. What differs
from the twin's model on purpose (model-form error the twin must live with):

- the rail is Euler-Bernoulli or Timoshenko (shear-flexible, interdependent interpolation
  after Friedman & Kosmatka 1993), 4 elements per bay;
- each sleeper is a flexible beam (8 elements over its length) instead of a rigid body,
  and the ballast under each sleeper end is a bed of springs spread over the outer
  0.85 m of that half (from the sleeper end to 0.30 m inside the rail seat), not one spring
  under the rail seat; the hidden "trackbed stiffness per bearer end" is the support that bed and
  the sleeper's bending give at the rail seat (`seat_stiffness`), the quantity one spring per end
  in a rigid-bearer model stands for;
- the track goes on beyond the instrumented length (approach and departure bearers);
- a void is a gap under the whole sleeper end (every spring of its bed), resolved exactly
  per load position (a small complementarity problem), not linearised;
- loads are moving forces (quasi-static: influence lines by reciprocity; dynamic: Newmark
  average-acceleration time stepping of the full mass-spring-damper system).

Units SI throughout; displacement positive downwards.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

E_STEEL = 210e9
G_STEEL = 81e9


@dataclass(frozen=True)
class Rail:
    bending_stiffness_n_m2: float = 210e9 * 3038e-8     # 60E1 (EN 13674-1): I = 3038 cm^4
    mass_kg_per_m: float = 60.2
    shear_area_m2: float = 0.4 * 76.7e-4                  # kappa ~ 0.4 of A = 76.7 cm^2 (vertical shear of a rail)
    timoshenko: bool = False


@dataclass(frozen=True)
class Sleeper:
    length_m: float = 2.6
    mass_kg: float = 280.0
    bending_stiffness_n_m2: float = 4.0e6                 # concrete B70-type, order of magnitude
    rail_seat_m: float = 0.75                             # half of the 1.5 m rail-seat spacing
    bed_inner_m: float = 0.45                             # ballast bed from here to the sleeper end, each half


@dataclass
class Track:
    """Plain track: `n` sleepers at `spacing_m`, first at x = x0_m; stiffness per sleeper end (n, 2)."""

    n: int
    spacing_m: float
    x0_m: float
    ballast_k_n_per_m: np.ndarray                         # (n, 2) total bed stiffness of each end
    pad_k_n_per_m: float = 120e6
    pad_c_ns_per_m: float = 40e3
    ballast_c_ns_per_m: float = 80e3
    rail: Rail = field(default_factory=Rail)
    sleeper: Sleeper = field(default_factory=Sleeper)
    void_gap_m: np.ndarray | None = None                  # (n, 2)
    elements_per_bay: int = 4

    @property
    def sleeper_x_m(self) -> np.ndarray:
        return self.x0_m + self.spacing_m * np.arange(self.n)


def _beam_element(ei: float, ga: float | None, m: float, le: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of a 2-node beam element (w, theta per node)."""
    phi = 0.0 if ga is None else 12.0 * ei / (ga * le ** 2)
    c = ei / ((1.0 + phi) * le ** 3)
    k = c * np.array([[12, 6 * le, -12, 6 * le],
                      [6 * le, (4 + phi) * le ** 2, -6 * le, (2 - phi) * le ** 2],
                      [-12, -6 * le, 12, -6 * le],
                      [6 * le, (2 - phi) * le ** 2, -6 * le, (4 + phi) * le ** 2]])
    mm = m * le / 420.0 * np.array([[156, 22 * le, 54, -13 * le],
                                    [22 * le, 4 * le ** 2, 13 * le, -3 * le ** 2],
                                    [54, 13 * le, 156, -22 * le],
                                    [-13 * le, -3 * le ** 2, -22 * le, 4 * le ** 2]])
    return k, mm


def shape_functions(xi: np.ndarray, le: float, phi: float) -> np.ndarray:
    """Displacement shape functions (..., 4) at xi in [0, 1]; Hermite cubics when phi = 0."""
    xi = np.asarray(xi, float)
    a = 1.0 / (1.0 + phi)
    return np.stack([a * (1 - 3 * xi ** 2 + 2 * xi ** 3 + phi * (1 - xi)),
                     a * le * (xi - 2 * xi ** 2 + xi ** 3 + 0.5 * phi * (xi - xi ** 2)),
                     a * (3 * xi ** 2 - 2 * xi ** 3 + phi * xi),
                     a * le * (-xi ** 2 + xi ** 3 - 0.5 * phi * (xi - xi ** 2))], axis=-1)


class TrackFE:
    """Assembled track. DOFs: both rails' nodes (w, theta), then each sleeper's nodes (w, theta)."""

    SLEEPER_Y = np.array([-1.3, -1.0, -0.75, -0.45, 0.0, 0.45, 0.75, 1.0, 1.3])

    def __init__(self, track: Track):
        self.track = t = track
        ne = t.elements_per_bay
        self.le = t.spacing_m / ne
        self.n_rail_nodes = (t.n - 1) * ne + 1
        self.rail_x = t.x0_m + self.le * np.arange(self.n_rail_nodes)
        ys = self.SLEEPER_Y * (t.sleeper.length_m / 2.6)
        ys[[2, 6]] = -t.sleeper.rail_seat_m, t.sleeper.rail_seat_m
        self.sleeper_y = ys
        nsn = ys.size
        n_rail = 2 * self.n_rail_nodes
        self.n_dof = 2 * n_rail + t.n * nsn * 2
        rows, cols, kv, mv = [], [], [], []

        def add(dofs, ke, me):
            r, c = np.meshgrid(dofs, dofs, indexing="ij")
            rows.append(r.ravel())
            cols.append(c.ravel())
            kv.append(ke.ravel())
            mv.append(me.ravel())

        rail = t.rail
        ga = G_STEEL * rail.shear_area_m2 if rail.timoshenko else None
        self.phi = 0.0 if ga is None else 12.0 * rail.bending_stiffness_n_m2 / (ga * self.le ** 2)
        ke, me = _beam_element(rail.bending_stiffness_n_m2, ga, rail.mass_kg_per_m, self.le)
        for r in range(2):
            for e in range(self.n_rail_nodes - 1):
                d0 = self.rail_dof(r, e)
                add(np.array([d0, d0 + 1, d0 + 2, d0 + 3]), ke, me)
        sl = t.sleeper
        m_sl = sl.mass_kg / sl.length_m
        for b in range(t.n):
            for j in range(nsn - 1):
                lj = ys[j + 1] - ys[j]
                ke_s, me_s = _beam_element(sl.bending_stiffness_n_m2, None, m_sl, lj)
                d0 = self.sleeper_dof(b, j)
                add(np.array([d0, d0 + 1, d0 + 2, d0 + 3]), ke_s, me_s)
        # pads: rail node over the seat to the sleeper's seat node
        kp = np.array([[1.0, -1.0], [-1.0, 1.0]])
        cvals = []
        crow, ccol = [], []
        for b in range(t.n):
            node = b * ne
            for r, seat in ((0, 2), (1, 6)):
                dofs = np.array([self.rail_dof(r, node), self.sleeper_dof(b, seat)])
                add(dofs, t.pad_k_n_per_m * kp, np.zeros((2, 2)))
                rr, cc = np.meshgrid(dofs, dofs, indexing="ij")
                crow.append(rr.ravel())
                ccol.append(cc.ravel())
                cvals.append((t.pad_c_ns_per_m * kp).ravel())
        # ballast beds (springs to ground at the bed nodes, weights = tributary lengths)
        self.bed_nodes, self.bed_weights = self._bed()
        self.bed_k = np.zeros((t.n, 2, len(self.bed_nodes[0])))
        for b in range(t.n):
            for s in range(2):
                for i, (node, w) in enumerate(zip(self.bed_nodes[s], self.bed_weights)):
                    gap = 0.0 if t.void_gap_m is None else float(t.void_gap_m[b, s])
                    kk = t.ballast_k_n_per_m[b, s] * w
                    self.bed_k[b, s, i] = kk
                    d = self.sleeper_dof(b, node)
                    if gap <= 0.0:
                        add(np.array([d]), np.array([[kk]]), np.zeros((1, 1)))
                    crow.append(np.array([d]))
                    ccol.append(np.array([d]))
                    cvals.append(np.array([t.ballast_c_ns_per_m * w]))
        shape = (self.n_dof, self.n_dof)
        r, c = np.concatenate(rows), np.concatenate(cols)
        self.K = sp.csc_matrix((np.concatenate(kv), (r, c)), shape=shape)
        self.M = sp.csc_matrix((np.concatenate(mv), (r, c)), shape=shape)
        self.C = sp.csc_matrix((np.concatenate(cvals), (np.concatenate(crow), np.concatenate(ccol))), shape=shape)
        self._lu = None

    def _bed(self):
        ys = self.sleeper_y
        half = self.track.sleeper.length_m / 2.0
        inner = self.track.sleeper.bed_inner_m
        right = [j for j, y in enumerate(ys) if y >= inner - 1e-9]
        yr = ys[right]
        edges = np.concatenate([[inner], 0.5 * (yr[1:] + yr[:-1]), [half]])
        w = np.diff(edges)
        w = w / w.sum()
        left = [ys.size - 1 - j for j in right]
        # side 0 (cess) is the y < 0 half, side 1 (6ft) the y > 0 half
        return (left, right), w

    def rail_dof(self, rail: int, node: int) -> int:
        return 2 * (rail * self.n_rail_nodes + node)

    def sleeper_dof(self, b: int, node: int) -> int:
        return 4 * self.n_rail_nodes + 2 * (b * self.sleeper_y.size + node)

    def seat_dof(self, b: int, side: int) -> int:
        """The w DOF of the sleeper under rail `side` (the sensor position)."""
        return self.sleeper_dof(b, 2 if side == 0 else 6)

    @property
    def lu(self):
        if self._lu is None:
            self._lu = spla.splu(self.K)
        return self._lu

    def load_vectors(self, rail: int, x: np.ndarray):
        """DOF indices (..., 4) and consistent nodal weights (..., 4) of a unit force at x on a rail."""
        x = np.asarray(x, float)
        s = (x - self.rail_x[0]) / self.le
        e = np.clip(np.floor(s).astype(int), 0, self.n_rail_nodes - 2)
        xi = np.clip(s - e, 0.0, 1.0)
        n = shape_functions(xi, self.le, self.phi)
        d0 = 2 * (rail * self.n_rail_nodes + e)
        dofs = d0[..., None] + np.arange(4)
        on = (x >= self.rail_x[0]) & (x <= self.rail_x[-1])
        return dofs, n * on[..., None]

    def influence(self, dofs: list[int]) -> np.ndarray:
        """Static displacement field (n_dof, len(dofs)) for unit forces at `dofs` (linear track)."""
        f = np.zeros((self.n_dof, len(dofs)))
        f[dofs, np.arange(len(dofs))] = 1.0
        return self.lu.solve(f)


def _sleeper_alone(bed_c: float, bed_6: float, sl: Sleeper) -> tuple[float, float]:
    """Rail-seat stiffness (cess, 6ft) of one sleeper on beds of total stiffness bed_c, bed_6,
    both seats loaded alike (an axle), no rail."""
    ys = TrackFE.SLEEPER_Y * (sl.length_m / 2.6)
    ys[[2, 6]] = -sl.rail_seat_m, sl.rail_seat_m
    nsn = ys.size
    k = np.zeros((2 * nsn, 2 * nsn))
    for j in range(nsn - 1):
        ke, _ = _beam_element(sl.bending_stiffness_n_m2, None, 1.0, ys[j + 1] - ys[j])
        k[2 * j:2 * j + 4, 2 * j:2 * j + 4] += ke
    right = [j for j, y in enumerate(ys) if y >= sl.bed_inner_m - 1e-9]
    yr = ys[right]
    w = np.diff(np.concatenate([[sl.bed_inner_m], 0.5 * (yr[1:] + yr[:-1]), [sl.length_m / 2.0]]))
    w = w / w.sum()
    for kb, nodes in ((bed_c, [nsn - 1 - j for j in right]), (bed_6, right)):
        for node, wi in zip(nodes, w):
            k[2 * node, 2 * node] += kb * wi
    f = np.zeros(2 * nsn)
    f[[4, 12]] = 1.0
    u = np.linalg.solve(k, f)
    return 1.0 / u[4], 1.0 / u[12]


def seat_stiffness(bed_k_n_per_m: np.ndarray, sleeper: Sleeper | None = None) -> np.ndarray:
    """Support stiffness at the rail seats (n, 2) of sleepers on beds of total stiffness (n, 2) per half.

    Both rail seats loaded alike (an axle), no rail: each seat's load over its deflection.
    This, the support a rigid bearer on one spring per end stands for, is what the hidden
    truth of a case names "trackbed stiffness per bearer end"; the sleeper's own bending
    makes it somewhat softer than the bed alone (and couples the two ends of one sleeper).
    """
    sl = sleeper or Sleeper()
    bed = np.asarray(bed_k_n_per_m, float).reshape(-1, 2)
    return np.array([_sleeper_alone(bc, b6, sl) for bc, b6 in bed])


def bed_for_seat_stiffness(seat_k_n_per_m: np.ndarray, sleeper: Sleeper | None = None) -> np.ndarray:
    """Inverse of seat_stiffness (n, 2), by fixed-point iteration per sleeper (to 1e-6)."""
    target = np.asarray(seat_k_n_per_m, float).reshape(-1, 2)
    bed = target.copy()
    for _ in range(100):
        got = seat_stiffness(bed, sleeper)
        if np.max(np.abs(got / target - 1.0)) < 1e-6:
            return bed
        bed = bed * target / got
    raise RuntimeError("bed_for_seat_stiffness did not converge")
