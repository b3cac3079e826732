"""Shapes, sensor layout, timing and key names shared by every backend, the model and the tests.

Each constant here is defined once and imported everywhere (env specs, model constructors, tests).
"""

from __future__ import annotations

# --- Sensors (paper §IV) -------------------------------------------------------------------------
#: Range finders: distance to the track edge at 10-degree intervals covering the front of the car,
#: from -90 (right of the car) to +90 degrees (left), i.e. 19 beams, SCR's default layout.
TRACK_SENSOR_ANGLES_DEG: tuple[float, ...] = tuple(float(a) for a in range(-90, 91, 10))
NUM_TRACK_SENSORS = len(TRACK_SENSOR_ANGLES_DEG)
#: Beam range of the range finders (SCR's 200 m).
TRACK_SENSOR_RANGE_M = 200.0
#: Value of every range finder while the car is off the track (paper §IV).
TRACK_OFF_VALUE = -1.0

#: o^C: longitudinal speed (m/s) followed by the rotational speed of the 4 wheels (rad/s), in the
#: order front-right, front-left, rear-right, rear-left (SCR's wheelSpinVel order).
CAR_DIM = 5

#: o^RGB: 64x64 RGB images looking forward from the car, stored uint8 channels-first.
IMAGE_SIZE = 64
IMAGE_CHANNELS = 3
#: The auto-encoder reconstructs a down-sampled image (appendix: 32x32x3).
RECON_IMAGE_SIZE = 32

# --- Timing --------------------------------------------------------------------------------------
#: TORCS calls a robot every 0.02 s of simulated time; the stand-in uses the same base period.
ROBOT_PERIOD_S = 0.02
#: One env step = ROBOT_PERIOD_S * frame_skip. With 5 an env step is 0.1 s (10 Hz control): a lap of
#: a 2-3 km circuit at 20-30 m/s takes roughly 700-1500 steps, so the paper's evaluation window of
#: 2000 steps covers about one to two laps and an evaluation every 10^4 steps sees a handful of
#: training episodes in between. Both backends give frame_skip this meaning.
DEFAULT_FRAME_SKIP = 5

# --- Ground truth (not an observation) -----------------------------------------------------------
#: Lookahead distances (m along the centre line) at which ("state", "curvature_ahead") is reported.
CURVATURE_LOOKAHEAD_M: tuple[float, ...] = (0.0, 50.0, 100.0)

# --- TensorDict keys -----------------------------------------------------------------------------
PIXELS_KEY = "pixels"
TRACK_KEY = "track"
CAR_KEY = "car"
#: Observation keys, one per modality, in the order the model lists its encoders.
OBSERVATION_KEYS: tuple[str, ...] = (PIXELS_KEY, TRACK_KEY, CAR_KEY)
#: Ground-truth namespace, for tests and representation probes only; never fed to the agent.
STATE_KEY = "state"
TRACK_POS_KEY = (STATE_KEY, "track_pos")  # d_c: 0 on the centre line, +-1 at the edges
ANGLE_KEY = (STATE_KEY, "angle")  # alpha (rad): car heading minus track-axis heading
SPEED_KEY = (STATE_KEY, "speed_mps")  # longitudinal speed, the v of eq. (12)
DISTANCE_KEY = (STATE_KEY, "distance_m")  # distance along the centre line from the start line
CURVATURE_KEY = (STATE_KEY, "curvature_ahead")  # 1/m, positive for left turns, at each lookahead
EMBEDDING_KEY = "embedding"
