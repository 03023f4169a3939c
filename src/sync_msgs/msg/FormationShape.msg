# The formation shape of mobile robots (book Ch.8) at one instant, latched on /formation: the
# planner publishes it every 0.1 s of sim time as /clock passes, from t = 0, so a morph is
# followed. Robot i's desired position is on the curve, at angle angles[i-1] of the shape's own
# parametrization (book (8.2), (8.33)).

# stamp = sim time of the sample; frame_id = the formation frame (e.g. "map").
std_msgs/Header header
# Shape kind of the planner's registry: superellipse, circumcircle, ellipse_arcs.
string kind
# The shape's parameters at this instant, by name (e.g. a, b, m for a superellipse; R for a
# circumcircle), lengths in m.
string[] parameter_names
float64[] parameter_values
# Centre of the shape in the formation frame (m).
float64 center_x
float64 center_y
# Per robot 1..n: its angle phi_i on the shape (rad).
float64[] angles
