"""Simulated human judges of a narrator's mood, calibrated to the thesis' judges (Experiment II)."""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable

import numpy as np

from perception.synthetic.person import DEFAULT_EXPRESSIVENESS, PersonChunk, PersonTraits, SyntheticPerson
from perception.thesis import BODY_STATES, NEGATIVE_EMOTIONS, POSITIVE_EMOTIONS, STATE_PERIOD

__all__ = [
    "FACE_FPS",
    "FACE_GROUPS",
    "JudgeModel",
    "calibrate_judge",
    "clip_evidence",
    "judge_knowledge",
    "record_clip",
    "stratified_normal",
]

FACE_FPS = 10.0  # one face frame per 100 ms step: the thesis feeds one observation every 100 ms
FACE_GROUPS = ("positive", "negative", "neutral", "no face")


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def clip_evidence(rec: PersonChunk) -> tuple[np.ndarray, np.ndarray]:
    """What a human judge can see in each 100 ms step of a clip: the face group shown and the posture.

    Returns:
        groups (N,) int: index into ``FACE_GROUPS`` of the narrator's shown expression (the last face frame
        of the step; 3 = no face visible), and states (N,) int 0..9: the body state performed (the
        generator's intended state, i.e. the posture on video, not the one decoded from the Kinect).
    """
    n = len(rec)
    faces = rec.faces
    groups = np.full(n, 3, dtype=np.int64)
    if faces.labels is None:
        raise ValueError("synthetic face stream carries no shown-expression labels")
    step = np.floor((faces.t - rec.t[0]) / STATE_PERIOD + 1e-6).astype(np.int64)
    ok = faces.detected & (step >= 0) & (step < n) & (faces.labels >= 0)
    lab = faces.labels.astype(np.int64)
    g = np.where(np.isin(lab, POSITIVE_EMOTIONS), 0, np.where(np.isin(lab, NEGATIVE_EMOTIONS), 1, 2))
    groups[step[ok]] = g[ok]  # frames in time order: the last frame of a step wins
    return groups, np.asarray(rec.states, dtype=np.int64)


class JudgeModel:
    """A simulated human judge (a "glimpse judge") watching a clip without sound.

    The judge retains ``glimpses`` moments of the clip, uniformly at random, and at each sees the narrator's
    shown facial-expression group (positive, negative, neutral, no face) and body posture (body state A..J)
    as they are on video (Kinect noise and dropped frames do not reach a human). The moments are combined as
    a naive-Bayes log-likelihood ratio ``L`` with the judge's knowledge of how narrators look in each mood
    (``face_llr``, ``body_llr``: log P(. | positive) - log P(. | negative), counted on calibration clips), and
    the judge answers "positive" with probability ``sigmoid(L / temperature + bias + c)``, where ``c`` ~
    N(0, impression_sd^2) is drawn once per clip and shared by all its judges (the overall impression a clip
    makes, which the thesis' judges clearly shared: their per-clip scores spread far more than independent
    judges could).

    Attributes:
        face_llr: (4,) log-likelihood ratio per face group.
        body_llr: (10,) log-likelihood ratio per body state.
        glimpses: Moments retained per judge.
        temperature: Evidence scale; large values make judges guess.
        bias: Response bias in logits (+: toward "positive").
        impression_sd: SD of the shared per-clip impression in logits.
    """

    def __init__(
        self,
        face_llr: np.ndarray,
        body_llr: np.ndarray,
        glimpses: int,
        temperature: float = 1.0,
        bias: float = 0.0,
        impression_sd: float = 0.0,
    ) -> None:
        self.face_llr = np.asarray(face_llr, dtype=float)
        self.body_llr = np.asarray(body_llr, dtype=float)
        self.glimpses = int(glimpses)
        self.temperature = float(temperature)
        self.bias = float(bias)
        self.impression_sd = float(impression_sd)
        if not (self.glimpses >= 1 and self.temperature > 0 and self.impression_sd >= 0):
            raise ValueError("JudgeModel: glimpses >= 1, temperature > 0 and impression_sd >= 0 needed")

    def step_llr(self, groups: np.ndarray, states: np.ndarray) -> np.ndarray:
        """Log-likelihood ratio of each step's evidence, (N,)."""
        return self.face_llr[groups] + self.body_llr[states]

    def glimpse_llr(self, llr: np.ndarray, rng: np.random.Generator, n_judges: int) -> np.ndarray:
        """Summed evidence of ``n_judges`` judges' random moments, (n_judges,)."""
        idx = rng.integers(0, llr.size, size=(n_judges, self.glimpses))
        return llr[idx].sum(axis=1)

    def score(self, llr: np.ndarray, mood: int, rng: np.random.Generator, n_judges: int) -> float:
        """Share of ``n_judges`` independent judges who name the clip's mood right, in %."""
        lg = self.glimpse_llr(llr, rng, n_judges)
        c = self.impression_sd * rng.standard_normal()
        p_pos = _sigmoid(lg / self.temperature + self.bias + c)
        says_pos = rng.random(n_judges) < p_pos
        return 100.0 * float(np.mean(says_pos if mood == 0 else ~says_pos))

    def describe(self) -> dict:
        """JSON-ready parameters."""
        return {
            "glimpses": self.glimpses,
            "temperature": self.temperature,
            "bias_logit": self.bias,
            "impression_sd_logit": self.impression_sd,
            "face_llr": dict(zip(FACE_GROUPS, self.face_llr.tolist(), strict=True)),
            "body_llr": dict(zip(BODY_STATES, self.body_llr.tolist(), strict=True)),
        }


def judge_knowledge(evidence: list[tuple[np.ndarray, np.ndarray, int]]) -> tuple[np.ndarray, np.ndarray]:
    """Face-group and body-state log-likelihood ratios counted on clips (groups, states, mood), add-one."""
    face = np.ones((2, len(FACE_GROUPS)))
    body = np.ones((2, len(BODY_STATES)))
    for groups, states, mood in evidence:
        np.add.at(face[mood], groups, 1)
        np.add.at(body[mood], states[states >= 0], 1)
    face /= face.sum(axis=1, keepdims=True)
    body /= body.sum(axis=1, keepdims=True)
    return np.log(face[0]) - np.log(face[1]), np.log(body[0]) - np.log(body[1])


def _bisect(f: Callable[[float], float], lo: float, hi: float, iters: int) -> float:
    """Root of an increasing f on [lo, hi] (clamped to the ends when f has no sign change)."""
    f_lo, f_hi = f(lo), f(hi)
    if f_lo >= 0:
        return lo
    if f_hi <= 0:
        return hi
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def stratified_normal(rng: np.random.Generator, moods: np.ndarray) -> np.ndarray:
    """Standard-normal draws, one per clip, from the same quantiles for each mood (in random order).

    Common random numbers for the calibration: both moods' clips see the same set of impressions, so that
    judges who only guess score exactly 50 % on average, whatever the number of clips.
    """
    z = np.empty(moods.size)
    for m in (0, 1):
        idx = np.flatnonzero(moods == m)
        q = [statistics.NormalDist().inv_cdf((k + 0.5) / idx.size) for k in range(idx.size)]
        z[idx] = rng.permutation(q)
    return z


def calibrate_judge(
    base: JudgeModel, glimpse_llr: np.ndarray, moods: np.ndarray, z: np.ndarray, targets: dict, n_judges: int
) -> tuple[JudgeModel, dict]:
    """Fit temperature, bias and impression SD so that the simulated judges score like the thesis' judges.

    Targets: the thesis judges' mean score on positive clips and on negative clips, and their per-clip SD
    (pooled over both moods). On calibration clips (common random numbers: fixed glimpses ``glimpse_llr``
    (C, J) and impression draws ``z`` (C,)), the expected score of clip c is
    E_c = mean_j sigmoid(s_c (L_cj / T + b + sd * z_c)), s_c = +1 positive, -1 negative, and the SD of a share
    of ``n_judges`` judges adds the binomial term E_c (1 - E_c) / n_judges. Nested bisection: b for the
    difference of the means, T for their average, sd for the pooled SD.

    Returns:
        The fitted judge and the achieved statistics (in %).

    Raises:
        ValueError: The targets cannot be met (judges would need to be better than an ideal observer of
            their glimpses).
    """
    pos = moods == 0
    sign = np.where(pos, 1.0, -1.0)[:, None]
    t_pos, t_neg = targets["positive"]["human_mean"] / 100, targets["negative"]["human_mean"] / 100
    t_sd = math.sqrt((targets["positive"]["human_sd"] ** 2 + targets["negative"]["human_sd"] ** 2) / 2) / 100

    def expected(temp: float, b: float, sd: float) -> np.ndarray:
        return _sigmoid(sign * (glimpse_llr / temp + b + sd * z[:, None])).mean(axis=1)

    def accs(temp: float, b: float, sd: float) -> tuple[float, float, np.ndarray]:
        e = expected(temp, b, sd)
        return float(e[pos].mean()), float(e[~pos].mean()), e

    def fit_b(temp: float, sd: float) -> float:
        return _bisect(lambda b: (lambda a: a[0] - a[1])(accs(temp, b, sd)) - (t_pos - t_neg), -30, 30, 40)

    def fit_temp(sd: float) -> tuple[float, float]:
        def f(log_t: float) -> float:  # mean accuracy falls with T: negate to get an increasing function
            temp = math.exp(log_t)
            a = accs(temp, fit_b(temp, sd), sd)
            return -(0.5 * (a[0] + a[1]) - 0.5 * (t_pos + t_neg))

        temp = math.exp(_bisect(f, math.log(1e-3), math.log(1e4), 36))
        return temp, fit_b(temp, sd)

    def pooled_sd(temp: float, b: float, sd: float) -> float:
        e = expected(temp, b, sd)
        var = [np.var(e[m], ddof=1) + np.mean(e[m] * (1 - e[m])) / n_judges for m in (pos, ~pos)]
        return math.sqrt(0.5 * (var[0] + var[1]))

    def f_sd(sd: float) -> float:
        temp, b = fit_temp(sd)
        return pooled_sd(temp, b, sd) - t_sd

    sd = _bisect(f_sd, 0.0, 8.0, 24)
    temp, b = fit_temp(sd)
    a_pos, a_neg, _ = accs(temp, b, sd)
    achieved = {
        "positive_mean": 100 * a_pos,
        "negative_mean": 100 * a_neg,
        "pooled_sd": 100 * pooled_sd(temp, b, sd),
        "target_positive_mean": 100 * t_pos,
        "target_negative_mean": 100 * t_neg,
        "target_pooled_sd": 100 * t_sd,
    }
    if abs(a_pos - t_pos) > 0.005 or abs(a_neg - t_neg) > 0.005:
        raise ValueError(
            f"judge calibration failed: simulated judges score {100 * a_pos:.1f} % / {100 * a_neg:.1f} % "
            f"(positive / negative), thesis {100 * t_pos:.1f} % / {100 * t_neg:.1f} %"
        )
    judge = JudgeModel(base.face_llr, base.body_llr, base.glimpses, temp, b, sd)
    return judge, achieved


def record_clip(
    seed: np.random.SeedSequence, mood: int, n_steps: int, noise_std: float, drop_rate: float, images: bool
) -> tuple[PersonChunk, float]:
    """One narrator telling a story of one mood: a fresh seeded SyntheticPerson, ``n_steps`` of 100 ms.

    The same seed gives the same narrator and the same behaviour (body states, faces) at any sensor setting:
    the body, face and trait streams are independent children of the seed.
    """
    # A fresh copy of the seed: SyntheticPerson spawns children from its generator's SeedSequence, which
    # would otherwise advance the caller's object and give another narrator on the next call.
    rng = np.random.default_rng(np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key))
    # SyntheticPerson's own default population (uniform 0.4..1), drawn here because the sensor traits are set.
    expr = float(rng.uniform(*DEFAULT_EXPRESSIVENESS))
    traits = PersonTraits(expressiveness=expr, noise_std=float(noise_std), drop_rate=float(drop_rate))
    person = SyntheticPerson(rng, traits, face_images=images, face_scores=not images, face_fps=FACE_FPS)
    return person.record(np.full(n_steps, mood, dtype=np.int64)), expr
