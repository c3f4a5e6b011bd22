"""Locating a cube's top face from its silhouette, with the camera model and the known block size.

The camera sees a block's top face and some of its side faces, so the centre of the whole blob is off the
top face's centre by up to half the visible side (several pixels near the image edge). The geometry fixes
it exactly: map the blob's outline onto the plane of the top faces (z = block height), each pixel's ray
meeting that plane. There the top face is a square of known side, and each height z of the cube between the
table and the top maps to the same square shrunk toward the camera's ground point ``G`` by
``s(z) = (Cz - h) / (Cz - z)``. The silhouette is the union of those squares, so its support function in
any direction u is ``max(hQ(u), s0 hQ(u) + (1 - s0) <G, u>)`` with ``s0 = s(0)``. That is strictly
increasing in the top square's support ``hQ(u)``, so it can be inverted direction by direction.

Whether a side face made it into the colour mask depends on its shading (the vendor's thresholds pass some
and not others), so toward the camera's foot the top face's support is only known to lie between the
inverted value (sides in the mask) and the raw outline's (sides out); away from it both are the same, exactly.
A square of the known side is fitted to that interval (alternating least squares; the angle by a grid search
refined by a parabola, the centre linearly). A blob that one square does not explain is tried as two: a
face-to-face pair (a 1x2 rectangle, one yaw) and two neighbours whose outlines merged (the outline cut
between them, each square fitted with the cut's directions left free); the best explanation wins.

Everything is in metres on the top plane; pixels map to it and back by ray-plane intersection
(:mod:`armsight.geometry.table_mapping`, the lens included).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armsight.geometry.table_mapping import TableMapping
from armsight.geometry.transforms import invert_T


@dataclass(frozen=True, eq=False)
class PlaneView:
    """A posed camera looking at the table-parallel plane z = ``height``: pixels <-> plane points (metres).

    The mapping itself is :mod:`armsight.geometry.table_mapping`'s (ray-plane intersection, the lens undone
    first; and back through the lens); this adds what the top-face fit needs of the camera's position, worked
    out once per view (a view lives as long as the arm pose: every frame of it reuses them)."""

    mapping: TableMapping
    height: float

    def __post_init__(self) -> None:
        T = np.asarray(self.mapping.T_world_cam, dtype=float)
        cam_height = float(T[2, 3])
        ground = T[:2, 3]
        object.__setattr__(self, "_T", T)
        object.__setattr__(self, "_T_cam_world", invert_T(T))
        object.__setattr__(self, "_cam_height", cam_height)
        object.__setattr__(self, "_ground", ground)
        # the support function of the camera's foot, and the shrink factor of the table-level square
        object.__setattr__(self, "_hG", _U @ ground)
        object.__setattr__(self, "_s0", (cam_height - self.height) / cam_height)
        object.__setattr__(self, "_hG_shrunk", (1.0 - self._s0) * self._hG)  # the inversion's offset
        # What to_plane and to_image use of the mapping, worked out once (the same arrays, so the same products)
        cam = self.mapping.camera
        Tcw = self._T_cam_world
        object.__setattr__(self, "_lean", not cam.has_distortion)
        object.__setattr__(self, "_intrinsics", cam._fx_s_cx_fy_cy)
        object.__setattr__(self, "_R_T", T[:3, :3].T)
        object.__setattr__(self, "_o", T[:3, 3])
        object.__setattr__(self, "_rise", float(self.height) - T[2, 3])
        object.__setattr__(self, "_R_cw_T", Tcw[:3, :3].T)
        object.__setattr__(self, "_t_cw", Tcw[:3, 3])
        # metres_per_px_fast's terms as floats, for the fitter's outlines (the same operations on them)
        t4 = float(T[2, 2])
        object.__setattr__(self, "_mpp_terms", (float(T[0, 3]), float(T[0, 2]), float(T[1, 3]), float(T[1, 2]),
                                                (self.height - float(T[2, 3])) * t4, float(cam.fx)))

    @staticmethod
    def make(mapping: TableMapping, height: float) -> PlaneView:
        return PlaneView(mapping, float(height))

    @property
    def T_world_cam(self) -> np.ndarray:
        return self.mapping.T_world_cam

    @property
    def ground(self) -> np.ndarray:
        """(2,) the camera centre's foot on the table, world x y."""
        return self._ground

    @property
    def cam_height(self) -> float:
        """The camera centre's z."""
        return self._cam_height

    def to_plane(self, px: np.ndarray) -> np.ndarray:
        """(N, 2) image pixels -> (N, 2) world x y on the plane."""
        uv = np.asarray(px, dtype=float).reshape(-1, 2)
        if self._lean and len(uv):
            # table_mapping.pixel_to_world's steps for a lens without distortion, the same operations on the
            # same arrays (so the same numbers), when every ray goes down to the plane from above it
            fx, s, cx, fy, cy = self._intrinsics
            rays = np.empty((len(uv), 3))
            y = rays[:, 1]
            np.divide(uv[:, 1] - cy, fy, out=y)
            np.divide(uv[:, 0] - cx - s * y, fx, out=rays[:, 0])
            rays[:, 2] = 1.0
            d = rays @ self._R_T
            dz = d[:, 2]
            if self._rise < 0.0 and dz.max() < -1e-12:
                return (self._o + (self._rise / dz)[:, None] * d)[:, :2]
        return self.mapping.pixel_to_world(uv, self.height)[:, :2]

    def to_image(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) plane points -> (N, 2) image pixels (distorted when the camera has distortion)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        p = np.empty((len(xy), 3))
        p[:, :2] = xy
        p[:, 2] = self.height
        # table_mapping.world_to_pixel with the inverse pose worked out once
        pc = p @ self._R_cw_T + self._t_cw
        if self._lean and len(pc):
            z = pc[:, 2]
            if z.min() > 0.0:
                # CameraModel.project's steps for a lens without distortion and points in front of the camera
                fx, s, cx, fy, cy = self._intrinsics
                q = pc[:, :2] / z[:, None]
                out = np.empty((len(q), 2))
                out[:, 0] = fx * q[:, 0] + s * q[:, 1] + cx
                out[:, 1] = fy * q[:, 1] + cy
                return out
        return self.mapping.camera.project(pc)

    def metres_per_px_fast(self, xy: np.ndarray) -> float:
        """Depth over focal length at ``xy``: the plane's metres per pixel for a plane facing the camera, which
        ours nearly is (good to a few percent; used for half-pixel edge corrections)."""
        T = self.mapping.T_world_cam
        z = float(T[:3, 2] @ (np.array([xy[0], xy[1], self.height]) - T[:3, 3]))
        return z / self.mapping.camera.fx

    def metres_per_px(self, xy: np.ndarray) -> float:
        """Plane metres per image pixel near ``xy`` (how far one pixel reaches on the plane)."""
        p = np.asarray(xy, dtype=float).reshape(2)
        d = 1e-3
        a = self.to_image(np.array([p, p + (d, 0.0), p + (0.0, d)]))
        u, v = a[1] - a[0], a[2] - a[0]
        return float(d / np.sqrt(abs(u[0] * v[1] - u[1] * v[0])))


@dataclass(frozen=True)
class SquareFit:
    """Fitted rectangles of known size on the top plane: centres (k, 2), yaw (radians, world), residual."""

    centers: np.ndarray  # (k, 2) world x y of each block's top-face centre
    yaws: np.ndarray  # (k,) radians, each square's x edge direction in the world, folded into [-pi/4, pi/4)
    rms: float  # metres, RMS distance of the fitted outline from what the blob allows
    count: int
    kind: str = "single"  # "single", "pair" (face to face, one yaw) or "two" (two squares, own yaws)

    @property
    def yaw(self) -> float:
        return float(self.yaws[0])


def _directions(n: int) -> tuple[np.ndarray, np.ndarray]:
    phi = np.arange(n) * (2.0 * np.pi / n)
    return phi, np.column_stack([np.cos(phi), np.sin(phi)])


N_DIRECTIONS = 96
_PHI, _U = _directions(N_DIRECTIONS)
_UT, _PHI_ROW = _U.T, _PHI[None, :]  # the forms the per-frame fits multiply by and subtract from, made once


def top_support(outline_xy: np.ndarray, view: PlaneView, outward: float = 0.0, extruded: bool = True) -> np.ndarray:
    """The top faces' support function at the standard directions from an outline on the top plane.

    ``outward`` (metres) is added to every support value: contour pixels are pixel centres, half a pixel
    inside the region's true edge. With ``extruded`` the side faces' sweep is inverted (see module docstring).
    """
    hS = (outline_xy @ _U.T).max(axis=0) + outward
    if not extruded:
        return hS
    s0, hG = view._s0, view._hG
    return np.where(hS >= hG, hS, (hS - (1.0 - s0) * hG) / s0)


def _supports(xy: np.ndarray, view: PlaneView, outward: float) -> tuple[np.ndarray, np.ndarray]:
    """(raw, extrusion-inverted) support functions of an outline: the interval's two ends."""
    hS = (xy @ _UT).max(axis=0) + outward
    s0, hG = view._s0, view._hG
    return hS, np.where(hS >= hG, hS, (hS - (1.0 - s0) * hG) / s0)


class _RectModel:
    """Support functions of a centred rectangle (half extents A, B) at every grid angle, precomputed."""

    def __init__(self, A: float, B: float, period_deg: float, step_deg: float) -> None:
        self.A, self.B = A, B
        self.thetas = np.radians(np.arange(-period_deg / 2, period_deg / 2, step_deg))
        d = _PHI[None, :] - self.thetas[:, None]
        self.M = A * np.abs(np.cos(d)) + B * np.abs(np.sin(d))  # (G, N)
        self.step = np.radians(step_deg)
        # Unweighted least squares for the centre: directions are evenly spread, so U^T U = N/2 I.
        self.P = _U.T * (2.0 / N_DIRECTIONS)  # (2, N)
        self.MP = self.M @ self.P.T  # (G, 2)
        # M with its U-span removed (what a best-fitting centre cannot absorb), and its squared norms
        self.Mperp = self.M - self.MP @ _U.T
        self.Mperp_sq = (self.Mperp * self.Mperp).sum(axis=1)
        # the forms _fit_rows multiplies by, made once (views: the same products as written out there)
        self.PT, self.UT, self.MperpT = self.P.T, _U.T, self.Mperp.T
        self.Mperp_sq_row = self.Mperp_sq[None, :]
        # the per-row arithmetic of _fit_rows is done on Python floats: the same operations, fewer calls
        self.MP_rows, self.theta_list, self.step_float = self.MP.tolist(), self.thetas.tolist(), float(self.step)
        self._windows: dict[int, np.ndarray] = {}
        self._coarse = np.arange(0, len(self.thetas), 4)  # fit's coarse pass: every 4th grid angle
        self._aranges: dict[int, np.ndarray] = {}

    def windows(self, half_window: int) -> np.ndarray:
        """(G, 2 half_window + 1): the grid indices within ``half_window`` steps of each grid angle."""
        w = self._windows.get(half_window)
        if w is None:
            G = len(self.thetas)
            w = self._windows[half_window] = (np.arange(G)[:, None] + np.arange(-half_window, half_window + 1)) % G
        return w

    def aranges(self, k: int) -> np.ndarray:
        """(k, 1): row numbers for indexing k rows at once."""
        a = self._aranges.get(k)
        if a is None:
            a = self._aranges[k] = np.arange(k)[:, None]
        return a

    def fit(self, h: np.ndarray, around: int | None = None, half_window: int = 3
            ) -> tuple[np.ndarray, float, float, int]:
        """Centre, angle (radians), RMS misfit and grid index of the best rectangle for support values h (N,).

        With ``around`` only the grid angles within ``half_window`` steps of that index are tried.
        """
        if around is None:
            # coarse pass over every 4th grid angle, then the fine grid around its best
            coarse = self._coarse
            ch = self.P @ h
            c = ch[None, :] - self.MP[coarse]
            res = h[None, :] - self.M[coarse] - c @ _UT
            k = int(np.argmin((res * res).sum(axis=-1)))
            return self.fit(h, around=int(coarse[k]), half_window=4)
        rows = self.windows(half_window)[around]  # (around + the offsets) % G, made once per window size
        M = self.M[rows]
        MP = self.MP[rows]
        ch = self.P @ h  # centre if the model were zero
        c = ch[None, :] - MP  # best centre per angle
        res = h[None, :] - M - c @ _UT
        sse = (res * res).sum(axis=-1)
        k = int(np.argmin(sse))
        n = len(sse)
        if (k == 0 or k == n - 1) and half_window < 12:
            # the best angle sits on the window's edge: move the window there
            return self.fit(h, around=int(rows[k]), half_window=half_window + 2)
        y0, y1, y2 = sse[(k - 1) % n], sse[k], sse[(k + 1) % n]
        den = y0 - 2 * y1 + y2
        t = 0.5 * (y0 - y2) / den if den > 0 else 0.0
        t = float(min(max(t, -0.5), 0.5))  # np.clip's answer, without its cost on a scalar
        # Linear interpolation of the centre between the neighbouring grid angles.
        j = (k + 1) % n if t > 0 else (k - 1) % n
        cc = c[k] + abs(t) * (c[j] - c[k])
        i = int(rows[k])
        return cc, float(self.thetas[i] + t * self.step), float(np.sqrt(max(y1, 0.0) / N_DIRECTIONS)), i


class TopFaceFitter:
    """Fits top faces of ``side``-metre cubes to blob outlines: one block, or two touching face to face."""

    def __init__(self, side: float, pair_gap: float = 0.0, step_deg: float = 0.5,
                 edge_bias_px: float = 0.5, sides: str = "interval") -> None:
        # sides: "in_mask" (side faces fully in the mask), "out_of_mask" (only top faces), "interval" (either)
        self.sides = sides
        self.side = side
        self.pair_gap = pair_gap
        self.edge_bias_px = edge_bias_px
        a = side / 2.0
        self.single = _RectModel(a, a, 90.0, step_deg)
        self.pair = _RectModel(side + pair_gap / 2.0, a, 180.0, step_deg)

    def fit(self, outline_px: np.ndarray, view: PlaneView, max_count: int = 2) -> SquareFit:
        """The count with the smaller misfit wins (a pair must beat the single square clearly)."""
        pts = np.asarray(outline_px, dtype=np.float32).reshape(-1, 1, 2)
        hull = cv2.convexHull(pts).reshape(-1, 2)
        xy = view.to_plane(hull)
        mpp = view.metres_per_px_fast(xy[0])
        hi, lo = _supports(xy, view, self.edge_bias_px * mpp)
        if self.sides == "in_mask":
            hi = lo
        elif self.sides == "out_of_mask":
            lo = hi
        c1, th1, _ = self._interval_fit(self.single, lo, hi)
        r1 = _misfit(_rect_support(self.single, c1, th1), lo, hi)
        best = SquareFit(c1[None, :], np.array([_fold(th1, np.pi / 2)]), r1, 1)
        if max_count < 2 or r1 <= 1.0 * mpp:
            return best
        a = self.side / 2.0
        c2, th2, _ = self._interval_fit(self.pair, lo, hi)
        e = np.array([np.cos(th2), np.sin(th2)]) * (a + self.pair_gap / 2.0)
        pair_c = np.stack([c2 + e, c2 - e])
        r2 = _misfit(_rect_support(self.pair, c2, th2), lo, hi)
        cands = [SquareFit(pair_c, np.full(2, _fold(th2, np.pi / 2)), r2, 2, "pair")]
        if r2 > 1.0 * mpp:
            # Not face to face: two neighbours whose outlines merged (side faces bridge a small gap), each
            # with its own yaw. Start from the pair's centres, split the outline between them, fit each.
            two = self._two_squares(view.to_plane(np.asarray(outline_px, dtype=float).reshape(-1, 2)), view,
                                    mpp, pair_c, lo, hi)
            if two is not None:
                cands.append(two)
        alt = min(cands, key=lambda f: f.rms)
        return alt if alt.rms < 0.5 * r1 else best

    def fit_many(self, outlines_px: list[np.ndarray], view: PlaneView, max_count: int = 2,
                 compressed: bool = False) -> list[SquareFit]:
        """:meth:`fit` for every outline of a frame: the plane mapping, the support functions and the single
        square's fit for all of them at once (one numpy call each instead of one per outline); an outline whose
        single square does not explain it goes through :meth:`fit` for its pair and two-square tries.

        ``compressed``: the outlines are findContours' CHAIN_APPROX_SIMPLE ones (int32, runs kept as their
        ends). The hull (all the single square needs) is the same as the full outline's; an outline that goes
        on to the pair tries is expanded back to every pixel (:func:`expand_chain`) first."""
        if not outlines_px:
            return []
        c1, th1, r1, more = self._single_fits(outlines_px, view, max_count, compressed)
        half_turn = np.pi / 2
        return [more[k] if k in more else
                SquareFit(c1[k][None, :], np.array([_fold(float(th1[k]), half_turn)]), float(r1[k]), 1)
                for k in range(len(outlines_px))]

    def fit_many_squares(self, outlines_px: list[np.ndarray], view: PlaneView, max_count: int = 2,
                         compressed: bool = False) -> tuple[np.ndarray, np.ndarray, list[int]]:
        """What :meth:`fit_many` gives as arrays: every fitted square's centre (M, 2) and yaw (M,), outline
        after outline (the same numbers as its fits' ``centers`` and ``yaws``), and how many each outline has."""
        c1, th1, _, more = self._single_fits(outlines_px, view, max_count, compressed)
        half_turn = np.pi / 2
        # _fold (a float's remainder) for all of them: numpy's remainder is Python's for a positive divisor
        yaws = (th1 + half_turn / 2) % half_turn - half_turn / 2
        if not more:
            return c1, yaws, [1] * len(c1)
        counts = [more[k].count if k in more else 1 for k in range(len(c1))]
        cs = [more[k].centers if k in more else c1[k:k + 1] for k in range(len(c1))]
        ys = [more[k].yaws if k in more else yaws[k:k + 1] for k in range(len(c1))]
        return np.concatenate(cs), np.concatenate(ys), counts

    def _single_fits(self, outlines_px: list[np.ndarray], view: PlaneView, max_count: int, compressed: bool
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[int, SquareFit]]:
        """The single square of every outline (centres (K, 2), angles (K,) unfolded, misfits (K,)) and, by
        outline number, the full :meth:`fit` of those it does not explain."""
        # int32 outlines (findContours' own) go to the hull as they are: the same hull as from float32 points
        hulls = [cv2.convexHull(o if o.dtype == np.int32 else np.asarray(o, dtype=np.float32)) for o in outlines_px]
        xy = view.to_plane((np.concatenate(hulls) if len(hulls) > 1 else hulls[0]).reshape(-1, 2))
        starts = [0]
        for h in hulls[:-1]:
            starts.append(starts[-1] + len(h))
        # metres_per_px_fast at each hull's first point, for all of them (on floats: the same operations)
        t0, t1, t2, t3, dz, fx = view._mpp_terms
        mpp_list = [((x - t0) * t1 + (y - t2) * t3 + dz) / fx for x, y in xy[starts].tolist()]
        bias = self.edge_bias_px
        # each hull's support: the largest projection of its points (one reduceat, the same maxima)
        hS = np.maximum.reduceat(xy @ _UT, starts, axis=0)
        hS += np.array([bias * m for m in mpp_list])[:, None]
        hi, lo = hS, np.where(hS >= view._hG, hS, (hS - view._hG_shrunk) / view._s0)
        if self.sides == "in_mask":
            hi = lo
        elif self.sides == "out_of_mask":
            lo = hi
        c1, th1 = self._interval_fit_many(self.single, lo, hi)
        d = _PHI_ROW - th1[:, None]
        sup = self.single.A * np.abs(np.cos(d)) + self.single.B * np.abs(np.sin(d)) + c1 @ _UT
        miss = sup - np.minimum(np.maximum(sup, lo), hi)  # the part outside [lo, hi] (np.clip, cheaper)
        r1 = np.sqrt((miss * miss).sum(axis=1) / N_DIRECTIONS)
        more = {}
        if max_count >= 2:
            for k, (r, m) in enumerate(zip(r1.tolist(), mpp_list, strict=True)):
                if not r <= m:
                    # perhaps two blocks: the full set of tries
                    o = outlines_px[k]
                    more[k] = self.fit(expand_chain(o) if compressed else o, view, max_count)
        return c1, th1, r1, more

    def _interval_fit_many(self, model: _RectModel, lo: np.ndarray, hi: np.ndarray, iterations: int = 3
                           ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_interval_fit` for rows of support intervals (K, N): centres (K, 2) and angles (K,)."""
        c, th, i = _fit_rows(model, lo)
        same = (lo == hi).all(axis=1)
        some = same.any()
        if some and same.all():
            return c, th
        Mi = model.M[i]
        cc = c
        UT, PT = model.UT, model.PT
        # the same operations as target = np.minimum(np.maximum(Mi + cc @ UT, lo), hi) and cc = (target - Mi) @ PT,
        # in one buffer
        target = np.empty_like(lo)
        for _ in range(iterations):
            np.matmul(cc, UT, out=target)
            np.add(Mi, target, out=target)
            np.maximum(target, lo, out=target)
            np.minimum(target, hi, out=target)
            np.subtract(target, Mi, out=target)
            cc = target @ PT
        np.matmul(cc, UT, out=target)
        np.add(Mi, target, out=target)
        np.maximum(target, lo, out=target)
        np.minimum(target, hi, out=target)
        c2, th2, _ = _fit_rows(model, target, around=i, half_window=2)
        if not some:
            return c2, th2
        return np.where(same[:, None], c, c2), np.where(same, th, th2)

    def _two_squares(self, xy: np.ndarray, view: PlaneView, mpp: float, centres: np.ndarray, lo: np.ndarray,
                     hi: np.ndarray, rounds: int = 2) -> SquareFit | None:
        out_c, out_th = centres.copy(), np.zeros(2)
        for _ in range(rounds):
            d = out_c[1] - out_c[0]
            dist = float(np.linalg.norm(d))
            if dist < 1e-6:
                return None
            n = d / dist
            mid = (out_c[0] + out_c[1]) / 2.0
            far = (xy - mid) @ n > 0
            new_c, new_th = [], []
            for pts, nk in ((xy[~far], n), (xy[far], -n)):
                if len(pts) < 8:
                    return None
                hk, lk = _supports(pts, view, self.edge_bias_px * mpp)
                if self.sides == "in_mask":
                    hk = lk
                elif self.sides == "out_of_mask":
                    lk = hk
                # Directions facing the other block see the cut, not this block's edge: leave them free.
                free = (_U @ nk) > np.cos(np.radians(50.0))
                start = hk.copy()
                lk, hk = np.where(free, -np.inf, lk), np.where(free, np.inf, hk)
                c, th, _ = self._interval_fit(self.single, lk, hk, start=start)
                new_c.append(c)
                new_th.append(th)
            out_c, out_th = np.array(new_c), np.array(new_th)
        union = np.maximum(_rect_support(self.single, out_c[0], out_th[0]),
                           _rect_support(self.single, out_c[1], out_th[1]))
        r = _misfit(union, lo, hi)
        return SquareFit(out_c, np.array([_fold(t, np.pi / 2) for t in out_th]), r, 2, "two")

    def _interval_fit(self, model: _RectModel, lo: np.ndarray, hi: np.ndarray, iterations: int = 3,
                      start: np.ndarray | None = None) -> tuple[np.ndarray, float, float]:
        """Fit where each direction's top-face support is only known to lie in [lo, hi].

        Toward the camera's foot the outline may or may not include the side faces (their shading decides
        whether they pass the colour thresholds), so the top face's support there lies between the value that
        assumes them fully in the mask (lo) and the raw outline (hi); away from it lo == hi, exactly. Alternate:
        fit, then move each target to the nearest value its interval allows.
        """
        c, th, r, i = model.fit(lo if start is None else start)
        if start is None and np.array_equal(lo, hi):
            return c, th, r
        # The angle settles in the first fit; iterate the (linear) centre at that grid angle, then refine both.
        Mi = model.M[i]
        for _ in range(iterations):
            target = np.minimum(np.maximum(Mi + _U @ c, lo), hi)  # np.clip, cheaper
            c = model.P @ (target - Mi)
        target = np.minimum(np.maximum(Mi + _U @ c, lo), hi)
        c, th, r, _ = model.fit(target, around=i, half_window=2)
        return c, th, r


def _fit_rows(model: _RectModel, H: np.ndarray, around: np.ndarray | None = None, half_window: int = 3
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:meth:`_RectModel.fit` for rows of support values H (K, N): centres (K, 2), angles (K,) and grid indices
    (K,). A row whose best angle sits on its window's edge is finished by the one-row fit, as it would be.

    The misfit at every grid angle comes from one product: the best centre removes the U-span of h - M_g, so
    the residual is h_perp - M_perp_g and its square is |h_perp|^2 - 2 h_perp . M_perp_g + |M_perp_g|^2.
    (Written for a handful of rows a frame: the products in numpy, then each row's window, parabola and
    centre on Python floats, the same operations in the same order as :meth:`_RectModel.fit`'s.)"""
    ch = H @ model.PT  # (K, 2): the centre if the model were zero
    hp = H - ch @ model.UT
    sse_all = (hp * hp).sum(axis=1)[:, None] - 2.0 * (hp @ model.MperpT) + model.Mperp_sq_row  # (K, G)
    if around is None:
        # the coarse pass over every 4th grid angle, then the fine grid around its best
        around, half_window = sse_all[:, ::4].argmin(axis=1) * 4, 4
    rows = model.windows(half_window)[around]  # (K, W) grid indices
    n = rows.shape[1]
    MP, thetas, step = model.MP_rows, model.theta_list, model.step_float
    centres, angles, indices = [], [], []
    for e, (sse, row, (c0, c1)) in enumerate(zip(sse_all[model.aranges(len(H)), rows].tolist(), rows.tolist(),
                                                 ch.tolist(), strict=True)):
        k = min(range(n), key=sse.__getitem__)  # the first smallest, as argmin
        if half_window < 12 and (k == 0 or k == n - 1):
            # the best angle sits on the window's edge: move the window there, as the one-row fit does
            ce, te, _, ie = model.fit(H[e], around=row[k], half_window=half_window + 2)
            centres.append(ce)
            angles.append(te)
            indices.append(ie)
            continue
        y0, y1, y2 = sse[(k - 1) % n], sse[k], sse[(k + 1) % n]
        den = y0 - 2 * y1 + y2
        t = 0.5 * (y0 - y2) / den if den > 0 else 0.0
        t = min(max(t, -0.5), 0.5)
        # Linear interpolation of the centre between the best grid angle and its neighbour on t's side.
        i = row[k]
        j = row[(k + 1) % n if t > 0 else (k - 1) % n]
        a = abs(t)
        k0, k1 = c0 - MP[i][0], c1 - MP[i][1]
        centres.append((k0 + a * ((c0 - MP[j][0]) - k0), k1 + a * ((c1 - MP[j][1]) - k1)))
        angles.append(thetas[i] + t * step)
        indices.append(i)
    return np.array(centres), np.array(angles), np.array(indices)


def expand_chain(points: np.ndarray) -> np.ndarray:
    """A closed CHAIN_APPROX_SIMPLE contour (N, 2) or (N, 1, 2), int, back to the CHAIN_APPROX_NONE one (M, 2):
    every run between two kept points is a straight line of pixel steps (horizontal, vertical or diagonal),
    so its pixels are the steps from one end to the other."""
    p = np.asarray(points).reshape(-1, 2)
    d = np.roll(p, -1, axis=0) - p
    n = np.maximum(np.abs(d).max(axis=1), 1)
    idx = np.repeat(np.arange(len(p)), n)
    k = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    return (p[idx] + np.sign(d)[idx] * k[:, None]).astype(p.dtype)


def _rect_support(model: _RectModel, c: np.ndarray, th: float) -> np.ndarray:
    d = _PHI - th
    return model.A * np.abs(np.cos(d)) + model.B * np.abs(np.sin(d)) + _U @ c


def _misfit(support: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """RMS distance (m) of a model's support function from the interval the outline allows."""
    return float(np.sqrt(np.mean((support - np.minimum(np.maximum(support, lo), hi)) ** 2)))  # np.clip, cheaper


def fit_top_faces(outline_px: np.ndarray, view: PlaneView, side: float, max_count: int = 2,
                  edge_bias_px: float = 0.5, pair_gap: float = 0.0) -> SquareFit:
    """One-off form of :class:`TopFaceFitter` (which precomputes its tables; keep one for a video)."""
    return TopFaceFitter(side, pair_gap, edge_bias_px=edge_bias_px).fit(outline_px, view, max_count)


def _fold(angle: float, period: float) -> float:
    return float((angle + period / 2) % period - period / 2)


def square_corners(center: np.ndarray, yaw: float, side: float) -> np.ndarray:
    """(4, 2) corners of a square on the plane, counter-clockwise from (+x, +y) in its own frame."""
    h = side / 2.0
    c, s = np.cos(yaw), np.sin(yaw)
    loc = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
    return loc @ np.array([[c, -s], [s, c]]).T + np.asarray(center, dtype=float)
