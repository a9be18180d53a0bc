"""The bending-moment field M_y over the wall surface from logged nodal values (paper Eqs. 11-12), for ``cosim
report``. The element is the wall's own: ``wall_component/element.py`` (pure numpy, the ACM rectangle's shape
functions), loaded by file under a private module name so that the ``wall_component`` package never enters this
process's ``sys.modules`` (an in-process Wall.fmu imports its own bundled copy under that name; pythonfmu slaves
share one interpreter). The mesh follows the interface contract (docs/interface.md, docs/model.md "Wall"): a structured mesh
of ``rows`` × n_x rectangular Kirchhoff elements, nodes numbered column by column from the base (k = i·(rows+1) + j
+ 1, i along the wall, j up), the base clamped, w positive away from the track, and M_y = D (w,yy + ν w,xx) with D =
E s³ / (12 (1 − ν²)) (Eq. 12; sign as the wall's ``base_moment``: positive when the wall bends away from the track).

Two ways, depending on what the log holds:

- **exact** — with the nodal rotations ``node[k].thx`` (= ∂w/∂y) and ``node[k].thy`` (= −∂w/∂x) logged
  beside ``node[k].w``: the ACM (Melosh) rectangle's cubic field {1, x, y, x², xy, y², x³, x²y, xy², y³,
  x³y, xy³} interpolating the 12 nodal DOFs of each element, differentiated twice (Eq. 11) — the wall
  model's own field;
- **estimate** — from ``node[k].w`` only: along each vertical line of nodes, the polynomial
  w(y) = Σ_{p=2}^{rows+1} c_p y^p (clamped base: w = w' = 0) through the nodal deflections gives w,yy;
  w,xx by central differences along the rows. Exact for a cantilever strip under a top load (a cubic in y),
  an approximation otherwise (the report says which one it used).
"""
from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
from pathlib import Path

import numpy as np


def _wall_package_folder():
    """The ``wall_component`` installed beside this ``orchestrator``, else the first on ``sys.path``: never the
    copy a pythonfmu Wall.fmu loaded in this process imported from its extracted resources folder (which
    ``importlib.util.find_spec`` returns from ``sys.modules``, and which goes when the FMU is freed)."""
    beside = Path(__file__).resolve().parents[2] / "wall_component"
    if (beside / "element.py").is_file():
        return beside
    spec = importlib.machinery.PathFinder.find_spec("wall_component")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("the wall library (wall_component) is not installed beside the orchestrator")
    return Path(list(spec.submodule_search_locations)[0])


def _load_wall_element():
    """``wall_component/element.py`` as the module ``_dcw_study_wall_element`` (the package is located, not run)."""
    name = "_dcw_study_wall_element"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, _wall_package_folder() / "element.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[name]
            raise
    return sys.modules[name]


KirchhoffRectangle = _load_wall_element().KirchhoffRectangle

class WallGrid:
    """Mesh geometry of the wall from its parameters (SI): length_m, height_m, element_length_m, rows."""

    def __init__(self, length_m, height_m, element_length_m, rows, E_Pa, nu, thickness_m):
        self.n_x = int(round(length_m / element_length_m))
        self.rows = int(rows)
        self.a_m = length_m / self.n_x
        self.b_m = height_m / self.rows
        self.length_m, self.height_m = float(length_m), float(height_m)
        self.nu = float(nu)
        self.D_Nm = E_Pa * thickness_m ** 3 / (12.0 * (1.0 - nu ** 2))        # Eq. 12
        self.n_nodes = (self.n_x + 1) * (self.rows + 1)
        self.element = KirchhoffRectangle(self.a_m, self.b_m)     # the wall's own element (shape functions)

    @classmethod
    def from_parameters(cls, p: dict) -> "WallGrid":
        return cls(p["length"], p["height"], p["element_length"], p["rows"], p["E"], p["nu"], p["thickness"])

    def node_xy(self) -> tuple[np.ndarray, np.ndarray]:
        """x_w, y_w (m) of the nodes in node order (k = i·(rows+1) + j)."""
        i, j = np.divmod(np.arange(self.n_nodes), self.rows + 1)
        return i * self.a_m, j * self.b_m

    def as_grid(self, nodal: np.ndarray) -> np.ndarray:
        """(n_nodes,) in node order -> (rows+1, n_x+1) array [j, i]."""
        return np.asarray(nodal, dtype=float).reshape(self.n_x + 1, self.rows + 1).T

    # -- exact ACM field -----------------------------------------------------------------------------------
    def _element_dofs(self, w, thx, thy, i, j):
        ll = i * (self.rows + 1) + j
        nodes = [ll, ll + self.rows + 1, ll + self.rows + 2, ll + 1]
        return np.stack([w[nodes], thx[nodes], thy[nodes]], axis=1).ravel()

    def my_exact(self, w, thx, thy, xi, eta, i, j) -> np.ndarray:
        """M_y (N·m/m) at local points (ξ, η) of element (i, j) from its nodal DOFs (Eq. 11)."""
        u = self._element_dofs(np.asarray(w), np.asarray(thx), np.asarray(thy), i, j)
        curv = self.element.curvature_operator(np.atleast_1d(xi), np.atleast_1d(eta)) @ u    # (n, 3)
        return self.D_Nm * (curv[:, 1] + self.nu * curv[:, 0])

    def field_exact(self, w, thx, thy, n_sub: int = 4):
        """M_y at the centres of n_sub × n_sub cells per element: (x_edges, y_edges, M_y[rows·n_sub, n_x·n_sub])."""
        c = (np.arange(n_sub) + 0.5) / n_sub * 2 - 1
        XI, ETA = np.meshgrid(c, c)
        out = np.empty((self.rows * n_sub, self.n_x * n_sub))
        for i in range(self.n_x):
            for j in range(self.rows):
                m = self.my_exact(w, thx, thy, XI.ravel(), ETA.ravel(), i, j).reshape(n_sub, n_sub)
                out[j * n_sub:(j + 1) * n_sub, i * n_sub:(i + 1) * n_sub] = m
        return (np.linspace(0, self.length_m, self.n_x * n_sub + 1),
                np.linspace(0, self.height_m, self.rows * n_sub + 1), out)

    def base_exact(self, w, thx, thy) -> np.ndarray:
        """M_y at the base nodes, mean of the two bottom elements meeting there (as the wall's base_moment)."""
        out = np.zeros(self.n_x + 1)
        cnt = np.zeros(self.n_x + 1)
        for i in range(self.n_x):
            m = self.my_exact(w, thx, thy, [-1.0, 1.0], [-1.0, -1.0], i, 0)
            out[i] += m[0]
            out[i + 1] += m[1]
            cnt[i] += 1
            cnt[i + 1] += 1
        return out / cnt

    # -- estimate from w only ------------------------------------------------------------------------------
    def field_estimate(self, w) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M_y at the nodes from deflections only: (x_nodes, y_nodes, M_y[rows+1, n_x+1])."""
        W = self.as_grid(w)                                  # [j, i]
        y = np.arange(self.rows + 1) * self.b_m
        p = np.arange(2, self.rows + 2)
        A = y[1:, None] ** p[None, :]                        # w(y_j) = Σ c_p y_j^p, j = 1..rows
        c = np.linalg.solve(A, W[1:])                        # (rows, n_x+1)
        d2 = (p * (p - 1))[None, :] * y[:, None] ** (p - 2)[None, :]   # ∂²/∂y² of y^p at every node row
        wyy = d2 @ c
        wxx = np.zeros_like(W)
        a = self.a_m
        wxx[:, 1:-1] = (W[:, 2:] - 2 * W[:, 1:-1] + W[:, :-2]) / a ** 2
        if W.shape[1] > 2:
            wxx[:, 0], wxx[:, -1] = wxx[:, 1], wxx[:, -2]
        My = self.D_Nm * (wyy + self.nu * wxx)
        return np.arange(self.n_x + 1) * a, y, My
