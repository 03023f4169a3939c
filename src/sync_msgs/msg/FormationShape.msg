# A formation shape for mobile agents (book Ch.8), latched. Agent i's desired position relative to
# the formation's reference point is (offset_x[i-1], offset_y[i-1]) in the formation frame, scaled
# by scale; the reference point's own path comes from the planner's DesiredState stream.

# stamp = sim time the shape takes effect; frame_id = the formation frame (e.g. "map").
std_msgs/Header header
# Offsets of agents 1..n in the formation frame (m).
float64[] offset_x
float64[] offset_y
# Uniform scale factor of the shape (dimensionless, > 0).
float64 scale
# Rotation of the shape about the reference point (rad, counter-clockwise).
float64 heading
