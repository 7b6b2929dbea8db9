"""Every object's trajectory database in one table, for one vectorised lookup per evaluation."""

from __future__ import annotations

import numpy as np

from drake_push.capture.geometry import START_GAP
from drake_push.capture.trajectory_db import TrajectoryDB
from drake_push.core.errors import InputError


class StackedDatabases:
    """The trajectory databases of a scene's objects concatenated, so that one gather serves
    every object and sample (the per-object lookups of :class:`TrajectoryDB`, vectorised across
    objects with per-row grid parameters)."""

    def __init__(self, dbs: list[TrajectoryDB]) -> None:
        first = dbs[0]
        if any(d.spec.ds != first.spec.ds or len(d.pressures) != len(first.pressures)
               or d.poses.shape[2] != first.poses.shape[2] for d in dbs):
            raise InputError("clutter scene: the objects' databases need the same ds, length and "
                             "number of variants")
        self.ds, self.K, self.pressures = first.spec.ds, first.poses.shape[2], first.pressures
        unique: dict[int, int] = {}
        grids, cell_off, row_off, n_cells, n_rows = [], [], [], 0, 0
        for d in dbs:
            if id(d) not in unique:
                unique[id(d)] = len(grids)
                grids.append(d)
                cell_off.append(n_cells)
                row_off.append(n_rows)
                n_cells += d.x_contact.size
                n_rows += d.poses.shape[1]
        g = [unique[id(d)] for d in dbs]
        self.y0 = np.array([d.y[0] for d in dbs])
        self.dy = np.array([d.spec.dy for d in dbs])
        self.ny = np.array([len(d.y) for d in dbs])
        self.nt = np.array([len(d.theta) for d in dbs])
        self.period = np.array([d.period for d in dbs])
        self.dth = np.array([d.spec.dtheta for d in dbs])
        self.cell0 = np.array([cell_off[k] for k in g])
        self.xc = np.concatenate([d.x_contact.ravel() for d in grids])
        self.xb = np.concatenate([d.x_back.ravel() for d in grids])
        self.row = np.concatenate([np.where(d.row >= 0, d.row + row_off[k], -1).ravel()
                                   for k, d in enumerate(grids)])
        # float64 once here: the per-evaluation gathers then need no conversion
        self.poses = np.concatenate([d.poses for d in grids], axis=1).astype(float)
        self.grasp_s = np.concatenate([d.grasp_s for d in grids], axis=1)
        self.jam_s = np.concatenate([d.jam_s for d in grids], axis=1)
        self.length = np.array([d.spec.length for d in dbs])

    def _grid(self, o: np.ndarray, X: np.ndarray):
        fy = (X[:, 1] - self.y0[o]) / self.dy[o]
        per = self.period[o]
        ft = np.where(per > 0, np.mod(X[:, 2], np.where(per > 0, per, 1.0)) / self.dth[o], 0.0)
        return fy, ft

    def interval(self, o: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Conservative (x_back, x_contact) over the grid cell's corners; off the grid (inf, -inf)."""
        fy, ft = self._grid(o, X)
        ny, nt = self.ny[o], self.nt[o]
        inside = (fy > -1) & (fy < ny)
        i0 = np.floor(fy).astype(int)
        j0 = np.floor(ft).astype(int) % nt
        front = np.full(len(X), -np.inf)
        back = np.full(len(X), np.inf)
        for i in (np.minimum(np.maximum(i0, 0), ny - 1), np.minimum(np.maximum(i0 + 1, 0), ny - 1)):
            for j in (j0, (j0 + 1) % nt):
                c = self.cell0[o] + i * nt + j
                front = np.maximum(front, self.xc[c])
                back = np.minimum(back, self.xb[c])
        return np.where(inside, back, np.inf), np.where(inside, front, -np.inf)

    def shift(self, o: np.ndarray, X: np.ndarray):
        fy, ft = self._grid(o, X)
        i = np.rint(fy).astype(int)
        on = (i >= 0) & (i < self.ny[o])
        i = np.minimum(np.maximum(i, 0), self.ny[o] - 1)
        j = np.rint(ft).astype(int) % self.nt[o]
        c = self.cell0[o] + i * self.nt[o] + j
        row = np.where(on, self.row[c], -1)
        shift = np.where(row >= 0, X[:, 0] - (self.xc[c] + START_GAP), 0.0)
        resid = np.stack([shift, X[:, 1] - (self.y0[o] + i * self.dy[o]), X[:, 2] - j * self.dth[o]], -1)
        return row, shift, resid

    def grasp_distance(self, o: np.ndarray, X: np.ndarray) -> np.ndarray:
        row, shift, _ = self.shift(o, X)
        return np.where(row >= 0, self.grasp_s[:, np.maximum(row, 0)] + shift, np.inf)

    def predict(self, o: np.ndarray, X: np.ndarray, s: np.ndarray, D: float):
        """Poses (P, R, T, 3) in h0 of rows X (R, 3) of objects o (R,) after hand travel s (T,)
        up to D; or, before gathering anything, the first row whose push runs past its database
        ("beyond", row) or that jams the hand within D ("jam", row)."""
        row, shift, resid = self.shift(o, X)
        touched_rows = row >= 0
        past = touched_rows & (D - shift > self.length[o] + 1e-9)
        if past.any():
            return "beyond", int(np.argmax(past))
        jam = np.where(touched_rows, self.jam_s[:, np.maximum(row, 0)] + shift, np.inf)
        jams = (jam <= D - self.ds).any(axis=0)
        if jams.any():
            return "jam", int(np.argmax(jams))
        sigma = s[None, :] - shift[:, None]
        touched = touched_rows[:, None] & (sigma > 0)
        k = np.minimum(np.maximum(sigma / self.ds, 0.0), self.K - 1.0)
        k0 = np.minimum(k.astype(int), self.K - 2)
        f = (k - k0)[None, :, :, None]
        r = np.maximum(row, 0)[:, None]
        a = self.poses[:, r, k0]
        traj = a + f * (self.poses[:, r, k0 + 1] - a) + resid[None, :, None, :]
        return np.where(touched[None, :, :, None], traj, X[None, :, None, :])
