"""Calibrated uncertainty: a sigma whose intervals cover what they claim, and a gate that
withholds the estimates likely to be wrong by more than the tolerance.

Per estimate four difficulty cues, all from what the network already computes:
MC-dropout sigma of the head [N]; the Mahalanobis distance of the backbone embedding from
the training embeddings in their first principal components; the embedding's distance
from that principal subspace (what the components do not explain), both in units of their
training medians; and the estimate itself [N] (clipped to the trained range): the error of
a force regressor grows with the force it reads (measured on the robot view: MAE 0.03 N
below 1 N, 0.3-0.5 N above 2 N), which the MC spread does not see (AUC 0.5 for errors
> 0.5 N, the estimate 0.88). A non-negative linear model maps the cues to an expected
|error| [N] (`scale_n`), fitted on one half of the validation sequences; split-conformal
calibration on the other half sets the factor `q` so that |error| <= q * scale_n holds for
`level` of held-out estimates (distribution-free, under exchangeability of sequences; the
scale may depend on anything computed from the frame, the estimate included). The reported
sigma is q * scale_n / z, z the normal quantile of the level (1.645 at 90 %), so the
familiar interval estimate +- z sigma is the calibrated one.

Gate: marginal coverage says nothing about WHICH estimates err, so the gate is calibrated
on its own (a split-conformal gate): among the calibration estimates whose |error| exceeds
`tolerance_n` (0.5 N, the issue's figure), `gate_scale` is the scale that `catch_target` of
them exceed; an estimate is withheld when its scale exceeds the smaller of that and the
scale at which the interval half-width z sigma reaches the tolerance. In sigma terms that is
the guardrails' sigma gate `sigma_gate_n` = q x gate_scale / z. An embedding farther from the
training set (Mahalanobis) than 99 % of the held-out calibration frames is out of distribution
(a split-conformal novelty detector: ~1 % of in-distribution frames are flagged) and gets
sigma = 10 x the gate (withheld whatever its MC spread). Fitted in
perception.evaluation.calibrate; numpy only at run time. Parameters of the earlier
three-cue format (`conformal-cues/1`) load with a zero weight on the estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from haptics.bands import FORCE_RANGE_MAX_N
from perception.errors import CheckpointError

__all__ = ["CUES", "CalibratedUncertainty", "embedding_distances"]

CUES = ("mc_sigma_n", "mahalanobis", "residual", "force_n")
"""The difficulty cues, in the order of `coef`."""

_METHOD = "conformal-cues/2"
_METHOD_THREE_CUES = "conformal-cues/1"  # before the estimate was a cue


def embedding_distances(
    embedding: np.ndarray, mean: np.ndarray, components: np.ndarray, variances: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Mahalanobis distance in the principal subspace and the distance off it, (N,) each."""
    x = np.asarray(embedding, np.float64) - mean
    z = x @ components.T
    maha = np.sqrt(np.sum(z * z / variances, axis=1))
    resid = np.linalg.norm(x - z @ components, axis=1)
    return maha, resid


@dataclass(frozen=True)
class CalibratedUncertainty:
    """Fitted parameters (see the module docstring); arrays float64."""

    mean: np.ndarray  # (D,) embedding mean of the training part
    components: np.ndarray  # (k, D) principal directions
    variances: np.ndarray  # (k,) their variances
    cue_scale: np.ndarray  # (4,) divisors of the cues (training medians; 1 N for sigma, force)
    coef: np.ndarray  # (4,) non-negative weights of the scaled cues [N]
    intercept_n: float
    q: float  # split-conformal factor at `level`
    level: float
    z: float  # normal quantile of the level (two-sided)
    tolerance_n: float
    ood_distance: float  # Mahalanobis distance (scaled) beyond which a frame is OOD
    gate_scale_n: float  # scale above which an estimate is withheld [N]

    @property
    def reads_mc_sigma(self) -> bool:
        """Whether the fit gave the MC-dropout spread any weight (else the estimator need not
        draw it: the sigma is the same without)."""
        return bool(self.coef[CUES.index("mc_sigma_n")] > 0.0)

    @property
    def sigma_gate_n(self) -> float:
        """The guardrails' sigma gate [N]: sigma at the gate scale."""
        return self.q * self.gate_scale_n / self.z

    def cues(
        self, embedding: np.ndarray, mc_sigma_n: np.ndarray, force_n: np.ndarray
    ) -> np.ndarray:
        """(N, 4) scaled cues; `force_n` the estimates [N] (clipped to the trained range)."""
        maha, resid = embedding_distances(embedding, self.mean, self.components, self.variances)
        force = np.clip(np.asarray(force_n, np.float64), 0.0, FORCE_RANGE_MAX_N)
        raw = np.column_stack([np.asarray(mc_sigma_n, np.float64), maha, resid, force])
        return raw / self.cue_scale

    def sigma_n(
        self, embedding: np.ndarray, mc_sigma_n: np.ndarray, force_n: np.ndarray
    ) -> np.ndarray:
        """Calibrated sigma (N,) [N] of the estimates `force_n`: +- z sigma covers `level` of
        errors; OOD frames get 10 x the gate."""
        c = self.cues(embedding, mc_sigma_n, force_n)
        scale = np.maximum(c @ self.coef + self.intercept_n, 1e-6)
        sigma = self.q * scale / self.z
        return np.where(c[:, 1] > self.ood_distance, 10.0 * self.sigma_gate_n, sigma)

    def to_payload(self) -> dict[str, Any]:
        """Plain lists/floats for the checkpoint (loads with weights_only=True)."""
        out: dict[str, Any] = {"method": _METHOD}
        for k, v in self.__dict__.items():
            out[k] = v.tolist() if isinstance(v, np.ndarray) else float(v)
        return out

    @classmethod
    def from_payload(
        cls, payload: dict[str, Any], source: str = "checkpoint"
    ) -> CalibratedUncertainty:
        method = payload.get("method")
        if method not in (_METHOD, _METHOD_THREE_CUES):
            raise CheckpointError(source, f"unknown uncertainty method {method!r}")
        try:
            arrays = {
                k: np.asarray(payload[k], np.float64)
                for k in ("mean", "components", "variances", "cue_scale", "coef")
            }
            scalars = {
                k: float(payload[k])
                for k in (
                    "intercept_n",
                    "q",
                    "level",
                    "z",
                    "tolerance_n",
                    "ood_distance",
                    "gate_scale_n",
                )
            }
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(source, f"malformed uncertainty parameters ({exc})") from exc
        if method == _METHOD_THREE_CUES:  # no weight on the estimate
            arrays["cue_scale"] = np.append(arrays["cue_scale"], 1.0)
            arrays["coef"] = np.append(arrays["coef"], 0.0)
        if arrays["coef"].shape != (len(CUES),) or arrays["cue_scale"].shape != (len(CUES),):
            raise CheckpointError(source, f"uncertainty coef/cue_scale not {len(CUES)} values")
        if not (math.isfinite(scalars["q"]) and scalars["z"] > 0):
            raise CheckpointError(source, "uncertainty q/z not finite and positive")
        return cls(**arrays, **scalars)
