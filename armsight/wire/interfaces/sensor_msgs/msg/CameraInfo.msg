# A camera's calibration: the size it was calibrated at, distortion d, intrinsics k (3x3), rectification r
# (3x3) and projection p (3x4), all row-major.
std_msgs/Header header
uint32 height
uint32 width
string distortion_model
float64[] d
float64[9]  k
float64[9]  r
float64[12] p
uint32 binning_x
uint32 binning_y
RegionOfInterest roi
