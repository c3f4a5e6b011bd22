# The workcell catalogue: every block label the sorting scene knows, in one place.
# A colour block names the lab_config.yaml entry its detector thresholds; a tag block names its AprilTag.
# draw_bgr: annotation colour (OpenCV BGR); sim_rgb: the simulated block's material (MuJoCo rgb 0..1);
# place: where colour sorting sets the block down (x, y, z of its centre, metres, world frame; blocks of
# one label stack up); scene_count: how many of it the default sorting scene spawns.
# Adding a colour: one range in lab_config.yaml plus one entry here (both may live in --config-dir).
block_size: 0.03  # edge of every cube, metres
labels:
  red:
    kind: color
    lab: red
    draw_bgr: [0, 0, 255]
    sim_rgb: [0.616, 0.204, 0.090]
    place: [0.064, 0.23, 0.015]
    scene_count: 2
  green:
    kind: color
    lab: green
    draw_bgr: [0, 200, 0]
    sim_rgb: [0.169, 0.576, 0.259]
    place: [-0.006, 0.23, 0.015]
    scene_count: 2
  blue:
    kind: color
    lab: blue
    draw_bgr: [255, 0, 0]
    sim_rgb: [0.208, 0.306, 0.624]
    place: [-0.076, 0.23, 0.015]
    scene_count: 2
  tag1:
    kind: tag
    tag_family: tag36h11
    tag_id: 1
    draw_bgr: [255, 0, 255]
    sim_rgb: [0.93, 0.93, 0.93]
    place: [-0.076, 0.16, 0.015]
    scene_count: 1
  tag2:
    kind: tag
    tag_family: tag36h11
    tag_id: 2
    draw_bgr: [255, 0, 255]
    sim_rgb: [0.93, 0.93, 0.93]
    place: [-0.006, 0.16, 0.015]
    scene_count: 1
  tag3:
    kind: tag
    tag_family: tag36h11
    tag_id: 3
    draw_bgr: [255, 0, 255]
    sim_rgb: [0.93, 0.93, 0.93]
    place: [0.064, 0.16, 0.015]
    scene_count: 1
