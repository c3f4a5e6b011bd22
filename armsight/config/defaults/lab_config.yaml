/**:
  ros__parameters:
    color_range_list:
      red:
        min: [9, 146, 146]
        max: [160, 187, 207]
      green:
        min: [72, 49, 128]
        max: [203, 113, 197]
      blue:
        min: [11, 115, 46]
        max: [172, 178, 117]
      black:
        min: [0, 30, 92]
        max: [86, 187, 196]
      white:
        min: [111, 100, 100]
        max: [255, 155, 155]
      yellow:
        min: [195, 110, 146]
        max: [255, 177, 184]
