"""One pass for sorting: every requested colour and tag of a frame, from one LAB conversion, in the work area.

Per frame: crop the work-area region (:mod:`armsight.vision.roi`), blur and convert it to LAB once, then
per colour ``inRange`` + erode/dilate + external contours (the course's recognition), and the tags from the
same LAB image's L channel. With a camera model (a :class:`armsight.geometry.table_mapping.TableMapping`: the
camera and its pose) each colour blob's top face is located exactly and touching pairs are split
(:mod:`armsight.vision.top_face`); without one, blobs are reported as the course reports them (minimum-area
rectangle) and touching pairs are split by their area (:mod:`armsight.vision.touching`).

Every detection's ``center`` is the block's TOP-face centre in image pixels, its ``yaw_deg`` the top face's
image angle folded into [-45, 45) (see :mod:`armsight.vision.blob`), its ``corners`` the top face's four
corners in pixels.
"""

from __future__ import annotations

from concurrent.futures import Future
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from armsight.config.catalogue import Catalogue, default_catalogue
from armsight.config.lab_config import LabConfig, load_lab_config
from armsight.geometry.table_mapping import TableMapping
from armsight.vision import lab_lookup
from armsight.vision.apriltags import SORTING_TAG_SIZE, TagDetector, default_parameters, diagonal_intersections_of
from armsight.vision.blob import normalize_yaw_deg
from armsight.vision.color_detect import (
    SORTING_AREA_RANGE,
    FrameBuffers,
    blobs_in_mask,
    color_mask,
)
from armsight.vision.lab_lookup import LabTables, LookupBuffers
from armsight.vision.roi import Roi, work_area_roi
from armsight.vision.top_face import PlaneView, TopFaceFitter, square_corners
from armsight.vision.touching import split_by_size


@dataclass(frozen=True)
class Detection:
    label: str  # a catalogue label (a colour's, or a tag's by its id)
    center: tuple[float, float]  # px, the top face's centre
    yaw_deg: float  # the top face's image angle, [-45, 45)
    corners: np.ndarray  # (4, 2) px, the top face's corners (a tag's in ArUco order)
    area: float  # px^2: the blob's area (shared evenly by a split pair); a tag's quad area
    p_world: np.ndarray | None = None  # (3,) top-face centre in the world (with a camera model)
    world_yaw_deg: float | None = None  # the top face's yaw on the table, degrees (with a camera model)
    tag_id: int | None = None
    split: bool = False  # one of a touching pair that came out of one blob

    @property
    def is_tag(self) -> bool:
        return self.tag_id is not None


@dataclass
class SortingDetectorConfig:
    colors: tuple[str, ...] | None = None  # colour labels to find (None: every colour of the catalogue)
    tags: tuple[str, ...] | None = None  # tag labels to find (None: every tag of the catalogue)
    catalogue: Catalogue | None = None  # labels -> lab entries, tag ids, cube size (None: the shipped one)
    area_range: tuple[float, float] = SORTING_AREA_RANGE  # per block, px
    block_size: float | None = None  # m, cube edge (None: the catalogue's)
    tag_size: float = SORTING_TAG_SIZE  # m
    roi_margin_px: int = 8
    split_touching: bool = True
    # Lower bound (px) for a contour to be considered at all; blocks well under the sorting gate are noise.
    min_contour_area: float = 150.0
    tag_params: object | None = field(default=None, repr=False)
    # With a camera model, look LAB up (armsight.vision.lab_lookup) instead of converting the region: the same
    # detections, a cheaper frame. False: cvtColor, as without one.
    lab_lookup: bool = True


class SortingDetector:
    """``detect(bgr)`` -> list of :class:`Detection`, colours first (in config order), then tags by id."""

    def __init__(self, lab: LabConfig | None = None, camera: TableMapping | None = None,
                 config: SortingDetectorConfig | None = None) -> None:
        cfg = config or SortingDetectorConfig()
        cat = cfg.catalogue or default_catalogue()
        self.config = cfg = replace(
            cfg, catalogue=cat, colors=cat.color_labels if cfg.colors is None else tuple(cfg.colors),
            tags=cat.tag_labels if cfg.tags is None else tuple(cfg.tags),
            block_size=cat.block_size if cfg.block_size is None else cfg.block_size)
        self.lab = lab or load_lab_config()
        # (label, range): a colour outside the catalogue is its lab_config entry of the same name.
        self.ranges = [(c, self.lab.get(str(cat[c].lab) if c in cat else c)) for c in cfg.colors]
        self._tag_labels = {(cat.tag_ids[t] if t in cat else int(t[3:])): t for t in cfg.tags}
        ids = set(self._tag_labels)
        self._tag_ids = ids
        self.tags = TagDetector(self.config.tag_params or default_parameters(), ids=ids) if ids else None
        self.fitter = TopFaceFitter(self.config.block_size, pair_gap=0.0002)
        h = self.config.block_size / 2.0
        self._square_x, self._square_y = np.array([h, -h, -h, h]), np.array([h, h, -h, -h])  # corners, own frame
        self.camera: TableMapping | None = None
        self.roi: Roi | None = None
        self.view: PlaneView | None = None
        self._buffers: FrameBuffers | None = None
        self._lookup: LookupBuffers | None = None
        self._tables: LabTables | None = None
        self._tables_soon: Future | None = None  # the tables being built (cvtColor until they are there)
        if camera is not None:
            self.set_camera(camera)

    def set_camera(self, camera: TableMapping) -> None:
        """Recompute the work-area region and the top-face plane (once per arm pose, not per frame)."""
        if self.camera is not None and _same_camera(self.camera, camera):
            return  # the same camera at the same pose: nothing to redo
        self.camera = camera
        self.roi = work_area_roi(camera, block_height=self.config.block_size, margin_px=self.config.roi_margin_px)
        self.view = PlaneView.make(camera, self.config.block_size)
        if self._tables_soon is None and self.config.lab_lookup and lab_lookup.USABLE:
            # built once per process, in the background: the frames until then are converted (the same detections)
            self._tables_soon = lab_lookup.lab_tables_soon([r for _, r in self.ranges])
        if self._tag_ids and self.config.tag_params is None:
            self.tags = TagDetector(self._tag_parameters(), ids=self._tag_ids)

    def wait_for_tables(self, timeout: float | None = None) -> bool:
        """Wait for the LAB tables a camera model asked for (at most ``timeout`` s); whether frames are now looked
        up (False: converted, as without a camera model, with lab_lookup off or too many colours)."""
        if self._tables is None and self._tables_soon is not None:
            try:
                self._tables = self._tables_soon.result(timeout)
            except TimeoutError:
                pass
        return self._tables is not None

    def _tag_parameters(self):
        """The detector's parameters with the marker perimeter bounded by what a tag on a block top can
        measure in this region (from the camera model): fewer candidate quads to decode."""
        assert self.view is not None and self.roi is not None
        corners = self.view.to_plane(self.roi.polygon)
        mpp = [self.view.metres_per_px_fast(c) for c in corners]
        side_lo, side_hi = self.config.tag_size / max(mpp), self.config.tag_size / min(mpp)
        longest = float(max(self.roi.w, self.roi.h))
        p = default_parameters()
        # perimeters between 0.6x the smallest and 1.6x the largest expected (tilt, lens, pose changes)
        p.minMarkerPerimeterRate = 0.6 * 4 * side_lo / longest
        p.maxMarkerPerimeterRate = max(1.6 * 4 * side_hi / longest, p.minMarkerPerimeterRate + 0.1)
        return p

    def detect(self, bgr: np.ndarray) -> list[Detection]:
        cfg = self.config
        roi = self.roi
        ox, oy = (roi.x, roi.y) if roi is not None else (0, 0)
        crop = roi.crop(bgr) if roi is not None else bgr
        if self._tables is None and self._tables_soon is not None and self._tables_soon.done():
            self._tables = self._tables_soon.result()
        if self.view is not None and self._tables is not None:
            return self._detect_looked_up(crop, (ox, oy))
        buf = self._buffers
        if buf is None or not buf.fits(crop):
            buf = self._buffers = FrameBuffers.make(*crop.shape[:2])
        lab = buf.blur_to_lab(crop)
        if self.view is not None:
            buf.sample()
        out: list[Detection] = []
        lo, hi = cfg.area_range
        outlines: list[tuple[str, np.ndarray, float]] = []
        for name, r in self.ranges:
            if self.view is None:
                mask = color_mask(lab, r, buf.scratch, buf.mask)
                for blob in blobs_in_mask(mask, cfg.min_contour_area, float("inf"), largest_only=False):
                    out.extend(self._blob_detections(name, blob, (ox, oy), lo, hi))
                continue
            self._box_outlines(name, buf.mask, buf.color_mask_box(r), (ox, oy), outlines)
        if outlines:
            out.extend(self._fitted_detections_many(outlines, lo, hi))
        if self.tags is not None:
            # the tag detector reads the L channel, contiguous (the colours are done with the scratch image)
            ids, corners = self.tags.detect_corners(cv2.extractChannel(lab, 0, dst=buf.scratch))
            out.extend(self._tag_detections(ids, corners, (ox, oy)))
        return out

    def _box_outlines(self, name: str, mask: np.ndarray, box: tuple[int, int, int, int] | None,
                      offset: tuple[int, int], outlines: list[tuple[str, np.ndarray, float]]) -> None:
        """Append (name, outline, area) for each outer contour of ``mask`` inside ``box`` (the mask is zero outside
        it; None: nothing) that is big enough to consider, in the frame's pixels."""
        if box is None:
            return
        bx, by, bw, bh = box
        ox, oy = offset
        # With a camera model only the outline matters: no rectangle per contour; its runs kept as their ends (the
        # same area and hull; the fitter expands the few outlines it needs whole). The offset moves them past the
        # box and the region.
        contours, _ = cv2.findContours(mask[by:by + bh, bx:bx + bw], cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE,
                                       offset=(bx + ox, by + oy))
        for contour in contours:
            area = cv2.contourArea(contour)
            if area >= self.config.min_contour_area:
                outlines.append((name, contour, area))

    def _detect_looked_up(self, crop: np.ndarray, offset: tuple[int, int]) -> list[Detection]:
        """:meth:`detect` with a camera model and the LAB tables: L looked up for the whole region (the tags), the
        colour boxes' tests only at the grid and in the boxes around its hits (the same masks, outlines and fits)."""
        cfg = self.config
        buf = self._lookup
        if buf is None or not buf.fits(crop, self._tables):
            buf = self._lookup = LookupBuffers.make(*crop.shape[:2], self._tables)
        buf.load(crop)
        # the tags found now, reported after the colours (the order detect() gives)
        tags = self.tags.detect_corners(buf.gray) if self.tags is not None else None
        out: list[Detection] = []
        outlines: list[tuple[str, np.ndarray, float]] = []
        for k, (name, _) in enumerate(self.ranges):
            self._box_outlines(name, buf.mask, buf.color_mask_box(k), offset, outlines)
        if outlines:
            out.extend(self._fitted_detections_many(outlines, *cfg.area_range))
        if tags is not None:
            out.extend(self._tag_detections(*tags, offset))
        return out

    def _tag_detections(self, ids: np.ndarray, corners: np.ndarray, offset: tuple[int, int]) -> list[Detection]:
        """Tag detections in frame pixels; with a camera model their centres and yaws on the top plane, all
        tags of the frame mapped in one call."""
        n = len(ids)
        if not n:
            return []
        corners = corners + offset
        centre_list = diagonal_intersections_of(corners.tolist())
        view = self.view
        if view is None:
            edges = corners[:, 1] - corners[:, 0]
            pws: list[np.ndarray | None] = [None] * n
            wys: list[float | None] = [None] * n
        else:
            pts = np.empty((n, 5, 2))
            pts[:, 0] = centre_list
            pts[:, 1:] = corners
            xy = view.to_plane(pts.reshape(-1, 2)).reshape(n, 5, 2)
            # the image's top edges and the plane's in one array: one arctan2 and one degrees for both
            edges = np.empty((2 * n, 2))
            np.subtract(corners[:, 1], corners[:, 0], out=edges[:n])
            np.subtract(xy[:, 2], xy[:, 1], out=edges[n:])
            p_world = np.empty((n, 3))
            p_world[:, :2] = xy[:, 0]
            p_world[:, 2] = view.height
            pws = list(p_world)
        angles = np.degrees(np.arctan2(edges[:, 1], edges[:, 0])).tolist()
        # normalize_yaw_deg written out on floats (a float's remainder is numpy's for a positive divisor); ArUco's
        # top edge runs along the tag's +x: the plane's yaw is the block's, folded like a cube's
        yaw_list = [(a + 45.0) % 90.0 - 45.0 for a in angles[:n]]
        if view is not None:
            wys = [(a + 180.0) % 360.0 - 180.0 for a in angles[n:]]
        quads = corners.astype(np.float32)
        labels = self._tag_labels
        return [Detection(labels.get(tid, f"tag{tid}"), centre_list[k], yaw_list[k], corners[k],
                          float(cv2.contourArea(quads[k])), pws[k], wys[k], tag_id=tid)
                for k, tid in enumerate(ids.tolist())]

    def _fitted_detections_many(self, outlines: list[tuple[str, np.ndarray, float]], lo: float, hi: float
                                ) -> list[Detection]:
        """:meth:`_fitted_detections` for every outline of a frame (int32, in the frame's pixels), the fits and
        the mapping back to the image done for all of them at once."""
        assert self.view is not None
        centres, yaws, counts = self.fitter.fit_many_squares(
            [c for _, c, _ in outlines], self.view, max_count=2 if self.config.split_touching else 1,
            compressed=True)
        kept = []  # (name, area per block, split) of every square kept
        rows: list[int] | None = None  # the squares kept, None while that is all of them
        first = 0
        for (name, _, area), count in zip(outlines, counts, strict=True):
            per_area = area / count
            if lo <= per_area <= hi:
                kept.extend([(name, per_area, count > 1)] * count)
                if rows is not None:
                    rows.extend(range(first, first + count))
            elif rows is None:
                rows = list(range(first))
            first += count
        if not kept:
            return []
        if rows is not None:
            centres, yaws = centres[rows], yaws[rows]
        n = len(kept)
        cs, sn = np.cos(yaws)[:, None], np.sin(yaws)[:, None]
        lx, ly = self._square_x, self._square_y
        # each square's centre and corners (square_corners: loc @ R(yaw)^T + centre), mapped in one call
        pts = np.empty((n, 5, 2))
        pts[:, 0] = centres
        pts[:, 1:, 0] = lx * cs - ly * sn + centres[:, :1]
        pts[:, 1:, 1] = lx * sn + ly * cs + centres[:, 1:]
        px = self.view.to_image(pts.reshape(-1, 2)).reshape(-1, 5, 2)
        d = px[:, 2] - px[:, 1]  # the square's local +x edge, in the image
        # normalize_yaw_deg on floats (a float's remainder is numpy's for a positive divisor)
        yaw_img = [(a + 45.0) % 90.0 - 45.0 for a in np.degrees(np.arctan2(d[:, 1], d[:, 0])).tolist()]
        world_yaw = np.degrees(yaws).tolist()
        p_world = np.empty((n, 3))
        p_world[:, :2] = centres
        p_world[:, 2] = self.view.height
        centre_px = px[:, 0].tolist()
        return [Detection(name, tuple(centre_px[k]), yaw_img[k], px[k, 1:], per_area, p_world[k], world_yaw[k],
                          split=split) for k, (name, per_area, split) in enumerate(kept)]

    def _fitted_detections(self, name: str, contour: np.ndarray, area: float, offset: tuple[int, int], lo: float,
                           hi: float) -> list[Detection]:
        """Top faces fitted to one outline (one block, or two whose outlines merged)."""
        assert self.view is not None
        pts = contour.reshape(-1, 2) + offset
        fit = self.fitter.fit(pts, self.view, max_count=2 if self.config.split_touching else 1)
        per_area = area / fit.count
        if not lo <= per_area <= hi:
            return []
        res = []
        for c, yaw in zip(fit.centers, fit.yaws, strict=True):
            sq = square_corners(c, yaw, self.config.block_size)
            px = self.view.to_image(np.vstack([c, sq]))
            d = px[2] - px[1]  # the square's local +x edge, in the image
            yaw_img = float(normalize_yaw_deg(np.degrees(np.arctan2(d[1], d[0]))))
            res.append(Detection(name, (float(px[0, 0]), float(px[0, 1])), yaw_img, px[1:], per_area,
                                 np.array([c[0], c[1], self.view.height]),
                                 float(np.degrees(yaw)), split=fit.count > 1))
        return res

    def _blob_detections(self, name: str, blob, offset: tuple[int, int], lo: float, hi: float) -> list[Detection]:
        """Without a camera model: the course's rectangles, a blob of two blocks' area halved."""
        ox, oy = offset
        blobs = [blob]
        if self.config.split_touching:
            blobs = split_by_size(blob, single_area_px=0.5 * (lo + hi))
        res = []
        for b in blobs:
            if lo <= b.area <= hi:
                res.append(Detection(name, (b.center[0] + ox, b.center[1] + oy), b.yaw_deg, b.corners + (ox, oy),
                                     b.area, split=len(blobs) > 1))
        return res


def _same_camera(a: TableMapping, b: TableMapping) -> bool:
    ca, cb = a.camera, b.camera
    if (ca.width, ca.height) != (cb.width, cb.height):
        return False
    # asked every frame, mostly of a new mapping of the same pose: the same bytes are the same numbers
    if _same_bytes(ca.K, cb.K) and _same_bytes(ca.D, cb.D) and _same_bytes(a.T_world_cam, b.T_world_cam):
        return True
    return np.array_equal(ca.K, cb.K) and np.array_equal(_d(ca.D), _d(cb.D)) and \
        np.array_equal(a.T_world_cam, b.T_world_cam)


def _same_bytes(x: np.ndarray, y: np.ndarray) -> bool:
    return x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()


def _d(D: np.ndarray) -> np.ndarray:
    """D padded to 5 coefficients: no distortion compares equal however it is written."""
    d = np.zeros(max(5, len(D)))
    d[: len(D)] = D
    return d

