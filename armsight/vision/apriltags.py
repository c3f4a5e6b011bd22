"""AprilTags (family tag36h11) with OpenCV's ArUco detector: id, corners, centre, and pose by solvePnP.

Corners are in OpenCV's pixel convention (origin at the centre of the top-left pixel) and in ArUco's order:
the tag's top-left, top-right, bottom-right, bottom-left as the tag is printed, i.e. clockwise on the screen
for a tag seen from its front. The pose's tag frame has its origin at the tag centre, x toward the printed
right edge, y toward the printed top edge, z out of the tag toward the viewer; ``T_cam_tag`` maps tag
coordinates to camera coordinates.

Speed: the detector is configured once (one adaptive-threshold window, sub-pixel corner refinement) and
:meth:`TagDetector.detect` takes an optional region of interest so that only the work area is searched. A
detector given the ids it looks for decodes candidates against those codes only (see :class:`TagDetector`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

TAG_FAMILY = "tag36h11"
SORTING_TAG_SIZE = 0.025  # m, the black square's edge the sorting app assumes


@dataclass(frozen=True)
class TagDetection:
    id: int
    corners: np.ndarray  # (4, 2) float64, px, ArUco order (see module docstring)
    center: tuple[float, float]  # px, intersection of the diagonals
    T_cam_tag: np.ndarray | None = None  # (4, 4) when a size and camera model were given
    reprojection_error_px: float | None = None

    @property
    def label(self) -> str:
        return f"tag{self.id}"

    @property
    def yaw_deg(self) -> float:
        """Angle of the tag's top edge (corner 0 -> 1) in the image, folded into [-45, 45) like a blob's."""
        from armsight.vision.blob import normalize_yaw_deg

        d = self.corners[1] - self.corners[0]
        return float(normalize_yaw_deg(np.degrees(np.arctan2(d[1], d[0]))))

    @property
    def distance(self) -> float | None:
        return None if self.T_cam_tag is None else float(np.linalg.norm(self.T_cam_tag[:3, 3]))


def diagonal_intersection(corners: np.ndarray) -> tuple[float, float]:
    """Where the quad's diagonals cross: the projection of the tag centre under perspective, exactly."""
    p0, p1, p2, p3 = (np.asarray(c, dtype=float) for c in corners)
    d1, d2 = p2 - p0, p3 - p1
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) < 1e-12:
        c = np.mean(corners, axis=0)
        return float(c[0]), float(c[1])
    t = ((p1[0] - p0[0]) * d2[1] - (p1[1] - p0[1]) * d2[0]) / den
    c = p0 + t * d1
    return float(c[0]), float(c[1])


def diagonal_intersections(corners: np.ndarray) -> np.ndarray:
    """:func:`diagonal_intersection` for quads (N, 4, 2) at once: (N, 2), the same arithmetic (on Python floats,
    quad by quad: a frame has a few tags, and a numpy call costs more than a quad's arithmetic)."""
    return np.array(diagonal_intersections_of(np.asarray(corners, dtype=float).tolist()), dtype=float).reshape(-1, 2)


def diagonal_intersections_of(quads: list) -> list[tuple[float, float]]:
    """:func:`diagonal_intersections` of quads given as nested lists of floats (``corners.tolist()``), as tuples."""
    out = []
    for (x0, y0), (x1, y1), (x2, y2), (x3, y3) in quads:
        d1x, d1y, d2x, d2y = x2 - x0, y2 - y0, x3 - x1, y3 - y1
        den = d1x * d2y - d1y * d2x
        if abs(den) < 1e-12:
            # the mean as numpy takes it: the four summed in order, then divided
            out.append(((((x0 + x1) + x2) + x3) / 4.0, (((y0 + y1) + y2) + y3) / 4.0))
            continue
        t = ((x1 - x0) * d2y - (y1 - y0) * d2x) / den
        out.append((x0 + t * d1x, y0 + t * d1y))
    return out


def tag_object_points(size: float) -> np.ndarray:
    """The four corners in the tag frame, in ArUco's corner order (what SOLVEPNP_IPPE_SQUARE expects)."""
    h = size / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def tag_pose(corners: np.ndarray, size: float, K: np.ndarray, D: np.ndarray | None = None
             ) -> tuple[np.ndarray, float]:
    """T_cam_tag (4x4) and the RMS reprojection error (px) of one tag by IPPE for squares."""
    D = np.zeros(5) if D is None else np.asarray(D, dtype=float)
    obj = tag_object_points(size)
    img = np.asarray(corners, dtype=np.float64).reshape(4, 1, 2)
    ok, rvec, tvec = cv2.solvePnP(obj, img, np.asarray(K, dtype=float), D, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        raise ValueError("solvePnP failed")
    R, _ = cv2.Rodrigues(rvec)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = tvec.ravel()
    proj, _ = cv2.projectPoints(obj, rvec, tvec, np.asarray(K, dtype=float), D)
    err = float(np.sqrt(np.mean(np.sum((proj.reshape(4, 2) - img.reshape(4, 2)) ** 2, axis=1))))
    return T, err


def default_parameters(fast: bool = True) -> cv2.aruco.DetectorParameters:
    p = cv2.aruco.DetectorParameters()
    p.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    p.cornerRefinementWinSize = 3
    p.cornerRefinementMaxIterations = 20
    p.cornerRefinementMinAccuracy = 0.01
    if fast:
        # One adaptive-threshold pass: the tags we look for are tens of pixels wide, so one window size that
        # spans a few code cells is enough (the default tries three).
        p.adaptiveThreshWinSizeMin = 13
        p.adaptiveThreshWinSizeMax = 13
        p.adaptiveThreshWinSizeStep = 10
        p.minMarkerPerimeterRate = 0.05
    return p


def wanted_codes(dictionary: cv2.aruco.Dictionary, ids: set[int]) -> tuple[cv2.aruco.Dictionary | None, list[int]]:
    """The family's dictionary cut down to ``ids`` (the valid ones, ascending) and those ids (the new
    dictionary's index -> tag id); None when no id is valid.

    Decoding against the wanted codes only finds exactly the wanted tags the whole family finds, with the same
    corners in the same order: a candidate is accepted for the first code within ``int(maxCorrectionBits *
    errorCorrectionRate)`` (3 for tag36h11) bit errors, any two codes (any rotations) are at least 11 apart, and an
    uncertain cell counts as an error against both values, so no candidate comes within 3 of two codes; the
    candidates, their grouping and their order are formed before decoding. What differs is only that a tag of
    another id is now rejected rather than accepted and then dropped by the id filter, which matters only for a
    quad that contains all four corners of such a tag (a tag printed inside a tag).
    """
    n = dictionary.bytesList.shape[0]
    keep = sorted({int(i) for i in ids if 0 <= int(i) < n})
    if not keep:
        return None, []
    return cv2.aruco.Dictionary(dictionary.bytesList[keep], dictionary.markerSize, dictionary.maxCorrectionBits), keep


class TagDetector:
    """A reusable detector for one family (tag36h11); ``detect`` returns every tag found, by id.

    With ``ids`` only those tags are reported, and candidates are decoded against those codes only
    (:func:`wanted_codes`: the same tags as decoding against the whole family and filtering; on the sorting
    frames, three tag ids, a fifth to a quarter of the detector's time less)."""

    def __init__(self, params: cv2.aruco.DetectorParameters | None = None, ids: set[int] | None = None) -> None:
        self.dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
        self.params = params or default_parameters()
        self.ids = ids
        self._id_of: list[int] | None = None  # the detector's index -> tag id (None: the index is the id)
        self._detector: cv2.aruco.ArucoDetector | None = None
        if ids is None:
            self._detector = cv2.aruco.ArucoDetector(self.dictionary, self.params)
        else:
            codes, self._id_of = wanted_codes(self.dictionary, ids)
            if codes is not None:
                self._detector = cv2.aruco.ArucoDetector(codes, self.params)

    def _markers(self, gray: np.ndarray) -> tuple[tuple, list[int]]:
        """detectMarkers' corners and the tag ids, in its order."""
        if self._detector is None:  # no valid id wanted
            return (), []
        corners, idx, _ = self._detector.detectMarkers(gray)
        if idx is None:
            return (), []
        found = idx.ravel().tolist()
        if self._id_of is not None:
            id_of = self._id_of
            found = [id_of[i] for i in found]
        return corners, found

    def detect_corners(self, gray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tags of a gray image as arrays, for a per-frame path that needs no objects: ids (N,) int and
        corners (N, 4, 2) float64 (ArUco order), in :meth:`detect`'s order (by id) and with its id filter."""
        corners, found = self._markers(gray)
        if not found:
            return np.empty(0, int), np.empty((0, 4, 2))
        keep = sorted(range(len(found)), key=found.__getitem__)
        return (np.array([found[k] for k in keep], dtype=int),
                np.array([corners[k] for k in keep], dtype=np.float64).reshape(-1, 4, 2))

    def detect(self, image: np.ndarray, roi: tuple[int, int, int, int] | None = None,
               tag_size: float | None = None, K: np.ndarray | None = None, D: np.ndarray | None = None
               ) -> list[TagDetection]:
        """Tags in ``image`` (BGR or gray). ``roi`` = (x, y, w, h) limits the search; corners stay in full-image
        pixels. With ``tag_size`` and ``K`` each detection carries its pose."""
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        ox = oy = 0
        if roi is not None:
            x, y, w, h = roi
            gray = gray[y:y + h, x:x + w]
            ox, oy = x, y
        corners, found = self._markers(gray)
        out: list[TagDetection] = []
        for c, tid in zip(corners, found, strict=True):
            pts = c.reshape(4, 2).astype(np.float64) + (ox, oy)
            T = err = None
            if tag_size is not None and K is not None:
                T, err = tag_pose(pts, tag_size, K, D)
            out.append(TagDetection(tid, pts, diagonal_intersection(pts), T, err))
        out.sort(key=lambda t: t.id)
        return out


def generate_tag(tag_id: int, side_px: int, border_cells: int = 1) -> np.ndarray:
    """A tag36h11 image (uint8, black square of ``side_px`` px) on a white margin of ``border_cells`` cells."""
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    img = cv2.aruco.generateImageMarker(d, tag_id, side_px)
    m = int(round(side_px / 8 * border_cells))
    return cv2.copyMakeBorder(img, m, m, m, m, cv2.BORDER_CONSTANT, value=255)
