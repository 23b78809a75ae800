"""Bank as a piecewise-linear program of time: node values spread evenly over a span.

The reach search's program (reach.py) and the planner's node fallback (planner.py): genes per
program are the node values v_0..v_{K-1} as fractions of the bank limit, then the span [s]:
  Phi(t) = Phi_lim (v_j (1 - f) + v_{j+1} f),  x = clip(t / cell, 0, K - 1), j = min(floor x, K - 2),
  f = x - j, cell = span / (K - 1),
held at v_{K-1} after the span. Unlike the Fourier series (C-2-b), whose normalisation caps
the first seconds' bank near 47 deg (60 / 4 (1 + 3 / sqrt 2)) and cannot hold a turn and then
level the wings, a node program can bank at the limit and roll out: the max-range shape of a
vehicle released heading away from its target.
"""
import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class NodeProgram:
    """Piecewise-linear bank program (module docstring) with `nodes` values and a span gene."""
    bank_limit_rad: float
    nodes: int

    @property
    def n_genes(self):
        return self.nodes + 1

    def bank(self, genes, times):
        """Bank [rad] (T, N) of the programs genes (N, n_genes) at times (T,) [s], or at times
        (T, N) (one column per program)."""
        genes = np.atleast_2d(np.asarray(genes, dtype=float))
        values, span = genes[:, :self.nodes], genes[:, self.nodes]
        last = self.nodes - 1
        t = np.asarray(times, dtype=float)
        x = np.clip((t[:, None] if t.ndim == 1 else t) / (span / last), 0.0, float(last))
        j = np.minimum(x.astype(int), last - 1)
        f = x - j
        columns = np.arange(genes.shape[0])[None, :]
        banked = values[columns, j] * (1.0 - f) + values[columns, j + 1] * f
        return self.bank_limit_rad * np.broadcast_to(banked, (t.shape[0], genes.shape[0]))

    def bank_of_time(self, genes):
        """The callable times -> bank (T, N) of PointMassModel.predict for these programs."""
        return lambda times: self.bank(genes, times)

    def bank_at(self, genes, t) -> float:
        """Bank [rad] of one program's genes (n_genes,) at one time t [s]."""
        return float(self.bank(np.asarray(genes)[None, :], np.array([float(t)]))[0, 0])
