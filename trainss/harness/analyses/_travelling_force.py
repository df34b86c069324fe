"""The Part 2 Figs. 11-16 study of the Table-2 train's response to a travelling force.

The paper integrates Eq. (24) by RK4 with a step of 0.01 in tau = Omega0 t
(k0 = k_b = 3.53e5 N/m, Omega0 = 11.56 1/s) from rest, the force on all five
cars from t = 0, and shows tau = 0..30. `study` runs that computation and the
exact one for one wavelength; the drawing and the rows the Figs. 11, 12, 13 and
15 analyses share are here.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import control
import numpy as np

from trainss import TravellingForce, preset, simulate, steady_state
from trainss.harness.analyses._figures import new_figure, save
from trainss.harness.report import Check
from trainss.plots import plot_travelling_response
from trainss.response import SteadyState, paper_time_step

TAU_END = 30.0
TAU_TRANSIENT = 20.0  # Part 2: "from t = 0 to 20, transient responses are clearly observed"
TAU_STEADY = 29.0  # Part 2 shows the steady state from tau = 29 to 30
LAG_ATOL = 0.005  # cycle: the paper prints lags to two decimals, 2 pi (1.43)
SAME_SIZE = 1.1  # "the same magnitude": largest over smallest car amplitude
NEGLIGIBLE = 0.05  # "approximately zero", "only": the other motion below 5 % of the dominant one
ABOUT = 0.25  # "from t = 0 to X": the transient settles within 25 % of X
TRANSIENT_NOTE = "transient-size-and-duration"


@dataclass(frozen=True)
class Study:
    """Everything the Figs. 11-16 scripts compare with the paper, for one wavelength."""

    wavelength: float
    force: TravellingForce
    omega0: float
    tau: np.ndarray
    rk4: control.TimeResponseData
    exact: control.TimeResponseData
    steady: SteadyState

    @property
    def steady_series(self) -> np.ndarray:
        t = self.tau / self.omega0
        return (self.steady.q_hat[0][:, None] * np.exp(1j * self.force.omega * t)[None, :]).real

    @staticmethod
    def _rows(coordinate: str) -> slice:
        return slice(0, None, 2) if coordinate == "y" else slice(1, None, 2)

    def transient_ratio(self, coordinate: str) -> float:
        """max |q(t)| over tau < 20 over the steady-state amplitude (largest car of each)."""
        rows = self._rows(coordinate)
        q = np.asarray(self.rk4.outputs)[rows]
        amp = np.abs(self.steady.q_hat[0][rows]).max()
        return float(np.abs(q[:, self.tau <= TAU_TRANSIENT]).max() / amp)

    def settling_tau(self, coordinate: str, fraction: float = 0.05) -> float:
        """The tau after which |q - q_steady| stays below ``fraction`` of the steady amplitude."""
        rows = self._rows(coordinate)
        error = np.abs(np.asarray(self.rk4.outputs)[rows] - self.steady_series[rows]).max(axis=0)
        amp = np.abs(self.steady.q_hat[0][rows]).max()
        above = np.nonzero(error > fraction * amp)[0]
        return float(self.tau[above[-1] + 1]) if above.size and above[-1] + 1 < self.tau.size else 0.0

    def interior_lag(self, coordinate: str, near: float = 0.5) -> float:
        """Mean lag (cycles) of the interior car pairs from the steady solve, the alias nearest ``near``."""
        return _nearest(self.steady.phase_lag_cycles[coordinate][0, 1:-1], near)

    def window_lag(self, coordinate: str, near: float = 0.5) -> float:
        """Interior lag (cycles) read off the last forcing period of the RK4 run, as from a plot."""
        rows = self._rows(coordinate)
        period_tau = 2 * np.pi * self.omega0 / self.force.omega
        window = self.tau >= self.tau[-1] - period_tau
        t = self.tau[window] / self.omega0
        basis = np.column_stack([np.cos(self.force.omega * t), -np.sin(self.force.omega * t)])
        coef, *_ = np.linalg.lstsq(basis, np.asarray(self.rk4.outputs)[rows][:, window].T, rcond=None)
        phase = np.angle(coef[0] + 1j * coef[1])
        return _nearest((-np.diff(phase) / (2 * np.pi))[1:-1], near)

    def rk4_error(self) -> float:
        out = np.asarray(self.exact.outputs)
        return float(np.abs(np.asarray(self.rk4.outputs) - out).max() / np.abs(out).max())

    def first_motion_signs(self, coordinate: str) -> str:
        """Sign of each car's first excursion beyond 10 % of its transient peak."""
        signs = []
        for q in np.asarray(self.rk4.outputs)[self._rows(coordinate)]:
            big = np.nonzero(np.abs(q) > 0.1 * np.abs(q).max())[0]
            signs.append("+" if q[big[0]] > 0 else "-")
        return " ".join(f"{j + 1}{s}" for j, s in enumerate(signs))

    def size_spread(self, coordinate: str) -> float:
        """Largest over smallest steady amplitude of the cars."""
        amp = self.steady.y_amplitude[0] if coordinate == "y" else self.steady.alpha_amplitude[0]
        return float(amp.max() / amp.min())

    def largest(self, coordinate: str) -> float:
        """Largest excursion over the whole run, m for y and m at the car ends (l* alpha) for alpha."""
        scale = 1.0 if coordinate == "y" else float(self.steady.car_length[0]) / 2
        return float(scale * np.abs(np.asarray(self.rk4.outputs)[self._rows(coordinate)]).max())


def _nearest(cycles: np.ndarray, near: float) -> float:
    """Circular mean of lags in cycles, as the alias closest to ``near``."""
    mean = np.angle(np.exp(2j * np.pi * np.asarray(cycles)).mean()) / (2 * np.pi)
    return float(mean - np.round(mean - near))


def study(wavelength: float, params=None) -> Study:
    """Run the paper's computation and the exact one for one wavelength."""
    params = params or preset("sakuma2008-table2")
    force = TravellingForce(wavelength=wavelength).resolve(params)  # St = 0.1 fixes f_E
    dt = paper_time_step(params)
    omega0 = params.dimensionless().time_scale
    tau = np.arange(int(round(TAU_END / 0.01)) + 1) * 0.01
    t = tau / omega0
    rk4 = simulate(params, force, t, method="rk4", dt=dt)
    exact = simulate(params, force, t)
    return Study(wavelength, force, omega0, tau, rk4, exact, steady_state(params, force))


def draw_time_histories(s: Study, path: pathlib.Path, panels=("y", "y-steady", "alpha")) -> None:
    fig, axes = new_figure(len(panels), 1, figsize=(7.0, 2.4 * len(panels) + 0.8), squeeze=False)
    axes = axes[:, 0]
    for ax, panel in zip(axes, panels):
        name, _, part = panel.partition("-")
        window = (TAU_STEADY, TAU_END) if part == "steady" else None
        plot_travelling_response(s.rk4, signals=(name,), time_scale=s.omega0, window=window, ax=ax)
        ax.secondary_xaxis("top", functions=(lambda tau: tau / s.omega0, lambda t: t * s.omega0)) \
            .set_xlabel("t [s]", fontsize="small")
        ax.set_title(f"{'steady-state ' if part else ''}{'translation' if name == 'y' else 'rotation'}, "
                     rf"$\lambda_E$ = {s.wavelength:g} m, $V_E$ = {s.force.speed:.1f} m/s", fontsize=9)
        ax.get_legend().remove()  # one legend for the figure, below the panels
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=5, fontsize="small")
    save(fig, path)


def draw_mode_shapes(s: Study, path: pathlib.Path, fractions) -> None:
    shapes = s.steady.snapshots(fractions)
    fig, axes = new_figure(len(shapes.fractions), 1, sharex=True, sharey=True,
                           figsize=(6.4, 0.8 + 1.15 * len(shapes.fractions)), squeeze=False)
    shapes.plot(ax=axes)
    axes[0, 0].set_title(rf"steady-state mode shape, $\lambda_E$ = {s.wavelength:g} m", fontsize=9)
    save(fig, path)


def common_checks(s: Study, figure: str, paper_lag: float | None, lag_note: str, coordinates,
                  see: str = "") -> list[Check]:
    """V_E, the interior lag (steady and read off the RK4 run) against the paper's, and RK4 against exact.

    ``paper_lag`` None: the paper says the cars move in phase (a lag of a whole cycle).
    """
    expected = s.steady.expected_phase_lag_cycles
    checks = [Check.context(figure, f"V_E for St = 0.1 (lambda_E = {s.wavelength:g} m)", s.force.speed, "m/s",
                            note="Part 2 prints no V_E for Section 3.3; f_E = St U / 2a = 2.89 Hz fixes it")]
    for c in coordinates:
        for how, lag in (("steady solve, interior cars", s.interior_lag(c, paper_lag or 0.0)),
                         ("read off the RK4 run's last period", s.window_lag(c, paper_lag or 0.0))):
            quantity = f"phase lag car j+1 behind j, {c} ({how})"
            note = f"{lag_note}; the force's own lag l_car/lambda_E mod 1 = {expected:.4f}"
            if paper_lag is None:
                checks.append(Check.qualitative(
                    figure, quantity, "the front car leads the next car by 2 pi, which means all cars move in the "
                    "same way", lag, abs(lag) <= LAG_ATOL, "cycle", criterion=f"|lag| <= {LAG_ATOL} cycle",
                    note=note))
            else:
                checks.append(Check.quantitative(figure, quantity, paper_lag, lag, "cycle", atol=LAG_ATOL,
                                                 note=note + "; tolerance: the paper prints lags to two decimals",
                                                 see=see))
    checks.append(Check.verification(figure, "RK4 (paper's step 0.01 in tau) vs exact, max relative difference",
                                     s.rk4_error(), 0.0, "1", atol=1e-6,
                                     note="exact = matrix exponential of the plant plus a sinusoid generator"))
    return checks


def same_size(s: Study, figure: str, coordinate: str, claim: str) -> Check:
    spread = s.size_spread(coordinate)
    return Check.qualitative(figure, f"steady amplitude, largest over smallest car, {coordinate}", claim, spread,
                             spread <= SAME_SIZE, "1", criterion=f"ratio <= {SAME_SIZE:g}",
                             note="the end cars differ from the interior ones by their single coupler and the "
                                  "tail terms")


def order_of_magnitude(s: Study, figure: str, coordinate: str) -> Check:
    ratio = s.transient_ratio(coordinate)
    return Check.qualitative(
        figure, f"transient peak over steady amplitude, {coordinate}, tau < 20", "the transient response of the "
        "cars is very large, an order of magnitude larger than in the steady-state", ratio,
        10 ** 0.5 <= ratio < 10 ** 1.5, "1",
        criterion="the ratio rounds to 10 on a log scale: 3.16 <= ratio < 31.6",
        note="read off the paper's plots, not printed; the force acts on all cars from t = 0 as in the paper",
        see=TRANSIENT_NOTE)


def settles_about(s: Study, figure: str, coordinate: str, paper_tau: float, claim: str) -> Check:
    settle = s.settling_tau(coordinate)
    low, high = (1 - ABOUT) * paper_tau, (1 + ABOUT) * paper_tau
    return Check.qualitative(
        figure, f"tau after which |{coordinate} - steady| < 5 % of the steady amplitude", claim, settle,
        low <= settle <= high, "1", criterion=f"about tau = {paper_tau:g}: between {low:g} and {high:g}",
        note=f"tau = Omega0 t with Omega0 = {s.omega0:.2f} 1/s (k0 = k_b); support dampers give damping ratios "
             "0.35-0.58", see=TRANSIENT_NOTE)


QUARTER = "quarter-cycle-lead-of-y-over-alpha"


def y_leads_alpha(s: Study, car: int = 3) -> float:
    """Phase of y minus phase of alpha of one car, cycles in (-0.5, 0.5]."""
    lead = float(s.steady.y_leads_alpha_cycles[0, car - 1])
    return lead - round(lead)


def study_lead_without_dampers(wavelength: float) -> float:
    params = preset("sakuma2008-table2", c_f=0.0, c_b=0.0)
    lead = float(steady_state(params, TravellingForce(wavelength=wavelength)).y_leads_alpha_cycles[0, 2])
    return lead - round(lead)


def quarter_cycle_checks(s: Study, figure: str) -> list[Check]:
    leads = [y_leads_alpha(s, j) for j in range(1, s.steady.n_cars + 1)]
    return [
        Check.quantitative(figure, "y leads alpha, car 3 (steady state)", 0.25, leads[2], "cycle", atol=LAG_ATOL,
                           note="paper: '1/4 (2 pi) or 90 deg, expected for all cars' from the forces (Fy leads "
                                "Mz by exactly 1/4); the support dampers delay y and alpha by different angles; "
                                "cars 1-5: " + ", ".join(f"{x:.3f}" for x in leads), see=QUARTER),
        Check.verification(figure, "y leads alpha, car 3, support dampers off",
                           study_lead_without_dampers(s.wavelength), 0.25, "cycle", atol=LAG_ATOL,
                           note="without the support dampers each motion is in antiphase with its own force "
                                "(above every mode), so the forces' quarter-cycle lead returns"),
    ]
