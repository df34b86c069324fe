"""The random ride response (trainss.ride_response): identities with other routes, time vs frequency, grids.

Every expected value comes from a second route: `buffeting_response`'s banded solves on the paper's
car, the frozen track field's direct second-order solve written out here, `lti_response` through the
plant's own W_d filter states, a seeded simulation of both sources through the plant, and a denser
grid.
"""

import math

import control
import numpy as np
import pytest

from trainss import (
    BuffetingForce,
    InputError,
    InputTypeError,
    TrackIrregularity,
    buffeting_forces,
    buffeting_response,
    lti_response,
    plant,
    preset,
    ride_response,
    weighted_rms_from_psd,
    weighting_gain,
)
from trainss._integrals import integrate
from trainss.model import assemble, coordinate_layout, track_input
from trainss.ride import COMBINED, BuffetingSource, RandomSource

QUANTITIES = ("y_rms_m", "roll_rms_rad", "stroke_rms_m", "accel_rms_mps2", "a_wd_rms_mps2", "wz")


def relative(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def simpson_rms(f, psd):
    """The RMS by the composite rule every PSD integral uses (Simpson's on the near-even pairs of steps; on an
    even or geometric grid it is `scipy.integrate.simpson`'s, checked in tests/test_integrals.py)."""
    return np.sqrt(integrate(psd, f))


# ---- the paper's car: buffeting alone is buffeting_response ------------------------------------------
@pytest.mark.parametrize("n_cars, U, force", [(1, 102.3, BuffetingForce()), (5, 80.0, BuffetingForce()),
                                              (3, 90.0, BuffetingForce(coherence="corcos", kappa=2.0))])
def test_buffeting_alone_on_the_paper_car_is_buffeting_response(n_cars, U, force):
    params = preset("sakuma2008-table2", n_cars=n_cars)
    banded = buffeting_response(params, force, [U], keep_psd=True)
    f = banded.psd_f_hz[0][np.isfinite(banded.psd_f_hz[0])]
    ours = ride_response(params, force, [U], f_hz=f, keep_psd=True)
    assert ours.combined.roll_rms_rad is None and ours.sources == ("buffeting",)
    for mine, theirs in ((ours.combined.y_rms_m, banded.y_rms_m), (ours.combined.alpha_rms_rad, banded.alpha_rms_rad),
                         (ours.combined.accel_rms_mps2, banded.accel_rms_mps2),
                         (ours.combined.a_wd_rms_mps2, banded.a_wd_rms_mps2), (ours.combined.wz, banded.wz),
                         (ours.combined.a_yp95_mps2, banded.a_yp95_mps2)):
        assert relative(mine, theirs) < 1e-9
    for j in range(n_cars):
        for p in range(3):
            assert relative(ours.combined.psd_accel[0, j, p], banded.psd_accel[0, j, p]) < 1e-9
    # on its own modal grid it agrees within the two grids' reported convergence (the half-grid changes)
    modal = ride_response(params, force, [U], en12299=False)
    bound = float(banded.grid_change[0] + modal.grid_change[0])
    assert 0 < bound < 1e-3
    assert relative(modal.combined.a_wd_rms_mps2, banded.a_wd_rms_mps2) < bound


# ---- the bogie train: the track through the plant is the frozen field's direct response --------------
def body_row(layout, j, zeta, height, cg_height):
    row = np.zeros(layout.ndof)
    row[layout.y[j]], row[layout.alpha[j]], row[layout.phi[j]] = 1.0, zeta, height - cg_height
    return row


def direct_track_psds(params, track, f):
    """PSDs of y, phi, the secondary strokes and the floor accelerometers.

    By (K - w^2 M + i w C) q = (B_K + i w B_C) u.
    """
    mats = assemble(params)
    B_K, B_C = track_input(params)
    layout = coordinate_layout(params)
    n = params.n_cars
    S_y = track.temporal_psd(params.U, f)
    out = {"y": np.zeros((n, f.size)), "roll": np.zeros((n, f.size)), "stroke": np.zeros((n, 2, f.size)),
           "accel": np.zeros((n, 3, f.size))}
    h_cg = params.cg_height
    for k, fk in enumerate(f):
        w = 2 * np.pi * fk
        y_t = np.exp(-1j * w * layout.wheelset_x / params.U)      # the field met x_w / U after the head
        u = np.empty(2 * layout.n_wheelsets, dtype=complex)
        u[0::2], u[1::2] = y_t, -1j * w / params.U * y_t             # psi_t = -y_t' / U
        q = np.linalg.solve(mats.K - w * w * mats.M + 1j * w * mats.C, (B_K + 1j * w * B_C) @ u)
        for j in range(n):
            out["y"][j, k] = abs(q[layout.y[j]]) ** 2 * S_y[k]
            out["roll"][j, k] = abs(q[layout.phi[j]]) ** 2 * S_y[k]
            for side, (bogie, zeta) in enumerate(((layout.front_bogie[j], layout.front_zeta[j]),
                                                  (layout.rear_bogie[j], layout.rear_zeta[j]))):
                stroke = body_row(layout, j, zeta, params.secondary_height, h_cg) @ q - q[layout.bogie_y[bogie]]
                out["stroke"][j, side, k] = abs(stroke) ** 2 * S_y[k]
            for p, zeta in enumerate((layout.front_zeta[j], 0.0, layout.rear_zeta[j])):
                # a body-fixed accelerometer: the floor's acceleration minus g phi
                row = body_row(layout, j, zeta, params.floor_height, h_cg)
                a = -w * w * row @ q - params.gravity * q[layout.phi[j]]
                out["accel"][j, p, k] = abs(a) ** 2 * S_y[k]
    return out


@pytest.mark.parametrize("changes", [{}, {"jacobs": True}])
def test_the_track_through_the_plant_is_the_frozen_fields_direct_response(changes):
    params = preset("hs-bogie", n_cars=2, U=70.0, **changes)
    track = TrackIrregularity("german-low", wavelengths_m=(2.0, 300.0))
    f = np.geomspace(*track.band_hz(params), 700)
    ours = ride_response(params, track, [params.U], f_hz=f, keep_psd=True, en12299=False).statistics("track")
    direct = direct_track_psds(params, track, f)
    assert relative(ours.psd_y[0], direct["y"]) < 1e-9
    assert relative(ours.psd_stroke[0], direct["stroke"]) < 1e-9
    for j in range(2):
        for p in range(3):
            assert relative(ours.psd_accel[0, j, p], direct["accel"][j, p]) < 1e-9
    assert relative(ours.y_rms_m[0], simpson_rms(f, direct["y"])) < 1e-9
    assert relative(ours.roll_rms_rad[0], simpson_rms(f, direct["roll"])) < 1e-9
    assert relative(ours.stroke_rms_m[0], simpson_rms(f, direct["stroke"])) < 1e-9
    weighted = simpson_rms(f, direct["accel"] * weighting_gain(f) ** 2)
    assert relative(ours.a_wd_rms_mps2[0], weighted) < 1e-9


def test_the_sources_add_in_variance_through_independent_routes():
    """Combined W_d mean square = lti_response's (the plant's W_d states) + the track's direct one."""
    params = preset("hs-bogie", n_cars=2)
    force, track = BuffetingForce(), TrackIrregularity("german-low", wavelengths_m=(1.0, 500.0))
    lo = min(force.band_hz(params)[0], track.band_hz(params)[0])
    hi = max(force.band_hz(params)[1], track.band_hz(params)[1])
    f = np.unique(np.concatenate([np.geomspace(lo, hi, 1500), np.linspace(0.3, 3.0, 400)]))
    r = ride_response(params, {"aero": force, "rails": track}, [params.U], f_hz=f, en12299=False)
    aero = lti_response(plant(params, "comfort", inputs="forces"), params, force, f_hz=f).rms.reshape(2, 3)
    rails = simpson_rms(f, direct_track_psds(params, track, f)["accel"] * weighting_gain(f) ** 2)
    assert relative(r.statistics("aero").a_wd_rms_mps2[0], aero) < 1e-9
    assert relative(r.statistics("rails").a_wd_rms_mps2[0], rails) < 1e-9
    assert relative(r.combined.a_wd_rms_mps2[0] ** 2, aero**2 + rails**2) < 1e-9
    for quantity in QUANTITIES[:-1]:        # every mean square; Wz is a power of one, so it does not add
        total = sum(getattr(r.statistics(s), quantity) ** 2 for s in r.sources)
        assert relative(getattr(r.combined, quantity) ** 2, total) < 1e-12
    assert np.all(r.combined.wz < r.statistics("aero").wz + r.statistics("rails").wz)


# ---- time domain -------------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_simulated_record_of_both_sources_has_the_spectral_variances():
    params = preset("hs-bogie", n_cars=1)
    force, track = BuffetingForce(), TrackIrregularity("german-low", wavelengths_m=(4.0, 250.0))
    spectral = ride_response(params, [force, track], keep_psd=True, en12299=False)
    dt, settle, record = 0.002, 20.0, 300.0
    timepts = np.arange(0.0, settle + record, dt)
    sys = plant(params, ("centre", "secondary", "floor", "comfort"), inputs=("forces", "track"))
    inputs = np.hstack([buffeting_forces(params, force, timepts, seed=11),
                        track.realisation(params, timepts, seed=12).inputs])
    outputs = control.forced_response(sys, timepts, inputs.T).outputs[:, timepts >= settle]
    sample = dict(zip(sys.output_labels, np.mean(outputs**2, axis=1)))
    f = spectral.psd_f_hz[0][np.isfinite(spectral.psd_f_hz[0])]
    stats = spectral.combined
    checks = [("y[1]", stats.y_rms_m[0, 0], stats.psd_y[0, 0]),
              ("ds_front[1]", stats.stroke_rms_m[0, 0, 0], stats.psd_stroke[0, 0, 0]),
              ("ds_rear[1]", stats.stroke_rms_m[0, 0, 1], stats.psd_stroke[0, 0, 1])]
    gain = weighting_gain(f) ** 2
    for p, point in enumerate(("front", "centre", "rear")):
        checks.append((f"a_{point}[1]", stats.accel_rms_mps2[0, 0, p], stats.psd_accel[0, 0, p]))
        checks.append((f"a_wd_{point}[1]", stats.a_wd_rms_mps2[0, 0, p], stats.psd_accel[0, 0, p] * gain))
    for name, rms, psd in checks:
        # a sample mean square over T scatters by sqrt(int G^2 df / T) / int G df (Gaussian record)
        spread = math.sqrt(integrate(psd**2, f) / record) / integrate(psd, f)
        z = (sample[name] / rms**2 - 1) / spread
        assert abs(z) < 4, (name, z)


# ---- the grid -------------------------------------------------------------------------------------------
def test_the_grid_converges_and_says_how_well():
    params = preset("hs-bogie", n_cars=2)
    sources = [BuffetingForce(), TrackIrregularity("german-low")]
    coarse = ride_response(params, sources, [60.0, 83.3], en12299=False)
    fine = ride_response(params, sources, [60.0, 83.3], grid_density=4.0, en12299=False)
    assert np.all(coarse.grid_change < 1e-3)
    for name in (COMBINED,) + coarse.sources:
        for quantity in QUANTITIES:
            a, b = getattr(coarse.statistics(name), quantity), getattr(fine.statistics(name), quantity)
            change = np.abs(a / b - 1).max(axis=tuple(range(1, a.ndim)))
            # the reported half-grid change bounds the change to a grid four times as dense (the classic Wz sums
            # 0.2 Hz bands of a PSD taken as linear between grid points: it converges more slowly, 3e-4)
            assert np.all(change <= (3e-4 if quantity == "wz" else coarse.grid_change)), (name, quantity, change)


def test_wavelengths_below_the_default_shortest_do_not_move_the_comfort():
    """Published spectra are integrated from 1 m up: 0.25 m moves W_d and the classic Wz by < 5e-4."""
    params = preset("hs-bogie", n_cars=2)
    default = TrackIrregularity("german-low")
    longest = 2 * math.pi / default.wavenumber_band()[0]
    shorter = TrackIrregularity("german-low", wavelengths_m=(0.25, longest))
    a = ride_response(params, default, en12299=False).combined
    b = ride_response(params, shorter, en12299=False).combined
    assert relative(a.a_wd_rms_mps2, b.a_wd_rms_mps2) < 5e-4
    assert relative(a.wz, b.wz) < 5e-4
    # the unweighted acceleration is another matter: the kinematic wheelsets pass the short waves to the
    # frames, and the body's floor feels them above the W_d band (docs/ride.md)
    assert relative(a.accel_rms_mps2, b.accel_rms_mps2) > 0.02


# ---- any source --------------------------------------------------------------------------------------------
class WhiteForces:
    """Independent white forces on Fy[1] and Mz[2] between 0.2 and 20 Hz (rank two: the CSD is factored)."""

    input_group = "forces"
    name = "white"

    def band_hz(self, params):
        return 0.2, 20.0

    def input_csd(self, params, f_hz):
        f = np.asarray(f_hz, dtype=float)
        csd = np.zeros((f.size, 2 * params.n_cars, 2 * params.n_cars), dtype=complex)
        csd[:, 0, 0], csd[:, 3, 3] = 4e6, 9e8       # (2 kN)^2/Hz and (30 kN m)^2/Hz
        return csd


def test_any_source_with_a_cross_spectral_matrix_is_a_source():
    params = preset("hs-bogie", n_cars=2)
    source = WhiteForces()
    assert isinstance(source, RandomSource)
    f = np.geomspace(0.2, 20.0, 1200)
    r = ride_response(params, source, f_hz=f, keep_psd=True, en12299=False)
    sys = plant(params, "floor", inputs="forces")
    expected = np.zeros((6, f.size))
    for k, fk in enumerate(f):
        H = sys.C @ np.linalg.solve(2j * np.pi * fk * np.eye(sys.nstates) - sys.A, sys.B) + sys.D
        expected[:, k] = 4e6 * np.abs(H[:, 0]) ** 2 + 9e8 * np.abs(H[:, 3]) ** 2
    assert relative(r.statistics("white").psd_accel[0].reshape(6, -1), expected) < 1e-9


# ---- the modal route on threads against the dense solve per frequency -------------------------------
def _dense_wd_rms(params, sources, U, f, knots):
    """W_d RMS (n_sources, N, 3) at one speed: per frequency a dense solve of (i w I - A) X = B and the
    outputs' PSDs diag(H S H^H) from each source's cross-spectral matrix S (no factor, no modes)."""
    p = params.replace(U=U)
    psds = np.zeros((len(sources), 3 * params.n_cars, f.size))
    for s, source in enumerate(sources):
        sys = plant(params, "floor", U=U, inputs=source.input_group)
        A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
        S = source.input_csd(p, f)
        for k, fk in enumerate(f):
            H = C @ np.linalg.solve(2j * np.pi * fk * np.eye(A.shape[0]) - A, B) + D
            psds[s, :, k] = np.real(np.einsum("oi,ij,oj->o", H, S[k], np.conj(H)))
    return weighted_rms_from_psd(f, psds.reshape(len(sources), params.n_cars, 3, -1), breaks_hz=knots)


@pytest.mark.slow
def test_the_speeds_on_threads_are_the_dense_solve_and_the_serial_loop(monkeypatch):
    """Per source and combined W_d RMS to 1e-10 of a dense solve per frequency on the same grids (the
    buffeting factor sqrt(S) P and the modal sum against diag(H S H^H)); one thread gives the same bits."""
    import trainss._threads

    params = preset("hs-bogie", n_cars=4)
    sources = [BuffetingForce(), TrackIrregularity("german-low")]
    speeds = [50.0, 360.0, 83.3, 95.0]          # 360 m/s is unstable: its warning keeps its place
    r = ride_response(params, sources, speeds, keep_psd=True, en12299=False)
    assert r.stable.tolist() == [True, False, True, True]
    wrapped = [BuffetingSource(sources[0]), sources[1]]
    for i, U in enumerate(speeds):
        if not r.stable[i]:
            continue
        f = r.psd_f_hz[i][np.isfinite(r.psd_f_hz[i])]
        p = params.replace(U=U)
        knots = np.concatenate([np.zeros(0)] + [s.frequency_points(p) for s in wrapped
                                                if hasattr(s, "frequency_points")])
        dense = _dense_wd_rms(params, wrapped, U, f, knots)
        for s, name in enumerate(r.sources):
            assert relative(r.statistics(name).a_wd_rms_mps2[i], dense[s]) < 1e-10
        assert relative(r.combined.a_wd_rms_mps2[i], np.sqrt((dense ** 2).sum(axis=0))) < 1e-10
    monkeypatch.setattr(trainss._threads, "MAX_WORKER_THREADS", 1)
    serial = ride_response(params, sources, speeds, keep_psd=True, en12299=False)
    for name in r.sources + (COMBINED,):
        for quantity in QUANTITIES:
            assert np.array_equal(getattr(serial.statistics(name), quantity),
                                  getattr(r.statistics(name), quantity), equal_nan=True)
    assert serial.warnings == r.warnings and np.array_equal(serial.grid_change, r.grid_change, equal_nan=True)


# ---- results ------------------------------------------------------------------------------------------------
def test_an_unstable_speed_has_no_statistics_and_says_so():
    params = preset("hs-bogie", n_cars=2)
    r = ride_response(params, [BuffetingForce(), TrackIrregularity()], [83.3, 360.0], en12299=False)
    assert r.stable.tolist() == [True, False]
    assert np.all(np.isfinite(r.combined.a_wd_rms_mps2[0])) and np.all(np.isnan(r.combined.a_wd_rms_mps2[1]))
    assert any("U = 360 m/s: the train is unstable" in w for w in r.warnings)
    car = r.to_dict()["cars"][0]
    assert car["combined"]["worst_position"][1] is None
    ds = r.to_xarray()
    assert ds["stroke_rms"].attrs["units"] == "m" and ds["roll_rms"].dims == ("source", "speed", "car")


def test_bad_input_is_refused_before_any_work():
    paper, bogie = preset("sakuma2008-table2"), preset("hs-bogie", n_cars=2)
    with pytest.raises(InputError, match="needs a train on wheelsets"):
        ride_response(paper, [BuffetingForce(), TrackIrregularity()])
    with pytest.raises(InputError, match="needs a train on wheelsets"):
        ride_response(bogie.replace(bogies="fixed"), TrackIrregularity())
    with pytest.raises(InputError, match="sources is empty"):
        ride_response(bogie, [])
    with pytest.raises(InputTypeError, match="is not a RandomSource"):
        ride_response(bogie, [object()])
    with pytest.raises(InputError, match="repeat a name"):
        ride_response(bogie, {"combined": BuffetingForce()})
    with pytest.raises(InputError, match="grid_density"):
        ride_response(bogie, BuffetingForce(), grid_density=1e3)
    with pytest.raises(InputError, match="speeds"):
        ride_response(bogie, BuffetingForce(), [80.0, -1.0])
    with pytest.raises(InputError, match="f_hz"):
        ride_response(bogie, BuffetingForce(), f_hz=[3.0, 2.0, 1.0, 4.0, 5.0])
    two = ride_response(bogie, [BuffetingSource(), BuffetingSource()])      # repeated kinds are numbered
    assert two.sources == ("buffeting", "buffeting 2")


# ---- the command line ----------------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_ride_command_prints_every_car_per_source_and_combined(capsys):
    import json

    from trainss.cli import main

    assert main(["ride", "--preset", "hs-bogie", "--set", "n_cars=2", "--track", "german-high",
                 "--speeds", "60:80:10,83.3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["speeds_mps"] == [60.0, 70.0, 80.0, 83.3] and data["sources"] == ["buffeting", "track"]
    api = ride_response(preset("hs-bogie", n_cars=2), {"buffeting": BuffetingForce(),
                                                       "track": TrackIrregularity("german-high")},
                        [60.0, 70.0, 80.0, 83.3])
    for j, car in enumerate(data["cars"]):
        for name in (COMBINED, "buffeting", "track"):
            entry, stats = car[name], api.statistics(name)
            for p, point in enumerate(api.positions):
                assert entry["a_wd_rms_mps2"][point] == pytest.approx(stats.a_wd_rms_mps2[:, j, p].tolist(), rel=1e-12)
                assert entry["wz"][point] == pytest.approx(stats.wz[:, j, p].tolist(), rel=1e-12)
            assert entry["y_rms_m"] == pytest.approx(stats.y_rms_m[:, j].tolist(), rel=1e-12)
            assert entry["roll_rms_rad"] == pytest.approx(stats.roll_rms_rad[:, j].tolist(), rel=1e-12)
            assert entry["secondary_stroke_rms_m"]["rear"] == pytest.approx(stats.stroke_rms_m[:, j, 1].tolist(),
                                                                           rel=1e-12)
    assert main(["ride", "--preset", "hs-bogie", "--set", "n_cars=1", "--track", "german-low", "--no-buffeting"]) == 0
    text = capsys.readouterr().out
    assert "sources: track: German low disturbance" in text and "rear" in text


@pytest.mark.parametrize("args, fragment", [
    (["--track", "german-low"], "needs a train on wheelsets"),
    (["--preset", "hs-bogie", "--no-buffeting"], "leaves no source"),
    (["--preset", "hs-bogie", "--track", "german-low", "--wavelengths", "5,2"], "--wavelengths"),
    (["--preset", "hs-bogie", "--wavelengths", "1,100"], "needs --track"),
    (["--preset", "hs-bogie", "--speeds", "80,-3"], "--speeds"),
    (["--preset", "hs-bogie", "--track", "fra-6"], "invalid choice"),
])
def test_the_ride_command_refuses_bad_input_with_one_line(capsys, args, fragment):
    from trainss.cli import main

    assert main(["ride", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0]
