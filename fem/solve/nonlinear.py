"""Geometrically nonlinear static step (issue 13, item 1).

Solids: total Lagrangian TET4/TET10 with the St. Venant–Kirchhoff material: the second
Piola–Kirchhoff stress ``S = λ tr(E) I + 2μ E`` of the Green–Lagrange strain
``E = ½ (FᵀF − I)``, ``F = I + ∇₀u``.  This is CalculiX's law for ``*ELASTIC`` under
``NLGEOM`` and is adequate for large rotations with small strains (a few per cent); it
softens unphysically in strong compression (stretch below ~0.6), so metal robot links
under working loads are well inside its range.

Per element, at the stiffness rule's points (reference configuration, ``n_a = ∇₀N_a``,
``g_a = F n_a``):

* internal force ``f_a = ∫ F S n_a dV``;
* consistent tangent ``K[(a,i),(b,j)] = ∫ λ g_a,i g_b,j + μ [(F Fᵀ)_ij n_a·n_b +
  g_b,i g_a,j] dV + δ_ij ∫ n_a·S·n_b dV`` (material + initial stress; at u = 0 it is the
  linear stiffness).

Couplings and connectors with finite rotations.  Every 6-DOF node (reference points)
carries a rotation matrix Λ, updated by the spatial rotation increment of each iteration,
``Λ ← exp(δθ) Λ`` (its rotation vector is what ``u`` holds there).  Each Newton iteration
linearises the constraints at the present configuration, i.e. builds the linear
elimination (:func:`fem.constraints.elimination.eliminate`) of the model moved to its
present positions, and then restores the constraints exactly:

* kinematic coupling: ``x_n = x_ref + Λ_ref (X_n − X_ref)``, ``Λ_n = Λ_ref`` — the rigid
  offset turns with the reference point (rebuilt from the reference after each update);
* distributing coupling: the reference point follows the nodes' best-fit rigid motion,
  ``Λ_ref = polar(Σ w_i (x_i − c)(X_i − C)ᵀ)`` (its linearisation is the linear coupling's
  least-squares rotation) and ``x_ref = c + Λ_ref (X_ref − C)``; its force is distributed
  over the nodes as the linear coupling does at the present positions;
* connector: the relative motion of b seen from a, in the frame that turns with a,
  ``Δu = Rᵀ (x_b − x_a − Λ_a (X_b − X_a))``, ``Δθ = Rᵀ log(Λ_b Λ_aᵀ)``, ``R = Λ_a R₀`` (axis_b
  of a universal joint turns with b); the locked components are linearised as
  ``D δu = −gap`` (the gap the last update left), springs on the free components
  carry ``k Δ``.  Exact for lock, hinge, cylindrical, prismatic and spherical joints; a
  universal joint's locked rotation is measured as that component of log(Λ_b Λ_aᵀ),
  which differs from the cross's exact condition at second order in its free rotations.

The tangent holds the solids' consistent tangent, the springs' ``Dᵀ k D`` and the load
stiffness of every kinematic coupling's rigid offsets, ``Σ_n sym(d_n p_nᵀ) − (p_n·d_n) I``
on the reference rotation (``d_n`` the offset, ``p_n`` the node's force on the constraint);
the distributing couplings' and connectors' second-order terms are left out, which makes
the iteration converge linearly (not quadratically) where they matter.

Newton–Raphson on load increments ``t = Δt, 2Δt, …, 1`` (loads fixed in direction, or
turning with their reference point's rotation where a load ``follows`` it — its load
stiffness is left out of the tangent; the supports' prescribed values scaled by t), with
an automatic cut-back (the increment halved, up to ``max_cutbacks`` times) when an
increment does not converge; each
iteration's residual and increment norms are kept in the history.  Convergence:
``‖r‖ ≤ tol max(‖f‖, ‖reactions‖)`` (the supports' internal force: a step driven by
prescribed values alone has no load to measure by), ``‖Δu‖ ≤ tol ‖u‖`` and every
connector gap ``≤ tol`` of the largest displacement.  Each iteration solves
``Tᵀ K T dz = Tᵀ (r − K g)`` and moves by ``T dz + g``: ``g`` carries the supports'
remaining prescribed increments and the connectors' gaps.  The factorisation is kept
while each iteration cuts the residual at least tenfold (a nearly linear model: the
solid ATHENA-1 needs one for its working load, from its linear solution), else
refreshed, and a tangent formed at a residual above :data:`STALE_TANGENT_RESIDUAL` times
the load serves one step only: its initial-stress part carries stresses far out of
equilibrium (a soft mode's linear step stretches the bodies it turns), and reused it
sent the solid ATHENA-2's soft mode astray.  A step on a kept factorisation that raises
the residual is undone, and the tangent formed at the state it left (the solid ATHENA-2:
the tangent formed at residual 0.66 took 2e-6 to 8e-4; ATHENA-1's, formed at 0.71, serves
its whole step).  Every free solid body (its elements' connected component, with the
kinematic couplings' references on it and no support) turns by the finite rotation of
its increment's rigid part (:meth:`_Kinematics._body_turn`): a linearised turn ``ω × r``
stretches a body by ``½|ω|²``, which on ATHENA-2's links turning 3–12 mrad is twenty
times their elastic strain.  A run passes its linear solution as
``start``: the first increment begins there, not at zero (the first iteration from zero
computes nearly that state again).  Each connector keeps the pivot DOFs of its locked
equations from one iteration to the next while they stay well conditioned, so that the
reduced unknowns, and with them the factorisation, last; a fresh tangent on the same
pattern is factorised on the PARDISO ordering and symbolic factorisation in hand (half of
a factorisation's time on the solid ATHENA-2).  A constraint conflict at an
iterate (a diverged state can turn a connector's frame onto a motion its ends' other
constraints hold) cuts the increment back.

Scope: solids (TET4/TET10), beams and shells (corotational,
:mod:`fem.elements.corotational`) with supports, point and surface loads (a pressure
keeps its initial direction and area, a dead load, unless it ``follows`` the deformed
facets: then it acts normal to them on their present area, its load stiffness left out
of the tangent like the follower forces'),
gravity, kinematic and distributing couplings (on all translations; rotations too on
6-DOF nodes), connectors and ties.  A tie is projected in the reference configuration
and stays linear, ``u_s = Σ N_a u_a``: every increment satisfies it, so the totals do,
exactly at any deformation (the slave keeps to the material point of the master surface
it was projected on; a shell-to-shell tie's slave turns by the weighted mean of its
masters' spins).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from fem.assembly import assemble_matrix, assemble_vector
from fem.constraints import connectors as conn
from fem.constraints.elimination import Elimination, eliminate
from fem.dofs import DofMap
from fem.elements import geometric, solid
from fem.errors import ConstraintConflict, InputError, SolverError
from fem.loads import surface_load
from fem.model import Model, NodalLoad, SurfaceLoad
from fem.solve import solvers
from fem.solve.analysis import build_dofmap, gravity_vector, load_vector, reduce_matrix

CHUNK_CELLS = 40_000
# the tangent is factorised again when an iteration cuts the residual less than this
REFACTOR_RATE = 0.1
# ... and when the factor in hand was formed at a state whose residual exceeded this many
# times the load: its initial-stress part holds stresses far out of equilibrium (a soft
# mode's linear step stretches the stiff bodies it turns), and a second step on it sends
# the soft mode astray (the solid ATHENA-2: residuals 531, 1.2, then 714)
STALE_TANGENT_RESIDUAL = 10.0
# free solid bodies turn finitely in each update (False: the plain additive update, which
# the tests compare against)
BODY_TURN = True


@dataclass(frozen=True)
class NonlinearSolution:
    """The converged state at t = 1.

    Attributes:
        u: ``(n_dofs,)`` displacements, mm (rotation vectors, rad, on 6-DOF nodes).
        displacement: ``(n_nodes, 3)`` mm.
        rotation: ``(n_nodes, 3, 3)`` rotation matrix of every node (identity on 3-DOF
            nodes).
        reaction: ``(n_dofs,)`` the supports' reactions at t = 1 (zero off the DOFs
            supports hold), N and N·mm.
        f_ext: ``(n_dofs,)`` the applied loads at t = 1 in the converged state (follower
            loads turned), N and N·mm.
        elimination: the constraints linearised at the converged configuration.
        history: one entry per accepted increment: ``{t, iterations, residuals,
            increments, gaps, factorisations}`` (relative norms per iteration), with
            ``undone``: the iterations (from 1) that undid the step before them, where
            a step on a kept factorisation raised the residual, and ``analyses_reused``:
            how many of its factorisations took the ordering and symbolic factorisation
            of the one before (PARDISO, the pattern unchanged), where any did.
        cutbacks: how many times an increment was halved.
        factorisations: how many tangents were factorised in all.
    """

    model: Model
    dofmap: DofMap
    elimination: Elimination
    u: np.ndarray
    displacement: np.ndarray
    rotation: np.ndarray
    reaction: np.ndarray
    f_ext: np.ndarray
    history: list = field(default_factory=list)
    cutbacks: int = 0
    factorisations: int = 0


def _check_scope(model: Model) -> None:
    for kc in model.kinematic_couplings:
        if not {0, 1, 2} <= set(kc.components):
            raise InputError(
                f"nlgeom: kinematic coupling {kc.name!r} couples only components "
                f"{list(kc.components)}: a rigid offset that turns needs all three "
                "translations",
                None,
                "couple ux, uy, uz (and the rotations), or run the linear step",
            )


def _rotation(theta: np.ndarray):
    """scipy ``Rotation`` of rotation vectors ``(n, 3)`` rad (quaternions inside)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(np.asarray(theta, float).reshape(-1, 3))


def _skew(v: np.ndarray) -> np.ndarray:
    """``(3, 3)`` [v]×, with [v]× w = v × w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _minus_identity(theta: np.ndarray) -> np.ndarray:
    """``exp([θ]×) − I`` ``(3, 3)`` by Rodrigues, ``a [θ]× + b [θ]×²`` with
    ``a = sin φ / φ``, ``b = 2 sin²(φ/2) / φ²``: for a small rotation its entries keep their
    relative precision (``exp − I`` formed from the matrix would lose them to round-off
    against the 1 on the diagonal, and a tiny load would then look nonlinear)."""
    phi = float(np.linalg.norm(theta))
    a = np.sinc(phi / np.pi)
    b = 0.5 * np.sinc(phi / (2 * np.pi)) ** 2
    S = _skew(theta)
    return a * S + b * S @ S


@dataclass
class _State:
    """Displacements ``u`` ``(n_dofs,)`` (rotation vectors, rad, at 6-DOF nodes: the total
    rotation, composed from the increments), with the load level the supports are at."""

    u: np.ndarray
    t_supports: float = 0.0

    def copy(self) -> _State:
        return _State(self.u.copy(), self.t_supports)


class _Kinematics:
    """The node/DOF bookkeeping of the finite-rotation constraints of one model."""

    def __init__(self, model: Model, dm: DofMap):
        self.model, self.dm = model, dm
        node, comp = dm.node_of_dof()
        self.tr_dofs = np.nonzero(comp < 3)[0]
        self.tr_node, self.tr_comp = node[self.tr_dofs], comp[self.tr_dofs]
        self.six = np.nonzero(dm.ndof == 6)[0]
        self.rot_dofs = dm.offset[self.six][:, None] + 3 + np.arange(3)  # (n6, 3)
        self._solid_bodies()
        follow = [ld for ld in model.loads if getattr(ld, "follows", False)]
        self.followers = [ld for ld in follow if isinstance(ld, NodalLoad)]
        self.pressures = [ld for ld in follow if isinstance(ld, SurfaceLoad)]
        for ld in self.followers:
            if np.any(dm.ndof[np.asarray(ld.nodes, np.int64)] != 6):
                raise InputError(
                    f"nlgeom: load {ld.name!r} follows the rotation of its nodes, but they "
                    "have no rotation (solid nodes)",
                    None,
                    "apply it at a reference point coupled to the surface, or drop follows",
                )

    def _solid_bodies(self) -> None:
        """The free solid bodies: connected components of the solid elements (joined
        through ties and kinematic couplings, references included), without those that
        hold beam or shell nodes or supported nodes.
        ``body_nodes`` ``(m,)``, ``body`` ``(m,)`` their body index, ``body_dofs`` ``(m, 3)``."""
        from scipy.sparse.csgraph import connected_components

        m, n = self.model, self.dm.n_nodes
        cells = [p.cells for p in m.parts if p.kind not in ("beam2", "tri3")]
        self.body_nodes = np.zeros(0, np.int64)
        if not cells:
            return
        rows = [np.repeat(c[:, 0], c.shape[1]) for c in cells]
        cols = [c.ravel() for c in cells]
        # a tie's slaves and masters move as one body; so do a kinematic coupling's nodes
        # and its reference, which must turn with them: restore() rebuilds the nodes from
        # it, and a reference left on the linearised turn would shift them all by
        # ½|ω|² of their body's size against their neighbours
        joined = [np.concatenate([np.ravel(t.slave), np.ravel(t.master)]) for t in m.ties]
        joined += [np.append(np.ravel(kc.nodes), kc.reference) for kc in m.kinematic_couplings]
        for both in joined:
            rows.append(np.full(both.size, both[0]))
            cols.append(both)
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        graph = sp.coo_matrix((np.ones(rows.size, np.int8), (rows, cols)), shape=(n, n))
        _, label = connected_components(graph, directed=False)
        # beams and shells turn by their own rotations; supports prescribe their nodes
        other = [p.cells.ravel() for p in m.parts if p.kind in ("beam2", "tri3")]
        held = [np.asarray(s.nodes, np.int64).ravel() for s in m.supports]
        bad = np.zeros(label.max() + 1, bool)
        bad[label[np.concatenate([np.zeros(0, np.int64), *other, *held])]] = True
        nodes = np.unique(cols)
        nodes = nodes[~bad[label[nodes]]]
        self.body_nodes = nodes
        _, self.body = np.unique(label[nodes], return_inverse=True)
        self.body_dofs = self._tr(nodes)

    def _body_turn(self, st: _State, du: np.ndarray) -> np.ndarray:
        """``(m, 3)`` what the free solid bodies' nodes move beyond ``du``: each body turns by
        the finite rotation of its increment's rigid part instead of the linearised one.

        Per body, the least-squares rigid part of ``du`` about the centroid ``c`` of the
        present positions ``x``: ``d_i ≈ a + ω × r_i``, ``r_i = x_i − c``,
        ``(Σ |r|² I − r rᵀ) ω = Σ r × d``; the nodes go to ``c + a + exp([ω]×)(r_i + e_i)``
        with ``e_i = d_i − a − ω × r_i`` the deforming part, i.e. beyond ``du`` by
        ``(exp − I − [ω]×) r_i + (exp − I) e_i`` (formed so, by Rodrigues, to keep its
        relative precision at small ω).  The same to first order, so Newton's rate holds;
        but a linearised turn ``ω × r`` stretches a body by ``½|ω|²`` — on the solid ATHENA-2
        (links turning 3–12 mrad) twenty times its elastic strain, a first residual of 531
        times the load from the linear solution, and about ``531 (δω/ω)²`` after each later
        correction of the soft mode's turn."""
        b, tr = self.body, self.body_dofs
        nb = int(b.max()) + 1

        def per(v: np.ndarray) -> np.ndarray:  # (nb, k) body sums of the columns of v
            return np.stack([np.bincount(b, v[:, k], nb) for k in range(v.shape[1])], axis=1)

        cnt = np.bincount(b, minlength=nb)[:, None].astype(float)
        x = self.model.points[self.body_nodes] + st.u[tr]
        d = du[tr]
        r = x - (per(x) / cnt)[b]
        a = per(d) / cnt
        rr = np.einsum("ni,nj->nij", r, r).reshape(-1, 9)
        J = per(rr).reshape(nb, 3, 3)
        J = np.trace(J, axis1=1, axis2=2)[:, None, None] * np.eye(3) - J
        w = np.linalg.solve(J, per(np.cross(r, d))[:, :, None])[:, :, 0]
        e = d - a[b] - np.cross(w[b], r)
        phi = np.linalg.norm(w, axis=1)
        s1 = np.sinc(phi / np.pi)  # exp([ω]×) − I = s1 S + s2 S², S = [ω]×
        s2 = 0.5 * np.sinc(phi / (2 * np.pi)) ** 2
        Sr, Se = np.cross(w[b], r), np.cross(w[b], e)
        SSr, SSe = np.cross(w[b], Sr), np.cross(w[b], Se)
        return (s1 - 1.0)[b, None] * Sr + s2[b, None] * (SSr + SSe) + s1[b, None] * Se

    def follower_loads(self, st: _State) -> np.ndarray:
        """``(n_dofs,)`` the follower loads turned by their nodes' present rotation,
        ``f = Λ f₀`` for the force and the moment, and the following pressures on the
        present facets."""
        f = np.zeros(self.dm.n_dofs)
        if self.pressures:
            x = self.positions(st)
            for ld in self.pressures:
                f += surface_load(self.dm, self.model.points, ld, present=x)
        for ld in self.followers:
            share = np.asarray(ld.total, float) / len(ld.nodes)
            for n in np.asarray(ld.nodes, np.int64):  # loads on reference points: few
                R = _rotation(self.theta(st, n)).as_matrix()[0]
                o = self.dm.offset[n]
                f[o : o + 3] += R @ share[:3]
                f[o + 3 : o + 6] += R @ share[3:]
        return f

    def positions(self, st: _State) -> np.ndarray:
        """``(n_nodes, 3)`` present positions."""
        x = self.model.points.copy()
        x[self.tr_node, self.tr_comp] += st.u[self.tr_dofs]
        return x

    def _tr(self, nodes) -> np.ndarray:
        return self.dm.offset[np.atleast_1d(nodes)][:, None] + np.arange(3)

    def theta(self, st: _State, node: int) -> np.ndarray:
        """``(3,)`` rotation vector of a node (zero without rotational DOFs)."""
        if self.dm.ndof[node] != 6:
            return np.zeros(3)
        return st.u[self.dm.offset[node] + 3 : self.dm.offset[node] + 6]

    def update(self, st: _State, du: np.ndarray) -> None:
        """Translations add; rotations compose, ``Λ ← exp(δθ) Λ`` (quaternions); every
        free solid body turns by the finite rotation of its increment's rigid part
        (:meth:`_body_turn`)."""
        turn = self._body_turn(st, du) if self.body_nodes.size and BODY_TURN else None
        st.u[self.tr_dofs] += du[self.tr_dofs]
        if turn is not None:
            st.u[self.body_dofs] += turn
        if self.six.size:
            new = _rotation(du[self.rot_dofs]) * _rotation(st.u[self.rot_dofs])
            st.u[self.rot_dofs] = new.as_rotvec().reshape(-1, 3)

    def restore(self, st: _State) -> None:
        """Put every coupled node back on its coupling (see the module)."""
        X, u = self.model.points, st.u
        for kc in self.model.kinematic_couplings:
            nodes = np.asarray(kc.nodes, np.int64)
            nodes = nodes[nodes != kc.reference]
            th = self.theta(st, kc.reference)
            # u_n = u_ref + (Λ − I)(X_n − X_ref)
            off = (X[nodes] - X[kc.reference]) @ _minus_identity(th).T
            u[self._tr(nodes)] = u[self._tr(kc.reference)] + off
            if {3, 4, 5} <= set(kc.components):
                rot = nodes[self.dm.ndof[nodes] == 6]
                u[self.dm.offset[rot][:, None] + 3 + np.arange(3)] = th
        for dc in self.model.distributing_couplings:
            nodes = np.asarray(dc.nodes, np.int64)
            w = np.asarray(dc.weights, float) / np.sum(dc.weights)
            un = u[self._tr(nodes)]
            C = w @ X[nodes]
            D = X[nodes] - C
            V = np.einsum("i,ij,ik->jk", w, un - w @ un, D)  # H = J0 + V, J0 = Σ w D Dᵀ
            J0 = np.einsum("i,ij,ik->jk", w, D, D)
            psi = self._polar(self.theta(st, dc.reference), J0, V)
            ref = dc.reference
            u[self._tr(ref)] = w @ un + _minus_identity(psi) @ (X[ref] - C)
            u[self.dm.offset[ref] + 3 : self.dm.offset[ref] + 6] = psi

    @staticmethod
    def _polar(psi: np.ndarray, J0: np.ndarray, V: np.ndarray) -> np.ndarray:
        """Rotation vector ψ of the polar rotation of ``H = J0 + V`` (``J0`` symmetric),
        the rotation with ``exp(ψ)ᵀ H`` symmetric, by Newton from ``psi``.  The skew part
        is formed as ``(Rᵀ − I) J0 + Rᵀ V`` (J0's own is zero), so that ψ keeps its
        relative precision when it is small."""
        for _ in range(20):
            Rt_I = _minus_identity(-psi)
            M = Rt_I @ J0 + (np.eye(3) + Rt_I) @ V
            g = 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
            Mf = J0 + M
            Jg = 0.5 * (np.trace(Mf) * np.eye(3) - 0.5 * (Mf + Mf.T))
            d = np.linalg.solve(Jg, g)
            psi = (_rotation(psi) * _rotation(d)).as_rotvec()[0]  # R ← R exp(d)
            if np.linalg.norm(d) <= 1e-15 * max(np.linalg.norm(psi), 1e-300):
                break
        return psi

    def present_model(self, st: _State, t: float) -> tuple[Model, dict[str, np.ndarray]]:
        """The model moved to the present configuration (positions, connector frames,
        the supports' remaining increments to level ``t``) and every connector's gap."""
        import dataclasses

        m = self.model
        x = self.positions(st)
        sups = tuple(
            dataclasses.replace(s, values=tuple((t - st.t_supports) * np.asarray(s.values)))
            for s in m.supports
        )
        conns, gaps = [], {}
        X = m.points
        for c in m.connectors:
            ta, tb = self.theta(st, c.a), self.theta(st, c.b)
            axis = np.asarray(c.axis, float) + _minus_identity(ta) @ np.asarray(c.axis, float)
            axis_b = None
            if c.axis_b is not None:
                axis_b = np.asarray(c.axis_b, float)
                axis_b = axis_b + _minus_identity(tb) @ axis_b
            cc = dataclasses.replace(c, axis=axis, axis_b=axis_b)
            conns.append(cc)
            R = conn.connector_frame(axis, axis_b, f"connector {c.name!r}")
            # Δu = Rᵀ (x_b − x_a − Λ_a (X_b − X_a)), Δθ = Rᵀ log(Λ_b Λ_aᵀ)
            ua, ub = st.u[self._tr(c.a)][0], st.u[self._tr(c.b)][0]
            du = R.T @ (ub - ua - _minus_identity(ta) @ (X[c.b] - X[c.a]))
            rel = (_rotation(tb) * _rotation(ta).inv()).as_rotvec()[0]
            gaps[c.name] = np.concatenate([du, R.T @ rel])
        present = dataclasses.replace(m, points=x, supports=sups, connectors=tuple(conns))
        return present, gaps

    def springs(
        self, present: Model, gaps: dict[str, np.ndarray]
    ) -> tuple[np.ndarray, sp.csr_matrix | None]:
        """Internal force ``(n_dofs,)`` and tangent of the connectors' springs."""
        f = np.zeros(self.dm.n_dofs)
        rows, cols, vals = [], [], []
        for name, Ds, k, ends in conn.spring_terms(
            present.connectors, present.points, self.dm.offset
        ):
            c = next(c for c in present.connectors if c.name == name)
            _, sprung = conn.components(c.type, c.stiffness)
            f[ends] += Ds.T @ (k * gaps[name][sprung])
            ke = Ds.T @ (k[:, None] * Ds)
            rows.append(np.repeat(ends, ends.size))
            cols.append(np.tile(ends, ends.size))
            vals.append(ke.ravel())
        if not rows:
            return f, None
        n = self.dm.n_dofs
        K = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        )
        return f, K

    def offset_stiffness(self, st: _State, r: np.ndarray) -> sp.csr_matrix | None:
        """Load stiffness of the kinematic couplings' rigid offsets on the reference
        rotation: ``Σ_n sym(d_n p_nᵀ) − (p_n·d_n) I`` with ``p_n = −r_n`` the force node n
        puts on the constraint (see the module)."""
        if not self.model.kinematic_couplings:
            return None
        x = self.positions(st)
        rows, cols, vals = [], [], []
        for kc in self.model.kinematic_couplings:
            nodes = np.asarray(kc.nodes, np.int64)
            nodes = nodes[nodes != kc.reference]
            d = x[nodes] - x[kc.reference]
            pn = -r[self.dm.offset[nodes][:, None] + np.arange(3)]
            A = np.einsum("ni,nj->ij", d, pn)
            G = 0.5 * (A + A.T) - np.trace(A) * np.eye(3)
            rd = self.dm.offset[kc.reference] + 3 + np.arange(3)
            rows.append(np.repeat(rd, 3))
            cols.append(np.tile(rd, 3))
            vals.append(G.ravel())
        n = self.dm.n_dofs
        return sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        )


def internal_force_and_tangent(
    model: Model, dm: DofMap, u: np.ndarray, tangent: bool = True
) -> tuple[np.ndarray, sp.csr_matrix | None]:
    """``f_int`` ``(n_dofs,)`` N and the consistent tangent ``(n_dofs, n_dofs)`` N/mm at
    displacement ``u`` ``(n_dofs,)`` (see the module docstring); ``tangent=False``: the
    force alone (None for the tangent: an iteration that keeps its factorisation)."""
    f = np.zeros(dm.n_dofs)
    mats: list[sp.csr_matrix] = []  # per chunk; summed pairwise at the end
    for kind in ("beam2", "tri3"):
        parts = [p for p in model.parts if p.kind == kind]
        if parts:  # all beams (shells) in one vectorised call: robots have many small links
            fb, kb = _corotational_force(parts, model.points, dm, u, tangent)
            f += fb
            if tangent:
                mats.append(kb)
    for part in model.parts:
        if part.kind in ("beam2", "tri3"):
            continue
        lam, mu = solid.lame(part.material.E, part.material.nu)
        for s in range(0, part.cells.shape[0], CHUNK_CELLS):
            cells = part.cells[s : s + CHUNK_CELLS]
            geo = solid.geometry(part.kind, model.points[cells], where=f"part {part.name!r}")
            dofs = dm.element_dofs(cells, 3)
            ue = u[dofs].reshape(cells.shape[0], cells.shape[1], 3)
            n = geo.dN  # (e, q, a, J)
            Hd = np.einsum("eai,eqaj->eqij", ue, n)  # ∇₀u
            F = np.eye(3) + Hd
            # E = ½(H + Hᵀ + HᵀH), not ½(FᵀF − I): no cancellation at small strain
            E = 0.5 * (Hd + np.swapaxes(Hd, -1, -2) + np.einsum("eqki,eqkj->eqij", Hd, Hd))
            S = 2 * mu * E + lam * np.trace(E, axis1=-2, axis2=-1)[..., None, None] * np.eye(3)
            P = F @ S  # first Piola–Kirchhoff
            fe = np.einsum("eqiJ,eqaJ->eai", P * geo.dV[..., None, None], n)
            f += assemble_vector(fe.reshape(cells.shape[0], -1), dofs, dm.n_dofs)
            if not tangent:
                continue
            g = np.einsum("eqiJ,eqaJ->eqai", F, n)  # F n_a
            gw = g * geo.dV[:, :, None, None]
            A = np.einsum("eqai,eqbj->eaibj", gw, g)
            H = np.einsum("eqaJ,eqbJ->eqab", n, n)
            FFt = F @ np.swapaxes(F, -1, -2)
            km = lam * A + mu * A.transpose(0, 1, 4, 3, 2)
            # μ ∫ (n_a·n_b) F Fᵀ: a batched matmul over the points (the three-operand einsum
            # was half the tangent's element time)
            e, q, a = H.shape[:3]
            Hw = (H * geo.dV[..., None, None]).reshape(e, q, a * a).transpose(0, 2, 1)
            HF = np.matmul(Hw, FFt.reshape(e, q, 9)).reshape(e, a, a, 3, 3)
            km += mu * HF.transpose(0, 1, 3, 2, 4)
            nn = 3 * cells.shape[1]
            ke = km.reshape(-1, nn, nn) + geometric.solid_geometric_stiffness(geo, S)
            mats.append(assemble_matrix(ke, dofs, dm.n_dofs))
    return f, (_pairwise_sum(mats, dm.n_dofs) if tangent else None)


def _pairwise_sum(mats: list[sp.csr_matrix], n: int) -> sp.csr_matrix:
    """The sum of ``mats`` ``(n, n)`` in a balanced tree: each entry is copied about
    log₂(len) times, not once per later chunk (the solid ATHENA-2's 22 parts: 2.2 s of
    running additions)."""
    mats = [sp.csr_matrix(m) for m in mats] or [sp.csr_matrix((n, n))]
    while len(mats) > 1:
        pairs = [a + b for a, b in zip(mats[::2], mats[1::2], strict=False)]
        mats = pairs + mats[len(mats) - len(mats) % 2 :]  # and the odd one out
    return mats[0]


def _corotational_force(parts, points: np.ndarray, dm: DofMap, u: np.ndarray, tangent: bool):
    """The internal force ``(n_dofs,)`` and tangent (or None) of beam parts or of shell
    parts (one kind), as one set of corotational elements."""
    from fem import elements
    from fem.elements.corotational import CorotationalBeams, CorotationalShells

    cells = np.concatenate([p.cells for p in parts])
    if parts[0].kind == "beam2":
        el = CorotationalBeams(points[cells], **elements.beam_parts_properties(parts))
    else:
        counts = [p.cells.shape[0] for p in parts]
        per_cell = lambda v: np.repeat(np.asarray(v, float), counts)  # noqa: E731
        el = CorotationalShells(
            points[cells],
            per_cell([p.thickness for p in parts]),
            per_cell([p.material.E for p in parts]),
            per_cell([p.material.nu for p in parts]),
        )
    nn = cells.shape[1]
    dofs = dm.element_dofs(cells, 6)
    ue = u[dofs].reshape(cells.shape[0], nn, 6)
    U, th = ue[:, :, :3], ue[:, :, 3:]
    if not tangent:
        return assemble_vector(el.force(U, th), dofs, dm.n_dofs), None
    fe, ke = el.force_and_tangent(U, th)
    return assemble_vector(fe, dofs, dm.n_dofs), assemble_matrix(ke, dofs, dm.n_dofs)


def solve_nonlinear(
    model: Model,
    increments: int = 5,
    tol: float = 1e-8,
    max_iterations: int = 25,
    max_cutbacks: int = 5,
    log=None,
    start: np.ndarray | None = None,
) -> NonlinearSolution:
    """Newton–Raphson for ``model`` under its loads, in load increments (see the module).

    ``log``: called with one line per iteration (load level, residual, increment, gap).
    ``start``: ``(n_dofs,)`` the linear solution of the same model and loads (the linear
    step a run solves anyway for comparison): the first increment, to level t, starts
    from ``t · start`` instead of from zero.  From zero, its first iteration would step
    to nearly that state on the tangent at zero (the linear stiffness, plus the load
    stiffness of loads on coupled nodes), so this saves that tangent and its
    factorisation (the solid robots: 34–41 s of assembly, reduction and factorisation).

    Raises:
        InputError: what the step cannot model yet.
        SolverError: an increment still diverging after ``max_cutbacks`` halvings.
    """
    _check_scope(model)
    dm = build_dofmap(model)
    kin = _Kinematics(model, dm)
    fixed = [ld for ld in model.loads if not getattr(ld, "follows", False)]
    f_ext = load_vector(model, dm, fixed)  # + the follower loads, turned, per iteration
    if model.gravity is not None:
        f_ext = f_ext + gravity_vector(model, dm, model.gravity.acceleration)
    state = _State(np.zeros(dm.n_dofs))
    if start is not None and np.shape(start) != (dm.n_dofs,):
        raise ValueError(f"start: {np.shape(start)} values for {dm.n_dofs} DOFs")
    t, dt, cutbacks, history, n_fact = 0.0, 1.0 / increments, 0, [], 0
    el, kept = None, None  # kept: the last factorisation, across increments
    # the DOFs the supports hold: their internal force (the reaction) scales the residual
    # of a step driven by prescribed displacements alone (no load to measure it by)
    held = np.unique(
        np.concatenate(
            [
                (
                    dm.offset[np.asarray(sp_.nodes, np.int64)][:, None] + np.asarray(sp_.components)
                ).ravel()
                for sp_ in model.supports
            ]
            or [np.zeros(0, np.int64)]
        )
    )
    locked_of = {
        c.name: conn.components(c.type, c.stiffness, f"connector {c.name!r}")[0]
        for c in model.connectors
    }

    def locked_gaps(gaps):  # the constraint violations (free and sprung parts are motion)
        return ((g, locked_of[n]) for n, g in gaps.items() if locked_of[n])

    while t < 1.0 - 1e-12:
        step = min(dt, 1.0 - t)
        t_new = t + step
        st, ok = state.copy(), False
        its = {"t": t_new, "residuals": [], "increments": [], "gaps": [], "factorisations": 0}
        if start is not None and t == 0.0:  # the linear solution scales with the load
            kin.update(st, t_new * np.asarray(start, float))  # the bodies turn finitely
            st.t_supports = t_new
            kin.restore(st)  # coupled nodes on their reference's finite rotation
            its["start"] = "linear solution"
        fac, K, retained, last_r, tangent_r = None, None, None, None, 0.0
        back, reused = None, False  # the state before the last step; on a factor in hand?
        for _ in range(max_iterations):
            present, gaps = kin.present_model(st, t_new)
            keep = None if el is None else {q.name: q.pivots for q in el.equations}
            try:
                el = eliminate(present, dm, gaps, tie_points=model.points, pivots=keep)
            except ConstraintConflict:
                if not its["residuals"] and t == 0.0:
                    raise  # the model's own constraints, before any step: the user's to fix
                # a diverged iterate can turn a connector's frame onto a locked motion its
                # ends' other constraints hold: the increment is cut back like any other
                its["residuals"].append(float("inf"))
                break
            f_spr, K_spr = kin.springs(present, gaps)
            T = el.T
            f_int, _ = internal_force_and_tangent(model, dm, st.u, tangent=False)
            f_now = t_new * (f_ext + kin.follower_loads(st))
            r = f_now - f_int - f_spr
            rr = T.T @ r
            fn = max(np.linalg.norm(T.T @ f_now), np.linalg.norm(f_int[held]), 1e-300)
            rel_r = float(np.linalg.norm(rr) / fn)
            rose = None
            if reused and rel_r > back[-1]:
                # the factor in hand raised the residual (the solid ATHENA-2: from 2e-6 to
                # 8e-4 on the tangent formed at 0.66, while ATHENA-1's, formed at 0.71, serves
                # on): undo that step and form the tangent at the state it left
                rose = rel_r
                st, el, present, gaps, f_spr, K_spr, f_now, r, rr, fn, rel_r = back
                T = el.T
                its.setdefault("undone", []).append(len(its["residuals"]) + 1)
            back = (st.copy(), el, present, gaps, f_spr, K_spr, f_now, r, rr, fn, rel_r)
            # (a step driven by prescribed values alone starts from a zero residual)
            slow = bool(last_r) and rel_r > REFACTOR_RATE * last_r
            stale = tangent_r > STALE_TANGENT_RESIDUAL
            fac_new = (
                rose is not None
                or fac is None
                or slow
                or stale
                or not np.array_equal(retained, el.retained)
            )
            if fac_new:
                _, K = internal_force_and_tangent(model, dm, st.u)
                for extra in (K_spr, kin.offset_stiffness(st, r)):
                    if extra is not None:
                        K = K + extra
                Kr = reduce_matrix(K, el)
                method = "superlu" if Kr.shape[0] < solvers.SMALL_SYSTEM else "pardiso"
                if method == "superlu":  # PARDISO reads the upper triangle alone
                    Kr = 0.5 * (Kr + Kr.T)  # the offset stiffness is symmetrised already
                # the last factor, given up: its PARDISO analysis serves this tangent when
                # the pattern holds (the solid ATHENA-2: 8 s of a 15 s factorisation)
                try:
                    fac = kept = solvers.factorize(Kr, method, reuse=kept)
                except SolverError:  # an indefinite tangent (past a limit point): cut back
                    its["residuals"].append(float("inf"))
                    break
                retained, tangent_r = el.retained, rel_r
                its["factorisations"] += 1
                if "analysis_reused" in fac.info:
                    its["analyses_reused"] = its.get("analyses_reused", 0) + 1
            last_r = rel_r
            # du = T dz + g: the particular part g (the supports' remaining prescribed
            # increments, the connectors' gaps put on their pivot DOFs) loads the retained
            # ones, Tᵀ K T dz = Tᵀ (r − K g).  Without −Tᵀ K g a gap closed through a
            # distributing coupling moves one pivot node of its surface by gap / weight
            # (a 5 µm gap became a 1 mm dent in the ATHENA-2 instrument) and the next
            # residual explodes.
            if np.any(el.g):
                rr = rr - T.T @ (K @ el.g)
            dz = fac.solve(rr)
            du = T @ dz + el.g
            reused = not fac_new
            kin.update(st, du)
            st.t_supports = t_new
            kin.restore(st)
            umax = max(float(np.abs(st.u).max()), 1e-300)
            rel_u = float(np.linalg.norm(du) / max(np.linalg.norm(st.u), 1e-300))
            gap = max((float(np.abs(g[lk]).max()) for g, lk in locked_gaps(gaps)), default=0.0)
            gap /= umax
            its["residuals"].append(rel_r)
            its["increments"].append(rel_u)
            its["gaps"].append(gap)
            if log is not None:
                log(
                    f"nlgeom t = {t_new:.4g}, iteration {len(its['residuals'])}: residual "
                    f"{rel_r:.2e}, increment {rel_u:.2e}, connector gap {gap:.2e}"
                    + (", tangent factorised" if its["factorisations"] and fac_new else "")
                    + (
                        " (on the ordering in hand)"
                        if fac_new and "analysis_reused" in fac.info
                        else ""
                    )
                    + (
                        f" (the step before raised the residual to {rose:.2e} on the factor in "
                        "hand: undone)"
                        if rose is not None
                        else ""
                    )
                )
            if not np.isfinite(rel_u):
                break
            if rel_r <= tol and rel_u <= tol and gap <= tol:
                ok = True
                break
        n_fact += its["factorisations"]
        if ok:
            state, t = st, t_new
            its["iterations"] = len(its["residuals"])
            history.append(its)
            continue
        if cutbacks >= max_cutbacks:
            raise SolverError(
                f"nlgeom: the increment to t = {t_new:.4g} did not converge after "
                f"{max_cutbacks} cut-backs (last residual {its['residuals'][-1]:.2e}); the load "
                "may exceed a limit point (buckling, snap-through)"
            )
        dt, cutbacks = step / 2, cutbacks + 1
    # the constraints and the reactions at the converged state
    present, gaps = kin.present_model(state, 1.0)
    el = eliminate(present, dm, gaps, tie_points=model.points)
    f_int, _ = internal_force_and_tangent(model, dm, state.u, tangent=False)
    # the supports' reactions from the constraints' multipliers (through connectors and
    # couplings too), of the full residual r = f_int − f_ext at the converged state
    f_ext = f_ext + kin.follower_loads(state)
    reaction = el.reactions(f_int + kin.springs(present, gaps)[0] - f_ext)
    disp = kin.positions(state) - model.points
    rot = np.broadcast_to(np.eye(3), (dm.n_nodes, 3, 3)).copy()
    if kin.six.size:
        rot[kin.six] = _rotation(state.u[kin.rot_dofs]).as_matrix()
    return NonlinearSolution(
        model, dm, el, state.u, disp, rot, reaction, f_ext, history, cutbacks, n_fact
    )
