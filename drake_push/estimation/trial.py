"""Push-estimation trials: the hand pushes an object straight ahead while the filters
track it from contact readings (the experiment of thesis Fig. 6.7), and the
model set-up the filters, the benchmark, the demo and the tutorial share.

Everything is planar and pure (no Drake systems): the true object moves by
the batched quasi-static simulator with its own c and mu_c, the sensors read
the true pose with their error rates, and each filter sees only the hand
poses and the readings.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from drake_push.capture.region import push_models
from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.objects import ObjectType, object_type
from drake_push.core.robot_facts import Preshape
from drake_push.estimation.filters import Belief, ManifoldParticleFilter, ParticleFilter
from drake_push.estimation.geometry import ObjectOutline, PolygonSet
from drake_push.estimation.manifold import ContactManifold, build_contact_manifold
from drake_push.estimation.motion import ProcessNoise, QuasiStaticMotionModel
from drake_push.estimation.observation import ContactObservationModel, SensorNoise
from drake_push.estimation.sensors import SensorLayout, make_sensor_layout
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.plant.hand import hand_footprint


@dataclass(frozen=True)
class EstimationConfig:
    """What the filters know: object, hand preshape, sensors, noise. Hashable (models are cached)."""

    object_type: str = "poptart_box"
    spread: float = 0.0  # rad, BarrettHand preshape
    proximal: float = 0.5  # rad
    palm_height: float = 0.06  # m, palm centre above the support
    patches: int = 4  # per sensor region
    contact_distance: float = 0.001  # m
    penetration_tol: float = 0.0002  # m, deeper overlaps with the hand are infeasible
    sensor_noise: SensorNoise = field(default_factory=lambda: SensorNoise(0.01, 0.01))  # FP, FN
    process_noise: ProcessNoise = field(default_factory=ProcessNoise)
    n_theta: int = 120  # contact manifold orientations
    spacing: float = 0.001  # m, contact manifold arclength spacing
    #: A ``drake-push calibrate pushes`` file of the object (else the type's own ``calibration:``).
    calibration: str | None = None


@dataclass(frozen=True)
class EstimationModels:
    config: EstimationConfig
    layout: SensorLayout
    outline: ObjectOutline
    observation: ContactObservationModel
    motion: QuasiStaticMotionModel
    manifold: ContactManifold
    hand_polygons: tuple[np.ndarray, ...]

    def filter(self, name: str, n_particles: int = 500) -> ParticleFilter:
        """A filter by name: ``"pf"`` or ``"mpf"``."""
        if name == "pf":
            return ParticleFilter(self.motion, self.observation, n_particles)
        if name == "mpf":
            return ManifoldParticleFilter(self.motion, self.observation, self.manifold, n_particles)
        raise InputError(f"unknown filter {name!r}: use pf or mpf")

    @property
    def symmetry(self) -> int:
        """Rotational symmetry of the outline used for orientation errors (2 for boxes)."""
        if self.outline.is_disk:
            return 0
        return 2 if len(self.outline.vertices) == 4 else 1


def motion_parameters(otype: ObjectType) -> tuple:
    """(c_range, mu_range, centres) the motion model draws from: between the c of the type's
    pressure kinds, its mu_c range and the kinds' own centre; a calibrated type: its calibrated
    c and mu_c intervals and the centres of friction of the capture regions' cases (the corners
    of its calibrated interval, symmetric under the outline's symmetry: the filter cannot
    tell a box from its half turn)."""
    cal = otype.calibrated()
    if cal is None:
        cs = [limit_surface(otype.footprint(), kind).c for kind in otype.pressure]
        return (min(cs), max(cs)), tuple(otype.mu_c), None
    centres = tuple(dict.fromkeys(tuple(m[1]) for m in push_models(otype, "grid", cal)))
    return cal.c_range, cal.mu_range, centres


@lru_cache(maxsize=32)
def build_models(config: EstimationConfig = EstimationConfig()) -> EstimationModels:
    """Sensor layout, observation, motion model and contact manifold of ``config`` (cached)."""
    otype = object_type(config.object_type)
    if config.calibration is not None:
        otype = otype.with_calibration(config.calibration)
    band = (-config.palm_height, otype.height - config.palm_height)
    hand = hand_footprint(Preshape(config.spread, config.proximal), band)
    layout = make_sensor_layout(hand, config.patches)
    outline = ObjectOutline.from_object_type(otype)
    hand_set = PolygonSet.from_polygons(hand.polygons)
    observation = ContactObservationModel(layout, outline, hand_set, config.contact_distance,
                                          config.sensor_noise, config.penetration_tol)
    footprint = otype.footprint()
    c_range, mu_range, centres = motion_parameters(otype)
    motion = QuasiStaticMotionModel(footprint, outline, tuple(hand.polygons), c_range, mu_range,
                                    config.process_noise, centres=centres)
    manifold = build_contact_manifold(observation, config.n_theta, config.spacing)
    return EstimationModels(config, layout, outline, observation, motion, manifold, tuple(hand.polygons))


@dataclass(frozen=True)
class TrialConfig:
    """One straight push: the hand starts touching the object (contact at t = 0)."""

    rate_hz: float = 25.0  # filter updates per second
    speed: float = 0.05  # m/s
    distance: float = 0.06  # m
    n_particles: int = 500
    prior_sigma: tuple[float, float, float] = (0.005, 0.015, 0.15)  # belief at t = 0 (m, m, rad)
    lateral_range: float = 0.02  # m, true object's offset across the palm, uniform +-
    theta_range: float = 0.3  # rad, true object's orientation, uniform +-

    @property
    def steps(self) -> int:
        return max(1, round(self.distance / self.speed * self.rate_hz))


@dataclass
class TrialResult:
    """Per update (T = steps + 1 rows, row 0 the update at t = 0 with no motion)."""

    times: np.ndarray  # (T,) s
    truth: np.ndarray  # (T, 3) X_WO
    hand: np.ndarray  # (T, 3) X_WH
    readings: np.ndarray  # (T, S) bool
    error: dict[str, np.ndarray]  # filter -> (T,) m, position error of the mean estimate
    rmse: dict[str, np.ndarray]  # filter -> (T,) m, particles' RMS position error (Belief.rmse)
    rmse_theta: dict[str, np.ndarray]  # filter -> (T,) rad
    update_s: dict[str, np.ndarray]  # filter -> (T,) wall time of each update
    update_cpu_s: dict[str, np.ndarray]  # filter -> (T,) CPU time of this process in each update
    starved: dict[str, np.ndarray]  # filter -> (T,) bool
    beliefs: dict[str, list[Belief]] | None = None


def touching_pose(models: EstimationModels, y: float, theta: float, gap: float) -> np.ndarray:
    """X_HO of the object at lateral offset y and orientation theta, moved along x_h until it
    is ``gap`` from the hand (the hand's front, in h)."""
    xs = np.arange(0.0, 0.3, 2e-4)
    X = np.column_stack([xs, np.full_like(xs, y), np.full_like(xs, theta)])
    d = models.observation.hand_distance(X, cutoff=1.0)
    free = np.flatnonzero(d >= gap)
    if free.size == 0:
        raise InputError("touching pose: the object cannot be placed in front of the hand")
    return X[free[0]]


def run_trial(models: EstimationModels, trial: TrialConfig, seed: int,
              filters: tuple[str, ...] = ("pf", "mpf"), keep_beliefs: bool = False) -> TrialResult:
    """Push once with a random true object and parameters; run each filter on the readings."""
    rng = np.random.default_rng(seed)
    T = trial.steps
    times = np.arange(T + 1) / trial.rate_hz
    hand = np.column_stack([times * trial.speed, np.zeros(T + 1), np.zeros(T + 1)])
    y0 = rng.uniform(-trial.lateral_range, trial.lateral_range)
    th0 = rng.uniform(-trial.theta_range, trial.theta_range)
    X_WO0 = se2.compose(hand[0], touching_pose(models, y0, th0, 0.3 * models.config.contact_distance))
    c, mu = models.motion.draw_parameters(1, rng)
    truth = models.motion.push(hand, X_WO0[None], c, mu, models.motion.draw_centres(1, rng),
                                max_step=1e-3, max_sweeps=800)[0]
    truth[:, 2] = se2.wrap(truth[:, 2])
    sigma = np.asarray(trial.prior_sigma)
    # The truth is a draw from the prior: its mean is the truth plus noise, redrawn while the
    # mean itself would penetrate the hand (a prior centred inside the hand is not a belief).
    for _ in range(100):
        prior_mean = truth[0] + rng.normal(size=3) * sigma
        X_HM = se2.relative(hand[0], prior_mean)
        if models.observation.hand_distance(X_HM[None])[0] >= -models.observation.penetration_tol:
            break
    # The sensors' errors have their own stream: how many patches there are then changes
    # nothing else, so runs with one seed are paired across resolutions and rates.
    sensor_rng = np.random.default_rng([seed, 1])
    noise = models.config.sensor_noise
    readings = np.array([models.observation.read(se2.relative(hand[k], truth[k]), sensor_rng, noise)
                         for k in range(T + 1)])
    out = TrialResult(times, truth, hand, readings, {}, {}, {}, {}, {}, {}, {} if keep_beliefs else None)
    for name in filters:
        f = models.filter(name, trial.n_particles)
        frng = np.random.default_rng([seed, len(name), 7])
        belief = f.initial_belief(prior_mean, sigma, hand[0], frng)
        error, rmse, rmse_th, secs, cpu, starved, kept = [], [], [], [], [], [], []
        for k in range(T + 1):
            c0 = time.process_time()
            belief, info = f.update(belief, hand[max(k - 1, 0)], hand[k], readings[k], frng)
            cpu.append(time.process_time() - c0)
            error.append(belief.error(truth[k]))
            rmse.append(belief.rmse(truth[k]))
            rmse_th.append(belief.rmse_theta(truth[k], max(models.symmetry, 1)))
            secs.append(info.seconds)
            starved.append(info.starved)
            if keep_beliefs:
                kept.append(belief)
        out.error[name] = np.array(error)
        out.rmse[name] = np.array(rmse)
        out.rmse_theta[name] = np.array(rmse_th)
        out.update_s[name] = np.array(secs)
        out.update_cpu_s[name] = np.array(cpu)
        out.starved[name] = np.array(starved)
        if keep_beliefs:
            out.beliefs[name] = kept
    return out
