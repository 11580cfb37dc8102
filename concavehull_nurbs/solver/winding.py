"""Winding numbers of closed surfaces about points, on the exact surfaces.

The winding number of a closed, outward oriented surface ``S`` about a point ``m`` off it is
its solid angle seen from ``m`` over ``4 pi``:

    W(m) = 1 / (4 pi)  sum_pieces  int int  (S - m) . (S_u x S_v) / |S - m|^3  du dv,

1 inside, 0 outside. Each rational Bezier piece is integrated by tensor Gauss-Legendre rules
of two orders; a piece (or part of one) whose two values disagree by more than
:data:`PIECE_TOL` is split in four, up to :data:`MAX_DEPTH` times. The integrand is smooth
(analytic) on every piece when ``m`` is off the surface, so the rules converge fast; the
result is accepted only when the sum of the two rules' differences is below
:data:`TOTAL_TOL` and the value lies within :data:`ROUNDING` of an integer, which makes the
integer certain. Poles are harmless (``S_u x S_v`` vanishes there, the integrand stays
bounded).

Trimmed faces (B-rep inputs) are not integrated here (the trims would need their own
quadrature): :func:`winding_number` returns None for them and callers fall back to OCCT's
classifier.

Nothing here is public.
"""
from __future__ import annotations

import numpy as np

from .._typing import FloatArray
from ..geometry.bernstein import bezier_evaluate
from .subdivision import Prepared

__all__ = ["winding_number"]

LOW, HIGH = 6, 10  # Gauss-Legendre orders per direction of the two rules
PIECE_TOL = 1e-5  # largest disagreement of the rules (solid angle) accepted on one rectangle
TOTAL_TOL = 0.02  # largest summed disagreement (in winding units) of an accepted result
ROUNDING = 0.05  # largest distance of an accepted result from an integer
MAX_DEPTH = 24  # halvings of a piece
MAX_RECTS = 200_000  # rectangles integrated at once (a point extremely close to the surface)


def _rule(n: int) -> tuple[FloatArray, FloatArray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def _integrate(prep: Prepared, m: FloatArray, piece: np.ndarray, rect: FloatArray, n: int) -> FloatArray:
    """Solid angle of each rectangle ``rect`` (k, 4: u0, u1, v0, v1 in the piece's local
    parameters) of piece ``piece`` (k,) seen from ``m``, by an n x n Gauss rule."""
    x, w = _rule(n)
    k = piece.size
    du, dv = rect[:, 1] - rect[:, 0], rect[:, 3] - rect[:, 2]
    uu = rect[:, 0, None, None] + du[:, None, None] * x[None, :, None]
    vv = rect[:, 2, None, None] + dv[:, None, None] * x[None, None, :]
    loc = np.stack(np.broadcast_arrays(uu, vv), axis=-1).reshape(-1, 2)
    rep = np.repeat(piece, n * n)
    unit = np.broadcast_to(np.array([[0.0, 1.0], [0.0, 1.0]]), (rep.size, 2, 2))
    d = bezier_evaluate(prep.pow_nets[rep], unit, loc, prep.P, prep.Q, 1)
    r = d[:, 0] - m
    nrm = np.cross(d[:, 1], d[:, 2])
    dist = np.sqrt(np.einsum("kc,kc->k", r, r))
    f = np.einsum("kc,kc->k", r, nrm) / np.maximum(dist, 1e-300) ** 3
    ww = (w[:, None] * w[None, :]).ravel()
    return (f.reshape(k, n * n) * ww).sum(axis=1) * du * dv


def _split(prep: Prepared, piece: np.ndarray, rect: FloatArray) -> tuple[np.ndarray, FloatArray]:
    """Halve rectangles along their longer model-space sides (both when comparable): next to
    a pole the rows are short, and only the direction away from it needs splitting."""
    k = piece.size
    cu = np.array([0, 1, 0, 1])
    cv = np.array([2, 2, 3, 3])
    loc = np.stack([rect[:, cu], rect[:, cv]], axis=-1).reshape(-1, 2)
    rep = np.repeat(piece, 4)
    unit = np.broadcast_to(np.array([[0.0, 1.0], [0.0, 1.0]]), (rep.size, 2, 2))
    c = bezier_evaluate(prep.pow_nets[rep], unit, loc, prep.P, prep.Q, 1)[:, 0].reshape(k, 4, 3)
    eu = np.maximum(np.linalg.norm(c[:, 1] - c[:, 0], axis=1), np.linalg.norm(c[:, 3] - c[:, 2], axis=1))
    ev = np.maximum(np.linalg.norm(c[:, 2] - c[:, 0], axis=1), np.linalg.norm(c[:, 3] - c[:, 1], axis=1))
    top = np.maximum(eu, ev)
    su = eu >= 0.5 * top
    sv = ev >= 0.5 * top
    su |= ~su & ~sv
    out_p, out_r = [], []
    um = 0.5 * (rect[:, 0] + rect[:, 1])
    vm = 0.5 * (rect[:, 2] + rect[:, 3])
    for a, b in ((su & sv, None), (su & ~sv, "u"), (~su & sv, "v")):
        if not np.any(a):
            continue
        r, p = rect[a], piece[a]
        mu, mv = um[a], vm[a]
        if b == "u":
            parts = [(r[:, 0], mu, r[:, 2], r[:, 3]), (mu, r[:, 1], r[:, 2], r[:, 3])]
        elif b == "v":
            parts = [(r[:, 0], r[:, 1], r[:, 2], mv), (r[:, 0], r[:, 1], mv, r[:, 3])]
        else:
            parts = [(r[:, 0], mu, r[:, 2], mv), (mu, r[:, 1], r[:, 2], mv), (r[:, 0], mu, mv, r[:, 3]), (mu, r[:, 1], mv, r[:, 3])]
        for q in parts:
            out_r.append(np.column_stack(q))
            out_p.append(p)
    return np.concatenate(out_p), np.concatenate(out_r)


def winding_number(prep: Prepared, point: FloatArray) -> int | None:
    """The certified winding number of a closed surface about a point, or None.

    Parameters
    ----------
    prep : Prepared
        The surface (untrimmed; None is returned for trimmed B-rep faces).
    point : (3,) float
        A point off the surface.

    Returns
    -------
    int or None
        None when the surface has trimmed faces, or the quadrature could not certify the
        integer (the point is too close to the surface for the depth budget).
    """
    if prep.has_trims:
        return None
    m = np.asarray(point, float)
    piece = np.flatnonzero(prep.patch < prep.n_faces)
    rect = np.tile(np.array([0.0, 1.0, 0.0, 1.0]), (piece.size, 1))
    total, err = 0.0, 0.0
    for depth in range(MAX_DEPTH + 1):
        if piece.size == 0:
            break
        if piece.size > MAX_RECTS:
            return None
        lo = _integrate(prep, m, piece, rect, LOW)
        hi = _integrate(prep, m, piece, rect, HIGH)
        diff = np.abs(hi - lo)
        done = (diff <= PIECE_TOL) | (depth == MAX_DEPTH)
        total += float(hi[done].sum())
        err += float(diff[done].sum())
        piece, rect = piece[~done], rect[~done]
        if piece.size:
            piece, rect = _split(prep, piece, rect)
    w = total / (4.0 * np.pi)
    n = int(round(w))
    if err / (4.0 * np.pi) > TOTAL_TOL or abs(w - n) > ROUNDING:
        return None
    return n
