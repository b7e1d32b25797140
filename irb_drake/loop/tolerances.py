"""When an end effector has reached its target, and when a target is at rest: the tolerances that the drop-in's
status (:mod:`irb_drake.loop.tracking_status`) and the law's descent toward a target at rest
(:mod:`irb_drake.loop.closed_loop`) share.  Plain numbers: the compiled engine reads them as it starts."""

#: An end effector within this distance of its target has reached it [m].
POSITION_TOLERANCE_M = 1e-3
#: ... and within this angle [rad] (the size of ``e_o`` of eq. 26, sin of the angle).
ORIENTATION_TOLERANCE_RAD = 1e-2
#: Time without progress, above the tolerance, after which the controller is stalled [s].
STALL_TIME_S = 0.5
#: A target at rest moves by less than one tolerance per :data:`STALL_TIME_S`: slower than this [m/s] ...
REST_SPEED_M_S = POSITION_TOLERANCE_M / STALL_TIME_S
#: ... and turns slower than this [rad/s].
REST_RATE_RAD_S = ORIENTATION_TOLERANCE_RAD / STALL_TIME_S
