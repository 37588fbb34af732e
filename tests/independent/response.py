"""Track response to moving axle loads: quasi-static (influence lines, exact voids) and dynamic (Newmark)."""
from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from independent.fe import TrackFE


def _void_dofs(fe: TrackFE) -> tuple[list[int], np.ndarray, np.ndarray]:
    """Bed DOFs of voided ends, their spring stiffness and gap."""
    t = fe.track
    dofs, k, g = [], [], []
    if t.void_gap_m is None:
        return dofs, np.zeros(0), np.zeros(0)
    for b, s in zip(*np.nonzero(t.void_gap_m > 0)):
        for i, node in enumerate(fe.bed_nodes[s]):
            dofs.append(fe.sleeper_dof(b, node))
            k.append(fe.bed_k[b, s, i])
            g.append(float(t.void_gap_m[b, s]))
    return dofs, np.array(k), np.array(g)


def _contact(w0: np.ndarray, flex: np.ndarray, k: np.ndarray, gap: np.ndarray) -> np.ndarray:
    """Spring forces f >= 0 with f = k max(0, w0 - flex f - gap), per row of w0 (T, V): active set."""
    f = np.zeros_like(w0)
    for t in np.flatnonzero(np.any(w0 > gap, axis=1)):
        active = w0[t] > gap
        for _ in range(50):
            a = np.flatnonzero(active)
            ft = np.zeros(k.size)
            if a.size:
                ft[a] = np.linalg.solve(np.diag(1.0 / k[a]) + flex[np.ix_(a, a)], w0[t, a] - gap[a])
            w = w0[t] - flex @ ft
            new = np.where(active, ft > 0, w > gap)
            if np.array_equal(new, active):
                break
            active = new
        else:
            raise RuntimeError(f"void contact did not settle at sample {t}")
        f[t] = ft
    return f


def quasi_static(fe: TrackFE, sensors: list[tuple[int, int]], axle_x: np.ndarray, axle_load_n: np.ndarray
                 ) -> np.ndarray:
    """Downward displacement (T, S) at the sensors' sleeper seats; axle_x (T, A), both wheels at x."""
    s_dofs = [fe.seat_dof(b, s) for b, s in sensors]
    v_dofs, kv, gv = _void_dofs(fe)
    cols = s_dofs + v_dofs
    x = fe.influence(cols)                 # reciprocity: column j = influence line of DOF j
    out = np.zeros((axle_x.shape[0], len(cols)))
    for a in range(axle_x.shape[1]):
        for rail in (0, 1):
            dofs, n = fe.load_vectors(rail, axle_x[:, a])
            on = np.any(n != 0, axis=1)
            if not on.any():
                continue
            out[on] += 0.5 * axle_load_n[a] * np.einsum("tk,tks->ts", n[on], x[dofs[on]])
    if not v_dofs:
        return out
    ns = len(s_dofs)
    flex = x[v_dofs][:, ns:]
    f = _contact(out[:, ns:], flex, kv, gv)
    return out[:, :ns] - f @ x[v_dofs][:, :ns]


def dynamic(fe: TrackFE, sensors: list[tuple[int, int]], axle_x: np.ndarray, axle_load_n: np.ndarray, dt: float,
            ramp_m: float = 6.0, rayleigh_beta: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """Newmark (average acceleration) moving-force run; returns (displacement, velocity) (T, S), downwards.

    axle_x is sampled at dt. Loads ramp on over the first `ramp_m` of rail so the
    entry of an axle at the model's end does not ring through the track.
    """
    if fe.track.void_gap_m is not None and np.any(fe.track.void_gap_m > 0):
        raise ValueError("the dynamic model is linear: no voids")
    K, M = fe.K, fe.M
    C = fe.C + rayleigh_beta * K
    a0, a1 = 4.0 / dt ** 2, 2.0 / dt
    lu = spla.splu((K + a0 * M + a1 * C).tocsc())
    n = fe.n_dof
    u, v, acc = np.zeros(n), np.zeros(n), np.zeros(n)
    s_dofs = np.array([fe.seat_dof(b, s) for b, s in sensors])
    T = axle_x.shape[0]
    disp, vel = np.zeros((T, s_dofs.size)), np.zeros((T, s_dofs.size))
    x_start = fe.rail_x[0]
    for t in range(T):
        f = np.zeros(n)
        for rail in (0, 1):
            dofs, w = fe.load_vectors(rail, axle_x[t])
            ramp = np.clip((axle_x[t] - x_start) / ramp_m, 0.0, 1.0)
            ramp = ramp * ramp * (3 - 2 * ramp)
            np.add.at(f, dofs.ravel(), (w * (0.5 * axle_load_n * ramp)[:, None]).ravel())
        rhs = f + M @ (a0 * u + 2 * a1 * v + acc) + C @ (a1 * u + v)
        un = lu.solve(rhs)
        vn = a1 * (un - u) - v
        acc = a0 * (un - u) - 2 * a1 * v - acc
        u, v = un, vn
        disp[t], vel[t] = u[s_dofs], v[s_dofs]
    return disp, vel
