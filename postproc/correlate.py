"""Numerical kernel: binned two-time correlations of per-grain fields, summed over grains and time origins.

For each radial bin b and lag tau it sums, over grains g and origins t whose bin is b,
sum_k coef_k * L_ik[t, g] * R_jk[t + tau, g] for lists of left/right fields (FFT correlations,
Wiener-Khinchin, float64 accumulators; masks make gaps exact). Used by postproc.msd (MSD sums) and
postproc.greenkubo (velocity correlations). Units are those of the fields given; lags in frames.
Grains are processed in groups, several groups at once on threads, each in chunks so that one group's working
memory stays near mem_bytes; the sums are also kept per group, the bootstrap's resampling units: per grain, or
per (origin, grain) pair (postproc.bootstrap.origin_sectors: the azimuthal sector at each origin), in which case
the pair's unit is folded into its bin.
"""
from __future__ import annotations

import numpy as np
import scipy.fft as sfft

from .threads import MAX_DEFAULT_THREADS, default_threads  # noqa: F401  (re-exported)
from .threads import resolve as resolve_threads


class Field:
    """A (T, G) correlation field made per grain batch from the grain-major rows of other fields.

    The kernel gathers the batch's grains from each dependency, a (T_dep, G) array as (g, T_dep) rows (one per
    grain) and a (G,) array as a (g, 1) column, and calls fn on them, so that products, differences and centred
    copies of the caller's arrays need no (T, G) temporary; its numbers are those of the same numpy operations
    on the whole arrays.

    Parameters
    ----------
    fn : callable
        fn(*rows) -> (g, T) float64 rows of the batch's grains, in the units of the field (e.g. np.multiply).
    *deps : numpy.ndarray or Field
        What fn is made of: (T_dep, G) arrays, (G,) per-grain values, or other Fields.
    """

    def __init__(self, fn, *deps):
        self.fn, self.deps = fn, deps


def _rows(f, gsel, memo: dict):
    """The rows of field f (array or Field) for grains gsel, each made once per batch (memo)."""
    k = id(f)
    if k not in memo:
        if isinstance(f, Field):
            memo[k] = f.fn(*[_rows(d, gsel, memo) for d in f.deps])
        else:
            memo[k] = f[gsel, None] if f.ndim == 1 else f.T[gsel]
    return memo[k]


def _masked(left: list, bins: np.ndarray, excl: np.ndarray) -> list:
    """The left fields, each zero where bins < 0: arrays that already are as they are, others by a Field."""
    out, made = [], {}
    for x in left:
        if isinstance(x, np.ndarray) and not np.any(x[excl] != 0):
            out.append(x)
        else:
            made.setdefault(id(x), Field(lambda v, b: np.where(b >= 0, v, 0.0), x, bins))
            out.append(made[id(x)])
    return out


def _is_one(x) -> bool:
    """Whether every value of an array is exactly 1 (a Field never is)."""
    return isinstance(x, np.ndarray) and x.size > 0 and bool(x.min() == 1.0) and bool(x.max() == 1.0)


def binned_correlations(bins: np.ndarray, left: list, right: list, accumulators: list, n_bins: int,
                        max_lag: int, keep_lag: int, groups: np.ndarray, n_groups: int,
                        mem_bytes: float = 4e8, block: int | None = None, threads: int | None = None):
    """Sum over grains g and origins t (with bins[t, g] == b) of sum_k coef_k * L_ik[t, g] * R_jk[t + tau, g].

    Numerical kernel (one function on purpose: the FFT blocks, masks and group sums share their buffers).

    Parameters
    ----------
    bins : numpy.ndarray
        (T, G) int, bin of each grain at each origin frame, -1 to exclude the origin.
    left, right : list of numpy.ndarray or Field
        (T, G) float fields (arrays, or Fields made per grain batch), zero where invalid, in the caller's units
        (d, d^2, d/s, ...); pass the same object in both lists where a left field equals a right field
        (transformed once).
    accumulators : list of list of (float, int, int)
        Per accumulator, its terms (coef, i, j): coef * left[i](t) * right[j](t + tau).
    n_bins : int
        Number of bins (bins take values 0..n_bins-1).
    max_lag : int
        Longest lag summed, frames.
    keep_lag : int
        Longest lag kept per group, frames.
    groups : numpy.ndarray
        (G,) int, the group of each grain in 0..n_groups-1, or (T, G) int, the group of each (origin, grain)
        pair (the origin's bin then becomes bin * n_groups + group; see _origin_grouped).
    n_groups : int
        Number of groups.
    mem_bytes : float
        Working memory per batch of grains, bytes.
    block : int or None
        Origin block length B, frames (default max(max_lag, 64)).
    threads : int or None
        Grain groups summed at once, one thread each (default: the CPUs this process may use, at most
        MAX_DEFAULT_THREADS and n_groups); the sums are the same whatever it is (each group is summed alone, its
        FFTs on one thread), the working memory is about threads * mem_bytes.

    Returns
    -------
    total : numpy.ndarray
        (n_bins, n_acc, max_lag + 1) sums over all grains, in the fields' product units.
    per_group : numpy.ndarray
        (n_groups, n_bins, n_acc, keep_lag + 1) the same sums per group (per grain or per origin's group).
    visits : numpy.ndarray
        (n_bins,) int64, distinct grains with an origin in each bin.

    Method (exact, float64): time is cut into blocks of B >= max_lag frames (default max(max_lag, 64)).
    Every field's blocks are Fourier transformed once (zero-padded to >= 2B); the right operand over
    two consecutive blocks follows by a phase shift, so correlations up to lag B need no wrap-around.
    Within a block, a grain's origins in its most-visited bin use the whole block's transform, and
    each other bin it visits in that block gets its own row (FFT), added to that bin and subtracted
    from the dominant one; so a grain costs extra FFTs only for blocks in which it changes bin.
    Products of every term of an accumulator are added per row, summed over rows per (group, bin)
    by one sparse product in the spectral domain, and inverted once (irfft truncated to the lags
    kept). When no origin is excluded, fields that are identically 1 (the masks of gap-free tracks)
    need no transform: a term whose right field is 1 is a tail sum over origins t <= T - 1 - tau (each
    group's total per bin less its per-frame sums over the last max_lag + 1 frames, so its memory does not
    grow with T), and a left field of 1 has the same block transform for
    every grain. Each group is processed alone (`threads` of them at once), in batches of grains whose rows
    (one per grain and block) are gathered once per field, so a group's working set stays near mem_bytes.
    """
    import scipy.sparse as sps

    if np.ndim(groups) == 2:
        return _origin_grouped(bins, left, right, accumulators, n_bins, max_lag, keep_lag, groups, n_groups,
                               mem_bytes, block, threads)
    T, G = bins.shape
    L = int(max_lag)
    keep = int(keep_lag)
    B = int(block) if block else max(L, 64)
    B = int(min(max(B, L, 1), T))
    nblk = -(-T // B)
    nfft = sfft.next_fast_len(2 * B, real=True)
    nf = nfft // 2 + 1
    n_acc = len(accumulators)
    excl = bins < 0
    full = not excl.any()
    if not full:  # left fields must vanish outside every bin (the block sum is split over bins)
        left = _masked(left, bins, excl)
    fields: list = []

    def fid(x):
        for k, f in enumerate(fields):
            if f is x:
                return k
        fields.append(x)
        return len(fields) - 1

    lidx = [fid(x) for x in left]
    ridx = [fid(x) for x in right]
    used_f = {lidx[i] for acc in accumulators for _, i, _ in acc} | {ridx[j] for acc in accumulators for _, _, j in acc}
    unit = {f: full and _is_one(fields[f]) for f in used_f}
    tail, spec_terms = [], [[] for _ in range(n_acc)]
    for a, terms in enumerate(accumulators):
        for coef, i, j in terms:
            fl, fr = lidx[i], ridx[j]
            if unit[fr]:
                tail.append((a, float(coef), fl))
            else:
                spec_terms[a].append((float(coef), fl, fr))
    total = np.zeros((n_bins, n_acc, L + 1))
    per_group = np.zeros((n_groups, n_bins, n_acc, keep + 1))
    grp = np.asarray(groups, dtype=np.int64)
    visits = np.zeros(n_bins, dtype=np.int64)
    tail_f = sorted({fl for _, _, fl in tail})
    cum = {fl: np.zeros((n_groups, n_bins, L + 1)) for fl in tail_f}  # tail sums per group, bin and lag
    t_last = T - 1 - L  # tail sums: per bin over every origin, per (bin, frame) over the last L + 1 only
    last = np.arange(L + 1, dtype=np.int64)  # a tail sum's key there: bin * (L + 1) + frame - t_last
    acc_ids = [a for a in range(n_acc) if spec_terms[a]]
    sl = sorted({fl for a in acc_ids for _, fl, _ in spec_terms[a]})
    sr = sorted({fr for a in acc_ids for _, _, fr in spec_terms[a]})
    threads = resolve_threads(threads, n_groups)
    Wg = 1  # FFT workers inside one group's sums: the same transforms whatever the thread count
    phase = np.exp(-2j * np.pi * np.arange(nf) * B / nfft)
    U = None
    if any(unit[f] for f in sl):  # the block transform of a field that is 1 at every t < T (same for all grains)
        ones = np.zeros((nblk, nfft))
        ones[:, :B] = np.r_[np.ones(T), np.zeros(nblk * B - T)].reshape(nblk, B)
        U = sfft.rfft(ones, axis=-1)
    # spectra are accumulated conjugated: L * conj(R) (conj(L) R is the correlation's), so that no left
    # transform needs a conjugated copy; undone before the inverse transform
    na = len(acc_ids)
    spec = np.zeros((n_groups, na, n_bins, nf), dtype=np.complex128)  # accumulators with FFT terms
    phase_c = np.conj(phase)
    nfield = len(set(sl) | set(sr))
    per_grain = nblk * nf * 16 * (2 * nfield + 4) * 2 + nblk * nfft * 8 * 6
    chunk = int(max(4, mem_bytes // per_grain))
    bins_t = bins.T  # a group's grains are rows, gathered into one contiguous (g, T) copy per field
    def one_group(g_):
        """Group g_'s sums into spec[g_] and cum[.][g_]; its visits per bin (the numerical kernel's body)."""
        vis = np.zeros(n_bins, dtype=np.int64)
        members = np.nonzero(grp == g_)[0]
        psum: dict = {}  # per bin, and per (bin, frame) over the last L + 1 frames: this group's batches added up
        for c0 in range(0, members.size, chunk):
            gsel = members[c0:c0 + chunk]
            g = gsel.size
            nr = g * nblk  # row = grain * nblk + block
            memo: dict = {}
            brow = bins_t[gsel]  # (g, T)
            okrow = None if full else brow >= 0

            def rows(f, gsel=gsel, memo=memo):
                return _rows(fields[f], gsel, memo)

            if tail_f:  # right field == 1: sums of the left field per bin, and per (bin, frame) at the end
                b_all = brow.ravel() if full else brow[okrow]
                b_end = brow[:, t_last:]
                ok_end = None if full else b_end >= 0
                key = b_end * (L + 1)
                key += last
                key = key.ravel() if full else key[ok_end]
                for fl in tail_f:
                    x = None if unit[fl] else rows(fl)
                    w = None if x is None else (x.ravel() if full else x[okrow])
                    w_end = None if x is None else (x[:, t_last:].ravel() if full else x[:, t_last:][ok_end])
                    tot = np.bincount(b_all, weights=w, minlength=n_bins)
                    P = np.bincount(key, weights=w_end, minlength=(L + 1) * n_bins).reshape(n_bins, L + 1)
                    if fl in psum:
                        psum[fl][0] += tot
                        psum[fl][1] += P
                    else:
                        psum[fl] = [tot, P]
                del key, b_all

            def blocks(x, fill=0.0, g=g, nr=nr):
                if nblk * B != T:
                    xp = np.full((g, nblk * B), fill, dtype=x.dtype)
                    xp[:, :T] = x
                    x = xp
                return x.reshape(nr, B)

            bb = blocks(brow, -1)
            cnt = np.bincount((np.arange(nr)[:, None] * (n_bins + 1) + (bb + 1)).ravel(),
                              minlength=nr * (n_bins + 1)).reshape(nr, n_bins + 1)[:, 1:]
            has = cnt > 0
            vis += has.reshape(g, nblk, n_bins).any(1).sum(0)
            rowok = has.any(1)
            if not acc_ids or not rowok.any():
                continue
            dom = np.argmax(cnt, axis=1)
            mr, mb = np.nonzero(has & (np.arange(n_bins)[None, :] != dom[:, None]))
            nm = mr.size
            rows_ok = np.nonzero(rowok)[0]
            SD = sps.csr_matrix((np.ones(rows_ok.size), (dom[rows_ok], rows_ok)), shape=(n_bins, nr))
            if nm:
                # minor rows: + to their own bin, - from the block's dominant bin
                SM = sps.csr_matrix((np.r_[np.ones(nm), -np.ones(nm)], (np.r_[mb, dom[mr]], np.r_[np.arange(nm), np.arange(nm)])),
                                    shape=(n_bins, nm))
                mmask = np.zeros((nm, nfft))  # zero-padded like every operand: rfft needs no padded copy
                mmask[:, :B] = bb[mr] == mb[:, None]
                padm = np.zeros((nm, nfft))  # the minor rows' operand, reused by every field
            del cnt, has
            LD, LM, RT, RM = {}, {}, {}, {}
            pad = np.zeros((nr, nfft))  # one zero-padded operand, reused by every field's transform
            for f in sorted(set(sl) | set(sr)):
                if unit[f] and f not in sr:
                    if nm:
                        LM[f] = sfft.rfft(mmask, axis=-1, workers=Wg)
                    continue
                tb = blocks(rows(f))
                pad[:, :B] = tb
                A = sfft.rfft(pad, axis=-1, workers=Wg)  # (nr, nf)
                if f in sl:
                    LD[f] = A
                    if nm:
                        np.multiply(tb[mr], mmask[:, :B], out=padm[:, :B])
                        LM[f] = sfft.rfft(padm, axis=-1, workers=Wg)
                del tb
                if f in sr:  # conj of the right operand over blocks k and k+1 of the same grain
                    R = np.conj(A) if f in sl else np.conjugate(A, out=A)
                    R3 = R.reshape(g, nblk, nf)
                    R3[:, :-1] += phase_c * R3[:, 1:]
                    RT[f] = R
                    if nm:
                        RM[f] = R[mr]
                del A
            del memo
            for is_dom, LL, RR, S, n_rows in ((True, LD, RT, SD, nr), (False, LM, RM, SM if nm else None, nm)):
                if not n_rows:
                    continue
                acc = np.empty((n_rows, nf), dtype=np.complex128)
                buf = np.empty((n_rows, nf), dtype=np.complex128)
                for ai, a in enumerate(acc_ids):
                    for k, (coef, fl, fr) in enumerate(spec_terms[a]):
                        out = acc if k == 0 else buf
                        if is_dom and unit[fl]:
                            np.multiply(RR[fr].reshape(g, nblk, nf), U[None], out=out.reshape(g, nblk, nf))
                        else:
                            np.multiply(LL[fl], RR[fr], out=out)
                        if k == 0:
                            if coef != 1:
                                acc *= coef
                        elif coef == 1:
                            acc += buf
                        elif coef == -1:
                            acc -= buf
                        else:
                            buf *= coef
                            acc += buf
                    spec[g_, ai] += (S @ acc.view(np.float64)).view(np.complex128)  # real sums: S is +-1
                del acc, buf
            del LD, LM, RT, RM
        for fl in tail_f:  # over origins t <= T - 1 - tau: the total less the origins after T - 1 - tau
            if members.size:
                tot, P = psum[fl]
                after = np.zeros((n_bins, L + 2))
                after[:, :-1] = np.cumsum(P[:, ::-1], axis=1)[:, ::-1]  # after[:, j]: origins t_last + j onward
                cum[fl][g_] = tot[:, None] - after[:, L + 1 - last]
        return vis

    if threads > 1:  # groups are independent: each thread fills its own groups' slices, same sums
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(threads) as ex:
            try:
                for vis in ex.map(one_group, range(n_groups)):
                    visits += vis
            except BaseException:  # an error or Ctrl-C: do not wait for the groups not yet started
                ex.shutdown(wait=False, cancel_futures=True)
                raise
    else:
        for g_ in range(n_groups):
            visits += one_group(g_)
    for a, coef, fl in tail:
        C = cum[fl]
        total[:, a] += coef * C.sum(0)
        per_group[:, :, a] += coef * C[..., :keep + 1]
    if not acc_ids:
        return total, per_group, visits
    np.conjugate(spec, out=spec)
    per_group[:, :, acc_ids] += sfft.irfft(spec, n=nfft, axis=-1, workers=threads)[..., :keep + 1].transpose(0, 2, 1, 3)
    total[:, acc_ids] += sfft.irfft(spec.sum(0), n=nfft, axis=-1, workers=threads)[..., :L + 1].transpose(1, 0, 2)
    return total, per_group, visits


def _origin_grouped(bins, left, right, accumulators, n_bins, max_lag, keep_lag, groups, n_groups, mem_bytes,
                    block, threads):
    """binned_correlations with a group per (origin, grain): the group folded into the bin (bin * n_groups + group).

    The grains are split into MAX_DEFAULT_THREADS fixed parts (grain k to part k mod parts), summed on up to
    `threads` threads (so at most MAX_DEFAULT_THREADS at once) and added in order, so the sums are the same
    whatever the thread count.
    """
    og = np.asarray(groups, dtype=np.int64)
    if og.shape != bins.shape:
        raise ValueError(f"groups per origin must have the bins' shape {bins.shape}, got {og.shape}")
    ng = max(1, int(n_groups))
    if og.size and (og.min() < 0 or og.max() >= ng):
        raise ValueError(f"groups per origin must lie in 0..{ng - 1}")
    T, G = bins.shape
    folded = bins * ng
    folded += og
    folded[bins < 0] = -1
    parts = MAX_DEFAULT_THREADS
    # a grain now changes bin at every sector edge too: its extra FFT rows need memory the batch size does not
    # foresee (band, 10152 grains x 1001 frames: peak RSS 1.43 GB at the caller's mem_bytes, 1.02 GB at a quarter)
    total, per, _ = binned_correlations(folded, left, right, accumulators, n_bins * ng, max_lag, keep_lag,
                                        np.arange(G) % parts, parts, mem_bytes / 4, block, threads=threads)
    n_acc = len(accumulators)
    total = total.reshape(n_bins, ng, n_acc, -1).sum(1)
    per_group = per.sum(0).reshape(n_bins, ng, n_acc, -1).transpose(1, 0, 2, 3)
    seen = np.zeros((n_bins + 1, G), dtype=bool)  # row 0: excluded origins
    seen[bins + 1, np.arange(G)[None, :]] = True
    visits = seen[1:].sum(1).astype(np.int64)
    return total, np.ascontiguousarray(per_group), visits
