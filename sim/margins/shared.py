"""What the population bound (`sim.margins.population`) computes once for a shared layout, where the
law acts on each joint alone with the same gains on all six: each gain set's one-joint form, from
one `linear_form` call per six gain sets, the frozen plant's undamped modes, and the diagonalisation
of its grid response.
"""

from __future__ import annotations

import numpy as np

from ..controllers.linear import linear_form
from ..controllers.registry import controller as declaration
from ..threads import ThreadPool
from .loop import ControllerForms

__all__ = ["COND_MAX", "split_joints", "joint_forms", "undamped_modes", "kernel_forms", "diagonalised"]

COND_MAX = 1e3
"""Largest condition number of a diagonalisation the bound uses (the plant's response, its modes)."""

_POOL = ThreadPool(2, "diagonalise")  # LAPACK releases the GIL: the two cores share the poses


def _diagonalise(response: np.ndarray) -> tuple[np.ndarray, ...]:
    values, vectors = np.linalg.eig(response)
    return values, vectors, np.linalg.inv(vectors), np.linalg.cond(vectors)


def diagonalised(response: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """(λ (P, F, 6), V (P, F, 6, 6), V⁻¹, whether cond(V) ≤ `COND_MAX` at every point) of the plant's grid
    response (P, F, 6, 6) [rad/(N·m)]: numpy's `eig`, `inv` and `cond`, the poses in two halves on two
    threads (each matrix's numbers are LAPACK's whichever half it is in; the bound's setup, once a
    job, waited 0.06 s for them on one core)."""
    halves = np.array_split(response, 2) if response.shape[0] > 1 else [response]
    parts = list(_POOL.map(_diagonalise, halves))
    values, vectors, inverse, cond = (np.concatenate([part[k] for part in parts]) for k in range(4))
    return values, vectors, inverse, bool(np.all(cond <= COND_MAX))


def split_joints(law) -> tuple | None:
    """Each joint's own form of a `LinearForm` over the six joints, (a (6, r, r), b (6, r, 1), c (6, 1, r),
    d (6, 1, 1)), as `LinearForm.joint` gives it joint by joint; None where a joint's form reaches
    another joint's states, errors or commands."""
    r = len(law.states)
    A, B, C = law.A.reshape(r, 6, r, 6), law.B.reshape(r, 6, 6), law.C.reshape(6, r, 6)
    other = ~np.eye(6, dtype=bool)
    coupled = (
        np.any(A.transpose(1, 3, 0, 2)[other])
        or np.any(B.transpose(1, 2, 0)[other])
        or np.any(C.transpose(0, 2, 1)[other])
        or np.any(law.D[other])
    )
    if coupled:
        return None
    a = np.einsum("rjsj->jrs", A)
    b = np.einsum("rjj->jr", B)[:, :, None]
    c = np.einsum("jsj->js", C)[:, None, :]
    d = np.diagonal(law.D)[:, None, None]
    return a, b, c, d


def joint_forms(controller: str, sets: np.ndarray, sample_time: float, form: str) -> tuple | None:
    """(the six joints' forms, one joint's form) of gain sets (N, p, 6) [SI] whose law is six copies of
    one joint's, or None where the law couples the joints or a set's gains differ between joints. The
    joint's form: a (N, r, r), b (N, r, 1), c (N, 1, r), d (N, 1, 1).

    A law that acts on each joint alone computes each joint from its own gains, so one call of
    `linear_form` with six gain sets, one per joint, gives six sets' forms: the same numbers, joint
    by joint, as six calls."""
    definition = declaration(controller)
    if any(len(track.shape) == 2 for track in definition.tracks.values()):
        return None
    if not np.all(sets == sets[:, :, :1]):
        return None
    names = definition.gain_names
    N = sets.shape[0]
    parts: list[tuple] = []
    for start in range(0, N, 6):
        these = sets[start : start + 6, :, 0]  # (≤ 6, p): one gain set per joint
        padded = np.concatenate([these, np.repeat(these[-1:], 6 - these.shape[0], axis=0)])
        law = linear_form(controller, dict(zip(names, padded.T, strict=True)), sample_time, form=form)
        split = split_joints(law)
        if split is None:
            return None
        parts.append(tuple(part[: these.shape[0]] for part in split))
    eye = np.eye(6)
    a, b, c, d = (np.concatenate([part[i] for part in parts]) for i in range(4))
    # state r of joint j at row 6 r + j, as `linear_form` stacks them
    A = np.einsum("nrs,ij->nrisj", a, eye).reshape(N, 1, 6 * a.shape[1], 6 * a.shape[1])
    B = np.einsum("nr,ij->nrij", b[:, :, 0], eye).reshape(N, 1, 6 * a.shape[1], 6)
    C = np.einsum("ns,ij->nisj", c[:, 0, :], eye).reshape(N, 1, 6, 6 * a.shape[1])
    D = (d[:, 0, 0, None, None] * eye)[:, None]
    return ControllerForms(A, B, C, D), ControllerForms(a[:, None], b[:, None], c[:, None], d[:, None])


def undamped_modes(plant) -> tuple | None:
    """(V, V⁻¹, Q = V⁻¹ M⁻¹ V, u, β) per pose of an undamped plant (D = 0) for
    `sim.margins.bound_kernels.undamped_alphas`:
    V (P, 6, 6) the eigenvectors of M⁻¹ G, whose eigenvalues h are real (the gravity stiffness is
    symmetric); u = 2 (1 - cos(√h T_s)) and β = (1 - cos(√h T_s)) / h (P, 6), from x = √|h| T_s / 2 as
    ±4 sin² x (sinh² x for h < 0) and (T_s²/2) (sin x / x)². None for a damped plant, or where M⁻¹ G has
    complex eigenvalues or eigenvectors conditioned worse than `COND_MAX`."""
    if np.any(plant.D != 0.0):
        return None
    h, V = np.linalg.eig(np.linalg.solve(plant.M, plant.G))
    if np.iscomplexobj(h):
        if np.any(h.imag != 0.0):
            return None
        h, V = h.real, V.real
    if not np.all(np.linalg.cond(V) <= COND_MAX):
        return None
    W = np.linalg.inv(V)
    Q = W @ np.linalg.inv(plant.M) @ V
    T = plant.sample_time
    x = np.sqrt(np.abs(h)) * T / 2.0
    half = np.where(h >= 0.0, np.sin(x), np.sinh(x))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(x > 0.0, half / x, 1.0)
    u = np.where(h >= 0.0, 4.0, -4.0) * half**2
    beta = T**2 / 2.0 * ratio**2
    return tuple(np.ascontiguousarray(part) for part in (V, W, Q, u, beta))


def kernel_forms(joint: ControllerForms, rows: np.ndarray) -> tuple[np.ndarray, ...]:
    """One joint's form of the gain sets `rows` as the kernels take it: a (n, r, r), b (n, r), c (n, r), d (n,)."""
    a, b, c, d = joint
    parts = (a[rows, 0], b[rows, 0, :, 0], c[rows, 0, 0, :], d[rows, 0, 0, 0])
    return tuple(np.ascontiguousarray(part, dtype=float) for part in parts)
