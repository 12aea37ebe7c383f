"""Power-law tail fits of positive samples (e.g. flight lengths), tested against exponential and gaussian tails.

A power-law tail P(L) ~ L^-alpha for L >= L_min is fitted by maximum likelihood (Clauset, Shalizi & Newman 2009):
alpha = 1 + n / sum ln(L/L_min), L_min chosen to minimise the Kolmogorov-Smirnov distance; goodness of fit by a
parametric bootstrap of the KS distance at that L_min (optimistic: L_min is not re-chosen per resample); the power
law is compared with an exponential tail (shifted exponential above L_min) and a gaussian tail (zero-mean normal
truncated at L_min) by Vuong's normalised log-likelihood ratio (z > 0 favours the power law, two-sided p). Called a
power law when the KS p >= 0.1 and both ratios favour it with p < 0.1. A Lévy flight in the paper's sense needs
alpha < 3 (infinite variance). Used by postproc.events.levy_tail_table (§VII, Fig. 19).

Units: L_min and sigma_gauss in the samples' units (d for flight lengths), lambda_exp in their inverse; alpha, z,
p and the KS distance dimensionless.
"""
from __future__ import annotations

import numpy as np
from scipy import optimize, special


def _pl_alpha(x, xmin):
    return 1.0 + x.shape[-1] / np.log(x / xmin).sum(-1)



def _ks_pl(xs, xmin, alpha):
    """KS distance of sorted samples xs (..., n) to the Pareto(alpha, xmin) CDF."""
    n = xs.shape[-1]
    cdf = 1.0 - (xs / xmin) ** (1.0 - np.asarray(alpha)[..., None])
    i = np.arange(1, n + 1)
    return np.maximum((i / n - cdf).max(-1), (cdf - (i - 1) / n).max(-1))



def _gauss_tail_ll(x, xmin):
    """MLE sigma of a zero-mean normal truncated to x >= xmin, and the per-sample log-likelihoods."""
    def nll(ls):
        s = np.exp(ls)
        return -np.sum(-0.5 * (x / s) ** 2 - ls - 0.5 * np.log(2 * np.pi) - special.log_ndtr(-xmin / s))

    scale = np.sqrt(np.mean(x * x))
    res = optimize.minimize_scalar(nll, bounds=(np.log(scale) - 8, np.log(scale) + 4), method="bounded")
    s = float(np.exp(res.x))
    ll = -0.5 * (x / s) ** 2 - np.log(s) - 0.5 * np.log(2 * np.pi) - special.log_ndtr(-xmin / s)
    return s, ll



def _vuong(l1, l2):
    d = l1 - l2
    n = d.size
    sd = d.std(ddof=1) if n > 1 else np.nan
    if not (sd > 0):
        return 0.0, 1.0
    z = d.sum() / (sd * np.sqrt(n))
    return float(z), float(special.erfc(abs(z) / np.sqrt(2)))



def _best_L_min(x, min_tail, n_candidates):
    """(KS distance, L_min, alpha) of the candidate quantile of sorted x with the smallest KS distance, with at
    least min_tail samples above it; (inf, None, None) when no candidate has."""
    hi_q = 1.0 - min_tail / x.size
    cands = np.unique(np.quantile(x, np.linspace(0.0, max(hi_q, 0.0), n_candidates)))
    best = (np.inf, None, None)
    for c in cands:
        t = x[x >= c]
        if t.size < min_tail or c <= 0:
            continue
        a = _pl_alpha(t, c)
        D = _ks_pl(t, c, a)
        if D < best[0]:
            best = (D, c, a)
    return best


def _ks_bootstrap_p(D, m, xmin, alpha, n_boot, seed):
    """Fraction of n_boot Pareto(alpha, xmin) samples of size m whose refitted KS distance is >= D."""
    rng = np.random.default_rng(seed)
    chunk = max(1, int(5e6 // m))  # bounded memory for large tails
    hits = 0
    for b0 in range(0, n_boot, chunk):
        u = rng.random((min(chunk, n_boot - b0), m))
        xb = np.sort(xmin * u ** (-1.0 / (alpha - 1.0)), axis=1)
        hits += int(np.sum(_ks_pl(xb, xmin, _pl_alpha(xb, xmin)) >= D))
    return hits / n_boot


def fit_power_law_tail(x, L_min: float | None = None, min_tail: int = 50, n_candidates: int = 60,
                       n_boot: int = 200, seed: int = 0) -> dict:
    """Power-law tail fit with goodness of fit and comparison to exponential and gaussian tails (module docstring).

    Parameters
    ----------
    x : array_like
        Positive samples, e.g. flight lengths in d (NaN and values <= 0 are dropped).
    L_min : float, optional
        Fixed lower cut-off (units of x, d), or None to choose it by the KS distance among n_candidates quantiles.
    min_tail : int
        Fewest samples above a candidate L_min.
    n_candidates : int
        Number of quantiles tried as L_min.
    n_boot : int
        Parametric bootstrap resamples for the KS p-value (0: ks_p is NaN).
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    dict
        The fit fields of postproc.events.TAIL_COLUMNS: n, n_tail, L_min (units of x), alpha, alpha_se (dimensionless), ks_D, ks_p,
        z_exp, p_exp, z_gauss, p_gauss, lambda_exp (1/units of x), sigma_gauss (units of x), power_law, levy (bool);
        NaN fields and False with too few samples.

    Raises
    ------
    ValueError
        When a given L_min is not > 0.
    """
    x = np.asarray(x, np.float64).ravel()
    x = np.sort(x[np.isfinite(x) & (x > 0)])
    n = x.size
    nan = dict(n=n, n_tail=0, L_min=np.nan, alpha=np.nan, alpha_se=np.nan, ks_D=np.nan, ks_p=np.nan, z_exp=np.nan,
               p_exp=np.nan, z_gauss=np.nan, p_gauss=np.nan, lambda_exp=np.nan, sigma_gauss=np.nan, power_law=False,
               levy=False)
    if n < max(min_tail, 10):
        return nan
    if L_min is None:
        D, xmin, alpha = _best_L_min(x, min_tail, n_candidates)
        if xmin is None:
            return nan
    else:
        if not (L_min > 0):
            raise ValueError(f"L_min must be > 0 d, got {L_min}")
        xmin = float(L_min)
        t = x[x >= xmin]
        if t.size < 2:
            return nan
        alpha = _pl_alpha(t, xmin)
        D = _ks_pl(t, xmin, alpha)
    tail = x[x >= xmin]
    m = tail.size
    ll_pl = np.log((alpha - 1) / xmin) - alpha * np.log(tail / xmin)
    lam = 1.0 / max(np.mean(tail - xmin), 1e-300)
    ll_exp = np.log(lam) - lam * (tail - xmin)
    sig, ll_g = _gauss_tail_ll(tail, xmin)
    z_e, p_e = _vuong(ll_pl, ll_exp)
    z_g, p_g = _vuong(ll_pl, ll_g)
    ks_p = _ks_bootstrap_p(D, m, xmin, alpha, n_boot, seed) if n_boot > 0 else np.nan
    pl = bool((ks_p >= 0.1 if np.isfinite(ks_p) else True) and z_e > 0 and p_e < 0.1 and z_g > 0 and p_g < 0.1)
    return dict(n=n, n_tail=m, L_min=float(xmin), alpha=float(alpha), alpha_se=float((alpha - 1) / np.sqrt(m)),
                ks_D=float(D), ks_p=ks_p, z_exp=z_e, p_exp=p_e, z_gauss=z_g, p_gauss=p_g, lambda_exp=float(lam),
                sigma_gauss=sig, power_law=pl, levy=bool(pl and alpha < 3.0))
