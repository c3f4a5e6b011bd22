"""Perception: pure functions and small classes over numpy images (BGR uint8, OpenCV pixel convention).

- ``color_spaces``: ``convert(bgr, space)``, ``to_bgr``, ``panel(images, labels)``, ``color_space_panel(bgr)``
- ``color_detect``: the course's recognition: ``blur_to_lab``, ``color_mask``, ``blobs_in_mask``,
  ``detect_color(bgr, lab_range, min_area=2000)``, ``detect_colors(bgr, ranges)`` (one LAB conversion)
- ``blob``: ``Blob`` (centre, size, yaw in [-45, 45), corners, area, contour), ``blob_from_contour``
- ``apriltags``: ``TagDetector.detect(image, roi, tag_size, K, D) -> [TagDetection]``, ``tag_pose``
- ``roi``: ``work_area_roi(mapping) -> Roi`` (``mapping``: a geometry ``TableMapping``, the camera and its pose)
- ``top_face``: ``PlaneView(mapping, height)`` (pixels <-> a table-parallel plane, by the geometry's mapping),
  ``TopFaceFitter`` (top face of a cube, or two, from a blob's outline)
- ``touching``: ``split_by_size``, ``split_by_watershed`` (without a camera model)
- ``association``: ``reorder`` and ``IndexKeeper`` (the vendor's 20 px index rule)
- ``sorting_detector``: ``SortingDetector(lab, TableMapping(camera, T_world_cam)).detect(bgr) -> [Detection]``

Thresholds come from :mod:`armsight.config.lab_config`.
"""
