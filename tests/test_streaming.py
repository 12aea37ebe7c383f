"""Streaming over grain chunks: the same tables as the in-memory path, DCD chunks equal to read_dcd's columns."""
import numpy as np
import pytest
from test_io import CENTER, R_I, make_xy, write_dcd_fixture

from postproc import analyze, guards, streaming, synthetic
from postproc import io as pio
from postproc.analysis import AnalysisParameters, GreenKubo, PolarMSD, VelocityProfile, run_together
from postproc.tracks import Tracks


def walk(n_grains=240, n_frames=160):
    return synthetic.random_walk(n_grains=n_grains, n_frames=n_frames, frame_dt=0.5, D=[[0.05, 0.01], [0.01, 0.1]],
                                 wheel_radius=40.0, r_range=(1.0, 9.0), v_profile=lambda r: 0.3 * np.exp(-0.4 * r),
                                 seed=4)


def measure(src, chunk_bytes=streaming.DEFAULT_CHUNK_BYTES, gk_window=(85.0, 185.0), max_lag=None):
    """(edges, profile, MSDResult, VACFResult, chunks) of the analysis classes run over src's grain chunks."""
    src = streaming.as_source(src, chunk_bytes)
    params = AnalysisParameters(gk_window=gk_window, max_lag=max_lag, n_boot=10)
    prof = VelocityProfile(src, params).run()
    msd, gk = PolarMSD(src, params, profile=prof), GreenKubo(src, params, profile=prof)
    run_together(msd, gk)
    return (prof.results.edges, prof.results.profile, msd.results.msd_result, gk.results.vacf_result,
            len(src.slices()))


def test_chunks_bound_the_working_set():
    g = streaming.chunk_grains(37000, 5000, 2e9)
    assert 64 <= g < 37000 and g * 5000 * streaming.BYTES_PER_PARTICLE_FRAME <= 2e9
    assert streaming.chunk_grains(300, 200, 2e9) == 300  # small runs: one chunk, the in-memory numbers
    assert streaming.chunk_grains(10**6, 10**6, 1.0) == 64


def test_chunked_sums_equal_one_chunk():
    tr = walk()
    src = streaming.TracksSource(tr)
    kw = dict(gk_window=(10.0, 30.0), max_lag=80)
    e1, p1, m1, v1, n1 = measure(src, **kw)
    per = streaming.BYTES_PER_PARTICLE_FRAME * tr.n_frames
    e4, p4, m4, v4, n4 = measure(streaming.TracksSource(tr), chunk_bytes=70 * per, **kw)  # 70 grains: 4 chunks
    assert n1 == 1 and n4 == 4
    np.testing.assert_array_equal(e1, e4)
    num = p1.select_dtypes("number").columns
    np.testing.assert_allclose(p4[num].to_numpy(float), p1[num].to_numpy(float), rtol=1e-12, atol=1e-15)
    for a, b in ((m1, m4), (v1, v4)):
        np.testing.assert_array_equal(a.n, b.n)
        scale = np.abs(a.sums).max(axis=(0, 2), keepdims=True) + 1e-300
        assert np.max(np.abs(a.sums - b.sums) / scale) < 1e-10
        gscale = np.abs(a.group_sums).max(axis=(0, 1, 3), keepdims=True) + 1e-300
        assert np.max(np.abs(a.group_sums - b.group_sums) / gscale) < 1e-10
    # and the chunks are not a no-op: one chunk alone holds a quarter of the pairs
    part = measure(streaming.TracksSource(src.chunk(slice(0, 60))), **kw)[2]
    assert part.sums[:, 0, 1].sum() < 0.35 * m1.sums[:, 0, 1].sum()


def assert_tables_close(t1: dict, t2: dict, names, rtol=1e-8):
    """Tables `names` of two analyze() results: same NaN pattern, numbers equal to rtol (relative) or within 1e-12 of
    their column's largest magnitude (round-off of a value that cancels to ~0, e.g. a one-grain bin's c_tt)."""
    for name in names:
        a, b = t1[name], t2[name]
        num = a.select_dtypes("number").columns
        x, y = a[num].to_numpy(float), b[num].to_numpy(float)
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y))
        scale = np.nanmax(np.abs(x), axis=0, initial=0.0)[None, :] * np.ones_like(x)
        ok = np.isfinite(x)
        assert np.max(np.abs(x[ok] - y[ok]) / (np.abs(x[ok]) + 1e-12 / rtol * scale[ok])) < rtol, name


def test_analyze_tables_equal_with_chunks(tmp_path):
    tr = walk(160, 120)
    t1 = analyze.analyze(tr, str(tmp_path / "one"), gk_window=(10.0, 30.0), n_boot=20)
    t4 = analyze.analyze(tr, str(tmp_path / "four"), gk_window=(10.0, 30.0), n_boot=20,
                         chunk_bytes=45 * streaming.BYTES_PER_PARTICLE_FRAME * tr.n_frames)
    assert_tables_close(t1, t4, ("msd", "diffusivity", "diffusivity_gk", "vacf", "phi_min"))


def test_dcd_source_chunks_equal_read_dcd(tmp_path):
    _, x, y = make_xy(n_grains=40, n_frames=50, seed=2)
    write_dcd_fixture(tmp_path, x, y)
    geo = dict(center=CENTER, wheel_radius=R_I, frame_dt=0.5, diameter=1.0, sense=1, types=[1, 2])
    full = pio.read_dcd(str(tmp_path / "traj.dcd"), str(tmp_path / "system.data"), **geo)
    src = streaming.DCDSource(str(tmp_path / "traj.dcd"), str(tmp_path / "system.data"), **geo)
    assert (src.n_frames, src.n_grains) == (full.n_frames, full.n_grains)
    assert src.x.dtype == np.float32  # kept as stored: 8 bytes per particle-frame
    c = src.chunk(slice(7, 23))
    np.testing.assert_array_equal(c.r, full.r[:, 7:23])
    np.testing.assert_array_equal(c.theta, full.theta[:, 7:23])
    np.testing.assert_array_equal(c.ids, full.ids[7:23])
    assert src.r_range() == (float(full.r.min()), float(full.r.max()))
    assert c.wheel_radius == full.wheel_radius


def test_analyze_streams_a_dcd_over_chunks_with_the_in_memory_tables(tmp_path):
    tr = walk(150, 90)
    x, y = synthetic.to_cartesian(tr, center=CENTER)
    write_dcd_fixture(tmp_path, x, y, box=120.0)
    geo = dict(center=CENTER, wheel_radius=tr.wheel_radius, frame_dt=0.5, diameter=1.0, sense=1, types=[1, 2])
    full = pio.read_dcd(str(tmp_path / "traj.dcd"), str(tmp_path / "system.data"), **geo)
    src = streaming.DCDSource(str(tmp_path / "traj.dcd"), str(tmp_path / "system.data"), **geo,
                              chunk_bytes=40 * streaming.BYTES_PER_PARTICLE_FRAME * tr.n_frames)
    assert len(src.slices()) == 3  # 64 grains a chunk at the least
    kw = dict(gk_window=(10.0, 30.0), n_boot=20)
    t1 = analyze.analyze(full, str(tmp_path / "whole"), **kw)
    t3 = analyze.analyze(src, str(tmp_path / "chunks"), **kw)
    assert_tables_close(t1, t3, ("profile", "msd", "diffusivity", "diffusivity_gk", "vacf", "phi_min"))
    assert sorted(src._cache) == [(0, 64), (64, 128), (128, 150)]  # each chunk built once, none of all grains
    assert src.chunk(slice(64, 128)) is src._cache[(64, 128)]
    small = streaming.DCDSource(str(tmp_path / "traj.dcd"), str(tmp_path / "system.data"), **geo,
                                chunk_bytes=src.chunk_bytes, cache_bytes=0)
    c = small.chunk(slice(0, 64))
    assert not small._cache and c is not small.chunk(slice(0, 64))  # over the budget: rebuilt, same numbers
    np.testing.assert_array_equal(c.theta, src.chunk(slice(0, 64)).theta)


def test_guards_see_every_chunk_of_a_source():
    tr = walk(200, 60)
    src = streaming.TracksSource(tr, chunk_bytes=64 * streaming.BYTES_PER_PARTICLE_FRAME * tr.n_frames)
    assert len(src.slices()) == 4
    guards.check_tracks(src, (2.0, 10.0))  # a healthy walk passes
    r, th = tr.r.copy(), tr.theta.copy()
    r[40:, 10], th[40:, 10] = np.nan, np.nan  # grain 10 (chunk 1) vanishes, grain 190 (chunk 3) appears later
    r[:45, 190], th[:45, 190] = np.nan, np.nan
    bad = streaming.TracksSource(Tracks(r=r, theta=th, wheel_radius=tr.wheel_radius, frame_dt=tr.frame_dt,
                                        ids=tr.ids, diameter=tr.diameter, meta={}), chunk_bytes=src.chunk_bytes)
    with pytest.raises(ValueError, match="an id changed"):
        guards.check_tracks(bad, (2.0, 10.0))
    r = tr.r.copy()
    r[:, ::6] -= 20.0  # every 6th grain inside the wheel: 17% of all, spread over the chunks
    inside = streaming.TracksSource(Tracks(r=r, theta=tr.theta, wheel_radius=tr.wheel_radius, frame_dt=tr.frame_dt,
                                           ids=tr.ids, diameter=tr.diameter, meta={}), chunk_bytes=src.chunk_bytes)
    with pytest.raises(ValueError, match="inside the wheel"):
        guards.check_tracks(inside, (2.0, 10.0))
    r = tr.r.copy()
    r[:, :15] -= 20.0  # 15 grains inside, all in chunk 0: 23% of that chunk but 7.5% of the grains, accepted
    few = streaming.TracksSource(Tracks(r=r, theta=tr.theta, wheel_radius=tr.wheel_radius, frame_dt=tr.frame_dt,
                                        ids=tr.ids, diameter=tr.diameter, meta={}), chunk_bytes=src.chunk_bytes)
    guards.check_tracks(few, (2.0, 10.0))
