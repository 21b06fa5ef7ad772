"""The paper's two operating conditions on the E-CVT powertrain (docs/parameters.md §9).

`engine_start`: the vehicle runs on electric drive; from `drag_start` the two motors crank
the engine through the carrier along an S-curve, one carrier loop shared by both (feed-forward,
the ring held at the electric drive demand first, its inertial reaction compensated); the
engine fuels once it has reached its ignition speed (latched), the loop is released and the
idle governor takes it to idle. `strategy` names a set of its arguments ("fast", "paper",
"slow"); `ht.realism.start` gives the realism figures of a run.

`combined_drive`: engine and motors drive together at a steady operating point (engine
speed and brake torque); the motors hold the engine speed with a PI speed loop each and put
the road-load torque on the ring. The damper is wound to the drive side.

Each returns a `Scenario`: `run()` gives an `ht.Result`; `windows(result)` the evaluation
windows, found from the run itself (ignition, idle), not fixed times; `signals(result)` the
speed and angular acceleration at the E-CVT input (the carrier, the damper's output side)
and at the engine in each window.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .. import _check
from . import dampers
from ..driveline.damper import Damper
from ..errors import ModelError
from .lever import Lever
from ..driveline.machines import CarrierControl, Engine, Motor, SpeedControl
from ..driveline.model import Model
from .powertrain import ECVTParams, ecvt
from ..results.result import Result
from ..scenario import Scenario
from ..units import rpm
from ..results.windows import Crossing, End, Time, WindowSpec

#: motor speed limit [rad/s] (12 000 r/min, docs/parameters.md §6), for checking scenarios
MOTOR_MAX_SPEED = rpm(12_000)


def _motors(params: ECVTParams, target_t, target, kp, ki, carrier_ff_t, carrier_ff, ring_demand,
            enable_t=(0.0,), enable=(1.0,)):
    """Two machines that share a carrier speed loop and a ring torque demand through the
    lever's allocation [T_s1, T_s2] = A·[T_carrier, T_ring], and check their torque limits
    against the feed-forward they are asked for."""
    a = Lever(params.i01, params.i02).motor_allocation()
    motors = []
    for i, node in enumerate(("s1", "s2")):
        ff = [a[i, 0] * c + a[i, 1] * ring_demand for c in carrier_ff]
        worst = max(abs(x) for x in ff)
        if worst > params.motor_max_torque:
            raise ModelError(f"scenario: the torque asked of EM{i + 1} ({worst:.1f} N m) exceeds its "
                             f"limit motor_max_torque = {params.motor_max_torque} N m")
        control = SpeedControl(t=target_t, target=target, kp=a[i, 0] * kp, ki=a[i, 0] * ki,
                               enable_t=enable_t, enable=enable,
                               feedforward_t=carrier_ff_t, feedforward=ff)
        motors.append((node, Motor(max_torque=params.motor_max_torque, max_power=params.motor_max_power,
                                   control=control)))
    return motors


def _check_motor_speeds(params: ECVTParams, carrier_speeds, ring_speed, what: str):
    over = _motor_overspeed(params.i01, params.i02, tuple(carrier_speeds), ring_speed)
    if over is not None:
        sun, speed = over
        raise ModelError(f"scenario: {what} puts {sun} at {speed * 30 / math.pi:.0f} r/min, beyond the "
                         f"motors' {MOTOR_MAX_SPEED * 30 / math.pi:.0f} r/min")


@functools.lru_cache(maxsize=64)
def _motor_overspeed(i01, i02, carrier_speeds: tuple, ring_speed) -> tuple[str, float] | None:
    """The first sun beyond the motors' speed limit and its speed, at these carrier speeds
    and ring speed; computed once for the cases of a sweep that share them."""
    lever = Lever(i01, i02)
    for wc in carrier_speeds:
        sp = lever.speeds(carrier=wc, ring=ring_speed)
        for sun in ("s1", "s2"):
            if abs(getattr(sp, sun)) > MOTOR_MAX_SPEED:
                return sun, getattr(sp, sun)
    return None


#: Named start strategies (docs/parameters.md §9): each a set of `engine_start` arguments.
#: "fast": the physical default, an S-curve crank to 700 r/min in 0.25 s through the
#: resonance band in about 30 ms; "paper": the motors carry the engine through ignition to
#: idle with gentle fuelling (run-up load limit 0.15), so the damper stays on the coast side
#: from ignition to idle; "slow": the 1 s crank of the earlier preset, for comparison.
STRATEGIES = {
    "fast": {"drag_time": 0.35, "drag_speed": rpm(700), "max_load": None, "t_end": 2.5},
    "paper": {"drag_time": 0.45, "drag_speed": rpm(900), "max_load": 0.15, "t_end": 2.5},
    "slow": {"drag_time": 1.0, "drag_speed": rpm(700), "max_load": None, "t_end": 3.5},
}


def _carrier_motors(params: ECVTParams, engine: Engine, *, start: float, duration: float, speed: float,
                    angle0: float, ring_demand: float, kp: float, ki: float, enable_t, enable):
    """The two machines sharing one carrier loop (rust/sources/motor.rs, CarrierLoop), and the guard:
    the feed-forward along the whole profile must be within both machines' limits with the
    ring held at its demand. Built once for the cases of a sweep that share every value they
    depend on (the machines are immutable); `repr` keys them, so that values which compare
    equal but differ (0.0 and -0.0) do not share."""
    values = (params.i01, params.i02, params.engine_inertia, params.carrier_inertia, params.s1_inertia,
              params.s2_inertia, params.motor_max_torque, params.motor_max_power, engine.friction_const,
              engine.friction_smoothing_speed, engine.friction_viscous, start, duration, speed, angle0,
              ring_demand, kp, ki, tuple(enable_t), tuple(enable))
    key = repr(values)
    motors = _CARRIER_LOOPS.get(key)
    if motors is None:
        motors = _build_carrier_motors(params, engine, start=start, duration=duration, speed=speed, angle0=angle0,
                                       ring_demand=ring_demand, kp=kp, ki=ki, enable_t=enable_t, enable=enable)
        if len(_CARRIER_LOOPS) >= 64:
            _CARRIER_LOOPS.clear()
        _CARRIER_LOOPS[key] = motors
    return motors


#: the carrier loops built so far, by the repr of every value they depend on
_CARRIER_LOOPS: dict[str, tuple] = {}


def _build_carrier_motors(params: ECVTParams, engine: Engine, *, start: float, duration: float, speed: float,
                          angle0: float, ring_demand: float, kp: float, ki: float, enable_t, enable):
    suns = (("s1", params.i01, params.s1_inertia), ("s2", params.i02, params.s2_inertia))
    inertia = params.engine_inertia + params.carrier_inertia + sum(j * (1 - i0) ** 2 for _, i0, j in suns)
    ring_coupling = sum(j * (1 - i0) * i0 for _, i0, j in suns)
    a = Lever(params.i01, params.i02).motor_allocation()
    tau = np.linspace(0.0, 1.0, 201)
    w = speed * tau**3 * (10 - 15 * tau + 6 * tau**2)
    acc = speed * 30 * tau**2 * (1 - tau) ** 2 / duration
    drag = engine.friction_const * np.tanh(w / engine.friction_smoothing_speed) + engine.friction_viscous * w
    qc, qr = inertia * acc + drag, ring_demand + ring_coupling * acc
    for i in range(2):
        worst = float(np.max(np.abs(a[i, 0] * qc + a[i, 1] * qr)))
        if worst > params.motor_max_torque:
            raise ModelError(f"scenario: the crank feed-forward asks {worst:.0f} N m of EM{i + 1} (limit "
                             f"motor_max_torque = {params.motor_max_torque} N m) with drag_time = {duration} s, "
                             f"drag_speed = {speed:.1f} rad/s, i01 = {params.i01}, i02 = {params.i02}")
    motors = []
    for k, (node, i0, _) in enumerate(suns):
        other = suns[1 - k][1]
        control = CarrierControl(i0_own=i0, i0_other=other, other_max_torque=params.motor_max_torque,
                                 other_max_power=params.motor_max_power, start=start, duration=duration,
                                 speed=speed, angle0=angle0, inertia=inertia, ring_coupling=ring_coupling,
                                 drag_const=engine.friction_const,
                                 drag_smoothing_speed=engine.friction_smoothing_speed,
                                 drag_viscous=engine.friction_viscous, ring_demand=ring_demand, kp=kp, ki=ki,
                                 integral_limit=INTEGRAL_LIMIT, enable_t=enable_t, enable=enable)
        motors.append((node, Motor(max_torque=params.motor_max_torque, max_power=params.motor_max_power,
                                   control=control)))
    return tuple(motors)


#: Fraction of the motored compression removed during the crank (docs/parameters.md §9):
#: without it the first compressions (±208 N m) load the damper beyond its limiter.
DECOMPRESSION = 0.6

#: Authority of the carrier loop's integral term [N m]: enough to hold the engine's drag and
#: a feed-forward error of a third of the crank torque, not enough to wind up the crank.
INTEGRAL_LIMIT = 100.0


def engine_start(damper: Damper | None = None, *, strategy: str = "fast", params: ECVTParams = ECVTParams(),
                 engine: Engine | None = None, vehicle_speed: float = 20 / 3.6,
                 drag_start: float = 0.5, drag_time: float = 0.35, drag_speed: float = rpm(700),
                 release_time: float = 0.1, kp: float = 40.0, ki: float = 400.0,
                 rest_angle: float = math.pi / 2, decompression: float = DECOMPRESSION, t_end: float = 2.5,
                 idle_window: float = 0.5) -> Scenario:
    """Motor-assisted engine start (paper §2.2, Figs. 5–6), docs/parameters.md §9.

    From `drag_start` the two motors crank the engine through the carrier along an S-curve
    (quintic, minimum jerk) from rest to `drag_speed` [rad/s] over `drag_time` [s], one
    carrier loop (feed-forward J·dω*/dt and drag, kp [N m s/rad], ki [N m/rad]) shared by both
    machines with the ring held at the electric drive demand and its inertial reaction
    compensated. The engine fuels once it has reached its ignition speed (latched); the loop
    is released over `release_time` after the curve and the idle governor takes the engine to
    idle. `strategy` ("fast", "paper", "slow", see `STRATEGIES`) sets drag_time, drag_speed,
    t_end and the run-up fuelling limit (the governor's max_load); arguments given override
    it (an argument left at its default, the "fast" value, takes the strategy's). `decompression` is the engine's (the preset's when `engine` is None, docs/parameters.md §9).
    The engine starts at `rest_angle` (crank angle from firing TDC of cylinder 1): a stopped
    four-cylinder comes to rest at mid-stroke. The idle window is the last `idle_window`
    seconds; the run must reach idle speed before it."""
    if not isinstance(strategy, str) or strategy not in STRATEGIES:
        raise ModelError(f"scenario: strategy = {strategy!r} is not one of {sorted(STRATEGIES)}")
    chosen, fast = STRATEGIES[strategy], STRATEGIES["fast"]
    # the strategy sets the arguments left at their defaults (the "fast" values)
    drag_time = chosen["drag_time"] if drag_time == fast["drag_time"] else drag_time
    drag_speed = chosen["drag_speed"] if drag_speed == fast["drag_speed"] else drag_speed
    t_end = chosen["t_end"] if t_end == fast["t_end"] else t_end
    damper = dampers.conventional() if damper is None else damper
    if engine is None:
        engine = Engine.diesel_2p3(decompression=_check.nonnegative("scenario.decompression", decompression))
        if chosen["max_load"] is not None:
            engine = dataclasses.replace(engine, governor=dataclasses.replace(engine.governor,
                                                                              max_load=chosen["max_load"]))
    for name, value in (("vehicle_speed", vehicle_speed), ("drag_speed", drag_speed), ("t_end", t_end),
                        ("idle_window", idle_window), ("kp", kp), ("ki", ki)):
        _check.nonnegative(f"scenario.{name}", value)
    # the loop's tables change at these instants, which must follow each other
    for name, value in (("drag_start", drag_start), ("drag_time", drag_time), ("release_time", release_time),
                        ("kp", kp)):
        _check.positive(f"scenario.{name}", value)
    if idle_window >= t_end - drag_start - drag_time:
        raise ModelError(f"scenario: idle_window = {idle_window} s leaves no time to drag and fire before it "
                         f"(t_end = {t_end} s, drag ends at {drag_start + drag_time} s)")
    if drag_speed <= engine.ignition_speed + engine.ignition_band:
        raise ModelError(f"scenario: ignition_speed = {engine.ignition_speed} rad/s (+ band "
                         f"{engine.ignition_band}) is not below drag_speed = {drag_speed} rad/s, the carrier "
                         "speed the motors drag the engine to: it would never fire")
    if engine.governor is None:
        raise ModelError("scenario: engine.governor is None; the start needs an idle governor")
    idle = engine.governor.target_speed
    w_ring = params.ring_speed(vehicle_speed)
    _check_motor_speeds(params, (0.0, drag_speed, idle), w_ring, f"vehicle_speed = {vehicle_speed} m/s")
    ring_demand = params.wheel_torque(vehicle_speed) / params.final_drive
    t_ramp_end = drag_start + drag_time
    m = ecvt(damper, params)
    m.torque("engine", engine)
    for node, motor in _carrier_motors(params, engine, start=drag_start, duration=drag_time, speed=drag_speed,
                                       angle0=rest_angle, ring_demand=ring_demand, kp=kp, ki=ki,
                                       enable_t=(0.0, t_ramp_end, t_ramp_end + release_time),
                                       enable=(1.0, 1.0, 0.0)):
        m.torque(node, motor, sensor="carrier")

    initial = _rolling(params, vehicle_speed, carrier_speed=0.0, wind_up=0.0, carrier_angle=rest_angle)
    ign = engine.ignition_speed

    moving = Crossing("engine", 0.5, label="first engine motion")
    fired = Crossing("engine", ign, label="ignition speed")
    idling = Crossing("engine", idle, after=fired, label="idle speed")
    windows = (WindowSpec("drag", Time(drag_start), fired), WindowSpec("crank", moving, fired),
               WindowSpec("start", Time(drag_start), idling),
               WindowSpec("ignition_to_idle", fired, idling),
               WindowSpec("idle", End(before=idle_window), End(), after=idling))

    return Scenario("engine_start", m, t_end, initial, windows,
                    info={"vehicle_speed": vehicle_speed, "ring_demand": ring_demand, "drag_start": drag_start,
                          "drag_end": t_ramp_end, "ignition_speed": ign, "idle_speed": idle,
                          "strategy": strategy, "drag_time": drag_time, "drag_speed": drag_speed,
                          "release_end": t_ramp_end + release_time, "i01": params.i01, "i02": params.i02,
                          "motor_max_torque": params.motor_max_torque,
                          "motor_max_power": params.motor_max_power, "wheel_radius": params.wheel_radius,
                          "damper_stop": min(damper.spring.drive_angles[-1], damper.spring.coast_angles[-1]),
                          "ring_coupling": sum(j * (1 - i0) * i0 for i0, j in ((params.i01, params.s1_inertia),
                                                                                (params.i02, params.s2_inertia)))})


def combined_drive(damper: Damper | None = None, *, params: ECVTParams = ECVTParams(),
                   engine: Engine | None = None, vehicle_speed: float = 60 / 3.6,
                   engine_speed: float = rpm(1500), engine_torque: float = 100.0,
                   kp: float = 15.0, ki: float = 100.0, t_end: float = 2.0, window: float = 1.0) -> Scenario:
    """Combined engine + motor drive at a steady point (paper §2.2, Fig. 8): the engine at
    `engine_speed` delivering `engine_torque` (brake) with a fixed fuelling, the motors
    holding that speed and putting the road-load torque on the ring. The last `window`
    seconds are evaluated."""
    damper = dampers.conventional() if damper is None else damper
    for name, value in (("vehicle_speed", vehicle_speed), ("engine_speed", engine_speed),
                        ("engine_torque", engine_torque), ("t_end", t_end), ("window", window)):
        _check.nonnegative(f"scenario.{name}", value)
    if window >= t_end:
        raise ModelError(f"scenario: window = {window} s must be shorter than t_end = {t_end} s")
    if engine_torque > params.engine_max_torque:
        raise ModelError(f"scenario: engine_torque = {engine_torque} N m exceeds engine_max_torque = "
                         f"{params.engine_max_torque} N m")
    base = Engine.diesel_2p3(governor=None) if engine is None else engine
    friction = base.friction_const * math.tanh(engine_speed / base.friction_smoothing_speed) \
        + base.friction_viscous * engine_speed
    per_load = base.info()["indicated_torque_per_load"]
    load = (engine_torque + friction) / per_load
    if load > 1.0:
        raise ModelError(f"scenario: engine_torque = {engine_torque} N m needs load {load:.2f} > 1 at "
                         f"{engine_speed} rad/s")
    engine = Engine(**{**{f: getattr(base, f) for f in base.__dataclass_fields__}, "load": load, "governor": None})
    w_ring = params.ring_speed(vehicle_speed)
    _check_motor_speeds(params, (engine_speed,), w_ring, f"vehicle_speed = {vehicle_speed} m/s")
    ring_demand = params.wheel_torque(vehicle_speed) / params.final_drive
    m = ecvt(damper, params)
    m.torque("engine", engine)
    for node, motor in _motors(params, (0.0,), (engine_speed,), kp, ki, (0.0,), (-engine_torque,), ring_demand):
        m.torque(node, motor, sensor="carrier")
    initial = _rolling(params, vehicle_speed, carrier_speed=engine_speed,
                       wind_up=damper.wind_up_at(engine_torque))

    windows = (WindowSpec("steady", End(before=window), End()),)

    return Scenario("combined_drive", m, t_end, initial, windows,
                    info={"vehicle_speed": vehicle_speed, "ring_demand": ring_demand, "engine_speed": engine_speed,
                          "engine_torque": engine_torque, "engine_load": load})


def _rolling(params: ECVTParams, vehicle_speed: float, carrier_speed: float, wind_up: float,
             carrier_angle: float = 0.0) -> dict:
    """Initial node angles and speeds: rolling at `vehicle_speed`, the shafts wound by the
    steady wheel torque, the damper by `wind_up`; the suns follow from the constraints."""
    w_wheel = params.wheel_speed(vehicle_speed)
    tw = params.wheel_torque(vehicle_speed)
    a_wheel = -tw / params.halfshaft_stiffness
    a_body = a_wheel - tw / params.tyre_stiffness
    return {"engine": (carrier_angle + wind_up, carrier_speed), "carrier": (carrier_angle, carrier_speed),
            "ring": (0.0, params.final_drive * w_wheel), "wheel": (a_wheel, w_wheel), "body": (a_body, w_wheel)}


#: the scenario kinds by name: the one registry that sweeps, files, the study and the
#: optimizer read
KINDS = {"engine_start": engine_start, "combined_drive": combined_drive}
