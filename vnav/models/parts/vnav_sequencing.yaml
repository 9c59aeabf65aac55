# What both sequencing automata (vnav_convex.yaml, vnav_dynamical.yaml) share over vnav_base.yaml: the
# discrete variables of tracking, avoidance and the hold, the sensing signals, and the terminal modes.
# Not a model by itself: each model adds its control modes and transitions.
extends: vnav_base.yaml   # the states and the parameters with their defaults
discrete:
  side: 0.0          # epsilon of the avoidance motion
  pan_armed: false   # the pan has been on the avoidance side since the avoidance began (its end may fire)
  c_l: 0.0           # l - v_r t - c_l is the first component of e_coll (eq 10)
  u: [0.0, 0.0, 0.0] # control held by the zero-order hold
  coll_track: NONE   # the obstacle collision avoidance follows: an index, or NONE (the nearest)
  sonar_n: NONE      # the sonar sensor d_coll and theta_det come from, or NONE (exact geometry)
  sonar_k: 0         # the firing of the sonar ring in effect (t / sonar_period; which noise row)
  occ_chosen: false  # the danger to avoid has been chosen (Remark 1): occ_track holds it
  occ_track: -1      # danger avoided once chosen: obstacle index, or -1/-2 an image side
signals:
  snap: "vnav.model:snapshot"              # every quantity of the paper at this state
  d_occ_px: "vnav.model:d_occ_px"
  d_bord_px: "vnav.model:d_bord_px"
  d_coll: "vnav.model:d_coll"
  feature_error_px: "vnav.model:feature_error_px"
  clearance: "vnav.model:clearance"        # to the nearest obstacle, from the body (the sonars): 0 is contact
  coll_switch: "vnav.model:coll_switch"    # > 0: another obstacle is nearer than the tracked one by retarget_m
  sonar_best: "vnav.model:sonar_best"      # the sensor with the smallest reading
  sonar_switch: "vnav.model:sonar_switch"  # > 0: another sensor reads less than the tracked one by sonar_margin_m
  sonar_fired: "vnav.model:sonar_fired"    # the sensor tracked after the firing at this tick
  sonar_tick: "vnav.model:sonar_tick"      # number of the firing at this tick
  occ_best: "vnav.model:occ_best"          # nearest danger to the features (Remark 1)
  occ_switch: "vnav.model:occ_switch"      # > 0: another danger is nearer by retarget_px
  nearest_obstacle: "vnav.model:nearest_obstacle"
  occluded: "vnav.model:occluded"
  side_now: "vnav.model:side_now"
  c_l_now: "vnav.model:c_l_now"
modes:   # where a mission ends; the robot stops
  arrived: {flow: {}, outputs: {qdot: "[0.0, 0.0, 0.0]"}, terminal: true}
  occlusion_stop: {flow: {}, outputs: {qdot: "[0.0, 0.0, 0.0]"}, terminal: true}   # Remark 1: unavoidable occlusion
  collided: {flow: {}, outputs: {qdot: "[0.0, 0.0, 0.0]"}, terminal: true}
