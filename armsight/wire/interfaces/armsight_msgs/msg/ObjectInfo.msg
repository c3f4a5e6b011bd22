# One detected object (a colour block or an AprilTag), in the image and, once located, on the table.
string label          # "red", "green", "blue", "tag1", ...
string kind           # "color" or "tag"
float64 center_x      # px
float64 center_y      # px
float64 width         # px, the object's box
float64 height        # px
float64 angle         # degrees, the box's angle in the image
float64[] corners     # px, x0 y0 x1 y1 ...: the box's or the tag's corners
bool position_valid   # false until the object is located on the table
float64[3] position   # m, the object's centre in the world frame
bool yaw_valid
float64 yaw           # degrees, about the world z axis
int32 track_id        # the same object across frames; -1 before association
float64 score         # detector confidence, 0..1
