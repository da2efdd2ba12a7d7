"""Calibration and discrepancy, linearised (pure numpy): what the link parameters absorb of a
record and what is left for the gap diagnosis (yade_scripts.diagnosis_confounded).

Near the determined set the log targets q (shear strength, friction slope, tensile strength) and
the other regimes f move with the log factors k as dq = J_q dk and df = J_f dk. Determining k
from q carries any change in q into f through A = J_f J_q^-1, so

  * the determined model, moved to meet the targets exactly, gives f_d + A (q_record - q_d);
  * an effect that changes q by S_q and f by S_f leaves P = S_f - A S_q in f once the parameters
    have absorbed it: the effect's signature after determination;
  * with that effect taken out of the targets, k = k_d + J_q^-1 (q_record - q_d - S_q)."""
import numpy as np


def carried(J_f, J_q):
    """A = J_f J_q^-1: the change of each regime per change of the log targets, through k."""
    return np.asarray(J_f, float) @ np.linalg.pinv(np.asarray(J_q, float))


def determined_regimes(f_d, A, logq_record, logq_d):
    """The determined model's regimes once it meets the record's targets exactly."""
    return np.asarray(f_d, float) + A @ (np.asarray(logq_record, float) - np.asarray(logq_d, float))


def after_determination(S_f, S_q, A):
    """An effect's change of the regimes once the parameters have absorbed its change of the targets."""
    return np.asarray(S_f, float) - A @ np.asarray(S_q, float)


def parameters(logk_d, J_q, logq_record, logq_d, S_q=None):
    """Log factors that meet the record's targets with an effect's change S_q taken out of them."""
    shift = np.zeros(len(logq_d)) if S_q is None else np.asarray(S_q, float)
    return np.asarray(logk_d, float) + np.linalg.pinv(np.asarray(J_q, float)) @ (
        np.asarray(logq_record, float) - np.asarray(logq_d, float) - shift)
