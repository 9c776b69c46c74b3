"""A closed-loop pronk on the robot's own sensors (the thesis's future work, §4.8 and ch. 6).

It runs the Table 7 pronk's machine (:mod:`rhex.control.pronk`, Fig. 39) and wraps it in feedback
that reads only what the robot's computer has: encoders, the measured bus voltage, its own duties,
Eq. 10's current estimate with the touchdown detectors, and the VG941-3D gyro (§3.5, with its
latency; its runs fit it as :meth:`ClosedLoopPronk.reads` says, :func:`rhex.simulation.fitted_sensors`). Each gain
below comes with the measurement that chose it, made when it was chosen; the README gives the figures of the
controller as it is.

Estimates (per robot, compiled over the batch):

* the gyro's rates: its readings through §3.5's gyro interface (the decoupling matrix, then each axis's
  error polynomial subtracted), with the calibration of the robot's own unit on the rotary stage (§3.6;
  :func:`rhex.estimation.calibration_file.robot_calibration`, or ``gyro_calibration=``). Uncorrected, the
  VG941-3D's 10 % FS nonlinearity (Table 4) rectified the pronk's pitch rates into a pitch drift of 15-17 deg
  over 30 s (2 seeds, 0.8 m/s); corrected, the estimate stayed within 2.5 deg of the truth;
* gyro bias: the mean rate over the second half of the standing before the gait starts (§3.3's average at
  rest; the standing at least ``MIN_REST``). Its first half brings the legs and the body from wherever they
  were to the stand: from the trials' random starts (up to 0.9 deg of pitch, :mod:`rhex.experiments.speed_trials`)
  the body turns level within 0.3 s, and that turn, averaged over the whole standing, biased the rate by
  some 0.6 deg/s, 15-23 deg of pitch over 30 s (3 trial starts, measured);
* pitch p (+ nose down) and pitch rate q: the bias-free y rate, integrated from the level stand
  (to second order the quaternion's pitch, :mod:`rhex.control.pitch_pronk`), and, with ``pitch_fusion_time``
  tau, corrected toward gravity by the accelerometer (§3.8's "fusion of attitude estimation data with
  accelerometer data"). Its specific force, turned level by p, is averaged over ``FUSION_AVERAGE`` (a
  first-order filter over two strides): over whole strides the body's mean acceleration is nil in a steady
  gait, so the average is gravity, and its tilt from the vertical, atan2(f_x, f_z), is p's error. Each period
  p moves by that tilt over tau; the error then decays as a second-order loop of damping
  0.5 sqrt(tau / FUSION_AVERAGE), critically damped at tau = 2 s. A mean acceleration a tilts the vertical by
  a / g, so the correction waits while the speed estimate changes by more than ``FUSION_ACCELERATION`` over a
  stride (at the front liftoffs; the start's 0.25 -> 1 m/s in some four strides tilted it 4-5 deg). Summed
  stride by stride instead (front liftoff to front liftoff), the strides' own scatter of speed moved the
  estimate by 2-3 deg. Off by default (none), so that the gyro's estimate alone is the one measured below.
  With ``pitch_leak_time`` tau_L (alone or beside the fusion), the estimate leaks toward level, p' = q - p / tau_L:
  an error decays as e^(-t / tau_L), so the gyro's integral, which the stride map carries with a multiplier of 1
  (:mod:`rhex.experiments.stability`), carries e^(-T / tau_L) over a stride T. It gives up the stride's mean pitch
  (on a slope, the slope), which the speed estimate barely reads: an offset d moves
  sin(theta_lo + d) - sin(theta_td + d) by d (cos theta_lo - cos theta_td), some 4 % of it per radian with the
  legs 15-20 deg either side of the vertical. It also shrinks the stance's own pitch change, which the estimate
  does read: with tau_L = 0.3 s the rows' calibrations, measured without the leak, read some 3 % low. Off by
  default too;
  yaw rate, the z rate;
  heading (under a commanded yaw rate): the yaw of the attitude quaternion integrated from the three
  bias-free rates (§3.6's method, each period's rotation exact), since the body's z rate is not the
  heading's rate once the body rolls and pitches (on the 3D model its integral misses a 6 s turn by a
  tenth or more);
* forward speed, from the stance kinematics of the front group (ch. 6's "virtual sensor"): its
  legs are at rest length at touchdown and at liftoff, so the hip moved
  L (sin(theta_lo + p_lo) - sin(theta_td + p_td)) over the stance (L: Table 9's leg length, theta
  the mean encoder angle of the group), divided by the stance's time; low-passed over strides;
* the front group's flight time: from its liftoff (its sweep's end) to its detected touchdown.

Feedback, each once per stride, computed at the front group's liftoff; the front group takes it at
once (its next stance), the back group at its own next liftoff, so that no stance changes midway:

* speed toward ``speed`` (m/s), in two parts:

  - the speed schedule (feedforward; ``SPEED_SCHEDULE``, ``speed_schedule``): the gait for the command, up to
    Table 7's 1 m/s each value linear in the speed between the schedule's rows, above it the fast row (below). On
    Table 7's t_swp and alpha, the speed a gait pronks at follows phase I's protraction speed theta_dot_1, if
    theta_dot_2 falls with it. A screen of 281 such gaits (theta_dot_1 0.3-1.45 of Table 7's, theta_dot_2 0.1-2.2 of
    its, theta_td -9 to +5 deg off its; 4 runs of 15 s each on linoleum, this closed loop with its speed law off)
    found the 66 that pronked at 0.97 +- 0.06 m/s per unit of theta_dot_1's scale; at 0.3-0.5 of Table 7's
    theta_dot_1 with theta_dot_2 at 0.3-0.7 of its and theta_td 0-4 deg steeper, 45 of 60 gaits ran 4 of 4, at
    0.28-0.50 m/s, while of the 8 below 0.8 of theta_dot_1 with theta_dot_2 kept near Table 7's (0.9-1.2) one
    pronked. Each row is one of the screen's gaits that ran 11-12 of 12 runs of 30 s on linoleum under this closed
    loop with its speed law off, at the row's speed; its calibration (below) is the one with which the law holds
    that speed (3 runs of 20 s, to 1 %; measured again under the pitch-rate gain, below, which made the rows with
    it pronk 2.4-5.2 % faster than their old calibrations said). Two rows at 0.75 and 0.80 m/s were dropped: with
    them, 2 of 10 runs commanded 0.8 stubbed after 8 hops; without, the gaits between 0.63 and 0.95 m/s are
    interpolated. The last row is Table 7's: the default 1 m/s command runs it. Above it, the fast row. Table 7's
    gait, its theta_dot_1 raised,
    stubs from about 1.05 m/s (its hops outgrow the retraction), and no faster gait of its kind was found (a screen
    of 69 with t_swp 0.6-0.95 of its, alpha 0.3-0.65 and theta_dot_1 up to 1.4 times: none faster than 1.12 m/s ran
    4 of 4); the optimiser's efficient gait, with its own servo gains, sweeps in 88-98 ms against Table 7's 130 and
    pronks at 1.27 m/s. Every command above 1 m/s runs it (``FAST_FRONT``, ``FAST_BACK``, and ``FAST_GAINS``'s
    stance and flight gains unless others than the defaults are given), its back group trimmed +1 deg
    (``FAST_BACK_TRIM``: of 8 runs of 30 s under the law off, 8 pronk without a stub, against 6 at 0 deg, 5 at -1
    and at +2, 1 at -2; at 1.2 m/s under the law, 19, 19 and 18 of 25 at 0, +1 and +2 deg), its theta_dot_1 scale
    held to 0.85-1.0 (``FAST_SCALE_RANGE``: commanded 1.3 m/s with the scale allowed to 1.15, 3 runs of 20 s stubbed
    16 times; held to 1.0, none) and its calibration 1.32, measured as the rows' (at 1.05-1.3 m/s every 0.05, the
    law then holds each command within 3.1 %);
  - a PI law on theta_dot_1 of both groups (the scheduled value times a scale). The raw kinematic estimate reads low
    (the sweep's end is not the liftoff, the detected touchdown comes late), by a ratio that depends on the gait
    (1.33-1.62 over the schedule's rows; ``SPEED_CALIBRATION``, Table 7's), and the filtered estimate still scatters
    by some 15 % a stride, so the law is mostly integral: ``speed_ki`` = 0.05 per m/s per stride and ``speed_kp`` =
    0.2 per m/s, a twentieth and a fifth of the deadbeat gain 1 / (1.1 m/s) (theta_dot_1 at 0.9 and 1.1 of Table 7's
    moves the mean speed by -0.11 and +0.09 m/s on the model). The scale is held to ``SCALE_RANGE`` (on the fast row
    to its own): about Table 7, at 0.8 and below (theta_dot_2 kept) the stance no longer returns the hop's energy
    (no flights), at 1.2 the hops outgrow the retraction and toes stub; so without the schedule the speeds it can
    hold are about 0.85-0.95 m/s, and with it 0.4-1.3;
* heading (3D), only when a yaw rate is commanded: the commanded heading advances at ``yaw_rate``
  (rad/s, + to the left) until it has turned ``turn_angle`` (None: without end); the steer, by where
  the legs land, offsets every set-point of the left legs by ``heading_gain`` times the heading error
  (within ``MAX_STEER``) and of the right legs by as much the other way, in every pronking phase. +1 deg (left
  toes 1 deg further back, right ones further ahead) yaws the 3D model left by 1.9-2.9 deg/s, -1 deg
  right by 2.0-3.5 deg/s, over 4 seeds with no stub, about G = 2.6 deg/s per deg; 2 deg yaws 1.6-4.6
  deg/s and stubs (measured on the open loop; the pronk's own sweep scaling, ``set_turn``, yawed -4 to
  +4.5 deg/s either way at +-0.4). ``heading_gain`` = 0.8 rad per rad is half the deadbeat gain
  1 / (G T) at the 0.25 s stride T (of the offsets alone; with the back pair's sweeps below the closed loop's
  saturated steer gives G = 2.9-3.4 deg/s per deg, and 0.8 is about 0.6 of its deadbeat gain).
  The steer also sweeps the back pair apart: at each of its liftoffs the rear legs' next stance sweeps are scaled
  by 1 -+ ``back_sweep_steer`` times the offset over ``MAX_STEER`` (the left leg sweeping less to yaw left). The
  pronk's heading turns while the back pair stands alone: under a saturated steer (3D, 1 m/s, 3 seeds, 11 s) the
  phases with the front four down alone or all six down turned it 0-0.1 and 0.5-2.9 deg, the back pair's own
  stances (15-16 % of the time) 7.5-13 deg, and the flights, carrying that yaw rate, 7.8-13 deg; the toes slip
  under 0.05 mm sideways a stance. Four toes on two lines across the body (the front and middle pairs) pin the
  heading; two on one line let the body turn about their midpoint, its hips moving fore and aft, as the rear legs'
  sweeps can drive them. Scaling the left one's by 1 + u and the right one's by 1 - u on the open loop yawed the
  3D model -20 deg/s per unit of u (+ yaws right; |u| = 0.2: 3.7-4.7 deg/s either way, 2 seeds, no stub; 0.3:
  6.6-7.8 deg/s, 7-12 stubs in 9 s). On Table 7's gait ``BACK_SWEEP`` = 0.05 is the best of a screen of the 90 deg
  turn at 20 deg/s (25 runs of 30 s each): 0, 0.05, 0.075, 0.1, 0.15 and 0.2 pronk 0, 12, 6, 7, 4 and 4 of them to
  the end within 10 deg of the turn (with 0, every run ends turned only 41-66 deg); more sweep stubs more toes. With
  it a saturated steer yaws 2.9-3.4 deg/s (6 seeds), against 1.7-2.1. The speed schedule's rows carry their own
  (``back_sweep_steer`` none: the schedule's, linear between rows; the fast row and a given gait take 0.05): 0 on the
  0.49 m/s row, whose gait the sweep slows (a saturated steer 3.0 deg/s with it off, 2.6 at 0.05, 2.4 at 0.2; 2
  seeds), 0.05 on the others, whose turn it speeds (at 0.4, 0.63 and 0.8 m/s: 2.7 -> 2.8, 1.5 -> 2.0 and
  1.4 -> 2.2 deg/s).

Trim: the back group lands at the gait's touchdown angle plus ``back_touchdown_offset`` (none: ``BACK_TRIM``, on the
fast row its own, above). ``BACK_TRIM`` is -1 deg, steeper, 14 deg for Table 7's 15, chosen by measurement about
Table 7 (the README's closed-loop section): with it the apex pitch scatters less and linoleum, pushes and slopes
stub less; 13 deg does as well, at 17 deg every run stubs.

A slippery floor, sensed at the launch's landing: on linoleum the touchdown detectors fire 192-194 ms after the
launch's liftoff (carpet 173-175 ms), while on tile they never fire and the flight times out at ``flight_timeout``
(300-301 ms; 4 and 16 starts). A launch whose landing goes unseen so marks the floor slippery
(:attr:`ClosedLoopPronk.slippery_floor`), and from the ``SLIP_AFTER``-th front landing on (the sixth: past the start's
one-phase pronk, some 1.3 s) the back group's trim gains ``slip_trim`` (-4 deg: 5 deg steeper than Table 7 on its
gait) and every stance leg takes ``SLIP_PITCH_RATE_GAIN`` (0.03) of the pitch rate. Those are the trim and the gain
that held tile best in a screen with the trim on every floor (tile and linoleum, 16 runs of 30 s at seeds 0-2: 35 and
41 of 48; at seed 0 the gait's own trim pronks 0 and 16 of 16; the README's "Friction is what binds on tile"). On
tile, applied from the launch's own landing they pronk 27 of those 48 runs; from the fourth, sixth and eighth landing
35, 42 and 33 (measured with a prototype of this law). On a floor whose launch lands seen, it never acts. It senses
tile, not friction: on linoleum's preset at mu 0.5 or 0.65-1.0 every launch lands seen (README). Off under Table 7's
start, which has no launch.

A grippy floor, sensed at the launch's landing too: the launch lands sooner the more its toes grip. On linoleum's
preset (mu 0.7) the detectors fire 192-194 ms after its liftoff (192-196 over the 0.4-1.2 m/s commands), at mu
0.75-1.0 at 158-181 ms, on carpet (mu 0.9, a springy pile) at 173-175 ms (173-181 over the commands); every other
robustness case's launch lands at 189-196 ms (8 starts each, the commands, 3D, 1 cm rough ground), but tile's and the
radial legs' (300 and 231-301 ms). A launch that lands before ``GRIPPY_LANDING`` (185 ms: carpet's latest 181, rough
ground's earliest 189) marks the floor grippy (:attr:`ClosedLoopPronk.grippy_floor`), where the 1 m/s gait holds few
runs (carpet none of 25, mu 0.75 and 0.8 3 and 2), and at once, at that landing, the closed loop takes the speed
schedule's gait, calibration and gains for ``grippy_speed`` (0.5 m/s: between its 0.49 and 0.63 m/s rows) and holds
that speed: it slows down rather than stub. That gait holds carpet 25 of 25 (README). Taken at the sixth landing
instead, it held 11 of 16 runs on carpet, the others stubbing in their first five hops or so, before it came (a
prototype of this law; at the launch's landing 16 of 16). On under the speed schedule with the launch start and the
touchdown detectors the times were measured with (their defaults), when the command is faster than ``grippy_speed``.

Pitch: every period each leg in stance adds ``pitch_rate_gain`` k times the gyro's pitch-rate estimate q (+ nose
down) to its duty (none: the speed schedule's, ``PITCH_RATE_GAIN`` on its rows but the 0.49 m/s one, 0 there and on
the fast row). A stance hip's push turns the body against it: a duty of 1 drives a hip with Table 9's stall torque,
6.3 N m at 24 V, at any hip speed (Eq. 9: the current is affine in the duty), and its reaction pitches the body nose
up (measured on the standing robot: 72 % of the hips' reaction over the body's pitch inertia, 0.171 kg m^2, Table 9,
the legs and the toes' forces taking the rest). With 3.1 of the six hips in stance on average (0.51-0.53 of the time
each, 4 runs at 1 m/s), k = 0.025 turns the body against its pitch rate at some 0.72 x 3.1 x 6.3 x k / 0.171 = 2 per
second, a time constant of two hops. What it does is not a damping of the steady gait: its pitch rate's RMS rises
(1.8-1.9 against 1.5-1.7 rad/s, 4 runs at 1 m/s). It shortens the start instead. From the launch the gait first
pronks in one phase at 0.9 m/s, pitch -1 to -2 deg, and then, 1-2 s on, turns into Table 7's steady gait, two
flights a stride, the pitch swinging 0 to -6 deg; most of the closed loop's failures at 1 m/s are toe stubs in that
turn, at 50-70 ms flights (11 of 13 failures in 100 runs on linoleum, 3.3-5.1 s into the run). The gain makes the
turn sooner: on linoleum 99 of 100 runs succeed, against 87. Over every robustness case (25 runs of 30 s at 1 m/s),
the twelve cases the closed loop ever succeeds on gave 211 successes with k = 0, 252 at 0.02, 252 at 0.025 and 254
at 0.03; the other sign stubs (-0.02: 13 of 25 on linoleum), and 0.1 saturates the stance duties (0 of 25). On the
0.49 m/s row it trades the 90 deg turn (25 -> 18 of 25: the turn slows) for the uphill slope (0 -> 7) at an equal
sum (178 against 176), so it is off there; on the fast row it costs runs (50 at 1.2 m/s: 32 against 39 succeed) and
efficiency (epsilon 1.41 against 1.36).

Start: the launch (``launch_angle``; the pronk's ``launch``). Table 7's first hop is a stance swept from the
crouch at the touchdown angles, from rest: it leaves at about 0.3 m/s upward, against the gait's 0.6-0.8, too
low for the retraction to pass the toes under the hips, and they stub. The launch crouches instead, over
``launch_crouch_time``, with the front toes ``launch_angle`` ahead of the hips and the back toes as far behind
(the body some L (1 - cos 38 deg) = 3 cm lower), then swings every leg at once to its touchdown angle, the back
legs through the vertical. That lifts the hips on the legs, and the body leaves at about 0.55-0.6 m/s upward
and 0.25 m/s forward, already at the touchdown angles. The legs' detectors are blanked for the push, as for a
retraction, and the first landing starts the gait. 38 deg and 0.8 s are the middle of what the sagittal model
starts cleanly from (no stub, the steady gait from the first landing): 38 deg at 0.6-1.0 s, 36 deg at 0.7-1.0 s;
deeper crouches stub later in the start-up (README).

Safety, each period:

* a flight that outlasts ``flight_timeout`` is ended as a touchdown: on low-friction ground the
  legs can land so softly that the detector never fires and the open-loop machine waits in flight
  for ever, standing (measured on tile).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from rhex.control.interface import Sensors
from rhex.control.legs import SIDE_SIGN
from rhex.control.pd import servo_duty
from rhex.control.pronk import (CROUCH, FLIGHT, GAINS, STANCE_1, STANCE_2, TABLE7_BACK, TABLE7_FRONT, GaitParams,
                                PronkController, ServoGains, _machines, _sense, batch_readings)
from rhex.control.schedule import START_TIME
from rhex.control.touchdown import TouchdownSettings
from rhex.errors import InputError
from rhex.estimation.calibration_file import GyroCalibration, robot_calibration
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting

SCALE_RANGE = (0.85, 1.15)        # of the scheduled theta_dot_1: where Table 7 still hops and clears (module docstring)
SPEED_CALIBRATION = 1.49          # true stride speed / the stance kinematics' raw estimate (measured about Table 7)
BACK_TRIM = math.radians(-1.0)    # rad: the back group's touchdown angle trim on Table 7's gaits (module docstring)
MAX_STEER = math.radians(1.0)     # rad: the steer's largest left/right set-point offset; 2 deg stubs (docstring)
BACK_SWEEP = 0.05                 # the steer's back-pair sweep at MAX_STEER, on Table 7's gait (module docstring)
PITCH_RATE_GAIN = 0.025           # s/rad: stance duty per rad/s of pitch rate on Table 7's gait (module docstring)
MIN_REST = 0.1                    # s: the shortest standing (chosen: its second half, the bias, 50 readings; §3.3: 1 s)
FUSION_AVERAGE = 0.5              # s: the accelerometer's level specific force averaged over two strides (docstring)
FUSION_ACCELERATION = 0.2         # m/s^2: while the speed estimate changes faster, no fusion (a / g: 1.2 deg)
SLIP_AFTER = 6                    # front landings from the launch's to the slippery floor's trim (module docstring)
SLIP_PITCH_RATE_GAIN = 0.03       # s/rad: the pitch-rate gain on a slippery floor (module docstring)
GRIPPY_LANDING = 0.185            # s: a launch landing sooner marks a grippy floor (module docstring: 181-189 ms apart)
FUSION_ACCELEROMETER = "mems-10g"  # the accelerometer it fuses: ±10 g, the pronk's 2.9 g peaks unclipped

# The speed schedule (module docstring): Table 7's gait with both groups' touchdown angles offset and their
# protraction speeds scaled (t_swp and alpha Table 7's), each row an open-loop gait found by a screen and the speed
# it pronks at under this closed loop with its speed law off (sagittal, linoleum), with the calibration of its
# speed estimate there (both measured, module docstring). Table 7 last, holding the speeds above.
SPEED_SCHEDULE = (
    # speed m/s, theta_td offset deg, theta_dot_1 x, theta_dot_2 x, calibration, back sweep steer, pitch rate gain
    # s/rad (module docstring)
    (0.40, -0.17, 0.404, 0.512, 1.33, BACK_SWEEP, PITCH_RATE_GAIN),
    (0.49, -0.05, 0.492, 0.551, 1.36, 0.0, 0.0),
    (0.63, -0.63, 0.662, 0.522, 1.62, BACK_SWEEP, PITCH_RATE_GAIN),
    (0.95, 0.47, 0.968, 0.758, 1.60, BACK_SWEEP, PITCH_RATE_GAIN),
    (1.00, 0.0, 1.0, 1.0, SPEED_CALIBRATION, BACK_SWEEP, PITCH_RATE_GAIN),      # Table 7
)

# Above Table 7's row, the fast row (module docstring): the most efficient gait the optimiser found (README,
# "Optimisation"; examples/gaits/efficient.toml, the same values) with its own servo gains; under this closed loop,
# its speed law off and its back group trimmed FAST_BACK_TRIM, it pronks at 1.27 m/s (measured).
FAST_FRONT = GaitParams(touchdown_angle=0.2998919119206097, speed_1=10.885879631098948, speed_2=3.1319349018613325,
                        split=0.49634049460600366, sweep_time=0.08828849484819049)
FAST_BACK = GaitParams(touchdown_angle=0.25208384511745763, speed_1=12.615467656321993, speed_2=3.7129437850979428,
                       split=0.41657651482839564, sweep_time=0.09849227253396213)
FAST_GAINS = ServoGains(stance_kp=5.888083625642068, stance_kd=0.02494289925553686, flight_kp=3.847516029702695,
                        flight_kd=0.06939591068088814)
PHASE_GAINS = ("stance_kp", "stance_kd", "flight_kp", "flight_kd")   # the servo gains a row of its own brings
FAST_BACK_TRIM = math.radians(1.0)  # rad: with it 8 of 8 runs of 30 s pronk without a stub, at -1 deg 5 (measured)
FAST_SCALE_RANGE = (0.85, 1.0)      # of its theta_dot_1: above its own, its retraction stubs (module docstring)
FAST_CALIBRATION = 1.32             # of its speed estimate, measured as the schedule's rows' (module docstring)
FAST_PITCH_RATE_GAIN = 0.0          # s/rad: on the fast row it costs runs, 32 of 50 against 39 (module docstring)


@dataclass(frozen=True)
class ScheduledGait:
    """What the speed schedule runs for a command: both groups' gaits, the stance and flight servo gains (None: the
    controller's), the back group's touchdown angle trim (rad), the speed law's theta_dot_1 scale range and the
    calibration of the speed estimate, and the steer's back-pair sweep."""

    front: GaitParams
    back: GaitParams
    calibration: float
    gains: ServoGains | None = None
    back_trim: float = BACK_TRIM
    scale_range: tuple[float, float] = SCALE_RANGE
    back_sweep: float = BACK_SWEEP
    pitch_rate_gain: float = PITCH_RATE_GAIN


def scheduled_gait(speed: float) -> ScheduledGait:
    """The speed schedule's gait for a commanded ``speed`` (m/s): up to Table 7's row, the rows' gaits and
    calibrations, each value linear in the speed between the two rows about it (held below the first), with the
    controller's servo gains and ``BACK_TRIM``; above it, the fast row."""
    if speed > SPEED_SCHEDULE[-1][0]:
        return ScheduledGait(FAST_FRONT, FAST_BACK, FAST_CALIBRATION, FAST_GAINS, FAST_BACK_TRIM, FAST_SCALE_RANGE,
                             pitch_rate_gain=FAST_PITCH_RATE_GAIN)
    speeds = [row[0] for row in SPEED_SCHEDULE]
    offset, s1, s2, calibration, sweep, pitch = (float(np.interp(speed, speeds, [row[k] for row in SPEED_SCHEDULE]))
                                                 for k in range(1, 7))

    def scaled(g: GaitParams) -> GaitParams:
        return g.with_changes({"touchdown_angle": g.touchdown_angle + math.radians(offset), "speed_1": g.speed_1 * s1,
                               "speed_2": g.speed_2 * s2})
    return ScheduledGait(scaled(TABLE7_FRONT), scaled(TABLE7_BACK), calibration, back_sweep=sweep,
                         pitch_rate_gain=pitch)


@dataclass(frozen=True)
class ClosedLoopSettings(Settings):
    """The closed loop's commands and gains (module docstring: where each comes from)."""

    speed: float = setting(1.0, "m/s", "commanded forward speed", low=0.0, high=2.0)
    yaw_rate: float = setting(0.0, "rad/s", "commanded yaw rate, + to the left (3D model)", edge="deg/s",
                              low=-math.radians(90), low_open=False, high=math.radians(90))
    turn_angle: float | None = setting(None, "rad", "turn by this much at the commanded yaw rate, then go straight "
                                       "(the heading: the yaw of the gyro's integrated attitude)", edge="deg", optional=True,
                                       low=-math.pi, high=math.pi)
    speed_kp: float = setting(0.2, "s/m", "speed gain on theta_dot_1's scale (module docstring)", low=0.0,
                              low_open=False, search=(0.0, 0.5))
    speed_ki: float = setting(0.05, "s/m", "speed integral gain, per stride (module docstring)", low=0.0,
                              low_open=False, search=(0.0, 0.15))
    speed_filter: float = setting(0.3, "1", "weight of the newest stance in the speed estimate", high=1.0,
                                  search=(0.1, 1.0))
    back_touchdown_offset: float | None = setting(
        None, "rad", "added to the back group's touchdown angle (theta_td); none: -1 deg, the back legs land steeper "
        "(Table 7's 15 deg: 14), and on the speed schedule's fast row +1 deg (module docstring)", edge="deg",
        optional=True, low=-math.radians(10), high=math.radians(10))
    heading_gain: float = setting(0.8, "1", "the steer's set-point offset per radian of heading error (module "
                                  "docstring: half the offsets' deadbeat gain)", low=0.0, low_open=False)
    back_sweep_steer: float | None = setting(
        None, "1", "the steer's back-pair sweep: at the steer's largest offset the rear legs' stance sweeps scaled by "
        "1 -+ this, left and right; none: the speed schedule's (0.05 on Table 7's gait; module docstring)",
        optional=True, low=0.0, low_open=False, high=0.5)
    pitch_rate_gain: float | None = setting(
        None, "s/rad", "duty added to every stance leg's per rad/s of the gyro's pitch rate (+ nose down), the hips' "
        "reaction turning the body against it; none: the speed schedule's (0.025 on Table 7's gait, 0 on the 0.49 "
        "m/s row and the fast row; module docstring)", optional=True, low=0.0, low_open=False, high=0.2)
    pitch_fusion_time: float | None = setting(
        None, "s", "the accelerometer's gravity corrects the gyro's pitch estimate with this time constant (module "
        "docstring); none: the gyro alone, no accelerometer", optional=True, high=60.0)
    pitch_leak_time: float | None = setting(
        None, "s", "the gyro's pitch estimate leaks toward level with this time constant, forgetting its errors "
        "(module docstring; at least ten control periods, the leak's Euler step stable); none: no leak",
        optional=True, low=0.01, low_open=False, high=60.0)
    slip_trim: float | None = setting(
        math.radians(-4.0), "rad", "added to the back group's trim, with the pitch-rate gain at 0.03, from the sixth "
        "landing on, when the launch's landing went undetected (its flight timed out): a floor too slippery for the "
        "gait's trim, such as tile (module docstring); none: the gait's trim on every floor", edge="deg",
        optional=True, low=-math.radians(10), high=math.radians(10))
    grippy_speed: float | None = setting(
        0.5, "m/s", "the speed the closed loop slows to, on the speed schedule's gait for it, when its launch lands "
        "sooner than 185 ms: a floor too grippy for a faster gait, such as carpet (module docstring); none: the "
        "commanded speed on every floor", optional=True, low=0.3, low_open=False, high=1.0)
    flight_timeout: float = setting(0.3, "s", "a flight this long ends as a touchdown (twice the longest steady "
                                    "flight, ~150 ms on tile)", high=2.0)
    launch_angle: float | None = setting(math.radians(38.0), "rad", "the launch start's crouch: the front toes this "
                                         "far ahead of the hips, the back toes as far behind (module docstring); "
                                         "none: Table 7's start", edge="deg", optional=True, high=math.radians(60))
    launch_crouch_time: float = setting(0.8, "s", "the launch start's crouch, from standing (module docstring)",
                                        high=5.0)
    speed_schedule: bool = setting(True, "", "run the speed schedule's gait for the commanded speed in place of "
                                   "Table 7's (module docstring); a gait other than Table 7's is run as given")

    def check(self, name: Namer) -> None:
        if self.turn_angle is not None and (self.yaw_rate == 0.0 or self.turn_angle * self.yaw_rate < 0.0):
            raise InputError(f"{name.of('turn_angle')} = {name.show('turn_angle', self.turn_angle)} needs a "
                             f"{name.of('yaw_rate')} of the same sign (the turn is made at that rate)")


# Per robot, the closed loop's own arrays (robot axis first), after the pronk's.
LOOP_ARRAYS = ("command", "loop_gains", "base_speed", "gyro_decoupling", "gyro_error", "bias", "rest", "estimate",
               "attitude", "loop_state", "liftoff", "front_touchdown", "pending", "steer", "fusion", "slip",
               "grippy_gait", "grippy_gains", "grippy_loop")


class ClosedLoopPronk(PronkController):
    """The Table 7 pronk's machine under speed and yaw-rate feedback on its own sensors (module docstring).
    Needs ``Sensors.gyro``, which it corrects with ``gyro_calibration`` (None: the robot's own unit's, module
    docstring), and with ``pitch_fusion_time`` ``Sensors.accelerometer``. Vectorised like the pronk: :meth:`stack`
    makes one controller of many. Under the launch start, its crouch takes ``launch_crouch_time`` in place of the
    gains' ``crouch_time``."""

    name = "pronk-closed-loop"
    ROW_ARRAYS = PronkController.ROW_ARRAYS + LOOP_ARRAYS
    # carried from stride to stride: the filtered speed estimate m/s, the speed law's integral, the gyro's pitch
    # estimate rad, each group's theta_dot_1 rad/s as it took it at its liftoff, and the scale for the back
    # group's next liftoff. The heading law's state (attitude, commanded heading, steer) is not among them: it
    # acts only under a commanded yaw rate, so this is the straight gait's stride map. Nor is the slippery floor's
    # (its flag and landing count), which acts once, at the sixth landing.
    CARRIED_AT = {"speed_estimate": ("estimate", (3,)), "speed_integral": ("loop_state", (0,)),
                  "pitch_estimate": ("estimate", (0,)), "front_speed_1": ("gait", (0, 1)),
                  "back_speed_1": ("gait", (1, 1)), "pending_scale": ("pending", (0,))}
    CARRIED = tuple(CARRIED_AT)
    # with the accelerometer's fusion, its average of the level specific force (m/s^2, forward and up) too
    FUSED_AT = {"level_force_x": ("fusion", (0,)), "level_force_z": ("fusion", (1,))}

    def __init__(self, params: RobotParams, settings: ClosedLoopSettings = ClosedLoopSettings(), *,
                 front: GaitParams = TABLE7_FRONT, back: GaitParams = TABLE7_BACK, start_time: float = START_TIME,
                 gyro_calibration: GyroCalibration | None = None, **kwargs):
        if "pitch" in kwargs:
            raise InputError("the closed-loop pronk takes no pitch hook")
        if start_time < MIN_REST:
            raise InputError(f"the closed-loop pronk must start at least {MIN_REST:g} s after the run (its gyro "
                             f"bias is averaged over the standing before, §3.3); got start_time = {start_time:g} s")
        settings.validate(prefix="closed_loop.")
        self.gyro_calibration = robot_calibration() if gyro_calibration is None else gyro_calibration
        given, scheduled = dict(kwargs), settings.speed_schedule and front == TABLE7_FRONT and back == TABLE7_BACK
        plan = scheduled_gait(settings.speed) if scheduled else ScheduledGait(front, back, SPEED_CALIBRATION)
        default = ServoGains()
        gains = kwargs.pop("gains", default)
        if plan.gains is not None and all(getattr(gains, f) == getattr(default, f) for f in PHASE_GAINS):
            gains = gains.with_changes({f: getattr(plan.gains, f) for f in PHASE_GAINS})   # unless others are given
        self.calibration, self.scale_range, front = plan.calibration, plan.scale_range, plan.front
        self.back_sweep = plan.back_sweep if settings.back_sweep_steer is None else settings.back_sweep_steer
        # as the run starts: on a slippery floor the robot's row takes SLIP_PITCH_RATE_GAIN from the sixth landing
        self.pitch_rate_gain = plan.pitch_rate_gain if settings.pitch_rate_gain is None else settings.pitch_rate_gain
        trim = plan.back_trim if settings.back_touchdown_offset is None else settings.back_touchdown_offset
        try:
            back = plan.back.with_changes({"touchdown_angle": plan.back.touchdown_angle + trim})
        except InputError as error:
            raise InputError(f"{error} (the gait's {math.degrees(plan.back.touchdown_angle):g} deg plus the closed "
                             f"loop's back trim, {math.degrees(trim):g} deg: back_touchdown_offset)") from None
        if settings.slip_trim is not None:
            try:
                back.with_changes({"touchdown_angle": back.touchdown_angle + settings.slip_trim})
            except InputError as error:
                raise InputError(f"{error} (the trimmed back group's {math.degrees(back.touchdown_angle):g} deg plus "
                                 f"the slippery floor's {math.degrees(settings.slip_trim):g} deg: slip_trim)") from None
        self.settings, self.front, self.back = settings, front, back      # back: as the robot runs it, trimmed
        if settings.pitch_fusion_time is not None:
            self.CARRIED_AT = {**self.CARRIED_AT, **self.FUSED_AT}
            self.CARRIED = tuple(self.CARRIED_AT)
        if settings.launch_angle is not None:
            gains = gains.with_changes({"crouch_time": settings.launch_crouch_time})
            kwargs.update(launch=(-settings.launch_angle, settings.launch_angle))
        kwargs.update(gains=gains)
        # the grippy floor's gait (module docstring): the schedule's for grippy_speed, made as this one is
        grippy = None
        default = ClosedLoopSettings()                 # the launch and detectors GRIPPY_LANDING was measured with
        measured = (settings.launch_angle, settings.launch_crouch_time) == (default.launch_angle,
                                                                           default.launch_crouch_time) and \
            given.get("touchdown", TouchdownSettings()) == TouchdownSettings()
        if scheduled and measured and settings.grippy_speed is not None and settings.speed > settings.grippy_speed:
            grippy = ClosedLoopPronk(params, settings.with_changes({"speed": settings.grippy_speed}),
                                     start_time=start_time, gyro_calibration=self.gyro_calibration, **given).rows
        self._grippy = _grippy_rows(grippy, settings.grippy_speed)
        super().__init__(params, front, back, start_time=start_time, **kwargs)

    def _own_rows(self, params: RobotParams) -> dict[str, np.ndarray]:
        s = self.settings
        return {
            # speed m/s, yaw rate rad/s, turn angle rad (inf: none)
            "command": np.array([[s.speed, s.yaw_rate, math.inf if s.turn_angle is None else abs(s.turn_angle)]]),
            "loop_gains": np.array([[s.speed_kp, s.speed_ki, s.speed_filter, s.heading_gain, s.flight_timeout,
                                     params.leg.length, self.calibration, *self.scale_range, self.back_sweep,
                                     self.pitch_rate_gain,
                                     0.0 if s.pitch_fusion_time is None else 1.0 / s.pitch_fusion_time,
                                     0.0 if s.pitch_leak_time is None else 1.0 / s.pitch_leak_time]]),
            "base_speed": np.array([[g.speed_1 for g in (self.front, self.back)]]),
            "gyro_decoupling": np.asarray(self.gyro_calibration.decoupling_matrix, dtype=float)[None],  # §3.5
            "gyro_error": np.asarray(self.gyro_calibration.error_polynomials, dtype=float)[None],       # per axis
            "bias": np.zeros((1, 3)),
            "rest": np.zeros((1, 4)),                # gyro sum (3) and samples, standing
            # pitch rad, pitch rate rad/s, yaw rate rad/s, speed m/s (NaN: none yet), heading rad, front flight s
            "estimate": np.array([[0.0, 0.0, 0.0, np.nan, 0.0, np.nan]]),
            "attitude": np.array([[1.0, 0.0, 0.0, 0.0]]),  # the gyro's attitude quaternion (w, x, y, z), from level
            "loop_state": np.zeros((1, 2)),          # the speed law's integral, the commanded heading rad
            "liftoff": np.full((1, 2), np.nan),      # per group: its last liftoff, s
            "front_touchdown": np.full((1, 2), np.nan),  # the front group's last touchdown: s, world leg angle rad
            "pending": np.array([[1.0, 0.0]]),       # for the back group's next liftoff: theta_dot_1 scale, steer rad
            "steer": np.zeros((1, 6)),               # per leg: its set-point offset, rad (+ on the left: yaws left)
            "fusion": np.array([[np.nan, np.nan, 0.0]]),  # the level specific force's average m/s^2, forward, up (NaN:
                                                          # none yet); 1 while the speed is steady enough to fuse
            # the slippery floor's trim rad (NaN: none, no sensing); the front landings since the start; 1 once the
            # launch's landing was not detected (a slippery floor), 2 once it came early (a grippy one); the launch's
            # flight s as the detectors saw it
            "slip": np.array([[math.nan if s.slip_trim is None or s.launch_angle is None else s.slip_trim, 0.0, 0.0,
                               math.nan]]),
            **self._grippy,                          # the grippy floor's gait, gains and loop values (_grippy_rows)
        }

    def _estimate(self, column: int) -> float | np.ndarray:
        values = self.rows["estimate"][:, column]
        return values if self.robots else float(values[0])

    speed_estimate = property(lambda self: self._estimate(3), doc="the forward speed estimate, m/s")
    def _sensed(self, floor: float) -> bool | np.ndarray:
        sensed = self.rows["slip"][:, 2] == floor
        return sensed if self.robots else bool(sensed[0])

    slippery_floor = property(lambda self: self._sensed(1.0),
                              doc="whether the launch's landing went unseen, with ``slip_trim`` set: the floor "
                                  "sensed slippery, its trim taken from the sixth landing (module docstring)")
    grippy_floor = property(lambda self: self._sensed(2.0),
                            doc="whether the launch landed early, under the grippy floor's law: the floor sensed "
                                "grippy, the gait for ``grippy_speed`` taken then (module docstring)")

    @property
    def launch_landing(self) -> float | np.ndarray:
        """The launch's flight, s, as the touchdown detectors saw it (the flight timeout where they did not; NaN:
        not landed yet, or no launch, Table 7's start)."""
        values = self.rows["slip"][:, 3] * (math.nan if self.launch is None else 1.0)
        return values if self.robots else float(values[0])

    heading_estimate = property(lambda self: self._estimate(4), doc="the heading estimate, rad (+ to the left; "
                                "kept only under a commanded yaw rate, else 0)")

    def reads(self) -> dict[str, str]:
        """The gyro its calibration is of, and ``FUSION_ACCELEROMETER`` when it fuses gravity into its pitch
        estimate (``pitch_fusion_time``)."""
        fused = {} if self.settings.pitch_fusion_time is None else {"accelerometer": FUSION_ACCELEROMETER}
        return {"gyro": self.gyro_calibration.gyro, **fused}

    def stacks_with(self, first: PronkController) -> bool:
        return type(self) is type(first) and self.same_constants(first) and self.CARRIED == first.CARRIED

    def set_turn(self, turn: float) -> None:
        raise InputError("the closed-loop pronk steers itself toward its commanded yaw rate")

    def step(self, sensors: Sensors) -> np.ndarray:
        if sensors.gyro is None:
            raise InputError("the closed-loop pronk needs a gyro: fit it with **fitted_sensors(controller)")
        if self.settings.pitch_fusion_time is not None and sensors.accelerometer is None:
            raise InputError("the closed-loop pronk's pitch fusion needs an accelerometer: fit it with "
                             "**fitted_sensors(controller), or pitch_fusion_time none")
        one, angle, speed, duty, bus = batch_readings(sensors)
        gyro = sensors.gyro[None] if one else sensors.gyro
        force = sensors.accelerometer
        force = gyro if force is None else (force[None] if one else force)     # without one: unread, any (R, 3)
        out = _closed_period(self.driving, sensors.time, duty, bus, angle, speed, gyro, force, *self._constants,
                             SIDE_SIGN, MAX_STEER, FUSION_AVERAGE, FUSION_ACCELERATION, SLIP_AFTER,
                             SLIP_PITCH_RATE_GAIN, GRIPPY_LANDING, *self._arrays)
        if out >= 0:
            self._no_transition(out)
        return self.rows["duty"][0] if one else self.rows["duty"]


@njit(cache=True, nogil=True)
def _closed_period(robots, time, duty, bus, angle, speed, gyro, force, estimator, blanking_time, low_current,
                   settle_time, high_current, samples, period, back_emf, next_state, clocks, lifts, group_legs,
                   side_sign, max_steer, fusion_average, fusion_acceleration, slip_after, slip_gain, grippy_landing,
                   state, t0, gait,
                   gains, start, stop, sweep_scale, target, target_speed, kp, kd, leg_state, detector, timer, count,
                   fired, first, current, out, command, loop_gains, base_speed, gyro_decoupling, gyro_error, bias, rest,
                   estimate, attitude, loop_state, liftoff, front_touchdown, pending, steer, fusion,
                   slip, grippy_gait, grippy_gains, grippy_loop):  # pragma: no cover - compiled
    """One period of every robot's closed-loop pronk: the estimates (with the accelerometer's pitch fusion, its
    specific force ``force``, when its rate is not 0), touchdown sensing, the flight timeout, the machines, each
    group's feedback at its liftoff, the servo and the stance legs' pitch-rate push (into ``out``)."""
    rate = np.empty(3)
    for r in robots:                                         # gyro: calibrated; bias at rest, then pitch and rates
        if time < 0.5 * start[r]:                            # the standing's first half: the body still settles
            continue
        _calibrated_rates(gyro[r], gyro_decoupling[r], gyro_error[r], rate)
        if time < start[r]:                                  # its second half: the bias
            for a in range(3):
                rest[r, a] += rate[a]
            rest[r, 3] += 1.0
            continue
        if rest[r, 3] > 0.0:
            for a in range(3):
                bias[r, a] = rest[r, a] / rest[r, 3]
            rest[r, 3] = 0.0
        estimate[r, 1] = rate[1] - bias[r, 1]
        estimate[r, 0] += (estimate[r, 1] - loop_gains[r, 12] * estimate[r, 0]) * period
        if loop_gains[r, 11] > 0.0:                          # gravity corrects the pitch (module docstring)
            p, f = estimate[r, 0], force[r]
            fx, fz = f[0] * math.cos(p) + f[2] * math.sin(p), f[2] * math.cos(p) - f[0] * math.sin(p)
            if np.isnan(fusion[r, 0]):
                fusion[r, 0], fusion[r, 1] = fx, fz
            else:
                fusion[r, 0] += period / fusion_average * (fx - fusion[r, 0])
                fusion[r, 1] += period / fusion_average * (fz - fusion[r, 1])
            if fusion[r, 2] > 0.0:
                estimate[r, 0] -= loop_gains[r, 11] * period * math.atan2(fusion[r, 0], fusion[r, 1])
        estimate[r, 2] = rate[2] - bias[r, 2]
        if command[r, 1] != 0.0:                             # the heading, for the heading law only
            yaw = _turn_attitude(attitude[r], rate[0] - bias[r, 0], estimate[r, 1], estimate[r, 2], period)
            estimate[r, 4] += (yaw - estimate[r, 4] + math.pi) % (2.0 * math.pi) - math.pi     # unwrapped
        if abs(loop_state[r, 1]) < command[r, 2]:            # the commanded heading turns until the turn angle
            loop_state[r, 1] += command[r, 1] * period
    _sense(robots, time, duty, bus, speed, estimator, blanking_time, low_current, settle_time, high_current, samples,
           period, detector, timer, count, fired, first, current)
    n_groups = state.shape[1]
    before = np.empty((robots.size, n_groups), dtype=np.int64)
    for k in range(robots.size):
        r = robots[k]
        for g in range(n_groups):
            before[k, g] = state[r, g]
            if state[r, g] == FLIGHT and time - liftoff[r, g] > loop_gains[r, 4]:
                for i in range(group_legs.shape[1]):         # the flight timed out: a touchdown
                    if group_legs[g, i]:
                        fired[r, i] = True
    code = _machines(robots, time, next_state, clocks, lifts, group_legs, state, t0, gait, gains, start, stop,
                     sweep_scale, fired, detector, timer, count, target, target_speed, kp, kd, leg_state)
    for k in range(robots.size):
        r = robots[k]
        if before[k, 0] == FLIGHT and state[r, 0] == STANCE_1:                 # the front group's touchdown
            estimate[r, 5] = time - liftoff[r, 0]
            front_touchdown[r, 0], front_touchdown[r, 1] = time, _world_angle(angle, r, group_legs[0], estimate)
            slip[r, 1] += 1.0
            if slip[r, 1] == 1.0:                                               # the launch's landing
                slip[r, 3] = estimate[r, 5]
                if estimate[r, 5] > loop_gains[r, 4] and not np.isnan(slip[r, 0]):
                    slip[r, 2] = 1.0                                            # unseen: a slippery floor
                elif estimate[r, 5] < min(grippy_landing, loop_gains[r, 4]) and not np.isnan(grippy_loop[r, 0]):
                    slip[r, 2] = 2.0                                            # early: a grippy floor
                    _slow_down(r, command, gait, gains, base_speed, loop_gains, loop_state, pending, grippy_gait,
                               grippy_gains, grippy_loop)
            if slip[r, 1] == slip_after and slip[r, 2] == 1.0:
                gait[r, 1, 0] += slip[r, 0]                                     # the slippery floor's trim
                loop_gains[r, 10] = slip_gain
        for g in range(n_groups):
            if before[k, g] == CROUCH and state[r, g] == FLIGHT:              # the launch: its flight can time out
                liftoff[r, g] = time
            if not (before[k, g] == STANCE_2 and state[r, g] == FLIGHT):      # a liftoff
                continue
            stride, liftoff[r, g] = time - liftoff[r, g], time                 # since the group's last liftoff
            if g == 0:
                speed_before = estimate[r, 3]
                scale, offset = _stride_feedback(r, time, _world_angle(angle, r, group_legs[0], estimate), command,
                                               loop_gains, estimate, loop_state, front_touchdown, max_steer)
                pending[r, 0], pending[r, 1] = scale, offset
                steady = abs(estimate[r, 3] - speed_before) <= fusion_acceleration * stride   # NaN: not yet
                fusion[r, 2] = 1.0 if steady else 0.0
            _take(r, g, pending[r, 0], pending[r, 1], gait, base_speed, steer, group_legs[g], side_sign,
                  loop_gains[r, 9] / max_steer, sweep_scale)
        for i in range(steer.shape[1] if command[r, 1] != 0.0 else 0):     # the steer, in every pronking phase
            if leg_state[r, i] == STANCE_1 or leg_state[r, i] == STANCE_2 or leg_state[r, i] == FLIGHT:
                target[r, i] += steer[r, i]
    servo_duty(robots, angle, speed, bus, target, target_speed, kp, kd, back_emf, out)
    for r in robots:                                         # the stance legs push against the pitch rate
        push = loop_gains[r, 10] * estimate[r, 1]
        for i in range(out.shape[1]):
            if leg_state[r, i] == STANCE_1 or leg_state[r, i] == STANCE_2:
                d = out[r, i] + push
                out[r, i] = -1.0 if d < -1.0 else (1.0 if d > 1.0 else d)
    return code


def _grippy_rows(rows: dict[str, np.ndarray] | None, speed: float | None) -> dict[str, np.ndarray]:
    """The grippy floor's rows, from those of the closed loop commanded ``speed`` (None: no such law, NaN): its gait
    and servo gains as the rows hold them; its speed m/s, both groups' theta_dot_1, the calibration, the scale range,
    the back sweep and the pitch-rate gain."""
    if rows is None:
        return {"grippy_gait": np.full((1, 2, 5), math.nan), "grippy_gains": np.full((1, 2 * len(GAINS) + 4), math.nan),
                "grippy_loop": np.full((1, 8), math.nan)}
    return {"grippy_gait": rows["gait"], "grippy_gains": rows["gains"],
            "grippy_loop": np.concatenate([[speed], rows["base_speed"][0], rows["loop_gains"][0, 6:11]])[None]}


@njit(cache=True, nogil=True)
def _slow_down(r, command, gait, gains, base_speed, loop_gains, loop_state, pending, grippy_gait, grippy_gains,
               grippy_loop):  # pragma: no cover - compiled
    """On a grippy floor: robot ``r`` takes the schedule's gait, servo gains, speed estimate calibration, scale range,
    back sweep and pitch-rate gain for the grippy speed, and that command; its speed law starts again."""
    gait[r] = grippy_gait[r]
    gains[r] = grippy_gains[r]
    command[r, 0] = grippy_loop[r, 0]
    base_speed[r, 0], base_speed[r, 1] = grippy_loop[r, 1], grippy_loop[r, 2]
    for k in range(5):
        loop_gains[r, 6 + k] = grippy_loop[r, 3 + k]
    loop_state[r, 0], pending[r, 0] = 0.0, 1.0


@njit(cache=True, nogil=True)
def _calibrated_rates(reported, decoupling, error, out):  # pragma: no cover - compiled
    """§3.5's gyro interface on one reading (rad/s): the decoupling matrix, then each axis's error polynomial of
    its decoupled rate subtracted (:meth:`rhex.estimation.gyro_interface.GyroInterface.correct`), into ``out``."""
    for a in range(3):
        out[a] = decoupling[a, 0] * reported[0] + decoupling[a, 1] * reported[1] + decoupling[a, 2] * reported[2]
    for a in range(3):
        w, power, err = out[a], 1.0, 0.0
        for j in range(error.shape[1]):
            err += error[a, j] * power
            power *= w
        out[a] = w - err


@njit(cache=True, nogil=True)
def _turn_attitude(q, wx, wy, wz, period):  # pragma: no cover - compiled
    """The attitude quaternion ``q`` (w, x, y, z; in place) turned by body rates (rad/s) held over ``period``,
    exactly: q times the rotation's quaternion; returns its yaw, rad."""
    angle = math.sqrt(wx * wx + wy * wy + wz * wz) * period
    c = math.cos(0.5 * angle)
    k = 0.5 * period if angle < 1e-9 else math.sin(0.5 * angle) * period / angle     # sin(a/2) / |w|
    dw, dx, dy, dz = c, k * wx, k * wy, k * wz
    w, x, y, z = q[0], q[1], q[2], q[3]
    q[0] = w * dw - x * dx - y * dy - z * dz
    q[1] = w * dx + x * dw + y * dz - z * dy
    q[2] = w * dy - x * dz + y * dw + z * dx
    q[3] = w * dz + x * dy - y * dx + z * dw
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for i in range(4):
        q[i] /= norm
    return math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))


@njit(cache=True, nogil=True)
def _world_angle(angle, r, legs, estimate):  # pragma: no cover - compiled
    """The mean encoder angle of a group's legs plus the pitch estimate: their angle from the vertical, rad."""
    total, n = 0.0, 0
    for i in range(legs.size):
        if legs[i]:
            total += angle[r, i]
            n += 1
    return total / n + estimate[r, 0]


@njit(cache=True, nogil=True)
def _stride_feedback(r, time, world, command, loop_gains, estimate, loop_state, front_touchdown,
                     max_steer):  # pragma: no cover - compiled
    """At the front group's liftoff: the stance's speed into the estimate, then the speed law's scale of
    theta_dot_1 and the heading law's steer, rad (module docstring)."""
    kp_v, ki_v, weight, kp_y, length, calibration = (loop_gains[r, 0], loop_gains[r, 1], loop_gains[r, 2],
                                                     loop_gains[r, 3], loop_gains[r, 5], loop_gains[r, 6])
    scale_low, scale_high = loop_gains[r, 7], loop_gains[r, 8]
    stance = time - front_touchdown[r, 0]
    if stance > 0.0:
        v = calibration * length * (math.sin(world) - math.sin(front_touchdown[r, 1])) / stance
        estimate[r, 3] = v if np.isnan(estimate[r, 3]) else estimate[r, 3] + weight * (v - estimate[r, 3])
    if np.isnan(estimate[r, 3]):
        return 1.0, 0.0
    error = command[r, 0] - estimate[r, 3]
    loop_state[r, 0] = min(max(loop_state[r, 0] + ki_v * error, scale_low - 1.0), scale_high - 1.0)   # no wind-up
    scale = min(max(1.0 + kp_v * error + loop_state[r, 0], scale_low), scale_high)
    offset = 0.0
    if command[r, 1] != 0.0:                                 # steer only when a turn is commanded
        offset = min(max(kp_y * (loop_state[r, 1] - estimate[r, 4]), -max_steer), max_steer)
    return scale, offset


@njit(cache=True, nogil=True)
def _take(r, g, scale, offset, gait, base_speed, steer, legs, side_sign, sweep_steer,
          sweep_scale):  # pragma: no cover - compiled
    """Group ``g`` takes the stride's theta_dot_1 scale and steer, at its liftoff: every leg's set-point offset, and
    the back group's (g 1) stance sweeps, scaled apart left and right by ``sweep_steer`` per radian of offset."""
    gait[r, g, 1] = base_speed[r, g] * scale
    for i in range(legs.size):
        if legs[i]:
            steer[r, i] = offset * side_sign[i]
            if g == 1:
                sweep_scale[r, i] = 1.0 - sweep_steer * offset * side_sign[i]
